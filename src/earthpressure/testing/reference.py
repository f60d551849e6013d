"""Brute-force references, independent of the closed forms they check.

:func:`brute_force_wedge` evaluates the narrow-backfill passive wedge straight from the
equilibrium of the sliding body (paper eqs. 4–7, with Coulomb's triangle once the plane
reaches the surface) on a dense θ grid, then refines the best grid point with a
bounded scalar minimisation. :func:`brute_force_narrow` does the same for both modes
with cohesion, adhesions and tension cracks (solving the free-body equilibrium on every
plane), :func:`brute_force_janssen` integrates Janssen's slice equation numerically. They
are slow (milliseconds per scene) and meant for tests and benchmarks.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "brute_force_coulomb",
    "brute_force_janssen",
    "brute_force_log_spiral",
    "brute_force_log_spiral_active",
    "brute_force_log_spiral_cut",
    "brute_force_narrow",
    "brute_force_narrow_scene",
    "brute_force_wedge",
    "log_spiral_active_thrust",
    "log_spiral_cut_thrust",
    "log_spiral_thrust",
    "narrow_wedge_thrust",
    "rotational_upper_bound",
]

_RAD = math.pi / 180.0


def _kp_level(phi: float, delta: float) -> float:
    # Coulomb passive coefficient, vertical wall, level ground (radians)
    r = math.sin(phi + delta) * math.sin(phi) / math.cos(delta)
    return math.cos(phi) ** 2 / (math.cos(delta) * (1.0 - math.sqrt(r)) ** 2)


def wedge_thrust(
    theta: np.ndarray | float,
    H: float,
    gamma: float,
    phi_deg: float,
    delta_deg: float,
    delta1_deg: float,
    B: float,
    q: float = 0.0,
) -> np.ndarray:
    """E(θ) from the force equilibrium of the body above a plane at θ (radians) from the heel.

    Trapezoid (B tanθ < H): W = γBH − ½γB² tanθ + qB, E1 = Kp(φ, δ1)(½γh² + qh), h = H − B tanθ.
    Triangle otherwise: W = (½γH² + qH)/tanθ, E1 = 0. Then
    E = [W sin(θ+φ) + E1 cos(θ+φ−δ1)] / cos(θ+φ+δ).
    """
    th = np.asarray(theta, dtype=np.float64)
    p, d, d1 = phi_deg * _RAD, delta_deg * _RAD, delta1_deg * _RAD
    t = np.tan(th)
    trap = B * t < H
    h = np.where(trap, H - B * t, 0.0)
    with np.errstate(divide="ignore"):
        w = np.where(
            trap, gamma * B * H - 0.5 * gamma * B * B * t + q * B, (0.5 * gamma * H * H + q * H) / t
        )
    e1 = _kp_level(p, d1) * (0.5 * gamma * h * h + q * h)
    return (w * np.sin(th + p) + e1 * np.cos(th + p - d1)) / np.cos(th + p + d)


def brute_force_wedge(
    H: float,
    gamma: float,
    phi_deg: float,
    delta_deg: float,
    delta1_deg: float,
    B: float,
    q: float = 0.0,
    n: int = 20001,
) -> tuple[float, float]:
    """(minimum thrust, θ in degrees) over θ in [0, 90° − φ − δ) by scan + local refinement."""
    from scipy.optimize import minimize_scalar

    hi = math.pi / 2 - (phi_deg + delta_deg) * _RAD
    th = np.linspace(0.0, hi, n)[:-1]
    e = wedge_thrust(th, H, gamma, phi_deg, delta_deg, delta1_deg, B, q)
    e[0] = (
        wedge_thrust(0.0, H, gamma, phi_deg, delta_deg, delta1_deg, B, q)
        if math.isfinite(B)
        else np.inf
    )
    i = int(np.argmin(e))
    best_e, best_t = float(e[i]), float(th[i])
    lo, up = th[max(i - 1, 0)], th[min(i + 1, len(th) - 1)]
    # the kink tanθ = H/B may lie in the bracket: refine on each side separately
    cuts = [lo, up]
    if math.isfinite(B):
        tk = math.atan(H / B)
        if lo < tk < up:
            cuts = [lo, tk, up]
            ek = float(wedge_thrust(tk, H, gamma, phi_deg, delta_deg, delta1_deg, B, q))
            if ek < best_e:
                best_e, best_t = ek, tk
    for a, b in itertools.pairwise(cuts):
        if b <= a:
            continue
        r = minimize_scalar(
            lambda x: float(wedge_thrust(x, H, gamma, phi_deg, delta_deg, delta1_deg, B, q)),
            bounds=(a, b),
            method="bounded",
            options={"xatol": 1e-15 * max(1.0, b)},
        )
        if r.fun < best_e:
            best_e, best_t = float(r.fun), float(r.x)
    return best_e, best_t / _RAD


def brute_force_coulomb(
    phi_deg: float,
    delta_deg: float,
    alpha_deg: float,
    beta_deg: float,
    *,
    passive: bool,
    n: int = 200001,
) -> tuple[float, float]:
    """(K, ρ in degrees) of Coulomb's planar wedge by scanning the plane angle ρ.

    Triangle heel–top–surface with the back face at α from the vertical (α > 0: top
    leaning away from the backfill) and the surface at β: area
    ½H² cos(α−β) cos(ρ−α)/(cos²α sin(ρ−β)). Equilibrium with the wall force at δ to
    the normal and the plane reaction at φ to its normal gives
    E = W sin(ρ ∓ φ)/cos(ρ ∓ φ − α ± δ) (upper signs active, maximised; lower passive,
    minimised), K = E/(½γH²). The best grid point is refined by bounded minimisation.
    """
    from scipy.optimize import minimize_scalar

    p, d, a, b = (x * _RAD for x in (phi_deg, delta_deg, alpha_deg, beta_deg))
    sg = -1.0 if passive else 1.0  # ρ ∓ φ

    def k_of(rho: np.ndarray | float) -> np.ndarray:
        rho = np.asarray(rho, dtype=np.float64)
        geo = math.cos(a - b) * np.cos(rho - a) / (math.cos(a) ** 2 * np.sin(rho - b))
        return geo * np.sin(rho - sg * p) / np.cos(rho - sg * p - a - sg * d)

    lo = max(b, p) if not passive else b
    hi = min(math.pi / 2 + a, math.pi / 2 + a - d - p) if passive else math.pi / 2 + a
    rho = np.linspace(lo, hi, n)[1:-1]
    k = k_of(rho)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(k) & (k > 0)
    k = np.where(ok, k, np.inf if passive else -np.inf)
    i = int(np.argmin(k) if passive else np.argmax(k))
    a_, b_ = rho[max(i - 1, 0)], rho[min(i + 1, len(rho) - 1)]
    f = (lambda x: float(k_of(x))) if passive else (lambda x: -float(k_of(x)))
    r = minimize_scalar(f, bounds=(a_, b_), method="bounded", options={"xatol": 1e-14})
    kr = float(k_of(r.x))
    if (passive and kr < k[i]) or (not passive and kr > k[i]):
        return kr, float(r.x) / _RAD
    return float(k[i]), float(rho[i]) / _RAD


# --------------------------------------------------------------------------- issue 14
# Narrow wedge in both modes with cohesion and adhesion, and Janssen's arching: brute
# force from the free-body equilibrium (2×2 linear system for E and R on every plane),
# dense scans refined locally, and a numerical integration of the slice equation.


def _kc_planar(phi_deg: float, delta_deg: float, ratio: float, *, passive: bool) -> float:
    """|E_c|/(c h) of the massless planar wedge (cohesion c on the plane, adhesion ratio·c
    on a vertical wall of height h, level ground), extremised by scan + refinement."""
    from scipy.optimize import minimize_scalar

    def e(theta: np.ndarray | float) -> np.ndarray:
        return narrow_wedge_thrust(
            theta, 1.0, 0.0, phi_deg, delta_deg, 0.0, math.inf, c=1.0, cw=ratio,
            active=not passive, kp1=0.0, kpc1=0.0,
        )  # fmt: skip

    p, d = phi_deg * _RAD, delta_deg * _RAD
    if passive:
        th = np.linspace(0.0, math.pi / 2 - p - d, 20001)[1:-1]
    else:  # both ends included: θ = φ and θ → 90° (a vertical plane along the wall)
        th = np.linspace(p, math.pi / 2 - 1e-12, 20001)
    v = e(th) if passive else -e(th)
    i = int(np.argmin(v))
    a, b = th[max(i - 1, 0)], th[min(i + 1, len(th) - 1)]
    sign = 1.0 if passive else -1.0
    r = minimize_scalar(
        lambda x: sign * float(e(x)), bounds=(a, b), method="bounded", options={"xatol": 1e-14}
    )
    best = min(float(v[i]), float(r.fun))
    return abs(best)


def active_crack_depth_reference(
    H: float, gamma: float, phi_deg: float, delta_deg: float, q: float, c: float, cw: float
) -> float:
    """Depth where Coulomb's active pressure by superposition, Ka (γz + q) − Kc c, is 0."""
    if c == 0.0:
        return 0.0
    ka, _ = brute_force_coulomb(phi_deg, delta_deg, 0.0, 0.0, passive=False)
    kc = _kc_planar(phi_deg, delta_deg, cw / c, passive=False)
    return min(max((kc * c / ka - q) / gamma, 0.0), H)


