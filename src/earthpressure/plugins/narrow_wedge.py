"""Built-in plugin ``narrow-wedge``: thrust of a narrow backfill with strain softening.

The paper's section 4 (eqs. 4–10), re-derived in ``wedge_kernel`` and
``docs/theory/narrow-wedge.md``. What is the paper's and what is ours:

- paper: the passive trapezoidal wedge ABCD, eqs. 4–9 (level ground, vertical walls),
  the fixed-wall reaction as Coulomb passive (eq. 7), the slip plane fixed at the peak
  (section 3.3) and the softened φ of eq. 10 with ε = S/B;
- ours: the union with Coulomb's triangle once the plane reaches the surface (so a
  wide backfill gives Coulomb exactly), the exact global minimisation, the surcharge
  terms, capping δ and δ1 at the mobilised φ, Kp1 of eq. 7 kept at φp after the peak
  (option ``soil.softening.kp1_angle``), the active wedge (which leaves the fixed wall),
  cohesion, adhesion and tension cracks, and the pre-peak branch of
  :func:`thrust_displacement_curve`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from earthpressure._deprecation import deprecated_alias
from earthpressure.coefficients import jaky_k0
from earthpressure.core.interfaces import Applicability, FailureMechanism
from earthpressure.core.models import Scene, scene_columns
from earthpressure.core.results import PressureProfile, Result, linear_result
from earthpressure.errors import InvalidInputError, MechanismNotApplicableError
from earthpressure.friction import (
    friction_angle_at_displacement,
    friction_angle_at_displacement_float,
)
from earthpressure.hookspecs import hookimpl
from earthpressure.plugins.wedge_kernel import (
    REGIMES,
    WedgeSolution,
    solve_wedge,
    solve_wedge_scalar,
)
from earthpressure.validation import check_elements, require_zero

__all__ = [
    "PRE_PEAK_FAILURE_RATIO",
    "NarrowWedge",
    "mobilised_friction_angle",
    "thrust_displacement_curve",
]

_RAD = math.pi / 180.0
#: the regimes' names as an object array: a sweep's ``regime`` column is then 8 bytes of
#: reference per row (a "<U9" column costs 36 MB and 20 % of a 10⁶-row solve_many)
_REGIME_NAMES = np.array(REGIMES, dtype=object)

#: Failure ratio R_f of the hyperbolic pre-peak branch (Duncan & Mokwa 2001 use 0.85).
PRE_PEAK_FAILURE_RATIO = 0.85


def narrow_fill_reason(mech: FailureMechanism, scene: Scene) -> str | None:
    """Why a mechanism of a fill between two vertical walls under level ground does not
    treat ``scene`` (its mode, seismic loading, a batter or a slope), or None."""
    if scene.mode not in mech.modes:
        return f"treats {' and '.join(mech.modes)} pressure (mode is {scene.mode})"
    if scene.seismic.active:
        return "does not treat seismic loading (kh, kv != 0)"
    if scene.wall.batter != 0:
        return "needs vertical walls (wall.batter = 0)"
    if scene.backfill.slope != 0:
        return "needs level ground (backfill.slope = 0)"
    return None


mobilised_friction_angle = deprecated_alias(
    "earthpressure.plugins.narrow_wedge.mobilised_friction_angle", friction_angle_at_displacement
)


class NarrowWedge(FailureMechanism):
    """Trapezoidal wedge between a moving wall and a fixed wall (paper section 4), passive
    and active, c–φ soil with wall adhesion."""

    name = "narrow-wedge"
    title = "Narrow-backfill wedge with strain softening (paper eqs. 4–10; active, c–φ: ours)"
    references = (
        "Paper section 4: DEM analysis and simplified calculation of passive earth pressure "
        "on retaining walls backfilled with sand considering strain-softening behavior",
        "Active trapezoidal wedge and cohesion after: Solution for Active and Passive Earth "
        "Pressure on Rigid Retaining Walls with Narrow Backfill, Appl. Sci. 15(4), 1750 (2025)",
    )
    modes = ("active", "passive")
    cost = 2
    vectorised = True
    blocks_itself = True  # solve_wedge works in blocks of BLOCK (32768) rows
    displacement_curve = True
    reference = "earthpressure.testing.oracles:narrow_wedge"

    def applies(self, scene: Scene) -> Applicability:
        reason = narrow_fill_reason(self, scene)
        if reason:
            return Applicability.no(reason)
        phi, d = scene.soil.friction_angle, scene.wall.friction_angle
        d1 = scene.fixed_wall_friction_angle
        if scene.mode == "passive":
            if phi + d >= 90:
                return Applicability.no(
                    f"needs φ + δ < 90 for a passive wedge (φ = {phi}, δ = {d})"
                )
            if phi + d1 >= 90:
                return Applicability.no(
                    f"needs φ + δ1 < 90 for the fixed wall's Coulomb Kp (φ = {phi}, δ1 = {d1})"
                )
        if scene.backfill.width is None:
            # Coulomb's plane overestimates Kp for a rough wall: then log-spiral is preferred
            rough = d > phi / 3
            return Applicability.yes(
                "no fixed wall: reduces to Coulomb's triangle"
                + (f" (planar; δ = {d:g} > φ/3: use log-spiral)" if rough else ""),
                exact=not rough,
            )
        sp = scene.peak_displacement
        if d > phi / 3 and not (sp is not None and scene.wall.displacement > sp):
            # at the peak a rough wall curves the slip surface: the log-spiral cut by the
            # fixed wall contains this trapezoid and gives up to a third less for
            # intermediate widths (docs/theory/log-spiral.md, "Narrow backfill")
            return Applicability.yes(
                f"δ = {d:g} > φ/3 = {phi / 3:.4g}: the planar trapezoid can overestimate "
                "passive resistance (use log-spiral)",
                exact=False,
            )
        return Applicability.yes()

    # ------------------------------------------------------------------ scalar solve
    def solve(self, scene: Scene) -> Result:
        t0 = time.perf_counter()
        ok = self.applies(scene)
        if not ok:
            raise MechanismNotApplicableError(self.name, ok.reason)
        active = scene.mode == "active"
        cohesive = (
            scene.soil.cohesion > 0 or scene.wall.adhesion > 0 or scene.fixed_wall_adhesion > 0
        )
        if active or cohesive:
            cols = self.solve_many(scene_columns(scene), mode=scene.mode)
            cols["regime"] = np.asarray(REGIMES.index(str(np.asarray(cols["regime"]).item())))
            sol = WedgeSolution(
                *(
                    np.asarray(cols[k]).item()
                    for k in (
                        "thrust",
                        "thrust_gamma",
                        "thrust_q",
                        "tan_theta",
                        "regime",
                        "weight",
                        "fixed_wall_reaction",
                        "intersection_depth",
                        "critical_width",
                        "coulomb_thrust",
                        "friction_angle",
                        "wall_friction_angle",
                        "thrust_c",
                        "crack_depth",
                    )
                )
            )
        else:
            sol = self._solve_scalar(scene)
        H, g = scene.wall.height, scene.soil.unit_weight
        dm = float(sol.wall_friction_angle)
        notes: list[str] = []
        regime = REGIMES[int(sol.regime)]
        bcrit = sol.critical_width
        z0 = float(sol.crack_depth)
        if scene.backfill.width is None:
            notes.append("no fixed wall (backfill.width absent): Coulomb's triangle")
        elif regime == "trapezoid":
            notes.append(
                f"trapezoidal wedge: the slip plane meets the fixed wall at depth "
                f"{sol.intersection_depth:.4g} m"
                + (f" (B < critical width {bcrit:.4g} m)" if not cohesive else "")
            )
        else:
            notes.append(
                f"B >= critical width {bcrit:.4g} m: the fixed wall does not matter (Coulomb)"
                if regime == "triangle"
                else "the critical plane passes through the top of the fixed wall"
            )
        if active and scene.backfill.width is not None:
            notes.append(
                "active: the wedge moves away from the fixed wall, whose reaction is 0 "
                "(δ1 and the fixed wall's adhesion do not enter)"
            )
        if z0 > 0:
            notes.append(f"tension crack to {z0:.4g} m: no contact with the wall above it")
        if sol.thrust == 0.0:
            notes.append("the soil stands without support: zero thrust on the wall")
        soft = scene.soil.softening
        S = scene.wall.displacement
        sp = scene.peak_displacement
        if soft is not None and sp is not None and sp < S:
            notes.append(
                f"softened: S = {S:g} m > Sp = {sp:g} m, φ = {sol.friction_angle:.6g}° "
                "(eq. 10) on the slip plane found with φp"
                + (
                    f"; the fixed wall's Kp1 at {'φp' if soft.kp1_angle == 'peak' else 'φ(S)'}"
                    if not active
                    else ""
                )
            )
            if dm < scene.wall.friction_angle:
                notes.append(f"δ capped at the mobilised φ ({dm:.4g}°)")
        elif soft is not None:
            notes.append("S <= Sp: peak (limit-state) result")
        elif S > 0:
            notes.append("no [soil.softening]: constant φ, the displacement S is not used")
        depth = float(sol.intersection_depth)
        contact = H - z0
        details: dict[str, Any] = {
            "regime": regime,
            "intersection_depth": _none_if_nan(depth),
            "weight": sol.weight,
            "fixed_wall_reaction": sol.fixed_wall_reaction,
            "critical_width": bcrit,
            "coulomb_thrust": sol.coulomb_thrust,
            "peak_friction_angle": scene.soil.friction_angle,
            "wall_friction_angle_mobilised": dm,
        }
        if cohesive or active:
            details["crack_depth"] = z0
            details["adhesion_force"] = scene.wall.adhesion * contact
            if not active:
                h = 0.0 if math.isnan(depth) else depth
                details["fixed_wall_adhesion_force"] = scene.fixed_wall_adhesion * h
        if soft is not None and not active:
            details["kp1_angle"] = soft.kp1_angle
        res = linear_result(
            mechanism=self.name,
            mode=scene.mode,
            height=H,
            unit_weight=g,
            thrust_gamma=float(sol.thrust_gamma),
            thrust_q=float(sol.thrust_q + sol.thrust_c),
            inclination=dm,
            slip_angle=math.atan(sol.tan_theta) / _RAD,
            friction_angle=float(sol.friction_angle),
            notes=notes,
            details=details,
        )
        if cohesive or z0 > 0.0 or sol.thrust <= 0.0:
            res = _on_contact_length(res, z0, float(sol.thrust), float(sol.thrust_gamma), dm, g)
        return replace(res, elapsed=time.perf_counter() - t0)

    @staticmethod
    def _solve_scalar(scene: Scene) -> WedgeSolution:
        """The critical passive cohesionless wedge of one scene, in plain floats (the fast
        path of ``solve``)."""
        c = scene_columns(scene)
        phi = c["soil.friction_angle"]
        pm = phi
        S, sp = c["wall.displacement"], c["peak_displacement"]
        B = c["backfill.width"]
        if sp < S and math.isfinite(B):
            pr, k = c["soil.softening.residual_friction_angle"], c["soil.softening.kappa"]
            pm = friction_angle_at_displacement_float(phi, pr, k, S, sp, B)  # eq. 10
        return solve_wedge_scalar(
            c["wall.height"],
            c["soil.unit_weight"],
            phi,
            c["wall.friction_angle"],
            c["backfill.fixed_wall_friction_angle"],
            B,
            c["backfill.surcharge"],
            pm,
            c["kp1_at_peak"] != 0.0,
        )

    # ------------------------------------------------------------------ vectorised
    def solve_many(
        self, columns: Mapping[str, ArrayLike], *, mode: str = "passive"
    ) -> dict[str, NDArray[Any]]:
        """Vectorised solve over columns of scene values (keys of ``scene_columns``).

        Optional columns default to the scene's defaults: ``soil.cohesion``,
        ``wall.adhesion`` 0, ``backfill.fixed_wall_adhesion`` = ``wall.adhesion``,
        ``kp1_at_peak`` 1. Raises ``InvalidInputError`` naming the first row that this
        mechanism does not treat (a batter, a slope, seismic loading, passive φ + δ >= 90).
        """
        if mode not in self.modes:
            raise MechanismNotApplicableError(
                self.name, f"treats active and passive pressure ({mode})"
            )
        c = {k: np.asarray(v, dtype=np.float64) for k, v in columns.items()}
        _check_columns(c, mode)
        zero = np.zeros(())
        cw = c.get("wall.adhesion", zero)
        sol = solve_wedge(
            c["wall.height"],
            c["soil.unit_weight"],
            c["soil.friction_angle"],
            c["wall.friction_angle"],
            c["backfill.fixed_wall_friction_angle"],
            c["backfill.width"],
            c["backfill.surcharge"],
            softening=(  # eq. 10, block by block in the kernel
                c["soil.softening.residual_friction_angle"],
                c["soil.softening.kappa"],
                c["wall.displacement"],
                c["peak_displacement"],
            ),
            cohesion=c.get("soil.cohesion", zero),
            adhesion=cw,
            fixed_adhesion=c.get("backfill.fixed_wall_adhesion", cw),
            kp1_at_peak=c.get("kp1_at_peak", np.ones(())),
            active=mode == "active",
        )
        out = {k: np.asarray(getattr(sol, k)) for k in _COLUMNS}
        # the names, as in solve()'s details (the kernel's codes index REGIMES)
        out["regime"] = np.take(_REGIME_NAMES, np.asarray(sol.regime, dtype=np.intp))
        return out

    def thrust_displacement_curve(
        self, scene: Scene, displacements: ArrayLike
    ) -> dict[str, NDArray[np.float64]]:
        """E(S) from S = 0 through the peak and softening: :func:`thrust_displacement_curve`."""
        return thrust_displacement_curve(scene, displacements)


#: the columns of ``NarrowWedge.solve_many`` (fields of the kernel's solution)
_COLUMNS = (
    "thrust",
    "thrust_gamma",
    "thrust_q",
    "thrust_c",
    "horizontal_thrust",
    "coefficient",
    "slip_angle",
    "tan_theta",
    "friction_angle",
    "wall_friction_angle",
    "regime",
    "intersection_depth",
    "weight",
    "fixed_wall_reaction",
    "critical_width",
    "coulomb_thrust",
    "crack_depth",
)


def with_depths(z: NDArray[np.float64], *extra: float) -> NDArray[np.float64]:
    """The sorted depths ``z`` with ``extra`` ones inserted where they are not already
    (``np.unique`` would import numpy.ma, 25 ms, on its first call)."""
    for x in extra:
        i = int(np.searchsorted(z, x))
        if i == len(z) or z[i] != x:
            z = np.insert(z, i, x)
    return z


def _on_contact_length(
    res: Result,
    crack_depth: float,
    thrust: float,
    linear_part: float,
    inclination: float,
    unit_weight: float,
) -> Result:
    """``res`` with the thrust ``thrust`` (>= 0) and its pressure on the wall's contact
    length [z0, H] below a tension crack: the weight part ``linear_part`` rises linearly
    from 0 at z0, the rest (surcharge, cohesion and adhesion parts) is uniform; where that
    would put a tension at z0 (the rest < 0), the whole thrust is distributed as a
    triangle from 0 at z0 (Rankine–Bell's profile). Zero thrust gives a zero profile."""
    H = float(res.pressure.depth[-1])
    z0 = crack_depth
    L = H - z0
    uniform = thrust - linear_part
    z = with_depths(res.pressure.depth, z0)
    zeta = np.maximum(z - z0, 0.0)
    on = z >= z0
    if thrust <= 0.0 or L <= 0.0:
        thrust, p, arm = 0.0, np.zeros_like(z), L / 3.0
    elif uniform < 0.0:
        p = np.where(on, 2.0 * thrust * zeta / (L * L), 0.0)
        arm = L / 3.0
    else:
        p = np.where(on, 2.0 * linear_part * zeta / (L * L) + uniform / L, 0.0)
        arm = (linear_part * L / 3.0 + uniform * L / 2.0) / thrust
    r = inclination * _RAD
    return replace(
        res,
        thrust=thrust,
        horizontal_thrust=thrust * math.cos(r),
        vertical_thrust=thrust * math.sin(r),
        coefficient=thrust / (0.5 * unit_weight * H * H),
        application_height=arm,
        pressure=PressureProfile(z, p, p * math.cos(r)),
    )


def _check_columns(c: Mapping[str, NDArray[np.float64]], mode: str) -> None:
    """Refuse (naming the first bad row) column values this mechanism does not treat."""
    paths = ("wall.batter", "backfill.slope", "seismic.kh", "seismic.kv")
    require_zero("narrow-wedge", c, paths)
    if mode != "passive":
        return
    phi = c["soil.friction_angle"]
    for path in ("wall.friction_angle", "backfill.fixed_wall_friction_angle"):
        d = np.atleast_1d(c[path])  # rows are named path[i] even for a scalar column
        check_elements(path, d, phi + d < 90.0, "φ + δ < 90 degrees for a passive wedge")


def _none_if_nan(x: float) -> float | None:
    return None if math.isnan(x) else x


def thrust_displacement_curve(
    scene: Scene, displacements: ArrayLike, *, failure_ratio: float = PRE_PEAK_FAILURE_RATIO
) -> dict[str, NDArray[np.float64]]:
    """E(S): thrust against wall displacement from S = 0 through the peak and softening.

    Passive or active (the scene's mode). Pre-peak (ours, not the paper's): a hyperbola
    pinned at the at-rest thrust E0 at S = 0 and at the limit thrust Ep at S = Sp
    (rising to a passive peak, falling to an active minimum),

        E(S) = E0 + (Ep − E0) ξ / ((1 − R_f) + R_f ξ),   ξ = S/Sp,

    the normalised hyperbolic load–displacement law of Duncan & Mokwa (2001) with
    failure ratio R_f = 0.85, here forced to reach Ep at Sp rather than
    asymptotically. E0 = K0 (½γH² + qH) with Jaky's K0 (horizontal). Post-peak
    (the paper's): the narrow wedge at the fixed slip plane with φ(S) of eq. 10.
    Returns columns ``displacement``, ``thrust``, ``horizontal_thrust``,
    ``friction_angle`` (φp before the peak, φ(S) after) and ``regime`` (its name, as in
    ``solve``'s details).
    """
    mech = NarrowWedge()
    ok = mech.applies(scene)
    if not ok:
        raise MechanismNotApplicableError(mech.name, ok.reason)
    sp = scene.peak_displacement
    if sp is None:
        raise MechanismNotApplicableError(
            mech.name, "a thrust–displacement curve needs [soil.softening] with the peak Sp"
        )
    if not 0.0 <= failure_ratio < 1.0:
        raise InvalidInputError("failure_ratio", failure_ratio, "0 <= R_f < 1")
    S = np.asarray(displacements, dtype=np.float64)
    if S.ndim != 1 or not np.all(np.isfinite(S)) or np.any(S < 0):
        raise InvalidInputError("displacements", "array", "finite values >= 0 [m]")
    cols = scene_columns(scene)
    cols["wall.displacement"] = S  # type: ignore[assignment]
    out = mech.solve_many(cols, mode=scene.mode)
    H, g, q = scene.wall.height, scene.soil.unit_weight, scene.backfill.surcharge
    k0 = float(jaky_k0(scene.soil.friction_angle))
    e0 = k0 * (0.5 * g * H * H + q * H)
    peak = mech.solve_many(
        scene_columns(scene.with_values({"wall.displacement": 0.0})), mode=scene.mode
    )
    ep, eph = float(peak["thrust"]), float(peak["horizontal_thrust"])
    xi = np.minimum(S / sp, 1.0)
    shape = xi / ((1.0 - failure_ratio) + failure_ratio * xi)
    pre = sp > S
    thrust = np.where(pre, e0 + (ep - e0) * shape, out["thrust"])
    horiz = np.where(pre, e0 + (eph - e0) * shape, out["horizontal_thrust"])
    return {
        "displacement": S,
        "thrust": thrust,
        "horizontal_thrust": horiz,
        # pre-peak: φp, the angle of the limit state the branch rises to
        "friction_angle": np.where(pre, scene.soil.friction_angle, out["friction_angle"]),
        "regime": out["regime"],
    }


@hookimpl
def ep_register_mechanisms(register: Callable[[type[FailureMechanism]], None]) -> None:
    register(NarrowWedge)
