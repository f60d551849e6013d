"""The biaxial test end to end (small specimens; the paper-scale runs are 'slow')."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from pydantic import ValidationError
from typer.testing import CliRunner

from earthpressure.cli import build_app
from earthpressure.dem import BiaxialSpec, run_experiment, start_run
from earthpressure.dem.analysis.softening import softening_trend
from earthpressure.dem.checkpoint import load_checkpoint
from earthpressure.dem.files import read_csv

SMALL = {"particles": 300, "width": 0.4, "height": 0.64, "axial_strain": 0.04}


def _cli(args):
    return CliRunner().invoke(build_app(), ["dem", *args])


def test_cli_biaxial_json_and_files(tmp_path):
    """A real (small) DEM biaxial run through the CLI: JSON keys and units, files, and the
    mobilised friction angle φ = asin((σ1 − σ3)/(σ1 + σ3)) recomputed from curve.csv."""
    out = tmp_path / "run"
    args = [
        "biaxial",
        "--particles",
        "300",
        "--width",
        "0.4",
        "--height",
        "0.64",
        "--axial-strain",
        "0.04",
        "--out",
        str(out),
        "--json",
        "--vtk-every",
        "4000",
    ]
    res = _cli(args)
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    for k in (
        "peak_friction_angle",
        "residual_friction_angle",
        "peak_axial_strain",
        "kappa",
        "particles",
        "steps",
        "wall_time",
        "particle_steps_per_second",
    ):
        assert k in d
    assert d["particles"] == 300 and d["stiffness_convention"] == "series"
    assert d["backend"] == "numba"
    # one unit system: stresses in kPa, stiffnesses as Table 1 (N/m), every unit stated
    assert d["confining"] == 100.0 and d["units"]["confining"] == "kPa"
    assert d["contact_kn"] == pytest.approx(1e7) and d["wall_contact_kn"] == pytest.approx(2e8 / 11)
    assert d["units"]["contact_kn"] == "N/m" and d["units"]["deviator_drop"] == "kPa"
    assert (out / "curve.csv").is_file() and (out / "summary.json").is_file()
    assert json.loads((out / "summary.json").read_text())["confining"] == 100.0
    assert (out / "stress_strain.png").is_file() and (out / "friction_angle.png").is_file()
    # VTK: a ParaView collection of .vtu files, each with 300 vertices and the fields
    pvd = ET.parse(out / "particles.pvd").getroot()
    files = [e.get("file") for e in pvd.iter("DataSet")]
    assert len(files) >= 2
    vtu = ET.parse(out / files[-1]).getroot()
    piece = next(vtu.iter("Piece"))
    assert piece.get("NumberOfPoints") == "300"
    names = {e.get("Name") for e in piece.find("PointData")}
    assert {"id", "radius", "velocity", "displacement", "contact_force"} <= names
    head = (out / "curve.csv").read_text().splitlines()[:2]
    assert "sigma1 [kPa]" in head[1] and "moment_top [kN·m/m]" in head[1]
    c = read_csv(out / "curve.csv")
    phi = np.degrees(np.arcsin((c["sigma1"] - c["sigma3"]) / (c["sigma1"] + c["sigma3"])))
    assert np.allclose(phi, c["friction_angle"], atol=1e-9)
    assert np.all(np.diff(c["axial_strain"]) > 0)
    assert c["axial_strain"][-1] == pytest.approx(0.04, abs=1e-3)
    # quasi-static and stress-controlled: I < 1e-3, σ3 held (loose bound for 300 disks)
    assert d["max_inertial_number"] < 1e-3
    assert abs(np.mean(c["sigma3"][1:]) / 100.0 - 1) < 0.01
    assert d["sigma3_worst_deviation"] < 0.02  # each side wall, every record
    assert 15 < d["peak_friction_angle_raw"] < 45
    assert math.isfinite(d["wall_time"]) and d["steps"] > 1000


def test_cli_confining_list_runs_one_test_each(tmp_path):
    """--confining 100,150 runs two tests in OUT/100kPa and OUT/150kPa and writes their
    softening measures and trend with σ3 to OUT/summary.json."""
    out = tmp_path / "two"
    res = _cli(
        [
            "biaxial",
            "--particles",
            "100",
            "--width",
            "0.23",
            "--height",
            "0.37",
            "--axial-strain",
            "0.005",
            "--confining",
            "100,150",
            "--out",
            str(out),
            "--json",
        ]
    )
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert [r["confining"] for r in d["runs"]] == [100.0, 150.0]
    assert (out / "100kPa" / "curve.csv").is_file() and (out / "150kPa" / "curve.csv").is_file()
    top = json.loads((out / "summary.json").read_text())
    assert [r["confining"] for r in top["softening"]["tests"]] == [100.0, 150.0]


def test_bad_input_is_refused():
    """Impossible values are refused, naming the field: a specification with units and
    bounds (pydantic), and the CLI with exit code 2 and one line."""
    with pytest.raises(ValidationError, match="porosity"):
        BiaxialSpec(**SMALL, porosity=0.05)
    with pytest.raises(ValidationError, match="axial_strain"):
        BiaxialSpec(**{**SMALL, "axial_strain": 0.9})
    with pytest.raises(ValidationError, match="particles"):
        BiaxialSpec(particles=-5)
    with pytest.raises(ValidationError, match="boolean"):
        BiaxialSpec(particles=True)
    with pytest.raises(ValidationError):
        BiaxialSpec(confining=float("inf"))
    with pytest.raises(ValidationError, match="Extra inputs"):
        BiaxialSpec(confinement=100)
    for args in (
        ["--confining", "100,-5"],
        ["--confining", "abc"],
        ["--seed", "-1"],
        ["--vtk-every", "-3"],
        ["--backend", "nope"],
        ["--ranks", "2"],
    ):
        res = _cli(["biaxial", *args, "--quiet"])
        assert res.exit_code == 2, (args, res.output)
        assert len(res.output.strip().splitlines()) == 1, res.output


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (
            ["biaxial", "--particles", "5"],
            ("biaxial specification: particles = 5", "50 <= particles <= 10000000"),
        ),
        (["biaxial", "--confining", "-3"], ("confining = -3.0", "[kPa]", "0 < confining <= 1e+06")),
        (
            ["wall", "--preset", "small", "--width", "0"],
            ("retaining-wall specification: width = 0.0", "[m]", "0 < width <= 10000"),
        ),
    ],
)
def test_out_of_range_spec_names_field_value_unit_and_range(args, expected):
    """A DEM specification's bad value: one line naming the experiment's specification,
    the field, the value, its unit and both bounds of the valid range; exit 2, nothing run."""
    res = _cli([*args, "--quiet"])
    assert res.exit_code == 2, res.output
    (line,) = res.output.strip().splitlines()
    assert line.startswith("error: invalid "), line
    for part in expected:
        assert part in line, line


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """The reference run of the Ctrl-C tests (small specimen, 1 % axial strain)."""
    spec = BiaxialSpec(**{**SMALL, "axial_strain": 0.01, "record_every": 50})
    run, s = start_run(spec, out_dir=tmp_path_factory.mktemp("ref"))
    return spec, run, s


@pytest.mark.parametrize(
    ("phase", "nth"), [("radius expansion", 7), ("consolidation", 2), ("shearing", 20)]
)
def test_biaxial_ctrl_c_checkpoint_and_resume_equal(tmp_path, uninterrupted, phase, nth):
    """Ctrl-C in any phase (specimen generation, consolidation, shearing) writes a
    checkpoint; resuming it ends with the same curve and particle state, bit for bit,
    as the uninterrupted run."""
    spec, ref, s_ref = uninterrupted
    calls = {"n": 0}

    def interrupt(done, total, msg):
        if phase in msg:
            calls["n"] += 1
            if calls["n"] == nth:
                raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        start_run(spec, out_dir=tmp_path / "cut", progress=interrupt)
    ck = tmp_path / "cut" / "checkpoint.npz"
    assert ck.is_file()
    saved = load_checkpoint(ck)
    expected = {"radius expansion": "specimen", "consolidation": "consolidation"}
    assert saved.state["meta"]["phase"] == expected.get(phase, "shear")
    res, s_res = start_run(resume=ck)
    for k in ref.hist:
        assert ref.hist[k] == res.hist[k], k
    assert np.array_equal(ref.eng.positions(), res.eng.positions())
    assert np.array_equal(ref.eng.sim.ps, res.eng.sim.ps)
    assert s_ref["peak_friction_angle_raw"] == s_res["peak_friction_angle_raw"]


def test_run_through_the_backend_interface():
    """The registered back-end runs a BiaxialSpec: histories (kPa), fields, summary."""
    from earthpressure.core.manager import default_host

    be = default_host().backend("numba")
    res = be.run(BiaxialSpec(**{**SMALL, "axial_strain": 0.01}))
    assert len(res.histories["axial_strain"]) == len(res.histories["sigma1"]) > 10
    assert res.histories["sigma3"][-1] == pytest.approx(100.0, rel=0.02)  # kPa
    assert res.fields["radius"].shape == (300,)
    assert res.summary["stiffness_convention"] == "series"


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="since the fix of the disks' moment of inertia (½·m·r² after radius expansion; "
    "it was a quarter of that), the Figure 5 trend does not hold for 2,000-disk specimens: "
    "q_p − q_r at 100/150/200 kPa, seed 1: 65/123/78 kPa (no rolling), 219/330/275 kPa "
    "(rolling 0.3); seeds 2-3 increase without rolling, are mixed with it. Open: the "
    "paper-scale specimens on the fixed engine (docs/dem.md).",
)
@pytest.mark.parametrize("rolling", [0.0, 0.3])
def test_biaxial_trend_three_confinements(rolling):
    """2,000 disks at 100/150/200 kPa to 12 %: dense specimens peak then soften (φp > φr),
    the peak is dilatant, rolling resistance raises the peak friction angle, and the
    paper's Figure 5 trend holds: the deviator-stress drop q_p − q_r grows with σ3."""
    n = 2000
    w = 2.5 * math.sqrt(n / 9726)
    h = 4.0 * math.sqrt(n / 9726)
    out = []
    for cp in (100.0, 150.0, 200.0):
        res = run_experiment(
            BiaxialSpec(
                particles=n,
                width=w,
                height=h,
                confining=cp,
                axial_strain=0.12,
                rolling_friction=rolling,
            )
        )
        out.append(res.summary)
    for s in out:
        assert s["peak_friction_angle_raw"] > s["residual_friction_angle_raw"] + 1.0
        assert s["max_inertial_number"] < 1e-3
        lo = 25 if rolling else 20
        assert lo < s["peak_friction_angle_raw"] < 50
    trend = softening_trend(out)
    assert trend["trend"]["deviator_drop"] == "increases"
    assert [r["confining"] for r in trend["tests"]] == [100.0, 150.0, 200.0]