def narrow_wedge_thrust(
    theta: np.ndarray | float,
    H: float,
    gamma: float,
    phi_deg: float,
    delta_deg: float,
    delta1_deg: float,
    B: float,
    q: float = 0.0,
    c: float = 0.0,
    cw: float = 0.0,
    cw1: float = 0.0,
    *,
    active: bool = False,
    crack: float = 0.0,
    kp1: float | None = None,
    kpc1: float | None = None,
) -> np.ndarray:
    """E(θ) from the force equilibrium of the body above the plane at θ (radians) from
    the heel: a 2×2 linear system for the wall's thrust E (at δ) and the plane's R.

    Passive (body rises): friction and adhesion on the soil act downwards; the fixed wall
    pushes with E1 = Kp1 (½γh² + qh) + Kpc1 c h at δ1, plus its adhesion c_w1 h; the
    cohesion c L on the plane acts down-slope. Active (body falls): they act upwards and
    the fixed wall carries nothing (the body moves away from it); the wall's contact and
    the plane stop at the crack depth ``crack``. ``kp1`` (default Coulomb's Kp(φ, δ1))
    and ``kpc1`` (default the planar c-part minimum) may be given.
    """
    th = np.asarray(theta, dtype=np.float64)
    p, d, d1 = phi_deg * _RAD, delta_deg * _RAD, delta1_deg * _RAD
    t = np.tan(th)
    L = H - crack
    Bf = B if math.isfinite(B) else 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        trap = (B * t < L) if math.isfinite(B) else np.zeros(np.shape(t), bool)
        tt = np.where(trap, t, 0.0)
        xe = np.where(trap, Bf, L / t)  # horizontal reach of the body's base
        area = np.where(trap, Bf * H - 0.5 * Bf * Bf * tt, xe * H - 0.5 * xe * L)
        length = np.where(trap, Bf / np.cos(th), L / np.sin(th))
        W = gamma * area + q * xe  # inf (NaN for γ = q = 0) at θ = 0 without a fixed wall
    h = np.where(trap, H - Bf * tt, 0.0)
    if not active:
        if kp1 is None:
            kp1 = _kp_level(p, d1)
        if kpc1 is None:
            kpc1 = _kc_planar(phi_deg, delta1_deg, cw1 / c, passive=True) if c > 0 else 0.0
    with np.errstate(invalid="ignore"):  # the inf weight at θ = 0 without a fixed wall
        if active:
            ex, ez = math.cos(d), math.sin(d)
            rx, rz = -np.sin(th - p), np.cos(th - p)
            kx = c * length * np.cos(th)
            kz = -W + cw * L + c * length * np.sin(th)
        else:
            assert kp1 is not None and kpc1 is not None
            e1 = kp1 * (0.5 * gamma * h * h + q * h) + kpc1 * c * h
            ex, ez = math.cos(d), -math.sin(d)
            rx, rz = -np.sin(th + p), np.cos(th + p)
            kx = -e1 * math.cos(d1) - c * length * np.cos(th)
            kz = -W - cw * H - e1 * math.sin(d1) - cw1 * h - c * length * np.sin(th)
        det = ex * rz - ez * rx
        return np.asarray((-kx * rz + kz * rx) / det)


