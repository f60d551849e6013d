"""The retaining-wall test: the ``small`` preset end to end, the slip-surface analysis on
synthetic fields, bad input, and checkpoint/resume. The paper preset is 'slow'."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from pydantic import ValidationError
from typer.testing import CliRunner

import earthpressure as ep
from earthpressure.cli import build_app
from earthpressure.dem import RetainingWallSpec, start_run, wall_spec
from earthpressure.dem.checkpoint import load_checkpoint
from earthpressure.dem.experiments.retaining_wall import jaky_k0, janssen_vertical_stress
from earthpressure.dem.files import read_csv
from earthpressure.errors import InvalidInputError, SimulationError

KEYS = (
    "peak_displacement",
    "peak_thrust",
    "final_thrust",
    "slip_angle",
    "fixed_wall_depth",
    "particles",
    "steps",
    "wall_time",
    "particle_steps_per_second",
)


def _cli(args):
    return CliRunner().invoke(build_app(), ["dem", *args])


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """The small preset through the CLI (JSON on stdout, files in --out)."""
    out = tmp_path_factory.mktemp("wall") / "run"
    res = _cli(["wall", "--preset", "small", "--out", str(out), "--json", "--compare"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout), out


def test_small_outputs(small):
    """Files, keys and one unit system (kN/m, kPa, m) in every output."""
    d, out = small
    for k in KEYS:
        assert k in d and d[k] is not None, k
    for f in (
        "force_displacement.csv",
        "pressure_profiles.csv",
        "slip_surface.json",
        "summary.json",
        "force_displacement.png",
        "displacement_field.png",
        "pressure_profiles.png",
        "particles.pvd",
        "checkpoint.npz",
    ):
        assert (out / f).is_file(), f
    on_disk = json.loads((out / "summary.json").read_text())
    assert on_disk["peak_thrust"] == d["peak_thrust"] and "compare" in on_disk
    assert d["units"]["peak_thrust"] == "kN/m" and d["units"]["unit_weight"] == "kN/m³"
    assert 15 < d["unit_weight"] < 25  # kN/m³, as the scene's
    assert d["at_rest"]["units"]["thrust_moving"] == "kN/m"
    # the nested comparison uses the same units as the summary
    peak_row = next(r for r in d["compare"]["table"] if r["source"] == "narrow wedge eq. 8")
    assert peak_row["dem"] == pytest.approx(d["peak_thrust"])
    c = read_csv(out / "force_displacement.csv")
    assert np.all(np.diff(c["displacement"]) > 0)
    assert c["displacement"][-1] == pytest.approx(0.1 * 5.0, rel=0.02)
    assert c["moving_fx"].max() == pytest.approx(d["peak_thrust"], rel=0.2)  # kN/m too
    assert d["particles"] == 1000 and d["steps"] > 10_000
    rate = d["particles"] * d["steps"] / d["wall_time"]
    assert d["particle_steps_per_second"] == pytest.approx(rate)
    p = read_csv(out / "pressure_profiles.csv")
    assert len(p["depth"]) % 9 == 0 and len(p["depth"]) >= 9 * 5  # 9 circles per profile
    # kPa, in the thrust's units: the largest horizontal stress of the measurement circles
    # lies between the mean wall pressure at the peak, E/H, and twice a triangular
    # distribution's base value 2E/H (seed 1: 928 kPa against 2E/H = 928 kPa); stresses in
    # Pa, or thrusts in N/m, would be 1000× outside
    mean = d["peak_thrust"] / 5.0  # H = 5 m
    assert mean < np.max(p["sigma_xx"]) < 4 * mean


def test_small_physics(small):
    """A peak, a thrust rising from the at-rest value, quasi-statics, the fixed wall loaded."""
    d, out = small
    c = read_csv(out / "force_displacement.csv")
    F, S = c["moving_fx"], c["displacement"]
    assert F[0] == pytest.approx(d["at_rest_thrust"])
    assert d["peak_found"]
    # a passive peak well above the at-rest thrust, then softening
    assert d["peak_thrust"] > 3.0 * d["at_rest_thrust"]
    assert d["final_thrust"] < d["peak_thrust"]
    assert 0.005 < d["peak_displacement_ratio"] < 0.095
    # rising from the at-rest value up to the peak (sampled at fifths of Sp: DEM noise
    # makes single records dip by a fraction of a percent)
    fk = np.interp(np.linspace(0, d["peak_displacement"], 6), S, F)
    assert np.all(np.diff(fk) > 0)
    assert d["inertial_number"] <= 2e-3
    # the fixed wall is recorded and loaded by the push (the paper's reason for eq. 7)
    assert d["fixed_wall_peak"] > 1.5 * d["fixed_wall_at_rest"] > 0
    # heave: the narrow backfill rises as it is squeezed
    assert d["max_heave"] > 0.02


def test_small_slip_surface(small):
    """The post-peak windows (at least three), each with both fits and their residuals;
    the summary's slip keys are the first window's; the moving region reaches the wall's
    base; the threshold's effect is recorded."""
    d, out = small
    ss = json.loads((out / "slip_surface.json").read_text())
    wins = ss["windows"]
    assert len(wins) >= 3
    w = wins[0]
    assert w["from_displacement"] == pytest.approx(d["peak_displacement"], abs=0.02)
    assert all(b["from_displacement"] == a["to_displacement"] for a, b in itertools.pairwise(wins))
    assert w["slip_angle"] == d["slip_angle"] and 5 < d["slip_angle"] < 80
    assert d["slip_start"] == w["slip_start"] and 0 <= d["slip_start"] < d["width"]
    assert d["slip_angle_heel_plane"] == w["slip_angle_heel_plane"]
    # the base-then-plane fit contains the heel plane (x0 = heel): it fits at least as well
    assert 0 <= w["residual_rms"] <= w["residual_rms_heel_plane"] + 1e-12
    assert d["slip_angles_later"] == [f["slip_angle"] for f in wins[1:]]
    assert set(w["slip_angle_by_threshold"]) == {"0.1", "0.2", "0.35", "0.5", "0.7"}
    assert ss["post_peak"]["from_displacement"] == w["from_displacement"]
    assert ss["post_peak"]["to_displacement"] == pytest.approx(d["final_displacement"])
    # the moving region reaches the moving wall's base
    assert w["moving_fraction_at_heel"] > 0.5
    assert (out / "slip_surfaces.png").is_file()


