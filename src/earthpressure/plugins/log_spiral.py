"""Built-in plugin ``log-spiral``: passive and active thrust on a curved slip surface.

Active pressure (end of this module, ``solve_spiral_active*``): Terzaghi's construction,
the spiral r = r_B e^{−kτ} from the heel to the boundary of Rankine's active zone with
its centre on that boundary, the thrust the maximum over the one parameter Θ (the same
closed forms with k → −k, Rankine's active stress, the wall friction and the cohesion
reversed; docs/theory/log-spiral.md, "Active pressure"). The rest of this docstring is
the passive family.

A log-spiral from the heel, with its centre free, runs to the boundary of the Rankine
zone under the backfill (the straight slip line from the wall top); the Rankine zone
carries the rest of the mechanism to the surface. The thrust follows from the moment
equilibrium of the body between the wall, the spiral and that boundary about the
spiral's centre, and is minimised over the two parameters of the family. δ, wall
batter α, backfill slope β, surcharge q and (on level ground) cohesion c. Derivation,
validation, domain and cost: ``docs/theory/log-spiral.md``. Plain ``math`` for one
scene, numpy for arrays (no numba, no matplotlib).

Notation (as in the docs): x from the wall into the backfill, z up, heel B at the
origin, wall top A = (−H tan α, H). L_A is the descending Rankine slip line through A
(direction u). The spiral r = r_B exp(k(θ − θ_B)), k = tan φ, sweeps the angle Θ from
B to D = A + ℓ·u on L_A. In complex notation its centre is O = −D / (e^{(k+i)Θ} − 1):
for a fixed Θ the whole mechanism is the image of one curve under z ↦ D·z, so every
area and moment is a polynomial in ℓ and the thrust is

    E(Θ, ℓ) = N_γ(ℓ)/m_3(ℓ) + N_q(ℓ)/m_2(ℓ)     (cubic/linear + quadratic/linear),

the weight part acting at H/3 and the surcharge/cohesion part at H/2. The inner
minimum over ℓ is found by safeguarded Newton on dE/dℓ (exact derivatives of the
rational function); the outer one over Θ by a bracketed Anderson–Björck root of
dE*/dΘ = ∂E/∂Θ at ℓ* (envelope theorem; ∂/∂Θ by the complex step).
"""

from __future__ import annotations

import cmath
import contextlib
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from earthpressure.core.interfaces import Applicability, FailureMechanism
from earthpressure.core.models import Scene, scene_columns
from earthpressure.core.results import PressureProfile, Result, linear_result
from earthpressure.errors import InvalidInputError, MechanismNotApplicableError
from earthpressure.hookspecs import hookimpl
from earthpressure.validation import require_zero

__all__ = [
    "ACTIVE_DOMAIN",
    "DOMAIN",
    "LogSpiral",
    "SpiralSolution",
    "solve_spiral",
    "solve_spiral_active",
    "solve_spiral_active_scalar",
    "solve_spiral_scalar",
]

F64 = NDArray[np.float64]
_RAD = math.pi / 180.0
#: complex step for ∂/∂Θ: Im f(Θ + iε)/ε, exact to rounding (no subtraction)
_EPS = 1e-30
#: below this Θ [rad] the segment integrals are summed from their Taylor series
_TSER = 0.05
_NSER = 12
#: Θ is sampled at 0, _STEP, 2·_STEP, ... (_NSAMPLE values) to bracket the minimum
_STEP = 0.3
_NSAMPLE = 11
#: then refined until the bracket is narrower than _XTOL (1 + Θ) [rad], at most _NREFINE steps
_XTOL = 1e-8
_NREFINE = 24
#: ... or until |dE*/dΘ| < _GTOL·E_γ (then E is stationary to rounding)
_GTOL = 1e-9
#: Newton steps on dE/dℓ, stopped when the step is below _LTOL·ℓ
_NNEWTON = 16
_LTOL = 1e-13
#: rows per block of the vectorised solve
_BLOCK = 4096

#: The validated domain (docs/theory/log-spiral.md, "Domain"): passive pressure,
#: friction angle, wall friction as a fraction of φ, batter and slope as a fraction of φ.
DOMAIN = {
    "friction_angle": (5.0, 55.0),
    "batter": (-20.0, 2.0),
    "slope_over_phi": (-0.1, 0.9),
}

#: The validated active domain (docs/theory/log-spiral.md, "Active pressure"), and
#: δ >= β; c > 0 on level ground (with a tension crack where needed).
ACTIVE_DOMAIN = {
    "friction_angle": (5.0, 55.0),
    "batter": (-10.0, 0.0),
    "slope_over_phi": (-0.8, 0.9),
}


@dataclass(frozen=True, slots=True)
class SpiralSolution:
    """The critical mechanism (floats from the scalar solve, arrays from the vector one)."""

    thrust: Any  # E [kN/m], inclined at δ to the wall normal
    thrust_gamma: Any  # weight part (triangular pressure, acts at H/3)
    thrust_q: Any  # surcharge and cohesion part (uniform pressure, acts at H/2)
    theta: Any  # Θ swept by the spiral [rad]; 0 = the plane limit
    ell: Any  # |AD| on the Rankine boundary L_A, or (cut by a fixed wall) its height above F [m]
    slip_angle: Any  # inclination of the slip surface at the heel [deg]
    reach: Any  # horizontal reach of the mechanism at the surface from the wall top [m]
    evaluations: Any  # evaluations of dE*/dΘ
    #: 0: the spiral reaches the Rankine zone; 1: it is cut by the fixed wall
    regime: Any = 0
    #: reach of the critical mechanism without a fixed wall: for backfill.width >= it,
    #: the result is the one without a fixed wall, exactly [m]
    critical_width: Any = math.nan
    #: active c–φ: depth of the tension crack [m] (0: none); E_γ and E_q then act on
    #: the wall below it (height H − crack), E_γ at (H − crack)/3, E_q at (H − crack)/2
    crack: Any = 0.0


class IllPosedError(ArithmeticError):
    """The family has members whose thrust falls to −∞ (see docs, "Domain")."""


# ----------------------------------------------------------------------- constants
def _constants(c: Mapping[str, Any], xp: Any, W: Any = math.inf) -> dict[str, Any]:
    """Per-scene constants (``xp`` = math for one scene, numpy for arrays); ``W`` is the
    distance of a fixed wall (inf: none)."""
    H, g = c["wall.height"], c["soil.unit_weight"]
    q, coh = c["backfill.surcharge"], c["soil.cohesion"]
    p = c["soil.friction_angle"] * _RAD
    dl = c["wall.friction_angle"] * _RAD
    al = c["wall.batter"] * _RAD
    be = c["backfill.slope"] * _RAD
    cb, sb = xp.cos(be), xp.sin(be)
    sq = xp.sin(p + be) * xp.sin(p - be)
    rr = xp.sqrt(xp.maximum(sq, 0.0) if xp is np else max(sq, 0.0))
    kc = (cb + rr) / (cb - rr)  # Rankine's passive ratio on the slope
    # Rankine stress per unit (γd + q): traction kc cos β (cos β, sin β) on a vertical
    # plane, γd cos β vertical on a plane parallel to the surface (d: vertical depth)
    sxx, sxz, szz = kc * cb * cb, kc * sb * cb, 1.0 + kc * sb * sb
    # the descending slip line through A makes 45° − φ/2 with the major principal
    # direction θ1: angle aa = θ1 − (45° − φ/2), the rising family a1 = θ1 + 45° − φ/2
    th1 = 0.5 * (xp.arctan2 if xp is np else math.atan2)(2.0 * sxz, sxx - szz)
    aa = th1 - (0.25 * math.pi - 0.5 * p)
    a1 = th1 + (0.25 * math.pi - 0.5 * p)
    k = xp.tan(p)
    ax = -H * xp.tan(al)
    atan2 = xp.arctan2 if xp is np else math.atan2
    ux, uz, vx, vz = xp.cos(aa), xp.sin(aa), xp.cos(a1), xp.sin(a1)
    # a fixed wall at x = B cuts the Rankine zone unless its reach ℓ (u_x − U/V v_x) <= B
    U, V = ux * xp.tan(be) - uz, vx * xp.tan(be) - vz
    lmax = W / (ux - U / V * vx)
    return {
        "Qx": ax, "Qz": H, "wx": ux, "wz": uz, "angw": aa, "angQ": atan2(H, ax),
        "lmax": lmax, "cut": False, "W": W, "start": _start_guess(c, xp),
        "H": H, "g": g, "q": q, "c": coh, "k": k, "aa": aa, "a1": a1, "beta": be,
        "ax": ax, "az": H, "ux": ux, "uz": uz, "vx": vx, "vz": vz,
        "sxx": sxx, "sxz": sxz, "szz": szz,
        "cc": 2.0 * coh * xp.sqrt(kc), "gx": xp.tan(be), "fx": xp.cos(dl - al),
        "fz": xp.sin(al - dl), "t00": (xp.arctan2 if xp is np else math.atan2)(1.0, k),
        "angA": atan2(H, ax),
    }  # fmt: skip


def _start_guess(c: Mapping[str, Any], xp: Any) -> Any:
    """Index j of the first sample Θ = j·_STEP: a least-squares fit of the critical Θ
    over the domain (free family, residual 9° rms), only to save samples."""
    p, d = c["soil.friction_angle"], c["wall.friction_angle"]
    a, b = c["wall.batter"], c["backfill.slope"]
    t = 18.16 - 0.1252 * d + 1.1534 * d * d / p - 1.0736 * a + 0.8615 * b + 1.0124 * d * b / p
    j = (
        xp.floor(xp.minimum(xp.maximum(t, 0.0), 150.0) * _RAD / _STEP)
        if xp is np
        else (math.floor(min(max(t, 0.0), 150.0) * _RAD / _STEP))
    )
    return j


def _constants_cut(c: Mapping[str, Any], xp: Any, W: Any) -> dict[str, Any]:
    """Constants of the family cut by the fixed wall (vertical walls, level ground):
    the spiral ends at F = T + ℓ (0, −1) on the fixed wall (T its top, ℓ = h the height
    of the fixed wall above F, which carries the paper's eq. 7 thrust)."""
    K = _constants(c, xp, W)
    H = K["H"]
    p = c["soil.friction_angle"] * _RAD
    d1 = c.get("backfill.fixed_wall_friction_angle", c["wall.friction_angle"]) * _RAD
    r = xp.sin(p + d1) * xp.sin(p) / xp.cos(d1)
    K.update(
        Qx=W, Qz=H, wx=0.0 * H, wz=-1.0 + 0.0 * H, angw=-0.5 * math.pi + 0.0 * H,
        angQ=(xp.arctan2 if xp is np else math.atan2)(H, W), lmax=H, cut=True,
        kp1=xp.cos(p) ** 2 / (xp.cos(d1) * (1.0 - xp.sqrt(r)) ** 2),
        f1x=-xp.cos(d1), f1z=-xp.sin(d1),
    )  # fmt: skip
    return K


def _series(k: Any, xp: Any) -> tuple[list[Any], list[Any]]:
    """Taylor coefficients of hc(Θ)/Θ³, real and imaginary parts, with
    hc = (e^{(3k+i)Θ} − 1)/(3k+i) − ½ e^{kΘ} sin Θ (1 + e^{(k+i)Θ}) (first moment of
    the segment between the chord BD and the spiral about the centre, per r_B³·3)."""
    one = np.ones_like(k) if xp is np else 1.0
    z3 = 3.0 * k + 1j * one
    zp, zm, z2 = k + 1j * one, k - 1j * one, 2.0 * k + 2j * one
    cr, ci = [], []
    fact = 1.0
    pz3 = one + 0j
    pzp, pzm, pz2, p2k = one + 0j, one + 0j, one + 0j, one
    for n in range(1, _NSER + 3):
        fact *= n
        if n > 1:
            pz3 = pz3 * z3
        pzp, pzm, pz2, p2k = pzp * zp, pzm * zm, pz2 * z2, p2k * (2.0 * k)
        if n < 3:
            continue
        cval = (pz3 - (pzp - pzm + pz2 - p2k) / 4j) / fact
        cr.append(cval.real)
        ci.append(cval.imag)
    return cr, ci


