"""Built-in plugin ``classical``: Rankine, Coulomb and at-rest (Jaky) mechanisms, and the
``mohr-coulomb`` constitutive law.

Registered through the ``earthpressure`` entry-point group like any third-party plugin.
Theory and validity ranges: ``docs/theory/classical.md``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field

from earthpressure import coefficients as K
from earthpressure.core.interfaces import (
    Applicability,
    ConstitutiveLaw,
    FailureMechanism,
    ParameterModel,
)
from earthpressure.core.models import Scene
from earthpressure.core.results import PressureProfile, Result, linear_columns, linear_result
from earthpressure.errors import EarthPressureError, MechanismNotApplicableError
from earthpressure.hookspecs import hookimpl
from earthpressure.validation import require_zero

_RAD = math.pi / 180.0


class MohrCoulombLaw(ConstitutiveLaw):
    """Perfectly plastic Mohr–Coulomb: the friction angle does not depend on strain."""

    name = "mohr-coulomb"
    title = "Mohr–Coulomb, constant friction angle (no softening)"
    references = ("Coulomb (1776); Mohr (1900)",)

    class Params(ParameterModel):
        friction_angle: float = Field(gt=0, lt=90, description="φ [deg], 0 < φ < 90")

    def friction_angle(self, params: ParameterModel, strain: ArrayLike) -> NDArray[np.float64]:
        assert isinstance(params, MohrCoulombLaw.Params)
        s = np.asarray(strain, dtype=np.float64)
        return np.full(s.shape, params.friction_angle)


def refuse(mech: FailureMechanism, scene: Scene) -> None:
    """Raise ``MechanismNotApplicableError`` with the reason if ``mech`` does not apply."""
    ok = mech.applies(scene)
    if not ok:
        raise MechanismNotApplicableError(mech.name, ok.reason)


def common_reasons(mech: FailureMechanism, scene: Scene) -> str | None:
    """Reasons shared by the static mechanisms: mode and seismic loading."""
    if scene.mode not in mech.modes:
        return f"does not treat {scene.mode} pressure (modes: {', '.join(mech.modes)})"
    if scene.seismic.active:
        return "does not treat seismic loading (kh, kv != 0); use a seismic mechanism"
    return None


def _timed(t0: float) -> float:
    return time.perf_counter() - t0


class Coulomb(FailureMechanism):
    """Coulomb's planar wedge, closed form, with δ, α, β and a uniform surcharge."""

    name = "coulomb"
    title = "Coulomb planar wedge (closed form; δ, α, β, surcharge)"
    references = (
        "C. A. Coulomb (1776), Essai sur une application des règles de maximis et minimis",
        "B. M. Das, Principles of Geotechnical Engineering, Coulomb's Ka and Kp",
    )
    modes = ("active", "passive")
    cost = 1
    reference = "earthpressure.testing.oracles:coulomb"
    vectorised = True

    def applies(self, scene: Scene) -> Applicability:
        r = common_reasons(self, scene)
        if r:
            return Applicability.no(r)
        if scene.soil.cohesion > 0:
            return Applicability.no(
                "treats cohesionless soil only (cohesion > 0); use log-spiral (level ground, "
                "wall friction) or rankine for c–φ soil"
            )
        phi, beta = scene.soil.friction_angle, scene.backfill.slope
        if scene.mode == "active" and beta >= phi:
            return Applicability.no(
                f"no active wedge exists for backfill.slope β = {beta} >= φ = {phi}"
            )
        try:
            self._k(scene)
        except EarthPressureError as exc:
            return Applicability.no(str(exc).split(": ", 1)[-1])
        width = scene.backfill.width
        sp = scene.peak_displacement
        if width is not None and sp is not None and scene.wall.displacement > sp:
            return Applicability.yes(
                "S > Sp: ignores the strain softening of the backfill (use narrow-wedge)",
                exact=False,
            )
        if width is not None:
            crit = self.critical_width(scene)
            if width < crit:  # active too: the fixed wall cuts the active wedge as well
                return Applicability.yes(
                    f"backfill.width B = {width:g} m < critical width {crit:.4g} m: the fixed wall "
                    f"cuts Coulomb's {scene.mode} wedge (use narrow-wedge)",
                    exact=False,
                )
        d = scene.wall.friction_angle
        if scene.mode == "passive" and d > phi / 3:
            # a rough wall curves the passive slip surface; the plane overestimates Kp
            # (log-spiral: 7 % less at φ = 30°, δ = φ/2; 34 % less at δ = φ = 30°)
            return Applicability.yes(
                f"δ = {d:g} > φ/3 = {phi / 3:.4g}: the planar wedge overestimates passive "
                "resistance (use log-spiral)",
                exact=False,
            )
        return Applicability.yes()

    def _k(self, scene: Scene) -> float:
        args = (
            scene.soil.friction_angle,
            scene.wall.friction_angle,
            scene.wall.batter,
            scene.backfill.slope,
        )
        f = K.coulomb_kp if scene.mode == "passive" else K.coulomb_ka
        return float(f(*args))

    def solve_many(
        self, columns: Mapping[str, ArrayLike], *, mode: str
    ) -> dict[str, NDArray[np.float64]]:
        """Vectorised solve over ``scene_columns``-style columns (see ``earthpressure.sweep``)."""
        if mode not in self.modes:
            raise MechanismNotApplicableError(self.name, f"does not treat {mode} pressure")
        return _coulomb_many({k: np.asarray(v, dtype=np.float64) for k, v in columns.items()}, mode)

    def critical_angle(self, scene: Scene) -> float:
        """ρ of the critical plane from the horizontal [deg]."""
        return float(
            K.coulomb_critical_angle(
                scene.soil.friction_angle,
                scene.wall.friction_angle,
                scene.wall.batter,
                scene.backfill.slope,
                passive=scene.mode == "passive",
            )
        )

    def critical_width(self, scene: Scene, rho_deg: float | None = None) -> float:
        """Horizontal reach of the critical wedge at the surface from the wall top [m]."""
        rho = self.critical_angle(scene) if rho_deg is None else rho_deg
        h, a, b = scene.wall.height, scene.wall.batter, scene.backfill.slope
        return float(K.planar_wedge_width(h, a, b, rho))

    def solve(self, scene: Scene) -> Result:
        t0 = time.perf_counter()
        refuse(self, scene)
        H, g = scene.wall.height, scene.soil.unit_weight
        d = scene.wall.friction_angle
        q = scene.backfill.surcharge
        k = self._k(scene)
        rho = self.critical_angle(scene)
        # the same terms as _coulomb_many, in floats (a scalar solve stays faster than a
        # one-row vectorised call); the surcharge scales K alike on every plane
        e_g = 0.5 * k * g * H * H
        e_q = k * q * H * float(K.surcharge_factor(scene.wall.batter, scene.backfill.slope))
        incl = (d - scene.wall.batter) if scene.mode == "passive" else (d + scene.wall.batter)
        notes = []
        if scene.mode == "passive" and d > scene.soil.friction_angle / 3:
            notes.append("planar Coulomb overestimates Kp for δ > φ/3 (log-spiral gives less)")
        if scene.wall.displacement > 0:
            notes.append("limit state: the displacement S is not used (fully mobilised)")
        if scene.soil.softening is not None:
            notes.append("peak friction angle used; softening is treated by narrow-wedge")
        return linear_result(
            mechanism=self.name,
            mode=scene.mode,
            height=H,
            unit_weight=g,
            thrust_gamma=e_g,
            thrust_q=e_q,
            inclination=incl,
            slip_angle=rho,
            friction_angle=scene.soil.friction_angle,
            notes=notes,
            details={"K": k, "critical_width": self.critical_width(scene, rho)},
            elapsed=_timed(t0),
        )


