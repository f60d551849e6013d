"""The ``earthpressure`` command line: ``CliRunner`` on ``build_app()`` and real subprocesses.

Contract (issue 2): JSON on stdout only; exit 0 success, 1 a mechanism failed,
2 bad usage or a bad scene; errors as one line on stderr, no traceback unless
``--verbose``.
"""

from __future__ import annotations

import csv
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

import earthpressure as ep
from earthpressure.cli import build_app
from earthpressure.core.models import PAPER_BASE_SCENE

RESULT_KEYS = {
    "schema",
    "mechanism",
    "mode",
    "thrust",
    "horizontal_thrust",
    "vertical_thrust",
    "coefficient",
    "slip_angle",
    "friction_angle",
    "application_height",
    "notes",
    "details",
    "elapsed",
    "exact",
    "exact_reason",
    "units",
    "pressure",
}

WALL = """\
mode = "active"
[wall]
height = 6.0
friction_angle = 0.0
[soil]
unit_weight = 18.0
friction_angle = 30.0
cohesion = 10.0
[backfill]
surcharge = 5.0
"""


@pytest.fixture(scope="module")
def app():  # type: ignore[no-untyped-def]
    return build_app()


@pytest.fixture
def run(app):  # type: ignore[no-untyped-def]
    runner = CliRunner()

    def _run(*args: str):  # type: ignore[no-untyped-def]
        return runner.invoke(app, list(args), prog_name="earthpressure")

    return _run


@pytest.fixture
def wall(tmp_path: Path) -> Path:
    p = tmp_path / "wall.toml"
    p.write_text(WALL, encoding="utf-8")
    return p


def _cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    # The DEM plugin is not needed by any of these commands; disabling it keeps stderr
    # free of its (unrelated) load warnings so that "one line" can be checked exactly.
    env = {**os.environ, "EARTHPRESSURE_DISABLE_PLUGINS": "dem-numba"}
    return subprocess.run(
        [sys.executable, "-m", "earthpressure", *args],
        capture_output=True,
        text=True,
        check=False,
        cwd=cwd,
        env=env,
        timeout=60,
    )


def _error_line(stderr: str) -> str:
    assert "Traceback" not in stderr
    errors = [ln for ln in stderr.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1, stderr
    return errors[0]


# --------------------------------------------------------------------------- solve
def test_solve_json_keys_and_values(run, wall):
    r = run("solve", str(wall), "--json")
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d) == RESULT_KEYS
    assert d["mechanism"] == "rankine" and d["mode"] == "active"
    expected = ep.solve(ep.load_scene(wall), "rankine")
    assert d["thrust"] == pytest.approx(expected.thrust, rel=1e-15)
    assert d["details"]["tension_crack_depth"] == pytest.approx(
        expected.details["tension_crack_depth"]
    )
    assert r.stderr == ""


def test_solve_format_json_equals_json_flag(run, wall):
    a = json.loads(run("solve", str(wall), "--format", "json").stdout)
    b = json.loads(run("solve", str(wall), "--json").stdout)
    a.pop("elapsed"), b.pop("elapsed")
    assert a == b


def test_solve_set_overrides(run, wall):
    r = run(
        "solve",
        str(wall),
        "--set",
        "soil.cohesion=0",
        "--set",
        "backfill.surcharge=0",
        "-m",
        "coulomb",
        "--json",
    )
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["mechanism"] == "coulomb"
    assert d["coefficient"] == pytest.approx(1 / 3, rel=1e-14)
    # a new key, created by --set
    r = run("solve", str(wall), "--set", "backfill.slope=10", "--json")
    assert json.loads(r.stdout)["vertical_thrust"] > 0


def test_solve_csv_parses(run, wall):
    r = run("solve", str(wall), "--format", "csv")
    assert r.exit_code == 0, r.stderr
    rows = list(csv.DictReader(io.StringIO(r.stdout)))
    assert len(rows) == 1
    row = rows[0]
    assert row["mechanism"] == "rankine" and row["mode"] == "active"
    assert float(row["thrust"]) == pytest.approx(ep.solve(ep.load_scene(wall)).thrust)
    assert row["slip_angle"] == "60.0"