def brute_force_narrow(
    H: float,
    gamma: float,
    phi_deg: float,
    delta_deg: float,
    delta1_deg: float,
    B: float,
    q: float = 0.0,
    c: float = 0.0,
    cw: float = 0.0,
    cw1: float = 0.0,
    *,
    active: bool = False,
    n: int = 20001,
) -> tuple[float, float, float]:
    """(thrust, θ in degrees, crack depth) of the narrow wedge by a dense θ scan of
    :func:`narrow_wedge_thrust` refined locally on both sides of the kink: the minimum
    over θ in [0, 90° − φ − δ) passive, the maximum over (φ, 90°) active (at least 0)."""
    from scipy.optimize import minimize_scalar

    crack = active_crack_depth_reference(H, gamma, phi_deg, delta_deg, q, c, cw) if active else 0.0
    kw: dict[str, object] = {"active": active, "crack": crack}
    if not active:
        kw["kp1"] = _kp_level(phi_deg * _RAD, delta1_deg * _RAD)
        kw["kpc1"] = _kc_planar(phi_deg, delta1_deg, cw1 / c, passive=True) if c > 0 else 0.0

    def e(x: np.ndarray | float) -> np.ndarray:
        return narrow_wedge_thrust(
            x,
            H,
            gamma,
            phi_deg,
            delta_deg,
            delta1_deg,
            B,
            q,
            c,
            cw,
            cw1,
            **kw,  # type: ignore[arg-type]
        )

    p, d = phi_deg * _RAD, delta_deg * _RAD
    sign = -1.0 if active else 1.0  # minimise sign·E
    if active:
        th = np.linspace(p, math.pi / 2, n)[:-1]
    else:
        th = np.linspace(0.0, math.pi / 2 - p - d, n)[:-1]
    v = sign * e(th)
    if not active:
        v[0] = sign * float(e(0.0)) if math.isfinite(B) else np.inf
    v = np.where(np.isfinite(v), v, np.inf)
    i = int(np.argmin(v))
    best_v, best_t = float(v[i]), float(th[i])
    lo, up = th[max(i - 1, 0)], th[min(i + 1, len(th) - 1)]
    cuts = [lo, up]
    if math.isfinite(B):
        tk = math.atan((H - crack) / B)
        if lo < tk < up:
            cuts = [lo, tk, up]
            vk = sign * float(e(tk))
            if vk < best_v:
                best_v, best_t = vk, tk
    for a, b in itertools.pairwise(cuts):
        if b <= a:
            continue
        r = minimize_scalar(
            lambda x: sign * float(e(x)),
            bounds=(a, b),
            method="bounded",
            options={"xatol": 1e-15 * max(1.0, b)},
        )
        if r.fun < best_v:
            best_v, best_t = float(r.fun), float(r.x)
    thrust = sign * best_v
    return (max(thrust, 0.0) if active else thrust), best_t / _RAD, crack


