"""Vectorised kernel of the narrow-backfill wedge (numpy only, no Python loops).

Derivation (docs/theory/narrow-wedge.md). A plane slip surface leaves the heel of the
moving wall at θ to the horizontal; with t = tan θ it meets the fixed wall (distance B)
at depth h = H − B t while B t < H. The sliding body ABCD (a trapezoid) carries its
weight W, the wall reaction E (inclined at δ), the fixed-wall reaction E1 (inclined at
δ1) and the reaction R on the slip plane (inclined at φ to its normal).

Passive (the wedge rises; friction on the soil acts downwards): the paper's eqs. 4–5

    E cos δ − R sin(θ+φ) = E1 cos δ1,       W + E sin δ + E1 sin δ1 = R cos(θ+φ)

give, eliminating R (paper eq. 8, "passive", from eqs. 4 and 5):

    E cos(θ+φ+δ) = W sin(θ+φ) + E1 cos(θ+φ−δ1).

With W = γBH − ½γB² t + qB (eq. 6 plus a surcharge q on the surface) and
E1 = Kp1 (½γh² + q h) (eq. 7 with Coulomb's Kp1 = Kp(φ, δ1) for a vertical wall and
level ground, plus the surcharge), dividing by cos θ:

    E(t) = γ N(t) / (c − s t),  c = cos(φ+δ), s = sin(φ+δ),

where N(t) = n0 + n1 t + n2 t² + n3 t³ is a cubic (cohesion c on the plane, adhesions
c_w and c_w1 on the walls and the fixed wall's cohesion part Kc1 c h add terms of degree
<= 2). Once B t >= H the plane reaches the surface first and the body is Coulomb's
triangle: E(t) = (½γH² + qH)(sin φ + t cos φ) / (t (c − s t)). The thrust is the minimum
over both families for θ in [0, 90° − φ − δ). dE/dt = 0 on the trapezoid family is the
cubic

    −2 s n3 t³ + (3 c n3 − s n2) t² + 2 c n2 t + (c n1 + s n0) = 0,

solved in closed form (then polished by Newton steps); on the triangle family the
stationary point is Coulomb's critical plane, tan θc = [−sin φ s + √(sin φ s cos δ)] /
(cos φ s). The global minimum is the least of: the trapezoid's stationary points in
(0, min(H/B, t_max)), its limit at t → 0, the kink t = H/B, and Coulomb's θc if it lies
in the triangle family (tan θc >= H/B).

Active (the wedge falls and leaves the fixed wall: E1 = 0): the same equilibrium with
φ, δ, c, c_w of the other sign, E cos(θ−φ−δ) = (W − C_w) sin(θ−φ) − c L cos φ, maximised
over θ in (φ, 90°); with a tension crack of depth z0 the wall's contact and the plane stop
at z0. N(t) is then a quadratic and dE/dt = 0 a quadratic equation on both families.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from earthpressure.friction import friction_angle_at_displacement

F64 = NDArray[np.float64]
#: a field of a :class:`WedgeSolution`: an array from :func:`solve_wedge`, a float from
#: :func:`solve_wedge_scalar`
Num = F64 | float
_RAD = np.pi / 180.0
#: friction angles below this many radians (e.g. subnormal degrees) are taken as it:
#: every quantity is continuous in φ there to machine precision.
_TINY = 1e-150

#: regime codes
TRAPEZOID, TRIANGLE, KINK = 0, 1, 2
REGIMES = ("trapezoid", "triangle", "kink")


def coulomb_kp_level(
    phi: F64,
    delta: F64,
    cos_sum: F64 | None = None,
    sin_phi: F64 | None = None,
    sin_sum: F64 | None = None,
) -> F64:
    """Coulomb Kp for a vertical wall and level ground (radians in).

    Kp = cos²φ / [cos δ (1 − √r)²], r = sin(φ+δ) sin φ / cos δ; since
    1 − r = cos(φ+δ) cos φ / cos δ this is Kp = cos δ (1 + √r)² / cos²(φ+δ), which
    keeps full accuracy as φ + δ → 90°. ``cos_sum`` may pass cos(φ+δ) computed more
    accurately by the caller (from degrees), ``sin_phi`` sin φ and ``sin_sum`` sin(φ+δ)
    already computed.
    """
    cd = np.cos(delta)
    sp = np.sin(phi) if sin_phi is None else sin_phi
    ss = np.sin(phi + delta) if sin_sum is None else sin_sum
    root = np.sqrt(ss * sp / cd)
    cs = np.cos(phi + delta) if cos_sum is None else cos_sum
    return cd * (1.0 + root) ** 2 / (cs * cs)


def coulomb_tan_critical(
    phi: F64,
    delta: F64,
    sin_phi: F64 | None = None,
    cos_phi: F64 | None = None,
    sin_sum: F64 | None = None,
    cos_delta: F64 | None = None,
) -> F64:
    """tan θc of Coulomb's passive critical plane (vertical wall, level ground).

    tan θc = [−sin φ s + √(sin φ s cos δ)]/(cos φ s), s = sin(φ+δ), rationalised as
    sin φ (cos δ − sin φ s) / (cos φ (sin φ s + √(sin φ s cos δ))): no cancellation.
    sin φ·s does not underflow as φ >= _TINY = 1e-150 rad (θc → 45° − φ/2 as φ → 0).
    Already computed sin φ, cos φ, sin(φ+δ), cos δ may be passed in.
    """
    s = np.sin(phi + delta) if sin_sum is None else sin_sum
    sp = np.sin(phi) if sin_phi is None else sin_phi
    cp = np.cos(phi) if cos_phi is None else cos_phi
    cd = np.cos(delta) if cos_delta is None else cos_delta
    sps = sp * s
    return sp * (cd - sps) / (cp * (sps + np.sqrt(sps * cd)))


def _quadratic_roots(a2: F64, a1: F64, a0: F64) -> tuple[F64, F64]:
    """Real roots of a2 t² + a1 t + a0 (NaN where absent), cancellation-free."""
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = a1 * a1 - 4.0 * a2 * a0
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        qd = -0.5 * (a1 + np.copysign(sq, a1))
        r1 = np.where(a2 != 0, qd / a2, np.where(a1 != 0, -a0 / a1, np.nan))
        r2 = np.where(qd != 0, a0 / qd, np.nan)
    return r1, r2


def _gather(a: F64 | float, idx: NDArray[np.intp], shape: tuple[int, ...]) -> F64 | float:
    """The values of ``a`` (broadcast to ``shape``) at the flat indices ``idx``."""
    if isinstance(a, float) or a.ndim == 0:
        return a
    if a.shape == shape and len(shape) == 1:  # a block's column
        return a[idx]
    return np.broadcast_to(a, shape).reshape(-1)[idx]


def on_rows(
    mask: NDArray[np.bool_] | bool,
    fn: Callable[..., F64],
    args: Sequence[F64 | float],
    fill: float = 0.0,
) -> F64:
    """``fn(*args)``, a term that only some scenes have (cohesion): ``fn`` must be
    element-wise, defined on every row and equal to ``fill`` where ``mask`` does not hold.
    Where the mask holds on at most half of the rows, ``fn`` is evaluated on those rows
    only (gathered), else on all of them: the same bits either way."""
    shape = np.broadcast(mask, *args).shape
    m = np.broadcast_to(mask, shape).reshape(-1)
    count = int(np.count_nonzero(m))
    if 2 * count > m.size:  # gathering would cost more than it saves
        return np.asarray(fn(*args), dtype=np.float64)
    out = np.full(shape, fill)
    if count:
        idx = np.flatnonzero(m)
        sub = [_gather(a, idx, shape) for a in args]
        out.reshape(-1)[idx] = fn(*sub)
    return out


def _cubic_minima(a3: F64, a2: F64, a1: F64, a0: F64, scale: F64) -> tuple[F64, F64]:
    """The real roots of P(t) = a3 t³ + a2 t² + a1 t + a0 (a3 >= 0) where P turns from
    negative to positive, i.e. where E(t) (dE/dt ∝ P) can have a local minimum.

    With three real roots those are the smallest and the largest (the middle one is a
    maximum of E); with one real root, that root. Where the cubic term is negligible
    on the interval of interest (|a3| scale³ below 1e-9 of the other terms, e.g.
    δ1 → φ), both roots of the quadratic are returned. NaN marks "no candidate"; the
    caller polishes the candidates with a Newton step on the full cubic.
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # (products, not ** 3: numpy's float power is ten times slower than multiplying)
        others = (np.abs(a2) * scale + np.abs(a1)) * scale + np.abs(a0)
        small = np.abs(a3) * scale * scale * scale <= 1e-9 * others
        a3s = np.where(small | (a3 == 0), 1.0, a3)
        b, c, d = a2 / a3s, a1 / a3s, a0 / a3s
        # (x / −3.0 and x * −0.5 round the same real numbers as −x / 3.0 and −x / 2.0: the
        # same bits, one pass fewer each)
        shift = b / -3.0  # t = y + shift removes the quadratic term
        p = c - b * b / 3.0
        q = (2.0 / 27.0) * b * b * b - b * c / 3.0 + d
        p3 = p / 3.0
        disc = 0.25 * q * q + p3 * p3 * p3
        three = disc <= 0
        # one real root (disc > 0): u = cbrt(−q/2 − sign(q)√disc), y = u − p/(3u)
        u = np.cbrt(q * -0.5 - np.copysign(np.sqrt(np.maximum(disc, 0.0)), q))
        y1 = np.where(u != 0, u - p / (3.0 * u), 0.0)
        # three real roots (disc <= 0): y = m cos(ang − 2πk/3); k = 0 largest, k = 2 smallest
        pm = np.minimum(p, 0.0)
        m = 2.0 * np.sqrt(pm / -3.0)
        arg = np.where(pm < 0, 3.0 * q / (pm * m), 0.0)
        ang = np.arccos(np.clip(arg, -1.0, 1.0)) / 3.0
        # libm's cosine (6–8 ns a value, not vectorised) only on the rows with three real
        # roots where they are few (2 % of a width × displacement sweep, 60 % of random
        # scenes); it is evaluated value by value, so the bits are those of a full call
        c_hi, c_lo = ang, ang - 4.0 * np.pi / 3.0
        if 2 * np.count_nonzero(three) < np.size(three):
            c_hi = np.cos(c_hi, out=np.zeros(np.shape(c_hi)), where=three)
            c_lo = np.cos(c_lo, out=np.zeros(np.shape(c_lo)), where=three)
        else:
            c_hi, c_lo = np.cos(c_hi), np.cos(c_lo)
        r_hi = np.where(three, m * c_hi, y1) + shift
        r_lo = np.where(three, m * c_lo + shift, np.nan)
    if not np.any(small):
        return r_hi, r_lo
    # the quadratic's roots where the cubic term is negligible (rare: a few per thousand),
    # computed on those rows only (element-wise: the same values as on all of them)
    idx = np.flatnonzero(np.broadcast_to(small, np.shape(r_hi)))
    q1, q2 = _quadratic_roots(*(np.broadcast_to(x, np.shape(r_hi)).ravel()[idx]
                                for x in (a2, a1, a0)))  # fmt: skip
    r_hi, r_lo = np.array(r_hi, dtype=np.float64), np.array(r_lo, dtype=np.float64)
    r_hi.ravel()[idx] = q1
    r_lo.ravel()[idx] = q2
    return r_hi, r_lo