def test_solve_table(run, wall):
    r = run("solve", str(wall))
    assert r.exit_code == 0
    assert "rankine" in r.stdout and "tension_crack_depth" in r.stdout


@pytest.mark.parametrize(
    ("setting", "field", "value", "valid"),
    [
        ("soil.friction_angle=95", "soil.friction_angle", "95.0", "0 < φ < 90"),
        ("wall.height=-1", "wall.height", "-1.0", "1e-3 <= H <= 1e6"),
        ("soil.cohesion=-3", "soil.cohesion", "-3.0", "0 <= c <= 1e6"),
        ("backfill.surcharge=abc", "backfill.surcharge", "'abc'", "0 <= q <= 1e6"),
    ],
)
def test_bad_value_exit_2_one_line(run, wall, setting, field, value, valid):
    r = run("solve", str(wall), "--set", setting)
    assert r.exit_code == 2
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    line = lines[0]
    assert line.startswith("error:")
    assert f"{field} = {value}" in line
    assert valid in line


def test_bad_cross_field_value(run, wall):
    r = run("solve", str(wall), "--set", "wall.friction_angle=40")
    assert r.exit_code == 2
    line = _error_line(r.stderr)
    assert "wall.friction_angle = 40" in line and "φ" in line


def test_unknown_key_rejected(run, wall):
    r = run("solve", str(wall), "--set", "wall.heigth=3")
    assert r.exit_code == 2
    assert "wall.heigth" in _error_line(r.stderr)


def test_set_without_equals_is_usage_error(run, wall):
    r = run("solve", str(wall), "--set", "wall.height")
    assert r.exit_code == 2
    assert "key.path=value" in _error_line(r.stderr)


def test_missing_file(run, tmp_path):
    r = run("solve", str(tmp_path / "nope.toml"))
    assert r.exit_code == 2
    assert "does not exist" in _error_line(r.stderr)


