"""Issue 12, the analytical side: every output says its units, no wrong answer passes
silently, a plugin's fault is that plugin's, bad input is refused with one line.

Each test names the item of the issue it is the regression test of; each failed on the
code before the fix.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import earthpressure as ep
from earthpressure import calibration, coefficients, hookimpl
from earthpressure.cli import build_app
from earthpressure.core.interfaces import Applicability, FailureMechanism
from earthpressure.core.manager import PluginHost
from earthpressure.core.results import Result
from earthpressure.errors import InvalidInputError, MechanismFailedError
from earthpressure.friction import friction_angle_at_strain, friction_angle_from_stresses

PAPER = Path(__file__).parents[1] / "examples" / "paper_base.toml"


@pytest.fixture(scope="module")
def app():  # type: ignore[no-untyped-def]
    return build_app()


@pytest.fixture
def run(app):  # type: ignore[no-untyped-def]
    runner = CliRunner()

    def _run(*args: str):  # type: ignore[no-untyped-def]
        return runner.invoke(app, [str(a) for a in args], prog_name="earthpressure")

    return _run


def one_error_line(stderr: str) -> str:
    assert "Traceback" not in stderr, stderr
    lines = [ln for ln in stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, stderr
    assert lines[0].startswith("error:"), stderr
    return lines[0]


def _cli(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    e = {**os.environ, "EARTHPRESSURE_DISABLE_PLUGINS": "dem-numba", **(env or {})}
    return subprocess.run(
        [sys.executable, "-m", "earthpressure", *args],
        capture_output=True,
        text=True,
        check=False,
        env=e,
        timeout=120,
    )


# ------------------------------------------------------------------ 1. units in tables
def test_item1_table_headers_keep_their_units(run):
    """rich read ``[kN/m]`` in a header as markup and printed ``thrust``; the units must be
    in the rendered text of every table."""
    r = run("compare")
    assert r.exit_code == 0, r.stderr
    for h in ("thrust [kN/m]", "horizontal [kN/m]", "slip angle [deg]", "φ [deg]", "[ms]"):
        assert h in r.stdout, (h, r.stdout)
    r = run("sweep", "--vary", "backfill.width=4,8")
    assert r.exit_code == 0, r.stderr
    assert "backfill.width [m]" in r.stdout and "thrust [kN/m]" in r.stdout
    r = run("curve", "--points", "3")
    assert "displacement [m]" in r.stdout and "friction_angle [deg]" in r.stdout


def test_item1_sweep_and_curve_json_state_units(run):
    d = json.loads(run("sweep", "--vary", "backfill.width=4,8", "--json").stdout)
    assert d["units"]["backfill.width"] == "m" and d["units"]["thrust"] == "kN/m"
    d = json.loads(run("curve", "--points", "3", "--json").stdout)
    assert d["units"]["displacement"] == "m" and d["units"]["friction_angle"] == "deg"


# ------------------------------------------------------------------ 3. sweep keys
@pytest.mark.parametrize(
    "args",
    [
        ["--vary", "mode=1,2"],
        ["--vary", "soil=1,2"],
        ["--vary", "wall=1"],
        ["--vary", "backfill.width=4,6", "--vary", "backfill.width=8,10"],
        ["--vary", "backfill.width="],
        ["--vary", "=1,2"],
    ],
)
def test_item3_sweep_refuses_keys_it_would_ignore(run, args):
    """``mode``, a table or the same key twice printed the base scene on every row."""
    r = run("sweep", *args)
    assert r.exit_code == 2, r.stdout
    assert r.stdout == ""
    one_error_line(r.stderr)


def test_item3_peak_displacement_varies_on_a_ratio_scene():
    """``--vary soil.softening.peak_displacement`` on a scene with peak_displacement_ratio
    was ignored (the ratio won): each row must be the scene with that Sp."""
    s = ep.default_scene().with_values({"wall.displacement": 0.5})  # past the peak
    sps = [0.1, 0.2, 0.4]
    cols = ep.sweep(s, "narrow-wedge", {"soil.softening.peak_displacement": sps})
    for i, sp in enumerate(sps):
        soft = {"residual_friction_angle": 20.0, "kappa": 300.0, "peak_displacement": sp}
        one = s.model_copy(update={"soil": {**s.soil.model_dump(), "softening": soft}})
        assert cols["thrust"][i] == pytest.approx(ep.solve(one, "narrow-wedge").thrust, rel=1e-13)
    assert len(set(cols["thrust"].tolist())) == 3


# ------------------------------------------------------------------ 4. exact
def test_item4_an_explicit_mechanism_says_it_is_approximate(run):
    """``solve -m coulomb`` on the paper scene (B = 4 m < 20.17 m) gave 2950 kN/m with no
    word that the fixed wall cuts the wedge."""
    d = json.loads(run("solve", PAPER, "-m", "coulomb", "--json").stdout)
    assert d["exact"] is False and "critical width 20.17" in d["exact_reason"]
    table = run("solve", PAPER, "-m", "coulomb").stdout
    assert "approximate here:" in table and "│ no " in table
    row = next(
        csv.DictReader(io.StringIO(run("solve", PAPER, "-m", "coulomb", "-f", "csv").stdout))
    )
    assert row["exact"] == "false" and "critical width" in row["exact_reason"]
    d = json.loads(run("solve", PAPER, "-m", "narrow-wedge", "--json").stdout)
    assert d["exact"] is True
    comp = json.loads(run("compare", "--json").stdout)
    exact = {x["mechanism"]: x["exact"] for x in comp["results"]}
    assert exact["narrow-wedge"] is True and exact["coulomb"] is False


def test_item4_active_coulomb_is_not_exact_in_a_narrow_backfill():
    """Active, B = 2 m inside the critical width 4.72 m: auto called Coulomb exact.

    (Since issue 14 the narrow wedge treats active pressure, so auto picks it, exact.)"""
    s = ep.default_scene().with_values({"mode": "active", "backfill.width": 2.0})
    r = ep.solve(s, "coulomb")
    assert r.exact is False and "critical width 4.719" in r.exact_reason
    auto = ep.solve(s)
    assert auto.mechanism == "narrow-wedge" and auto.exact is True
    assert auto.thrust < r.thrust  # the fixed wall carries part of the weight
    # beyond the critical width the fixed wall does not matter: exact
    assert ep.solve(s.with_values({"backfill.width": 5.0}), "coulomb").exact is True


def test_item4_a_plugin_mechanism_reports_exactness_without_code_of_its_own():
    class Approx(FailureMechanism):
        name = "approx"
        modes = ("passive",)
        cost = 0

        def applies(self, scene):  # type: ignore[no-untyped-def]
            return Applicability.yes("ignores everything", exact=False)

        def solve(self, scene):  # type: ignore[no-untyped-def]
            return ep.solve(scene, "coulomb").__class__(
                **{**_fields(ep.solve(scene, "coulomb")), "mechanism": "approx"}
            )

    h = _host(Approx)
    r = ep.solve(ep.default_scene(), "approx", host=h)
    assert r.exact is False and r.exact_reason == "ignores everything"


_EXACT_SCENES = [
    {},  # the paper's passive narrow scene
    {"wall.friction_angle": 20.0, "backfill.width": None},  # rough, semi-infinite
    {"wall.friction_angle": 5.0, "backfill.width": 100.0},  # beyond the critical width
    {"mode": "active", "backfill.width": 2.0},
    {"mode": "active", "backfill.width": None, "wall.friction_angle": 0.0},
    {"mode": "active", "soil.cohesion": 5.0, "wall.adhesion": 2.0},
    {"mode": "at-rest", "backfill.width": 1.0},
]


@pytest.mark.parametrize("values", _EXACT_SCENES, ids=str)
def test_item4_every_registered_mechanism_reports_exact_through_the_host(values, run, tmp_path):
    """Every mechanism main added since (log-spiral, arching, the active and cohesive
    narrow wedge) reports ``exact`` and its reason without code of its own: the host's
    ``applies()`` answer, in solve, compare, CSV and JSON alike."""
    h = PluginHost()
    s = ep.default_scene().with_values(values)
    comp = ep.compare(s, host=h)
    assert comp.results
    for r in comp.results:
        ok = h.mechanism(r.mechanism).applies(s)
        assert (r.exact, r.exact_reason) == (ok.exact, ok.reason), r.mechanism
        one = ep.solve(s, r.mechanism, host=h)
        assert (one.exact, one.exact_reason) == (ok.exact, ok.reason), r.mechanism
        assert one.to_dict()["exact"] is ok.exact
        assert ("approximate here: " + ok.reason in r.notes) is (not ok.exact)  # compare's
    want = {r.mechanism: (r.exact, r.exact_reason) for r in comp.results}
    scene = tmp_path / "s.json"
    scene.write_text(json.dumps(s.model_dump(mode="json")))
    d = json.loads(run("compare", scene, "--json").stdout)
    assert {x["mechanism"]: (x["exact"], x["exact_reason"]) for x in d["results"]} == want
    rows = csv.DictReader(io.StringIO(run("compare", scene, "-f", "csv").stdout))
    got = {r["mechanism"]: (r["exact"] == "true", r["exact_reason"]) for r in rows}
    assert got == want
    if s.mode == "passive" and s.wall.friction_angle > s.soil.friction_angle / 3:
        # planar wedges (Coulomb, Mononobe–Okabe at kh = kv = 0) overestimate passive
        # resistance behind a rough wall; only the curved surfaces are exact
        planar = {"coulomb", "mononobe-okabe"} & set(want)
        assert planar and not any(want[m][0] for m in planar)


def _fields(r: Result) -> dict[str, object]:
    return {k: getattr(r, k) for k in r.__dataclass_fields__}


def _host(*mechs: type[FailureMechanism]) -> PluginHost:
    from earthpressure.plugins import classical, narrow_wedge

    mod = types.ModuleType("toy_plugin")

    @hookimpl
    def ep_register_mechanisms(register):  # type: ignore[no-untyped-def]
        for m in mechs:
            register(m)

    mod.ep_register_mechanisms = ep_register_mechanisms  # type: ignore[attr-defined]
    plugins = [("classical", classical), ("narrow-wedge", narrow_wedge), ("toy", mod)]
    return PluginHost(load_entrypoints=False, plugins=plugins, disabled=[])


# ------------------------------------------------------------------ 5. no NaN or inf
@pytest.mark.parametrize(
    ("setting", "field"),
    [
        ("backfill.surcharge=inf", "backfill.surcharge"),
        ("backfill.surcharge=1e308", "backfill.surcharge"),
        ("soil.cohesion=inf", "soil.cohesion"),
        ("soil.cohesion=1e308", "soil.cohesion"),
        ("wall.height=1e-320", "wall.height"),
        ("wall.height=true", "wall.height"),
        ("wall.displacement=inf", "wall.displacement"),
        ("soil.unit_weight=1e-320", "soil.unit_weight"),
        ("backfill.width=1e-320", "backfill.width"),
        ("soil.softening.kappa=false", "soil.softening.kappa"),
        ("soil.friction_angle=nan", "soil.friction_angle"),
    ],
)
def test_item5_values_that_gave_nan_inf_or_a_crash_are_refused(run, setting, field):
    """They gave thrust −inf or NaN (exit 0), a ZeroDivisionError, or (booleans) a 1 m wall."""
    r = run("solve", PAPER, "--set", setting, "--json")
    assert r.exit_code == 2, r.stdout
    assert f"{field} = " in one_error_line(r.stderr)


_CORNERS = [
    (mode, H, g, phi, q, c, B)
    for mode in ("active", "passive", "at-rest")
    for H in (1e-3, 1e6)
    for g in (1e-3, 1e3)
    for phi in (1e-3, 89.5)
    for q in (0.0, 1e6)
    for c in (0.0, 1e6)
    for B in (None, 1e-6, 1e9)
]


def test_item5_every_result_is_finite_at_the_corners_of_the_schema():
    """The bounds of the schema are what the mechanisms compute in: at every corner of the
    domain each applicable mechanism returns finite numbers (``ep.solve`` refuses a
    non-finite result as a failure). Every registered mechanism: the log-spiral, arching
    and the active and cohesive narrow wedge of main too, with adhesion c_w = c/2."""
    host = PluginHost()
    for mode, H, g, phi, q, c, B in _CORNERS:
        data = {
            "mode": mode,
            "wall": {
                "height": H,
                "friction_angle": phi / 3,
                "displacement": 0.1 * H,
                "adhesion": c / 2,
            },
            "soil": {"unit_weight": g, "friction_angle": phi, "cohesion": c},
            "backfill": {"surcharge": q, **({} if B is None else {"width": B})},
        }
        s = ep.Scene.model_validate(data)
        comp = ep.compare(s, host=host)
        assert comp.failed == [], (data, comp.failed)
        for r in comp.results:
            assert r.non_finite() is None, (data, r.mechanism)


# ------------------------------------------------------------------ 6. model_copy
def test_item6_model_copy_validates():
    """``Scene.model_copy(update=...)`` skipped validation: a −5 m wall was solved."""
    s = ep.default_scene()
    with pytest.raises(ValueError, match="height"):
        s.model_copy(update={"wall": {**s.wall.model_dump(), "height": -5.0}})
    with pytest.raises(ValueError, match="height"):
        s.wall.model_copy(update={"height": -5.0})
    with pytest.raises(ValueError, match="friction_angle"):  # cross-field rules too
        s.model_copy(update={"soil": {**s.soil.model_dump(), "friction_angle": 5.0}})
    assert s.model_copy(update={"mode": "active"}).mode == "active"


# ------------------------------------------------------------------ 13. plugin faults
class _NotAResult(FailureMechanism):
    name = "not-a-result"
    modes = ("active", "passive")

    def applies(self, scene):  # type: ignore[no-untyped-def]
        return Applicability.yes()

    def solve(self, scene):  # type: ignore[no-untyped-def]
        return {"thrust": 1.0}


class _NaN(FailureMechanism):
    name = "nan-thrust"
    modes = ("active", "passive")

    def applies(self, scene):  # type: ignore[no-untyped-def]
        return Applicability.yes()

    def solve(self, scene):  # type: ignore[no-untyped-def]
        r = ep.solve(scene, "coulomb")
        return Result(**{**_fields(r), "mechanism": self.name, "thrust": math.nan})


class _CrashInApplies(FailureMechanism):
    name = "crash-applies"
    modes = ("active", "passive")
    cost = 0  # ranked first: auto must skip it

    def applies(self, scene):  # type: ignore[no-untyped-def]
        raise ZeroDivisionError("applies kaboom")

    def solve(self, scene):  # type: ignore[no-untyped-def]
        raise AssertionError


@pytest.fixture
def faulty_host(monkeypatch):  # type: ignore[no-untyped-def]
    from earthpressure import api

    h = _host(_NotAResult, _NaN, _CrashInApplies)
    monkeypatch.setattr(api, "default_host", lambda: h)
    return h


def test_item13_bad_results_are_that_mechanisms_failure(run, faulty_host):
    """A mechanism returning a non-Result or NaN aborted ``compare`` or became an internal
    error with ``--json``; ``compare -f csv`` with a crashing mechanism printed nothing."""
    r = run("compare", "--json")
    assert r.exit_code == 1
    d = json.loads(r.stdout)
    failed = {x["mechanism"]: x["reason"] for x in d["failed"]}
    assert "not a Result" in failed["not-a-result"]
    assert "non-finite" in failed["nan-thrust"] and "thrust = nan" in failed["nan-thrust"]
    assert "applies() raised ZeroDivisionError" in failed["crash-applies"]
    assert {"coulomb", "narrow-wedge"} <= {x["mechanism"] for x in d["results"]}
    r = run("compare", "-f", "csv")
    assert r.exit_code == 1
    rows = list(csv.DictReader(io.StringIO(r.stdout)))
    assert "narrow-wedge" in [x["mechanism"] for x in rows]
    for m in ("not-a-result", "nan-thrust"):
        r = run("solve", PAPER, "-m", m, "--json")
        assert r.exit_code == 1 and r.stdout == ""
        assert m in one_error_line(r.stderr)


def test_item13_auto_skips_a_mechanism_that_crashes_in_applies(faulty_host):
    with pytest.warns(ep.errors.PluginFaultWarning, match="crash-applies"):
        r = ep.solve(ep.default_scene())
    assert r.mechanism == "narrow-wedge"
    with pytest.raises(MechanismFailedError, match="applies"):
        ep.solve(ep.default_scene(), "crash-applies")


def _plugin_dist(tmp_path: Path, name: str, module_text: str, entry: str) -> Path:
    """A third-party distribution on disk: ``module_text`` as ``<name>.py`` and a
    dist-info whose entry point is ``entry``."""
    site = tmp_path / "site"
    site.mkdir(exist_ok=True)
    (site / f"{name}.py").write_text(module_text, encoding="utf-8")
    info = site / f"{name}-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(f"[earthpressure]\n{entry}\n")
    return site


BROKEN_PLUGINS = {
    "typo_hook": (
        "from earthpressure import hookimpl\n"
        "@hookimpl\ndef ep_register_mechanism(register):\n    pass\n",
        "typo = typo_hook",
    ),
    "exits_at_import": ("import sys\nsys.exit(3)\n", "exits = exits_at_import"),
    "base_exception": (
        "class Boom(BaseException):\n    pass\nraise Boom('at import')\n",
        "boom = base_exception",
    ),
    "missing_command": (
        "from earthpressure import hookimpl\n"
        "@hookimpl\ndef ep_register_commands(register):\n"
        "    register('no_such_module_xyz:app', name='broken', help='a broken command')\n",
        "cmd = missing_command",
    ),
}


@pytest.mark.parametrize("plugin", sorted(BROKEN_PLUGINS))
def test_item13_a_broken_plugin_does_not_break_the_cli(tmp_path, plugin):
    """An unknown hook name failed solve, compare and plugins; sys.exit() or a
    BaseException at import ended the CLI; a command naming a missing module printed a
    69-line traceback on ``earthpressure -h``."""
    text, entry = BROKEN_PLUGINS[plugin]
    site = _plugin_dist(tmp_path, plugin, text, entry)
    env = {"PYTHONPATH": os.pathsep.join([str(site), *sys.path])}
    for args in (["solve", str(PAPER), "--json"], ["compare", "--json"], ["plugins", "--json"]):
        p = _cli(*args, env=env)
        assert p.returncode == 0, (args, p.stderr)
        json.loads(p.stdout)
        assert "Traceback" not in p.stderr
    p = _cli("-h", env=env)
    assert p.returncode == 0 and "Traceback" not in p.stderr, p.stderr
    assert len(p.stderr.strip().splitlines()) <= 1, p.stderr  # at most one warning
    if plugin == "missing_command":
        assert "broken" in p.stderr and "no_such_module_xyz" in p.stderr
        p = _cli("broken", env=env)
        assert p.returncode == 1
        assert "no_such_module_xyz" in one_error_line(_errors_only(p.stderr))
    else:
        assert plugin in _cli("plugins", "--json", env=env).stdout  # in "warnings"


def _errors_only(stderr: str) -> str:
    return "\n".join(ln for ln in stderr.splitlines() if not ln.startswith("warning:"))


# ------------------------------------------------------------------ 15. size limits
@pytest.mark.parametrize(
    "args",
    [
        ["sweep", "--vary", "soil.friction_angle=1:12:1000000000"],
        ["sweep", "--vary", "backfill.width=1:12:10000", "--vary", "wall.height=1:8:10000"],
        ["curve", "--points", "1000000000"],
    ],
)
def test_item15_huge_sweeps_are_refused_before_allocating(run, args):
    r = run(*args)
    assert r.exit_code == 2
    assert "10000000" in one_error_line(r.stderr)


def test_item15_library_bounds():
    with pytest.raises(InvalidInputError, match="at most"):
        ep.sweep(
            ep.default_scene(), vary={"backfill.width": np.ones(4000), "wall.height": np.ones(4000)}
        )
    with pytest.raises(InvalidInputError, match="points"):
        ep.curve(ep.default_scene(), points=10**9)


# ------------------------------------------------------------------ 17. siblings agree
def test_item17_critical_angle_refuses_what_kp_refuses():
    """90.0003° was returned for φ = δ = 89.9999° where coulomb_kp refuses the wedge."""
    with pytest.raises(InvalidInputError):
        coefficients.coulomb_kp(89.9999, 89.9999)
    with pytest.raises(InvalidInputError, match="coulomb_critical_angle"):
        coefficients.coulomb_critical_angle(89.9999, 89.9999, passive=True)
    with pytest.raises(InvalidInputError, match="coulomb_critical_angle"):
        coefficients.coulomb_critical_angle(30.0, 0.0, beta=31.0, passive=False)
    # on the common domain the angle is the plane of the wedge Kp and Ka come from
    assert 0 < float(coefficients.coulomb_critical_angle(30, 10, passive=True)) < 90


@pytest.mark.parametrize(
    "call",
    [
        lambda: friction_angle_from_stresses(0.0, 0.0),
        lambda: friction_angle_from_stresses(-100.0, 50.0),
        lambda: friction_angle_from_stresses(100.0, -50.0),
        lambda: friction_angle_at_strain(30.0, 20.0, -1.0, 0.1),
        lambda: friction_angle_at_strain(30.0, 35.0, 10.0, 0.1),
        lambda: friction_angle_at_strain(30.0, 20.0, 10.0, math.nan),
        lambda: calibration.mobilised_friction_angle(0.0, 0.0),
        lambda: calibration.softened_friction_angle(0.1, 30.0, 35.0, 10.0, 0.0),
    ],
)
@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # the deprecated aliases warn
def test_item17_friction_functions_refuse_their_invalid_domain(call):
    """calibration.mobilised_friction_angle and softened_friction_angle (and the functions
    they call) accepted (0, 0), negative stresses, κ < 0 and φr > φp."""
    with pytest.raises(InvalidInputError):
        call()


# ------------------------------------------------------------------ 18. error format
def test_item18_usage_errors_are_one_line(run):
    """click printed three lines (usage, hint, error)."""
    for args in (["solve", "--bogus"], ["solve"], ["sweep", "--format", "xml"], ["nope"]):
        r = run(*args)
        assert r.exit_code == 2, args
        assert "-h" in one_error_line(r.stderr)


@pytest.mark.parametrize("name", ["plots_dir", "x.jpg", "missing/x.png"])
def test_item18_bad_plot_paths_are_refused_before_solving(run, tmp_path, name):
    """--plot into a directory or with an unsupported extension was an internal error
    naming a temporary file."""
    target = tmp_path / name
    if name == "plots_dir":
        target.mkdir()
    for cmd in (["compare"], ["sweep", "--vary", "backfill.width=4,8"], ["curve"]):
        r = run(*cmd, "--plot", target)
        assert r.exit_code == 2, (cmd, r.stderr)
        assert "--plot" in one_error_line(r.stderr) and ".tmp" not in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == (
        ["plots_dir"] if name == "plots_dir" else []
    )


def test_item18_plots_are_written_in_the_format_of_their_name(run, tmp_path):
    pytest.importorskip("matplotlib")
    for ext, magic in (("png", b"\x89PNG"), ("pdf", b"%PDF"), ("svg", b"<?xml")):
        target = tmp_path / f"p.{ext}"
        r = run("compare", "--plot", target)
        assert r.exit_code == 0, r.stderr
        assert target.read_bytes().startswith(magic)


@pytest.mark.parametrize(
    ("size", "words"), [(500_000, "500000 characters"), (10_000_000, "larger than")]
)
def test_item18_a_huge_string_is_not_echoed(run, tmp_path, size, words):
    """A 100 MB string in a scene was echoed in full in the error."""
    scene = tmp_path / "s.json"
    data = json.loads(json.dumps(ep.core.models.PAPER_BASE_SCENE))
    data["wall"]["height"] = "x" * size
    scene.write_text(json.dumps(data))
    r = run("solve", scene)
    assert r.exit_code == 2
    line = one_error_line(r.stderr)
    assert len(line) < 400 and words in line


def _paper_json_with(extra: str) -> str:
    import tomllib

    return json.dumps(tomllib.loads(PAPER.read_text()))[:-1] + extra + "}"


@pytest.mark.parametrize(
    ("suffix", "text", "words"),
    [
        (".json", '{"mode": "passive", "wall": {"height": ' + "1" * 5000 + "}}", "5000 digits"),
        (".toml", 'mode = "passive"\n[wall]\nheight = ' + "1" * 5000 + "\n", "5000 digits"),
        (".json", "[" * 100_000 + "]" * 100_000, "nested too deeply"),
        # a whole valid scene with a key twice: the last one won (an active solve, exit 0)
        (".json", _paper_json_with(', "mode": "active"'), "key 'mode' is given twice"),
        (".toml", b"\xff\xfe not utf-8".decode("latin-1"), "not UTF-8"),
    ],
)
def test_item18_unreadable_scenes_are_exit_2(run, tmp_path, suffix, text, words):
    """5,000-digit numbers and deep nesting were internal errors; JSON duplicate keys
    passed (the last one won)."""
    scene = tmp_path / f"s{suffix}"
    scene.write_bytes(text.encode("latin-1") if "not utf-8" in text else text.encode())
    r = run("solve", scene)
    assert r.exit_code == 2, r.stderr
    assert words in one_error_line(r.stderr)


def test_item18_a_bom_is_accepted_in_scenes_as_in_curves(run, tmp_path):
    scene = tmp_path / "bom.toml"
    scene.write_bytes(b"\xef\xbb\xbf" + PAPER.read_bytes())
    r = run("solve", scene, "--json")
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["thrust"] == pytest.approx(ep.solve(ep.load_scene(PAPER)).thrust)


def test_item18_compare_takes_one_name():
    """``compare(scene, "coulomb")`` iterated the string ('c', 'o', ...)."""
    comp = ep.compare(ep.default_scene(), "coulomb")
    assert [r.mechanism for r in comp.results] == ["coulomb"]


def test_item18_regime_is_a_name_everywhere():
    """``regime`` was a str in solve, an int in sweep and a float in curve."""
    s = ep.default_scene()
    assert ep.solve(s, "narrow-wedge").details["regime"] == "trapezoid"
    cols = ep.sweep(s, "narrow-wedge", {"backfill.width": [4.0, 100.0]})
    assert cols["regime"].tolist() == ["trapezoid", "triangle"]
    assert set(ep.curve(s, points=5)["regime"].tolist()) == {"trapezoid"}


def test_item18_log_spiral_regime_is_its_name_in_sweeps_too():
    """The sibling in issue 15's log-spiral: "fixed-wall" in solve, 1 in sweep."""
    s = ep.default_scene().with_values({"wall.friction_angle": 20.0})
    widths = [1.0, 100.0]
    names = [
        ep.solve(s.with_values({"backfill.width": b}), "log-spiral").details["regime"]
        for b in widths
    ]
    assert names == ["fixed-wall", "rankine-zone"]
    cols = ep.sweep(s, "log-spiral", {"backfill.width": widths})
    assert cols["regime"].tolist() == names


