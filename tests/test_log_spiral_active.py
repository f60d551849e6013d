"""The active log-spiral mechanism: Terzaghi's construction (docs/theory/log-spiral.md,
"Active pressure").

Exact limits: Rankine's Ka wherever Rankine's stress field solves the problem (smooth
vertical wall under level ground, with surcharge and cohesion, with Rankine's tension
crack; δ = β on a slope). Published procedure: EN 1997-1 Annex C.2, implemented here independently
(:func:`en1997_c2_kagamma`). Invariants: never below planar Coulomb on the domain (Coulomb's
active wedge is a kinematically admissible mechanism: a true active thrust is never
below it), close to it on level ground, monotone in φ and δ, homogeneous in (γ, q, c);
the vectorised and the scalar solves agree; an independent quadrature of the same
family (earthpressure.testing.reference) agrees; the slip surface meets the Rankine
zone's slip line without a kink.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_log_spiral import _cols, _one  # the same scene columns as the passive tests
from typer.testing import CliRunner

import earthpressure as ep
from earthpressure import coefficients as K
from earthpressure.cli import app
from earthpressure.core.models import scene_columns
from earthpressure.errors import InvalidInputError, MechanismNotApplicableError
from earthpressure.plugins.log_spiral import (
    ACTIVE_DOMAIN,
    LogSpiral,
    solve_spiral_active,
    solve_spiral_active_scalar,
)
from earthpressure.testing.reference import brute_force_log_spiral_active

_RAD = math.pi / 180.0


def _scene(phi=30.0, d=0.0, a=0.0, b=0.0, q=0.0, c=0.0, H=6.0, mode="active", **bf):
    return ep.Scene.model_validate(
        {
            "mode": mode,
            "wall": {"height": H, "friction_angle": d, "batter": a},
            "soil": {"unit_weight": 19.0, "friction_angle": phi, "cohesion": c},
            "backfill": {"slope": b, "surcharge": q, **bf},
        }
    )


def en1997_c2_kagamma(phi: float, delta: float, beta: float = 0.0, theta: float = 0.0) -> float:
    """EN 1997-1:2004 Annex C.2, the numerical procedure for the active coefficient Kγ of
    the stress *normal* to the wall (degrees; θ the wall's inclination from the vertical,
    β the slope): cos(2m_t − φ + β) = sin β / sin φ, cos(2m_w − φ − δ) = sin δ / sin φ,
    ν = m_t + β − m_w − θ, K_n = (1 − sin φ sin(2m_w − φ)) / (1 + sin φ sin(2m_t − φ))
    · exp(−2ν tan φ), Kγ = K_n cos β cos(β − θ). Read in the Eurocode procedure as
    implemented by pcachim/eurocodepy (src/eurocodepy/ec7/earth_pressures.py, commit
    3c5edfc0bed2e47925ef3155eacd30fa5dddb5dd, ``_ec7_coefficient``) and described at
    eurocode.us ("EN 1997-1 Annex C provides a numerical procedure ..."); written here
    from those equations (the passive form with φ, δ of opposite sign)."""
    p, d, b, t = phi * _RAD, delta * _RAD, beta * _RAD, theta * _RAD
    mt2 = math.acos(math.sin(b) / math.sin(p)) + p - b
    mw2 = math.acos(math.sin(d) / math.sin(p)) + p + d
    nu = 0.5 * mt2 + b - 0.5 * mw2 - t
    kn = (1 - math.sin(p) * math.sin(mw2 - p)) / (1 + math.sin(p) * math.sin(mt2 - p))
    return kn * math.exp(-2.0 * nu * math.tan(p)) * math.cos(b) * math.cos(b - t)


# ------------------------------------------------------------------ exact limits
def test_smooth_vertical_wall_level_ground_is_rankine_at_every_friction_angle():
    """δ = α = β = 0: the plane limit (Rankine's plane from the heel) is the maximum and
    equals Rankine's Ka = tan²(45° − φ/2), scalar and vectorised, 201 angles."""
    phis = np.linspace(5.0, 55.0, 201)
    v = solve_spiral_active(_cols(phis, 0.0))
    np.testing.assert_allclose(v.thrust, K.rankine_ka(phis), rtol=1e-13)
    assert np.all(v.theta == 0.0)
    for phi in (5.0, 20.0, 33.0, 55.0):
        s = solve_spiral_active_scalar(_one(phi, 0.0))
        assert s.thrust == pytest.approx(float(K.rankine_ka(phi)), rel=1e-13)
        assert s.slip_angle == pytest.approx(45.0 + phi / 2, rel=1e-13)  # Rankine's plane


@pytest.mark.parametrize(("phi", "beta"), [(30.0, 15.0), (35.0, 10.0), (25.0, 20.0), (40.0, 5.0)])
def test_rising_ground_with_delta_equal_beta_is_rankine(phi, beta):
    """δ = β on a vertical wall: Rankine's traction on it is inclined at exactly δ (and
    Coulomb's Ka gives the same)."""
    s = _scene(phi=phi, d=beta, b=beta, q=12.0)
    got = LogSpiral().solve(s)
    ran = ep.solve(s, "rankine")
    assert got.thrust == pytest.approx(ran.thrust, rel=1e-12)
    assert got.horizontal_thrust == pytest.approx(ran.horizontal_thrust, rel=1e-12)
    k = solve_spiral_active_scalar(_one(phi, beta, b=beta)).thrust
    assert k == pytest.approx(float(K.coulomb_ka(phi, beta, 0.0, beta)), rel=1e-12)


@pytest.mark.parametrize(
    ("phi", "q", "c"), [(20.0, 5.0, 0.5), (30.0, 10.0, 2.0), (35.0, 3.0, 0.75)]
)
def test_smooth_wall_with_surcharge_and_cohesion_is_rankine(phi, q, c):
    """E = Ka(½γH² + qH) − 2c√Ka H (γ = 2, H = 1), each part exactly, while Rankine's
    zone is in compression (c <= q√Ka/2: no tension crack)."""
    ka = float(K.rankine_ka(phi))
    sol = solve_spiral_active_scalar(_one(phi, 0.0, q=q, c=c))
    assert sol.thrust_gamma == pytest.approx(ka, rel=1e-13)
    assert sol.thrust_q == pytest.approx(ka * q - 2 * c * math.sqrt(ka), rel=1e-12)
    r = LogSpiral().solve(_scene(phi=phi, q=q * 9.5, c=c * 9.5))  # γ = 19 here
    assert r.thrust == pytest.approx(ep.solve(_scene(phi=phi, q=q * 9.5, c=c * 9.5),
                                              "rankine").thrust, rel=1e-12)  # fmt: skip


def test_moment_equilibrium_application_height_and_profile():
    """The weight part acts at H/3 and the surcharge part at H/2 (the moment equation's
    arms): the resultant's height and the pressure profile follow from them."""
    r = LogSpiral().solve(_scene(phi=32, d=20, q=15))
    eg = r.details["K"] * 0.5 * 19 * 36
    eq = r.thrust - eg
    assert r.application_height == pytest.approx((eg * 2 + eq * 3) / r.thrust, rel=1e-12)
    assert r.pressure.integral() == pytest.approx(r.thrust, rel=1e-12)
    assert r.horizontal_thrust == pytest.approx(r.thrust * math.cos(20 * _RAD), rel=1e-14)
    assert r.vertical_thrust > 0  # friction upwards on the soil: the thrust points down


@pytest.mark.parametrize("phi", [20.0, 30.0, 40.0])
@pytest.mark.parametrize("r", [1 / 3, 2 / 3, 1.0])
def test_the_spiral_meets_the_rankine_slip_line_without_a_kink(phi, r):
    """Terzaghi's condition (centre on L_A): the tangent at the heel turned by Θ is the
    rising slip line of the active zone, 45° + φ/2 on level ground."""
    s = solve_spiral_active_scalar(_one(phi, r * phi))
    assert s.theta > 0
    assert s.slip_angle + s.theta / _RAD == pytest.approx(45.0 + phi / 2, rel=1e-12)


# ------------------------------------------------------------------ EN 1997-1 C.2
def test_en1997_annex_c2_and_coulomb_bracket_it():
    """Vertical wall, level ground, φ = 20–45°, δ/φ = 0, 1/3, 1/2, 2/3, 1: the normal
    component K cos δ lies between Coulomb's and EN 1997-1 C.2's, within 3.4 % of C.2
    (equal at δ = 0; the largest gap at δ = φ, φ = 45°: −3.36 %)."""
    worst = 0.0
    for phi in (20.0, 25.0, 30.0, 35.0, 40.0, 45.0):
        for r in (0.0, 1 / 3, 0.5, 2 / 3, 1.0):
            d = r * phi
            kn = solve_spiral_active_scalar(_one(phi, d)).thrust * math.cos(d * _RAD)
            c2 = en1997_c2_kagamma(phi, d)
            kc = float(K.coulomb_ka(phi, d)) * math.cos(d * _RAD)
            assert kc * (1 - 1e-12) <= kn <= c2 * (1 + 1e-12), (phi, r)
            worst = max(worst, abs(kn / c2 - 1))
    assert 0.03 < worst < 0.034


@pytest.mark.parametrize(
    ("phi", "d", "b"), [(30, 20, 10), (30, 30, 20), (35, 35, -10), (40, 20, 0)]
)
def test_en1997_annex_c2_on_slopes(phi, d, b):
    """On slopes too the normal component lies between Coulomb's and C.2's (within 4.5 %)."""
    kn = solve_spiral_active_scalar(_one(phi, d, b=b)).thrust * math.cos(d * _RAD)
    c2 = en1997_c2_kagamma(phi, d, b)
    kc = float(K.coulomb_ka(phi, d, 0.0, b)) * math.cos(d * _RAD)
    assert kc <= kn <= c2
    assert kn / c2 > 0.955


# ------------------------------------------------------------------ invariants
scenes = st.tuples(
    st.floats(*ACTIVE_DOMAIN["friction_angle"]),
    st.floats(0, 1),
    st.floats(*ACTIVE_DOMAIN["batter"]),
    st.floats(*ACTIVE_DOMAIN["slope_over_phi"]),
    st.sampled_from([0.0, 0.3, 3.0]),
).map(lambda t: (t[0], max(t[3] * t[0], 0.0) + t[1] * (t[0] - max(t[3] * t[0], 0.0)), t[2],
                 t[3] * t[0], t[4]))  # fmt: skip


@settings(max_examples=60, deadline=None)
@given(scenes, st.sampled_from([0.0, 0.1]))
def test_vector_equals_scalar(sc, c):
    phi, d, a, b, q = sc
    if c > 0:
        b, q = 0.0, 3.0
    s = solve_spiral_active_scalar(_one(phi, d, a, b, q, c))
    v = solve_spiral_active({k: np.atleast_1d(x) for k, x in _one(phi, d, a, b, q, c).items()})
    assert float(v.thrust[0]) == pytest.approx(s.thrust, rel=1e-12)
    # Θ* of a flat maximum is ill-conditioned, but both solves take the bracket's end
    # nearer the root of dE/dΘ: the same Θ* (up to 1e-7 rad apart when they took the end
    # with the larger E, which on a flat maximum is rounding); next to the plane limit
    # (δ = 0, α ~ −1e-7°; δ = β ~ 1e-6°) dE/dΘ at Θ = 0 is rounding and one solve may stay
    # at Θ = 0 while the other moves to Θ* (up to 2.4e-8 rad seen): 1e-6 rad absolute
    assert float(v.theta[0]) == pytest.approx(s.theta, rel=1e-9, abs=1e-6)


def test_vector_equals_scalar_on_a_block_of_random_scenes():
    """2,000 random scenes of the domain (q, c) in one call (blocks, gathering, frozen
    rows) against one scalar solve each."""
    rng = np.random.default_rng(15)
    n = 2000
    phi = rng.uniform(5, 55, n)
    b = rng.uniform(-0.8, 0.9, n) * phi
    b[: n // 4] = 0.0
    d = np.maximum(b, 0) + rng.uniform(0, 1, n) * (phi - np.maximum(b, 0))
    a = rng.uniform(-10, 0, n)
    q = rng.choice([0.0, 1.0, 5.0], n)
    c = np.where(b == 0, 0.25 * q * np.sqrt(K.rankine_ka(phi)) * rng.uniform(0, 1, n), 0.0)
    d[:200] = rng.uniform(0, 0.05, 200) * phi[:200]  # nearly smooth walls: flat maxima
    v = solve_spiral_active(_cols(phi, d, a, b, q, c))
    one = [solve_spiral_active_scalar(_one(*x)) for x in zip(phi, d, a, b, q, c, strict=True)]
    np.testing.assert_allclose(v.thrust, [s.thrust for s in one], rtol=1e-12)
    # the same critical mechanism, not only the same thrust (the slip angles were 2.4e-6
    # apart, relative, on such flat maxima)
    np.testing.assert_allclose(v.theta, [s.theta for s in one], rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(v.slip_angle, [s.slip_angle for s in one], rtol=1e-9)


@settings(max_examples=100, deadline=None)
@given(scenes)
def test_active_never_below_planar_coulomb(sc):
    """Coulomb's plane is a kinematically admissible mechanism: the true active thrust
    is never below it, and neither is the log-spiral on its domain (with surcharge)."""
    phi, d, a, b, q = sc
    kc = float(K.coulomb_ka(phi, d, a, b))
    ec = kc * (1.0 + q * float(K.surcharge_factor(a, b)))  # γ = 2, H = 1
    e = solve_spiral_active_scalar(_one(phi, d, a, b, q)).thrust
    assert e >= ec * (1 - 1e-12)


@settings(max_examples=60, deadline=None)
@given(st.floats(5, 55), st.floats(0, 1))
def test_close_to_coulomb_on_level_ground(phi, r):
    """Vertical wall, level ground: never below Coulomb and within 3.5 % above it (on a
    51 × 41 grid of φ = 5…55°, δ/φ = 0…1 the most is 3.27 %, at δ = φ = 55°)."""
    d = r * phi
    e = solve_spiral_active_scalar(_one(phi, d)).thrust
    assert 1 - 1e-12 <= e / float(K.coulomb_ka(phi, d)) <= 1.035


@settings(max_examples=60, deadline=None)
@given(scenes, st.floats(0.5, 5.0))
def test_looser_soil_more_thrust(sc, dphi):
    """A smaller φ (same δ, α, β) never lowers the active thrust."""
    phi, d, a, b, q = sc
    lo = phi - dphi
    if not (lo >= ACTIVE_DOMAIN["friction_angle"][0] and d <= lo
            and ACTIVE_DOMAIN["slope_over_phi"][0] * lo <= b <= 0.9 * lo):  # fmt: skip
        return
    e_hi = solve_spiral_active_scalar(_one(phi, d, a, b, q)).thrust
    e_lo = solve_spiral_active_scalar(_one(lo, d, a, b, q)).thrust
    assert e_lo >= e_hi * (1 - 1e-12)


@settings(max_examples=60, deadline=None)
@given(scenes, st.floats(0.2, 5.0))
def test_rougher_wall_less_normal_thrust(sc, dd):
    """A rougher wall carries more of the thrust by friction: the normal component
    E cos δ never rises with δ (the resultant E need not fall: see docs)."""
    phi, d, a, b, q = sc
    d2 = min(d + dd, phi)
    e1 = solve_spiral_active_scalar(_one(phi, d, a, b, q)).thrust * math.cos(d * _RAD)
    e2 = solve_spiral_active_scalar(_one(phi, d2, a, b, q)).thrust * math.cos(d2 * _RAD)
    assert e2 <= e1 * (1 + 1e-12)


@settings(max_examples=40, deadline=None)
@given(scenes, st.floats(0.1, 10.0), st.floats(0.5, 20.0))
def test_homogeneous_in_unit_weight_and_loads(sc, lam, H):
    phi, d, a, b, q = sc
    e1 = solve_spiral_active_scalar(_one(phi, d, a, b, q * H, H=H)).thrust
    e2 = solve_spiral_active_scalar(_one(phi, d, a, b, lam * q * H, H=H, g=2 * lam)).thrust
    assert e2 == pytest.approx(lam * e1, rel=1e-11)
    e3 = solve_spiral_active_scalar(_one(phi, d, a, b, q, H=1.0)).thrust
    assert e1 == pytest.approx(H * H * e3, rel=1e-11)  # E/(γH²) depends on q/(γH) only


@pytest.mark.parametrize(
    "args",
    [
        (30.0, 20.0, 0.0, 0.0, 0.0, 0.0),
        (42.2, 35.7, -4.8, -2.5, 0.5, 0.0),
        (25.3, 13.3, -9.5, -5.7, 0.0, 0.0),
        (45.8, 41.1, -9.8, 23.1, 0.5, 0.0),
        (12.6, 9.3, -1.3, -1.5, 0.5, 0.0),
        (32.2, 12.6, 0.0, 0.0, 3.0, 0.14),
        (18.9, 13.5, -5.0, 0.0, 3.0, 0.19),
    ],
)
def test_against_brute_force_quadrature(args):
    """Each member by direct geometry and quadrature, maximised on a Θ scan refined by a
    bounded search (earthpressure.testing.reference): the same maximum."""
    phi, d, a, b, q, c = args
    s = solve_spiral_active_scalar(_one(phi, d, a, b, q, c))
    e, t = brute_force_log_spiral_active(1.0, 2.0, phi, d, a, b, q, c)
    assert s.thrust == pytest.approx(e, rel=1e-9)
    assert s.theta == pytest.approx(t, abs=1e-4)


# ------------------------------------------------------------------ library, CLI
def test_solve_and_solve_many_agree_and_auto_keeps_coulomb():
    s = _scene(phi=30, d=20, q=10)
    r = LogSpiral().solve(s)
    cols = LogSpiral().solve_many(scene_columns(s), mode="active")
    assert float(cols["thrust"]) == pytest.approx(r.thrust, rel=1e-12)
    assert float(cols["horizontal_thrust"]) == pytest.approx(r.horizontal_thrust, rel=1e-12)
    assert float(cols["application_height"]) == pytest.approx(r.application_height, rel=1e-12)
    assert float(cols["slip_angle"]) == pytest.approx(r.slip_angle, rel=1e-12)
    assert ep.choose_mechanism(s)[0] == "coulomb"  # cheaper and exact: rule unchanged
    res = ep.sweep(s, "log-spiral", {"wall.friction_angle": [0.0, 10.0, 20.0, 30.0]})
    for d, e in zip(res["wall.friction_angle"], res["thrust"], strict=True):
        one = LogSpiral().solve(s.with_values({"wall.friction_angle": d})).thrust
        assert e == pytest.approx(one, rel=1e-12)


def test_compare_and_solve_show_it_in_active_mode(tmp_path):
    names = {r.mechanism for r in ep.compare(_scene(d=20)).results}
    assert {"log-spiral", "coulomb", "rankine"} <= names
    f = tmp_path / "scene.json"
    f.write_text(_scene(d=20).model_dump_json(), encoding="utf-8")
    runner = CliRunner()
    out = runner.invoke(app, ["compare", str(f)])
    assert out.exit_code == 0 and "log-spiral" in out.output
    out = runner.invoke(app, ["solve", str(f), "--mechanism", "log-spiral"])
    assert out.exit_code == 0 and "log-spiral" in out.output


def test_refusals_name_the_field_the_value_and_the_range():
    m = LogSpiral()
    for s, pat in (
        (_scene(d=5, b=10), "δ >= backfill.slope"),
        (_scene(a=5), "wall.batter"),
        (_scene(a=-15), "wall.batter"),
        (_scene(phi=30, b=-25), "backfill.slope"),
        (_scene(phi=30, b=5, d=10, c=1, q=10), "level ground"),
        (_scene(phi=60), "soil.friction_angle"),
        (_scene(mode="at-rest"), "at-rest"),
    ):
        a = m.applies(s)
        assert not a and pat in a.reason, (s, a.reason)
        with pytest.raises(MechanismNotApplicableError, match=pat.split()[0]):
            m.solve(s)
    cols = scene_columns(_scene(d=20))
    cols["backfill.slope"] = np.array([0.0, 25.0])  # type: ignore[assignment]
    with pytest.raises(InvalidInputError, match=r"row\[1\]"):
        m.solve_many(cols, mode="active")
    cols = scene_columns(_scene(q=10, d=10))
    cols["soil.cohesion"] = np.array([0.0, 1.0, 4.0])  # type: ignore[assignment]
    cols["backfill.slope"] = np.array([0.0, 0.0, 5.0])  # type: ignore[assignment]
    with pytest.raises(InvalidInputError, match=r"row\[2\].*level ground"):
        m.solve_many(cols, mode="active")


def test_a_fixed_wall_inside_the_mechanism_is_marked_approximate():
    wide = LogSpiral().solve(_scene(d=20))
    s = _scene(d=20, width=0.5 * wide.details["critical_width"])
    a = LogSpiral().applies(s)
    assert a and not a.exact and "narrow-wedge" in a.reason
    assert LogSpiral().applies(_scene(d=20, width=2 * wide.details["critical_width"])).exact


def test_softening_past_the_peak_is_marked_approximate():
    base = ep.default_scene().with_values({"mode": "active", "backfill.width": 50.0})
    assert LogSpiral().applies(base).exact
    soft = base.with_values({"wall.displacement": 10 * base.peak_displacement})
    a = LogSpiral().applies(soft)
    assert a and not a.exact and "S > Sp" in a.reason


@pytest.mark.parametrize(
    ("phi", "q", "c", "H"),
    [
        (30.0, 10.0, 5.0, 6.0),
        (30.0, 10.0, 20.0, 6.0),
        (20.0, 0.0, 8.0, 4.0),
        (40.0, 5.0, 60.0, 6.0),
    ],
)
def test_smooth_wall_tension_crack_is_rankine(phi, q, c, H):
    """δ = α = β = 0 with c > q√Ka/2: the crack depth (2c/√Ka − q)/γ, no pressure above
    it, E = ½Ka γ (H − zc)² below it (0 when the crack reaches the heel), as `rankine`."""
    s = _scene(phi=phi, q=q, c=c, H=H)
    r, ran = LogSpiral().solve(s), ep.solve(s, "rankine")
    assert r.thrust == pytest.approx(ran.thrust, rel=1e-12, abs=1e-12)
    assert r.details["tension_crack_depth"] == pytest.approx(
        ran.details["tension_crack_depth"], rel=1e-12
    )
    if r.thrust > 0:
        assert r.application_height == pytest.approx(ran.application_height, rel=1e-12)
        assert r.pressure.integral() == pytest.approx(r.thrust, rel=1e-9)
    assert r.non_finite() is None


@pytest.mark.parametrize("d", [10.0, 20.0, 30.0])
def test_rough_wall_tension_crack(d):
    """δ > 0: the crack reaches where the critical mechanism below it has no tension at
    its top (E_q = 0): at least Rankine's depth; the wall carries less than without the
    cohesion, and less with more cohesion; the vectorised solve agrees."""
    base = _scene(phi=30.0, d=d, q=10.0, H=6.0)
    e0 = LogSpiral().solve(base).thrust
    prev = e0
    for c in (2.0, 5.0, 10.0, 20.0):
        s = base.with_values({"soil.cohesion": c})
        r = LogSpiral().solve(s)
        zr = ep.solve(s, "rankine").details["tension_crack_depth"]
        zc = r.details["tension_crack_depth"]
        assert zc >= zr - 1e-12
        assert r.thrust < prev
        prev = r.thrust
        sol = solve_spiral_active_scalar(scene_columns(s))
        if zc > 0:
            assert 0.0 <= sol.thrust_q <= 1e-9 * sol.thrust  # no tension at the crack's bottom
        v = LogSpiral().solve_many(scene_columns(s), mode="active")
        assert float(v["tension_crack_depth"]) == pytest.approx(zc, rel=1e-9)
        assert float(v["thrust"]) == pytest.approx(r.thrust, rel=1e-11)
        assert float(v["application_height"]) == pytest.approx(r.application_height, rel=1e-9)


def test_tension_crack_vector_equals_scalar():
    rng = np.random.default_rng(16)
    n = 120
    phi = rng.uniform(5, 55, n)
    d = rng.uniform(0, 1, n) * phi
    a = rng.uniform(-10, 0, n)
    q = rng.choice([0.0, 5.0, 20.0], n)
    c = rng.uniform(0, 20, n)
    H = rng.uniform(1, 10, n)
    cols = _cols(phi, d, a, 0.0, q, c, H=H, g=18.0)
    v = solve_spiral_active(cols)
    for i in range(n):
        s = solve_spiral_active_scalar({k: float(x[i]) for k, x in cols.items()})
        assert float(v.thrust[i]) == pytest.approx(s.thrust, rel=1e-11, abs=1e-12)
        assert float(v.crack[i]) == pytest.approx(s.crack, rel=1e-9, abs=1e-12)
    assert np.any(v.crack > 0) and np.any(v.crack == H) and np.any(v.crack == 0)


def test_auto_takes_it_for_rough_walls_in_c_phi_soil_only():
    """The cheapest exact mechanism: Coulomb without cohesion, Rankine at δ = 0, and for
    c–φ soil against a rough wall the log-spiral, the only one exact there (Rankine
    ignores δ)."""
    rough = _scene(d=20.0, q=10.0, c=5.0)
    name, why = ep.choose_mechanism(rough)
    assert name == "log-spiral" and "exact" in why
    assert ep.solve(rough).thrust == pytest.approx(89.5106, rel=1e-5)
    assert ep.solve(rough, "rankine").thrust == pytest.approx(99.8291, rel=1e-5)
    assert ep.choose_mechanism(_scene(d=20.0, q=10.0))[0] == "coulomb"
    assert ep.choose_mechanism(_scene(d=0.0, q=10.0, c=5.0))[0] == "rankine"