def test_bad_toml(run, tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('mode = "active"\n[wall\nheight = 1\n', encoding="utf-8")
    r = run("solve", str(p))
    assert r.exit_code == 2
    line = _error_line(r.stderr)
    assert "invalid TOML" in line and "line 2" in line


def test_bad_json(run, tmp_path):
    p = tmp_path / "bad.json"
    p.write_text('{"mode": "active",', encoding="utf-8")
    r = run("solve", str(p))
    assert r.exit_code == 2
    assert "invalid JSON" in _error_line(r.stderr)


def test_json_scene_file(run, tmp_path):
    p = tmp_path / "wall.json"
    p.write_text(
        json.dumps(
            {
                "mode": "at-rest",
                "wall": {"height": 4.0},
                "soil": {"unit_weight": 20.0, "friction_angle": 30.0},
            }
        )
    )
    r = run("solve", str(p), "--json")
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["thrust"] == pytest.approx(0.5 * 0.5 * 20 * 16)


def test_refusing_mechanism_exit_2(run, wall):
    r = run("solve", str(wall), "--mechanism", "coulomb")
    assert r.exit_code == 2
    assert r.stdout == ""
    line = _error_line(r.stderr)
    assert "coulomb" in line and "cohesionless" in line


def test_unknown_mechanism_is_usage_error(run, wall):
    # bad usage, exit 2 (was 1 before 3bbef42), with a suggestion
    r = run("solve", str(wall), "--mechanism", "rankinee")
    assert "did you mean 'rankine'" in _error_line(r.stderr)
    assert r.exit_code == 2


def test_bad_format_is_usage_error(run, wall):
    r = run("solve", str(wall), "--format", "xml")
    assert r.exit_code == 2


# --------------------------------------------------------------------------- compare
def test_compare_json_structure(run, wall):
    r = run("compare", str(wall), "--json", "--set", "soil.cohesion=0")
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    assert {"results", "skipped"} <= set(d)
    names = [x["mechanism"] for x in d["results"]]
    assert {"rankine", "coulomb"} <= set(names)
    for x in d["results"]:
        assert RESULT_KEYS - {"pressure"} <= set(x)
    for s in d["skipped"]:
        assert set(s) == {"mechanism", "reason"} and s["reason"]
    skipped = {s["mechanism"]: s["reason"] for s in d["skipped"]}
    assert "does not treat active" in skipped["at-rest"]


def test_compare_with_cohesion_skips_coulomb(run, wall):
    d = json.loads(run("compare", str(wall), "--json", "-m", "rankine", "-m", "coulomb").stdout)
    assert [x["mechanism"] for x in d["results"]] == ["rankine"]
    assert d["skipped"] == [
        {
            "mechanism": "coulomb",
            "reason": (
                "treats cohesionless soil only (cohesion > 0); use log-spiral (level "
                "ground, wall friction) or rankine for c–φ soil"
            ),
        }
    ]


def test_compare_without_scene_runs_the_paper_default(run):
    r = run("compare", "--json")
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    res = {x["mechanism"]: x for x in d["results"]}
    assert "narrow-wedge" in res and "coulomb" in res
    assert all(x["mode"] == "passive" for x in d["results"])
    expected = ep.compare(ep.default_scene(), ["narrow-wedge", "coulomb"])
    for e in expected.results:
        assert res[e.mechanism]["thrust"] == pytest.approx(e.thrust, rel=1e-12)
    # the paper's base case: H = 8, γ = 18.5, φ = 33, δ = 11 ⇒ Coulomb Kp
    kp = ep.coefficients.coulomb_kp(33.0, 11.0)
    assert res["coulomb"]["coefficient"] == pytest.approx(float(kp), rel=1e-12)
    assert PAPER_BASE_SCENE["backfill"]["width"] == 4.0


def test_compare_set_overrides_the_default(run):
    d = json.loads(run("compare", "--json", "--set", "backfill.width=none", "-m", "coulomb").stdout)
    assert d["results"][0]["notes"] == [
        "peak friction angle used; softening is treated by narrow-wedge"
    ]
    d2 = json.loads(run("compare", "--json", "--set", "wall.height=4", "-m", "coulomb").stdout)
    assert d2["results"][0]["thrust"] == pytest.approx(d["results"][0]["thrust"] / 4, rel=1e-12)


def test_compare_csv(run):
    r = run("compare", "--format", "csv", "-m", "coulomb", "-m", "narrow-wedge")
    assert r.exit_code == 0, r.stderr
    rows = list(csv.DictReader(io.StringIO(r.stdout)))
    assert [x["mechanism"] for x in rows] == ["coulomb", "narrow-wedge"]
    for x in rows:
        assert float(x["thrust"]) > 0


def test_compare_table_lists_skipped(run, wall):
    r = run("compare", str(wall))
    assert r.exit_code == 0
    assert "skipped coulomb: treats cohesionless" in r.stdout


# --------------------------------------------------------------------------- other commands
def test_plugins_json(run):
    r = run("plugins", "--json")
    assert r.exit_code == 0
    d = json.loads(r.stdout)
    assert set(d) == {"plugins", "warnings"}
    by = {(p["kind"], p["name"]): p for p in d["plugins"]}
    for name in ("rankine", "coulomb", "at-rest", "narrow-wedge"):
        p = by["mechanism", name]
        assert p["distribution"] == "earthpressure"
        assert p["title"]
    assert by["law", "mohr-coulomb"]["plugin"] == "classical"
    for p in d["plugins"]:
        assert set(p) == {
            "name",
            "kind",
            "title",
            "plugin",
            "distribution",
            "version",
            "available",
            "unavailable_reason",
        }
        assert p["available"] is True or p["kind"] == "dem-backend"  # only back-ends lack extras


def test_schema_is_json_schema(run):
    r = run("schema")
    assert r.exit_code == 0
    d = json.loads(r.stdout)
    assert d["type"] == "object"
    assert {"mode", "wall", "soil", "backfill"} <= set(d["properties"])
    assert d["additionalProperties"] is False
    assert set(d["required"]) == {"mode", "wall", "soil"}


def test_version(run):
    r = run("--version")
    assert r.exit_code == 0
    assert r.stdout.strip() == f"earthpressure {ep.__version__}"


@pytest.mark.parametrize(
    "cmd",
    [[], ["solve"], ["compare"], ["sweep"], ["curve"], ["plugins"], ["schema"], ["calibrate"]],
)
def test_short_help(run, cmd):
    r = run(*cmd, "-h")
    assert r.exit_code == 0
    assert r.stdout.startswith("Usage: earthpressure")
    assert "--help" in r.stdout


def test_no_args_shows_help(run):
    r = run()
    assert "Usage: earthpressure" in r.stdout + r.stderr
    assert "solve" in r.stdout + r.stderr


def test_verbose_gives_traceback(run, wall):
    r = run("--verbose", "solve", str(wall), "--set", "wall.height=-1")
    assert r.exit_code == 2
    assert "Traceback" in r.stderr


# --------------------------------------------------------------------------- subprocess
def test_subprocess_solve_json(wall):
    p = _cli("solve", str(wall), "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)  # stdout holds the JSON and nothing else
    assert set(d) == RESULT_KEYS
    assert d["mechanism"] == "rankine"


def test_subprocess_bad_value_one_line(wall):
    p = _cli("solve", str(wall), "--set", "soil.friction_angle=95")
    assert p.returncode == 2
    assert p.stdout == ""
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert "soil.friction_angle = 95.0" in lines[0] and "0 < φ < 90" in lines[0]


def test_subprocess_missing_file_and_refusal(wall, tmp_path):
    p = _cli("solve", str(tmp_path / "missing.toml"))
    assert p.returncode == 2
    assert len(p.stderr.strip().splitlines()) == 1 and "does not exist" in p.stderr
    p = _cli("solve", str(wall), "-m", "coulomb")
    assert p.returncode == 2
    assert len(p.stderr.strip().splitlines()) == 1 and "cohesionless" in p.stderr


def test_subprocess_compare_default_and_version():
    p = _cli("compare", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert any(r["mechanism"] == "narrow-wedge" for r in d["results"])
    p = _cli("--version")
    assert p.returncode == 0 and p.stdout.startswith("earthpressure ")


# --------------------------------------------------------------------------- crashing plugins
@pytest.fixture
def crashing_host(monkeypatch):  # type: ignore[no-untyped-def]
    """The library's default host replaced by built-ins + a mechanism whose solve crashes."""
    import types

    from earthpressure import api, hookimpl
    from earthpressure.core.interfaces import Applicability, FailureMechanism
    from earthpressure.core.manager import PluginHost
    from earthpressure.plugins import classical

    class Crash(FailureMechanism):
        name = "crash"
        title = "always crashes"
        modes = ("active", "passive")

        def applies(self, scene):  # type: ignore[no-untyped-def]
            return Applicability.yes()

        def solve(self, scene):  # type: ignore[no-untyped-def]
            raise RuntimeError("kaboom in solve")

    mod = types.ModuleType("crash_plugin")

    @hookimpl
    def ep_register_mechanisms(register):  # type: ignore[no-untyped-def]
        register(Crash)

    mod.ep_register_mechanisms = ep_register_mechanisms  # type: ignore[attr-defined]
    h = PluginHost(
        load_entrypoints=False, plugins=[("classical", classical), ("crash", mod)], disabled=[]
    )
    monkeypatch.setattr(api, "default_host", lambda: h)
    return h


def test_compare_reports_a_crashing_mechanism_and_exits_1(run, wall, crashing_host):
    r = run("compare", str(wall), "--json")
    assert r.exit_code == 1
    d = json.loads(r.stdout)  # the other results are still printed
    assert "rankine" in [x["mechanism"] for x in d["results"]]
    assert d["failed"] == [{"mechanism": "crash", "reason": "RuntimeError: kaboom in solve"}]
    r = run("compare", str(wall))
    assert r.exit_code == 1
    assert "FAILED crash: RuntimeError: kaboom in solve" in r.stderr


def test_solve_with_a_crashing_mechanism_is_one_line_exit_1(run, wall, crashing_host):
    r = run("solve", str(wall), "-m", "crash")
    assert r.exit_code == 1
    assert isinstance(r.exception, SystemExit)  # handled, not escaping
    line = _error_line(r.stderr)
    assert "crash" in line and "kaboom in solve" in line