def test_small_at_rest_against_jaky_and_janssen(small):
    d, _ = small
    ar = d["at_rest"]
    k0 = jaky_k0(math.degrees(math.atan(0.75)))
    # of the order of Jaky's K0 (of the contact friction angle; φ of the packing is lower)
    assert 0.5 * k0 < d["at_rest_k"] < 2.5 * k0
    assert 0.5 * k0 < d["at_rest_k_circles"] < 2.5 * k0
    # base carries the weight less the wall friction, at least the Janssen minimum
    assert ar["janssen_base_force_min"] * 0.97 < ar["base_force"] < ar["weight"] * 1.02
    # vertical balance of the deposit: base + wall shear = weight (within 2 %)
    tot = ar["base_force"] - ar["shear_moving"] - ar["shear_fixed"]
    assert tot == pytest.approx(ar["weight"], rel=0.02)


def test_small_compare_with_theory(small):
    """--compare: biaxial calibration of the same disks, then the narrow wedge, Coulomb
    and Rankine on the DEM's geometry; the table, compare.json and the figure."""
    d, out = small
    c = d["compare"]
    cal = c["calibration"]
    assert 20 < cal["peak_friction_angle"] < 40
    assert cal["residual_friction_angle"] < cal["peak_friction_angle"] and cal["kappa"] > 0
    assert [r["confining"] for r in cal["runs"]] == [100.0]  # the small preset's calibration
    sc = c["scene"]
    assert sc["wall"]["height"] == 5.0 and sc["backfill"]["width"] == 3.0
    assert sc["wall"]["friction_angle"] == pytest.approx(math.degrees(math.atan(0.15)))
    assert sc["soil"]["unit_weight"] == pytest.approx(d["unit_weight"])
    assert sc["soil"]["softening"]["peak_displacement"] == d["peak_displacement"]
    nw, co, ra = (c[k]["horizontal_thrust"] for k in ("narrow_wedge", "coulomb", "rankine"))
    assert nw > co > ra > 0  # the fixed wall raises the passive thrust
    rows = {(r["quantity"], r["source"]): r for r in c["table"]}
    r = rows[("peak horizontal thrust", "narrow wedge eq. 8")]
    assert r["dem"] == pytest.approx(d["peak_thrust"])
    assert r["ratio"] == pytest.approx(r["dem"] / nw)
    th = rows[("slip angle θ [°]", "narrow wedge (min Ep, φp)")]
    assert th["theory"] == c["narrow_wedge"]["slip_angle"] and th["dem"] == d["slip_angle"]
    # the softened branch is eq. 10 at every DEM displacement after the peak
    sb = c["softened_branch"]
    assert len(sb["displacement"]) == len(sb["eq10"]) > 0
    assert min(sb["displacement"]) > d["peak_displacement"]
    assert all(p["displacement"] >= 0.95 * d["peak_displacement"] for p in c["profiles"])
    assert (out / "compare.json").is_file() and (out / "compare.png").is_file()


