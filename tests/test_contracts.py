"""The built-in mechanisms and laws run the contract kits of ``earthpressure.testing``
exactly as a plugin author's would: each class below only states its valid domain,
the scenes it must refuse and reference values with their source."""

from __future__ import annotations

import math
from typing import Any

import pytest
from hypothesis import strategies as st

import earthpressure as ep
from earthpressure.core.interfaces import ConstitutiveLaw, FailureMechanism
from earthpressure.plugins.classical import AtRest, Coulomb, MohrCoulombLaw, Rankine
from earthpressure.plugins.log_spiral import ACTIVE_DOMAIN, LogSpiral
from earthpressure.plugins.narrow_wedge import NarrowWedge
from earthpressure.plugins.softening import StrainSoftening
from earthpressure.testing import strategies
from earthpressure.testing.contracts import (
    ConstitutiveLawContract,
    FailureMechanismContract,
    LawReference,
    ReferenceCase,
)

RAD = math.pi / 180.0


def scene(mode: str = "active", **values: Any) -> ep.Scene:
    base = ep.Scene.model_validate(
        {
            "mode": mode,
            "wall": {"height": 6.0, "friction_angle": 0.0},
            "soil": {"unit_weight": 19.0, "friction_angle": 30.0},
        }
    )
    return base.with_values(values)


def tan2(phi: float, sign: float) -> float:
    return math.tan((45.0 + sign * phi / 2.0) * RAD) ** 2


# ---------------------------------------------------------------------- mechanisms
class TestCoulomb(FailureMechanismContract):
    @pytest.fixture
    def mechanism(self) -> FailureMechanism:
        return Coulomb()

    @pytest.fixture
    def valid_scenes(self) -> st.SearchStrategy[ep.Scene]:
        # Coulomb's closed forms: active β < φ; passive a finite wedge φ + δ + β − α < 90
        # and β > −φ (docs/theory/classical.md)
        def domain(s: ep.Scene) -> bool:
            p, d = s.soil.friction_angle, s.wall.friction_angle
            a, b = s.wall.batter, s.backfill.slope
            if s.mode == "active":
                return b < p - 0.1
            return p + d + b - a < 89.0 and b > -p + 0.1 and p + a < 89.0

        return strategies.scenes(
            ("active", "passive"),
            max_friction_angle=60.0,
            max_batter=30.0,
            max_slope=30.0,
            cohesion=False,
            seismic=False,
        ).filter(domain)

    @pytest.fixture
    def refused_scenes(self) -> list[tuple[ep.Scene, str]]:
        return [
            (scene("at-rest"), "does not treat at-rest"),
            (scene(**{"soil.cohesion": 5.0}), "cohesionless"),
            (scene(**{"seismic.kh": 0.1}), "seismic"),
            (scene(**{"backfill.slope": 30.0}), "no active wedge"),
        ]

    @pytest.fixture
    def reference_cases(self) -> list[ReferenceCase]:
        s = scene()
        e = 0.5 * 19.0 * 36.0
        return [
            ReferenceCase(s, e * tan2(30.0, -1), 1e-13, "δ = α = β = 0: Rankine tan²(45° − φ/2)"),
            ReferenceCase(
                s.with_values({"mode": "passive"}),
                e * tan2(30.0, +1),
                1e-13,
                "δ = α = β = 0: Rankine tan²(45° + φ/2)",
            ),
        ]


class TestRankine(FailureMechanismContract):
    # the c–φ stress on a slope is not linear in depth: 41 trapezoids integrate the
    # profile to 5e-5 at worst over 5000 drawn scenes (the thrust itself is integrated
    # by Gauss–Legendre)
    profile_rtol = 2e-4

    @pytest.fixture
    def mechanism(self) -> FailureMechanism:
        return Rankine()

    @pytest.fixture
    def valid_scenes(self) -> st.SearchStrategy[ep.Scene]:
        return strategies.scenes(
            ("active", "passive"),
            max_friction_angle=60.0,
            max_batter=0.0,
            max_slope=30.0,
            seismic=False,
        ).filter(lambda s: abs(s.backfill.slope) <= s.soil.friction_angle)

    @pytest.fixture
    def refused_scenes(self) -> list[tuple[ep.Scene, str]]:
        return [
            (scene(**{"wall.batter": 5.0}), "vertical back face"),
            (scene(**{"backfill.slope": 35.0}), "|backfill.slope"),
            (scene("at-rest"), "does not treat at-rest"),
        ]

    @pytest.fixture
    def reference_cases(self) -> list[ReferenceCase]:
        ka = tan2(30.0, -1)
        c = 10.0
        # active thrust with the tension crack: ½γH²Ka − 2cH√Ka + 2c²/γ
        pa = 0.5 * 19.0 * 36.0 * ka - 2 * c * 6.0 * math.sqrt(ka) + 2 * c * c / 19.0
        return [
            ReferenceCase(
                scene(**{"soil.cohesion": c}), pa, 1e-12, "c–φ active thrust, tension crack"
            )
        ]


