"""Narrow-backfill passive wedge (paper section 4): exactness, limits, hard cases.

Every test states the physics it checks. The reference is a brute-force θ scan of the
sliding body's equilibrium (``earthpressure.testing.reference``), independent of the
closed-form cubic used by the mechanism.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

import earthpressure as ep
from earthpressure.errors import InvalidInputError, MechanismNotApplicableError
from earthpressure.friction import friction_angle_at_displacement
from earthpressure.plugins.narrow_wedge import NarrowWedge
from earthpressure.plugins.wedge_kernel import coulomb_kp_level
from earthpressure.testing.reference import brute_force_wedge
from earthpressure.testing.strategies import narrow_passive_scenes

R = math.pi / 180


def scene(**kw):
    """The paper's base case with dotted overrides."""
    s = ep.default_scene()
    return s.with_values(kw) if kw else s


def solve(s):
    return NarrowWedge().solve(s)


def ref(s):
    B = s.backfill.width if s.backfill.width is not None else math.inf
    return brute_force_wedge(
        s.wall.height,
        s.soil.unit_weight,
        s.soil.friction_angle,
        s.wall.friction_angle,
        s.fixed_wall_friction_angle,
        B,
        s.backfill.surcharge,
    )


# --------------------------------------------------------------------------- exactness
def test_paper_base_case_matches_brute_force():
    """B = 4 m, H = 8 m, φ = 33°, δ = δ1 = 11°: global minimum of E(θ) to 1e-12."""
    r = solve(scene())
    e, th = ref(scene())
    assert r.thrust == pytest.approx(e, rel=1e-12)
    assert r.slip_angle == pytest.approx(th, abs=1e-5)
    assert r.details["regime"] == "trapezoid"
    # eq. 6 and eq. 7 at the critical plane
    t = math.tan(r.slip_angle * R)
    H, B, g = 8.0, 4.0, 18.5
    assert r.details["weight"] == pytest.approx(g * B * H - 0.5 * g * B * B * t, rel=1e-12)
    h = H - B * t
    assert r.details["intersection_depth"] == pytest.approx(h, rel=1e-12)
    kp1 = float(coulomb_kp_level(np.float64(33 * R), np.float64(11 * R)))
    assert r.details["fixed_wall_reaction"] == pytest.approx(0.5 * kp1 * g * h * h, rel=1e-12)


def test_equilibrium_eqs_4_and_5_close():
    """The solution satisfies both force balances of the wedge with one R > 0."""
    r = solve(scene())
    th, p, d = r.slip_angle * R, 33 * R, 11 * R
    W, E1, E = r.details["weight"], r.details["fixed_wall_reaction"], r.thrust
    Rx = (E * math.cos(d) - E1 * math.cos(d)) / math.sin(th + p)  # eq. 4
    Rz = (W + E * math.sin(d) + E1 * math.sin(d)) / math.cos(th + p)  # eq. 5
    assert Rx > 0
    assert Rx == pytest.approx(Rz, rel=1e-12)


@settings(max_examples=150, deadline=None)
@given(narrow_passive_scenes(softening=False))
def test_global_minimum_over_whole_domain(s):
    """Over the valid domain the closed-form minimum equals the brute-force one to 1e-9."""
    r = solve(s)
    e, _ = ref(s)
    assert math.isfinite(r.thrust) and r.thrust > 0
    assert r.thrust <= e * (1 + 1e-12)  # never above a thrust the scan attains
    assert r.thrust == pytest.approx(e, rel=1e-9)


@pytest.mark.parametrize(
    "B",
    [
        8 / math.tan(math.radians(21.635160318932012)) * f
        for f in (0.5, 0.9, 0.999, 1.0, 1.001, 2.0)
    ],
)
def test_minimum_at_or_near_the_kink(B):
    """Widths around the critical width put the minimum at or next to θ = atan(H/B)."""
    s = scene(**{"backfill.width": B})
    assert solve(s).thrust == pytest.approx(ref(s)[0], rel=1e-10)


# --------------------------------------------------------------------------- limits
def test_wide_backfill_is_coulomb_exactly():
    """B = 1e6 H and B absent both give Coulomb's passive thrust (to 1e-9; in fact exactly)."""
    cou = ep.solve(scene(), "coulomb").thrust
    wide = solve(scene(**{"backfill.width": 8e6}))
    assert wide.thrust == pytest.approx(cou, rel=1e-9)
    assert wide.details["regime"] == "triangle"
    none = solve(scene(**{"backfill.width": None}))
    assert none.thrust == pytest.approx(cou, rel=1e-14)