@pytest.fixture(scope="module")
def small_active(tmp_path_factory):
    """The wall pulled away (``small-active``: the small preset, 8 × slower, to 0.03H)."""
    out = tmp_path_factory.mktemp("wall_active") / "run"
    res = _cli(["wall", "--preset", "small-active", "--out", str(out), "--json", "--compare"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout), out


def test_small_active(small_active):
    """Active: the same at-rest start, the thrust falls to an active minimum (a plateau or
    a minimum before a rise) near Coulomb's and Rankine's active thrust, the travel is
    positive, the backfill settles instead of heaving; its slip surface is steeper than
    the passive one's; --compare puts every mechanism that treats active pressure beside
    it (and says why the others are left out)."""
    d, out = small_active
    assert d["mode"] == "active" and d["peak_found"]
    c = read_csv(out / "force_displacement.csv")
    S, F = c["displacement"], c["moving_fx"]
    assert F[0] == pytest.approx(d["at_rest_thrust"]) and np.all(np.diff(S) > 0)
    assert S[-1] == pytest.approx(0.03 * 5.0, rel=0.02)
    assert d["peak_thrust"] < 0.8 * d["at_rest_thrust"]
    assert d["peak_thrust"] == pytest.approx(np.min(F[: d["peak_index"] + 60]), rel=0.05)
    assert d["post_peak_extreme"] >= d["peak_thrust"]
    assert c["heave"][-1] < 0  # the surface goes down as the wall moves away
    comp = d["compare"]
    assert comp["mode"] == "active" and comp["scene"]["mode"] == "active"
    mechs = comp["mechanisms"]
    # generic: exactly the mechanisms earthpressure.compare solves on the DEM's scene,
    # the narrow fill's active mechanisms (issue 14) among them
    scene = ep.Scene.model_validate(comp["scene"])
    assert list(mechs) == [r.mechanism for r in ep.compare(scene).results]
    assert {"coulomb", "rankine", "narrow-wedge", "arching"} <= set(mechs)
    for name in ("coulomb", "rankine", "narrow-wedge", "arching"):
        assert 0.5 < d["peak_thrust"] / mechs[name]["horizontal_thrust"] < 1.6, name
    # a narrow fill (B = 3 m < Bc) carries less than Coulomb's active thrust: the wedge
    # is lighter than Coulomb's triangle, and arching sheds weight onto the walls
    co = mechs["coulomb"]["horizontal_thrust"]
    assert mechs["narrow-wedge"]["horizontal_thrust"] < co
    assert mechs["arching"]["horizontal_thrust"] < co
    rows = {(r["quantity"], r["source"]): r for r in comp["table"]}
    for src in ("Coulomb", "narrow wedge (active)", "arching"):
        r = rows[("least (active) horizontal thrust", src)]
        assert r["dem"] == pytest.approx(d["peak_thrust"]), src
    # in active mode the wedge leaves the fixed wall: its reaction there is zero, and
    # the DEM's fixed wall still carries about its at-rest force
    fw = rows[("fixed-wall force at peak", "narrow wedge (active: the contact opens, E1 = 0)")]
    assert fw["theory"] == 0.0 and fw["ratio"] is None
    assert fw["dem"] > 0.5 * d["fixed_wall_at_rest"] > 0
    assert ("fixed-wall force at peak", "eq. 7 (Coulomb Kp)") not in rows
    skipped = {s["mechanism"] for s in comp["skipped"]}
    assert "at-rest" in skipped  # at-rest only
    # the active log-spiral (issue 15) is solved, marked approximate: the fixed wall at
    # B = 3 m lies inside its mechanism and is not treated
    assert "log-spiral" not in skipped and "log-spiral" in mechs
    assert d["slip_angle"] is not None and d["slip_angle"] > 40
    assert (out / "compare.png").is_file() and (out / "displacement_field.png").is_file()


def test_active_refuses_bad_mode():
    with pytest.raises(ValidationError, match="mode"):
        wall_spec("small", mode="sideways")
    res = _cli(["wall", "--preset", "small", "--mode", "sideways", "--quiet"])
    assert res.exit_code == 2 and len(res.output.strip().splitlines()) <= 3


def test_janssen_limits():
    z = np.linspace(0, 5, 11)
    assert np.allclose(janssen_vertical_stress(z, 20.0, 3.0, 0.5, 0.0), 20.0 * z)
    sv = janssen_vertical_stress(z, 20.0, 3.0, 0.5, 0.15)
    assert np.all(sv <= 20.0 * z + 1e-12) and np.all(np.diff(sv) > 0)
    deep = janssen_vertical_stress(np.array([1e4]), 20.0, 3.0, 0.5, 0.15)[0]
    assert deep == pytest.approx(20.0 * 3.0 / (2 * 0.5 * 0.15))


def test_bad_input_is_refused_early():
    with pytest.raises(InvalidInputError, match="quasi-statics"):
        start_run(wall_spec("small", wall_speed=50.0))
    with pytest.raises(ValidationError, match="inertial_number"):
        wall_spec("small", inertial_number=0.05)
    with pytest.raises(InvalidInputError, match="preset"):
        wall_spec("huge")
    with pytest.raises(ValidationError, match="model_height"):
        RetainingWallSpec(particles=1200, model_height=4.0)
    with pytest.raises(ValidationError, match="height"):
        RetainingWallSpec(height=0.0)
    res = _cli(["wall", "--preset", "small", "--wall-speed", "50", "--quiet"])
    assert res.exit_code == 2 and "quasi-statics" in res.output
    res = _cli(["wall", "--preset", "huge", "--quiet"])
    assert res.exit_code == 2 and len(res.output.strip().splitlines()) == 1


def test_unreachable_porosity():
    """A target far below what disks reach at geostatic stress: a clear error."""
    with pytest.raises(SimulationError, match="target porosity"):
        start_run(wall_spec("small", particles=400, porosity=0.11, porosity_tolerance=0.01))


def test_ctrl_c_checkpoint_and_resume_equal(small, tmp_path):
    """The prepared backfill is checkpointed; a push interrupted by Ctrl-C writes a
    checkpoint; resuming that ends as the uninterrupted run (the CLI run of the fixture),
    bit for bit: histories, profiles, summary."""
    d, out = small
    prepared = out / "checkpoint.npz"
    assert prepared.is_file()
    calls = {"n": 0}

    def interrupt(done, total, msg):
        if "pushing" in msg:
            calls["n"] += 1
            if calls["n"] == 25:
                raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        start_run(resume=prepared, out_dir=tmp_path / "cut", progress=interrupt)
    ck = tmp_path / "cut" / "checkpoint.npz"
    assert ck.is_file()
    assert len(load_checkpoint(ck).state["hist"]["step"]) == 26  # at-rest + 25 push records
    res, s_res = start_run(resume=ck)
    ref = read_csv(out / "force_displacement.csv")
    hist, _ = res.user_histories()
    for k in hist:
        assert np.array_equal(hist[k], ref[k], equal_nan=True), k
    user = res.user_summary(s_res)
    for k in (
        "peak_thrust",
        "peak_displacement",
        "final_thrust",
        "slip_angle",
        "fixed_wall_depth",
        "max_heave",
    ):
        assert user[k] == d[k], k
    p_ref = read_csv(out / "pressure_profiles.csv")
    p_res = read_csv(tmp_path / "cut" / "pressure_profiles.csv")
    for k in p_ref:
        assert np.array_equal(p_ref[k], p_res[k]), k


def test_the_wall_checkpoint_through_biaxial_is_not_a_valid_checkpoint(small, tmp_path):
    """Issue 12, item 12: the other experiment's checkpoint through the other command gave
    an internal error; it is "not a valid checkpoint" naming both experiments, exit 2, one
    line, and nothing is written."""
    _, out = small
    res = CliRunner().invoke(
        build_app(),
        ["dem", "biaxial", "--resume", str(out / "checkpoint.npz"), "--out", str(tmp_path / "b")],
    )
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.strip().splitlines() if not ln.startswith("warning:")]
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert "not a valid checkpoint" in lines[0] and "'retaining-wall'" in lines[0]
    assert "'biaxial'" in lines[0] and str(out / "checkpoint.npz") in lines[0]
    assert not (tmp_path / "b").exists()


