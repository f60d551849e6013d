"""Built-in plugin ``arching``: Janssen's silo theory for a narrow fill between two walls.

A horizontal slice of the fill between the moving wall and the fixed wall (width B)
carries its weight by the shear on both walls; with the lateral stress σh = K σv − kc on
both walls (the same across the slice) and the wall shears τ = σh tan δ + c_w and
τ1 = σh tan δ1 + c_w1 (upwards on the soil: the fill settles or falls relative to the
walls), the vertical equilibrium of the slice is

    B dσv/dz = γ B − σh (tan δ + tan δ1) − (c_w + c_w1),

Janssen's (1895) equation as used for walls near rock faces by Frydman & Keissar (1987)
and for unyielding walls of narrow backfill width by Take & Valsangkar (2001). Its
solution is the non-linear pressure profile of :func:`janssen_profile`, derived in
``docs/theory/arching.md``: σh → γ̃ B/(tan δ + tan δ1) at depth (the fill hangs on the
walls), σh = K(γz + q) − kc for a wide fill. The coefficient K is ours: Coulomb's
Ka(φ, δ) cos δ in active mode (so that a wide fill gives Coulomb's active thrust exactly)
and Jaky's K0 = 1 − sin φ at rest; kc is the cohesion part of Coulomb's active wedge by
superposition (Rankine–Bell's 2c√Ka for δ = c_w = 0), 0 at rest.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from earthpressure.core.interfaces import Applicability, FailureMechanism
from earthpressure.core.models import Scene, scene_columns
from earthpressure.core.results import PressureProfile, Result
from earthpressure.errors import MechanismNotApplicableError
from earthpressure.friction import friction_angle_at_displacement
from earthpressure.hookspecs import hookimpl
from earthpressure.plugins.narrow_wedge import narrow_fill_reason, with_depths
from earthpressure.plugins.wedge_kernel import (
    cohesion_coefficient,
    coulomb_ka_level,
    in_blocks,
    on_rows,
)
from earthpressure.validation import require_zero

__all__ = ["Arching", "janssen_profile", "janssen_solution"]

F64 = NDArray[np.float64]
_RAD = math.pi / 180.0
#: below this x = a·L the φ-functions are summed as series (no cancellation), above it
#: evaluated in closed form (where they have none)
_X_SERIES = 1.0
_N_TERMS = 26


_C1 = [1.0 / math.factorial(k + 1) for k in range(_N_TERMS)]
_C2 = [1.0 / math.factorial(k + 2) for k in range(_N_TERMS)]
_CPSI = [(k + 1) / math.factorial(k + 2) for k in range(_N_TERMS)]
_CCHI = [(k + 2) / math.factorial(k + 3) for k in range(_N_TERMS)]
#: the four series' coefficients, one row each (φ1, φ2, ψ, χ), as columns for Horner's rule
_COEF = np.array([_C1, _C2, _CPSI, _CCHI])[:, :, None]


def _series4(x: F64) -> F64:
    """Σ coef[k] (−x)^k of the four series at the values ``x`` (1-D), by Horner's rule on
    a (4, len(x)) array: one multiply and one add per term for all four (each rounded as
    ``out * y + c``)."""
    y = -x
    out = np.repeat(_COEF[:, -1], x.size, axis=1)
    for k in range(_N_TERMS - 2, -1, -1):
        out *= y
        out += _COEF[:, k]
    return out


def phi_functions(x: ArrayLike) -> tuple[F64, F64, F64, F64]:
    """(φ1, φ2, ψ, χ)(x) for x >= 0, to the last digit:

    φ1 = (1 − e^−x)/x,  φ2 = (1 − φ1)/x,  ψ = φ1 − φ2 = (1 − (1 + x) e^−x)/x²,
    χ = (½ − φ1 + φ2)/x, with the limits 1, ½, ½, ⅓ at x = 0. They are the integrals
    ∫₀¹ e^{−xs} ds, ∫₀¹ e^{−xs}(1 − s) ds, ∫₀¹ e^{−xs} s ds and ∫₀¹ (1 − e^{−xs}) s ds / x.
    """
    x = np.asarray(x, dtype=np.float64)
    xf = x.reshape(-1)
    small = xf < _X_SERIES
    xl = np.where(small, 1.0, xf)
    out = np.empty((4, xf.size))
    f1, f2, psi, chi = out
    e1 = -np.expm1(-xl)
    np.divide(e1, xl, out=f1)
    np.divide(1.0 - f1, xl, out=f2)
    np.divide(e1 - xl * np.exp(-xl), xl * xl, out=psi)
    np.divide(0.5 - f1 + f2, xl, out=chi)
    # the series where x is small, evaluated on those values only
    idx = np.flatnonzero(small)
    if idx.size:
        out[:, idx] = _series4(xf[idx])
    return f1.reshape(x.shape), f2.reshape(x.shape), psi.reshape(x.shape), chi.reshape(x.shape)


def _tan_deg(d: F64) -> F64:
    return np.tan(np.asarray(d, dtype=np.float64) * _RAD)


def janssen_solution(
    height: ArrayLike,
    unit_weight: ArrayLike,
    width: ArrayLike,
    surcharge: ArrayLike,
    k: ArrayLike,
    kc: ArrayLike,
    tan_delta: ArrayLike,
    tan_delta1: ArrayLike,
    adhesion: ArrayLike = 0.0,
    fixed_adhesion: ArrayLike = 0.0,
) -> dict[str, F64]:
    """Closed-form Janssen solution for arrays of fills (broadcast together).

    Lateral stress σh = K σv − kc on both walls (``k`` = K, ``kc`` [kPa]); above the
    crack depth zc = (kc/K − q)/γ the fill has no contact with the walls. Below it, with
    ζ = z − zc, a = K (tan δ + tan δ1)/B and γ̃ = γ − (c_w + c_w1)/B,

        σh(ζ) = σ0 e^{−aζ} + K γ̃ ζ φ1(aζ),   σ0 = K(q + γ zc) − kc,

    down to the wall's base or, where γ̃ < 0, to the depth where it reaches 0 (below it
    the adhesion holds the fill: σh = 0). Returns columns ``horizontal_thrust`` (∫σh dz,
    kN/m), ``moment`` (about the base, kN m/m), ``crack_depth``, ``contact_end`` (depth
    where the pressure ends) and ``decay`` (a, 1/m). ``width`` = inf is the wide limit.
    """
    H, g, B, q, K, kc_, tn, tn1, cw, cw1 = (
        np.asarray(v, dtype=np.float64)
        for v in (
            height,
            unit_weight,
            width,
            surcharge,
            k,
            kc,
            tan_delta,
            tan_delta1,
            adhesion,
            fixed_adhesion,
        )
    )
    finite = np.isfinite(B)
    Bs = np.where(finite, B, 1.0)
    a = np.where(finite, K * (tn + tn1) / Bs, 0.0)
    gt = g - np.where(finite, (cw + cw1) / Bs, 0.0)
    zc = np.clip((kc_ / K - q) / g, 0.0, H)
    L = H - zc
    s0 = np.where(zc > 0.0, 0.0, K * q - kc_)
    kg = K * gt
    # where γ̃ < 0 the stress falls to 0 at ζ1 = −σ0/(Kγ̃)·log1p(−u)/(−u), u = σ0 a/(Kγ̃)
    falls = kg < 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(falls, s0 * a / kg, 0.0)
        lg = np.where(u < 0.0, np.log1p(-u) / np.where(u < 0.0, -u, 1.0), 1.0)
        z1 = np.where(falls, -s0 / kg * lg, np.inf)
    ell = np.where(s0 > 0.0, np.minimum(L, z1), np.where(falls, 0.0, L))
    x = a * ell
    f1, f2, psi, chi = phi_functions(x)
    i0 = s0 * ell * f1 + kg * ell * ell * f2  # ∫σh dζ over [0, ℓ]
    i1 = s0 * ell * ell * psi + kg * ell * ell * ell * chi  # ∫σh ζ dζ
    moment = L * i0 - i1  # about the base, ζ = L
    return {
        "horizontal_thrust": np.maximum(i0, 0.0),
        "moment": np.maximum(moment, 0.0),
        "crack_depth": zc,
        "contact_end": zc + ell,
        "decay": a,
        "sigma0": s0,
        "k_gamma": kg,
    }


def janssen_profile(
    z: ArrayLike, crack_depth: float, contact_end: float, decay: float, sigma0: float, kg: float
) -> F64:
    """σh at depths ``z`` [kPa] of the solution returned by :func:`janssen_solution`."""
    z = np.asarray(z, dtype=np.float64)
    zeta = np.clip(z - crack_depth, 0.0, contact_end - crack_depth)
    f1, _, _, _ = phi_functions(decay * zeta)
    s = sigma0 * np.exp(-decay * zeta) + kg * zeta * f1
    return np.where((z >= crack_depth) & (z <= contact_end), np.maximum(s, 0.0), 0.0)


class Arching(FailureMechanism):
    """Janssen's arching between the moving wall and a fixed wall (active and at rest)."""

    name = "arching"
    title = "Arching in a narrow fill, Janssen's silo theory (active: K = Ka cos δ; at rest: K0)"
    references = (
        "H. A. Janssen (1895), Versuche über Getreidedruck in Silozellen, Z. VDI 39",
        "S. Frydman and I. Keissar (1987), Earth pressure on retaining walls near rock "
        "faces, J. Geotech. Eng. 113(6)",
        "W. A. Take and A. J. Valsangkar (2001), Earth pressures on unyielding retaining "
        "walls of narrow backfill width, Can. Geotech. J. 38(6)",
    )
    modes = ("active", "at-rest")
    cost = 3
    vectorised = True
    blocks_itself = True  # in_blocks: blocks of BLOCK (32768) rows
    reference = "earthpressure.testing.oracles:arching"

    def applies(self, scene: Scene) -> Applicability:
        reason = narrow_fill_reason(self, scene)
        if reason:
            return Applicability.no(reason)
        if scene.backfill.width is None:
            if scene.mode == "active" and scene.soil.cohesion == 0:
                return Applicability.yes("no fixed wall: Coulomb's active thrust", exact=True)
            if scene.mode == "at-rest":
                return Applicability.yes("no fixed wall: Jaky's K0", exact=True)
        return Applicability.yes(
            "Janssen's slice equilibrium with an assumed ratio K of lateral to vertical "
            "stress (Ka cos δ active, K0 at rest): an approximation",
            exact=False,
        )

    def solve(self, scene: Scene) -> Result:
        t0 = time.perf_counter()
        ok = self.applies(scene)
        if not ok:
            raise MechanismNotApplicableError(self.name, ok.reason)
        cols = {k: float(np.asarray(v)) for k, v in self.solve_many(
            scene_columns(scene), mode=scene.mode).items()}  # fmt: skip
        H = scene.wall.height
        dm = cols["wall_friction_angle"]
        zc, zend = cols["crack_depth"], cols["contact_end"]
        z = with_depths(np.linspace(0.0, H, 81), zc, zend)
        # the curved part: 40 depths per decay length, to 10 of them; none is within the
        # wall when the first (a fortieth of a decay length) is below its foot, and a decay
        # length of 1e308 m or more (δ ~ 1e-306°) would overflow the division
        if cols["decay"] * (H - zc) > 0.025:
            dense = zc + np.linspace(0.0, 10.0, 401) / cols["decay"]
            dense = dense[(dense > zc) & (dense < zend) & (dense < H)]
            z = np.sort(np.concatenate([z, dense]))  # the profile integrates to the thrust
        sh = janssen_profile(z, zc, zend, cols["decay"], cols["sigma0"], cols["k_gamma"])
        cd = math.cos(dm * _RAD)
        thrust = cols["thrust"]
        notes = []
        if scene.backfill.width is None:
            notes.append("no fixed wall: no arching (Coulomb / Jaky)")
        else:
            notes.append(
                f"arching: σh tends to {cols['depth_limit']:.4g} kPa at depth "
                f"(decay length {1.0 / cols['decay'] if cols['decay'] > 0 else math.inf:.4g} m)"
            )
        if scene.mode == "at-rest":
            if scene.soil.cohesion > 0 or scene.wall.adhesion > 0:
                notes.append("at rest: cohesion and adhesion do not enter (Jaky's K0)")
            if scene.soil.softening is not None and scene.wall.displacement > 0:
                notes.append("at rest: the displacement and softening are not used")
        if zc > 0:
            notes.append(f"tension crack to {zc:.4g} m: no contact with the walls above it")
        if zend < H:
            notes.append(
                f"below {zend:.4g} m the adhesion holds the fill: no lateral pressure there"
            )
        if thrust == 0.0:
            notes.append("the soil stands without support: zero thrust on the wall")
        details: dict[str, Any] = {
            "K": cols["K"],
            "kc": cols["kc"],
            "crack_depth": zc,
            "contact_end": zend,
            "decay": cols["decay"],
            "depth_limit": cols["depth_limit"],
            "wall_friction_angle_mobilised": dm,
            "fixed_wall_friction_angle_mobilised": cols["fixed_wall_friction_angle"],
        }
        arm = cols["application_height"]
        return Result(
            mechanism=self.name,
            mode=scene.mode,
            thrust=thrust,
            horizontal_thrust=cols["horizontal_thrust"],
            vertical_thrust=thrust * math.sin(dm * _RAD),
            coefficient=cols["coefficient"],
            slip_angle=None,
            friction_angle=cols["friction_angle"],
            application_height=arm,
            pressure=PressureProfile(z, sh / cd, sh),
            notes=tuple(notes),
            details=details,
            elapsed=time.perf_counter() - t0,
        )

    def solve_many(
        self, columns: Mapping[str, ArrayLike], *, mode: str = "active"
    ) -> dict[str, NDArray[Any]]:
        """Vectorised solve over ``scene_columns``-style columns (see ``earthpressure.sweep``).

        Optional columns (``soil.cohesion``, ``wall.adhesion``,
        ``backfill.fixed_wall_adhesion``) default as in the scene.
        """
        if mode not in self.modes:
            raise MechanismNotApplicableError(
                self.name, f"treats active and at-rest pressure ({mode})"
            )
        c = {k: np.asarray(v, dtype=np.float64) for k, v in columns.items()}
        require_zero(self.name, c, ("wall.batter", "backfill.slope", "seismic.kh", "seismic.kv"))
        zero = np.zeros(())
        keys = ("wall.height", "soil.unit_weight", "backfill.width", "backfill.surcharge",
                "soil.friction_angle", "wall.friction_angle",
                "backfill.fixed_wall_friction_angle", "soil.softening.residual_friction_angle",
                "soil.softening.kappa", "wall.displacement", "peak_displacement")  # fmt: skip
        arrs = [c[k] for k in keys]
        if mode == "active":
            cw = c.get("wall.adhesion", zero)
            arrs += [c.get("soil.cohesion", zero), cw, c.get("backfill.fixed_wall_adhesion", cw)]
        else:  # Jaky's K0: cohesion and adhesion do not enter
            arrs += [zero, zero, zero]
        shape = np.broadcast_shapes(*(np.shape(a) for a in arrs))
        return in_blocks(lambda a, _shp: _arching_block(a, mode), arrs, shape)