def test_vanishing_width_limit():
    """B = 1e-6 H: the wedge is the whole column and θ → 0, so
    E → ½ Kp(φ, δ1) γ H² cos(φ − δ1)/cos(φ + δ) (the fixed wall carries everything)."""
    s = scene(**{"backfill.width": 8e-6})
    r = solve(s)
    kp1 = float(coulomb_kp_level(np.float64(33 * R), np.float64(11 * R)))
    lim = 0.5 * kp1 * 18.5 * 64 * math.cos(22 * R) / math.cos(44 * R)
    assert r.thrust == pytest.approx(lim, rel=1e-5)
    assert r.slip_angle == pytest.approx(0.0, abs=1e-9)
    assert math.isfinite(r.thrust)


def test_critical_width_and_continuity():
    """At B = Bc = H/tanθc the trapezoid degenerates to Coulomb's triangle: E(B) is
    continuous there, and equal to Coulomb for every B >= Bc."""
    bc = solve(scene()).details["critical_width"]
    cou = ep.solve(scene(), "coulomb").thrust
    below = solve(scene(**{"backfill.width": bc * (1 - 1e-9)})).thrust
    above = solve(scene(**{"backfill.width": bc * (1 + 1e-9)})).thrust
    assert below == pytest.approx(cou, rel=1e-8)
    assert above == pytest.approx(cou, rel=1e-14)
    for f in (1.0001, 1.5, 3.0, 10.0):
        assert solve(scene(**{"backfill.width": bc * f})).thrust == pytest.approx(cou, rel=1e-13)


def test_near_vertical_slip_plane_and_large_friction():
    """δ + φ → 90° squeezes θ into (0, 90° − φ − δ): results stay finite and exact."""
    for phi, d in ((45.0, 44.99), (60.0, 29.9), (1.0, 0.0), (60.0, 0.0)):
        s = scene(
            **{
                "soil.friction_angle": phi,
                "wall.friction_angle": d,
                "soil.softening": None,
                "backfill.fixed_wall_friction_angle": d,
            }
        )
        r = solve(s)
        assert math.isfinite(r.thrust)
        assert r.thrust == pytest.approx(ref(s)[0], rel=1e-9)


def test_scale_invariance():
    """E/(γH²) depends only on B/H, S/H, Sp/H and the angles."""
    a = solve(scene(**{"wall.displacement": 0.4}))
    k = 3.7
    b = solve(
        scene(
            **{
                "wall.height": 8 * k,
                "backfill.width": 4 * k,
                "wall.displacement": 0.4 * k,
                "soil.unit_weight": 11.1,
            }
        )
    )
    assert a.thrust / (18.5 * 64) == pytest.approx(b.thrust / (11.1 * 64 * k * k), rel=1e-12)
    assert a.slip_angle == pytest.approx(b.slip_angle, rel=1e-12)


# --------------------------------------------------------------------------- softening
def test_slip_plane_fixed_after_peak_and_phi_from_eq10():
    """Past the peak θ keeps its peak value (section 3.3) and φ follows eq. 10."""
    peak = solve(scene())
    soft = solve(scene(**{"wall.displacement": 0.48}))
    assert soft.slip_angle == peak.slip_angle
    eps = (0.48 - 0.24) / 4.0
    phi = 33 - 13 * (1 - math.exp(-300 * eps * eps))
    assert soft.friction_angle == pytest.approx(phi, rel=1e-14)
    assert soft.thrust < peak.thrust


def test_softened_thrust_evaluated_with_phi_S_in_wedge_and_fixed_wall():
    """kp1_angle = "softened": E(S) is eq. 8 at the peak θ with φ(S) in both the wedge and
    Kp(φ(S), δ1)."""
    s = scene(**{"wall.displacement": 0.48, "soil.softening.kp1_angle": "softened"})
    r = solve(s)
    th = solve(scene()).slip_angle * R
    p, d, d1 = r.friction_angle * R, 11 * R, 11 * R
    H, B, g = 8.0, 4.0, 18.5
    t = math.tan(th)
    W = g * B * H - 0.5 * g * B * B * t
    h = H - B * t
    kp1 = float(coulomb_kp_level(np.float64(p), np.float64(d1)))
    e = (W * math.sin(th + p) + 0.5 * kp1 * g * h * h * math.cos(th + p - d1)) / math.cos(
        th + p + d
    )
    assert r.thrust == pytest.approx(e, rel=1e-13)


