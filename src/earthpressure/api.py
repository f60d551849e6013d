"""Library entry points used by the CLI and by design codes. Never prints.

- :func:`solve` one scene with one mechanism (``"auto"`` picks the cheapest exact one);
- :func:`compare` every applicable mechanism side by side;
- :func:`sweep` vectorised parameter sweeps (columns of numpy arrays);
- :func:`curve` the thrust–displacement curve E(S).

Mechanisms are reached only through the plugin host, by name or by what they declare
(``applies``, ``cost``, and the capabilities ``vectorised`` and ``displacement_curve`` of
:class:`~earthpressure.core.interfaces.FailureMechanism`): a third-party mechanism is
swept vectorised, or gives a curve, exactly as a built-in one.
"""

from __future__ import annotations

import itertools
import math
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any, cast

import annotated_types as at
import numpy as np
from numpy.typing import ArrayLike, NDArray

from earthpressure.core.interfaces import Applicability, FailureMechanism
from earthpressure.core.manager import PluginHost, default_host
from earthpressure.core.models import Scene, scene_columns, scene_field
from earthpressure.core.results import RESULT_FIELDS, Result
from earthpressure.errors import (
    EarthPressureError,
    InvalidInputError,
    MechanismFailedError,
    MechanismNotApplicableError,
    PluginFaultWarning,
    PluginNotFoundError,
)
from earthpressure.validation import check_elements

__all__ = ["Comparison", "choose_mechanism", "compare", "curve", "solve", "sweep"]

AUTO = "auto"


def _host(host: PluginHost | None) -> PluginHost:
    return default_host() if host is None else host


def _check_call(scene: Any, mechanism: Any = AUTO, name: str = "mechanism") -> None:
    """The library's arguments by type, before any plugin sees them: a caller's mistake
    (a dict for the scene, a list for the name) is the caller's error, not a plugin's
    failure."""
    if not isinstance(scene, Scene):
        raise InvalidInputError(
            "scene",
            type(scene).__name__,
            "an earthpressure.Scene (earthpressure.load_scene(path) or "
            "Scene.model_validate(mapping))",
        )
    if not isinstance(mechanism, str):
        raise InvalidInputError(name, type(mechanism).__name__, "a mechanism name or 'auto'")


def _ranked(
    host: PluginHost, capability: str | None = None
) -> list[tuple[str, type[FailureMechanism]]]:
    """Registered mechanisms by (cost, name); only those declaring ``capability``."""
    items = [
        (n, c) for n, c in host.mechanisms.items() if capability is None or getattr(c, capability)
    ]
    return sorted(items, key=lambda kv: (kv[1].cost, kv[0]))


def _applies(mech: FailureMechanism, scene: Scene) -> Applicability:
    """``mech.applies(scene)``; a crash (a plugin's bug) is a :class:`MechanismFailedError`."""
    try:
        ok = mech.applies(scene)
    except EarthPressureError:
        raise
    except Exception as exc:
        raise MechanismFailedError(mech.name, f"applies() raised {_what(exc)}") from exc
    if not isinstance(ok, Applicability):
        raise MechanismFailedError(
            mech.name, f"applies() returned {type(ok).__name__}, not an Applicability"
        )
    return ok