# ------------------------------------------------------------------ 19. calibrate --write-scene
SCENE_WITH_COMMENTS = """\
# my wall, checked by J. Doe
mode = "passive"

[wall]
height = 8.0          # H
friction_angle = 11.0

[soil]
unit_weight = 18.5
friction_angle = 40.0

[soil.softening]
kappa = 1.0
residual_friction_angle = 20.0
peak_displacement = 0.2   # measured

[backfill]
width = 4.0
"""


def _curve(tmp_path: Path, kappa_noise: float = 0.3) -> Path:
    from tests.test_calibration import synthetic

    e, s1, s3 = synthetic(noise=kappa_noise, seed=1)
    path = tmp_path / "curve.csv"
    rows = "\n".join(
        f"{float(a)!r},{float(b)!r},{float(c)!r}" for a, b, c in zip(e, s1, s3, strict=True)
    )
    path.write_text("axial_strain,sigma1,sigma3\n" + rows + "\n")
    return path


def test_item19_write_scene_keeps_comments_order_and_symlinks(run, tmp_path):
    """--write-scene through a symlink replaced the link; it dropped the comments and the
    order of the keys."""
    real = tmp_path / "real.toml"
    real.write_text(SCENE_WITH_COMMENTS)
    link = tmp_path / "link.toml"
    link.symlink_to(real)
    r = run("calibrate", _curve(tmp_path), "--json", "--write-scene", link)
    assert r.exit_code == 0, r.stderr
    assert link.is_symlink() and link.resolve() == real.resolve()
    text = real.read_text()
    for kept in ("# my wall, checked by J. Doe", "# H", "peak_displacement = 0.2   # measured"):
        assert kept in text
    keys = [ln.split("=")[0].strip() for ln in text.splitlines() if "=" in ln]
    assert keys.index("kappa") < keys.index("residual_friction_angle")  # order kept
    fit = json.loads(r.stdout)
    assert ep.load_scene(link).soil.softening.kappa == fit["kappa"]