def brute_force_janssen(
    H: float,
    gamma: float,
    B: float,
    q: float,
    k: float,
    kc: float,
    tan_delta: float,
    tan_delta1: float,
    cw: float = 0.0,
    cw1: float = 0.0,
) -> tuple[float, float]:
    """(∫σh dz, moment about the base) of Janssen's slice equation integrated numerically.

    dσv/dz = γ in the crack zone (σh = K σv − kc <= 0: no contact, no wall shear);
    dσv/dz = γ − [σh (tan δ + tan δ1) + c_w + c_w1]/B below it, until σh returns to 0
    (then the adhesion holds the fill and σh stays 0). DOP853 at rtol 1e-13, then
    adaptive quadrature of σh and σh (H − z).
    """
    from scipy.integrate import quad, solve_ivp

    mu = tan_delta + tan_delta1
    zc = min(max((kc / k - q) / gamma, 0.0), H)
    s0 = q + gamma * zc

    def rhs(_z: float, y: np.ndarray) -> list[float]:
        sh = k * float(y[0]) - kc
        return [gamma - (sh * mu + cw + cw1) / B]

    def hits_zero(_z: float, y: np.ndarray) -> float:
        return float(k * y[0] - kc - 1e-12 * max(1.0, k * s0))

    hits_zero.terminal = True  # type: ignore[attr-defined]
    hits_zero.direction = -1  # type: ignore[attr-defined]
    if zc >= H:
        return 0.0, 0.0
    sol = solve_ivp(
        rhs, (zc, H), [s0], method="DOP853", rtol=1e-13, atol=1e-14 * max(1.0, s0 + gamma * H),
        dense_output=True, events=hits_zero if k * s0 - kc > 1e-9 else None,
    )  # fmt: skip
    zend = float(sol.t[-1])

    dense = sol.sol
    assert dense is not None  # dense_output=True

    def sh(z: float) -> float:
        return max(k * float(dense(z)[0]) - kc, 0.0)

    e = quad(sh, zc, zend, epsabs=0.0, epsrel=1e-13, limit=400)[0]
    m = quad(lambda z: sh(z) * (H - z), zc, zend, epsabs=0.0, epsrel=1e-13, limit=400)[0]
    return float(e), float(m)


def brute_force_narrow_scene(scene: Any) -> tuple[float, float, float]:
    """:func:`brute_force_narrow` of a :class:`~earthpressure.core.models.Scene` (its
    mode, vertical walls, level ground, no softening): (thrust, θ in degrees, crack depth)."""
    B = scene.backfill.width
    return brute_force_narrow(
        scene.wall.height,
        scene.soil.unit_weight,
        scene.soil.friction_angle,
        scene.wall.friction_angle,
        scene.fixed_wall_friction_angle,
        math.inf if B is None else B,
        scene.backfill.surcharge,
        scene.soil.cohesion,
        scene.wall.adhesion,
        scene.fixed_wall_adhesion,
        active=scene.mode == "active",
    )


# ----------------------------------------------------------------------------- log-spiral
def _rankine_passive(phi: float, beta: float) -> tuple[np.ndarray, float, float]:
    """Rankine's passive stress per unit (γd + q) (compression positive) on a slope β,
    and the angles of its descending and rising slip lines [rad]."""
    cb, sb = math.cos(beta), math.sin(beta)
    r = math.sqrt(max(math.sin(phi + beta) * math.sin(phi - beta), 0.0))
    kc = (cb + r) / (cb - r)
    S = np.array([[kc * cb, kc * sb], [kc * sb, (1 + kc * sb * sb) / cb]]) * cb
    # principal directions from an eigen-decomposition (not the closed form of the plugin)
    w, v = np.linalg.eigh(S)
    major = v[:, int(np.argmax(w))]
    th1 = math.atan2(major[1], major[0])
    fam = [(th1 + sg * (math.pi / 4 - phi / 2) + math.pi / 2) % math.pi - math.pi / 2
           for sg in (1.0, -1.0)]  # fmt: skip
    return S, min(fam), max(fam)