@pytest.mark.slow
def test_paper_preset(tmp_path):
    """The paper-scale run (17,463 disks, I = 6.25e-5, to 0.1H; ~5 min on 2 idle cores):
    what docs/dem-wall.md reports for seed 1, with margins for another machine's rounding."""
    run, s = start_run(wall_spec("paper", vtk_every=0), out_dir=tmp_path)
    s = run.user_summary(s)
    k0 = jaky_k0(math.degrees(math.atan(0.75)))
    assert 0.7 * k0 < s["at_rest_k"] < 1.5 * k0
    assert 0.155 < s["porosity_settled"] < 0.17
    # a peak far above the at-rest thrust, softening after it, then the heave's rise
    assert s["peak_found"] and 0.02 < s["peak_displacement_ratio"] < 0.08
    assert s["peak_thrust"] > 8 * s["at_rest_thrust"]
    c = read_csv(tmp_path / "force_displacement.csv")
    post = c["displacement"] > s["peak_displacement"]
    assert np.min(c["moving_fx"][post]) < 0.95 * s["peak_thrust"]
    assert s["fixed_wall_peak"] > 5 * s["fixed_wall_at_rest"]
    assert s["post_peak_extreme"] < 0.95 * s["peak_thrust"]
    # after the peak the surface runs along the base, then rises; from the second window on
    # it stays. Seed 1 on the engine with the inertia fix (2026-12-16): it leaves the base
    # 1.41 m from the heel, later windows 43–48°, 3.56–3.68 m deep at the fixed wall (before
    # the fix: 0.8–0.95 m, 31–34°, 4.0–4.35 m; docs/dem-wall.md)
    assert s["slip_start"] > 0.3 and s["slip_angle_heel_plane"] < s["slip_angle"]
    assert s["slip_residual"] < s["slip_residual_heel_plane"]
    later = s["slip_angles_later"]
    assert len(later) >= 3 and all(38 < t < 53 for t in later)
    assert all(3.3 < z < 3.9 for z in s["fixed_wall_depths_later"])
    assert s["max_overlap"] < 0.8


def test_backend_runs_the_retaining_wall_kind():
    """The registered `numba` back-end runs a RetainingWallSpec through the DEMBackend
    interface: histories of the push (kN/m), per-disk fields and the summary keys."""
    from earthpressure.core.manager import default_host

    be = default_host().backend("numba")
    res = be.run(wall_spec("small", max_displacement=0.01, vtk_every=0))
    assert res.summary["particles"] == len(res.fields["radius"])
    assert all(np.isfinite(v).all() for v in res.histories.values())
    assert res.summary["steps"] > 0 and res.summary["units"]["final_thrust"] == "kN/m"