@dataclass(frozen=True, slots=True)
class WedgeSolution:
    """The critical wedge: arrays of the inputs' broadcast shape (floats from
    :func:`solve_wedge_scalar`)."""

    thrust: Num  # E [kN/m], inclined at δ (mobilised) to the wall normal; >= 0
    thrust_gamma: Num  # part of E due to the weight (triangular pressure)
    thrust_q: Num  # part due to the surcharge (uniform pressure)
    tan_theta: Num  # t = tan θ of the slip plane (found with φ at the peak)
    regime: NDArray[np.int64] | int  # TRAPEZOID, TRIANGLE or KINK
    weight: Num  # W incl. surcharge load on the wedge [kN/m]
    fixed_wall_reaction: Num  # E1 [kN/m] (0 in active mode: the wedge leaves the fixed wall)
    intersection_depth: Num  # depth H − B tanθ of the plane at the fixed wall [m]; NaN if none
    critical_width: Num  # reach of the c–φ Coulomb wedge at the surface [m]
    coulomb_thrust: Num  # Coulomb's (c–φ) thrust with the same φ, δ, c, c_w [kN/m]
    friction_angle: Num  # φ mobilised in E [deg]
    wall_friction_angle: Num  # δ mobilised [deg]
    thrust_c: Num  # part due to cohesion and adhesion (< 0 in active mode)
    crack_depth: Num  # depth of the tension crack z0 [m] (0 in passive mode)
    # filled by solve_wedge (not by solve_wedge_scalar, where they stay NaN):
    horizontal_thrust: Num = math.nan  # E cos δ (mobilised)
    coefficient: Num = math.nan  # E / (½γH²)
    slip_angle: Num = math.nan  # θ [deg]