def _coulomb_many(
    c: Mapping[str, NDArray[np.float64]], mode: str
) -> dict[str, NDArray[np.float64]]:
    """Vectorised Coulomb: the closed forms of ``earthpressure.coefficients`` (which
    validate every row) with the surcharge term of ``Coulomb.solve``."""
    require_zero("coulomb", c, ("soil.cohesion", "seismic.kh", "seismic.kv"))
    phi, d = c["soil.friction_angle"], c["wall.friction_angle"]
    a, b = c["wall.batter"], c["backfill.slope"]
    passive = mode == "passive"
    k = (K.coulomb_kp if passive else K.coulomb_ka)(phi, d, a, b)
    H, g, q = c["wall.height"], c["soil.unit_weight"], c["backfill.surcharge"]
    cols = linear_columns(
        height=H,
        unit_weight=g,
        thrust_gamma=0.5 * k * g * H * H,
        thrust_q=k * q * H * K.surcharge_factor(a, b),
        inclination=d - a if passive else d + a,
    )
    cols["slip_angle"] = K.coulomb_critical_angle(phi, d, a, b, passive=passive)
    cols["friction_angle"] = np.broadcast_to(phi, cols["thrust"].shape).astype(np.float64)
    return cols


class Rankine(FailureMechanism):
    """Rankine's stress state: level or sloping ground, c–φ soil, surcharge, vertical wall."""

    name = "rankine"
    title = "Rankine (sloping ground, c–φ with tension crack, surcharge)"
    references = (
        "W. J. M. Rankine (1857), On the stability of loose earth",
        "S. K. Mazindrani and M. H. Ganjali (1997), Lateral earth pressure problem of "
        "cohesive backfill with inclined surface, J. Geotech. Geoenviron. Eng. 123(2)",
    )
    modes = ("active", "passive")
    cost = 1
    reference = "earthpressure.testing.oracles:rankine"

    def applies(self, scene: Scene) -> Applicability:
        r = common_reasons(self, scene)
        if r:
            return Applicability.no(r)
        if scene.wall.batter != 0:
            return Applicability.no("needs a vertical back face (wall.batter = 0)")
        phi, beta = scene.soil.friction_angle, scene.backfill.slope
        if abs(beta) > phi:
            return Applicability.no(f"needs |backfill.slope β| = {abs(beta)} <= φ = {phi}")
        smooth = scene.wall.friction_angle == 0 or scene.backfill.slope != 0
        if scene.backfill.width is not None:
            return Applicability.yes("ignores the fixed wall at backfill.width", exact=False)
        if scene.wall.adhesion > 0:
            return Applicability.yes("assumes a smooth wall (wall.adhesion ignored)", exact=False)
        return Applicability.yes(
            "" if smooth else "assumes a smooth wall (δ ignored)", exact=smooth
        )

    def _sigma_raw(self, scene: Scene, z: ArrayLike) -> NDArray[np.float64]:
        """Lateral stress parallel to the slope at depth z [kPa], tension negative."""
        phi = scene.soil.friction_angle * _RAD
        beta = scene.backfill.slope * _RAD
        g, c, q = scene.soil.unit_weight, scene.soil.cohesion, scene.backfill.surcharge
        sv = g * np.asarray(z, dtype=np.float64) + q  # vertical stress
        cb, cp, sp = math.cos(beta), math.cos(phi), math.sin(phi)
        sign = 1.0 if scene.mode == "active" else -1.0
        if c == 0.0:  # Rankine, cancellation-free (Das's K already holds the factor cos β)
            f = K.rankine_ka if sign > 0 else K.rankine_kp
            return sv * float(f(scene.soil.friction_angle, scene.backfill.slope))
        # Mazindrani & Ganjali (1997), multiplied through by σv so that c = 0 and σv = 0
        # are regular: σv·K = {2σv cos²β + 2c cosφ sinφ ∓ √[4σv² cos²β(cos²β − cos²φ)
        #   + 4c² cos²φ + 8cσv cos²β sinφ cosφ]}/cos²φ − σv,  σ = σv K cosβ.
        # For c = 0 this is Rankine's sloping-ground K; for β = 0 it is K σv ∓ 2c√K.
        # cos²β − cos²φ as sin(φ + β)·sin(φ − β): no cancellation as β nears φ (at β = φ
        # the difference of squares kept only round-off: 1e-11 relative in the thrust)
        d2 = math.sin(phi + beta) * math.sin(phi - beta)
        root = np.sqrt(
            np.maximum(
                4 * sv * sv * cb * cb * d2 + 4 * c * c * cp * cp + 8 * c * sv * cb * cb * sp * cp,
                0.0,
            )
        )
        svk = (2 * sv * cb * cb + 2 * c * cp * sp - sign * root) / (cp * cp) - sv
        return svk * cb

    def _sigma(self, scene: Scene, z: ArrayLike) -> NDArray[np.float64]:
        """Lateral stress with the tension cut-off (no negative pressure)."""
        return np.maximum(self._sigma_raw(scene, z), 0.0)

    def solve(self, scene: Scene) -> Result:
        t0 = time.perf_counter()
        refuse(self, scene)
        H, g = scene.wall.height, scene.soil.unit_weight
        c, q = scene.soil.cohesion, scene.backfill.surcharge
        beta = scene.backfill.slope
        phi = scene.soil.friction_angle
        notes: list[str] = []
        details: dict[str, float] = {}
        if c == 0.0 and beta != 0.0:
            # cohesionless on a slope: σ = Ka (γz + q) along the slope, closed form
            k = float(
                K.rankine_ka(phi, beta) if scene.mode == "active" else K.rankine_kp(phi, beta)
            )
            thrust = 0.5 * k * g * H * H + k * q * H
            moment = k * g * H**3 / 6 + k * q * H * H / 2
            details["K"] = k
            z = np.linspace(0.0, H, 41)
            p = self._sigma(scene, z)
            height = moment / thrust if thrust > 0 else H / 3
        elif beta == 0.0:
            # exact closed form with the tension crack
            if scene.mode == "active":
                k = float(K.rankine_ka(phi))
                sk = math.sqrt(k)
                zc = min(max((2 * c * sk - k * q) / (k * g), 0.0), H)
                thrust = 0.5 * k * g * (H * H - zc * zc) + (k * q - 2 * c * sk) * (H - zc)
                thrust = max(thrust, 0.0)
                moment = (  # about the base, of p(z) = kγz + kq − 2c√k on [zc, H]
                    k * g * (H**3 / 6 - zc * zc * H / 2 + zc**3 / 3)
                    + (k * q - 2 * c * sk) * (H - zc) ** 2 / 2
                )
                details["tension_crack_depth"] = zc
                if zc > 0:
                    notes.append(f"tension crack to {zc:.4g} m: no negative pressure above it")
            else:
                k = float(K.rankine_kp(phi))
                sk = math.sqrt(k)
                thrust = 0.5 * k * g * H * H + (k * q + 2 * c * sk) * H
                moment = k * g * H**3 / 6 + (k * q + 2 * c * sk) * H * H / 2
            details["K"] = k
            # the profile is linear on each side of the crack: a node at its depth makes
            # the trapezoidal integral of the profile the thrust
            crack = [details["tension_crack_depth"]] if "tension_crack_depth" in details else []
            z = np.unique(np.concatenate([np.linspace(0.0, H, 41), crack]))
            p = self._sigma(scene, z)
            height = moment / thrust if thrust > 0 else H / 3
        else:
            zc = 0.0
            if scene.mode == "active" and c > 0:
                zc = self._crack_depth(scene)
                details["tension_crack_depth"] = zc
                if zc > 0:
                    notes.append(f"tension crack to {zc:.4g} m: no negative pressure above it")
            # Gauss–Legendre on [zc, H], on intervals graded geometrically towards zc: the
            # stress is smooth there, but √(a z² + b z + c) has its branch point just above
            # zc when c is small (or β = φ), which 64 nodes on one interval resolved to
            # 1e-11 only (φ = β = 12°, c = 0.25 kPa, H = 11 m, against mpmath's quadrature)
            xg, wg = np.polynomial.legendre.leggauss(16)
            edges = zc + (H - zc) * np.concatenate([[0.0], np.geomspace(2.0**-40, 1.0, 41)])
            lo, hi = edges[:-1, None], edges[1:, None]
            zz = (lo + (hi - lo) * (xg + 1) / 2).ravel()
            ww = ((hi - lo) / 2 * wg).ravel()
            pz = self._sigma(scene, zz)
            thrust = float(np.dot(ww, pz))
            height = float(np.dot(ww, pz * (H - zz)) / thrust) if thrust > 0 else H / 3
            # 41 depths over [0, H] and 41 over the loaded part [zc, H]: the profile is
            # nonlinear there, its trapezoidal integral the thrust to ~1e-5
            grid = np.linspace(0.0, 1.0, 41)
            z = np.unique(np.concatenate([H * grid, zc + (H - zc) * grid]))
            p = self._sigma(scene, z)
        if scene.wall.friction_angle and beta == 0.0:
            notes.append("Rankine assumes a smooth wall: δ is ignored, thrust normal to the wall")
        if scene.mode == "passive" and scene.backfill.width is not None:
            notes.append("semi-infinite backfill assumed: the fixed wall is ignored")
        incl = beta  # thrust parallel to the ground surface
        prof = PressureProfile(z, p, p * math.cos(incl * _RAD))
        return Result(
            mechanism=self.name,
            mode=scene.mode,
            thrust=thrust,
            horizontal_thrust=thrust * math.cos(incl * _RAD),
            vertical_thrust=thrust * math.sin(incl * _RAD),
            coefficient=thrust / (0.5 * g * H * H),
            slip_angle=self._slip_angle(scene),
            friction_angle=phi,
            application_height=height,
            pressure=prof,
            notes=tuple(notes),
            details=details,
            elapsed=_timed(t0),
        )

    def _slip_angle(self, scene: Scene) -> float | None:
        if scene.backfill.slope != 0:
            return None
        phi = scene.soil.friction_angle
        return 45 + phi / 2 if scene.mode == "active" else 45 - phi / 2

    def _crack_depth(self, scene: Scene) -> float:
        """Depth where the active stress changes sign (bisection to machine precision)."""
        H = scene.wall.height

        def f(z: float) -> float:
            return float(self._sigma_raw(scene, z))

        if f(H) <= 0:
            return H
        if f(0.0) > 0:
            return 0.0
        lo, hi = 0.0, H
        while hi - lo > 4e-16 * H:
            mid = 0.5 * (lo + hi)
            if mid in (lo, hi):
                break
            if f(mid) > 0:
                hi = mid
            else:
                lo = mid
        return hi