def log_spiral_thrust(
    theta: float,
    psi: float,
    H: float,
    gamma: float,
    phi_deg: float,
    delta_deg: float,
    alpha_deg: float = 0.0,
    beta_deg: float = 0.0,
    q: float = 0.0,
    c: float = 0.0,
    *,
    n: int = 4001,
) -> tuple[float, float]:
    """(E_γ, E_qc) of one member of the passive log-spiral family by direct geometry and
    quadrature, independent of the closed forms of ``earthpressure.plugins.log_spiral``.

    The spiral r = r_B e^{k(θ − θ_B)} from the heel B sweeps ``theta`` [rad] and ends at
    D with polar angle ``psi`` [rad] about its centre Oc; r_B (hence Oc) follows from D
    lying on the Rankine boundary L_A through the wall top A (a 2×2 linear solve). The
    body A–B–spiral–D is a polygon (shoelace with Richardson extrapolation), the Rankine
    traction on AD and the moments are Gauss–Legendre sums, the cohesion on the spiral
    a Simpson sum of c r²; moments about Oc with E_γ at H/3 and E_qc at H/2
    (docs/theory/log-spiral.md). NaN where the member is not admissible (spiral above
    the surface, behind the wall, crossing L_A before D, or a wall arm <= 0).
    """
    from scipy.integrate import simpson

    p, d, a, b = (x * _RAD for x in (phi_deg, delta_deg, alpha_deg, beta_deg))
    S, aA, _ = _rankine_passive(p, b)
    u = np.array([math.cos(aA), math.sin(aA)])
    A = np.array([-H * math.tan(a), H])
    k = math.tan(p)
    thB = psi - theta
    eD = np.array([math.cos(psi), math.sin(psi)])
    eB = np.array([math.cos(thB), math.sin(thB)])
    # D = A + L u = Oc + r_B e^{kΘ} e_D, B = 0 = Oc + r_B e_B => r_B (e^{kΘ} e_D − e_B) − L u = A
    rB, L = np.linalg.solve(np.column_stack([math.exp(k * theta) * eD - eB, -u]), A)
    if not (rB > 0 and L > 0):
        return math.nan, math.nan
    Oc = -rB * eB
    th = np.linspace(thB, psi, n)
    rr = rB * np.exp(k * (th - thB))
    pts = np.column_stack([Oc[0] + rr * np.cos(th), Oc[1] + rr * np.sin(th)])
    g = np.array([math.tan(b), -1.0])  # depth below the surface: (P − A)·g
    nu = np.array([-u[1], u[0]])  # normal of L_A towards the surface side
    if (
        np.any((pts - A) @ g < -1e-12 * H)
        or np.any(pts[:, 0] * A[1] - pts[:, 1] * A[0] < -1e-12 * H * H)
        or np.any((pts[:-1] - A) @ nu > 1e-12 * H)
    ):
        return math.nan, math.nan
    area, mx = _poly_integrals(Oc, pts, A)
    if n > 8:
        a2, m2 = _poly_integrals(Oc, pts[::2], A)
        area, mx = (4 * area - a2) / 3, (4 * mx - m2) / 3
    mw = -gamma * mx
    # Rankine zone on the body across AD (edge D → A of the counter-clockwise outline)
    xg, wg = np.polynomial.legendre.leggauss(40)
    tau = 0.5 * (xg + 1)
    P = A[None, :] + tau[:, None] * (L * u)[None, :]
    depth = (P - A) @ g
    Delta = L * u
    JD = np.array([Delta[1], -Delta[0]])
    SJ = S @ JD
    Cc = np.array([2.0 * c * math.sqrt(S[0, 0]), 0.0]) if c > 0 else np.zeros(2)

    def moment(f: np.ndarray) -> float:  # f: (m, 2) force densities per unit tau
        arm = P - Oc
        return float(np.sum(0.5 * wg * (arm[:, 0] * f[:, 1] - arm[:, 1] * f[:, 0])))

    m_ad_g = moment(gamma * depth[:, None] * SJ[None, :])
    m_ad_q = moment(np.repeat((q * SJ + Cc * JD[0])[None, :], len(tau), axis=0))
    thq = np.linspace(thB, psi, 2001)
    mc = -c * float(simpson((rB * np.exp(k * (thq - thB))) ** 2, x=thq)) if c else 0.0
    F = np.array([math.cos(d - a), math.sin(a - d)])  # wall on soil, friction downwards

    def arm(f: float) -> float:
        Pw = f * A - Oc
        return float(Pw[0] * F[1] - Pw[1] * F[0])

    if arm(1 / 3) <= 0 or ((q or c) and arm(0.5) <= 0):
        return math.nan, math.nan
    return -(mw + m_ad_g) / arm(1 / 3), -(m_ad_q + mc) / arm(0.5)


def _poly_integrals(Oc: np.ndarray, pts: np.ndarray, A: np.ndarray) -> tuple[float, float]:
    poly = np.vstack([pts, A[None, :]])
    x, z = poly[:, 0] - Oc[0], poly[:, 1] - Oc[1]
    x1, z1 = np.roll(x, -1), np.roll(z, -1)
    cr = x * z1 - x1 * z
    area, mx = 0.5 * cr.sum(), (cr * (x + x1)).sum() / 6.0
    return (-area, -mx) if area < 0 else (area, mx)


def brute_force_log_spiral(
    H: float,
    gamma: float,
    phi_deg: float,
    delta_deg: float,
    alpha_deg: float = 0.0,
    beta_deg: float = 0.0,
    q: float = 0.0,
    c: float = 0.0,
    *,
    n_theta: int = 48,
    n_psi: int = 96,
) -> tuple[float, float]:
    """(thrust, Θ [rad]) of the critical passive log-spiral mechanism: the minimum of
    :func:`log_spiral_thrust` over a dense (Θ, ψ) scan of (0, π) × (−π, π), refined by
    Nelder–Mead from the best point (the plane limit approached at Θ = 1e-3)."""
    from scipy.optimize import minimize

    def f(x: np.ndarray, n: int = 4001) -> float:
        eg, eq = log_spiral_thrust(x[0], x[1], H, gamma, phi_deg, delta_deg, alpha_deg,
                                   beta_deg, q, c, n=n)  # fmt: skip
        e = eg + eq
        return e if math.isfinite(e) and e > 0 else math.inf

    best, bx = math.inf, None
    thetas = np.concatenate([[1e-3], np.linspace(0.02, math.pi * 0.98, n_theta)])
    for t in thetas:
        for ps in np.linspace(-math.pi, math.pi, n_psi, endpoint=False):
            v = f(np.array([t, ps]), 121)
            if v < best:
                best, bx = v, np.array([t, ps])
    if bx is None:
        return math.nan, math.nan
    res = minimize(f, bx, method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-13,
                                                          "maxiter": 4000})  # fmt: skip
    x = res.x if res.fun < f(bx) else bx
    return f(x), float(x[0])