def test_item19_warns_when_the_uncertainty_exceeds_the_value(tmp_path):
    from earthpressure.calibration import CalibrationResult
    from earthpressure.cli.calibrate import update_scene_softening

    scene = tmp_path / "s.toml"
    scene.write_text(SCENE_WITH_COMMENTS)
    res = CalibrationResult(
        40.0, 0.1, 30.0, 0.2, 0.03, 0.001, 300.0, 450.0, 0.1, 0.1, 100, 60, 5, True
    )
    _, notes = update_scene_softening(scene, res)
    assert any(n.startswith("warning: kappa = 300 ± 450") for n in notes), notes


def test_sweep_products_in_their_grid_shape():
    """The library returns a product sweep in the shape of its grid on request."""
    s = ep.default_scene()
    widths, heights = [3.0, 4.0, 6.0], [6.0, 8.0]
    flat = ep.sweep(s, "narrow-wedge", {"backfill.width": widths, "wall.height": heights})
    g = ep.sweep(s, "narrow-wedge", {"backfill.width": widths, "wall.height": heights}, grid=True)
    assert g["thrust"].shape == (3, 2) and g["regime"].shape == (3, 2)
    assert np.array_equal(g["thrust"].reshape(-1), flat["thrust"])
    assert g["backfill.width"][:, 0].tolist() == widths
    assert g["thrust"][1, 1] == ep.solve(s.with_values({"wall.height": 8.0}), "narrow-wedge").thrust
    with pytest.raises(InvalidInputError, match="grid"):
        ep.sweep(s, vary={"backfill.width": widths}, product=False, grid=True)