def test_softening_measures_closed_form():
    """φ = 30° gives σ1/σ3 = (1 + sin φ)/(1 − sin φ) = 3, so q = σ1 − σ3 = 2σ3; sin φ = 0.2
    gives 1.5 and q = 0.5σ3. At σ3 = 100 kPa: q_p − q_r = 150 kPa, I_B = 0.75. The same
    two angles at 100/150/200 kPa: the deviator drop grows in proportion to σ3 (the
    Figure 5 reading of "more softening") while the friction-angle drop stays constant."""
    phi_r = math.degrees(math.asin(0.2))
    runs = [
        {"confining": cp, "peak_friction_angle": 30.0, "residual_friction_angle": phi_r}
        for cp in (200.0, 100.0, 150.0)
    ]
    tr = softening_trend(runs)
    first = tr["tests"][0]
    assert first["confining"] == 100.0
    assert first["peak_deviator"] == pytest.approx(200.0, rel=1e-12)
    assert first["residual_deviator"] == pytest.approx(50.0, rel=1e-12)
    assert first["deviator_drop"] == pytest.approx(150.0, rel=1e-12)
    assert first["brittleness"] == pytest.approx(0.75, rel=1e-12)
    assert [r["deviator_drop"] for r in tr["tests"]] == pytest.approx([150.0, 225.0, 300.0])
    assert tr["trend"]["deviator_drop"] == "increases"
    assert tr["trend"]["friction_drop"] == "constant"
    assert tr["trend"]["brittleness"] == "constant"
    steeper = [{**r, "peak_friction_angle": 30.0 + r["confining"] / 100.0} for r in runs]
    assert softening_trend(steeper)["trend"]["friction_drop"] == "increases"
    assert softening_trend(runs[:1])["trend"]["deviator_drop"] == "n/a"  # one test