def log_spiral_cut_thrust(
    theta: float,
    psi: float,
    H: float,
    gamma: float,
    phi_deg: float,
    delta_deg: float,
    delta1_deg: float,
    B: float,
    q: float = 0.0,
    *,
    n: int = 4001,
) -> float:
    """Thrust of one member of the passive log-spiral family cut by a fixed wall at x = B
    (vertical walls, level ground, c = 0), by direct geometry and quadrature: the spiral
    from the heel sweeps ``theta`` and ends at F on the fixed wall with polar angle ``psi``
    about its centre; the body A–B–F–T (T the fixed wall's top) carries its weight, the
    surcharge on AT, the fixed wall's thrust Kp(φ, δ1)(½γh² + qh) at h/3 and h/2 above F
    (h = the fixed wall's height above F; friction downwards on the soil); moments about
    the centre, E_γ at H/3, E_q at H/2. Inf where the member is not admissible."""
    p, d, d1 = phi_deg * _RAD, delta_deg * _RAD, delta1_deg * _RAD
    k = math.tan(p)
    T = np.array([B, H])
    eD = np.array([math.cos(psi), math.sin(psi)])
    thB = psi - theta
    eB = np.array([math.cos(thB), math.sin(thB)])
    try:
        rB, h = np.linalg.solve(np.column_stack([math.exp(k * theta) * eD - eB, [0.0, 1.0]]), T)
    except np.linalg.LinAlgError:
        return math.inf
    if not (rB > 0 and 0 < h <= H):
        return math.inf
    Oc = -rB * eB
    th = np.linspace(thB, psi, n)
    rr = rB * np.exp(k * (th - thB))
    pts = np.column_stack([Oc[0] + rr * np.cos(th), Oc[1] + rr * np.sin(th)])
    if np.any(pts[:, 1] > H + 1e-12) or np.any(pts[:, 0] < -1e-12) or np.any(pts[:-1, 0] > B):
        return math.inf
    A = np.array([0.0, H])

    def integrals(p: np.ndarray) -> tuple[float, float]:
        poly = np.vstack([A, p, T])
        x, z = poly[:, 0], poly[:, 1]
        x1, z1 = np.roll(x, -1), np.roll(z, -1)
        cr = x * z1 - x1 * z
        return 0.5 * cr.sum(), ((x + x1) * cr).sum() / 6.0

    area, qx = integrals(pts)
    if n > 8:  # the polygon's chords cut the spiral's arcs: Richardson with half the points
        a2, q2 = integrals(pts[::2])
        area, qx = (4 * area - a2) / 3, (4 * qx - q2) / 3
    cx = qx / area
    kp1 = _kp_level(p, d1)
    F1 = np.array([-math.cos(d1), -math.sin(d1)])

    def mom(P: np.ndarray, F: np.ndarray) -> float:
        return float((P[0] - Oc[0]) * F[1] - (P[1] - Oc[1]) * F[0])

    f = np.array([math.cos(d), -math.sin(d)])
    m3, m2 = mom(np.array([0.0, H / 3]), f), mom(np.array([0.0, H / 2]), f)
    if m3 <= 0 or (q > 0 and m2 <= 0):
        return math.inf
    mg = (cx - Oc[0]) * (-gamma * area) + mom(
        np.array([B, H - 2 * h / 3]), 0.5 * kp1 * gamma * h * h * F1
    )
    mq = (B / 2 - Oc[0]) * (-q * B) + mom(np.array([B, H - h / 2]), kp1 * q * h * F1)
    e = -mg / m3 - (mq / m2 if q > 0 else 0.0)
    return e if e > 0 else math.inf


def brute_force_log_spiral_cut(
    H: float,
    gamma: float,
    phi_deg: float,
    delta_deg: float,
    delta1_deg: float,
    B: float,
    q: float = 0.0,
    *,
    n_theta: int = 30,
    n_psi: int = 60,
) -> tuple[float, float]:
    """(thrust, Θ [rad]) of the critical member of :func:`log_spiral_cut_thrust`: a
    dense (Θ, ψ) scan (Θ from 1e-4, the plane trapezoid's limit) refined by Nelder–Mead."""
    from scipy.optimize import minimize

    def f(x: np.ndarray, n: int = 4001) -> float:
        return log_spiral_cut_thrust(x[0], x[1], H, gamma, phi_deg, delta_deg, delta1_deg,
                                     B, q, n=n)  # fmt: skip

    best, bx = math.inf, None
    for t in np.concatenate([[1e-4], np.linspace(0.02, math.pi * 0.95, n_theta)]):
        for ps in np.linspace(-math.pi, math.pi, n_psi, endpoint=False):
            v = f(np.array([t, ps]), 121)
            if v < best:
                best, bx = v, np.array([t, ps])
    if bx is None:
        return math.inf, math.nan
    res = minimize(f, bx, method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-12})
    x = res.x if res.fun < f(bx) else bx
    return f(x), float(x[0])


