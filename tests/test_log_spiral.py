"""The passive log-spiral mechanism (docs/theory/log-spiral.md).

Published values: Kérisel & Absi (1990) and Caquot & Kérisel (1948), in tests/data with
their sources. Exact limits: Rankine wherever Rankine's stress field is an exact solution
(smooth vertical wall on level ground, with surcharge and cohesion; δ = −β on falling
ground). Invariants: passive log-spiral <= planar Coulomb, monotone in δ, homogeneous in
(γ, q, c); the vectorised and the scalar solves agree; an independent quadrature of the
same family (earthpressure.testing.reference) agrees.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import earthpressure as ep
from earthpressure import coefficients as K
from earthpressure.core.models import scene_columns
from earthpressure.errors import InvalidInputError, MechanismNotApplicableError
from earthpressure.plugins.log_spiral import (
    DOMAIN,
    LogSpiral,
    solve_spiral,
    solve_spiral_scalar,
)
from earthpressure.testing.reference import (
    brute_force_log_spiral,
    brute_force_log_spiral_cut,
    rotational_upper_bound,
)

DATA = Path(__file__).parent / "data"


def _table(name: str) -> np.ndarray:
    with open(DATA / name, encoding="utf-8") as fh:
        rows = list(csv.reader(line for line in fh if not line.startswith("#")))
    return np.array([[float(x) for x in r] for r in rows[1:]])


def _cols(phi, d, a=0.0, b=0.0, q=0.0, c=0.0, H=1.0, g=2.0):
    n = np.broadcast(phi, d, a, b, q, c, H, g).shape
    f = lambda x: np.broadcast_to(np.asarray(x, dtype=float), n)  # noqa: E731
    return {
        "wall.height": f(H), "soil.unit_weight": f(g), "soil.friction_angle": f(phi),
        "wall.friction_angle": f(d), "wall.batter": f(a), "backfill.slope": f(b),
        "backfill.surcharge": f(q), "soil.cohesion": f(c),
    }  # fmt: skip


def _one(phi, d, a=0.0, b=0.0, q=0.0, c=0.0, H=1.0, g=2.0):
    return {k: float(v) for k, v in _cols(phi, d, a, b, q, c, H, g).items()}


def _scene(mode="passive", phi=30.0, d=0.0, a=0.0, b=0.0, q=0.0, c=0.0, H=6.0, **bf):
    return ep.Scene.model_validate(
        {
            "mode": mode,
            "wall": {"height": H, "friction_angle": d, "batter": a},
            "soil": {"unit_weight": 19.0, "friction_angle": phi, "cohesion": c},
            "backfill": {"slope": b, "surcharge": q, **bf},
        }
    )


def _kp(table: np.ndarray) -> np.ndarray:
    phi, r = table[:, 1], table[:, 0]
    return solve_spiral(_cols(phi, r * phi)).thrust  # γ = 2, H = 1: E = K


def _coulomb(phi: np.ndarray, d: np.ndarray) -> np.ndarray:
    out = np.full(phi.shape, np.inf)
    ok = phi + d < 90
    out[ok] = K.coulomb_kp(phi[ok], d[ok])
    return out


# ------------------------------------------------------------------ published values
def test_kerisel_absi_level_ground():
    """Within 3 % of Kérisel–Absi at 23 of their 24 values (φ = 20–45°, δ/φ = 0, 1/3,
    2/3, 1); the exception, φ = 45° with δ/φ = 2/3, is +4.2 % (their 2/3 column is
    irregular: 35° lies 2.8 % above us, 45° 4.2 % below)."""
    t = _table("kerisel_absi_passive_level.csv")
    dev = _kp(t) / t[:, 2] - 1
    odd = (t[:, 1] == 45) & np.isclose(t[:, 0], 2 / 3)
    assert np.max(np.abs(dev[~odd])) < 0.03
    assert 0.03 < dev[odd][0] < 0.045
    # δ = 0 is Rankine (exact): what is left is the table's rounding (2–3 figures)
    assert np.max(np.abs(dev[t[:, 0] == 0])) < 0.006


def test_published_passive_values_lie_below_coulomb():
    """Coulomb's translating wedge is a kinematically admissible mechanism, so no exact
    (stress-characteristics) passive coefficient exceeds it. Every δ > 0 value of the
    Kérisel–Absi files we use obeys that; the file labelled δ/φ = 2/5 does not at its own
    label (φ = 20–40°), which is why its label cannot be right and it is not used."""
    t = _table("kerisel_absi_passive_level.csv")
    rough = t[:, 0] > 0
    assert np.all(t[rough, 2] <= _coulomb(t[rough, 1], t[rough, 0] * t[rough, 1]))
    bad = _table("kerisel_absi_passive_level_disputed.csv")
    over = bad[:, 2] > _coulomb(bad[:, 1], bad[:, 0] * bad[:, 1])
    assert over[bad[:, 1] <= 40].all()


def test_kerisel_absi_two_thirds_column_is_irregular():
    """A rigorous kinematic bound (one rotating log-spiral block, the same linear
    pressure inclined at δ; Rankine at δ = 0) lies 0.6 % below Kérisel–Absi's (35°, 2/3)
    entry, 8.0, which an exact value cannot exceed: part of our −2.8 % there is theirs."""
    assert rotational_upper_bound(1.0, 2.0, 30.0, 0.0) == pytest.approx(3.0, rel=1e-8)
    ub = rotational_upper_bound(1.0, 2.0, 35.0, 35.0 * 2 / 3)
    assert ub < 8.0 * 0.995
    assert solve_spiral_scalar(_one(35.0, 35.0 * 2 / 3)).thrust < ub


def test_caquot_kerisel_1948_level_ground():
    """Look's two-figure Caquot–Kérisel values: within 3.7 % for δ/φ <= 1/3; at
    δ/φ = 1/2 the 1948 charts lie up to 8.7 % below us (φ = 35°)."""
    t = _table("caquot_kerisel_1948_look.csv")
    dev = _kp(t) / t[:, 2] - 1
    assert np.max(np.abs(dev[t[:, 0] <= 0.34])) < 0.037
    assert np.max(np.abs(dev)) < 0.09


# ------------------------------------------------------------------ exact limits
@pytest.mark.parametrize("phi", [5.0, 20.0, 33.0, 45.0, 55.0])
def test_smooth_vertical_wall_level_ground_is_rankine(phi):
    sol = solve_spiral_scalar(_one(phi, 0.0))
    assert sol.thrust == pytest.approx(float(K.rankine_kp(phi)), rel=1e-13)
    assert sol.theta == 0.0  # the plane limit


@pytest.mark.parametrize(("phi", "beta"), [(30.0, -5.0), (35.0, -10.0), (25.0, -7.0)])
def test_falling_ground_with_delta_equal_minus_beta_is_rankine(phi, beta):
    """δ = −β: Rankine's traction on the vertical wall is inclined at exactly δ."""
    kp = solve_spiral_scalar(_one(phi, -beta, b=beta)).thrust
    assert kp == pytest.approx(float(K.rankine_kp(phi, beta)), rel=1e-13)


