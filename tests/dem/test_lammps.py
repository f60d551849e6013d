"""The LAMMPS back-end beyond the engine contract: installation, refusals, MPI ranks,
the command line. Skipped, with the reason, when the ``lammps`` extra is not installed
(except the missing-extra messages, which are checked with it hidden)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from typer.testing import CliRunner

from earthpressure.dem.engine import ContactMaterial, EngineSetup
from earthpressure.errors import BackendUnavailableError, CapabilityError, InvalidInputError

HINT = "pip install 'earthpressure[lammps]'"


@pytest.fixture
def no_lammps(monkeypatch):
    import earthpressure.plugins.dem_lammps.backend as be

    monkeypatch.setattr(be, "missing_reason", lambda: f"the Python package 'lammps' is not "
                        f"installed: {HINT}")  # fmt: skip


def _two_disks(**mat):
    m = ContactMaterial(kn=1e7, ks=0.75e7, mu=0.5, density=2650.0, **mat)
    return EngineSetup(x=np.array([[0.0, 0.0], [0.05, 0.0]]), radius=np.array([0.01, 0.01]),
                       material=m)  # fmt: skip


# ---------------------------------------------------------------- installation
def test_missing_extra_is_reported_with_the_install_command(no_lammps):
    from earthpressure.plugins.dem_lammps.backend import LammpsDEMBackend

    be = LammpsDEMBackend()
    assert not be.available()
    assert HINT in be.available().reason
    with pytest.raises(BackendUnavailableError, match=r"earthpressure\[lammps\]"):
        be.create_engine(_two_disks())


def test_cli_backend_lammps_without_the_extra_exits_2(no_lammps):
    from earthpressure.cli import build_app

    args = ["dem", "biaxial", "--backend", "lammps", "--particles", "60"]
    r = CliRunner().invoke(build_app(), args, prog_name="earthpressure")
    assert r.exit_code == 2, r.output
    assert HINT in r.stderr
    assert "Traceback" not in r.stderr


def test_plugins_lists_lammps_unavailable_with_the_reason(no_lammps):
    import json

    from earthpressure.cli import build_app

    r = CliRunner().invoke(build_app(), ["plugins", "--json"], prog_name="earthpressure")
    assert r.exit_code == 0, r.output
    info = {p["name"]: p for p in json.loads(r.stdout)["plugins"]}
    assert info["lammps"]["available"] is False
    assert HINT in info["lammps"]["unavailable_reason"]
    assert info["numba"]["available"] is True
    r = CliRunner().invoke(build_app(), ["plugins"], prog_name="earthpressure")
    assert "unavailable" in r.stdout and "earthpressure[lammps]" in " ".join(r.stdout.split())


lammps = pytest.importorskip("lammps", reason="the lammps extra is not installed")


def test_libmpi_is_found_without_ld_library_path():
    """The mpich wheel's libmpi.so.12 is loaded from the environment (no LD_LIBRARY_PATH)."""
    from earthpressure.plugins.dem_lammps._lib import libmpi_path, load_lammps

    assert libmpi_path() is not None
    assert load_lammps().__name__ == "lammps"


# ---------------------------------------------------------------- refusals by name
@pytest.mark.parametrize(
    ("field", "value", "cap"),
    [("zeta_n", 0.1, "viscous-damping"), ("zeta_s", 0.1, "viscous-damping"),
     ("gamma_n", 800.0, "viscous-damping"), ("rolling_friction", 0.1, "rolling-resistance")],
)  # fmt: skip
def test_what_does_not_map_exactly_is_refused_by_name(field, value, cap):
    from earthpressure.plugins.dem_lammps.backend import LammpsDEMBackend

    with pytest.raises(CapabilityError, match=field) as ei:
        LammpsDEMBackend().create_engine(_two_disks(**{field: value}))
    assert ei.value.capability == cap


def test_biaxial_with_rolling_resistance_is_refused_before_running():
    from earthpressure.dem import BiaxialSpec, run_experiment

    with pytest.raises(CapabilityError, match="rolling"):
        run_experiment(BiaxialSpec(particles=60, rolling_friction=0.1), backend="lammps")


@pytest.mark.parametrize("ranks", [0, -1, "2", True, 10_000])
def test_bad_ranks_are_refused(ranks):
    from earthpressure.plugins.dem_lammps.backend import LammpsDEMBackend

    with pytest.raises(InvalidInputError, match="ranks"):
        LammpsDEMBackend().create_engine(_two_disks(), ranks=ranks)


def test_unknown_option_is_refused():
    from earthpressure.plugins.dem_lammps.backend import LammpsDEMBackend

    with pytest.raises(InvalidInputError, match="threads"):
        LammpsDEMBackend().create_engine(_two_disks(), threads=2)


