"""Speed of the numba DEM back-end, side by side with LAMMPS, on the peer problem.

The problem (../shared/peers/README.md): the settled 10,000-disk packing
pack_10000.bench.data, ρ = 2650 (m = ρπr²), disk-disk kn = 2e7, kt = 1.5e7, μ = 0.75,
disk-wall kn = 2e8, kt = 1.5e8, μ = 0.15 used *directly* as contact stiffnesses,
normal viscous damping γn = 800 1/s (force γn·m*·vn), no tangential or local damping,
gravity 9.81, walls x = 0, x = W, y = 0, dt = 2e-5 s, skin 0.005 m rebuilt when a disk
has moved more than half the skin; 2,000 warm-up steps (not timed), then the timed run.

Prints the CPU model and the load, particle-steps per second (N × steps / loop time) for
numba with 1 and 2 threads and for LAMMPS on 1 and 2 MPI ranks, their ratios, the engines'
memory per particle, the scaling from 2,500 to 40,000 disks (packings beyond 10,000 are
the 10,000 packing tiled side by side), the weak scaling of LAMMPS from 1 to 2 ranks,
the biaxial *experiment* on the numba and the LAMMPS back-ends (the back-ends' own speed,
protocol and Python servo included), and the paper-scale biaxial test's wall time.
Figures are printed, not asserted.

LAMMPS for the peer problem: the pip wheel's ``lmp`` (LAMMPS 2025, the engine of the
``lammps`` back-end) with the mpich wheel's ``mpirun``; Debian's ``lmp`` (2022, Open MPI)
too when it is on PATH. Skipped if neither is there.

The speed of this (virtual, shared) machine drifts by ±15 % from minute to minute, so
the engines are run interleaved, numba-1, LAMMPS-1, numba-2, LAMMPS-2 in each of the
--repeats rounds: each ratio is formed within a round, and the median over the rounds
is reported with its range.

    python benchmarks/bench_dem.py [--steps 20000] [--repeats 3] [--quick] [--no-biaxial]
        [--no-experiment] [--experiment-only] [--experiment-particles 2000]
"""

from __future__ import annotations

import argparse
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
#: the peer inputs in the shared folder beside the checkout (or beside its parent folder,
#: for a worktree one level deeper)
PEERS = next(
    (p / "shared" / "peers" / "lammps" for p in (ROOT.parent, ROOT.parent.parent)
     if (p / "shared" / "peers" / "lammps").is_dir()),
    ROOT.parent / "shared" / "peers" / "lammps",
)  # fmt: skip
sys.path.insert(0, str(ROOT / "src"))

ENGINES = ("numba-1", "lammps-1", "numba-2", "lammps-2")
LOOP_RE = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
MEM_RE = re.compile(r"Per MPI rank memory allocation \(min/avg/max\) = ([0-9.eE+-]+) \|"
                    r" ([0-9.eE+-]+) \| ([0-9.eE+-]+) Mbytes")  # fmt: skip


def cpu_model() -> str:
    """The CPU model of /proc/cpuinfo (Linux), else the platform's processor string."""
    try:
        for ln in Path("/proc/cpuinfo").read_text().splitlines():
            if ln.startswith("model name"):
                return ln.split(":", 1)[1].strip()
    except OSError:
        pass
    import platform

    return platform.processor() or "unknown"


def lammps_executables() -> list[tuple[str, list[str], list[str]]]:
    """(label, lmp command, mpirun prefix for 2 ranks without -np) of each LAMMPS found:
    the pip wheel's (with the mpich wheel's mpirun), then Debian's (Open MPI)."""
    out = []
    pip_lmp = Path(sys.prefix) / "bin" / "lmp"
    pip_mpirun = Path(sys.prefix) / "bin" / "mpirun"
    if pip_lmp.is_file():
        out.append(("pip 2025", [str(pip_lmp)], [str(pip_mpirun)] if pip_mpirun.is_file() else []))
    deb = Path("/usr/bin/lmp")
    if deb.is_file():
        mpirun = shutil.which("mpirun", path="/usr/bin")
        flags = [mpirun, "--allow-run-as-root", "--oversubscribe"] if mpirun else []
        out.append(("Debian", [str(deb)], flags))
    return out