def cohesion_coefficient(
    sin_phi: F64, cos_phi: F64, cos_sum: F64, sin_sum: F64, ratio: F64, *, passive: bool
) -> F64:
    """Kc of Coulomb's planar wedge on a vertical wall of height h, level ground: the part of
    the thrust (inclined at δ) due to a cohesion c on the plane and an adhesion c_w = ratio·c
    on the wall is ±Kc·c·h, extremised on its own (minimised in passive mode, maximised in
    active mode; Kc >= 0 is its magnitude). ``cos_sum``, ``sin_sum`` are cos(φ+δ), sin(φ+δ).

    With t = tan θ that part is c h [α/t + β + γ' t]/(C − S t) (passive) or
    c h [−α/t + β − γ' t]/(C + S t) (active), α = cos φ, β = r sin φ, γ' = (1 + r) cos φ;
    its stationary points solve (βS + γ'C) t² ± 2αS t − αC = 0. For δ = c_w = 0 this gives
    Rankine–Bell's Kc = 2√K (docs/theory/narrow-wedge.md).
    """
    a = cos_phi
    b = ratio * sin_phi
    g = (1.0 + ratio) * cos_phi
    C, S = cos_sum, sin_sum
    a2 = b * S + g * C
    with np.errstate(invalid="ignore"):  # no real root (NaN): the ends decide
        root = np.sqrt(a * a * S * S + a * C * a2)
    if passive:
        t = a * C / (a * S + root)  # the positive root, cancellation-free
        return (a / t + b + g * t) / (C - S * t)
    qd = a * S + root
    with np.errstate(divide="ignore", invalid="ignore"):
        r1 = np.where(a2 > 0, qd / a2, np.inf)
        r2 = -a * C / qd
        lo = sin_phi / cos_phi  # θ >= φ: the weight drives an active wedge
        # the ends: at θ = φ the part is −cos φ/(sin φ cos δ) whatever the adhesion
        # (cos δ = C cos φ + S sin φ), at θ → 90° it tends to −γ'/S; the supremum is one of
        # them where no stationary point lies above φ
        best = np.maximum(-cos_phi / (sin_phi * (C * cos_phi + S * sin_phi)), -g / S)
        best = np.broadcast_to(
            best, np.broadcast_shapes(np.shape(r1), np.shape(r2), np.shape(best))
        )
        for r in (r1, r2):
            ok = (r > lo) & np.isfinite(r)
            rr = np.where(ok, r, 1.0)
            f = (-a / rr + b - g * rr) / (C + S * rr)
            best = np.where(ok & (f > best), f, best)
    return -best


def coulomb_ka_level(phi: F64, delta: F64, sin_phi: F64, cos_phi: F64, sin_sum: F64) -> F64:
    """Coulomb Ka for a vertical wall and level ground (radians in):
    Ka = cos²φ / [cos δ (1 + √(sin(φ+δ) sin φ / cos δ))²] (no cancellation)."""
    cd = np.cos(delta)
    return cos_phi * cos_phi / (cd * (1.0 + np.sqrt(sin_sum * sin_phi / cd)) ** 2)


#: Arrays longer than this are solved in blocks of this size, spread over ``threads``
#: worker threads (numpy releases the GIL during each ufunc loop). Measured on the idle
#: two-core machine (2026-12-16, 10⁶ scenes, every kernel): blocks of 32768 give 2–12 %
#: more scenes per CPU-second than 8192 on one thread, and two threads do 1.1–1.3x the
#: scenes of one (a width sweep 0.94x), where with 8192 (loops of ~4 µs between GIL
#: hand-overs) two threads did no more than one; 2048 and 4096 are slower still.
BLOCK = 32768


def _default_threads() -> int:
    env = os.environ.get("EARTHPRESSURE_THREADS")
    if env:
        try:
            return max(1, int(env))
        except ValueError:
            pass
    return min(2, os.cpu_count() or 1)


def solve_wedge(
    height: ArrayLike,
    unit_weight: ArrayLike,
    phi_deg: ArrayLike,
    delta_deg: ArrayLike,
    delta1_deg: ArrayLike,
    width: ArrayLike,
    surcharge: ArrayLike,
    phi_mob_deg: ArrayLike | None = None,
    *,
    softening: tuple[ArrayLike, ArrayLike, ArrayLike, ArrayLike] | None = None,
    cohesion: ArrayLike = 0.0,
    adhesion: ArrayLike = 0.0,
    fixed_adhesion: ArrayLike = 0.0,
    kp1_at_peak: ArrayLike = True,
    active: bool = False,
    threads: int | None = None,
) -> WedgeSolution:
    """Critical narrow-backfill wedge for arrays of scenes (broadcast together).

    ``phi_deg`` is the peak angle that fixes the slip plane (and the crack depth);
    ``phi_mob_deg`` (default: the same) is the mobilised angle with which the thrust is
    evaluated on that plane (paper section 3.3). The wall friction angle is capped at the
    mobilised φ. ``softening`` = (φr, κ, S, Sp) instead gives it by eq. 10,
    φ(S) = φp − (φp − φr)(1 − exp[−κ((S − Sp)/B)²]) for S > Sp, evaluated block by block
    (:func:`earthpressure.friction.friction_angle_at_displacement`). Passive mode: the fixed
    wall's reaction is Coulomb's passive thrust on the
    height above the intersection, Kp1 at φp where ``kp1_at_peak`` (the default) and at the
    mobilised φ (δ1 capped at it) elsewhere. Active mode (``active=True``): the wedge leaves
    the fixed wall, whose reaction is 0 (δ1 and c_w1 do not enter), and the thrust is the
    maximum over θ, at least 0. ``cohesion`` c on the slip plane, ``adhesion`` c_w on the
    moving wall and ``fixed_adhesion`` c_w1 on the fixed wall [kPa] (c_w, c_w1 <= c).
    ``width`` may be ``inf`` (semi-infinite backfill). Inputs are assumed validated
    (see ``NarrowWedge.applies``). Results do not depend on ``threads`` (default
    ``$EARTHPRESSURE_THREADS`` or min(2, cores)): the computation is element-wise.
    """
    if softening is not None and phi_mob_deg is not None:
        raise ValueError("give phi_mob_deg or softening, not both")
    arrs = [
        np.asarray(x, dtype=np.float64)
        for x in (
            height,
            unit_weight,
            phi_deg,
            delta_deg,
            delta1_deg,
            width,
            surcharge,
            phi_deg if phi_mob_deg is None else phi_mob_deg,
            cohesion,
            adhesion,
            fixed_adhesion,
            kp1_at_peak,
            *(() if softening is None else softening),
        )
    ]
    shape = np.broadcast_shapes(*(a.shape for a in arrs))
    soft = softening is not None and bool(np.any(arrs[14] > arrs[15]))  # a row past its peak
    same = not soft and (phi_mob_deg is None or bool(np.array_equal(arrs[7], arrs[2])))
    # (c_w1 does not enter in active mode: the wedge leaves the fixed wall)
    cohesive = bool(
        np.any(arrs[8] != 0.0) or np.any(arrs[9] != 0.0) or (not active and np.any(arrs[10] != 0.0))
    )
    finite = bool(np.all(np.isfinite(arrs[5])))  # no row without a fixed wall
    kernel: Callable[..., WedgeSolution] = _solve_block_active if active else _solve_block

    def block(a: list[F64], shp: tuple[int, ...]) -> WedgeSolution:
        """The block's solution with the derived columns (E/(½γH²), θ; the kernel gives
        E cos δ with the cos δ it has)."""
        same_here = same
        if soft:  # eq. 10 on this block
            a[7] = friction_angle_at_displacement(a[2], a[12], a[13], a[14], a[15], a[5])
            same_here = bool(np.array_equal(a[7], a[2]))
        sol = kernel(*a[:12], same_here, cohesive, finite, shp)
        H, g = a[0], a[1]
        return replace(
            sol,
            coefficient=sol.thrust / (0.5 * g * H * H),
            slip_angle=np.arctan(sol.tan_theta) / _RAD,
        )

    fields = WedgeSolution.__dataclass_fields__

    def as_dict(a: list[F64], shp: tuple[int, ...]) -> dict[str, Num]:
        sol = block(a, shp)
        return {f: getattr(sol, f) for f in fields}

    out = in_blocks(
        as_dict,
        arrs,
        shape,
        dtypes={"regime": np.int64},
        threads=threads,
    )
    return WedgeSolution(**out)