def rotational_upper_bound(
    H: float, gamma: float, phi_deg: float, delta_deg: float, *, n: int = 4001
) -> float:
    """Kinematic upper bound of the passive thrust for a linear pressure inclined at δ
    (vertical wall, level ground, c = q = 0): one rigid block between the wall, the
    surface and a log-spiral from the heel, rotating about its centre O. The spiral's
    jump is inclined at φ (no dissipation, c = 0) and the wall is a loaded boundary, so
    the rate of work balance E·v(H/3)·f = −(power of the weight) holds for every O above
    the thrust's line; the minimum over O (a scan refined by Nelder–Mead) is an upper
    bound on every exact solution with that pressure distribution, such as the stress
    characteristics behind Kérisel & Absi's tables."""
    from scipy.optimize import brentq, minimize

    p, d = phi_deg * _RAD, delta_deg * _RAD
    k = math.tan(p)
    f = np.array([math.cos(d), -math.sin(d)])

    def thrust(o: np.ndarray, m: int) -> float:
        xo, zo = float(o[0]), float(o[1])
        rB, thB = math.hypot(xo, zo), math.atan2(-zo, -xo)

        def height(t: float) -> float:
            return zo + rB * math.exp(k * (t - thB)) * math.sin(t) - H

        ts = thB + np.linspace(0.0, 2 * math.pi * 0.999, 2000)
        hs = zo + rB * np.exp(k * (ts - thB)) * np.sin(ts) - H
        up = np.flatnonzero(hs >= 0)
        if up.size == 0 or up[0] == 0:
            return math.inf
        tC = brentq(height, ts[up[0] - 1], ts[up[0]])
        th = np.linspace(thB, tC, m)
        rr = rB * np.exp(k * (th - thB))
        pts = np.column_stack([xo + rr * np.cos(th), zo + rr * np.sin(th)])
        if np.any(pts[:, 0] < -1e-12):
            return math.inf
        A = np.array([0.0, H])

        def integrals(q: np.ndarray) -> tuple[float, float]:
            poly = np.vstack([A, q])
            x, z = poly[:, 0], poly[:, 1]
            x1, z1 = np.roll(x, -1), np.roll(z, -1)
            cr = x * z1 - x1 * z
            return 0.5 * cr.sum(), ((x + x1) * cr).sum() / 6.0

        area, qx = integrals(pts)
        a2, q2 = integrals(pts[::2])
        area, qx = (4 * area - a2) / 3, (4 * qx - q2) / 3
        arm = (0.0 - xo) * f[1] - (H / 3 - zo) * f[0]
        if arm <= 0 or area <= 0:
            return math.inf
        e = gamma * (qx - xo * area) / arm
        return e if e > 0 else math.inf

    best, bo = math.inf, None
    for xo in np.linspace(-2 * H, 3 * H, 21):
        for zo in np.linspace(-H, 4 * H, 21):
            v = thrust(np.array([xo, zo]), 201)
            if v < best:
                best, bo = v, np.array([xo, zo])
    if bo is None:
        return math.inf
    options: Any = {"xatol": 1e-9, "fatol": 1e-12}
    x0 = [float(v) for v in bo]

    def objective(o: NDArray[np.float64]) -> float:
        return thrust(o, n)

    res = minimize(objective, x0, method="Nelder-Mead", options=options)
    return float(min(res.fun, thrust(bo, n)))