def _horner(cs: list[Any], t: Any) -> Any:
    acc: Any = cs[-1]
    for cval in reversed(cs[:-1]):
        acc = acc * t + cval
    return acc


# ----------------------------------------------------------------------- one Θ
def _trig(t: Any, K: Mapping[str, Any], ser: Any, xp: Any) -> tuple[Any, ...]:
    """(sin Θ, d̃x, d̃z, cfac, hx, hz) at a complex Θ (scalar or array).

    d̃ = (e^{(k+i)Θ} − 1)/sin Θ, cfac = (e^{2kΘ} − 1)/(2k sin Θ), (hx, hz) = hc/sin²Θ:
    all finite at Θ → 0 (the plane limit) and free of cancellation there.
    """
    k = K["k"]
    if xp is np:
        s, cs = np.sin(t), np.cos(t)
        E1 = np.expm1(k * t)
    else:
        s, cs = cmath.sin(t), cmath.cos(t)
        x, y = k * t.real, k * t.imag
        ex = math.exp(x)
        E1 = complex(math.expm1(x) - 2.0 * ex * math.sin(0.5 * y) ** 2, ex * math.sin(y))
    e = 1.0 + E1
    dtx = (E1 / s) * cs - s / (1.0 + cs)
    cfac = E1 * (E1 + 2.0) / (2.0 * k * s)
    small = t.real < _TSER
    any_small = bool(np.any(small)) if xp is np else small
    all_small = bool(np.all(small)) if xp is np else small
    if any_small:  # Taylor series (no cancellation as Θ → 0)
        ts = t / s
        f = t * ts * ts
        hx, hz = f * _horner(ser[0], t), f * _horner(ser[1], t)
    if not all_small:  # closed forms
        e3 = e * e * e
        d9 = 9.0 * k * k + 1.0
        hr = (3.0 * k * (e3 * cs - 1.0) + e3 * s) / d9 - 0.5 * e * s * (1.0 + e * cs)
        hi = (3.0 * k * e3 * s - (e3 * cs - 1.0)) / d9 - 0.5 * e * e * s * s
        s2 = s * s
        if any_small:
            hx, hz = np.where(small, hx, hr / s2), np.where(small, hz, hi / s2)
        else:
            hx, hz = hr / s2, hi / s2
    return s, dtx, e, cfac, hx, hz


def _coeffs_cut(tr: tuple[Any, ...], K: Mapping[str, Any], two: bool) -> tuple[Any, ...]:
    """As :func:`_coeffs` for the family cut by the fixed wall: the body A–B–F–T (T the
    fixed wall's top, F = T − ℓ e_z), the fixed wall's thrust E1 = Kp1 (½γℓ² + qℓ)
    inclined at δ1 (friction downwards on the soil), at ℓ/3 (weight part) and ℓ/2
    (surcharge part) above F, the surcharge q·B on the surface AT."""
    s, dtx, dtz, _cfac, hx, hz = tr
    g = K["g"]
    nd = dtx * dtx + dtz * dtz
    ax, az = K["ax"], K["az"]
    Tx, Tz = K["Qx"], K["Qz"]
    P0x = (Tx * dtx + Tz * dtz) / nd
    P0z = (Tz * dtx - Tx * dtz) / nd
    P1x = -dtz / nd  # (0, −1) ⊘ d̃
    P1z = -dtx / nd
    hx0 = P0x * hx - P0z * hz
    hx1 = P1x * hx - P1z * hz
    q00 = P0x * P0x + P0z * P0z
    q01 = P0x * P1x + P0z * P1z
    q11 = P1x * P1x + P1z * P1z
    # polygon A, B, F, T: area a0 + a1 ℓ, first moment of x: Qx0 + Qx1 ℓ (x_F = W)
    TxA = Tx * az - Tz * ax
    wxA = ax  # (0, −1) × A
    wxTA = Tx - ax  # (0, −1) × (T − A)
    a0 = 0.5 * TxA
    a1 = 0.5 * (wxA + wxTA)
    Qx0 = a0 * (ax + Tx) / 3.0
    Qx1 = 0.5 * wxA * (ax + Tx) / 3.0 + 0.5 * wxTA * (ax + 2.0 * Tx) / 3.0
    f1x, f1z = K["f1x"], K["f1z"]
    c1 = 0.5 * K["kp1"] * g
    Tf = Tx * f1z - Tz * f1x
    P0f1 = P0x * f1z - P0z * f1x
    P1f1 = P1x * f1z - P1z * f1x
    n0 = g * (s * Qx0 + P0x * a0 + q00 * hx0 / 3.0)
    n1 = g * (s * Qx1 + P0x * a1 + P1x * a0 + (q00 * hx1 + 2.0 * q01 * hx0) / 3.0)
    n2 = g * (P1x * a1 + (2.0 * q01 * hx1 + q11 * hx0) / 3.0) - c1 * (s * Tf + P0f1)
    n3 = g * q11 * hx1 / 3.0 - c1 * (s * 2.0 / 3.0 * f1x + P1f1)
    if two:
        q = K["q"]
        c2 = K["kp1"] * q
        p0 = q * Tx * (0.5 * s * Tx + P0x)
        p1 = q * Tx * P1x - c2 * (s * Tf + P0f1)
        p2 = -c2 * (0.5 * s * f1x + P1f1)
    else:
        p0 = p1 = p2 = 0.0 * s
    fx, fz = K["fx"], K["fz"]
    Af = ax * fz - az * fx
    P0f = P0x * fz - P0z * fx
    mu = P1x * fz - P1z * fx
    return n0, n1, n2, n3, p0, p1, p2, s * Af / 3.0 + P0f, s * Af / 2.0 + P0f, mu


def _coeffs(tr: tuple[Any, ...], K: Mapping[str, Any], two: bool) -> tuple[Any, ...]:
    """Coefficients in ℓ, all multiplied by sin Θ: N_γ = n0 + n1ℓ + n2ℓ² + n3ℓ³,
    N_q = p0 + p1ℓ + p2ℓ², wall arms m3 = m03 + μℓ (force at H/3), m2 = m02 + μℓ (H/2).

    P = D ⊘ d̃ = P0 + ℓ P1 (complex division) is −sin Θ·O; the body ABD is triangle
    (A, B, D) + the segment between the chord BD and the spiral.
    """
    if K["cut"]:
        return _coeffs_cut(tr, K, two)
    s, dtx, dtz, cfac, hx, hz = tr
    g = K["g"]
    nd = dtx * dtx + dtz * dtz
    ax, az, ux, uz = K["ax"], K["az"], K["ux"], K["uz"]
    P0x = (ax * dtx + az * dtz) / nd
    P0z = (az * dtx - ax * dtz) / nd
    P1x = (ux * dtx + uz * dtz) / nd
    P1z = (uz * dtx - ux * dtz) / nd
    # segment: first moment about O, x part: |P|²/3 · (P ⊗ hc/sin²Θ)_x
    hx0 = P0x * hx - P0z * hz
    hx1 = P1x * hx - P1z * hz
    q00 = P0x * P0x + P0z * P0z
    q01 = P0x * P1x + P0z * P1z
    q11 = P1x * P1x + P1z * P1z
    tA = ux * az - uz * ax  # u × A
    U = ux * K["gx"] - uz  # depth gained per unit length along L_A
    Sxx, Sxz, Szz = K["sxx"], K["sxz"], K["szz"]
    SJx = Sxx * uz - Sxz * ux  # S J u, J u = (u_z, −u_x)
    SJz = Sxz * uz - Szz * ux
    X = ux * SJz - uz * SJx
    AxS = ax * SJz - az * SJx
    P0xS = P0x * SJz - P0z * SJx
    P1xS = P1x * SJz - P1z * SJx
    n0 = g * q00 * hx0 / 3.0
    n1 = g * (s * tA * ax / 3.0 + 0.5 * P0x * tA + (q00 * hx1 + 2.0 * q01 * hx0) / 3.0)
    n2 = g * (s * tA * ux / 6.0 + 0.5 * P1x * tA + (2.0 * q01 * hx1 + q11 * hx0) / 3.0)
    n2 = n2 - 0.5 * g * U * (s * AxS + P0xS)
    n3 = g * q11 * hx1 / 3.0 - g * U * (s * X / 3.0 + 0.5 * P1xS)
    if two:
        q, cc = K["q"], K["cc"]
        Mxx, Mxz, Mzz = q * Sxx + cc, q * Sxz, q * Szz
        MJx = Mxx * uz - Mxz * ux
        MJz = Mxz * uz - Mzz * ux
        coh = K["c"] * cfac
        p0 = coh * q00
        p1 = 2.0 * coh * q01 - s * (ax * MJz - az * MJx) - (P0x * MJz - P0z * MJx)
        p2 = coh * q11 - 0.5 * s * (ux * MJz - uz * MJx) - (P1x * MJz - P1z * MJx)
    else:
        p0 = p1 = p2 = 0.0 * s
    fx, fz = K["fx"], K["fz"]
    Af = ax * fz - az * fx
    P0f = P0x * fz - P0z * fx
    mu = P1x * fz - P1z * fx
    return n0, n1, n2, n3, p0, p1, p2, s * Af / 3.0 + P0f, s * Af / 2.0 + P0f, mu


def _dE(x: Any, C: tuple[Any, ...]) -> tuple[Any, Any, Any, Any]:
    """(E_γ, E_q, dE/dℓ, d²E/dℓ²) at ℓ = x."""
    n0, n1, n2, n3, p0, p1, p2, m03, m02, mu = C
    m3 = m03 + mu * x
    m2 = m02 + mu * x
    N = n0 + x * (n1 + x * (n2 + x * n3))
    N1 = n1 + x * (2.0 * n2 + 3.0 * n3 * x)
    P = p0 + x * (p1 + x * p2)
    P1 = p1 + 2.0 * p2 * x
    a3 = N1 * m3 - N * mu
    a2 = P1 * m2 - P * mu
    d1 = a3 / (m3 * m3) + a2 / (m2 * m2)
    d2 = ((2.0 * n2 + 6.0 * n3 * x) * m3 * m3 - 2.0 * mu * a3) / (m3 * m3 * m3) + (
        2.0 * p2 * m2 * m2 - 2.0 * mu * a2
    ) / (m2 * m2 * m2)
    return N / m3, P / m2, d1, d2


def _ell_at(w: Any, K: Mapping[str, Any], xp: Any) -> tuple[Any, Any]:
    """ℓ where the ray from the heel at angle w meets the end line Q + ℓ w, and dℓ/dw."""
    ex, ez = xp.cos(w), xp.sin(w)
    ax, az, ux, uz = K["Qx"], K["Qz"], K["wx"], K["wz"]
    den = ex * uz - ez * ux
    num = ax * ez - az * ex
    dnum = ax * ex + az * ez
    dden = -ez * uz - ex * ux
    if xp is not np and den == 0.0:  # the ray is parallel to L_A
        return math.inf, 0.0
    return num / den, (dnum * den - num * dden) / (den * den)