def build(data: dict, width: float):
    from earthpressure.dem.engine import ContactMaterial
    from earthpressure.plugins.dem_numba.engine import Simulation, Wall

    mat = ContactMaterial(kn=2e7, ks=1.5e7, mu=0.75, density=2650.0, gamma_n=800.0,
                          stiffness_convention="direct")  # fmt: skip
    top = 100.0
    walls = [
        Wall((0.0, -1.0), (0.0, top), 2e8, 1.5e8, 0.15, normal=(1, 0), name="x=0"),
        Wall((width, -1.0), (width, top), 2e8, 1.5e8, 0.15, normal=(-1, 0), name="x=W"),
        Wall((-1.0, 0.0), (width + 1.0, 0.0), 2e8, 1.5e8, 0.15, normal=(0, 1), name="y=0"),
    ]
    sim = Simulation(data["x"], data["radius"], mat, walls, gravity=(0.0, -9.81), dt=2e-5,
                     skin=0.005, mass=data["mass"])  # fmt: skip
    sim.v[:] = data["v"]
    return sim


def tile(data: dict, width: float, times: int) -> tuple[dict, float]:
    out = {k: data[k] for k in ("radius", "mass")}
    xs = [data["x"] + [k * width, 0.0] for k in range(times)]
    out["x"] = np.concatenate(xs)
    out["radius"] = np.tile(data["radius"], times)
    out["mass"] = np.tile(data["mass"], times)
    out["v"] = np.tile(data["v"], (times, 1))
    return out, width * times


def memory_per_particle(sim) -> float:
    """Bytes of every engine array (state, lists, per-pair slots) per disk."""
    total = 0
    for v in vars(sim).values():
        if isinstance(v, np.ndarray) and v.base is None:
            total += v.nbytes
    return total / sim.x.shape[0]


def numba_pss(data: dict, width: float, threads: int, warm: int, steps: int) -> dict:
    import numba

    numba.set_num_threads(threads)
    from earthpressure.plugins.dem_numba.engine import NumbaEngine

    sim = build(data, width)
    eng = NumbaEngine(sim, ())  # the layer's diagnostics (coordination, energy)
    sim.advance(warm)
    r0 = sim.stats.rebuilds
    t0 = time.perf_counter()
    sim.advance(steps)
    dt = time.perf_counter() - t0
    n = sim.x.shape[0]
    return {
        "pss": n * steps / dt,
        "time": dt,
        "rebuilds": sim.stats.rebuilds - r0,
        "coordination": eng.coordination_number(),
        "ke": eng.kinetic_energy(),
        "ymax": float(sim.x[:, 1].max()),
        "bytes_per_particle": memory_per_particle(sim),
    }


def lammps_pss(data_file: Path, width: float, ranks: int, warm: int, steps: int,
               exe: tuple[str, list[str], list[str]] | None = None) -> dict | None:  # fmt: skip
    exes = lammps_executables()
    if exe is None and not exes:
        return None
    _, lmp, mpirun = exe if exe is not None else exes[0]
    cmd = [*lmp, "-in", str(PEERS / "bench.in"), "-var", "data", str(data_file), "-var", "W",
           str(width), "-var", "warm", str(warm), "-var", "steps", str(steps),
           "-log", "none"]  # fmt: skip
    if ranks > 1:
        if not mpirun:
            return None
        cmd = [*mpirun, "-np", str(ranks), *cmd]
    with tempfile.TemporaryDirectory() as tmp:
        res = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, check=False)
    loops = LOOP_RE.findall(res.stdout)
    if res.returncode != 0 or len(loops) < 2:
        print(f"  LAMMPS failed (rc {res.returncode}): {res.stderr.strip()[-300:]}")
        return None
    t, procs, nsteps, natoms = loops[-1]
    mem = MEM_RE.findall(res.stdout)
    thermo = [
        ln.split() for ln in res.stdout.splitlines() if re.match(r"^\s*\d+\s+[0-9.eE+-]+\s", ln)
    ]
    last = thermo[-1] if thermo else []
    return {
        "pss": int(natoms) * int(nsteps) / float(t),
        "time": float(t),
        "procs": int(procs),
        "coordination": float(last[5]) if len(last) > 5 else math.nan,
        "ke": float(last[3]) if len(last) > 3 else math.nan,
        "ymax": float(last[6]) if len(last) > 6 else math.nan,
        "mbytes_per_rank": float(mem[-1][1]) if mem else math.nan,
    }