# ---------------------------------------------------------------------- active log-spiral
def log_spiral_active_thrust(
    theta: float,
    H: float,
    gamma: float,
    phi_deg: float,
    delta_deg: float,
    alpha_deg: float = 0.0,
    beta_deg: float = 0.0,
    q: float = 0.0,
    c: float = 0.0,
    *,
    n: int = 4001,
) -> tuple[float, float]:
    """(E_γ, E_qc) of the member ``theta`` [rad] of Terzaghi's active log-spiral family
    by direct geometry and quadrature, independent of the closed forms of
    ``earthpressure.plugins.log_spiral``.

    Rankine's active stress under the slope (principal directions by eigh); L_A the slip
    line through the wall top A that descends into the backfill; the centre O = A + s u
    on L_A and the spiral O + (B − O) e^{(−k+i)τ}, 0 <= τ <= Θ, from the heel B = 0, s
    from the end D lying on L_A (one linear equation). The body A–B–spiral–D: polygon
    (shoelace, Richardson); the Rankine traction −σ n on DA by Gauss–Legendre; the
    cohesion c along the spiral (towards D: it resists the body's descent) as a sum of
    c (P − O) × dP; the wall's force on the soil at (cos(δ+α), sin(δ+α)) (friction
    upwards), E_γ at H/3, E_qc at H/2; moments about O. NaN where the member is not
    admissible (|AD| <= 0, the spiral above the surface, behind the wall or across L_A,
    a wall arm <= 0).
    """
    p, d, a, b = (x * _RAD for x in (phi_deg, delta_deg, alpha_deg, beta_deg))
    cb, sb = math.cos(b), math.sin(b)
    r = math.sqrt(max(math.sin(p + b) * math.sin(p - b), 0.0))
    ka = (cb - r) / (cb + r)
    S = np.array([[ka * cb * cb, ka * sb * cb], [ka * sb * cb, 1.0 + ka * sb * sb]])
    w, v = np.linalg.eigh(S)
    major = v[:, int(np.argmax(w))]
    th1 = math.atan2(major[1], major[0])
    dirs = []
    for sg in (1.0, -1.0):
        ang = th1 + sg * (math.pi / 4 - p / 2)
        e = np.array([math.cos(ang), math.sin(ang)])
        dirs.append(e if e[0] > 0 else -e)  # both families oriented into the backfill
    u = min(dirs, key=lambda e: e[1])  # L_A: the one that descends
    uc = complex(u[0], u[1])
    A = complex(-H * math.tan(a), H)
    k = math.tan(p)
    wD = 1.0 - complex(
        math.exp(-k * theta) * math.cos(theta), math.exp(-k * theta) * math.sin(theta)
    )

    def cross(x: complex, y: complex) -> float:
        return x.real * y.imag - x.imag * y.real

    # D = Oz w with Oz = A + s u on L_A: (A w − A + s u w) × u = 0
    s = -cross(A * wD - A, uc) / cross(uc * wD, uc)
    Oz = A + s * uc
    D = Oz * wD
    L = ((D - A) / uc).real
    if not L > 0:
        return math.nan, math.nan
    tau = np.linspace(0.0, theta, n)
    zs = Oz + (0.0 - Oz) * np.exp((-k + 1j) * tau)
    pts = np.column_stack([zs.real, zs.imag])
    Av = np.array([A.real, A.imag])
    g = np.array([math.tan(b), -1.0])
    nu = np.array([-u[1], u[0]])
    if (
        np.any((pts - Av) @ g < -1e-12 * H)
        or np.any(pts[:, 0] * Av[1] - pts[:, 1] * Av[0] < -1e-12 * H * H)
        or np.any((pts[:-1] - Av) @ nu > 1e-12 * H)
    ):
        return math.nan, math.nan
    Oc = np.array([Oz.real, Oz.imag])
    area, mx = _poly_integrals(Oc, pts, Av)
    if n > 8:
        a2, m2 = _poly_integrals(Oc, pts[::2], Av)
        area, mx = (4 * area - a2) / 3, (4 * mx - m2) / 3
    mw = -gamma * mx
    xg, wg = np.polynomial.legendre.leggauss(40)
    tq = 0.5 * (xg + 1)
    Delta = L * u
    P = Av[None, :] + tq[:, None] * Delta[None, :]
    depth = (P - Av) @ g
    n_out = np.array([-Delta[1], Delta[0]])  # outward normal × |DA| of the edge D → A

    def sigma_n(sv: float, cpart: float) -> np.ndarray:
        # σ n_out for σ = sv S + diag(−2c√Ka, 0) (Rankine–Bell, compression positive)
        out: np.ndarray = sv * (S @ n_out) + np.array([cpart * n_out[0], 0.0])
        return out

    def moment(f: np.ndarray) -> float:
        arm = P - Oc
        return float(np.sum(0.5 * wg * (arm[:, 0] * f[:, 1] - arm[:, 1] * f[:, 0])))

    fg = -np.array([sigma_n(gamma * dd, 0.0) for dd in depth])
    fq = -np.repeat(sigma_n(q, -2.0 * c * math.sqrt(ka))[None, :], len(tq), axis=0)
    m_ad_g, m_ad_q = moment(fg), moment(fq)
    dP = np.diff(pts, axis=0)
    mid = 0.5 * (pts[1:] + pts[:-1]) - Oc
    mc = c * float(np.sum(mid[:, 0] * dP[:, 1] - mid[:, 1] * dP[:, 0])) if c else 0.0
    F = np.array([math.cos(d + a), math.sin(d + a)])

    def arm(f: float) -> float:
        Pw = f * Av - Oc
        return float(Pw[0] * F[1] - Pw[1] * F[0])

    if arm(1 / 3) <= 0 or ((q or c) and arm(0.5) <= 0):
        return math.nan, math.nan
    return -(mw + m_ad_g) / arm(1 / 3), -(m_ad_q + mc) / arm(0.5)


def brute_force_log_spiral_active(
    H: float,
    gamma: float,
    phi_deg: float,
    delta_deg: float,
    alpha_deg: float = 0.0,
    beta_deg: float = 0.0,
    q: float = 0.0,
    c: float = 0.0,
    *,
    n_theta: int = 400,
) -> tuple[float, float]:
    """(thrust, Θ [rad]) of the critical active member: the maximum of
    :func:`log_spiral_active_thrust` on a scan of Θ in [1e-3, 0.98π] (401 points each),
    refined by a bounded scalar search (4001 points) around the best sample."""
    from scipy.optimize import minimize_scalar

    def f(t: float, n: int = 4001) -> float:
        eg, eq = log_spiral_active_thrust(t, H, gamma, phi_deg, delta_deg, alpha_deg,
                                          beta_deg, q, c, n=n)  # fmt: skip
        e = eg + eq
        return e if math.isfinite(e) else -math.inf

    ts = np.concatenate([[1e-3], np.linspace(0.01, 0.98 * math.pi, n_theta)])
    vals = np.array([f(float(t), 401) for t in ts])
    if not np.isfinite(vals).any():
        return math.nan, math.nan
    i = int(np.argmax(vals))
    lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, len(ts) - 1)]
    res = minimize_scalar(lambda t: -f(t), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-10})  # fmt: skip
    t = float(res.x) if -res.fun >= f(float(ts[i])) else float(ts[i])
    return f(t), t