@pytest.mark.parametrize(("phi", "q", "c"), [(20.0, 0.0, 0.5), (30.0, 1.0, 1.0), (35.0, 3.0, 5.0)])
def test_smooth_wall_with_surcharge_and_cohesion_is_rankine(phi, q, c):
    """E = Kp(½γH² + qH) + 2c√Kp H (γ = 2, H = 1), each part exactly."""
    kp = float(K.rankine_kp(phi))
    sol = solve_spiral_scalar(_one(phi, 0.0, q=q, c=c))
    assert sol.thrust_gamma == pytest.approx(kp, rel=1e-13)
    assert sol.thrust_q == pytest.approx(kp * q + 2 * c * math.sqrt(kp), rel=1e-13)


def test_moment_equilibrium_application_height_and_profile():
    r = LogSpiral().solve(_scene(phi=32, d=20, q=15))
    eg = r.details["K"] * 0.5 * 19 * 36
    eq = r.thrust - eg
    assert r.application_height == pytest.approx((eg * 2 + eq * 3) / r.thrust, rel=1e-12)
    assert r.pressure.integral() == pytest.approx(r.thrust, rel=1e-12)


# ------------------------------------------------------------------ invariants
def _in_domain(phi, a, b):
    return (
        DOMAIN["batter"][0] <= a <= DOMAIN["batter"][1]
        and DOMAIN["slope_over_phi"][0] * phi <= b <= DOMAIN["slope_over_phi"][1] * phi
    )