def _kc_active(coh: F64, cw: F64, sp: F64, cp: F64, pm: F64, dm: F64, Ss: F64, cd: F64) -> F64:
    """kc = c Kc cos δ of Coulomb's active wedge by superposition (0 where c = 0)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(coh > 0, cw / coh, 0.0)
    cos_sum = np.sin((90.0 - pm - dm) * _RAD)
    return coh * cohesion_coefficient(sp, cp, cos_sum, Ss, r, passive=False) * cd


def _arching_block(a: list[F64], mode: str) -> dict[str, F64]:
    """One block of :meth:`Arching.solve_many` (columns in its ``keys`` order, then c,
    c_w, c_w1)."""
    H, g, B, q, phi, d, d1, pr, kap, S, Sp, coh, cw, cw1 = a
    pm = friction_angle_at_displacement(phi, pr, kap, S, Sp, B) if mode == "active" else phi
    dm, d1m = np.minimum(d, pm), np.minimum(d1, pm)
    p, de = np.maximum(pm * _RAD, 1e-150), dm * _RAD
    sp, cp = np.sin(p), np.cos(p)
    cd = np.cos(de)
    if mode == "active":
        Ss = np.sin(p + de)
        k = coulomb_ka_level(p, de, sp, cp, Ss) * cd
        # 0 where c = 0: evaluated on the cohesive rows only
        kc = on_rows(coh > 0, _kc_active, (coh, cw, sp, cp, pm, dm, Ss, cd))
    else:
        k = 1.0 - sp
        kc = np.zeros(np.shape(k))
    tn, tn1 = np.tan(de), _tan_deg(d1m)
    sol = janssen_solution(H, g, B, q, k, kc, tn, tn1, cw, cw1)
    eh = sol["horizontal_thrust"]
    thrust = eh / cd
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # limit: inf is fine
        arm = np.where(eh > 0, sol["moment"] / eh, (H - sol["crack_depth"]) / 3.0)
        mu = tn + tn1
        limit = np.where(
            np.isfinite(B) & (mu > 0), (g * B - cw - cw1) / np.where(mu > 0, mu, 1.0), np.inf
        )
    return {
        "thrust": thrust,
        "horizontal_thrust": eh,
        "coefficient": thrust / (0.5 * g * H * H),
        "application_height": arm,
        "friction_angle": pm,
        "wall_friction_angle": dm,
        "fixed_wall_friction_angle": d1m,
        "K": k,
        "kc": kc,
        "crack_depth": sol["crack_depth"],
        "contact_end": sol["contact_end"],
        "decay": sol["decay"],
        "sigma0": sol["sigma0"],
        "k_gamma": sol["k_gamma"],
        "depth_limit": limit,
    }


@hookimpl
def ep_register_mechanisms(register: Callable[[type[FailureMechanism]], None]) -> None:
    register(Arching)
