"""Engine invariants: statics, measurement circles, neighbour search, determinism,
checkpoints and failure detection."""

from __future__ import annotations

import math
import subprocess
import sys

import numba
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from earthpressure.errors import InvalidInputError, SimulationError
from earthpressure.plugins.dem_numba import _cells, io
from earthpressure.plugins.dem_numba.engine import Material, Simulation, Wall, contact_stiffness
from earthpressure.plugins.dem_numba.specimen import box_walls, generate_specimen

RHO = 2650.0


def test_series_stiffness_of_table_1():
    """PFC in-series contact stiffness k = kA·kB/(kA+kB): 1e7 disk-disk, 1.82e7 disk-wall."""
    assert contact_stiffness(2e7, 2e7, "series") == pytest.approx(1e7)
    assert contact_stiffness(2e7, 2e8, "series") == pytest.approx(1.818e7, rel=1e-3)
    assert contact_stiffness(2e7, 2e8, "direct") == 2e7
    with pytest.raises(InvalidInputError):
        contact_stiffness(1.0, 1.0, "parallel")


def _settled_box(n=60, seed=2):
    rng = np.random.default_rng(seed)
    W = 0.3
    r = rng.uniform(0.008, 0.012, n)
    cols = 10
    xs = np.array([[0.015 + 0.028 * (i % cols), 0.015 + 0.028 * (i // cols)] for i in range(n)])
    mat = Material(kn=1e6, ks=0.75e6, mu=0.5, density=RHO, local_damping=0.7)
    walls = [
        Wall((-0.1, 0.0), (W + 0.1, 0.0), 1e7, 0.75e7, 0.3, normal=(0, 1)),
        Wall((0.0, -0.1), (0.0, 2.0), 1e7, 0.75e7, 0.3, normal=(1, 0)),
        Wall((W, -0.1), (W, 2.0), 1e7, 0.75e7, 0.3, normal=(-1, 0)),
    ]
    sim = Simulation(xs, r, mat, walls, gravity=(0.0, -9.81), skin=0.003)
    sim.advance(30000)
    return sim


def test_static_box_wall_forces_equal_weight():
    """Disks at rest in a box under gravity: Σ (vertical wall forces) = Σ m·g and the
    horizontal forces on the two side walls cancel (global equilibrium)."""
    sim = _settled_box()
    weight = float(np.sum(sim.mass)) * 9.81
    assert sim.unbalanced_ratio() < 1e-3
    fy = -float(np.sum(sim.wF[:, 1]))  # wF is the force on the walls: downwards
    assert fy == pytest.approx(weight, rel=1e-3)
    assert sim.wF[1, 0] + sim.wF[2, 0] == pytest.approx(0.0, abs=1e-3 * weight)
    assert -sim.wF[0, 1] > 0.5 * weight  # most weight on the base, friction carries the rest


def test_hexagonal_packing_measurement_circle():
    """Hexagonal packing of equal disks (spacing a = 2r − δ, contact force f = k_n·δ):
    σ = (1/A_cell)·Σ_3 f·a·n⊗n = (√3·f/a)·I (Love-Weber); porosity 1 − πr²/((√3/2)a²);
    coordination 6. The measurement circle (radius 12 r) must reproduce them."""
    r, delta, kn = 0.01, 1e-5, 1e7
    a = 2 * r - delta
    pts = []
    for j in range(-30, 31):
        for i in range(-30, 31):
            pts.append([i * a + 0.5 * a * (j % 2), j * a * math.sqrt(3) / 2])
    x = np.array(pts)
    mat = Material(kn=kn, ks=0.5 * kn, mu=0.5, density=RHO)
    sim = Simulation(x, np.full(len(x), r), mat, skin=0.2 * r)
    sim.advance(0, check=False)
    sim.forces_now()
    m = sim.measure((0.0, 0.0), 12 * r)
    f = kn * delta
    s_theory = math.sqrt(3) * f / a
    s = m["stress"]
    assert s[0, 0] == pytest.approx(s_theory, rel=5e-3)
    assert s[1, 1] == pytest.approx(s_theory, rel=5e-3)
    assert abs(s[0, 1]) < 1e-3 * s_theory
    n_theory = 1 - math.pi * r**2 / (math.sqrt(3) / 2 * a**2)
    assert m["porosity"] == pytest.approx(n_theory, abs=5e-3)
    assert m["coordination"] == pytest.approx(6.0)


@given(
    n=st.integers(2, 120),
    seed=st.integers(0, 2**31 - 1),
    spread=st.floats(0.05, 1.0),
    skin=st.floats(0.0, 0.02),
)
def test_cell_list_equals_brute_force(n, seed, spread, skin):
    """Cell-list pairs {(i, j): |x_i − x_j| < r_i + r_j + skin} = the O(N²) search."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, spread, (n, 2))
    r = rng.uniform(0.002, 0.02, n)
    pi, pj, start = _cells.build_pairs(x, r, skin)
    bi, bj = _cells.brute_pairs(x, r, skin)
    assert set(zip(pi.tolist(), pj.tolist(), strict=True)) == set(
        zip(bi.tolist(), bj.tolist(), strict=True)
    )
    assert len(pi) == len(bi)  # no duplicates
    assert np.all(pi < pj)
    assert np.all(np.diff(pi) >= 0) and start[-1] == len(pi)


def _small_specimen(seed=5):
    mat = Material(kn=1e7, ks=0.75e7, mu=0.5, density=RHO, local_damping=0.7)
    sim, rep = generate_specimen(200, 0.35, 0.55, mat, 1.82e7, 1.36e7, 0.15, seed=seed,
                                 stages=10, steps_per_stage=100)  # fmt: skip
    for b in range(4):
        sim.set_wall(b, mode=1, target_stress=50e3)
    return sim, rep


def _fingerprint(sim):
    return [sim.x.copy(), sim.v.copy(), sim.w.copy(), sim.ps.copy(), sim.wp0.copy()]


def test_specimen_reaches_porosity_and_reports():
    """Radius expansion gives n = 1 − Σπr²/(W·H) = 0.15 and a jammed packing (z > 3)."""
    _, rep = _small_specimen()
    assert rep.porosity == pytest.approx(0.15, abs=1e-9)
    assert rep.coordination_number > 3.0
    assert rep.unbalanced_ratio < 1e-3


def test_deterministic_same_seed_and_any_thread_count():
    """Same seed -> same bits; pair forces are summed per disk in a fixed order, so the
    result does not depend on the number of threads either."""
    saved = numba.get_num_threads()
    try:
        out = []
        for threads in (1, numba.config.NUMBA_NUM_THREADS, 1):
            numba.set_num_threads(threads)
            sim, _ = _small_specimen()
            sim.advance(1500)
            out.append(_fingerprint(sim))
        for other in out[1:]:
            for a, b in zip(out[0], other, strict=True):
                assert np.array_equal(a, b)
    finally:
        numba.set_num_threads(saved)


def test_checkpoint_resume_is_bit_identical(tmp_path):
    """Run 2N steps straight, or N steps, checkpoint to disk, load into a new engine and
    run N more: the final states are equal bit for bit."""
    ref, _ = _small_specimen()
    ref.advance(2000)
    a, _ = _small_specimen()
    a.advance(1000)
    path = io.save_checkpoint(tmp_path / "ck.npz", a.state_dict(), {"note": "test"})
    arrays, meta = io.load_checkpoint(path)
    assert meta == {"note": "test"}
    b, _ = _small_specimen(seed=6)  # another packing, overwritten by the checkpoint
    b.load_state(arrays)
    b.advance(1000)
    for u, v in zip(_fingerprint(ref), _fingerprint(b), strict=True):
        assert np.array_equal(u, v)
    assert not list(tmp_path.glob("*.tmp-*"))  # atomic write left no temporary


def test_from_state_continues_bit_identically(tmp_path):
    """Simulation.from_state(checkpoint, material, walls) rebuilds an engine without the
    original constructor arguments; it continues exactly like the saved one."""
    ref, _ = _small_specimen()
    ref.advance(1500)
    a, _ = _small_specimen()
    a.advance(700)
    arrays, _ = io.load_checkpoint(io.save_checkpoint(tmp_path / "ck.npz", a.state_dict(), {}))
    b = Simulation.from_state(arrays, Material(**a.material.to_dict()), a.walls)
    assert b.unbalanced_ratio() == a.unbalanced_ratio()  # last contact forces restored
    assert a.bounds is not None and b.bounds == a.bounds  # the escape check too
    b.advance(800)
    for u, v in zip(_fingerprint(ref), _fingerprint(b), strict=True):
        assert np.array_equal(u, v)


def test_contact_forces_survive_a_rebuild_due_on_the_last_step():
    """When the last step of an advance invalidates the lists, the rebuild waits for the
    next advance: the contact forces read in between (coordination, unbalanced ratio)
    belong to the lists they were computed on instead of being zeroed."""
    sim, _ = _small_specimen()
    sim.skin = 1e-9  # every step of a moving packing invalidates the lists
    sim.update_params()
    pending = 0
    for _ in range(50):
        sim.advance(1)
        if sim.rebuild_pending:
            pending += 1
            assert np.count_nonzero(sim.pfn) > 0
            assert np.isfinite(sim.unbalanced_ratio())
    assert pending > 0


def test_ctrl_c_is_held_until_the_block_ends():
    """SIGINT inside interrupts_deferred() runs the block to its end, then raises
    KeyboardInterrupt (so an interrupted advance leaves a consistent state)."""
    import os
    import signal

    from earthpressure.plugins.dem_numba.engine import interrupts_deferred

    done = []
    with pytest.raises(KeyboardInterrupt), interrupts_deferred():
        os.kill(os.getpid(), signal.SIGINT)
        done.append("after the signal")
    assert done == ["after the signal"]


def test_dt_above_critical_is_refused():
    """dt > sqrt(m_min/k_max) raises SimulationError before any step."""
    mat = Material(kn=1e7, ks=0.75e7, mu=0.5, density=RHO)
    x = np.array([[0.0, 0.0], [0.05, 0.0]])
    r = np.array([0.01, 0.01])
    dtc = math.sqrt(RHO * math.pi * 1e-4 / 1.5e7)
    Simulation(x, r, mat, dt=0.99 * dtc)
    with pytest.raises(SimulationError) as ei:
        Simulation(x, r, mat, dt=1.01 * dtc)
    assert ei.value.cause == "dt above critical" and ei.value.step == 0


def test_nan_stops_the_run_with_step_and_cause(tmp_path):
    """A NaN velocity stops the run with SimulationError naming the step; the run's
    checkpoint hook is called before the error propagates."""
    sim, _ = _small_specimen()
    sim.v[7, 0] = np.nan
    written = []

    def ck(s):
        written.append(io.save_checkpoint(tmp_path / "ck.npz", s.state_dict(), {}))

    with pytest.raises(SimulationError) as ei:
        sim.run(500, every=100, checkpoint=ck)
    assert ei.value.cause == "NaN" and ei.value.step == sim.step
    assert written and written[0].is_file()


def test_escaping_disk_is_detected():
    """A disk leaving the domain bounds raises SimulationError (cause 'escape')."""
    mat = Material(kn=1e7, ks=0.75e7, mu=0.5, density=RHO)
    walls = box_walls(0.2, 0.2, 1e7, 1e7, 0.1)
    sim = Simulation(np.array([[0.1, 0.1]]), np.array([0.01]), mat, walls,
                     bounds=(-0.1, 0.3, -0.1, 0.3))  # fmt: skip
    sim.x[0] = [5.0, 0.1]
    with pytest.raises(SimulationError) as ei:
        sim.advance(1)
    assert ei.value.cause == "escape"


def test_plugin_import_is_light():
    """Importing the plugin (as every analytical solve does) must not import numba."""
    code = (
        "import sys, earthpressure.plugins.dem_numba as p; "
        "assert 'numba' not in sys.modules and 'matplotlib' not in sys.modules; print('ok')"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "ok"


def test_spatial_renumbering_keeps_forces_and_springs():
    """Renumbering the disks (reorder) permutes but does not change the physics: the net
    force on each disk (by original id) and each contact's shear spring keyed by the ids
    of its two disks are unchanged (the spring of a pair whose order flips keeps its value:
    force on the first disk along t, both change sign)."""
    sim, _ = _small_specimen()
    sim.set_friction(mu=0.5)
    sim.advance(800)  # shear springs loaded
    f0, _ = sim.forces_now()
    by_id0 = f0[np.argsort(sim.ids)]
    act = sim.pfn != 0

    def springs(s):
        a = s.ids[s.pi[act_of(s)]]
        b = s.ids[s.pj[act_of(s)]]
        v = s.ps[act_of(s)]
        return {(min(x, y), max(x, y)): val for x, y, val in zip(a, b, v, strict=True)}

    def act_of(s):
        return s.pfn != 0

    before = springs(sim)
    assert act.sum() > 100 and np.abs(sim.ps[act]).max() > 0
    sim.reorder()
    f1, _ = sim.forces_now()
    by_id1 = f1[np.argsort(sim.ids)]
    scale = np.abs(by_id0).max()
    assert np.allclose(by_id0, by_id1, rtol=0, atol=1e-9 * scale)
    after = springs(sim)
    assert before.keys() == after.keys()
    assert all(before[k] == after[k] for k in before)


def test_overlap_beyond_limit_stops_the_run():
    """An overlap above OVERLAP_LIMIT (0.9) of the smaller radius is an invalid state:
    SimulationError with cause 'overlap'."""
    from earthpressure.plugins.dem_numba.engine import OVERLAP_LIMIT

    mat = Material(kn=1e7, ks=0.75e7, mu=0.5, density=RHO)
    r = np.array([0.01, 0.01])
    ok = Simulation(np.array([[0.0, 0.0], [0.02 - 0.8 * 0.01, 0.0]]), r, mat)
    ok.check()
    bad = Simulation(np.array([[0.0, 0.0], [0.02 - (OVERLAP_LIMIT + 0.01) * 0.01, 0.0]]), r, mat)
    with pytest.raises(SimulationError) as ei:
        bad.check()
    assert ei.value.cause == "overlap"


def test_measurement_stress_satisfies_love_identity():
    """With contact points in the middle of the overlaps, the volume average over all
    disks, −(1/A)·Σ_p Σ_c (x_c − x_p)⊗F_c, equals the boundary form
    −(1/A)·[Σ_walls x_c⊗F_c − Σ_p x_p⊗F_p] (F_p: each disk's net force) exactly."""
    sim, _ = _small_specimen()
    sim.advance(500)
    f, _ = sim.forces_now()
    big = 50.0
    m = sim.measure((0.2, 0.3), big)  # every disk fully inside: w_p = 1
    vol = m["stress"] * math.pi * big**2
    act = sim.qfn != 0
    bnd = -np.einsum("qi,qj->ij", sim.qc[act], sim.qf[act])
    bnd += np.einsum("pi,pj->ij", sim.x, f)
    bnd = 0.5 * (bnd + bnd.T)
    assert np.allclose(vol, bnd, rtol=1e-9, atol=1e-9 * np.abs(bnd).max())