scenes = st.tuples(
    st.floats(*DOMAIN["friction_angle"]),
    st.floats(0, 1),
    st.floats(*DOMAIN["batter"]),
    st.floats(*DOMAIN["slope_over_phi"]),
    st.sampled_from([0.0, 0.3, 3.0]),
).map(lambda t: (t[0], t[1] * t[0], t[2], t[3] * t[0], t[4]))


@settings(max_examples=60, deadline=None)
@given(scenes, st.sampled_from([0.0, 0.5]))
def test_vector_equals_scalar(sc, c):
    phi, d, a, b, q = sc
    if c > 0:
        b = 0.0
    s = solve_spiral_scalar(_one(phi, d, a, b, q, c))
    v = solve_spiral({k: np.atleast_1d(x) for k, x in _one(phi, d, a, b, q, c).items()})
    assert float(v.thrust[0]) == pytest.approx(s.thrust, rel=1e-12)
    # E is stationary in Θ: Θ itself is fixed only to ~√(rounding of E / E″)
    assert float(v.theta[0]) == pytest.approx(s.theta, abs=1e-5)


@settings(max_examples=80, deadline=None)
@given(scenes)
def test_passive_never_above_planar_coulomb(sc):
    """The curved surface never gives more than Coulomb's plane (c = 0; where a planar
    passive wedge exists), and exactly Coulomb (= Rankine) on a smooth vertical wall
    under level ground."""
    phi, d, a, b, q = sc
    assume(phi + d + b - a < 89.0)
    kc = float(K.coulomb_kp(phi, d, a, b))
    ec = kc * (1.0 + q * math.cos(a * math.pi / 180) * math.cos(b * math.pi / 180)
               / math.cos((a - b) * math.pi / 180))  # fmt: skip
    e = solve_spiral_scalar(_one(phi, d, a, b, q)).thrust
    assert e <= ec * (1 + 1e-12)


@settings(max_examples=40, deadline=None)
@given(scenes, st.floats(0.01, 0.3))
def test_rougher_wall_more_resistance(sc, dd):
    phi, d, a, b, q = sc
    d2 = min(phi, d + dd * phi)
    assume(d2 > d)
    e1 = solve_spiral_scalar(_one(phi, d, a, b, q)).thrust
    e2 = solve_spiral_scalar(_one(phi, d2, a, b, q)).thrust
    assert e2 >= e1 * (1 - 1e-12)


@settings(max_examples=30, deadline=None)
@given(scenes, st.floats(0.1, 10.0), st.floats(0.5, 20.0))
def test_homogeneous_in_unit_weight_and_loads(sc, lam, H):
    """E(λγ, λq, λc) = λE, and E/(γH²) depends on q/(γH) only."""
    phi, d, a, b, q = sc
    e = solve_spiral_scalar(_one(phi, d, a, b, q * 2.0 * H, H=H, g=2.0)).thrust
    e2 = solve_spiral_scalar(_one(phi, d, a, b, lam * q * 2.0 * H, H=H, g=lam * 2.0)).thrust
    e1 = solve_spiral_scalar(_one(phi, d, a, b, q * 2.0, H=1.0, g=2.0)).thrust
    assert e2 == pytest.approx(lam * e, rel=1e-11)
    assert e == pytest.approx(e1 * H * H, rel=1e-11)


@pytest.mark.parametrize(
    "args",
    [
        (30, 30),
        (40, 20, -5, 5, 0.5),
        (30, 15, 0, 0, 0, 1.0),
        (45, 45, -10, 10, 0.3),
        (35, 5, 0, 0, 0.5, 0.5),
    ],
)
def test_against_brute_force_quadrature(args):
    """An independent implementation of the same family (direct geometry, quadrature,
    (Θ, ψ) scan + Nelder–Mead) finds the same critical mechanism."""
    ref, _ = brute_force_log_spiral(1.0, 2.0, *args, n_theta=24, n_psi=48)
    got = solve_spiral_scalar(_one(*args))
    assert got.thrust == pytest.approx(ref, rel=1e-9)
    assert got.thrust <= ref * (1 + 1e-12)


# ------------------------------------------------------------------ plugin behaviour
def test_auto_prefers_log_spiral_for_rough_passive_walls():
    name, why = ep.choose_mechanism(_scene(d=20))
    assert name == "log-spiral" and "φ/3" in why
    assert ep.choose_mechanism(_scene(d=10))[0] == "coulomb"  # δ = φ/3: plane exact enough
    assert ep.choose_mechanism(_scene("active", d=20))[0] == "coulomb"
    assert ep.choose_mechanism(ep.default_scene())[0] == "narrow-wedge"