def _is_plus_zero(v: ArrayLike) -> bool:
    """Whether ``v`` is the one value +0.0 (a 0-d result of a block)."""
    if np.ndim(v) != 0:
        return False
    x = float(np.asarray(v))
    return x == 0.0 and math.copysign(1.0, x) > 0


def in_blocks(
    fn: Callable[[list[F64], tuple[int, ...]], Mapping[str, ArrayLike]],
    arrs: Sequence[F64],
    shape: tuple[int, ...],
    *,
    dtypes: Mapping[str, type] | None = None,
    threads: int | None = None,
) -> dict[str, NDArray[Any]]:
    """Element-wise ``fn(arrays, block_shape) -> {name: values}`` over arrays broadcast to
    ``shape``, in blocks of :data:`BLOCK` spread over ``threads`` threads, each result
    written straight into full-size output arrays (float64 unless ``dtypes`` says
    otherwise). Inputs that are one value for every scene stay scalars (their
    trigonometry is done once per block). Results do not depend on the blocking."""
    n = math.prod(shape)
    if n <= 2 * BLOCK:
        res = fn(list(arrs), shape)
        return {k: np.array(np.broadcast_to(v, shape)) for k, v in res.items()}
    flat = [a.reshape(()) if a.size == 1 else np.broadcast_to(a, shape).reshape(-1) for a in arrs]
    first = fn([a if a.ndim == 0 else a[:BLOCK] for a in flat], (BLOCK,))
    types = dtypes or {}
    # a column that is +0 for the first block (no cohesion, no crack) is allocated zeroed
    # (calloc: its pages are mapped only if a block writes another value), others empty
    zeros = {k for k, v in first.items() if _is_plus_zero(v)}
    out: dict[str, NDArray[Any]] = {
        k: (np.zeros if k in zeros else np.empty)(n, dtype=types.get(k, np.float64)) for k in first
    }

    def store(res: Mapping[str, ArrayLike], sl: slice) -> None:
        for k, v in res.items():  # scalars broadcast
            if k not in zeros or not _is_plus_zero(v):
                out[k][sl] = v

    store(first, slice(0, BLOCK))

    def run(i: int) -> None:
        sl = slice(i, i + BLOCK)
        store(fn([a if a.ndim == 0 else a[sl] for a in flat], (min(BLOCK, n - i),)), sl)

    starts = range(BLOCK, n, BLOCK)
    nthreads = threads or _default_threads()
    if nthreads > 1:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(nthreads) as ex:
            list(ex.map(run, starts))
    else:
        for i in starts:
            run(i)
    return {k: v if v.shape == shape else v.reshape(shape) for k, v in out.items()}