class TestAtRest(FailureMechanismContract):
    @pytest.fixture
    def mechanism(self) -> FailureMechanism:
        return AtRest()

    @pytest.fixture
    def valid_scenes(self) -> st.SearchStrategy[ep.Scene]:
        return strategies.scenes(("at-rest",), max_batter=0.0, max_slope=0.0, seismic=False)

    @pytest.fixture
    def refused_scenes(self) -> list[tuple[ep.Scene, str]]:
        return [
            (scene("at-rest", **{"backfill.slope": 5.0}), "level ground"),
            (scene("active"), "does not treat active"),
        ]

    @pytest.fixture
    def reference_cases(self) -> list[ReferenceCase]:
        k0 = 1.0 - math.sin(30.0 * RAD)
        return [ReferenceCase(scene("at-rest"), 0.5 * k0 * 19.0 * 36.0, 1e-14, "Jaky 1 − sin φ")]


class TestNarrowWedge(FailureMechanismContract):
    @pytest.fixture
    def mechanism(self) -> FailureMechanism:
        return NarrowWedge()

    @pytest.fixture
    def valid_scenes(self) -> st.SearchStrategy[ep.Scene]:
        # passive and active, sand and c–φ soil, between vertical walls under level ground
        return st.one_of(
            strategies.narrow_passive_scenes(),
            strategies.narrow_passive_scenes(softening=False),
            strategies.scenes(("active",), max_batter=0.0, max_slope=0.0, seismic=False),
            strategies.scenes(
                ("passive",), max_friction_angle=45.0, max_batter=0.0, max_slope=0.0,
                seismic=False, cohesion=True,
            ),
        )  # fmt: skip

    @pytest.fixture
    def curve_scenes(self) -> st.SearchStrategy[ep.Scene]:
        return strategies.narrow_passive_scenes()  # the curve needs the peak Sp

    @pytest.fixture
    def refused_scenes(self) -> list[tuple[ep.Scene, str]]:
        d = ep.default_scene()
        return [
            (d.with_values({"mode": "at-rest"}), "active and passive"),
            (d.with_values({"wall.batter": 5.0}), "vertical walls"),
            (d.with_values({"backfill.slope": 5.0}), "level ground"),
            (d.with_values({"soil.friction_angle": 60.0, "wall.friction_angle": 40.0}), "φ + δ"),
        ]

    @pytest.fixture
    def reference_cases(self) -> list[ReferenceCase]:
        wide = ep.default_scene().with_values({"backfill.width": 1e4, "wall.displacement": 0.0})

        def coulomb(s: ep.Scene) -> float:
            return Coulomb().solve(s.with_values({"backfill.width": None})).thrust

        return [ReferenceCase(wide, coulomb, 1e-12, "a very wide backfill is Coulomb's wedge")]