# ----------------------------------------------------------------------- scalar
def _interval(
    t: float, tr: tuple[Any, ...], C: tuple[Any, ...], K: Mapping[str, Any], two: bool
) -> tuple[float, float, int, int, float, float] | None:
    """Admissible ℓ at Θ = t: (lo, hi, kind_lo, kind_hi, dlo/dΘ, dhi/dΘ), kind 1 = pole
    (O on the thrust's line of action, E → +∞), 0 = a geometric bound; None if empty.

    Geometric bounds (angle w of D seen from the heel; it falls as ℓ grows): the spiral
    leaves the heel into the soil, stays below the surface, and meets L_A from below.
    """
    m03, m02, mu = C[7].real, C[8].real, C[9].real
    lo, hi, klo, khi, dlo, dhi = 0.0, math.inf, 0, 0, 0.0, 0.0
    for m0 in (m03, m02) if two else (m03,):
        if mu > 0.0:
            if -m0 / mu > lo:
                lo, klo = -m0 / mu, 1
        elif mu < 0.0:
            if -m0 / mu < hi:
                hi, khi = -m0 / mu, 1
        elif m0 <= 0.0:
            return None
    # t0: angle of the spiral's tangent at B from the chord BD; t0 + Θ at D
    dx, dz = tr[1].real, tr[2].real
    ddx, ddz = tr[1].imag / _EPS, tr[2].imag / _EPS
    t0 = K["t00"] - math.atan2(dz, dx)
    dt0 = -(dx * ddz - dz * ddx) / (dx * dx + dz * dz)
    aa, angQ = K["angw"], K["angQ"]
    if K["lmax"] < hi:  # the fixed wall (a cut family's heel level, a free one's reach)
        hi, khi, dhi = K["lmax"], 0, 0.0
    # upper bounds on ℓ (lower bounds on w): into the soil at B; across the line at D
    w1, w2 = K["angA"] - math.pi - t0, aa - t0 - t
    w, dw = (w1, -dt0) if w1 >= w2 else (w2, -dt0 - 1.0)
    if w > aa:
        lw, dl = _ell_at(w, K, math)
        if lw < hi:
            hi, khi, dhi = lw, 0, dl * dw
    # lower bounds on ℓ (upper bounds on w): below the surface; across the line at D
    w1, w2 = K["beta"] + math.pi - t0 - t, aa + math.pi - t0 - t
    w, dw = min(w1, w2), -dt0 - 1.0
    if w <= aa:
        return None
    if w < angQ:
        lw, dl = _ell_at(w, K, math)
        if lw > lo:
            lo, klo, dlo = lw, 0, dl * dw
    if not lo < hi:
        return None
    return lo, hi, klo, khi, dlo, dhi


def _inner(
    t: float, tr: tuple[Any, ...], C: tuple[Any, ...], K: Mapping[str, Any], two: bool,
    x0: float,
) -> tuple[float, float, float, float] | None:  # fmt: skip
    """(ℓ*, E_γ, E_q, dℓ*/dΘ) minimising E at Θ = t; None if no admissible ℓ.

    Safeguarded Newton on dE/dℓ inside the admissible interval; an end that is a
    pole (E → +∞) is never the answer, a geometric end is if E falls (rises) there.
    """
    iv = _interval(t, tr, C, K, two)
    if iv is None:
        return None
    lo, hi, klo, khi, dlo, dhi = iv
    n0, n1, n2, n3 = C[0].real, C[1].real, C[2].real, C[3].real
    p0, p1, p2 = C[4].real, C[5].real, C[6].real
    m03, m02, mu = C[7].real, C[8].real, C[9].real
    Cr = (n0, n1, n2, n3, p0, p1, p2, m03, m02, mu)
    for kind, at in ((klo, lo), (khi, hi)):
        if kind and (
            n0 + at * (n1 + at * (n2 + at * n3)) <= 0.0 or (two and p0 + at * (p1 + at * p2) < 0.0)
        ):
            raise IllPosedError(f"thrust → −∞ at Θ = {t / _RAD:.4g}°")
    if not khi and hi < math.inf:
        eg, eq, d1, _ = _dE(hi, Cr)
        if d1 <= 0.0:
            return hi, eg, eq, dhi
    if not klo:
        eg, eq, d1, _ = _dE(lo, Cr)
        if d1 >= 0.0:
            return lo, eg, eq, dlo
    a, b = lo, hi
    x = x0 if lo < x0 < hi else min(0.5 * (lo + hi), 2.0 * lo + K["H"])
    eg = eq = 0.0
    for _ in range(_NNEWTON):
        m3 = m03 + mu * x
        N = n0 + x * (n1 + x * (n2 + x * n3))
        a3 = (n1 + x * (2.0 * n2 + 3.0 * n3 * x)) * m3 - N * mu
        eg = N / m3
        d1 = a3 / (m3 * m3)
        d2 = ((2.0 * n2 + 6.0 * n3 * x) * m3 * m3 - 2.0 * mu * a3) / (m3 * m3 * m3)
        if two:
            m2 = m02 + mu * x
            P = p0 + x * (p1 + x * p2)
            a2 = (p1 + 2.0 * p2 * x) * m2 - P * mu
            eq = P / m2
            d1 += a2 / (m2 * m2)
            d2 += (2.0 * p2 * m2 * m2 - 2.0 * mu * a2) / (m2 * m2 * m2)
        if abs(d1) * x <= _LTOL * abs(eg + eq):  # E stationary (or flat) to rounding
            break
        if d1 < 0.0:
            a = x
        else:
            b = x
        xn = x - d1 / d2 if d2 > 0.0 else -1.0
        if abs(xn - x) <= _LTOL * x:
            break
        if not a < xn < b:
            xn = 0.5 * (a + b) if b < math.inf else 2.0 * x
        x = xn
    return x, eg, eq, 0.0


def _G(
    t: float, K: dict[str, Any], two: bool, x0: float
) -> tuple[float, float, float, float] | None:
    """(dE*/dΘ, E_γ, E_q, ℓ*) at Θ = t; None if there is no admissible mechanism."""
    if t < _TSER and "ser" not in K:
        K["ser"] = _series(K["k"], math)
    tr = _trig(complex(t, _EPS), K, K.get("ser"), math)
    C = _coeffs(tr, K, two)
    r = _inner(t, tr, C, K, two, x0)
    if r is None:
        return None
    x, eg, eq, dx = r
    xc = complex(x, dx * _EPS)  # ℓ* on a bound moves with Θ; inside, dℓ* drops out
    n0, n1, n2, n3, p0, p1, p2, m03, m02, mu = C
    e = (n0 + xc * (n1 + xc * (n2 + xc * n3))) / (m03 + mu * xc)
    if two:
        e = e + (p0 + xc * (p1 + xc * p2)) / (m02 + mu * xc)
    return e.imag / _EPS, eg, eq, x


def solve_spiral_scalar(c: Mapping[str, float]) -> SpiralSolution:
    """The critical mechanism of one scene in plain floats (the path of ``solve``).

    Raises ``MechanismNotApplicableError`` if the family has no admissible member or is
    ill-posed for the scene.
    """
    two = c["backfill.surcharge"] > 0 or c["soil.cohesion"] > 0
    try:
        free = _solve_scalar(_constants(c, math), two)  # critical_width = its own reach
        W = c.get("backfill.width", math.inf)
        if not (math.inf > W and narrow_domain(c)):
            return free
        sols = [free] if free.reach <= W else []  # the wall does not cut the free optimum
        for const, regime in (
            (_constants(c, math, W), 0),  # Rankine zone within B (if W < free.reach)
            (_constants_cut(c, math, W), 1),  # spiral ending on the fixed wall
        ):
            if regime == 0 and sols:
                continue
            with contextlib.suppress(MechanismNotApplicableError):
                sols.append(_replace(_solve_scalar(const, two), regime=regime))
        if not sols:
            raise MechanismNotApplicableError("log-spiral", "no admissible mechanism")
        nev = free.evaluations + sum(x.evaluations for x in sols if x is not free)
        sol = min(sols, key=lambda x: x.thrust)
        return _replace(sol, critical_width=free.reach, evaluations=nev)
    except IllPosedError as exc:
        raise MechanismNotApplicableError(
            "log-spiral", f"the log-spiral family is ill-posed for this scene ({exc})"
        ) from None


def narrow_domain(c: Mapping[str, Any]) -> Any:
    """Where the family cut by a fixed wall is implemented: vertical walls, level
    ground, cohesionless soil (the paper's narrow backfill)."""
    return (c["wall.batter"] == 0) & (c["backfill.slope"] == 0) & (c["soil.cohesion"] == 0)


def _replace(sol: SpiralSolution, **kw: Any) -> SpiralSolution:
    from dataclasses import replace

    return replace(sol, **kw)


def _solve_scalar(K: dict[str, Any], two: bool) -> SpiralSolution:
    nev = 0
    a, Ga, ra = 0.0, -math.inf, None
    b, Gb, rb = math.pi, math.inf, None
    seen = False
    x0 = -1.0
    # bracket dE*/dΘ on the samples j·_STEP: from the guessed j, up while it is < 0,
    # down while it is >= 0; if the first sample is inadmissible, scan up from 0
    j, mode = int(K["start"]), 0  # mode 0 first, 1 up, −1 down, 2 scan from 0
    for _ in range(_NSAMPLE + 1):
        if j >= _NSAMPLE:
            break  # beyond the last sample: the far end, b = π
        t = j * _STEP
        r = _G(t, K, two, x0)
        nev += 1
        if r is not None:
            x0 = r[3]
        if mode == 0 and r is None:
            a, mode, j = t, 2, (1 if j == 0 else 0)
            continue
        if mode == 2:
            if r is None:
                if seen:
                    b = t
                    break
                a, j = t, j + 1
                continue
            seen = True
            if r[0] < 0.0:
                a, Ga, ra, j = t, r[0], r, j + 1
                continue
            b, Gb, rb = t, r[0], r
            break
        if r is None:  # inadmissible beyond a bracket end
            if mode == 1:
                b = t
            else:
                a = t
            break
        seen = True
        if r[0] < 0.0:
            a, Ga, ra = t, r[0], r
            if mode == -1:
                break
            mode, j = 1, j + 1
        else:
            b, Gb, rb = t, r[0], r
            if mode == 1 or j == 0:
                break
            mode, j = -1, j - 1
    if not seen:
        raise MechanismNotApplicableError("log-spiral", "no admissible log-spiral mechanism")
    if b == 0.0:  # dE*/dΘ >= 0 at the plane limit: the optimum is there
        return _finish(K, rb, 0.0, nev)  # type: ignore[arg-type]
    side = 0
    for _ in range(_NREFINE):
        if b - a <= _XTOL * (1.0 + b) or min(abs(Ga), abs(Gb)) <= _GTOL * (ra or rb)[1]:  # type: ignore[index]
            break
        if Ga > -math.inf and Gb < math.inf:
            x = b - Gb * (b - a) / (Gb - Ga)
            if not a < x < b:
                x = 0.5 * (a + b)
        else:
            x = 0.5 * (a + b)
        r = _G(x, K, two, x0)
        nev += 1
        # an infeasible Θ lies beyond the feasible end it is next to
        gx = (math.inf if ra is not None else -math.inf) if r is None else r[0]
        if r is not None:
            x0 = r[3]
        if gx < 0.0:
            if side == -1 and -math.inf < Ga and Gb < math.inf and gx > -math.inf:
                m = 1.0 - gx / Ga
                Gb *= m if m > 0.0 else 0.5
            a, Ga, ra, side = x, gx, r, -1
        else:
            if side == 1 and -math.inf < Ga and Gb < math.inf and gx < math.inf:
                m = 1.0 - gx / Gb
                Ga *= m if m > 0.0 else 0.5
            b, Gb, rb, side = x, gx, r, 1
    if ra is not None and (rb is None or ra[1] + ra[2] <= rb[1] + rb[2]):
        r, t = ra, a
    else:
        assert rb is not None  # seen: one end of the bracket is admissible
        r, t = rb, b
    # the bracket holds a stationary point that may be a secondary minimum: the plane
    # limit Θ = 0 (a plane from the heel to the Rankine zone) can lie lower (φ = 20.4°,
    # δ = 0: Θ = 17.2° gave Kp 2.0891, the plane limit Rankine's 2.0695)
    r0 = _G(0.0, K, two, x0)
    nev += 1
    if r0 is not None and r0[1] + r0[2] < r[1] + r[2]:
        return _finish(K, r0, 0.0, nev)
    return _finish(K, r, t, nev)