def test_compare_lists_it():
    names = {r.mechanism for r in ep.compare(ep.default_scene()).results}
    assert {"log-spiral", "coulomb", "rankine", "narrow-wedge"} <= names


# ------------------------------------------------------------------ narrow backfill
def _narrow(B, d=11.0, d1=None, phi=33.0, H=8.0, g=18.5, q=0.0):
    return ep.Scene.model_validate(
        {
            "mode": "passive",
            "wall": {"height": H, "friction_angle": d},
            "soil": {"unit_weight": g, "friction_angle": phi},
            "backfill": {"width": B, "surcharge": q,
                         "fixed_wall_friction_angle": d if d1 is None else d1},
        }
    )  # fmt: skip


@pytest.mark.parametrize("B", [2.0, 4.0, 6.0])
def test_narrow_backfill_paper_case_is_the_trapezoid(B):
    """Paper's base case (δ = φ/3, peak): the critical member of the family cut by the
    fixed wall is its plane limit, the paper's trapezoid (eqs. 4–8)."""
    s = _narrow(B)
    ls = LogSpiral().solve(s)
    assert ls.details["regime"] == "fixed-wall" and ls.details["spiral_angle"] == 0.0
    assert ls.thrust == pytest.approx(ep.solve(s, "narrow-wedge").thrust, rel=1e-11)


def test_dem_scene_is_the_trapezoid():
    """docs/dem-wall.md's scene (H = 5 m, B = 3 m, δ = δ1 = atan 0.15, realization A)."""
    d = math.degrees(math.atan(0.15))
    s = _narrow(3.0, d=d, phi=31.1, H=5.0, g=21.6)
    assert LogSpiral().solve(s).thrust == pytest.approx(
        ep.solve(s, "narrow-wedge").thrust, rel=1e-11
    )


def test_critical_width():
    """Beyond the reach of the free critical mechanism the fixed wall changes nothing;
    just below it the result is continuous (the Rankine zone is then confined)."""
    free = LogSpiral().solve(_narrow(4.0).with_values({"backfill.width": None}))
    bc = free.details["critical_width"]
    for f in (1.0, 1.5, 10.0):
        r = LogSpiral().solve(_narrow(bc * f))
        assert r.thrust == pytest.approx(free.thrust, rel=1e-14)
        assert r.details["regime"] == "rankine-zone"
    below = LogSpiral().solve(_narrow(bc * (1 - 1e-7)))
    assert below.thrust == pytest.approx(free.thrust, rel=1e-6)
    assert below.thrust >= free.thrust


@settings(max_examples=25, deadline=None)
@given(
    st.floats(10, 50), st.floats(0, 1), st.floats(0, 1), st.floats(1.0, 5.0),
    st.sampled_from([0.0, 0.5, 5.0]),
)  # fmt: skip
def test_beyond_the_critical_width_the_fixed_wall_changes_nothing(phi, rd, rd1, f, q):
    d, d1 = rd * phi, rd1 * phi
    assume(phi + d1 < 88)
    c = _one(phi, d, q=q)
    c["backfill.fixed_wall_friction_angle"] = d1
    free = solve_spiral_scalar(c)
    c["backfill.width"] = free.critical_width * f
    # equal to rounding (δ = δ1 = 0 is Rankine's state for both families: a tie)
    assert solve_spiral_scalar(c).thrust == pytest.approx(free.thrust, rel=1e-14)


@settings(max_examples=25, deadline=None)
@given(
    st.floats(20, 45), st.floats(0, 1), st.floats(0, 1), st.floats(0.05, 3.0),
    st.sampled_from([0.0, 10.0]),
)  # fmt: skip
def test_narrow_never_above_the_trapezoid(phi, rd, rd1, bh, q):
    """The family cut by the fixed wall contains the paper's trapezoids (its plane
    limit), the free family lies below Coulomb's triangle: the log-spiral never exceeds
    the narrow wedge at the peak; the vectorised solve agrees with the scalar one."""
    d, d1 = rd * phi, rd1 * phi
    assume(phi + d < 88 and phi + d1 < 88)
    s = _narrow(bh * 8.0, d=d, d1=d1, phi=phi, q=q)
    e = LogSpiral().solve(s).thrust
    assert e <= ep.solve(s, "narrow-wedge").thrust * (1 + 1e-12)
    v = LogSpiral().solve_many(scene_columns(s), mode="passive")
    assert float(v["thrust"]) == pytest.approx(e, rel=1e-12)