class TestLogSpiralActive(FailureMechanismContract):
    # the thrust of the scalar and the vectorised solves agrees to 1e-12 (1e-11 with a
    # tension crack: tests/test_log_spiral_active.py); the slip angle follows the argmax
    # Θ*, which both take at the end of the final bracket nearer the root of dE/dΘ (to
    # ~1e-12 on flat maxima), but next to the plane limit (δ = 0 with |α| ~ 1e-7° or
    # |β| ~ 5e-8°, φ = 5–7°) dE/dΘ at Θ = 0 is of the order of its rounding, and the two
    # solves' Θ* (~1e-8 rad) differ by their rounding: slip angles 2.4e-9 and 1.2e-8
    # apart, relative, the largest found on 24 hypothesis seeds; the crack depth, hence
    # the application height, is a root found to 1e-12 of the wall below it: columns
    # compared to 1e-7 here
    vectorised_rtol = 1e-7

    @pytest.fixture
    def mechanism(self) -> FailureMechanism:
        return LogSpiral()

    @pytest.fixture
    def valid_scenes(self) -> st.SearchStrategy[ep.Scene]:
        # the active domain (docs/theory/log-spiral.md, "Active pressure"), no fixed wall
        (plo, phi_), (alo, ahi), (blo, bhi) = (
            ACTIVE_DOMAIN["friction_angle"],
            ACTIVE_DOMAIN["batter"],
            ACTIVE_DOMAIN["slope_over_phi"],
        )

        def domain(s: ep.Scene) -> bool:
            p, d = s.soil.friction_angle, s.wall.friction_angle
            a, b = s.wall.batter, s.backfill.slope
            return (
                plo <= p <= phi_ and alo <= a <= ahi and blo * p <= b <= bhi * p and d >= b
                and (s.soil.cohesion == 0 or b == 0)
            )  # fmt: skip

        return st.one_of(
            strategies.scenes(
                ("active",), max_friction_angle=55.0, max_batter=10.0, max_slope=45.0,
                cohesion=False, width=False, seismic=False,
            ),
            strategies.scenes(
                ("active",), max_friction_angle=55.0, max_batter=10.0, max_slope=0.0,
                width=False, seismic=False,
            ),
        ).filter(domain)  # fmt: skip

    @pytest.fixture
    def refused_scenes(self) -> list[tuple[ep.Scene, str]]:
        return [
            (scene("at-rest"), "at-rest"),
            (scene(**{"wall.batter": 5.0}), "wall.batter"),
            (scene(**{"backfill.slope": 10.0}), "δ >= backfill.slope"),
            (scene(**{"soil.cohesion": 5.0, "backfill.slope": -5.0}), "level ground"),
            (scene(**{"seismic.kh": 0.1}), "seismic"),
        ]

    @pytest.fixture
    def reference_cases(self) -> list[ReferenceCase]:
        ka, c = tan2(30.0, -1), 10.0
        e = 0.5 * 19.0 * 36.0
        # the tension crack at δ = 0: ½γH²Ka − 2cH√Ka + 2c²/γ (as Rankine's)
        pa = e * ka - 2 * c * 6.0 * math.sqrt(ka) + 2 * c * c / 19.0
        return [
            ReferenceCase(scene(), e * ka, 1e-13, "δ = α = β = 0: Rankine tan²(45° − φ/2)"),
            ReferenceCase(
                scene(**{"soil.cohesion": c}), pa, 1e-12, "c–φ, δ = 0: Rankine's tension crack"
            ),
        ]


class TestArching(FailureMechanismContract):
    #: Janssen's profile is curved: the trapezoidal integral of its sampled depths differs
    #: from the exact thrust by O(h²) (the thrust is the exact integral)
    profile_rtol = 1e-4

    @pytest.fixture
    def mechanism(self) -> FailureMechanism:
        from earthpressure.plugins.arching import Arching

        return Arching()

    @pytest.fixture
    def valid_scenes(self) -> st.SearchStrategy[ep.Scene]:
        # active and at-rest fills between vertical walls under level ground
        return strategies.scenes(
            ("active", "at-rest"), max_batter=0.0, max_slope=0.0, seismic=False
        )

    @pytest.fixture
    def refused_scenes(self) -> list[tuple[ep.Scene, str]]:
        d = ep.default_scene()
        return [
            (d, "active and at-rest"),  # the base case is passive
            (d.with_values({"mode": "active", "wall.batter": 5.0}), "vertical walls"),
            (d.with_values({"mode": "active", "backfill.slope": 5.0}), "level ground"),
        ]

    @pytest.fixture
    def reference_cases(self) -> list[ReferenceCase]:
        wide = ep.default_scene().with_values(
            {"mode": "active", "soil.softening": None, "backfill.width": 1e6}
        )

        def coulomb(s: ep.Scene) -> float:
            return Coulomb().solve(s.with_values({"backfill.width": None})).thrust

        return [ReferenceCase(wide, coulomb, 1e-6, "a very wide fill is Coulomb's active wedge")]


# ---------------------------------------------------------------------- laws
class TestMohrCoulombLaw(ConstitutiveLawContract):
    monotone = "non-increasing"  # constant: both ways

    @pytest.fixture
    def law(self) -> ConstitutiveLaw:
        return MohrCoulombLaw()

    @pytest.fixture
    def valid_params(self) -> st.SearchStrategy[dict[str, Any]]:
        return st.fixed_dictionaries({"friction_angle": st.floats(0.5, 89.5)})

    @pytest.fixture
    def invalid_params(self) -> list[dict[str, Any]]:
        return [{}, {"friction_angle": 0.0}, {"friction_angle": 90.0}, {"friction_angle": -5.0}]

    @pytest.fixture
    def reference_values(self) -> list[LawReference]:
        return [LawReference({"friction_angle": 33.0}, 0.4, 33.0, 0.0, "constant φ")]