def test_wall_friction_change_under_loaded_springs_is_refused():
    """LAMMPS re-creates a wall to change its friction, which would lose the springs."""
    from earthpressure.dem.engine import WallSpec
    from earthpressure.plugins.dem_lammps.engine import LammpsEngine

    r = 0.01
    m = ContactMaterial(kn=1e7, ks=0.75e7, mu=0.5, density=2650.0)
    floor = WallSpec("floor", (-1.0, 0.0), (1.0, 0.0), 5e7, 3e7, 0.5, normal=(0, 1))
    y0 = r - 2650.0 * math.pi * r * r * 9.81 / 5e7  # resting on the floor
    e = LammpsEngine.create(
        EngineSetup(x=np.array([[0.0, y0]]), radius=np.array([r]), material=m, walls=[floor],
                    gravity=(5.0, -9.81))
    )  # fmt: skip
    e.advance(10)
    with pytest.raises(InvalidInputError, match="wall_mu"):
        e.set_friction(wall_mu=0.2)
    e.set_friction(wall_mu=0.5)  # unchanged: nothing to do
    e.set_friction(mu=0.3)  # disk friction: pair_style re-read, springs kept
    assert e.material.mu == 0.3


def test_contact_law_of_one_pair_is_the_numba_one():
    """One loaded, sheared pair: F_n = k_n·U_n and the spring F_s = k_s·Σ v_t·Δt on the
    first disk along t = (−n_y, n_x), its moment r·F_s about each centre."""
    from earthpressure.plugins.dem_lammps.engine import LammpsEngine

    r, kn, ks, dt = 0.01, 1e7, 0.75e7, 1e-6
    m = ContactMaterial(kn=kn, ks=ks, mu=0.5, density=2650.0)
    x = np.array([[0.0, 0.0], [2 * r - 2e-4, 0.0]])
    e = LammpsEngine.create(EngineSetup(x=x, radius=np.array([r, r]), material=m, dt=dt,
                                        gravity=(0.0, 0.0)))  # fmt: skip
    # a tangential kick: disk 1 moves up at 1 cm/s relative to disk 0
    e.s.call("scatter", {"v": np.array([[0.0, 0.0], [0.0, 0.01]])})
    e.advance(1)
    c = e.contacts()
    xs, v = e.positions(), e.velocities()
    d = xs[1] - xs[0]
    assert c.pair_normal[0] == pytest.approx(kn * (2 * r - float(np.linalg.norm(d))), rel=1e-12)
    assert c.pair_shear[0] > 0  # disk 1 moving up drags disk 0 up: +t
    tq = e.s.node.lmp.numpy.extract_atom("torque")[:2, 2]
    assert tq[0] == pytest.approx(r * c.pair_shear[0], rel=1e-12)
    assert tq[1] == pytest.approx(r * c.pair_shear[0], rel=1e-12)
    assert math.isfinite(float(v.sum()))


# ---------------------------------------------------------------- chunks and restores
def _sheared_packing(ranks: int = 1):
    """The cross-check's 200 disks (at rest, frictionless-made), friction on, the platens
    moving at ±5 mm/s: sliding springs at the walls and between disks."""
    from earthpressure.plugins.dem_lammps.engine import LammpsEngine
    from earthpressure.testing.cross_check import MAT, frictionless_packing

    x, r, walls, dt = frictionless_packing()
    e = LammpsEngine.create(EngineSetup(x=x, radius=r, material=MAT, walls=walls, dt=dt,
                                        skin=0.25 * float(r.mean())), ranks=ranks)  # fmt: skip
    e.advance(2)
    e.set_wall_velocity("bottom", (0.0, 0.005))
    e.set_wall_velocity("top", (0.0, -0.005))
    return e


def test_chunks_of_the_rebuild_period_do_not_change_the_trajectory():
    """The lists are rebuilt inside every step that is a multiple of REBUILD_EVERY, so
    chunks that end there need no set-up: 30 chunks of 10 steps are 300 steps in one
    run, bit for bit (a set-up per chunk re-caps the sliding springs: round-off)."""
    from earthpressure.plugins.dem_lammps.engine import REBUILD_EVERY

    assert REBUILD_EVERY == 10
    a, b = _sheared_packing(), _sheared_packing()
    a.advance(8)  # to step 10
    b.advance(8)
    a.advance(300)
    for _ in range(30):
        b.advance(10)
    assert np.array_equal(a.positions(), b.positions())
    assert np.array_equal(a.velocities(), b.velocities())
    for w in a.walls:
        assert np.array_equal(a.wall_force(w.name), b.wall_force(w.name))