def write_lammps_data(path: Path, data: dict, width: float) -> None:
    """An ``Atoms # sphere`` data file of ``data`` (the peer files' columns; the density
    column gives LAMMPS's sphere-volume mass the disc mass ρπr²)."""
    x, r, m = data["x"], data["radius"], data["mass"]
    dens = m / (4.0 / 3.0 * math.pi * r**3)
    ymax = float(x[:, 1].max() + r.max())
    lines = [f"tiled peer packing\n\n{x.shape[0]} atoms\n1 atom types\n",
             f"0 {width!r} xlo xhi\n0 {ymax!r} ylo yhi\n-0.5 0.5 zlo zhi\n",
             "\nAtoms # sphere\n"]  # fmt: skip
    f = [float(v) for v in (2 * r)], [float(v) for v in dens]
    lines += [f"{i + 1} 1 {f[0][i]!r} {f[1][i]!r} {float(x[i, 0])!r} {float(x[i, 1])!r} 0 0 0 0"
              for i in range(x.shape[0])]  # fmt: skip
    lines += ["\nVelocities\n"]
    v = data["v"]
    lines += [f"{i + 1} {float(v[i, 0])!r} {float(v[i, 1])!r} 0 0 0 0" for i in range(x.shape[0])]
    path.write_text("\n".join(lines) + "\n")


def experiment_pss(backend: str, particles: int, options: dict) -> dict:
    """The biaxial experiment (generation, consolidation, 2 % of shearing) on a back-end:
    particle-steps per second of the whole run, as its summary reports them."""
    from earthpressure.dem import BiaxialSpec, start_run

    f = math.sqrt(particles / 9726)
    spec = BiaxialSpec(particles=particles, width=2.5 * f, height=4.0 * f, axial_strain=0.02,
                       seed=1)  # fmt: skip
    t0 = time.perf_counter()
    _, s = start_run(spec, backend=backend, options=options)
    return {"pss": float(s["particle_steps_per_second"]), "time": time.perf_counter() - t0,
            "steps": int(s["steps"])}  # fmt: skip