def test_a_signal_during_a_record_does_not_lose_it(tmp_path, uninterrupted, monkeypatch):
    """A SIGTERM (or Ctrl-C) that arrives while a chunk is recorded takes effect at the end
    of the chunk: the checkpoint holds the record of every step it has reached, and the
    resumed history is the uninterrupted one, row for row (it lacked one row when the
    signal fell between the steps and their record)."""
    import os
    import signal

    from earthpressure.dem.experiments.biaxial import BiaxialRun

    spec, ref, _ = uninterrupted
    calls = {"n": 0}
    record = BiaxialRun.record

    def signalled_record(self):
        calls["n"] += 1
        if calls["n"] == 10 and self.meta.get("phase") == "shear":
            os.kill(os.getpid(), signal.SIGTERM)  # before the row is appended
        record(self)

    monkeypatch.setattr(BiaxialRun, "record", signalled_record)
    with pytest.raises(KeyboardInterrupt):
        start_run(spec, out_dir=tmp_path / "cut")
    monkeypatch.setattr(BiaxialRun, "record", record)
    ck = load_checkpoint(tmp_path / "cut" / "checkpoint.npz")
    assert ck.state["hist"]["step"][-1] == ck.engine.arrays["scalars"][0]  # record = state
    res, _ = start_run(resume=tmp_path / "cut" / "checkpoint.npz")
    assert res.hist == ref.hist