def test_peak_at_and_before_sp():
    """S <= Sp gives the peak result (S = Sp exactly included)."""
    peak = solve(scene())
    assert solve(scene(**{"wall.displacement": 0.24})).thrust == peak.thrust
    assert solve(scene(**{"wall.displacement": 0.1})).thrust == peak.thrust


def test_extreme_softening_parameters():
    """κ = 0: no softening; κ = 1e9: φ = φr just past the peak; φr = φp: no change;
    S = 100 Sp: φ → φr."""
    peak = solve(scene()).thrust
    assert solve(scene(**{"soil.softening.kappa": 0.0, "wall.displacement": 5.0})).thrust == peak
    r = solve(scene(**{"soil.softening.kappa": 1e9, "wall.displacement": 0.25}))
    assert r.friction_angle == pytest.approx(20.0, abs=1e-9)
    resid = solve(
        scene(**{"soil.softening.residual_friction_angle": 33.0, "wall.displacement": 2.0})
    )
    assert resid.thrust == pytest.approx(peak, rel=1e-15)
    far = solve(scene(**{"wall.displacement": 24.0}))
    assert far.friction_angle == pytest.approx(20.0, abs=1e-9)
    assert math.isfinite(far.thrust) and far.thrust > 0


def test_wall_friction_capped_at_mobilised_phi():
    """δ cannot exceed the soil's mobilised φ: with φr < δ it is capped and noted."""
    s = scene(
        **{
            "wall.friction_angle": 25.0,
            "soil.softening.residual_friction_angle": 10.0,
            "wall.displacement": 8.0,
            "backfill.fixed_wall_friction_angle": 25.0,
        }
    )
    r = solve(s)
    assert r.details["wall_friction_angle_mobilised"] == pytest.approx(r.friction_angle)
    assert any("capped" in n for n in r.notes)


def test_paper_trends_figures_13_and_14():
    """Fig. 13: thrust falls as B grows (4…12 m). Fig. 14: it falls as S grows past Sp:
    slowly at first (eq. 10 is quadratic in ε = (S − Sp)/B just after the peak), fastest
    between 1.5Sp and 2Sp, then slower and slower as φ nears φr — in φ(S) and in the
    thrust, over the figure's Sp … 3Sp and beyond (6–8 Sp)."""
    widths = [4, 6, 8, 10, 12]
    e_b = [solve(scene(**{"backfill.width": b})).thrust for b in widths]
    assert all(a > b for a, b in itertools.pairwise(e_b))
    sp = 0.24
    res = [solve(scene(**{"wall.displacement": f * sp})) for f in (1, 1.5, 2, 2.5, 3)]
    for values in ([r.thrust for r in res], [r.friction_angle for r in res]):
        drops = [a - b for a, b in itertools.pairwise(values)]
        assert all(d > 0 for d in drops)
        assert drops[1] > drops[0]  # the fall accelerates up to 2Sp ...
        assert drops[1] > drops[2] > drops[3]  # ... and slows from there on
    drops = [a.thrust - b.thrust for a, b in itertools.pairwise(res)]
    # the fall slows once φ(S) is close to φr (eq. 10's exponential tail)
    e_far = [solve(scene(**{"wall.displacement": f * sp})).thrust for f in (6, 7, 8)]
    assert 0 < e_far[0] - e_far[1] < drops[1]
    assert 0 <= e_far[1] - e_far[2] < e_far[0] - e_far[1]


@settings(max_examples=100, deadline=None)
@given(narrow_passive_scenes(), st.floats(0.0, 3.0))
def test_monotone_in_displacement_and_never_nan(s, extra):
    """Past the peak E(S) never rises (φ(S) falls monotonically); never NaN/inf."""
    sp = s.peak_displacement
    a = solve(s.with_values({"wall.displacement": sp * (1 + extra)}))
    b = solve(s.with_values({"wall.displacement": sp * (1 + extra) + 0.01 * s.wall.height}))
    assert math.isfinite(a.thrust) and math.isfinite(b.thrust)
    assert b.thrust <= a.thrust * (1 + 1e-12)