def _geometry(K: dict[str, Any], t: Any, ell: Any, xp: Any) -> tuple[Any, Any]:
    """(slip angle at the heel [deg], reach at the surface from the wall top [m])."""
    if xp is np:
        tr = _trig(t + 1j * _EPS, K, K["ser"], np)
    else:
        if t < _TSER and "ser" not in K:
            K["ser"] = _series(K["k"], math)
        tr = _trig(complex(t, _EPS), K, K.get("ser"), math)
    dx, dz = tr[1].real, tr[2].real
    atan2 = np.arctan2 if xp is np else math.atan2
    Dx, Dz = K["Qx"] + ell * K["wx"], K["Qz"] + ell * K["wz"]
    slip = atan2(Dz, Dx) + K["t00"] - atan2(dz, dx)
    if K["cut"] is True:
        return slip / _RAD, K["W"] - K["ax"]
    U = K["ux"] * K["gx"] - K["uz"]
    V = K["vx"] * K["gx"] - K["vz"]
    reach = ell * K["ux"] - ell * U / V * K["vx"]
    return slip / _RAD, reach


def _finish(
    K: dict[str, Any], r: tuple[float, float, float, float], t: float, nev: int
) -> SpiralSolution:
    _, eg, eq, ell = r
    slip, reach = _geometry(K, t, ell, math)
    return SpiralSolution(eg + eq, eg, eq, t, ell, slip, reach, nev, 0, reach)