def _what(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


def _solved(mech: FailureMechanism, scene: Scene, ok: Applicability) -> Result:
    """``mech.solve(scene)`` checked (a :class:`Result` of finite numbers) and marked
    ``exact`` with ``ok``'s reason: every mechanism, built-in or a plugin's, reports
    whether it is exact for the scene without code of its own."""
    # mechanisms check applies() in solve() too: answer that from ``ok`` (this instance
    # is this call's own), not by assessing the scene a second time
    memo = _remember(mech, scene, ok)
    try:
        res = mech.solve(scene)
    except EarthPressureError:
        raise
    except Exception as exc:  # a plugin's bug: named, typed, one line in the CLI
        raise MechanismFailedError(mech.name, _what(exc)) from exc
    finally:
        if memo:
            del mech.applies
    if not isinstance(res, Result):
        raise MechanismFailedError(mech.name, f"returned {type(res).__name__}, not a Result")
    try:
        bad = res.non_finite()
    except Exception as exc:
        bad = f"a malformed result ({_what(exc)})"
    if bad is not None:
        raise MechanismFailedError(mech.name, f"returned a non-finite result: {bad}")
    return replace(res, exact=ok.exact, exact_reason=ok.reason)


def _remember(mech: FailureMechanism, scene: Scene, ok: Applicability) -> bool:
    """Make ``mech.applies(scene)`` return ``ok`` for this scene object (an instance
    attribute over the method); False if the instance takes no attributes."""
    method = mech.applies

    def applies(s: Scene) -> Applicability:
        return ok if s is scene else method(s)

    try:
        mech.applies = applies  # type: ignore[method-assign, assignment]
    except AttributeError:  # __slots__
        return False
    return True


def _choose(scene: Scene, h: PluginHost) -> tuple[FailureMechanism, str, Applicability]:
    fallback: tuple[FailureMechanism, str, Applicability] | None = None
    reasons = []
    for name, cls in _ranked(h):
        try:
            mech = cls()
            ok = _applies(mech, scene)
        except Exception as exc:  # a broken plugin (crash in applies): skipped, with a warning
            warnings.warn(f"mechanism {name!r} skipped: {exc}", PluginFaultWarning, stacklevel=3)
            reasons.append(f"{name}: failed")
            continue
        if ok.ok and ok.exact:
            why = f"cheapest mechanism exact for this scene (cost {cls.cost})"
            return mech, why + (f": {ok.reason}" if ok.reason else ""), ok
        if ok.ok and fallback is None:
            fallback = (mech, f"no exact mechanism; {name} is an approximation: {ok.reason}", ok)
        reasons.append(f"{name}: {ok.reason}")
    if fallback is not None:
        return fallback
    raise MechanismNotApplicableError(AUTO, "no mechanism applies: " + "; ".join(reasons))


def choose_mechanism(scene: Scene, host: PluginHost | None = None) -> tuple[str, str]:
    """The cheapest mechanism that applies to ``scene`` exactly, and why.

    Mechanisms are ranked by their ``cost`` (then name); the first whose
    ``applies(scene)`` is exact wins. If none is exact, the cheapest applicable one is
    taken and the reason says so. A mechanism whose ``applies`` crashes (a plugin's bug)
    is skipped with a :class:`~earthpressure.errors.PluginFaultWarning`.
    """
    _check_call(scene)
    mech, why, _ = _choose(scene, _host(host))
    return mech.name, why


def solve(scene: Scene, mechanism: str = AUTO, *, host: PluginHost | None = None) -> Result:
    """Solve ``scene`` with ``mechanism`` (a registered name or ``"auto"``).

    The result says whether the mechanism is exact for the scene (``Result.exact`` and
    ``exact_reason``, from its ``applies()``).

    Raises
    ------
    PluginNotFoundError
        No mechanism of that name.
    MechanismNotApplicableError
        The mechanism does not treat the scene (the message gives the reason).
    MechanismFailedError
        The mechanism crashed or returned something that is not a finite ``Result``.
    InvalidInputError
        ``scene`` is not a :class:`Scene` or ``mechanism`` not a name.
    """
    _check_call(scene, mechanism)
    h = _host(host)
    if mechanism == AUTO:
        t0 = time.perf_counter()
        mech, why, ok = _choose(scene, h)
        res = _solved(mech, scene, ok)
        return _with_note(res, f"auto: chose {mech.name}, {why}", time.perf_counter() - t0)
    mech = h.mechanism(mechanism)
    ok = _applies(mech, scene)
    if not ok:
        raise MechanismNotApplicableError(mech.name, ok.reason)
    return _solved(mech, scene, ok)


def _with_note(res: Result, note: str, elapsed: float) -> Result:
    return replace(res, notes=(note, *res.notes), elapsed=elapsed)


@dataclass(frozen=True, slots=True)
class Comparison:
    """Results side by side, and the mechanisms skipped with their reasons."""

    results: list[Result] = field(default_factory=list)
    skipped: list[tuple[str, str]] = field(default_factory=list)
    failed: list[tuple[str, str]] = field(default_factory=list)

    def to_dict(self, *, profile: bool = False) -> dict[str, Any]:
        return {
            "results": [r.to_dict(profile=profile) for r in self.results],
            "skipped": [{"mechanism": m, "reason": r} for m, r in self.skipped],
            "failed": [{"mechanism": m, "reason": r} for m, r in self.failed],
        }


def compare(
    scene: Scene, mechanisms: str | list[str] | None = None, *, host: PluginHost | None = None
) -> Comparison:
    """Every applicable mechanism (or those named: a list, or one name) on ``scene``.

    Each result says whether it is exact here (``Result.exact``); an approximate one
    also carries the note ``approximate here: REASON``. A mechanism that crashes, in
    ``applies`` or ``solve``, or returns a non-finite result is listed under ``failed``
    and the others are still compared."""
    _check_call(scene)
    h = _host(host)
    if isinstance(mechanisms, str):
        mechanisms = [mechanisms]
    if mechanisms is not None:
        if not isinstance(mechanisms, list | tuple):
            raise InvalidInputError(
                "mechanisms", type(mechanisms).__name__, "a mechanism name or a list of names"
            )
        for m in mechanisms:
            _check_call(scene, m, "mechanisms")
    names = mechanisms or sorted(h.mechanisms.names(), key=lambda n: (h.mechanisms.get(n).cost, n))
    out = Comparison()
    for name in names:
        try:
            mech = h.mechanism(name)
            ok = _applies(mech, scene)
            if not ok:
                out.skipped.append((name, ok.reason))
                continue
            res = _solved(mech, scene, ok)
            if not ok.exact:  # say so in the result: side by side it looks as good
                res = replace(res, notes=(f"approximate here: {ok.reason}", *res.notes))
            out.results.append(res)
        except MechanismNotApplicableError as exc:
            out.skipped.append((name, exc.reason))
        except MechanismFailedError as exc:  # a plugin's failure must not hide the others
            out.failed.append((name, exc.reason))
        except PluginNotFoundError:
            raise
        except Exception as exc:  # instantiation of a plugin's class, and the like
            out.failed.append((name, _what(exc)))
    return out


# ---------------------------------------------------------------------- sweeps
_BOUNDS = (
    (at.Gt, "gt", np.greater, ">"),
    (at.Ge, "ge", np.greater_equal, ">="),
    (at.Lt, "lt", np.less, "<"),
    (at.Le, "le", np.less_equal, "<="),
)


#: Most scenes one :func:`sweep` (and points one :func:`curve`) computes: the columns
#: of 10⁷ rows take about 1 GB; larger grids are refused before anything is allocated.
MAX_ROWS = 10_000_000
#: Rows given to one ``solve_many`` call: the temporaries of a vectorised mechanism
#: scale with the block, not with the sweep.
BLOCK_ROWS = 1 << 16

#: The scene keys a sweep may vary: the numeric leaves of the schema.
_NUMERIC = ("float", "int")


def _numeric_key(path: str) -> Any:
    """The scene field of a varied key, or an error: it must be a numeric scene key."""
    info = scene_field(path) if isinstance(path, str) else None
    if info is None or not any(t in str(info.annotation) for t in _NUMERIC):
        raise InvalidInputError(
            "vary",
            path,
            "a numeric scene key such as backfill.width",
            f"cannot vary {path!r}: not a numeric scene key (a table, the mode or an unknown "
            "key); vary numbers such as backfill.width",
        )
    return info


def _as_numbers(path: str, values: Any) -> NDArray[np.float64]:
    """A varied column as a 1-D float array (a scalar is one value); strings, booleans
    and other non-numbers are refused by name (True is not the angle 1°)."""
    if isinstance(values, np.ndarray):
        boolean = values.dtype.kind == "b"
    else:  # a list, a tuple or a scalar: numpy would turn True into 1.0
        items = np.ravel(np.asarray(values, dtype=object))
        boolean = any(isinstance(x, bool | np.bool_) for x in items)
    if boolean:
        raise InvalidInputError(path, "a boolean", "numbers (not True/False)")
    try:
        a = np.atleast_1d(np.asarray(values, dtype=np.float64))
    except (TypeError, ValueError):
        raise InvalidInputError(path, _brief(values), "numbers") from None
    return a


def _brief(values: Any) -> str:
    """A short text of a value for an error message."""
    text = repr(values)
    return text if len(text) <= 40 else text[:39] + "…"


def _validate_column(path: str, arr: NDArray[np.float64]) -> None:
    """The scene schema's bounds of ``path`` on every element of a varied column."""
    info = _numeric_key(path)
    ok = np.isfinite(arr)
    valid = ["finite"]
    for m in info.metadata:
        for kind, attr, op, symbol in _BOUNDS:
            if isinstance(m, kind):
                bound = cast(float, getattr(m, attr))
                ok &= op(arr, bound)
                valid.append(f"{symbol} {bound}")
    check_elements(path, arr, ok, " and ".join(valid))


def _columns(
    scene: Scene, vary: Mapping[str, ArrayLike], product: bool
) -> tuple[dict[str, NDArray[np.float64]], int]:
    arrays = {}
    for path, v in vary.items():
        _numeric_key(path)
        a = _as_numbers(path, v)
        if a.ndim != 1:
            raise InvalidInputError(path, f"shape {a.shape}", "a 1-D array of values")
        if a.size == 0:
            raise InvalidInputError(path, "no values", "at least one value")
        _validate_column(path, a)
        arrays[path] = a
    if not arrays:
        return {}, 1
    ratio = "soil.softening.peak_displacement_ratio"
    if "soil.softening.peak_displacement" in arrays and ratio in arrays:
        raise InvalidInputError(
            "vary", "peak_displacement and peak_displacement_ratio", "one of the two (Sp or Sp/H)"
        )
    rows = (
        math.prod(len(a) for a in arrays.values()) if product else len(next(iter(arrays.values())))
    )
    if rows > MAX_ROWS:
        raise InvalidInputError(
            "vary", f"{rows} scenes", f"at most {MAX_ROWS} scenes in one sweep (split it)"
        )
    if product:
        grids = np.meshgrid(*arrays.values(), indexing="ij")
        cols = {k: g.reshape(-1) for k, g in zip(arrays, grids, strict=True)}
    else:
        n = {len(a) for a in arrays.values()}
        if len(n) != 1:
            raise InvalidInputError(
                "vary", {k: len(a) for k, a in arrays.items()}, "equal lengths when product=False"
            )
        cols = arrays
    return cols, len(next(iter(cols.values())))


def sweep(
    scene: Scene,
    mechanism: str = AUTO,
    vary: Mapping[str, ArrayLike] | None = None,
    *,
    product: bool = True,
    grid: bool = False,
    host: PluginHost | None = None,
) -> dict[str, NDArray[Any]]:
    """Solve many variants of ``scene`` at once.

    Parameters
    ----------
    scene:
        The base scene; every key not varied keeps its value.
    mechanism:
        A mechanism name or ``"auto"``: the cheapest mechanism that applies exactly to
        the base scene and to the rows at the ends of the varied ranges (every corner
        of the grid when ``product``, up to 6 varied keys; the rows where each key is
        least and greatest otherwise); if none is exact there, the choice for the base
        scene (:func:`choose_mechanism`).
    vary:
        Dotted scene keys to arrays of values, e.g. ``{"backfill.width": [4, 6, 8]}``.
    product:
        True: the Cartesian product of the arrays; False: zip them (equal lengths).
    grid:
        With ``product``: every column in the shape of the grid, ``(len(v1), len(v2),
        ...)`` in the order of ``vary`` (``indexing="ij"``), instead of one row per scene.

    Returns
    -------
    dict of numpy arrays: the varied inputs and the result columns (``thrust``,
    ``horizontal_thrust``, ``coefficient``, ``slip_angle``, ...), one row per scene (or
    grid-shaped with ``grid``). At most :data:`MAX_ROWS` scenes.

    Mechanisms that declare ``vectorised`` (built-in or a plugin's) are evaluated by one
    ``solve_many`` call; others are solved scene by scene.
    """
    _check_call(scene, mechanism)
    h = _host(host)
    vary = dict(vary or {})
    if grid and not product:
        raise InvalidInputError("grid", grid, "product=True (a zipped sweep has no grid)")
    cols, n = _columns(scene, vary, product)
    if mechanism == AUTO:
        mechanism = _sweep_mechanism(scene, cols, product, h)
    mech: FailureMechanism = h.mechanism(mechanism)
    ok = _applies(mech, scene)
    if not ok:
        raise MechanismNotApplicableError(mech.name, ok.reason)
    full: dict[str, Any] = dict(scene_columns(scene))
    # Sp varied on a scene that gives Sp/H (or the reverse): the varied one replaces it
    for given, other in (
        ("soil.softening.peak_displacement", "soil.softening.peak_displacement_ratio"),
        ("soil.softening.peak_displacement_ratio", "soil.softening.peak_displacement"),
    ):
        if given in cols:
            full.pop(other, None)
    full.update(cols)
    # defaults that follow other keys, as in the scene: δ1 = δ and c_w1 = c_w when
    # absent, and no softening (φr = φ) without a [soil.softening] table
    if scene.backfill.fixed_wall_friction_angle is None and (
        "backfill.fixed_wall_friction_angle" not in cols
    ):
        full["backfill.fixed_wall_friction_angle"] = full["wall.friction_angle"]
    if scene.backfill.fixed_wall_adhesion is None and "backfill.fixed_wall_adhesion" not in cols:
        full["backfill.fixed_wall_adhesion"] = full["wall.adhesion"]
    if scene.soil.softening is None:
        for path in cols:
            if path.startswith("soil.softening."):
                raise InvalidInputError(path, "varied", "a scene with a [soil.softening] table")
        full["soil.softening.residual_friction_angle"] = full["soil.friction_angle"]
    _cross_check(full)
    if "soil.softening.peak_displacement_ratio" in full:
        full["peak_displacement"] = full["soil.softening.peak_displacement_ratio"] * np.asarray(
            full["wall.height"]
        )
    elif "soil.softening.peak_displacement" in full:
        full["peak_displacement"] = full["soil.softening.peak_displacement"]
    if mech.vectorised:
        out: dict[str, NDArray[Any]] = {k: v for k, v in cols.items()}
        out.update(_solve_blocks(mech, full, scene.mode, n))
    else:
        out = _sweep_loop(scene, mech, cols, n)
    _check_finite(mech.name, out)
    if grid:
        shape = tuple(int(np.size(v)) for v in vary.values())
        return {k: np.asarray(v).reshape(shape) for k, v in out.items()}
    return out


def _solve_blocks(
    mech: FailureMechanism, full: Mapping[str, Any], mode: str, n: int
) -> dict[str, NDArray[Any]]:
    """``mech.solve_many`` over blocks of :data:`BLOCK_ROWS` rows (all rows at once for a
    mechanism that ``blocks_itself``), the result columns broadcast to the rows and
    joined (the same numbers as one call)."""
    rows = MAX_ROWS if getattr(mech, "blocks_itself", False) else BLOCK_ROWS
    if n <= rows:  # one block: a column the mechanism made for this call is kept
        try:
            res = mech.solve_many(full, mode=mode)
        except EarthPressureError:
            raise
        except Exception as exc:
            raise MechanismFailedError(mech.name, f"solve_many() raised {_what(exc)}") from exc
        inputs = [id(x) for x in full.values()]
        out: dict[str, NDArray[Any]] = {}
        for k, v in res.items():
            a = np.asarray(v)
            fresh = a.shape == (n,) and a.base is None and id(a) not in inputs
            # (a copy of a million rows per column is a tenth of the solve)
            out[k] = a if fresh or not n else np.broadcast_to(a, (n,)).copy()
        return out
    parts: dict[str, list[NDArray[Any]]] = {}
    for start in range(0, n, rows):
        stop = min(start + rows, n)
        block = {
            k: (v[start:stop] if isinstance(v, np.ndarray) and v.ndim else v)
            for k, v in full.items()
        }
        try:
            res = mech.solve_many(block, mode=mode)
        except EarthPressureError as exc:
            if start and isinstance(exc, InvalidInputError):  # name the row of the sweep
                raise _shifted(exc, start) from None
            raise
        except Exception as exc:
            raise MechanismFailedError(mech.name, f"solve_many() raised {_what(exc)}") from exc
        for k, v in res.items():
            a = np.asarray(v)
            parts.setdefault(k, []).append(np.broadcast_to(a, (stop - start,)))
    return {k: np.concatenate(v) for k, v in parts.items()}


def _shifted(exc: InvalidInputError, start: int) -> InvalidInputError:
    """``exc`` of a block starting at row ``start`` with the sweep's row number."""
    import re

    m = re.fullmatch(r"(.*)\[(\d+)\]", exc.field)
    if m is None:
        return exc
    field_ = f"{m.group(1)}[{int(m.group(2)) + start}]"
    return InvalidInputError(field_, exc.value, exc.valid)


#: Result columns that must be finite in every row (slip_angle and mechanism-specific
#: columns may hold NaN for "undefined", shown as null/empty).
_FINITE_COLUMNS = (
    "thrust",
    "horizontal_thrust",
    "vertical_thrust",
    "coefficient",
    "friction_angle",
    "application_height",
)


def _check_finite(name: str, cols: Mapping[str, NDArray[Any]]) -> None:
    for k in _FINITE_COLUMNS:
        if k in cols:
            a = np.asarray(cols[k], dtype=np.float64)
            bad = np.flatnonzero(~np.isfinite(a))
            if bad.size:
                i = int(bad[0])
                raise MechanismFailedError(
                    name, f"returned a non-finite result: {k}[{i}] = {float(a[i])!r}"
                )


#: Up to this many varied keys, ``sweep``'s auto choice probes every corner of the grid.
_MAX_CORNER_KEYS = 6


def _probe_values(cols: Mapping[str, NDArray[np.float64]], product: bool) -> list[dict[str, float]]:
    """Varied values at the ends of the ranges: the corners of a grid, or the rows where
    each key is least and greatest."""
    if not cols or not len(next(iter(cols.values()))):
        return []
    if product and len(cols) <= _MAX_CORNER_KEYS:
        ends = [(float(np.min(v)), float(np.max(v))) for v in cols.values()]
        return [dict(zip(cols, c, strict=True)) for c in sorted(set(itertools.product(*ends)))]
    rows = sorted({int(f(v)) for v in cols.values() for f in (np.argmin, np.argmax)})
    return [{k: float(v[i]) for k, v in cols.items()} for i in rows]


def _sweep_mechanism(
    scene: Scene, cols: Mapping[str, NDArray[np.float64]], product: bool, host: PluginHost
) -> str:
    """``sweep``'s auto choice: the cheapest mechanism exact on the base scene and on the
    probes of :func:`_probe_values` (a row that is no valid scene is left to the sweep's
    own checks, which name it)."""
    probes = [scene]
    for values in _probe_values(cols, product):
        try:
            probes.append(scene.with_values(values))
        except ValueError:  # pydantic's ValidationError and ConfigurationError
            continue
    for _, cls in _ranked(host):
        try:
            mech = cls()
            if all((ok := _applies(mech, s)).ok and ok.exact for s in probes):
                return mech.name
        except Exception as exc:  # a broken plugin: skipped, with a warning
            warnings.warn(
                f"mechanism {cls.name!r} skipped: {exc}", PluginFaultWarning, stacklevel=3
            )
    return choose_mechanism(scene, host)[0]


def _cross_check(full: Mapping[str, Any]) -> None:
    """The scene's cross-field rules (δ, δ1, φr <= φ; c_w, c_w1 <= c), row by row."""
    rules = [
        (path, "soil.friction_angle", "<= soil.friction_angle (φ)")
        for path in (
            "wall.friction_angle",
            "backfill.fixed_wall_friction_angle",
            "soil.softening.residual_friction_angle",
        )
    ] + [
        (path, "soil.cohesion", "<= soil.cohesion (c)")
        for path in ("wall.adhesion", "backfill.fixed_wall_adhesion")
    ]
    for path, bound, valid in rules:
        if path not in full:
            continue
        top = np.asarray(full[bound])
        v = np.asarray(full[path])
        bad = np.broadcast_to(v > top, np.broadcast(v, top).shape)
        if bad.any():
            i = int(np.flatnonzero(bad)[0]) if bad.ndim else 0
            val = float(np.broadcast_to(v, bad.shape).reshape(-1)[i]) if bad.ndim else float(v)
            raise InvalidInputError(f"{path}[{i}]" if bad.ndim else path, val, valid)


def _sweep_loop(
    scene: Scene, mech: FailureMechanism, cols: Mapping[str, NDArray[np.float64]], n: int
) -> dict[str, NDArray[Any]]:
    keys = RESULT_FIELDS
    out: dict[str, list[float]] = {k: [] for k in keys}
    for i in range(n):
        s = scene.with_values({k: float(v[i]) for k, v in cols.items()})
        r = _solved(mech, s, _applies(mech, s))
        for k in keys:
            v = getattr(r, k)
            out[k].append(math.nan if v is None else float(v))
    res: dict[str, NDArray[Any]] = {k: v for k, v in cols.items()}
    res.update({k: np.asarray(v) for k, v in out.items()})
    return res


def curve(
    scene: Scene,
    displacements: ArrayLike | None = None,
    *,
    mechanism: str = AUTO,
    to: float = 3.0,
    points: int = 121,
    host: PluginHost | None = None,
) -> dict[str, NDArray[np.float64]]:
    """Thrust–displacement curve E(S) of ``scene``.

    Parameters
    ----------
    displacements:
        Wall displacements S [m]; without them S runs from 0 to ``to``·Sp in ``points``
        steps (the scene needs ``[soil.softening]`` for its Sp).
    mechanism:
        A mechanism name or ``"auto"``: the cheapest mechanism declaring
        ``displacement_curve`` that applies exactly to the scene (else the cheapest that
        applies).

    Returns
    -------
    Columns ``displacement``, ``thrust``, ``horizontal_thrust``, ``friction_angle`` (and
    whatever else the mechanism adds), one row per displacement.

    Raises
    ------
    MechanismNotApplicableError
        No mechanism gives a curve for the scene, or the one named does not.
    """
    _check_call(scene, mechanism)
    h = _host(host)
    mech = _curve_mechanism(scene, mechanism, h)
    if displacements is None:
        sp = scene.peak_displacement
        if sp is None:
            raise MechanismNotApplicableError(
                mech.name, "a thrust–displacement curve needs [soil.softening]"
            )
        if isinstance(to, bool) or not (math.isfinite(to) and 0 < to <= 1e6):
            raise InvalidInputError("to", to, "a multiple of Sp, 0 < to <= 1e6")
        if isinstance(points, bool) or not 2 <= points <= MAX_ROWS:
            raise InvalidInputError("points", points, f"2 <= points <= {MAX_ROWS}")
        displacements = np.linspace(0.0, to * sp, int(points))
    elif np.size(displacements) > MAX_ROWS:
        raise InvalidInputError(
            "displacements", f"{np.size(displacements)} values", f"at most {MAX_ROWS}"
        )
    try:
        out = mech.thrust_displacement_curve(scene, displacements)
    except EarthPressureError:
        raise
    except Exception as exc:
        raise MechanismFailedError(
            mech.name, f"thrust_displacement_curve() raised {_what(exc)}"
        ) from exc
    _check_finite(mech.name, out)
    return out


def _curve_mechanism(scene: Scene, mechanism: str, host: PluginHost) -> FailureMechanism:
    if mechanism != AUTO:
        mech = host.mechanism(mechanism)
        if not mech.displacement_curve:
            raise MechanismNotApplicableError(
                mech.name, "gives no thrust–displacement curve (displacement_curve = False)"
            )
        ok = _applies(mech, scene)
        if not ok:
            raise MechanismNotApplicableError(mech.name, ok.reason)
        return mech
    ranked = _ranked(host, "displacement_curve")
    fallback = None
    reasons = []
    for name, cls in ranked:
        mech = cls()
        try:
            ok = _applies(mech, scene)
        except MechanismFailedError as exc:
            warnings.warn(f"mechanism {name!r} skipped: {exc}", PluginFaultWarning, stacklevel=3)
            continue
        if ok.ok and ok.exact:
            return mech
        if ok.ok and fallback is None:
            fallback = mech
        reasons.append(f"{name}: {ok.reason}")
    if fallback is not None:
        return fallback
    if not ranked:
        reasons.append("no registered mechanism declares displacement_curve")
    raise MechanismNotApplicableError(
        AUTO, "no mechanism gives a thrust–displacement curve here: " + "; ".join(reasons)
    )