class TestStrainSoftening(ConstitutiveLawContract):
    monotone = "non-increasing"

    @pytest.fixture
    def law(self) -> ConstitutiveLaw:
        return StrainSoftening()

    @pytest.fixture
    def valid_params(self) -> st.SearchStrategy[dict[str, Any]]:
        @st.composite
        def params(draw: Any) -> dict[str, Any]:
            phi = draw(st.floats(1.0, 89.0))
            return {
                "peak_friction_angle": phi,
                "residual_friction_angle": draw(st.floats(0.05, 1.0)) * phi,
                "kappa": draw(st.floats(0.0, 1e6)),
                "peak_strain": draw(st.floats(0.0, 0.1)),
            }

        return params()

    @pytest.fixture
    def invalid_params(self) -> list[dict[str, Any]]:
        ok = {"peak_friction_angle": 40.0, "residual_friction_angle": 30.0, "kappa": 300.0}
        return [
            {**ok, "residual_friction_angle": 41.0},  # φr > φp
            {**ok, "kappa": -1.0},
            {**ok, "peak_strain": -0.01},
            {"peak_friction_angle": 40.0},
        ]

    @pytest.fixture
    def reference_values(self) -> list[LawReference]:
        p = {
            "peak_friction_angle": 40.0,
            "residual_friction_angle": 30.0,
            "kappa": 300.0,
            "peak_strain": 0.02,
        }
        one = 40.0 - 10.0 * (1.0 - math.exp(-1.0))
        return [
            LawReference(p, 0.02, 40.0, 0.0, "eq. 1 at the peak: φp"),
            LawReference(p, 0.02 + 1 / math.sqrt(300.0), one, 1e-12, "eq. 1, κ(εa − εap)² = 1"),
        ]


# ---------------------------------------------------------------------- the kit can fail
BROKEN = """
import math
import pytest
from earthpressure.plugins.classical import Coulomb
from earthpressure.testing import strategies
from earthpressure.testing.contracts import FailureMechanismContract


class NaNAboveOneMetre(Coulomb):
    # wrong on most of the domain hypothesis draws (walls taller than 1 m), so the kit
    # must catch it whatever the seed; a bug confined to a rarely drawn corner
    # (surcharge > 100 kPa) was missed by 50 examples for some seeds
    name = "broken-nan"

    def solve(self, scene):
        r = super().solve(scene)
        if scene.wall.height > 1.0:
            return type(r)(**{**{f: getattr(r, f) for f in r.__slots__}, "thrust": math.nan})
        return r


class OffByAMillionth(Coulomb):
    name = "broken-vectorised"

    def solve_many(self, columns, *, mode):
        out = super().solve_many(columns, mode=mode)
        out["thrust"] = out["thrust"] * (1 + 1e-6)
        return out


def scenes():
    return strategies.scenes(
        ("active",), max_friction_angle=45.0, max_batter=0.0, max_slope=0.0,
        cohesion=False, seismic=False,
    )


class TestNaN(FailureMechanismContract):
    @pytest.fixture
    def mechanism(self):
        return NaNAboveOneMetre()

    @pytest.fixture
    def valid_scenes(self):
        return scenes()


class TestVectorised(FailureMechanismContract):
    @pytest.fixture
    def mechanism(self):
        return OffByAMillionth()

    @pytest.fixture
    def valid_scenes(self):
        return scenes()
"""


CONFTEST = """
from hypothesis import HealthCheck, Phase, settings

# find a failure, do not shrink it
settings.register_profile(
    "kit-meta",
    deadline=None,
    max_examples=200,
    phases=[Phase.generate],
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
"""


def test_the_kit_fails_broken_mechanisms(pytester: pytest.Pytester) -> None:
    pytester.makepyfile(test_broken=BROKEN)
    pytester.makeconftest(CONFTEST)
    result = pytester.runpytest_subprocess(
        "-q", "-p", "no:cacheprovider", "--hypothesis-profile=kit-meta", "--hypothesis-seed=0"
    )
    outcomes = result.parseoutcomes()
    failed = {
        line.split("::")[1] + "::" + line.split("::")[2].split(" ")[0]
        for line in result.outlines
        if line.startswith("FAILED")
    }
    assert {
        "TestNaN::test_valid_domain_is_accepted_with_finite_results",
        "TestNaN::test_refuses_with_a_reason_or_gives_finite_results",
        "TestVectorised::test_solve_many_equals_solve_row_by_row",
        "TestVectorised::test_sweep_takes_the_vectorised_path",
    } <= failed, result.outlines
    assert outcomes["failed"] == len(failed)