def _kc1(Cc: F64, coh: F64, cw1: F64, sp: F64, cp: F64, c_sum1: F64, s_sum1: F64) -> F64:
    """Kpc1·c/γ of the fixed wall (Coulomb's passive c–φ wedge by superposition); 0 where
    c = 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        r1 = np.where(coh > 0, cw1 / coh, 0.0)
    return Cc * cohesion_coefficient(sp, cp, c_sum1, s_sum1, r1, passive=True)


def _solve_block(
    H: F64,
    g: F64,
    ph: F64,
    d: F64,
    d1: F64,
    B: F64,
    q: F64,
    pm_deg: F64,
    coh: F64,
    cw: F64,
    cw1: F64,
    kp1_peak: F64,
    same: bool,
    cohesive: bool,
    all_finite: bool,
    shape: tuple[int, ...],
) -> WedgeSolution:
    """One block of passive scenes; inputs broadcast against each other (scalars stay
    scalars). With ``cohesive`` False the cohesion and adhesion columns are all 0 and
    their terms are skipped; with it True they are added to the same expressions (so a
    row with c = 0 gives the same bits either way). ``all_finite``: every width is
    finite (the guards for B = inf are skipped; same bits)."""
    phi = np.maximum(ph * _RAD, _TINY)
    de = d * _RAD
    de1 = d1 * _RAD
    Q = q / g
    finite: NDArray[np.bool_] | bool
    if all_finite:
        finite, Bs = True, B
        tk = H / B  # kink: plane through the fixed wall's top
    else:
        finite = np.isfinite(B)
        Bs = np.where(finite, B, 1.0)
        tk = np.where(finite, H / Bs, 0.0)
    sp, cp = np.sin(phi), np.cos(phi)
    # cos(φ+δ), cos(φ+δ1) as sines of the complements in degrees: accurate to the last
    # digit when φ + δ → 90° (the thrust ∝ 1/cos(φ+δ+θ) is ill-conditioned only there)
    c, s = np.sin((90.0 - ph - d) * _RAD), np.sin(phi + de)
    tmax = c / s
    c_sum1 = np.sin((90.0 - ph - d1) * _RAD)
    s_sum1 = np.sin(phi + de1)
    kp1 = coulomb_kp_level(phi, de1, c_sum1, sp, s_sum1)
    c1, s1 = np.cos(phi - de1), np.sin(phi - de1)
    HH = 0.5 * H * H
    QH = Q * H
    HQ = HH + QH  # (½H² + qH/γ): the triangle's load
    if cohesive:
        Cc, Cw, Cw1 = coh / g, cw / g, cw1 / g  # per unit weight [m]
        # the fixed wall's cohesion part, Coulomb's c–φ passive wedge by superposition
        # (0 where c = 0: evaluated on the cohesive rows only)
        KC1 = on_rows(coh > 0, _kc1, (Cc, coh, cw1, sp, cp, c_sum1, s_sum1))

    # ---- triangle family: Coulomb's critical plane, or the kink if it is cut off
    cd = np.cos(de)
    tc = coulomb_tan_critical(phi, de, sp, cp, s, cd)
    if cohesive:
        # c–φ: α/t + β + γ't over (c − s t); stationary at (βs + γ'c)t² + 2αs t − αc = 0
        al = HQ * sp + Cc * cp * H
        be = HQ * cp + Cw * H * sp
        ga = (Cw + Cc) * cp * H
        tcc = al * c / (al * s + np.sqrt(al * al * s * s + al * c * (be * s + ga * c)))
        tc = np.where(Cc > 0, tcc, tc)
    t_tri = np.maximum(tc, tk)
    gHQ = g * HQ
    with np.errstate(divide="ignore", invalid="ignore"):
        if cohesive:
            e_tri = np.where(
                t_tri < tmax, g * (al / t_tri + be + ga * t_tri) / (c - s * t_tri), np.inf
            )
        else:
            e_tri = np.where(
                t_tri < tmax,
                gHQ * (sp + t_tri * cp) / (t_tri * (c - s * t_tri)),
                np.inf,
            )

    # ---- trapezoid family on [0, min(tk, tmax)): stationary points of E(t)
    hi = np.minimum(tk, tmax)
    BH = Bs * H
    BB = 0.5 * Bs * Bs
    QK = Q * kp1
    QB = Q * Bs
    HB1 = H * s1 + Bs * c1
    n0 = BH * sp + kp1 * HH * c1 + QB * sp + QK * H * c1
    n1 = BH * cp - BB * sp - kp1 * (HH * s1 + BH * c1) + QB * cp - QK * HB1
    n2 = -BB * cp + kp1 * (BH * s1 + BB * c1) + QK * Bs * s1
    n3 = -kp1 * BB * s1
    if cohesive:
        # wall adhesions (c_w H + c_w1 h)(sin φ + t cos φ), the fixed wall's cohesion part
        # KC1 h (c1 − s1 t) and the plane's cohesion c B cos φ (1 + t²)
        v0 = (Cw + Cw1) * H
        n0 = n0 + (v0 * sp + KC1 * H * c1 + Cc * cp * Bs)
        n1 = n1 + (v0 * cp - Cw1 * Bs * sp - KC1 * HB1)
        n2 = n2 + (-Cw1 * Bs * cp + KC1 * Bs * s1 + Cc * cp * Bs)
    a3 = -2.0 * s * n3
    a2 = 3.0 * c * n3 - s * n2
    a1 = 2.0 * c * n2
    a0 = c * n1 + s * n0
    best_e = g * n0 / c if all_finite else np.where(finite, g * n0 / c, np.inf)  # θ → 0
    best_t = np.zeros(shape)
    a3_3, a2_2 = 3.0 * a3, 2.0 * a2  # P'(t) = (3 a3 t + 2 a2) t + a1
    for r in _cubic_minima(a3, a2, a1, a0, hi):
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            f = ((a3 * r + a2) * r + a1) * r + a0  # one Newton step on P
            fp = (a3_3 * r + a2_2) * r + a1
            r = r - np.divide(f, fp, out=np.zeros(np.shape(f)), where=fp != 0)
            # E at the candidate (any value where it is not a candidate: not selected)
            e_r = g * (((n3 * r + n2) * r + n1) * r + n0) / (c - s * r)
        better = (r > 0) & (r < hi) & (e_r < best_e)  # False for NaN
        if not all_finite:
            better &= finite
        best_e = np.where(better, e_r, best_e)
        best_t = np.where(better, r, best_t)
    # the triangle family is attained at t_tri (>= tk); at tk both families coincide
    use_tri = e_tri <= best_e
    t_star = np.where(use_tri, t_tri, best_t)
    regime = use_tri * (TRIANGLE + (tc < tk).astype(np.int64))  # TRIANGLE = 1, KINK = 2
    with np.errstate(divide="ignore"):
        crit_width = H / tc
        coulomb = gHQ * (sp + tc * cp) / (tc * (c - s * tc))
        if cohesive:
            coulomb = np.where(Cc > 0, g * (al / tc + be + ga * tc) / (c - s * tc), coulomb)

    # ---- the thrust on the critical plane with the mobilised friction angle
    kc1m: F64 | float = KC1 if cohesive else 0.0
    if same:
        dm_deg, pm_deg = d, ph
        spm, cpm, cm, sm, kp1m, c1m, s1m, cdm = sp, cp, c, s, kp1, c1, s1, cd
    else:
        dm_deg = np.minimum(d, pm_deg)
        d1m_deg = np.minimum(d1, pm_deg)
        pm, dm, d1m = np.maximum(pm_deg * _RAD, _TINY), dm_deg * _RAD, d1m_deg * _RAD
        spm, cpm = np.sin(pm), np.cos(pm)
        cdm = np.cos(dm)
        cm, sm = np.sin((90.0 - pm_deg - dm_deg) * _RAD), np.sin(pm + dm)
        at_peak = kp1_peak != 0.0
        if np.any(at_peak):
            # Kp1 kept at φp (δ1 not capped); the plane's φ in cos(θ + φ − δ1) is φ(S)
            c1p, s1p = np.cos(pm - de1), np.sin(pm - de1)
        if np.all(at_peak):
            kp1m, c1m, s1m = kp1, c1p, s1p
        else:  # Kp1 at φ(S), δ1 capped at it
            c_sum1m = np.sin((90.0 - pm_deg - d1m_deg) * _RAD)
            s_sum1m = np.sin(pm + d1m)
            kp1m = coulomb_kp_level(pm, d1m, c_sum1m, spm, s_sum1m)
            c1m, s1m = np.cos(pm - d1m), np.sin(pm - d1m)
            if cohesive:
                kc1m = on_rows(coh > 0, _kc1, (Cc, coh, cw1, spm, cpm, c_sum1m, s_sum1m))
            if np.any(at_peak):
                kp1m = np.where(at_peak, kp1, kp1m)
                c1m = np.where(at_peak, c1p, c1m)
                s1m = np.where(at_peak, s1p, s1m)
                if cohesive:
                    kc1m = np.where(at_peak, KC1, kc1m)
    trap = regime == TRAPEZOID
    tt = t_star * trap  # t_star is finite and >= 0: exactly np.where(trap, t_star, 0.0)
    # (N_γ, N_q)(t) of the trapezoid family (E = γ N / (c − s t)) at tt
    h_t = H - Bs * tt  # the plane's depth at the fixed wall
    w_t = BH - BB * tt  # the trapezoid's area / B
    d_t = spm + tt * cpm  # ∝ sin(θ + φ)
    f_t = c1m - s1m * tt  # ∝ cos(θ + φ − δ1)
    ng = w_t * d_t + 0.5 * kp1m * h_t * h_t * f_t
    nq = Q * (Bs * d_t + kp1m * h_t * f_t)
    ts = np.where(trap, 1.0, t_star)
    with np.errstate(divide="ignore", invalid="ignore"):  # (the branch not selected)
        inv_trap = g / (cm - sm * tt)
        f_tri = g * (spm + ts * cpm) / (ts * (cm - sm * ts))
        e_g = np.where(trap, ng * inv_trap, HH * f_tri)
        e_q = np.where(trap, nq * inv_trap, QH * f_tri)
    h = np.where(trap, h_t, 0.0)
    with np.errstate(divide="ignore"):
        weight = np.where(trap, g * w_t + q * Bs, (g * HH + q * H) / ts)
    e1 = kp1m * (0.5 * g * h * h + q * h)  # h = 0 off the trapezoid family
    thrust = e_g + e_q
    e_c: F64 | float = 0.0
    if cohesive:
        nc_trap = (Cw * H + Cw1 * h) * d_t + kc1m * h * f_t
        nc_trap = nc_trap + Cc * cpm * Bs * (1.0 + tt * tt)
        with np.errstate(divide="ignore", invalid="ignore"):
            nc_tri = (Cc * cpm * H * (1.0 + ts * ts) / ts + Cw * H * (spm + ts * cpm)) / (
                cm - sm * ts
            )
        e_c = np.where(trap, nc_trap * inv_trap, g * nc_tri)
        thrust = thrust + e_c
        e1 = e1 + np.where(trap, g * kc1m * h, 0.0)
    return WedgeSolution(
        thrust=thrust,
        horizontal_thrust=thrust * cdm,
        thrust_gamma=e_g,
        thrust_q=e_q,
        tan_theta=t_star,
        regime=regime,
        weight=weight,
        fixed_wall_reaction=e1,
        intersection_depth=np.where(trap, h_t, np.nan),
        critical_width=crit_width,
        coulomb_thrust=coulomb,
        friction_angle=np.asarray(pm_deg, dtype=np.float64),
        wall_friction_angle=np.asarray(dm_deg, dtype=np.float64),
        thrust_c=np.asarray(e_c, dtype=np.float64),
        crack_depth=np.zeros(()),
    )


def active_crack_depth(
    H: F64, g: F64, q: F64, coh: F64, cw: F64, sp: F64, cp: F64, phi: F64, de: F64, C: F64, S: F64
) -> F64:
    """Depth z0 of the tension crack in active mode: where Coulomb's active pressure by
    superposition, Ka (γz + q) − Kc c, vanishes (Rankine–Bell's z0 = (2c/√Ka − q)/γ for
    δ = c_w = 0), clipped to [0, H]."""
    ka = coulomb_ka_level(phi, de, sp, cp, S)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(coh > 0, cw / coh, 0.0)
    kc = cohesion_coefficient(sp, cp, C, S, r, passive=False)
    z0 = (coh * kc / ka - q) / g
    return np.clip(np.where(coh > 0, z0, 0.0), 0.0, H)


def _solve_block_active(
    H: F64,
    g: F64,
    ph: F64,
    d: F64,
    d1: F64,
    B: F64,
    q: F64,
    pm_deg: F64,
    coh: F64,
    cw: F64,
    cw1: F64,
    kp1_peak: F64,
    same: bool,
    cohesive: bool,
    all_finite: bool,
    shape: tuple[int, ...],
) -> WedgeSolution:
    """One block of active scenes (``d1``, ``cw1``, ``kp1_peak`` do not enter: the wedge
    leaves the fixed wall). E(t) = γ N(t)/(C + S t), C = cos(φ+δ), S = sin(φ+δ), maximised
    over t = tan θ in (tan φ, ∞) on the trapezoid (B t < H − z0) and triangle families."""
    phi = np.maximum(ph * _RAD, _TINY)
    de = d * _RAD
    Q = q / g
    finite = np.isfinite(B)
    Bs = np.where(finite, B, 1.0)
    sp, cp = np.sin(phi), np.cos(phi)
    C, S = np.sin((90.0 - ph - d) * _RAD), np.sin(phi + de)
    tlo = sp / cp  # θ = φ: below it the weight does not drive the wedge (E < 0)
    Cc: F64 | float = 0.0
    Cw: F64 | float = 0.0
    z0: F64 = np.zeros(())
    if cohesive:
        Cc, Cw = coh / g, cw / g
        # 0 where c = 0: evaluated on the cohesive rows only
        z0 = on_rows(coh > 0, active_crack_depth, (H, g, q, coh, cw, sp, cp, phi, de, C, S))
    L = H - z0  # the wall's contact length below the crack
    tk = np.where(finite, L / Bs, 0.0)

    # ---- triangle family (t >= tk): (−α/t + β − γ't)/(C + S t), stationary where
    # (βS + γ'C) t² − 2αS t − αC = 0
    hl = 0.5 * (H + z0) * L  # the triangle's area below the crack / tan θ
    QL = Q * L
    CwL = Cw * L
    A = hl + QL
    al = A * sp + Cc * cp * L
    be = A * cp + CwL * sp
    ga = (Cw + Cc) * cp * L
    a2 = be * S + ga * C
    with np.errstate(divide="ignore", invalid="ignore"):
        qd = al * S + np.sqrt(al * al * S * S + al * C * a2)  # NaN: no stationary point
        ra = np.where(a2 > 0, qd / a2, np.inf)
        rb = -al * C / qd
    tc = np.full(np.broadcast_shapes(np.shape(ra), np.shape(rb)), np.nan)
    ec = np.full(np.shape(tc), -np.inf)
    for r in (ra, rb):
        ok = (r > tlo) & np.isfinite(r)
        rr = np.where(ok, r, 1.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            f = g * (-al / rr + be - ga * rr) / (C + S * rr)
        better = ok & (f > ec)
        ec = np.where(better, f, ec)
        tc = np.where(better, rr, tc)
    tc = np.where(np.isnan(tc), tlo, tc)  # no interior maximum: E <= 0 on this family
    t_tri = np.maximum(tc, tk)
    with np.errstate(divide="ignore", invalid="ignore"):
        e_tri = g * (-al / t_tri + be - ga * t_tri) / (C + S * t_tri)

    # ---- trapezoid family on (tan φ, tk): N(t) = (W − C_w)(t cos φ − sin φ) − c B cos φ (1+t²)
    BH = Bs * H
    BB = 0.5 * Bs * Bs
    QB = Q * Bs
    w0 = BH + QB - CwL
    w1 = -BB
    G = Cc * cp * Bs
    n0 = -w0 * sp - G
    n1 = w0 * cp - w1 * sp
    n2 = w1 * cp - G
    best_e = np.full(np.broadcast_shapes(np.shape(n0), np.shape(tk)), -np.inf)
    best_t = np.zeros(np.shape(best_e))
    for r in _quadratic_roots(n2 * S, 2.0 * n2 * C, n1 * C - S * n0):
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            e_r = g * ((n2 * r + n1) * r + n0) / (C + S * r)
        better = (r > tlo) & (r < tk) & (e_r > best_e)  # False for NaN
        if not all_finite:
            better &= finite
        best_e = np.where(better, e_r, best_e)
        best_t = np.where(better, r, best_t)
    use_tri = e_tri >= best_e
    t_star = np.where(use_tri, t_tri, best_t)
    regime = use_tri * (TRIANGLE + (tc < tk).astype(np.int64))  # TRIANGLE = 1, KINK = 2
    with np.errstate(divide="ignore"):
        crit_width = L / tc
    coulomb = np.maximum(ec, 0.0)

    # ---- the thrust on the critical plane with the mobilised friction angle
    if same:
        dm_deg, pm_deg = d, ph
        spm, cpm, Cm, Sm, dm = sp, cp, C, S, de
    else:
        dm_deg = np.minimum(d, pm_deg)
        pm, dm = np.maximum(pm_deg * _RAD, _TINY), dm_deg * _RAD
        spm, cpm = np.sin(pm), np.cos(pm)
        Cm, Sm = np.sin((90.0 - pm_deg - dm_deg) * _RAD), np.sin(pm + dm)
    trap = regime == TRAPEZOID
    tt = np.where(trap, t_star, 0.0)
    ts = np.where(trap, 1.0, t_star)
    t = t_star  # = np.where(trap, tt, ts)
    drive = t * cpm - spm  # ∝ sin(θ − φ)
    w_t = BH - BB * tt  # the trapezoid's area / B
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = g / (Cm + Sm * t)
        e_g = np.where(trap, w_t * drive, hl * drive / ts) * inv
        e_q = np.where(trap, QB * drive, QL * drive / ts) * inv
        adh = -CwL * drive  # the wall adhesion's part, −(c_w/γ) L (t cos φ − sin φ)
        e_c = (
            np.where(
                trap,
                adh - Cc * cpm * Bs * (1.0 + tt * tt),
                adh - Cc * cpm * L * (1.0 + ts * ts) / ts,
            )
            * inv
        )
        weight = np.where(trap, g * w_t + q * Bs, (g * 0.5 * (H + z0) + q) * L / ts)
    total = e_g + e_q + e_c
    held = total <= 0.0  # the soil stands by itself: no thrust on the wall
    thrust = total
    if np.any(held):
        zero = np.zeros(np.shape(total))
        thrust = np.where(held, zero, total)
        e_g, e_q, e_c = (np.where(held, zero, x) for x in (e_g, e_q, e_c))
    return WedgeSolution(
        thrust=thrust,
        horizontal_thrust=thrust * np.cos(dm),
        thrust_gamma=e_g,
        thrust_q=e_q,
        tan_theta=t_star,
        regime=regime,
        weight=weight,
        fixed_wall_reaction=np.zeros(()),
        intersection_depth=np.where(trap, H - Bs * tt, np.nan),
        critical_width=crit_width,
        coulomb_thrust=coulomb,
        friction_angle=np.asarray(pm_deg, dtype=np.float64),
        wall_friction_angle=np.asarray(dm_deg, dtype=np.float64),
        thrust_c=np.asarray(e_c, dtype=np.float64),
        crack_depth=np.asarray(z0, dtype=np.float64),
    )


def _real_cbrt(x: float) -> float:
    return math.copysign(abs(x) ** (1.0 / 3.0), x)


def _minima_scalar(a3: float, a2: float, a1: float, a0: float, scale: float) -> tuple[float, ...]:
    """Scalar twin of :func:`_cubic_minima` (same candidates, plain floats)."""
    others = abs(a2) * scale * scale + abs(a1) * scale + abs(a0)
    if abs(a3) * scale**3 <= 1e-9 * others:
        if a2 != 0.0:
            disc = a1 * a1 - 4.0 * a2 * a0
            if disc < 0.0:
                return ()
            qd = -0.5 * (a1 + math.copysign(math.sqrt(disc), a1))
            return (qd / a2, a0 / qd) if qd != 0.0 else (qd / a2,)
        return (-a0 / a1,) if a1 != 0.0 else ()
    b, c, d = a2 / a3, a1 / a3, a0 / a3
    p = c - b * b / 3.0
    q = 2.0 * b**3 / 27.0 - b * c / 3.0 + d
    disc = (q / 2.0) ** 2 + (p / 3.0) ** 3
    shift = -b / 3.0
    if disc > 0.0:
        u = _real_cbrt(-q / 2.0 - math.copysign(math.sqrt(disc), q))
        return ((u - p / (3.0 * u) if u != 0.0 else 0.0) + shift,)
    if p >= 0.0:  # disc <= 0 and p >= 0: a triple root
        return (shift,)
    m = 2.0 * math.sqrt(-p / 3.0)
    ang = math.acos(max(-1.0, min(1.0, 3.0 * q / (p * m)))) / 3.0
    return (m * math.cos(ang) + shift, m * math.cos(ang - 4.0 * math.pi / 3.0) + shift)


def solve_wedge_scalar(
    H: float,
    g: float,
    phi_deg: float,
    d_deg: float,
    d1_deg: float,
    B: float,
    q: float,
    pm_deg: float | None = None,
    kp1_at_peak: bool = True,
) -> WedgeSolution:
    """:func:`solve_wedge` for one passive cohesionless scene in plain Python floats (no
    numpy call overhead).

    The same algorithm, branch for branch; the tests check both agree to 1e-13.
    """
    phi, de, de1 = max(phi_deg * _RAD, _TINY), d_deg * _RAD, d1_deg * _RAD
    Q = q / g
    finite = math.isfinite(B)
    tk = H / B if finite else 0.0
    sp, cp = math.sin(phi), math.cos(phi)
    c, s = math.sin((90.0 - phi_deg - d_deg) * _RAD), math.sin(phi + de)
    tmax = c / s

    def kp_level(p: float, dd: float, sin_p: float, cos_sum: float) -> float:
        cd = math.cos(dd)  # as coulomb_kp_level
        return cd * (1.0 + math.sqrt(math.sin(p + dd) * sin_p / cd)) ** 2 / (cos_sum * cos_sum)

    kp1 = kp_level(phi, de1, sp, math.sin((90.0 - phi_deg - d1_deg) * _RAD))
    c1, s1 = math.cos(phi - de1), math.sin(phi - de1)
    HH = 0.5 * H * H
    cd = math.cos(de)  # tan θc as in coulomb_tan_critical
    tc = sp * (cd - sp * s) / (cp * (sp * s + math.sqrt(sp * s * cd)))
    t_tri = max(tc, tk)
    e_tri = math.inf
    if t_tri < tmax:
        e_tri = g * (HH + Q * H) * (sp + t_tri * cp) / (t_tri * (c - s * t_tri))
    best_e, best_t = math.inf, 0.0
    if finite:
        hi = min(tk, tmax)
        BH, BB = B * H, 0.5 * B * B
        QK = Q * kp1
        n0 = BH * sp + kp1 * HH * c1 + Q * B * sp + QK * H * c1
        n1 = BH * cp - BB * sp - kp1 * (HH * s1 + BH * c1) + Q * B * cp - QK * (H * s1 + B * c1)
        n2 = -BB * cp + kp1 * (BH * s1 + BB * c1) + QK * B * s1
        n3 = -kp1 * BB * s1
        a3, a2 = -2.0 * s * n3, 3.0 * c * n3 - s * n2
        a1, a0 = 2.0 * c * n2, c * n1 + s * n0
        best_e = g * n0 / c
        for r in _minima_scalar(a3, a2, a1, a0, hi):
            fp = (3.0 * a3 * r + 2.0 * a2) * r + a1
            if fp != 0.0:
                r -= (((a3 * r + a2) * r + a1) * r + a0) / fp
            if 0.0 < r < hi:
                e_r = g * (((n3 * r + n2) * r + n1) * r + n0) / (c - s * r)
                if e_r < best_e:
                    best_e, best_t = e_r, r
    use_tri = e_tri <= best_e
    t_star = t_tri if use_tri else best_t
    regime = (TRIANGLE if tc >= tk else KINK) if use_tri else TRAPEZOID
    coulomb = g * (HH + Q * H) * (sp + tc * cp) / (tc * (c - s * tc))
    if pm_deg is None or pm_deg == phi_deg:
        pm_deg, dm_deg = phi_deg, d_deg
        spm, cpm, cm, sm, kp1m, c1m, s1m = sp, cp, c, s, kp1, c1, s1
    else:
        dm_deg, d1m_deg = min(d_deg, pm_deg), min(d1_deg, pm_deg)
        pm, dm, d1m = max(pm_deg * _RAD, _TINY), dm_deg * _RAD, d1m_deg * _RAD
        spm, cpm = math.sin(pm), math.cos(pm)
        cm, sm = math.sin((90.0 - pm_deg - dm_deg) * _RAD), math.sin(pm + dm)
        if kp1_at_peak:  # Kp1 kept at φp (δ1 not capped); the plane's φ is φ(S)
            kp1m, c1m, s1m = kp1, math.cos(pm - de1), math.sin(pm - de1)
        else:
            kp1m = kp_level(pm, d1m, spm, math.sin((90.0 - pm_deg - d1m_deg) * _RAD))
            c1m, s1m = math.cos(pm - d1m), math.sin(pm - d1m)
    if regime == TRAPEZOID:
        t = t_star
        h = H - B * t
        ng = (B * H - 0.5 * B * B * t) * (spm + t * cpm) + 0.5 * kp1m * h * h * (c1m - s1m * t)
        nq = Q * (B * (spm + t * cpm) + kp1m * h * (c1m - s1m * t))
        inv = g / (cm - sm * t)
        e_g, e_q = ng * inv, nq * inv
        weight = g * (B * H - 0.5 * B * B * t) + q * B
        e1 = kp1m * (0.5 * g * h * h + q * h)
        depth = h
    else:
        f_tri = g * (spm + t_star * cpm) / (t_star * (cm - sm * t_star))
        e_g, e_q = HH * f_tri, Q * H * f_tri
        weight = (g * HH + q * H) / t_star
        e1, depth = 0.0, math.nan
    return WedgeSolution(
        thrust=e_g + e_q,
        thrust_gamma=e_g,
        thrust_q=e_q,
        tan_theta=t_star,
        regime=regime,
        weight=weight,
        fixed_wall_reaction=e1,
        intersection_depth=depth,
        critical_width=H / tc,
        coulomb_thrust=coulomb,
        friction_angle=pm_deg,
        wall_friction_angle=dm_deg,
        thrust_c=0.0,
        crack_depth=0.0,
    )