# ----------------------------------------------------------------------- arrays
def _G_array(
    t: F64, K: Mapping[str, Any], two: bool, x0: F64
) -> tuple[F64, F64, F64, F64, NDArray[np.bool_], NDArray[np.bool_]]:
    """The scalar ``_G`` on every row: (G, E_γ, E_q, ℓ*, feasible, ill-posed)."""
    tc = t + 1j * _EPS
    tr = _trig(tc, K, K["ser"], np)
    C = _coeffs(tr, K, two)
    Cr = tuple(np.real(z) for z in C)
    m03, m02, mu = Cr[7], Cr[8], Cr[9]
    inf = np.inf
    n = t.shape[0]
    lo = np.zeros(n)
    hi = np.full(n, inf)
    klo = np.zeros(n, dtype=bool)
    khi = np.zeros(n, dtype=bool)
    ok = np.ones(n, dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for m0 in (m03, m02) if two else (m03,):
            r = -m0 / mu
            up = (mu > 0.0) & (r > lo)
            lo, klo = np.where(up, r, lo), klo | up
            dn = (mu < 0.0) & (r < hi)
            hi, khi = np.where(dn, r, hi), khi | dn
            ok &= (mu != 0.0) | (m0 > 0.0)
        dx, dz = np.real(tr[1]), np.real(tr[2])
        ddx, ddz = np.imag(tr[1]) / _EPS, np.imag(tr[2]) / _EPS
        t0 = K["t00"] - np.arctan2(dz, dx)
        dt0 = -(dx * ddz - dz * ddx) / (dx * dx + dz * dz)
        aa, angQ = K["angw"], K["angQ"]
        use = K["lmax"] < hi
        hi, khi = np.where(use, K["lmax"], hi), khi & ~use
        w1, w2 = K["angA"] - np.pi - t0, aa - t0 - t
        w = np.maximum(w1, w2)
        dw = np.where(w1 >= w2, -dt0, -dt0 - 1.0)
        lw, dl = _ell_at(w, K, np)
        use2 = (w > aa) & (lw < hi)
        hi, khi = np.where(use2, lw, hi), khi & ~use2
        dhi = np.where(use2, dl * dw, 0.0)
        w = np.minimum(K["beta"] + np.pi - t0 - t, aa + np.pi - t0 - t)
        ok &= w > aa
        lw, dl = _ell_at(w, K, np)
        use = (w < angQ) & (lw > lo)
        lo, klo = np.where(use, lw, lo), klo & ~use
        dlo = np.where(use, dl * (-dt0 - 1.0), 0.0)
        ok &= lo < hi
        n0, n1, n2, n3, p0, p1, p2 = Cr[:7]
        bad = np.zeros(n, dtype=bool)
        for kind, at in ((klo, lo), (khi, hi)):
            nb = n0 + at * (n1 + at * (n2 + at * n3)) <= 0.0
            if two:
                nb |= p0 + at * (p1 + at * p2) < 0.0
            bad |= ok & kind & nb
        # ends: E falling at a geometric upper bound / rising at a lower bound
        fin = ok & ~khi & (hi < inf)
        _, _, d1h, _ = _dE(np.where(fin, hi, 1.0), Cr)
        at_hi = fin & (d1h <= 0.0)
        _, _, d1l, _ = _dE(np.where(ok & ~klo, lo, 1.0), Cr)
        at_lo = ok & ~klo & ~at_hi & (d1l >= 0.0)
        a, b = lo, hi
        x = np.where((lo < x0) & (x0 < hi), x0, np.minimum(0.5 * (lo + hi), 2.0 * lo + K["H"]))
        # Newton on the rows still iterating only: the iterating rows are gathered into
        # a dense sub-block and shrunk as they converge (the same arithmetic per row)
        idx = np.flatnonzero(~(~ok | at_hi | at_lo))
        Cs = tuple(z[idx] for z in Cr)
        xs, a, b = x[idx], a[idx], b[idx]
        for _ in range(_NNEWTON):
            if idx.size == 0:
                break
            eg, eq, d1, d2 = _dE(xs, Cs)
            done = np.abs(d1) * xs <= _LTOL * np.abs(eg + eq)
            neg = d1 < 0.0
            a = np.where(neg & ~done, xs, a)
            b = np.where(~neg & ~done, xs, b)
            xn = np.where(d2 > 0.0, xs - d1 / d2, -1.0)
            done |= np.abs(xn - xs) <= _LTOL * xs
            out = ~((a < xn) & (xn < b))
            xn = np.where(out, np.where(b < inf, 0.5 * (a + b), 2.0 * xs), xn)
            xs = np.where(done, xs, xn)
            if done.any():
                x[idx] = xs
                keep = ~done
                idx, xs, a, b = idx[keep], xs[keep], a[keep], b[keep]
                Cs = tuple(z[keep] for z in Cs)
        x[idx] = xs
        x = np.where(at_hi, hi, np.where(at_lo, lo, x))
        eg, eq, _, _ = _dE(x, Cr)
        dxs = np.where(at_hi, dhi, np.where(at_lo, dlo, 0.0))
        xc = x + 1j * _EPS * dxs
        n0c, n1c, n2c, n3c, p0c, p1c, p2c, m03c, m02c, muc = C
        e = (n0c + xc * (n1c + xc * (n2c + xc * n3c))) / (m03c + muc * xc)
        if two:
            e = e + (p0c + xc * (p1c + xc * p2c)) / (m02c + muc * xc)
        G = np.imag(e) / _EPS
    return G, eg, eq, x, ok, bad


def _G_live(
    t: F64, K: Mapping[str, Any], two: bool, x0: F64, live: NDArray[np.bool_]
) -> tuple[F64, F64, F64, F64, NDArray[np.bool_], NDArray[np.bool_]]:
    """``_G_array`` on the ``live`` rows only (gathered into a dense sub-block when they
    are fewer than all); the other rows read as inadmissible (NaN, not ok, not ill)."""
    n = t.shape[0]
    if live.all():
        return _G_array(t, K, two, x0)
    idx = np.flatnonzero(live)
    Ks: dict[str, Any] = {}
    for key, v in K.items():
        if key == "cut":
            Ks[key] = v
        elif key == "ser":
            Ks[key] = tuple([z[idx] for z in part] for part in v)
        else:
            Ks[key] = v[idx]
    r = _G_array(t[idx], Ks, two, x0[idx])
    out: list[Any] = []
    for j, z in enumerate(r):
        full = np.zeros(n, dtype=bool) if j >= 4 else np.full(n, np.nan)
        full[idx] = z
        out.append(full)
    return out[0], out[1], out[2], out[3], out[4], out[5]


def solve_spiral(c: Mapping[str, ArrayLike]) -> SpiralSolution:
    """The critical mechanism for arrays of scenes (broadcast together), vectorised.

    The algorithm of :func:`solve_spiral_scalar` on all rows at once: a fixed number
    of samples and of safeguarded steps; each evaluation runs on the rows still
    iterating only, gathered into a dense sub-block (converged rows are frozen). Rows
    without an admissible mechanism, or where the family is ill-posed, are NaN.
    """
    cols = {key: np.asarray(v, dtype=np.float64) for key, v in c.items()}
    shape = np.broadcast_shapes(*(np.shape(v) for v in cols.values()))
    n = int(np.prod(shape)) if shape else 1
    flat = {key: np.broadcast_to(v, shape).reshape(n) for key, v in cols.items()}
    two = bool(np.any(flat["backfill.surcharge"] > 0) or np.any(flat["soil.cohesion"] > 0))
    inf = np.full(n, np.inf)
    with np.errstate(all="ignore"):
        free = _solve_family(_constants(flat, np, inf), two, n)
        W = flat.get("backfill.width", inf)
        narrow = (np.inf > W) & narrow_domain(flat)
        if not narrow.any():
            return _pack(free, np.zeros(n, dtype=np.int64), free[6], shape)
        Wn = np.where(narrow, W, np.inf)
        cons = _solve_family(_constants(flat, np, np.where(Wn < free[6], Wn, np.inf)), two, n)
        cut = _solve_family(_constants_cut(flat, np, np.where(narrow, W, 1.0)), two, n)
        use = narrow & ((cut[0] < cons[0]) | (np.isnan(cons[0]) & ~np.isnan(cut[0])))
        out = [np.where(use, x, y) for x, y in zip(cut, cons, strict=True)]
        out[7] = (
            free[7] + np.where(narrow & (Wn < free[6]), cons[7], 0) + np.where(narrow, cut[7], 0)
        )
    return _pack(out, use.astype(np.int64), free[6], shape)


def _pack(v: list[Any], regime: Any, width: Any, shape: tuple[int, ...]) -> SpiralSolution:
    r = [np.reshape(x, shape) for x in (*v, regime, width)]
    return SpiralSolution(
        thrust=r[0], thrust_gamma=r[1], thrust_q=r[2], theta=r[3], ell=r[4],
        slip_angle=r[5], reach=r[6], evaluations=r[7], regime=r[8], critical_width=r[9],
    )  # fmt: skip


def _solve_family(K0: dict[str, Any], two: bool, n: int) -> list[Any]:
    K: dict[str, Any] = {
        key: (v if key == "cut" else np.broadcast_to(np.asarray(v, dtype=np.float64), (n,)))
        for key, v in K0.items()
    }
    K["ser"] = _series(K["k"], np)
    parts = []
    for i in range(0, n, _BLOCK):  # blocks small enough to stay in cache
        Kb = {key: (v if key == "cut" else v[i : i + _BLOCK]) for key, v in K.items()
              if key != "ser"}  # fmt: skip
        Kb["ser"] = tuple([c[i : i + _BLOCK] for c in part] for part in K["ser"])
        parts.append(_solve_rows(Kb, two, min(_BLOCK, n - i)))
    return [np.concatenate([p[j] for p in parts]) for j in range(len(parts[0]))]


def _solve_rows(K: dict[str, Any], two: bool, n: int) -> tuple[Any, ...]:
    inf = np.inf
    a, Ga = np.zeros(n), np.full(n, -inf)
    b, Gb = np.full(n, np.pi), np.full(n, inf)
    ega, eqa, la = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    egb, eqb, lb = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    fa = np.zeros(n, dtype=bool)  # a feasible point sits at a
    fb = np.zeros(n, dtype=bool)
    seen = np.zeros(n, dtype=bool)
    found = np.zeros(n, dtype=bool)
    bad = np.zeros(n, dtype=bool)
    x0 = np.full(n, -1.0)
    nev = np.zeros(n, dtype=np.int64)
    jj = np.asarray(K["start"], dtype=np.int64).copy()
    mode = np.zeros(n, dtype=np.int8)  # as in _solve_scalar
    for _ in range(_NSAMPLE + 1):
        found |= jj >= _NSAMPLE  # beyond the last sample: the far end, b = π
        if found.all():
            break
        t = np.minimum(jj, _NSAMPLE - 1) * _STEP
        live = ~found
        G, eg, eq, ell, ok, ill = _G_live(t, K, two, x0, live)
        nev += live
        bad |= live & ill
        x0 = np.where(live & ok, ell, x0)
        neg = live & ok & (G < 0.0)
        pos = live & ok & ~(G < 0.0)
        bad_ = live & ~ok
        # the first sample inadmissible: scan up from 0
        fb0 = bad_ & (mode == 0)
        a = np.where(fb0, t, a)
        # scanning from 0
        m2 = live & (mode == 2)
        stop_r = m2 & bad_ & seen
        b = np.where(stop_r, t, b)
        a = np.where(m2 & bad_ & ~seen, t, a)
        # up / down / first / scan: admissible samples
        a, Ga = np.where(neg, t, a), np.where(neg, G, Ga)
        ega, eqa, la = np.where(neg, eg, ega), np.where(neg, eq, eqa), np.where(neg, ell, la)
        fa |= neg
        b, Gb = np.where(pos, t, b), np.where(pos, G, Gb)
        egb, eqb, lb = np.where(pos, eg, egb), np.where(pos, eq, eqb), np.where(pos, ell, lb)
        fb |= pos
        # inadmissible beyond a bracket end (up: b, down: a)
        up_, dn_ = live & (mode == 1), live & (mode == -1)
        b = np.where(up_ & bad_, t, b)
        a = np.where(dn_ & bad_, t, a)
        seen |= live & ok
        done = (
            stop_r
            | (m2 & pos)
            | ((up_ | dn_) & bad_)
            | (dn_ & neg)
            | (pos & ((mode == 1) | (jj == 0)) & (mode != 2))
        )
        # next sample
        nj = np.where(fb0, np.where(jj == 0, 1, 0), jj)
        nj = np.where(live & ~fb0 & (neg | (m2 & bad_ & ~seen)), jj + 1, nj)
        nj = np.where(live & pos & (mode != 2), jj - 1, nj)
        nmode = np.where(fb0, 2, mode)
        nmode = np.where(live & (mode != 2) & ~fb0 & neg, 1, nmode)
        nmode = np.where(live & (mode != 2) & pos, -1, nmode)
        found |= done
        jj = np.where(found, jj, nj)
        mode = np.where(found, mode, nmode).astype(np.int8)
    plane = fb & (b == 0.0)
    side = np.zeros(n, dtype=np.int8)
    frozen = plane | ~seen
    for _ in range(_NREFINE):
        frozen |= b - a <= _XTOL * (1.0 + b)
        frozen |= np.minimum(np.abs(Ga), np.abs(Gb)) <= _GTOL * np.where(fa, ega, egb)
        if frozen.all():
            break
        fin = (Ga > -inf) & (Gb < inf)
        x = np.where(fin, b - Gb * (b - a) / (Gb - Ga), 0.5 * (a + b))
        x = np.where((a < x) & (x < b), x, 0.5 * (a + b))
        x = np.where(frozen, 0.5 * (a + b), x)
        G, eg, eq, ell, ok, ill = _G_live(x, K, two, x0, ~frozen)
        nev += ~frozen
        bad |= ~frozen & ill
        gx = np.where(ok, G, np.where(fa, inf, -inf))
        x0 = np.where(ok & ~frozen, ell, x0)
        neg = ~frozen & (gx < 0.0)
        pos = ~frozen & ~(gx < 0.0)
        allfin = (Ga > -inf) & (Gb < inf) & np.isfinite(gx)
        mb = 1.0 - gx / Ga
        Gb = np.where(neg & (side == -1) & allfin, Gb * np.where(mb > 0.0, mb, 0.5), Gb)
        ma = 1.0 - gx / Gb
        Ga = np.where(pos & (side == 1) & allfin, Ga * np.where(ma > 0.0, ma, 0.5), Ga)
        a, Ga = np.where(neg, x, a), np.where(neg, gx, Ga)
        ega, eqa, la = np.where(neg, eg, ega), np.where(neg, eq, eqa), np.where(neg, ell, la)
        fa = np.where(neg, ok, fa)
        b, Gb = np.where(pos, x, b), np.where(pos, gx, Gb)
        egb, eqb, lb = np.where(pos, eg, egb), np.where(pos, eq, eqb), np.where(pos, ell, lb)
        fb = np.where(pos, ok, fb)
        side = np.where(neg, -1, np.where(pos, 1, side)).astype(np.int8)
    use_a = fa & (~fb | (ega + eqa <= egb + eqb))
    eg = np.where(use_a, ega, egb)
    eq = np.where(use_a, eqa, eqb)
    ell = np.where(use_a, la, lb)
    theta = np.where(use_a, a, b)
    nan = ~seen | bad | ~(fa | fb)
    # the plane limit against a secondary minimum, as in _solve_scalar
    check = ~nan & ~plane
    if check.any():
        _, eg0, eq0, ell0, ok0, _ = _G_live(np.zeros(n), K, two, x0, check)
        nev += check
        lower = check & ok0 & (eg0 + eq0 < eg + eq)
        eg, eq = np.where(lower, eg0, eg), np.where(lower, eq0, eq)
        ell, theta = np.where(lower, ell0, ell), np.where(lower, 0.0, theta)
    eg, eq = np.where(nan, np.nan, eg), np.where(nan, np.nan, eq)
    slip, reach = _geometry(K, theta, np.where(nan, 1.0, ell), np)
    return eg + eq, eg, eq, theta, ell, slip, np.where(nan, np.nan, reach), nev


# ----------------------------------------------------------------------- plugin
def _domain_reason(
    mode: str, phi: float, delta: float, alpha: float, beta: float, c: float, q: float = 0.0
) -> str | None:
    """Why the mechanism does not treat these inputs (None if it does)."""
    if mode == "active":
        return _active_reason(phi, delta, alpha, beta, c, q)
    if mode != "passive":
        return f"treats passive and active pressure only, not {mode} (use at-rest)"
    if c > 0 and beta != 0:
        return "treats cohesion on level ground only (backfill.slope = 0 with soil.cohesion > 0)"
    return _range_reason(DOMAIN, phi, alpha, beta, "")


def _range_reason(
    domain: Mapping[str, tuple[float, float]], phi: float, alpha: float, beta: float, tag: str
) -> str | None:
    """Why φ, α or β lies outside ``domain`` (None if none does); ``tag`` heads the text."""
    lo, hi = domain["friction_angle"]
    if not lo <= phi <= hi:
        return f"{tag}needs {lo:g} <= soil.friction_angle φ <= {hi:g}, got {phi:g}"
    lo, hi = domain["batter"]
    if not lo <= alpha <= hi:
        return f"{tag}needs {lo:g} <= wall.batter α <= {hi:g}, got {alpha:g} (use coulomb)"
    lo, hi = domain["slope_over_phi"]
    if not lo * phi <= beta <= hi * phi:
        return (
            f"{tag}needs {lo:g}·φ <= backfill.slope β <= {hi:g}·φ "
            f"({lo * phi:.4g} … {hi * phi:.4g}), got {beta:g} (use coulomb)"
        )
    return None


def _active_reason(
    phi: float, delta: float, alpha: float, beta: float, c: float, q: float
) -> str | None:
    """Why the active family does not treat these inputs (None if it does)."""
    why = _range_reason(ACTIVE_DOMAIN, phi, alpha, beta, "active: ")
    if why is not None:
        return why
    if delta < beta:
        return (
            f"active: needs wall.friction_angle δ >= backfill.slope β = {beta:g} "
            f"(got δ = {delta:g}: the family lies below Coulomb's plane there; use coulomb)"
        )
    if c > 0 and beta != 0:
        return (
            "active: treats cohesion on level ground only "
            "(backfill.slope = 0 with soil.cohesion > 0)"
        )
    return None


class LogSpiral(FailureMechanism):
    """Log-spiral from the heel to the Rankine zone: free centre (passive), Terzaghi's
    centre on the Rankine boundary (active); δ, α, β, q, c."""

    name = "log-spiral"
    title = "Log-spiral + Rankine zone (passive: free centre; active: Terzaghi; δ, α, β, q, c)"
    references = (
        "K. Terzaghi (1943), Theoretical Soil Mechanics, ch. VII (log-spiral method)",
        "J. Kérisel and E. Absi (1990), Active and passive earth pressure tables",
        "docs/theory/log-spiral.md (the two-parameter family and its derivation)",
        "docs/theory/log-spiral.md, Active pressure (Terzaghi's active construction)",
    )
    modes = ("passive", "active")
    cost = 3
    vectorised = True
    reference = "earthpressure.testing.oracles:log_spiral"

    def _refusal(self, scene: Scene) -> str | None:
        """Why the scene is outside the mechanism's domain (checks before any solve)."""
        if scene.mode not in self.modes:
            return f"treats passive and active pressure only, not {scene.mode} (use at-rest)"
        if scene.seismic.active:
            return "does not treat seismic loading (kh, kv != 0)"
        return _domain_reason(
            scene.mode,
            scene.soil.friction_angle,
            scene.wall.friction_angle,
            scene.wall.batter,
            scene.backfill.slope,
            scene.soil.cohesion,
            scene.backfill.surcharge,
        )

    def applies(self, scene: Scene) -> Applicability:
        r = self._refusal(scene)
        if r:
            return Applicability.no(r)
        try:
            sol = self._solve(scene)
        except MechanismNotApplicableError as exc:
            return Applicability.no(exc.reason)
        width = scene.backfill.width
        if scene.mode == "active":
            if width is not None and width < sol.critical_width:
                return Applicability.yes(
                    f"backfill.width B = {width:g} m < reach {sol.critical_width:.4g} m: the "
                    "fixed wall cuts the active mechanism, not treated (use narrow-wedge)",
                    exact=False,
                )
            sp = scene.peak_displacement
            if sp is not None and width is not None and scene.wall.displacement > sp:
                return Applicability.yes(
                    "S > Sp: ignores the strain softening of the backfill (use narrow-wedge)",
                    exact=False,
                )
            return Applicability.yes()
        cut_ignored = not narrow_domain(scene_columns(scene))
        if width is not None and width < sol.critical_width and cut_ignored:
            return Applicability.yes(
                f"backfill.width B = {width:g} m < reach {sol.critical_width:.4g} m: the "
                "fixed wall is treated for vertical walls, level ground and c = 0 only "
                "(use narrow-wedge)",
                exact=False,
            )
        sp = scene.peak_displacement
        if sp is not None and width is not None and scene.wall.displacement > sp:
            return Applicability.yes(
                "S > Sp: ignores the strain softening of the backfill (use narrow-wedge)",
                exact=False,
            )
        phi, d = scene.soil.friction_angle, scene.wall.friction_angle
        if d > phi / 3:
            return Applicability.yes(
                f"curved slip surface: the planar Coulomb wedge overestimates Kp for "
                f"δ = {d:g} > φ/3 = {phi / 3:.4g}"
            )
        return Applicability.yes()

    @staticmethod
    def _solve(scene: Scene) -> SpiralSolution:
        if scene.mode == "active":
            return solve_spiral_active_scalar(scene_columns(scene))
        return solve_spiral_scalar(scene_columns(scene))

    def solve(self, scene: Scene) -> Result:
        t0 = time.perf_counter()
        r = self._refusal(scene)
        if r:
            raise MechanismNotApplicableError(self.name, r)
        sol = self._solve(scene)
        if scene.mode == "active":
            return self._active_result(scene, sol, t0)
        H, g = scene.wall.height, scene.soil.unit_weight
        d, a = scene.wall.friction_angle, scene.wall.batter
        notes = []
        if sol.theta == 0.0:
            notes.append("critical surface: the plane limit (plane from the heel + Rankine zone)")
        else:
            notes.append(
                f"critical surface: log-spiral over Θ = {sol.theta / _RAD:.4g}° to the Rankine zone"
            )
        width = scene.backfill.width
        if width is not None and width < sol.critical_width:
            if not narrow_domain(scene_columns(scene)):
                notes.append(
                    f"the fixed wall at B = {width:g} m cuts the mechanism (reach "
                    f"{sol.critical_width:.4g} m): not taken into account (α, β or c != 0)"
                )
            elif sol.regime == 1:
                notes.append(
                    f"narrow backfill: the spiral meets the fixed wall at {sol.ell:.4g} m below "
                    f"its top (its thrust: Coulomb's Kp(φ, δ1)); critical width "
                    f"{sol.critical_width:.4g} m"
                )
            else:
                notes.append(
                    f"narrow backfill: the Rankine zone is confined by the fixed wall; critical "
                    f"width {sol.critical_width:.4g} m"
                )
        notes += _limit_state_notes(scene)
        return linear_result(
            mechanism=self.name,
            mode=scene.mode,
            height=H,
            unit_weight=g,
            thrust_gamma=float(sol.thrust_gamma),
            thrust_q=float(sol.thrust_q),
            inclination=d - a,
            slip_angle=float(sol.slip_angle),
            friction_angle=scene.soil.friction_angle,
            notes=notes,
            details={
                "K": float(sol.thrust_gamma) / (0.5 * g * H * H),
                "spiral_angle": float(sol.theta) / _RAD,
                "regime": "fixed-wall" if sol.regime == 1 else "rankine-zone",
                # |AD| on the Rankine boundary, or the fixed wall's height above F
                "end_length": float(sol.ell),
                "critical_width": float(sol.critical_width),
                "evaluations": int(sol.evaluations),
            },
            elapsed=time.perf_counter() - t0,
        )

    def _active_result(self, scene: Scene, sol: SpiralSolution, t0: float) -> Result:
        H, g = scene.wall.height, scene.soil.unit_weight
        d, a = scene.wall.friction_angle, scene.wall.batter
        notes = []
        if sol.theta == 0.0:
            notes.append(
                "critical surface: the plane limit (Rankine's slip plane from the heel + "
                "Rankine zone)"
            )
        else:
            notes.append(
                f"critical surface: log-spiral over Θ = {sol.theta / _RAD:.4g}° to the Rankine "
                "active zone, centre on its boundary (Terzaghi)"
            )
        width = scene.backfill.width
        if width is not None and width < sol.critical_width:
            notes.append(
                f"the fixed wall at B = {width:g} m cuts the mechanism (reach "
                f"{sol.critical_width:.4g} m): not taken into account"
            )
        notes += _limit_state_notes(scene)
        zc = float(sol.crack)
        details = {
            "K": float(sol.thrust_gamma) / (0.5 * g * H * H),
            "spiral_angle": float(sol.theta) / _RAD,
            "regime": "rankine-zone",
            "end_length": float(sol.ell),  # |AD| on the Rankine boundary
            "critical_width": float(sol.critical_width),
            "evaluations": int(sol.evaluations),
        }
        if scene.soil.cohesion > 0:
            details["tension_crack_depth"] = zc
        if zc == 0.0:
            return linear_result(
                mechanism=self.name,
                mode=scene.mode,
                height=H,
                unit_weight=g,
                thrust_gamma=float(sol.thrust_gamma),
                thrust_q=float(sol.thrust_q),
                inclination=d + a,
                slip_angle=float(sol.slip_angle),
                friction_angle=scene.soil.friction_angle,
                notes=notes,
                details=details,
                elapsed=time.perf_counter() - t0,
            )
        # tension crack: no pressure above zc; below it E_γ triangular and E_q uniform on
        # the wall's remaining height h = H − zc
        notes.append(
            f"tension crack to {zc:.4g} m: the mechanism below it, the cracked layer a "
            "surcharge (no pressure above it)"
        )
        h, eg, eq = H - zc, float(sol.thrust_gamma), float(sol.thrust_q)
        e = eg + eq
        z = np.unique(np.concatenate([np.linspace(0.0, H, 41), [zc]]))
        pz = np.where(z >= zc, (2.0 * eg / (h * h)) * (z - zc) + eq / h, 0.0) if h > 0 else 0 * z
        r = math.radians(d + a)
        return Result(
            mechanism=self.name,
            mode=scene.mode,
            thrust=e,
            horizontal_thrust=e * math.cos(r),
            vertical_thrust=e * math.sin(r),
            coefficient=e / (0.5 * g * H * H),
            slip_angle=float(sol.slip_angle),
            friction_angle=scene.soil.friction_angle,
            application_height=(eg * h / 3 + eq * h / 2) / e if e > 0 else 0.0,
            pressure=PressureProfile(z, pz, pz * math.cos(r)),
            notes=tuple(notes),
            details=details,
            elapsed=time.perf_counter() - t0,
        )

    def solve_many(self, columns: Mapping[str, ArrayLike], *, mode: str) -> dict[str, NDArray[Any]]:
        """Vectorised solve over ``scene_columns``-style columns (see ``earthpressure.sweep``).

        Raises ``InvalidInputError`` naming the first row outside the mechanism's domain
        or without an admissible mechanism.
        """
        if mode not in self.modes:
            raise MechanismNotApplicableError(
                self.name, f"treats passive and active pressure only, not {mode} (use at-rest)"
            )
        c = {k: np.asarray(v, dtype=np.float64) for k, v in columns.items()}
        require_zero(self.name, c, ("seismic.kh", "seismic.kv"))
        _check_columns(c, mode)
        sol = solve_spiral_active(c) if mode == "active" else solve_spiral(c)
        thrust = np.asarray(sol.thrust)
        if not np.all(np.isfinite(thrust)):
            i = int(np.flatnonzero(~np.isfinite(thrust.reshape(-1)))[0])
            raise InvalidInputError(
                f"row[{i}]", "scene", "a scene where the log-spiral family is well-posed"
            )
        H, g = c["wall.height"], c["soil.unit_weight"]
        sign = 1.0 if mode == "active" else -1.0  # the wall friction: up (active), down
        incl = (c["wall.friction_angle"] + sign * c["wall.batter"]) * _RAD
        eg, eq = sol.thrust_gamma, sol.thrust_q
        out: dict[str, NDArray[Any]] = {
            "thrust": thrust,
            "thrust_gamma": eg,
            "thrust_q": eq,
            "horizontal_thrust": thrust * np.cos(incl),
            "vertical_thrust": thrust * np.sin(incl),
            "coefficient": thrust / (0.5 * g * H * H),
            "slip_angle": sol.slip_angle,
            "friction_angle": np.broadcast_to(c["soil.friction_angle"], np.shape(thrust)).astype(
                np.float64
            ),
            "application_height": _lever(eg, eq, thrust, H - sol.crack)
            if mode == "active"
            else (eg * H / 3 + eq * H / 2) / thrust,
            "spiral_angle": sol.theta / _RAD,
            "critical_width": sol.critical_width,
            # the names, as in solve()'s details (code 1: the fixed wall; 0: the Rankine zone)
            "regime": np.where(np.asarray(sol.regime) == 1, "fixed-wall", "rankine-zone"),
        }
        if mode == "active":  # as solve()'s details (0: no crack)
            out["tension_crack_depth"] = np.asarray(sol.crack, dtype=np.float64)
        return out


def _lever(eg: Any, eq: Any, e: Any, h: Any) -> Any:
    """Height above the heel of E_γ at h/3 and E_q at h/2 (0 where E = 0: cracked)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(e > 0, (eg * h / 3 + eq * h / 2) / e, 0.0)


def _limit_state_notes(scene: Scene) -> list[str]:
    """What both modes' results say of the inputs the mechanism does not use."""
    notes = []
    if scene.wall.displacement > 0:
        notes.append("limit state: the displacement S is not used (fully mobilised)")
    if scene.soil.softening is not None:
        notes.append("peak friction angle used; softening is treated by narrow-wedge")
    if scene.soil.cohesion > 0:
        notes.append("no wall adhesion assumed (conservative)")
    return notes


def _check_columns(c: Mapping[str, NDArray[np.float64]], mode: str) -> None:
    """Refuse (naming the first bad row) rows outside the mechanism's domain."""
    keys = ("soil.friction_angle", "wall.friction_angle", "wall.batter", "backfill.slope")
    arrs = np.broadcast_arrays(*(c[k] for k in keys), c["soil.cohesion"], c["backfill.surcharge"])
    p, d, a, b, coh, q = (np.reshape(x, -1) for x in arrs)
    dom = ACTIVE_DOMAIN if mode == "active" else DOMAIN
    (plo, phi_), (alo, ahi), (blo, bhi) = (
        dom["friction_angle"],
        dom["batter"],
        dom["slope_over_phi"],
    )
    bad = (
        ((coh > 0) & (b != 0))
        | ~((plo <= p) & (p <= phi_))
        | ~((alo <= a) & (a <= ahi))
        | ~((blo * p <= b) & (b <= bhi * p))
    )
    if mode == "active":
        bad |= d < b
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        reason = _domain_reason(mode, p[i], d[i], a[i], b[i], coh[i], q[i]) or "outside the domain"
        raise InvalidInputError(f"row[{i}]", "scene", reason)


@hookimpl
def ep_register_mechanisms(register):  # type: ignore[no-untyped-def]
    register(LogSpiral)


# ======================================================================= active
# Terzaghi's construction for active pressure (docs/theory/log-spiral.md, "Active
# pressure"): the spiral r = r_B e^{−kτ} (k = tan φ: the radius shrinks as it turns
# counter-clockwise from the heel) ends at D on the boundary L_A of Rankine's *active*
# zone with its centre O on L_A, so that it meets the zone's rising slip line at D
# without a kink. One parameter, Θ; the thrust is the maximum over Θ. Every formula of
# the passive family holds with k → −k, Rankine's active stress, the wall friction and
# the cohesion on the spiral reversed (they resist the soil's descent).

#: Θ is sampled at 0, _ASTEP, 2·_ASTEP, ... (at most _ANSAMPLE samples) to bracket the
#: maximum (the first sign change of dE/dΘ from + to −)
_ASTEP = 0.1
_ANSAMPLE = 16
#: then refined until the bracket is narrower than _AXTOL (1 + Θ) or |dE/dΘ| < _AGTOL·E
_AXTOL = 1e-10
_AGTOL = 1e-12
_ANREFINE = 40


def _constants_active(c: Mapping[str, Any], xp: Any) -> dict[str, Any]:
    """Per-scene constants of the active family (``xp`` = math or numpy): the keys of
    :func:`_constants`, with Rankine's active stress, L_A the descending slip line of the
    active zone through the wall top, k = −tan φ, the wall friction upwards on the soil
    and the cohesion on the spiral and Bell's term reversed."""
    H, g = c["wall.height"], c["soil.unit_weight"]
    q, coh = c["backfill.surcharge"], c["soil.cohesion"]
    p = c["soil.friction_angle"] * _RAD
    dl = c["wall.friction_angle"] * _RAD
    al = c["wall.batter"] * _RAD
    be = c["backfill.slope"] * _RAD
    atan2 = xp.arctan2 if xp is np else math.atan2
    cb, sb = xp.cos(be), xp.sin(be)
    sq = xp.sin(p + be) * xp.sin(p - be)
    rr = xp.sqrt(xp.maximum(sq, 0.0) if xp is np else max(sq, 0.0))
    ka = (cb - rr) / (cb + rr)  # Rankine's active ratio on the slope
    sxx, sxz, szz = ka * cb * cb, ka * sb * cb, 1.0 + ka * sb * sb
    # major principal direction in (0, π) (near the vertical); the slip lines make
    # 45° − φ/2 with it: the descending one through A (L_A, direction u, pointing into
    # the backfill and down) and the rising one from D to the surface (direction v)
    th1 = 0.5 * atan2(2.0 * sxz, sxx - szz)
    th1 = xp.mod(th1, math.pi) if xp is np else th1 % math.pi
    au = th1 + (0.25 * math.pi - 0.5 * p) - math.pi
    av = th1 - (0.25 * math.pi - 0.5 * p)
    ax = -H * xp.tan(al)
    ux, uz, vx, vz = xp.cos(au), xp.sin(au), xp.cos(av), xp.sin(av)
    k = -xp.tan(p)
    return {
        "H": H, "g": g, "q": q, "c": -coh, "k": k, "beta": be,
        "ax": ax, "az": H, "ux": ux, "uz": uz, "vx": vx, "vz": vz,
        "Qx": ax, "Qz": H, "wx": ux, "wz": uz, "cut": False, "W": math.inf,
        "sxx": sxx, "sxz": sxz, "szz": szz, "cc": -2.0 * coh * xp.sqrt(ka), "ka": ka,
        "gx": xp.tan(be), "fx": xp.cos(dl + al), "fz": xp.sin(al + dl),
        "nx": xp.cos(al), "nz": xp.sin(al), "t00": atan2(1.0, k),
    }  # fmt: skip


def _active_eval(t: Any, K: Mapping[str, Any], two: bool, xp: Any) -> tuple[Any, ...]:
    """(dE/dΘ, E_γ, E_q, ℓ, admissible) of the member Θ = t (float or array, real).

    ℓ = |AD| follows from the centre lying on L_A: with P = D ⊘ d̃ = −sin Θ·O,
    (P + sin Θ·A) × u = 0, linear in ℓ. dE/dΘ by the complex step through ℓ(Θ).
    """
    tc = complex(t, _EPS) if xp is not np else t + 1j * _EPS
    tr = _trig(tc, K, K.get("ser"), xp)
    C = _coeffs(tr, K, two)
    s, dtx, dtz = tr[0], tr[1], tr[2]
    nd = dtx * dtx + dtz * dtz
    ax, az, ux, uz = K["ax"], K["az"], K["ux"], K["uz"]
    P0x, P0z = (ax * dtx + az * dtz) / nd, (az * dtx - ax * dtz) / nd
    P1x, P1z = (ux * dtx + uz * dtz) / nd, (uz * dtx - ux * dtz) / nd
    ell = -(s * (ax * uz - az * ux) + (P0x * uz - P0z * ux)) / (P1x * uz - P1z * ux)
    n0, n1, n2, n3, p0, p1, p2, m03, m02, mu = C
    m3, m2 = m03 + mu * ell, m02 + mu * ell
    eg = (n0 + ell * (n1 + ell * (n2 + ell * n3))) / m3
    eq = (p0 + ell * (p1 + ell * p2)) / m2 if two else 0.0 * eg
    # the spiral leaves the heel into the soil: its tangent at B, at arg P + atan(1/k)
    # (−sin Θ·O = P), has a positive component along the wall's normal (cos α, sin α)
    Px, Pz = (P0x + ell * P1x).real, (P0z + ell * P1z).real
    atan2 = np.arctan2 if xp is np else math.atan2
    wB = atan2(Pz, Px) + K["t00"]
    lr, m3r, m2r = ell.real, m3.real, m2.real
    ok = (lr > 0.0) & (m3r > 0.0) & (xp.cos(wB) * K["nx"] + xp.sin(wB) * K["nz"] > 0.0)
    if two:
        ok = ok & (m2r > 0.0)
    e = eg + eq
    G = e.imag / _EPS
    return G, eg.real, eq.real if two else 0.0 * eg.real, lr, ok


def _active_G(t: float, K: dict[str, Any], two: bool) -> tuple[float, float, float, float] | None:
    if t < _TSER and "ser" not in K:
        K["ser"] = _series(K["k"], math)
    G, eg, eq, ell, ok = _active_eval(t, K, two, math)
    return (G, eg, eq, ell) if ok and math.isfinite(G) else None


def _solve_active_scalar(
    K: dict[str, Any], two: bool, xtol: float = _AXTOL, gtol: float = _AGTOL
) -> SpiralSolution:
    """The maximum of E(Θ) over Terzaghi's active family (plain floats)."""
    r0 = _active_G(0.0, K, two)
    nev = 1
    if r0 is None:
        raise MechanismNotApplicableError("log-spiral", "no admissible active mechanism")
    if r0[0] <= 0.0:  # E falls as the spiral curves: the plane limit is the maximum
        return _finish(K, r0, 0.0, nev)
    a, ra, b, rb = 0.0, r0, math.nan, None
    for j in range(1, _ANSAMPLE + 1):
        t = j * _ASTEP
        r = _active_G(t, K, two)
        nev += 1
        if r is not None and r[0] > 0.0:
            a, ra = t, r
            continue
        b, rb = t, r
        break
    if math.isnan(b):
        raise MechanismNotApplicableError(
            "log-spiral", f"dE/dΘ > 0 up to Θ = {a / _RAD:.4g}°: no maximum found"
        )
    # regula falsi with the Anderson–Björck correction on dE/dΘ; an inadmissible Θ lies
    # beyond the admissible end next to it (counts as dE/dΘ < 0)
    Ga, Gb = ra[0], (rb[0] if rb is not None else -math.inf)
    side = 0
    for _ in range(_ANREFINE):
        if b - a <= xtol * (1.0 + b) or min(Ga, -Gb) <= gtol * (ra[1] + ra[2]):
            break
        x = b - Gb * (b - a) / (Gb - Ga) if Gb > -math.inf else 0.5 * (a + b)
        if not a < x < b:
            x = 0.5 * (a + b)
        r = _active_G(x, K, two)
        nev += 1
        gx = -math.inf if r is None else r[0]
        if gx > 0.0:
            if side == 1 and Gb > -math.inf:
                m = 1.0 - gx / Ga
                Gb *= m if m > 0.0 else 0.5
            a, Ga, ra, side = x, gx, r, 1  # type: ignore[assignment]
        else:
            if side == -1 and Gb > -math.inf and gx > -math.inf:
                m = 1.0 - gx / Gb
                Ga *= m if m > 0.0 else 0.5
            b, Gb, rb, side = x, gx, r, -1
    if rb is None:  # the bracket closed on the edge of the admissible family
        raise MechanismNotApplicableError(
            "log-spiral",
            f"the thrust still rises where the active family ends (Θ = {a / _RAD:.6g}°)",
        )
    # the end nearer the root of dE/dΘ (the smaller |dE/dΘ|; on a flat maximum the two
    # ends' E differ by rounding only, so "the larger E" would pick either at random)
    r, t = (ra, a) if Ga <= -Gb else (rb, b)
    if r0[1] + r0[2] > r[1] + r[2]:  # a secondary maximum below the plane limit
        r, t = r0, 0.0
    return _finish(K, r, t, nev)


def _take(K: Mapping[str, Any], idx: NDArray[np.intp]) -> dict[str, Any]:
    """The rows ``idx`` of the per-scene constants (series included)."""
    out: dict[str, Any] = {}
    for key, v in K.items():
        if key == "ser":
            out[key] = tuple([z[idx] for z in part] for part in v)
        elif isinstance(v, np.ndarray) and v.ndim == 1:
            out[key] = v[idx]
        else:
            out[key] = v
    return out


def _active_live(
    t: F64, K: Mapping[str, Any], two: bool, live: NDArray[np.bool_]
) -> tuple[F64, F64, F64, F64, NDArray[np.bool_]]:
    """:func:`_active_eval` on the ``live`` rows only (gathered into a dense block); the
    other rows read as inadmissible."""
    n = t.shape[0]
    idx = np.flatnonzero(live)
    G, eg, eq, ell = (np.full(n, np.nan) for _ in range(4))
    ok = np.zeros(n, dtype=bool)
    if idx.size:
        Ks = K if idx.size == n else _take(K, idx)
        g_, eg_, eq_, ell_, ok_ = _active_eval(t[idx], Ks, two, np)
        G[idx], eg[idx], eq[idx], ell[idx] = g_, eg_, eq_, ell_
        ok[idx] = ok_ & np.isfinite(g_)
    return G, eg, eq, ell, ok


def _solve_active_rows(
    K: dict[str, Any], two: bool, n: int, xtol: float = _AXTOL, gtol: float = _AGTOL
) -> list[Any]:
    """:func:`_solve_active_scalar` on all rows at once (the same samples and steps)."""
    inf = np.inf
    zero = np.zeros(n)
    G0, eg0, eq0, l0, ok0 = _active_live(zero, K, two, np.ones(n, dtype=bool))
    nev = np.ones(n, dtype=np.int64)
    plane = ok0 & (G0 <= 0.0)
    a, Ga, ega, eqa, la = zero.copy(), G0.copy(), eg0.copy(), eq0.copy(), l0.copy()
    b, Gb = np.full(n, np.nan), np.full(n, -inf)
    egb, eqb, lb = (np.full(n, np.nan) for _ in range(3))
    fb = np.zeros(n, dtype=bool)  # an admissible point sits at b
    live = ok0 & ~plane
    for j in range(1, _ANSAMPLE + 1):
        if not live.any():
            break
        t = np.full(n, j * _ASTEP)
        G, eg, eq, ell, ok = _active_live(t, K, two, live)
        nev += live
        up = live & ok & (G > 0.0)
        a, Ga = np.where(up, t, a), np.where(up, G, Ga)
        ega, eqa, la = np.where(up, eg, ega), np.where(up, eq, eqa), np.where(up, ell, la)
        stop = live & ~up
        b = np.where(stop, t, b)
        Gb = np.where(stop, np.where(ok, G, -inf), Gb)
        egb, eqb, lb = np.where(stop, eg, egb), np.where(stop, eq, eqb), np.where(stop, ell, lb)
        fb |= stop & ok
        live &= ~stop
    nan = ~ok0 | (~plane & np.isnan(b))
    frozen = plane | nan
    side = np.zeros(n, dtype=np.int8)
    for _ in range(_ANREFINE):
        frozen |= b - a <= xtol * (1.0 + b)
        frozen |= np.minimum(Ga, -Gb) <= gtol * (ega + eqa)
        if frozen.all():
            break
        x = np.where(Gb > -inf, b - Gb * (b - a) / (Gb - Ga), 0.5 * (a + b))
        x = np.where((a < x) & (x < b), x, 0.5 * (a + b))
        x = np.where(frozen, a, x)
        G, eg, eq, ell, ok = _active_live(x, K, two, ~frozen)
        nev += ~frozen
        gx = np.where(ok, G, -inf)
        pos = ~frozen & (gx > 0.0)
        neg = ~frozen & ~(gx > 0.0)
        fin = Gb > -inf
        ma = 1.0 - gx / Ga
        Gb = np.where(pos & (side == 1) & fin, Gb * np.where(ma > 0.0, ma, 0.5), Gb)
        mb = 1.0 - gx / Gb
        Ga = np.where(neg & (side == -1) & fin & (gx > -inf), Ga * np.where(mb > 0.0, mb, 0.5), Ga)
        a, Ga = np.where(pos, x, a), np.where(pos, gx, Ga)
        ega, eqa, la = np.where(pos, eg, ega), np.where(pos, eq, eqa), np.where(pos, ell, la)
        b, Gb = np.where(neg, x, b), np.where(neg, gx, Gb)
        egb, eqb, lb = np.where(neg, eg, egb), np.where(neg, eq, eqb), np.where(neg, ell, lb)
        fb = np.where(neg, ok, fb)
        side = np.where(pos, 1, np.where(neg, -1, side)).astype(np.int8)
    nan |= ~plane & ~fb  # the bracket closed on the edge of the admissible family
    use_b = ~plane & fb & (-Gb < Ga)  # the end nearer the root (as the scalar solve)
    eg = np.where(use_b, egb, ega)
    eq = np.where(use_b, eqb, eqa)
    ell = np.where(use_b, lb, la)
    theta = np.where(plane, 0.0, np.where(use_b, b, a))
    lower = ~plane & (eg0 + eq0 > eg + eq)  # the plane limit above a secondary maximum
    eg, eq = np.where(lower, eg0, eg), np.where(lower, eq0, eq)
    ell, theta = np.where(lower, l0, ell), np.where(lower, 0.0, theta)
    eg, eq = np.where(nan, np.nan, eg), np.where(nan, np.nan, eq)
    slip, reach = _geometry(K, theta, np.where(nan, 1.0, ell), np)
    return [eg + eq, eg, eq, theta, ell, slip, np.where(nan, np.nan, reach), nev]


def solve_spiral_active(c: Mapping[str, ArrayLike]) -> SpiralSolution:
    """The critical active mechanism for arrays of scenes (broadcast together),
    vectorised: the algorithm of :func:`solve_spiral_active_scalar` on all rows at once,
    in blocks, the tension crack included; rows without an admissible maximum are NaN."""
    cols = {key: np.asarray(v, dtype=np.float64) for key, v in c.items()}
    shape = np.broadcast_shapes(*(np.shape(v) for v in cols.values()))
    n = int(np.prod(shape)) if shape else 1
    flat = {key: np.broadcast_to(v, shape).reshape(n).copy() for key, v in cols.items()}
    with np.errstate(all="ignore"):
        out = _solve_active_flat(flat, n)
        crack = np.zeros(n)
        coh = flat["soil.cohesion"]
        rows = np.flatnonzero((coh > 0) & (out[2] < -_TENSION * out[0]))
        if rows.size:
            sub = {key: v[rows] for key, v in flat.items()}
            part, z = _with_crack_rows(sub, [x[rows] for x in out])
            for j in range(len(out)):
                out[j][rows] = part[j]
            crack[rows] = z
    sol = _pack(out, np.zeros(n, dtype=np.int64), out[6], shape)
    return _replace(sol, crack=np.reshape(crack, shape))


def _solve_active_flat(
    flat: dict[str, Any], n: int, xtol: float = _AXTOL, gtol: float = _AGTOL
) -> list[Any]:
    """[E, E_γ, E_q, Θ, ℓ, slip angle, reach, evaluations] of flat rows (no crack)."""
    two = bool(np.any(flat["backfill.surcharge"] > 0) or np.any(flat["soil.cohesion"] > 0))
    K0 = _constants_active(flat, np)
    K: dict[str, Any] = {
        key: (np.broadcast_to(np.asarray(v, dtype=np.float64), (n,)).copy()
              if key not in ("cut", "W") else v)
        for key, v in K0.items()
    }  # fmt: skip
    K["ser"] = _series(K["k"], np)
    parts = [
        _solve_active_rows(
            _take(K, np.arange(i, min(i + _BLOCK, n))), two, min(_BLOCK, n - i), xtol, gtol
        )
        for i in range(0, n, _BLOCK)
    ]
    return [np.concatenate([p[j] for p in parts]) for j in range(len(parts[0]))]


def _with_crack_rows(c: dict[str, Any], out0: list[Any]) -> tuple[list[Any], Any]:
    """:func:`_with_crack_scalar` on rows (the same Illinois steps, all rows at once)."""
    n = c["wall.height"].shape[0]
    H, phi = c["wall.height"], c["soil.friction_angle"]
    nev = out0[7].astype(np.int64)

    def F(z: Any, live: Any) -> list[Any]:
        idx = np.flatnonzero(live)
        res = [np.full(n, np.nan) for _ in range(8)]
        if idx.size:
            red = _reduced({k: v[idx] for k, v in c.items()}, z[idx])
            r = _solve_active_flat(red, idx.size, _AXTOL_CRACK, _AGTOL_CRACK)
            for j in range(8):
                res[j][idx] = r[j]
            nev[idx] += r[7].astype(np.int64)
        return res

    lo, hi = _crack_start(c, np), H * (1.0 - 1e-9)
    full = lo >= hi  # cracked to the heel
    rlo = F(lo, ~full & (lo > 0))
    rlo = [np.where(lo > 0, a, b) for a, b in zip(rlo, out0, strict=True)]
    flo = rlo[2]
    at_lo = ~full & (flo >= -_TENSION * rlo[0])
    live = ~full & ~at_lo
    rhi = F(hi, live)
    fhi = rhi[2]
    full |= live & (fhi < 0.0)
    live &= ~full
    side = np.zeros(n, dtype=np.int8)
    for _ in range(_NCRACK):
        live &= ~((hi - lo <= _ZTOL * (H - lo)) | (fhi <= _TENSION * rhi[0]))
        if not live.any():
            break
        z = hi - fhi * (hi - lo) / (fhi - flo)
        z = np.where((lo < z) & (z < hi), z, 0.5 * (lo + hi))
        rz = F(z, live)
        fz = rz[2]
        neg, pos = live & (fz < 0.0), live & ~(fz < 0.0)
        fhi = np.where(neg & (side == -1), 0.5 * fhi, fhi)
        flo = np.where(pos & (side == 1), 0.5 * flo, flo)
        lo, flo = np.where(neg, z, lo), np.where(neg, fz, flo)
        hi, fhi = np.where(pos, z, hi), np.where(pos, fz, fhi)
        rhi = [np.where(pos, a, b) for a, b in zip(rz, rhi, strict=True)]
        side = np.where(neg, -1, np.where(pos, 1, side)).astype(np.int8)
    r = [np.where(at_lo, a, b) for a, b in zip(rlo, rhi, strict=True)]
    z = np.where(at_lo, lo, hi)
    eq = np.maximum(r[2], 0.0)
    K = _constants_active(c, np)
    reach = r[6] + z * (K["vx"] / K["vz"] + np.tan(c["wall.batter"] * _RAD))
    out = [r[1] + eq, r[1], eq, r[3], r[4], r[5], reach, nev]
    zero = [0.0 * H, 0.0 * H, 0.0 * H, 0.0 * H, 0.0 * H, 45.0 + 0.5 * phi, 0.0 * H, nev]
    out = [np.where(full, a, b) for a, b in zip(zero, out, strict=True)]
    bad = (c["backfill.slope"] != 0) & ~full
    out = [np.where(bad, np.nan, x) if j < 7 else x for j, x in enumerate(out)]
    return out, np.where(full, H, z)


def solve_spiral_active_scalar(c: Mapping[str, float]) -> SpiralSolution:
    """The critical active mechanism of one scene in plain floats (the path of
    ``solve``). Raises ``MechanismNotApplicableError`` if the family has no admissible
    member or no maximum inside it."""
    two = c["backfill.surcharge"] > 0 or c["soil.cohesion"] > 0
    sol = _solve_active_scalar(_constants_active(c, math), two)
    if c["soil.cohesion"] > 0 and sol.thrust_q < -_TENSION * sol.thrust:
        return _with_crack_scalar(c, sol)
    return sol


def _reduced(c: Mapping[str, Any], z: Any) -> dict[str, Any]:
    """The scene below a tension crack of depth z (level ground): the wall from the heel
    to the crack's bottom, the cracked layer a surcharge γz on it."""
    H, g = c["wall.height"], c["soil.unit_weight"]
    return {**c, "wall.height": H - z, "backfill.surcharge": c["backfill.surcharge"] + g * z}


def _crack_start(c: Mapping[str, Any], xp: Any) -> Any:
    """Rankine's crack depth (2c/√Ka − q)/γ, at least 0 (level ground)."""
    p = c["soil.friction_angle"] * _RAD
    ska = xp.tan(0.25 * math.pi - 0.5 * p)
    z = (2.0 * c["soil.cohesion"] / ska - c["backfill.surcharge"]) / c["soil.unit_weight"]
    return xp.maximum(z, 0.0) if xp is np else max(z, 0.0)


def _with_crack_scalar(c: Mapping[str, float], sol0: SpiralSolution) -> SpiralSolution:
    """The active thrust with a tension crack (docs: "Tension crack"): the least depth z
    at which the critical mechanism of the scene below the crack has no tension at its
    top (E_q(z) = 0, E_q rising with z), by the Illinois method on [Rankine's depth, H)."""
    H = c["wall.height"]
    if c["backfill.slope"] != 0:
        raise MechanismNotApplicableError(
            "log-spiral", "active: the tension crack is treated on level ground only"
        )
    nev = sol0.evaluations

    def F(z: float) -> tuple[float, SpiralSolution]:
        nonlocal nev
        s = _solve_active_scalar(
            _constants_active(_reduced(c, z), math), True, _AXTOL_CRACK, _AGTOL_CRACK
        )
        nev += s.evaluations
        return s.thrust_q, s

    lo, hi = _crack_start(c, math), H * (1.0 - 1e-9)
    if lo >= hi:
        return _crack_solution(c, None, H, nev)
    flo, slo = F(lo) if lo > 0 else (sol0.thrust_q, sol0)
    if flo >= -_TENSION * slo.thrust:  # Rankine's crack depth already leaves no tension
        return _crack_solution(c, slo, lo, nev)
    fhi, shi = F(hi)
    if fhi < 0.0:  # tension down to the heel: the wall carries nothing
        return _crack_solution(c, None, H, nev)
    side = 0
    for _ in range(_NCRACK):
        if hi - lo <= _ZTOL * (H - lo) or fhi <= _TENSION * shi.thrust:
            break
        z = hi - fhi * (hi - lo) / (fhi - flo)
        if not lo < z < hi:
            z = 0.5 * (lo + hi)
        fz, sz = F(z)
        if fz < 0.0:
            if side == -1:
                fhi *= 0.5
            lo, flo, side = z, fz, -1
        else:
            if side == 1:
                flo *= 0.5
            hi, fhi, shi, side = z, fz, sz, 1
    return _crack_solution(c, shi, hi, nev)


def _crack_solution(
    c: Mapping[str, float], s: SpiralSolution | None, z: float, nev: int
) -> SpiralSolution:
    """The solution below a crack of depth z (``s`` None: cracked to the heel, E = 0);
    the reach is continued through the cracked layer to the surface."""
    if s is None:
        return SpiralSolution(0.0, 0.0, 0.0, 0.0, 0.0, 45.0 + 0.5 * c["soil.friction_angle"],
                              0.0, nev, 0, 0.0, c["wall.height"])  # fmt: skip
    K = _constants_active(c, math)
    reach = s.reach + z * (K["vx"] / K["vz"] + math.tan(c["wall.batter"] * _RAD))
    eq = max(s.thrust_q, 0.0)  # >= −_TENSION·E: rounding
    return SpiralSolution(s.thrust_gamma + eq, s.thrust_gamma, eq, s.theta, s.ell,
                          s.slip_angle, reach, nev, 0, reach, z)  # fmt: skip


#: tension crack: the bracket on its depth is closed to _ZTOL·(H − depth), at most
#: _NCRACK steps;
#: the mechanism below the crack is solved to a tighter tolerance on Θ (E_q is not
#: stationary in Θ: with the default tolerance it is noisy at ~1e-9 E, as a function of z)
_ZTOL = 1e-12
_NCRACK = 60
_AXTOL_CRACK = 1e-14
_AGTOL_CRACK = 1e-15


#: the uniform (surcharge + cohesion) part of an active thrust may not be below
#: −_TENSION·E (rounding): a negative one is tension at the wall top
_TENSION = 1e-12
