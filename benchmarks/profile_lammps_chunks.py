"""Where a chunk of the LAMMPS back-end's biaxial experiment spends its time.

Runs the biaxial experiment (generation, consolidation, shearing: what ``bench_dem.py``
times) on the ``lammps`` back-end with rank 0's engine operations timed: each
:class:`~earthpressure.plugins.dem_lammps._session.Session` call (broadcast to the workers,
then made on rank 0, waiting for the workers at its collectives), and inside ``run`` the
LAMMPS ``run N pre no post no`` command apart from the work around it. Python protocol
time (servo, records, checks, measurement) is the wall time outside the engine calls.
Prints, per phase, milliseconds per chunk (one ``run`` command) and shares of a chunk.

With ``--baseline REV`` the same run is made, interleaved in each round, on the source of
git revision REV (extracted to a temporary folder, put first on ``PYTHONPATH``, also for
the spawned worker ranks): before/after figures from one invocation, at the same load.
With ``--same-start`` (and ``--baseline``) both codes run 2,000 steps from the same
initial state (the cross-check's 200 disks, platens moving, side walls on the servo), and
the largest difference of the four walls' forces, relative to the largest, is printed
every 100 steps.

With ``--rebuild-cost``: on one specimen (2,000 disks expanded, as the generation makes
it), medians of 40 chunks, in rounds: 10 (and 100) steps after a set-up, as the code
before issue 10 ran every chunk; 10 (100) steps with the forced rebuild in every 10th step;
10 steps with neither.

    python benchmarks/profile_lammps_chunks.py [--ranks 1 2] [--particles 2000]
        [--strain 0.02] [--rounds 1] [--baseline main] [--same-start] [--rebuild-cost]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def profile(particles: int, strain: float, ranks: int) -> dict[str, Any]:
    """One instrumented experiment; per phase: chunks, wall time, time per operation."""
    import math

    from earthpressure.dem import BiaxialSpec, start_run
    from earthpressure.dem.experiments import biaxial
    from earthpressure.plugins.dem_lammps import _session

    acc: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))
    phase = ["other"]
    t_phase: dict[str, float] = defaultdict(float)

    call0 = _session.Session.call

    def call(self: Any, op: str, *args: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return call0(self, op, *args)
        finally:
            a = acc[phase[0]]
            a["call:" + op] += time.perf_counter() - t0
            a["n:" + op] += 1

    _session.Session.call = call  # type: ignore[method-assign]

    node = _session.Node
    if hasattr(node, "resync"):
        resync0 = node.resync

        def resync(self: Any, *a: Any) -> None:
            t0 = time.perf_counter()
            resync0(self, *a)
            if self.root:
                acc[phase[0]]["in run: neighbour rebuild (set-up)"] += time.perf_counter() - t0
                acc[phase[0]]["n:set-up before a run"] += 1

        node.resync = resync  # type: ignore[method-assign]

    def wrap_lmp(self: Any) -> None:
        """Time every LAMMPS ``run N pre no`` command of rank 0."""
        lmp = self.lmp
        cmd0 = lmp.command

        def command(line: str) -> Any:
            if not self.root or not line.startswith("run ") or "pre yes" in line:
                return cmd0(line)
            t0 = time.perf_counter()
            try:
                return cmd0(line)
            finally:
                a = acc[phase[0]]
                a["in run: LAMMPS run command"] += time.perf_counter() - t0
                a["n:run command"] += 1

        lmp.command = command

    init0 = node.__init__

    def init(self: Any, *args: Any, **kw: Any) -> None:
        init0(self, *args, **kw)
        wrap_lmp(self)

    node.__init__ = init  # type: ignore[method-assign]

    run_cls = biaxial.BiaxialRun if hasattr(biaxial, "BiaxialRun") else None
    if run_cls is None:  # the experiment class, whatever its name
        from earthpressure.dem.experiments.base import ExperimentRun

        run_cls = next(
            v
            for v in vars(biaxial).values()
            if isinstance(v, type) and issubclass(v, ExperimentRun) and v is not ExperimentRun
        )

    def timed(name: str, label: str) -> None:
        f0 = getattr(run_cls, name)

        def f(self: Any, *a: Any, **k: Any) -> Any:
            old = phase[0]
            phase[0] = label
            t0 = time.perf_counter()
            try:
                return f0(self, *a, **k)
            finally:
                t_phase[label] += time.perf_counter() - t0
                phase[0] = old

        setattr(run_cls, name, f)

    timed("_specimen", "generation")
    timed("_consolidation", "consolidation")
    timed("_shear", "shearing")

    f = math.sqrt(particles / 9726)
    spec = BiaxialSpec(particles=particles, width=2.5 * f, height=4.0 * f, axial_strain=strain,
                       seed=1)  # fmt: skip
    options = {"ranks": ranks} if ranks > 1 else {}
    t0 = time.perf_counter()
    _, s = start_run(spec, backend="lammps", options=options)
    total = time.perf_counter() - t0
    return {
        "phases": {k: dict(v) for k, v in acc.items()},
        "phase_time": dict(t_phase),
        "total": total,
        "steps": int(s["steps"]),
        "pss": float(s["particle_steps_per_second"]),
        "phi_p": float(s["peak_friction_angle"]),
        "particles": particles,
        "ranks": ranks,
    }


def same_start(ranks: int) -> dict[str, Any]:
    """Wall forces every 100 steps from the cross-check's initial state (200 disks at
    rest, made by the numba engine: the same bits for both codes): the platens move at
    ±1 mm/s, the side walls are servo-controlled to 100 kPa from Python every 10 steps."""
    from earthpressure.dem.engine import EngineSetup
    from earthpressure.dem.protocols.servo import Servo
    from earthpressure.plugins.dem_lammps.engine import LammpsEngine
    from earthpressure.testing.cross_check import MAT, frictionless_packing

    x, r, walls, dt = frictionless_packing()
    setup = EngineSetup(x=x, radius=r, material=MAT, walls=walls, dt=dt,
                        skin=0.25 * float(r.mean()))  # fmt: skip
    eng = LammpsEngine.create(setup, ranks=ranks)
    eng.advance(10)
    servo = Servo(eng, gain=0.5, integral=0.002)
    servo.move("bottom", (0.0, 0.001))
    servo.move("top", (0.0, -0.001))
    for w in ("left", "right"):
        servo.hold(w, 100e3)
    rows = []
    for _ in range(20):
        servo.advance(100)
        rows.append([eng.step] + [float(v) for w in eng.walls for v in eng.wall_force(w.name)])
    eng.close()
    return {"rows": rows}


def rebuild_cost(ranks: int, particles: int, rounds: int) -> None:
    """Milliseconds per chunk with a set-up before it, with forced rebuilds, with neither."""
    import math

    from earthpressure.dem.engine import ContactMaterial
    from earthpressure.dem.protocols.generation import expand_specimen, place_specimen
    from earthpressure.plugins.dem_lammps.backend import LammpsDEMBackend
    from earthpressure.plugins.dem_lammps.engine import LammpsEngine

    be = LammpsDEMBackend()
    mat = ContactMaterial(kn=1e7, ks=0.75e7, mu=0.5, density=2650.0, local_damping=0.7)
    f = math.sqrt(particles / 9726)
    w, h = 2.5 * f, 4.0 * f
    eng, st = place_specimen(lambda s: be.create_engine(s, ranks=ranks), particles, w, h, mat,
                             1.82e7, 1.36e7, 0.15, porosity=0.15, seed=1, friction=0.5,
                             safety=0.25)  # fmt: skip
    expand_specimen(eng, st, advance=eng.advance, width=w, height=h, stages=10,
                    steps_per_stage=200)  # fmt: skip
    assert isinstance(eng, LammpsEngine)
    s, nw = eng.s, len(eng.walls)
    plain = (eng._kept_arrays(), [], [])  # a set-up as before issue 10 (springs re-capped)

    def med(n: int, sync: Any, reps: int = 40) -> float:
        ts = []
        for _ in range(reps):
            t0 = time.perf_counter()
            s.call("run", n, sync, [], nw)
            ts.append(time.perf_counter() - t0)
        return sorted(ts)[reps // 2] * 1e3

    rows: dict[str, list[float]] = defaultdict(list)
    for k in range(rounds):
        if k or eng._forced:  # the specimen's last chunk was a long one: no fix yet
            s.call("commands", eng._forced_rebuilds(False))
        s.call("setup")
        rows["set-up, then 10 steps"].append(med(10, plain))
        rows["10 steps, no rebuild"].append(med(10, None))
        rows["set-up, then 100 steps"].append(med(100, plain, 8))
        s.call("commands", eng._forced_rebuilds(True))
        s.call("setup")
        rows["10 steps, forced rebuild"].append(med(10, None))
        rows["100 steps, 10 forced rebuilds"].append(med(100, None, 8))
    print(f"{ranks} rank(s), {particles} disks, load average {os.getloadavg()[0]:.2f}: "
          "milliseconds per chunk (median of each round)")  # fmt: skip
    for k, v in rows.items():
        print(f"  {k:<30} " + ", ".join(f"{x:.2f}" for x in v))
    eng.close()


def table(r: dict[str, Any], label: str) -> None:
    print(f"\n--- {label}: {r['ranks']} rank(s), {r['particles']} disks, {r['steps']} steps, "
          f"{r['total']:.1f} s, {r['pss']:.3e} particle-steps/s, "
          f"phi_p {r['phi_p']:.6f}")  # fmt: skip
    for ph in ("generation", "consolidation", "shearing"):
        a = r["phases"].get(ph)
        if not a:
            continue
        chunks = a.get("n:run command", 0.0)
        wall = r["phase_time"][ph]
        if not chunks:
            continue
        engine = sum(v for k, v in a.items() if k.startswith("call:"))
        nset = int(a.get("n:set-up before a run", 0))
        print(f"  {ph}: {int(chunks)} chunks ({nset} with a set-up before the run), "
              f"{wall / chunks * 1e3:.3f} ms per chunk")  # fmt: skip
        rows = sorted(((k, v) for k, v in a.items() if not k.startswith("n:")),
                      key=lambda kv: -kv[1])  # fmt: skip
        for k, v in rows:
            n = a.get("n:" + k[5:], 0) if k.startswith("call:") else 0
            extra = f" ({n / chunks:.2f} calls per chunk)" if n else ""
            print(f"    {k:<40} {v / chunks * 1e3:8.3f} ms  {v / wall:6.1%}{extra}")
        py = wall - engine
        print(f"    {'Python outside engine calls':<40} {py / chunks * 1e3:8.3f} ms  "
              f"{py / wall:6.1%}")  # fmt: skip


def child(args: argparse.Namespace, ranks: int, src: Path | None) -> dict[str, Any]:
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src) + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("NUMBA_NUM_THREADS", "1")
    env.setdefault("OMP_NUM_THREADS", "1")
    cmd = [sys.executable, __file__, "--child", "--ranks", str(ranks), "--particles",
           str(args.particles), "--strain", str(args.strain)]  # fmt: skip
    if args.same_start:
        cmd.append("--same-start")
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise SystemExit(f"profile run failed: {out.stderr[-2000:]}")
    res: dict[str, Any] = json.loads(out.stdout.strip().splitlines()[-1])
    if src is not None and not res["module"].startswith(str(src)):
        raise SystemExit(f"baseline run imported {res['module']}, not {src}")
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--particles", type=int, default=2000)
    ap.add_argument("--strain", type=float, default=0.02)
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--baseline", default=None, help="a git revision timed beside this code")
    ap.add_argument("--same-start", action="store_true",
                    help="compare the wall forces of this code and --baseline")  # fmt: skip
    ap.add_argument("--rebuild-cost", action="store_true",
                    help="a chunk with a set-up, with forced rebuilds, with neither")  # fmt: skip
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.rebuild_cost:
        for ranks in args.ranks:
            rebuild_cost(ranks, args.particles, max(args.rounds, 3))
        return
    if args.child:
        import earthpressure

        if args.same_start:
            res = same_start(args.ranks[0])
        else:
            res = profile(args.particles, args.strain, args.ranks[0])
        res["module"] = earthpressure.__file__
        print(json.dumps(res))
        return
    sys.stdout.reconfigure(line_buffering=True)  # type: ignore[attr-defined]
    print(f"load average {os.getloadavg()[0]:.2f} at the start")
    with tempfile.TemporaryDirectory() as tmp:
        src = None
        if args.baseline:
            arch = subprocess.run(["git", "-C", str(ROOT), "archive", args.baseline, "src"],
                                  capture_output=True, check=True).stdout  # fmt: skip
            subprocess.run(["tar", "-x", "-C", tmp], input=arch, check=True)
            src = Path(tmp) / "src"
        ratios: dict[str, list[float]] = defaultdict(list)
        scaling: dict[str, list[float]] = defaultdict(list)
        if args.same_start:
            if src is None:
                raise SystemExit("--same-start needs --baseline REV")
            import numpy as np

            for ranks in args.ranks:
                a = np.array(child(args, ranks, None)["rows"])
                b = np.array(child(args, ranks, src)["rows"])
                scale = np.abs(b[:, 1:]).max(axis=1)
                diff = np.abs(a[:, 1:] - b[:, 1:]).max(axis=1) / scale
                print(f"{ranks} rank(s), same start, this code against {args.baseline}: "
                      "largest wall-force difference / largest wall force")  # fmt: skip
                for step, d in zip(a[:, 0], diff, strict=True):
                    print(f"  step {int(step):6d}: {d:.3e}")
            return
        for k in range(args.rounds):
            pss: dict[str, dict[int, float]] = defaultdict(dict)
            for ranks in args.ranks:
                runs = [("this code", None)] + ([(args.baseline, src)] if src else [])
                got = {}
                for label, path in runs:
                    r = child(args, ranks, path)
                    got[label] = r
                    pss[label][ranks] = r["pss"]
                    table(r, f"round {k + 1}, {label}")
                    print(f"    load average {os.getloadavg()[0]:.2f}")
                if src:
                    ratios[f"{ranks} rank(s): this code / {args.baseline}"].append(
                        got["this code"]["pss"] / got[args.baseline]["pss"]
                    )
            for label, by in pss.items():
                if 1 in by and 2 in by:
                    scaling[label].append(by[2] / by[1])
        for k, v in ratios.items():
            print(f"speed {k}: " + ", ".join(f"{x:.2f}" for x in v))
        for label, vals in scaling.items():
            print(f"{label}: 2 ranks / 1 rank on the whole experiment: "
                  + ", ".join(f"{x:.2f}" for x in vals))  # fmt: skip


if __name__ == "__main__":
    main()