@pytest.mark.parametrize("first", [100, 103])
def test_restore_between_rebuilds_is_bit_identical(first):
    """A checkpoint at a step that is not a multiple of REBUILD_EVERY (103) as at one that
    is (100): the restored engine reports what the writer reports (contacts, net forces,
    wall forces) and both continue as the engine that never wrote one."""
    from earthpressure.plugins.dem_lammps.engine import LammpsEngine

    ref, a = _sheared_packing(), _sheared_packing()
    ref.advance(first)
    a.advance(first)
    b = LammpsEngine.restore(a.state())
    assert b.unbalanced_ratio() == a.unbalanced_ratio()
    assert np.array_equal(b.contacts().wall_force, a.contacts().wall_force)
    for w in a.walls:
        assert np.array_equal(b.wall_force(w.name), a.wall_force(w.name))
    for e in (ref, a, b):
        for _ in range(20):
            e.advance(10)
    for e in (a, b):
        assert np.array_equal(e.positions(), ref.positions())
        assert np.array_equal(e.angular_velocities(), ref.angular_velocities())
        assert e.unbalanced_ratio() == ref.unbalanced_ratio()


# ---------------------------------------------------------------- MPI ranks
def test_two_ranks_agree_with_one_to_round_off():
    """LAMMPS guarantees the same trajectory on any number of ranks up to round-off (the
    forces on a disk are added in another order): the wall forces of 1 and 2 ranks agree
    to 1e-13 after 100 steps and 1e-9 after 500, then the difference grows chaotically."""
    from earthpressure.plugins.dem_lammps.engine import LammpsEngine
    from earthpressure.testing.cross_check import wall_force_agreement

    res = wall_force_agreement(LammpsEngine.create, lambda s: LammpsEngine.create(s, ranks=2),
                               steps=500, every=100, speed=0.001, a_reports_late=False)  # fmt: skip
    assert res[0][1] < 1e-13, res
    assert max(v for _, v in res) < 1e-9, res


def test_two_ranks_restart_is_bit_identical():
    from earthpressure.dem.protocols.servo import Servo
    from earthpressure.plugins.dem_lammps.backend import LammpsDEMBackend
    from earthpressure.testing.contracts import DEMEngineContract

    class TwoRanks(LammpsDEMBackend):
        def create_engine(self, setup, **o):  # type: ignore[no-untyped-def]
            return super().create_engine(setup, ranks=2)

    be, c = TwoRanks(), DEMEngineContract()
    ref, _, s1 = c.small_specimen(be)
    s1.advance(400)
    a, _, s2 = c.small_specimen(be)
    s2.advance(200)
    b = be.restore_engine(a.state(), ranks=2)
    assert b.ranks == 2
    s3 = Servo(b, gain=0.5, integral=0.002)
    s3.load_state(s2.state())
    s3.advance(200)
    assert np.array_equal(ref.positions(), b.positions())
    assert np.array_equal(ref.velocities(), b.velocities())


def test_cli_biaxial_on_two_ranks(tmp_path):
    """``earthpressure dem biaxial --backend lammps --ranks 2`` runs and writes its files."""
    from earthpressure.cli import build_app

    out = tmp_path / "bx"
    r = CliRunner().invoke(build_app(), [
        "dem", "biaxial", "--backend", "lammps", "--ranks", "2", "--particles", "80",
        "--width", "0.3", "--height", "0.48", "--axial-strain", "0.01", "--json",
        "--out", str(out)], prog_name="earthpressure")  # fmt: skip
    assert r.exit_code == 0, r.output
    assert (out / "summary.json").is_file()
    assert '"particles": 80' in r.stdout


def test_mpirun_launcher_runs_the_cli_on_rank_0(tmp_path):
    """``mpirun -np 2 python -m earthpressure.plugins.dem_lammps.launch ...``: rank 0 runs
    the command line (one output), the other rank serves and exits with it."""
    import subprocess
    import sys
    from pathlib import Path

    mpirun = Path(sys.prefix) / "bin" / "mpirun"
    if not mpirun.is_file():
        pytest.skip("the mpich wheel's mpirun is not installed")
    out = tmp_path / "bx"
    launch = "earthpressure.plugins.dem_lammps.launch"
    args = [str(mpirun), "-np", "2", sys.executable, "-m", launch,
            "dem", "biaxial", "--backend", "lammps", "--particles", "60", "--width", "0.26",
            "--height", "0.42", "--axial-strain", "0.005", "--json", "--out", str(out)]  # fmt: skip
    r = subprocess.run(args, capture_output=True, text=True, timeout=600, check=False)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.count('"particles": 60') == 1  # rank 0 alone prints
    assert (out / "summary.json").is_file()