# ---- the library's arguments by type (a design code's call with the wrong types)
@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda s: ep.solve({"mode": "passive"}), "scene"),
        (lambda s: ep.solve(None), "scene"),
        (lambda s: ep.solve(s, 3), "mechanism"),
        (lambda s: ep.sweep(s, {"backfill.width": [1.0]}), "mechanism"),  # vary passed as name
        (lambda s: ep.compare(s, 3), "mechanisms"),
        (lambda s: ep.compare(s, ["coulomb", 3]), "mechanisms"),
        (lambda s: ep.curve(s, [0.1], mechanism=5), "mechanism"),
        (lambda s: ep.choose_mechanism({"mode": "passive"}), "scene"),
        (lambda s: ep.sweep(s, vary={"soil.friction_angle": ["a"]}), "soil.friction_angle"),
        (lambda s: ep.sweep(s, vary={"soil.friction_angle": [True, 30.0]}), "soil.friction_angle"),
        (lambda s: ep.sweep(s, vary={"wall.height": np.array([True])}), "wall.height"),
        (lambda s: ep.sweep(s, vary={"mode": ["active"]}), "vary"),
    ],
)
def test_wrong_argument_types_are_the_callers_error(call, field):
    """A dict for the scene, a number for a mechanism's name, a string or a boolean in a
    varied column: an InvalidInputError naming the argument, before any plugin runs (they
    were a TypeError 'unhashable type', 'int' object is not iterable, every mechanism
    reported as failed with a PluginFaultWarning, a bare ValueError, or True taken as 1°)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no plugin may be blamed
        with pytest.raises(InvalidInputError) as exc:
            call(ep.default_scene())
    assert exc.value.field == field, str(exc.value)