class AtRest(FailureMechanism):
    """At-rest pressure with Jaky's K0 = 1 − sin φ on a vertical wall."""

    name = "at-rest"
    title = "At rest, Jaky K0 = 1 − sin φ"
    references = ("J. Jaky (1944), The coefficient of earth pressure at rest",)
    modes = ("at-rest",)
    cost = 0
    reference = "earthpressure.testing.oracles:at_rest"
    vectorised = True

    def applies(self, scene: Scene) -> Applicability:
        r = common_reasons(self, scene)
        if r:
            return Applicability.no(r)
        if scene.wall.batter != 0 or scene.backfill.slope != 0:
            return Applicability.no("Jaky's K0 is for a vertical wall and level ground")
        return Applicability.yes()

    def solve_many(
        self, columns: Mapping[str, ArrayLike], *, mode: str = "at-rest"
    ) -> dict[str, NDArray[np.float64]]:
        """Vectorised K0 (γH²/2 + qH) over ``scene_columns``-style columns."""
        if mode != "at-rest":
            raise MechanismNotApplicableError(self.name, f"does not treat {mode} pressure")
        c = {k: np.asarray(v, dtype=np.float64) for k, v in columns.items()}
        require_zero(self.name, c, ("wall.batter", "backfill.slope", "seismic.kh", "seismic.kv"))
        H, g, q = c["wall.height"], c["soil.unit_weight"], c["backfill.surcharge"]
        k0 = K.jaky_k0(c["soil.friction_angle"])
        cols = linear_columns(
            height=H,
            unit_weight=g,
            thrust_gamma=0.5 * k0 * g * H * H,
            thrust_q=k0 * q * H,
            inclination=0.0,
        )
        phi = c["soil.friction_angle"]
        cols["friction_angle"] = np.broadcast_to(phi, cols["thrust"].shape).astype(np.float64)
        return cols

    def solve(self, scene: Scene) -> Result:
        t0 = time.perf_counter()
        refuse(self, scene)
        H, g, q = scene.wall.height, scene.soil.unit_weight, scene.backfill.surcharge
        k0 = float(K.jaky_k0(scene.soil.friction_angle))
        e_g, e_q = 0.5 * k0 * g * H * H, k0 * q * H
        notes = ["normally consolidated soil; no wall friction at rest (thrust horizontal)"]
        if scene.soil.cohesion > 0:
            notes.append("cohesion does not enter Jaky's K0 (effective-stress coefficient)")
        return linear_result(
            mechanism=self.name,
            mode=scene.mode,
            height=H,
            unit_weight=g,
            thrust_gamma=e_g,
            thrust_q=e_q,
            inclination=0.0,
            slip_angle=None,
            friction_angle=scene.soil.friction_angle,
            notes=notes,
            details={"K0": k0},
            elapsed=_timed(t0),
        )


@hookimpl
def ep_register_laws(register: Callable[[type[ConstitutiveLaw]], None]) -> None:
    register(MohrCoulombLaw)


@hookimpl
def ep_register_mechanisms(register: Callable[[type[FailureMechanism]], None]) -> None:
    register(Coulomb)
    register(Rankine)
    register(AtRest)