def lammps_bytes_per_disk(particles: int) -> float:
    """Resident memory of the LAMMPS back-end per disk: the growth of this process's
    RSS from an engine of N/2 to one of N disks (a consolidated-like square lattice)."""
    from earthpressure.dem.engine import ContactMaterial, EngineSetup
    from earthpressure.plugins.dem_lammps.engine import LammpsEngine

    def rss() -> float:
        for ln in Path("/proc/self/status").read_text().splitlines():
            if ln.startswith("VmRSS:"):
                return float(ln.split()[1]) * 1024.0
        return math.nan

    out = []
    for n in (particles // 2, particles):
        k = int(math.sqrt(n))
        r = 0.01
        xs = np.array([[2 * r * i * 0.999, 2 * r * j * 0.999] for j in range(k) for i in range(k)])
        mat = ContactMaterial(kn=1e7, ks=0.75e7, mu=0.5, density=2650.0, local_damping=0.7)
        before = rss()
        e = LammpsEngine.create(EngineSetup(x=xs, radius=np.full(xs.shape[0], r), material=mat))
        e.advance(10)
        e.contacts()
        out.append((xs.shape[0], rss() - before))
        e.close()
    (n1, b1), (n2, b2) = out
    return (b2 - b1) / (n2 - n1) if n2 > n1 else math.nan


def median_run(runs: list[dict | None]) -> dict | None:
    """The run with the median speed (None if any run was skipped)."""
    if not runs or any(r is None for r in runs):
        return None
    best = dict(sorted(runs, key=lambda r: r["pss"])[len(runs) // 2])
    best["all"] = [r["pss"] for r in runs]
    return best


def ratio_line(label: str, num: list[dict | None], den: list[dict | None], goal: str = "") -> str:
    """Median and range of the per-round ratios num/den."""
    rs = [a["pss"] / b["pss"] for a, b in zip(num, den, strict=True) if a and b]
    if not rs:
        return f"{label}: skipped"
    rs.sort()
    med = rs[len(rs) // 2]
    rng = f" (rounds: {', '.join(f'{r:.2f}' for r in rs)})" if len(rs) > 1 else ""
    return f"{label}: {med:.2f}{rng}{goal}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--warm", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="5,000 steps, 1 repeat")
    ap.add_argument("--no-biaxial", action="store_true")
    ap.add_argument("--no-lammps", action="store_true")
    ap.add_argument("--no-experiment", action="store_true")
    ap.add_argument("--experiment-particles", type=int, default=2000)
    ap.add_argument("--experiment-only", action="store_true",
                    help="only the biaxial experiment on each back-end")  # fmt: skip
    args = ap.parse_args()
    sys.stdout.reconfigure(line_buffering=True)  # figures appear as they are measured
    if args.quick:
        args.steps, args.repeats = 5000, 1
    import numba

    from earthpressure.dem.files import read_lammps_data

    cores = numba.config.NUMBA_NUM_THREADS
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan
    exes = [] if args.no_lammps else lammps_executables()
    print(f"CPU: {cpu_model()}; LAMMPS for the peer problem: "
          f"{', '.join(e[0] for e in exes) or 'none found'}")  # fmt: skip
    print(
        f"numba {numba.__version__}, {cores} cores, load average {load:.2f} "
        "(other processes make 2-thread figures collapse), threading layer: ",
        end="",
    )
    f10 = PEERS / "pack_10000.bench.data"
    if not f10.is_file():
        sys.exit(f"peer packing not found: {f10}")
    d10 = read_lammps_data(f10)
    numba_pss(d10, 2.5, 1, 10, 10)  # compile
    print(numba.threading_layer())
    if not args.experiment_only:
        peer_and_scaling(args, d10, f10, exes, cores)
    if not args.no_experiment and not args.no_lammps:
        experiment(args, cores)
    if not args.no_biaxial and not args.experiment_only:
        paper_biaxial(cores)


def peer_and_scaling(
    args: argparse.Namespace, d10: dict, f10: Path, exes: list, cores: int
) -> None:
    """The peer problem, the scaling with the number of disks, LAMMPS's weak scaling."""
    import numba

    from earthpressure.dem.files import read_lammps_data

    print(f"\n== peer problem, 10,000 disks, {args.steps} timed steps, {args.repeats} "
          "interleaved rounds ==")  # fmt: skip
    engines = list(ENGINES)
    if len(exes) > 1:  # Debian's LAMMPS 2022 beside the pip wheel's 2025
        engines += ["debian-1", "debian-2"]
    runs: dict[str, list[dict | None]] = {k: [] for k in engines}
    for _ in range(args.repeats):
        for k in engines:
            kind, width = k.split("-")
            if kind == "numba":
                runs[k].append(numba_pss(d10, 2.5, int(width), args.warm, args.steps))
            elif not args.no_lammps:
                exe = exes[1] if kind == "debian" else (exes[0] if exes else None)
                runs[k].append(lammps_pss(f10, 2.5, int(width), args.warm, args.steps, exe))
    res = {k: median_run(v) for k, v in runs.items()}
    print(
        f"{'engine':<12} {'particle-steps/s':>17} {'loop time':>10} {'z':>6} "
        f"{'KE [J]':>10} {'ymax':>8}"
    )
    for k, r in res.items():
        if r is None:
            print(f"{k:<12} {'skipped (lmp/mpirun not found or failed)':>40}")
            continue
        print(f"{k:<12} {r['pss']:17.3e} {r['time']:10.2f} {r['coordination']:6.3f} "
              f"{r['ke']:10.3e} {r['ymax']:8.4f}")  # fmt: skip
    n1, l1 = res["numba-1"], res.get("lammps-1")
    print("\nratios within a round, median over the rounds:")
    print(ratio_line("  numba 2 threads / 1 thread", runs["numba-2"], runs["numba-1"],
                     "  (goal >= 1.7)"))  # fmt: skip
    if l1 is not None:
        print(ratio_line("  numba 1 thread / LAMMPS 1 rank", runs["numba-1"], runs["lammps-1"],
                         "  (goal >= 3)"))  # fmt: skip
        print(ratio_line("  numba 2 threads / LAMMPS 1 rank", runs["numba-2"], runs["lammps-1"],
                         "  (goal >= 5.1)"))  # fmt: skip
    if res.get("lammps-2") is not None:
        print(ratio_line("  numba 2 threads / LAMMPS 2 ranks", runs["numba-2"], runs["lammps-2"]))
        print(ratio_line("  LAMMPS 2 ranks / 1 rank", runs["lammps-2"], runs["lammps-1"],
                         "  (goal >= 1.7)"))  # fmt: skip
    if res.get("debian-1") is not None:
        print(ratio_line("  numba 1 thread / Debian LAMMPS 1 rank", runs["numba-1"],
                         runs["debian-1"], "  (goal >= 3)"))  # fmt: skip
        print(ratio_line("  pip LAMMPS / Debian LAMMPS, 1 rank", runs["lammps-1"],
                         runs["debian-1"]))  # fmt: skip
    print(f"engine memory: {n1['bytes_per_particle']:.0f} bytes per disk (all arrays)")

    print("\n== scaling (numba; 20k and 40k: the 10k packing tiled side by side) ==")
    d25 = read_lammps_data(PEERS / "pack_2500.bench.data")
    cases = [(2500, d25, 1.25), (10000, d10, 2.5)]
    for times in (2, 4):
        dd, w = tile(d10, 2.5, times)
        cases.append((10000 * times, dd, w))
    steps_s = max(1000, args.steps // 4)
    print(
        f"{'disks':>7} {'1 thread':>12} {'2 threads':>12} {'bytes/disk':>11} {'LAMMPS 1 rank':>14}"
    )
    mem: dict[int, float] = {}
    for n, dd, w in cases:
        a = numba_pss(dd, w, 1, args.warm // 2, steps_s)
        b = numba_pss(dd, w, 2, args.warm // 2, steps_s)
        lam = ""
        if not args.no_lammps and n == 2500:
            lr = lammps_pss(PEERS / "pack_2500.bench.data", 1.25, 1, args.warm, steps_s)
            lam = f"{lr['pss']:14.3e}" if lr else "skipped"
            if lr:
                mem[2500] = lr["mbytes_per_rank"]
        elif not args.no_lammps and n == 10000 and l1 is not None:
            lam = f"{l1['pss']:14.3e}"
            mem[10000] = l1["mbytes_per_rank"]
        print(f"{n:7d} {a['pss']:12.3e} {b['pss']:12.3e} {a['bytes_per_particle']:11.0f} {lam:>14}")
    numba.set_num_threads(cores)
    if 10000 in mem:  # LAMMPS allocates in pages: the total per disk, not a slope
        print(f"LAMMPS memory (its own count, 10,000 disks, 1 rank): "
              f"{mem[10000] * 1e6 / 10000:.0f} bytes per disk")  # fmt: skip

    if not args.no_lammps and exes and exes[0][2]:
        print("\n== weak scaling of LAMMPS (peer problem): 10,000 disks on 1 rank, 20,000 "
              "(tiled) on 2 ==")  # fmt: skip
        d20, w20 = tile(d10, 2.5, 2)
        with tempfile.TemporaryDirectory() as tmp:
            f20 = Path(tmp) / "pack_20000.data"
            write_lammps_data(f20, d20, w20)
            pairs = []
            for _ in range(args.repeats):
                one = lammps_pss(f10, 2.5, 1, args.warm, steps_s, exes[0])
                two = lammps_pss(f20, w20, 2, args.warm, steps_s, exes[0])
                if one and two:
                    pairs.append((one, two))
        if pairs:
            eff = sorted(b["pss"] / (2 * a["pss"]) for a, b in pairs)
            a, b = pairs[0]
            med = eff[len(eff) // 2]
            print(f"1 rank {a['pss']:.3e}, 2 ranks {b['pss']:.3e} particle-steps/s; weak-scaling "
                  f"efficiency (2-rank rate / twice the 1-rank rate): median {med:.2f} "
                  f"(rounds: {', '.join(f'{e:.2f}' for e in eff)}); memory per rank "
                  f"{a['mbytes_per_rank']:.1f} / {b['mbytes_per_rank']:.1f} MB")  # fmt: skip


def experiment(args: argparse.Namespace, cores: int) -> None:
    """The biaxial experiment on numba (1 thread) and LAMMPS (1 and 2 ranks)."""
    import numba

    from earthpressure.plugins.dem_lammps._lib import missing_reason

    if missing_reason() is None:
        n = args.experiment_particles
        print(f"\n== the biaxial experiment on each back-end: {n} disks, generation, "
              f"consolidation, 2 % shearing; {args.repeats} interleaved rounds ==")  # fmt: skip
        er: dict[str, list[dict | None]] = {"numba-1": [], "lammps-1": [], "lammps-2": []}
        for _ in range(args.repeats):
            er["numba-1"].append(experiment_pss("numba", n, {"threads": 1}))
            er["lammps-1"].append(experiment_pss("lammps", n, {}))
            er["lammps-2"].append(experiment_pss("lammps", n, {"ranks": 2}))
        numba.set_num_threads(cores)
        for k, v in er.items():
            m = median_run(v)
            assert m is not None
            print(f"{k:<10} {m['pss']:12.3e} particle-steps/s, {m['steps']} steps, "
                  f"{m['time']:.1f} s")  # fmt: skip
        print(ratio_line("  numba 1 thread / LAMMPS 1 rank", er["numba-1"], er["lammps-1"],
                         "  (goal >= 3)"))  # fmt: skip
        print(ratio_line("  LAMMPS 2 ranks / 1 rank", er["lammps-2"], er["lammps-1"],
                         "  (goal >= 1.7)"))  # fmt: skip
        print(f"LAMMPS back-end resident memory: {lammps_bytes_per_disk(20000):.0f} bytes "
              "per disk (RSS growth from 10,000 to 20,000 disks)")  # fmt: skip


def paper_biaxial(cores: int) -> None:
    """The paper-scale biaxial test's wall time (numba, every thread)."""
    from earthpressure.dem import BiaxialSpec, start_run

    print("\n== paper-scale biaxial: 9,726 disks to 15 % axial strain, 100 kPa ==")
    t0 = time.perf_counter()
    _, s = start_run(BiaxialSpec())
    wall = time.perf_counter() - t0
    print(f"wall time {wall:.1f} s (goal < 120 s); {s['steps']} steps, "
          f"{s['particle_steps_per_second']:.3e} particle-steps/s, threads {cores}; "
          f"phi_p {s['peak_friction_angle']:.2f}, "
          f"phi_r {s['residual_friction_angle']:.2f} deg")  # fmt: skip


if __name__ == "__main__":
    main()