def test_eq10_width_infinite_gives_peak():
    """Eq. 10 with B = ∞ has ε = 0: φ = φp."""
    assert float(friction_angle_at_displacement(33, 20, 300, 1.0, 0.24, math.inf)) == 33.0


# --------------------------------------------------------------------------- pressure
def test_pressure_profile_eq9_integrates_to_thrust():
    """Eq. 9 is linear in z with ∫p dz = E; the resultant acts at H/3."""
    r = solve(scene())
    assert r.pressure.integral() == pytest.approx(r.thrust, rel=1e-12)
    assert r.application_height == pytest.approx(8 / 3, rel=1e-14)
    p = r.pressure
    assert p.value[-1] == pytest.approx(2 * r.thrust / 8, rel=1e-12)  # p(H) = 2E/H
    assert np.allclose(p.horizontal, p.value * math.cos(11 * R), rtol=1e-14)


def test_surcharge_adds_uniform_part():
    """A surcharge q adds a uniform pressure; the total still integrates to E."""
    r = solve(scene(**{"backfill.surcharge": 20.0}))
    assert r.pressure.integral() == pytest.approx(r.thrust, rel=1e-12)
    assert r.pressure.value[0] > 0
    assert 8 / 3 < r.application_height < 4
    assert r.thrust == pytest.approx(ref(scene(**{"backfill.surcharge": 20.0}))[0], rel=1e-10)


# --------------------------------------------------------------------------- auto choice
def test_auto_picks_the_cheapest_exact_mechanism():
    """Narrow (B < Bc) → narrow-wedge; wide or absent → Coulomb; S > Sp → narrow-wedge."""
    assert ep.solve(scene()).mechanism == "narrow-wedge"
    wide = scene(**{"backfill.width": 40.0})
    assert ep.solve(wide).mechanism == "coulomb"
    assert ep.solve(scene(**{"backfill.width": None})).mechanism == "coulomb"
    assert ep.solve(wide.with_values({"wall.displacement": 0.5})).mechanism == "narrow-wedge"
    assert ep.solve(wide).notes[0].startswith("auto: chose coulomb")


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "updates",
    [
        {"backfill.width": 0.0},
        {"backfill.width": -1.0},
        {"soil.softening.residual_friction_angle": 40.0},
        {"soil.softening.kappa": -1.0},
    ],
)
def test_bad_input_refused_by_the_scene(updates):
    """B <= 0, φr > φp and κ < 0 are refused with the field named."""
    with pytest.raises(ValidationError) as ei:
        scene(**updates)
    assert next(iter(updates)).split(".")[-1] in str(ei.value)


def test_at_rest_mode_refused_with_reason():
    with pytest.raises(MechanismNotApplicableError, match="active and passive"):
        solve(scene(mode="at-rest"))


# --------------------------------------------------------------------------- sweep, curve
def test_sweep_equals_scalar_solves():
    """The vectorised sweep gives the scalar results row by row (product order 'ij')."""
    widths = np.array([4.0, 6.0, 8.0, 10.0, 12.0])
    disp = np.linspace(0.24, 0.72, 5)
    cols = ep.sweep(scene(), "narrow-wedge", {"backfill.width": widths, "wall.displacement": disp})
    assert cols["thrust"].shape == (25,)
    for i, (b, s) in enumerate(zip(cols["backfill.width"], cols["wall.displacement"], strict=True)):
        r = solve(scene(**{"backfill.width": float(b), "wall.displacement": float(s)}))
        assert cols["thrust"][i] == pytest.approx(r.thrust, rel=1e-14)
        assert cols["slip_angle"][i] == pytest.approx(r.slip_angle, rel=1e-14)


def test_sweep_zip_and_bad_values():
    cols = ep.sweep(
        scene(), vary={"backfill.width": [4, 5], "wall.friction_angle": [0, 5]}, product=False
    )
    assert cols["thrust"].shape == (2,)
    with pytest.raises(InvalidInputError, match=r"backfill.width\[2\]"):
        ep.sweep(scene(), vary={"backfill.width": [4, 5, -1]})
    with pytest.raises(InvalidInputError, match=r"wall.friction_angle\[1\]"):
        ep.sweep(scene(), vary={"wall.friction_angle": [5, 40]})