@pytest.mark.parametrize(("B", "d", "q"), [(10.0, 22.0, 0.0), (12.0, 11.0, 10.0)])
def test_narrow_against_brute_force_quadrature(B, d, q):
    ref, _ = brute_force_log_spiral_cut(8.0, 18.5, 33.0, d, d, B, q)
    got = LogSpiral().solve(_narrow(B, d=d, q=q))
    assert got.details["regime"] == "fixed-wall"
    assert got.thrust == pytest.approx(ref, rel=1e-9)


def test_auto_with_a_fixed_wall():
    """Narrow backfill: narrow-wedge for δ <= φ/3 (its trapezoid is then the critical
    member of the curved family, and it treats softening), log-spiral for a rough wall
    at the peak, narrow-wedge again past the peak (softening)."""
    assert ep.choose_mechanism(_narrow(10.0))[0] == "narrow-wedge"
    assert ep.choose_mechanism(_narrow(10.0, d=22.0))[0] == "log-spiral"
    soft = ep.default_scene().with_values({"wall.friction_angle": 22.0, "wall.displacement": 0.5})
    assert ep.choose_mechanism(soft)[0] == "narrow-wedge"


def test_refusals():
    m = LogSpiral()
    assert m.applies(_scene("active"))  # active: tests/test_log_spiral_active.py
    assert not m.applies(_scene("at-rest"))
    assert not m.applies(_scene(c=5, b=5))
    assert not m.applies(_scene(phi=30, b=-12))  # β < −0.3 φ
    assert not m.applies(_scene(phi=30, a=10))  # batter outside the domain
    assert not m.applies(_scene(phi=60))
    with pytest.raises(MechanismNotApplicableError, match="at-rest"):
        m.solve(_scene("at-rest"))
    cols = scene_columns(_scene())
    cols["backfill.slope"] = np.array([0.0, -20.0])  # type: ignore[assignment]
    with pytest.raises(InvalidInputError, match=r"row\[1\]"):
        m.solve_many(cols, mode="passive")
    with pytest.raises(MechanismNotApplicableError):
        m.solve_many(scene_columns(_scene()), mode="at-rest")


def test_sweep_is_vectorised_and_matches_solve():
    s = _scene(d=20)
    res = ep.sweep(s, "log-spiral", {"wall.friction_angle": [0.0, 10.0, 20.0, 30.0]})
    for d, e in zip(res["wall.friction_angle"], res["thrust"], strict=True):
        one = LogSpiral().solve(s.with_values({"wall.friction_angle": d})).thrust
        assert e == pytest.approx(one, rel=1e-12)


def test_smooth_wall_level_ground_is_rankine_at_every_friction_angle():
    """δ = 0, α = β = 0, q = c = 0: the plane limit Θ = 0 (a plane from the heel into the
    Rankine zone) is Rankine's Kp, and no member of the family lies lower; the solver's
    bracket found a secondary minimum at Θ = 17.2° for φ = 20.390625° (Kp 2.0891 against
    Rankine's 2.0695, +0.95 %, unconservative) before it compared with the plane limit.
    Scalar and vectorised paths, φ = 20.390625° and 201 angles from 5° to 55°."""
    base = ep.default_scene().with_values(
        {"soil.softening": None, "backfill.width": None, "wall.friction_angle": 0.0,
         "backfill.fixed_wall_friction_angle": None}
    )  # fmt: skip
    phis = np.concatenate([[20.390625], np.linspace(5.0, 55.0, 201)])
    cols = ep.sweep(base, vary={"soil.friction_angle": phis}, mechanism="log-spiral")
    kp = K.rankine_kp(phis)
    H, g = base.wall.height, base.soil.unit_weight
    np.testing.assert_allclose(cols["thrust"], 0.5 * kp * g * H * H, rtol=1e-12)
    for phi in phis[:12]:
        s = base.with_values({"soil.friction_angle": float(phi)})
        assert ep.solve(s, "log-spiral").coefficient == pytest.approx(
            float(K.rankine_kp(phi)), rel=1e-12
        )