def test_curve_from_at_rest_through_peak():
    """E(0) is the at-rest thrust K0·½γH²; E(Sp) is the peak; rising before, softening after."""
    c = ep.curve(scene(), to=3.0, points=61)
    k0 = 1 - math.sin(33 * R)
    assert c["thrust"][0] == pytest.approx(k0 * 0.5 * 18.5 * 64, rel=1e-14)
    i_sp = int(np.argmin(np.abs(c["displacement"] - 0.24)))
    peak = solve(scene()).thrust
    assert c["thrust"][i_sp] == pytest.approx(peak, rel=1e-12)
    pre, post = c["thrust"][: i_sp + 1], c["thrust"][i_sp:]
    assert np.all(np.diff(pre) > 0)
    assert np.all(np.diff(post) <= 0)
    assert np.all(np.isfinite(c["thrust"]))


@settings(max_examples=200, deadline=None)
@given(narrow_passive_scenes())
def test_scalar_fast_path_equals_vectorised_kernel(s):
    """The pure-Python scalar path (``solve``) and the numpy kernel (``solve_many``, used by
    sweeps) implement one algorithm: same regime, thrust and θ to 1e-13."""
    from earthpressure.core.models import scene_columns

    r = solve(s)
    v = NarrowWedge().solve_many(scene_columns(s))
    assert r.details["regime"] == str(v["regime"])  # the same name, not a code
    assert r.thrust == pytest.approx(float(v["thrust"]), rel=1e-13)
    assert r.slip_angle == pytest.approx(float(v["slip_angle"]), rel=1e-13, abs=1e-13)
    assert r.friction_angle == pytest.approx(float(v["friction_angle"]), rel=1e-14)


def test_vectorised_blocks_and_threads_do_not_change_results():
    """Above 2·BLOCK scenes the kernel works in blocks over threads: bit-identical results."""
    from earthpressure.plugins import wedge_kernel as wk

    rng = np.random.default_rng(3)
    n = 2 * wk.BLOCK + 1234
    phi = rng.uniform(5, 50, n)
    args = (rng.uniform(1, 10, n), 18.0, phi, phi * 0.3, phi * 0.5, rng.uniform(0.1, 40, n), 10.0)
    one = wk.solve_wedge(*args, threads=1)
    two = wk.solve_wedge(*args, threads=2)
    whole = wk._solve_block(
        *np.broadcast_arrays(*(np.asarray(a, float) for a in (*args, phi, 0.0, 0.0, 0.0, 1.0))),
        True,
        False,
        True,
        (n,),
    )
    for f in ("thrust", "tan_theta", "regime"):
        assert np.array_equal(getattr(one, f), getattr(two, f))
        assert np.array_equal(getattr(one, f), getattr(whole, f))


def test_scalar_inputs_stay_scalars_with_the_same_results():
    """Constant columns (angles in a width sweep) are not expanded: same bits as expanded."""
    from earthpressure.plugins import wedge_kernel as wk

    B = np.linspace(0.5, 30, 3 * wk.BLOCK)
    lean = wk.solve_wedge(8.0, 18.5, 33.0, 11.0, 11.0, B, 5.0, 25.0)
    full = wk.solve_wedge(
        *np.broadcast_arrays(
            *(np.asarray(a, float) for a in (8.0, 18.5, 33.0, 11.0, 11.0, B, 5.0, 25.0))
        )
    )
    for f in wk.WedgeSolution.__dataclass_fields__:
        assert np.array_equal(getattr(lean, f), getattr(full, f), equal_nan=True), f
        assert getattr(lean, f).shape == B.shape


def test_in_blocks_columns_that_are_zero_in_some_blocks():
    """A column that is the scalar +0 for the first block is allocated zeroed and not
    written where a block gives +0 again; blocks that give values (or −0.0) still write
    them, in the right rows."""
    from earthpressure.plugins import wedge_kernel as wk

    n = 3 * wk.BLOCK + 5
    x = np.arange(n, dtype=np.float64)

    def fn(a, shp):
        (v,) = a
        late = bool(v[0] >= 2 * wk.BLOCK)
        return {
            "zero_then_values": v if late else 0.0,
            "signed": -0.0 if late else 0.0,
            "same": v * 2.0,
        }

    out = wk.in_blocks(fn, [x], (n,), threads=2)
    late = x >= 2 * wk.BLOCK
    assert np.array_equal(out["zero_then_values"], np.where(late, x, 0.0))
    assert np.array_equal(np.signbit(out["signed"]), late)
    assert np.array_equal(out["same"], 2.0 * x)
