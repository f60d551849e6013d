"""Speed and accuracy of the analytical core, measured in one run (figures printed).

    python benchmarks/bench_core.py [--quick]

1. 10⁶ validated Coulomb Kp values (``earthpressure.coefficients.coulomb_kp``) against
   the bare numpy formula on the same arrays (goal: ratio <= 1.5).
2. Wall time of ``earthpressure solve SCENE --json`` against
   ``python -c "import numpy, pydantic, typer"`` (goal: ratio <= 1.3), median of runs.
3. Narrow-wedge vectorised sweep of 10⁶ random valid scenes: scenes per second
   (goal >= 5·10⁶/s) and the largest relative error against the brute-force reference
   (dense θ scan refined locally) on a random subsample (goal 1e-12).
4. One scalar solve through the library: ``NarrowWedge().solve(scene)`` and the
   kernel alone on one scene (goal < 20 µs), with its error against the reference.
5. Every built-in mechanism: its largest error against an independent reference
   (brute-force wedge scans, fine quadrature, the Rankine–Coulomb identity δ = β)
   on random valid scenes, and the cost of one solve.
6. log-spiral: one scalar solve interleaved with one narrow-wedge solve (ratio), the
   kernel alone (goal < 100 µs), and ``solve_many`` on random scenes of its whole domain
   (goal >= 10⁶ scenes/s), checked against scalar solves; with the load average. Active
   beside it, in the same interleaved rounds: one active ``LogSpiral.solve``, its kernel,
   one active ``Coulomb.solve`` (ratio), and ``solve_many`` on random scenes of the
   active domain, checked against scalar solves.

``--only sweep`` runs row 3 alone, ``--only log-spiral`` row 6. ``--baseline REV`` times the
narrow kernels of git revision REV interleaved with today's in every row [3a]–[3e] (per
CPU-second and wall) and says whether every result column is bit-identical (else by how
many ulp it differs), and the log-spiral's in row 6.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def best_of(f, repeat: int = 5) -> float:
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def bench_kp(n: int) -> None:
    from earthpressure.coefficients import coulomb_kp

    rng = np.random.default_rng(1)
    phi = rng.uniform(20, 45, n)
    delta = phi * rng.uniform(0, 0.66, n)
    alpha = rng.uniform(-10, 10, n)
    beta = rng.uniform(-10, 10, n)
    r = np.pi / 180
    # keep the scenes where a passive planar wedge exists (else coulomb_kp refuses them)
    ok = np.sin((phi + delta) * r) * np.sin((phi + beta) * r) < 0.999 * np.cos(
        (delta - alpha) * r
    ) * np.cos((alpha - beta) * r)
    phi, delta, alpha, beta = (np.resize(x[ok], n) for x in (phi, delta, alpha, beta))

    def bare():
        p, d, a, b = phi * r, delta * r, alpha * r, beta * r
        cda = np.cos(d - a)
        ratio = np.sin(p + d) * np.sin(p + b) / (cda * np.cos(a - b))
        return np.cos(p + a) ** 2 / (np.cos(a) ** 2 * cda * (1 - np.sqrt(ratio)) ** 2)

    t_bare = best_of(bare)
    t_val = best_of(lambda: coulomb_kp(phi, delta, alpha, beta))
    err = np.max(np.abs(coulomb_kp(phi, delta, alpha, beta) / bare() - 1))
    print(
        f"[1] Coulomb Kp, {n:.0e} values: validated {t_val * 1e3:.1f} ms, "
        f"bare {t_bare * 1e3:.1f} ms,"
        f" ratio {t_val / t_bare:.2f} (goal <= 1.5); max rel. difference {err:.1e}"
    )


def bench_cli(runs: int) -> None:
    import resource

    scene = ROOT / "examples" / "paper_base.toml"
    cmd_solve = [sys.executable, "-m", "earthpressure", "solve", str(scene), "--json"]
    cmd_base = [sys.executable, "-c", "import numpy, pydantic, typer"]

    def timed(cmd):
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)

    timed(cmd_solve), timed(cmd_base)  # warm the file cache
    ts, tb = [], []
    for _ in range(runs):  # interleaved, so that machine noise hits both alike
        ts.append(timed(cmd_solve))
        tb.append(timed(cmd_base))
    ws, wb = statistics.median(t[0] for t in ts), statistics.median(t[0] for t in tb)
    cs, cb = statistics.median(t[1] for t in ts), statistics.median(t[1] for t in tb)
    print(
        f"[2] earthpressure solve --json vs python -c 'import numpy, pydantic, typer' "
        f"(median of {runs}): wall {ws * 1e3:.0f} vs {wb * 1e3:.0f} ms, ratio {ws / wb:.2f}; "
        f"CPU {cs * 1e3:.0f} vs {cb * 1e3:.0f} ms, ratio {cs / cb:.2f} (goal <= 1.3)"
    )


def random_columns(n: int, rng: np.random.Generator, *, active: bool = False) -> dict:
    """Random valid scenes of the whole domain (passive: φ + δ, φ + δ1 < 90°; active:
    δ, δ1 <= φ), cohesionless, no softening."""
    phi = rng.uniform(1, 60, n)
    top = phi if active else np.minimum(phi, 89 - phi)
    delta = rng.uniform(0, 1, n) * top
    delta1 = rng.uniform(0, 1, n) * top
    H = rng.uniform(1, 20, n)
    B = H * 10 ** rng.uniform(-3, 2, n)
    return {
        "wall.height": H,
        "soil.unit_weight": rng.uniform(15, 22, n),
        "soil.friction_angle": phi,
        "wall.friction_angle": delta,
        "backfill.fixed_wall_friction_angle": delta1,
        "backfill.width": B,
        "backfill.surcharge": rng.choice([0.0, 10.0, 50.0], n),
        "wall.displacement": np.zeros(n),
        "soil.softening.residual_friction_angle": phi,
        "soil.softening.kappa": np.zeros(n),
        "peak_displacement": np.full(n, np.inf),
    }


def with_cohesion(cols: dict, rng: np.random.Generator) -> dict:
    """The same scenes with c in {0, 5, 20, 80} kPa and c_w, c_w1 in [0, c]."""
    n = len(cols["wall.height"])
    c = rng.choice([0.0, 5.0, 20.0, 80.0], n)
    return {
        **cols,
        "soil.cohesion": c,
        "wall.adhesion": c * rng.uniform(0, 1, n),
        "backfill.fixed_wall_adhesion": c * rng.uniform(0, 1, n),
    }


REF_KEYS = (
    "wall.height",
    "soil.unit_weight",
    "soil.friction_angle",
    "wall.friction_angle",
    "backfill.fixed_wall_friction_angle",
    "backfill.width",
    "backfill.surcharge",
)


_BASELINES: dict = {}


def baseline_mechanism(rev: str, module: str = "narrow_wedge"):
    """The ``narrow_wedge`` (or ``arching``) module of git revision ``rev``, with that
    revision's wedge_kernel.py, loaded under other module names, for before/after timings
    in one run."""
    if (rev, module) in _BASELINES:
        return _BASELINES[rev, module]
    import importlib.util
    import types

    def source(path: str) -> str:
        return subprocess.run(
            ["git", "show", f"{rev}:{path}"], cwd=ROOT, check=True, capture_output=True,
            text=True,
        ).stdout  # fmt: skip

    def load(name: str, code: str) -> types.ModuleType:
        spec = importlib.util.spec_from_loader(name, loader=None)
        assert spec is not None
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod  # before running it: dataclasses look their module up
        exec(compile(code, name, "exec"), mod.__dict__)
        return mod

    if (rev, "kernel") not in _BASELINES:
        _BASELINES[rev, "kernel"] = load(
            "ep_baseline_wedge_kernel", source("src/earthpressure/plugins/wedge_kernel.py")
        )
    kernel = _BASELINES[rev, "kernel"]
    code = source(f"src/earthpressure/plugins/{module}.py").replace(
        "earthpressure.plugins.wedge_kernel", kernel.__name__
    )
    if module != "narrow_wedge":
        code = code.replace("earthpressure.plugins.narrow_wedge", baseline_mechanism(rev).__name__)
    _BASELINES[rev, module] = load(f"ep_baseline_{module}", code)
    return _BASELINES[rev, module]


def versus(baseline: str | None, n: int, t: dict, cpu: dict, new: dict, old: dict | None) -> str:
    """The baseline's figures of a row timed by ``interleaved`` ("new", "old"): its
    scenes/s, the speed-up per CPU-second, and whether every result column is the same."""
    if baseline is None or old is None:
        return ""
    same, ulp = True, 0.0
    for k, v in new.items():
        a, b = np.asarray(v), np.asarray(old[k])
        if a.dtype.kind != "f":
            same &= bool(np.array_equal(a, b))
            continue
        eq = (a == b) | (np.isnan(a) & np.isnan(b))
        if not eq.all():
            same = False
            fin = np.isfinite(a) & np.isfinite(b) & ~eq
            if fin.any():  # (else only NaN or inf differ: an infinite number of ulp)
                ulp = max(ulp, float(np.max(np.abs(a - b)[fin] / np.spacing(np.abs(b[fin])))))
            else:
                ulp = float("inf")
    diff = "all columns bit-identical" if same else f"columns differ by <= {ulp:.0f} ulp"
    return (
        f"; {baseline}: {n / t['old']:.2e} scenes/s ({n / cpu['old']:.2e} per CPU-second), "
        f"speed-up per CPU-second {cpu['old'] / cpu['new']:.2f} (wall {t['old'] / t['new']:.2f})"
        f", {diff}"
    )


CPU: dict = {}  # best CPU time of each callable of the last ``interleaved`` call


def interleaved(fns: dict, rounds: int = 3) -> dict:
    """Best wall time of each callable over ``rounds`` rounds, the callables alternating
    within every round (machine noise hits them alike); their best CPU time (all threads
    of this process, hence load-independent scenes per CPU-second) goes to ``CPU``."""
    best = {k: float("inf") for k in fns}
    CPU.clear()
    for _ in range(rounds):
        for k, f in fns.items():
            t0, c0 = time.perf_counter(), time.process_time()
            f()
            best[k] = min(best[k], time.perf_counter() - t0)
            CPU[k] = min(CPU.get(k, float("inf")), time.process_time() - c0)
    return best


def bench_sweep(n: int, n_ref: int, baseline: str | None) -> None:
    import os

    import earthpressure as ep
    from earthpressure.plugins.arching import Arching
    from earthpressure.plugins.narrow_wedge import NarrowWedge
    from earthpressure.testing.reference import (
        _kc_planar,
        brute_force_coulomb,
        brute_force_janssen,
        brute_force_narrow,
    )

    print(f"      load average before [3]: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    rng = np.random.default_rng(7)
    mech = NarrowWedge()
    old = baseline_mechanism(baseline).NarrowWedge() if baseline else None
    cols = random_columns(n, rng)
    mech.solve_many(random_columns(1000, rng))  # warm-up
    fns = {"new": lambda: mech.solve_many(cols)}
    if old is not None:
        old.solve_many(random_columns(1000, rng))
        fns["old"] = lambda: old.solve_many(cols)
    t = interleaved(fns)
    cpu0 = dict(CPU)
    out = mech.solve_many(cols)
    idx = rng.choice(n, n_ref, replace=False)
    errs = [abs(out["thrust"][i] / brute_force_narrow(*(float(cols[k][i]) for k in REF_KEYS))[0]
                - 1) for i in idx]  # fmt: skip
    finite = bool(np.all(np.isfinite(out["thrust"])))
    base = versus(baseline, n, t, cpu0, out, old.solve_many(cols) if old else None)
    print(
        f"[3a] narrow-wedge passive kernel, {n:.0e} scenes with every parameter random: "
        f"{n / t['new']:.2e} scenes/s (goal >= 5e6/s; {n / cpu0['new']:.2e} per CPU-second)"
        f"{base}; all finite: {finite}; max rel. "
        f"error vs brute force on {n_ref} scenes: {max(errs):.1e} (goal 1e-12)"
    )
    # the same scenes with cohesion and adhesions (passive), then active ones
    ccols = with_cohesion(cols, rng)
    fns = {"new": lambda: mech.solve_many(ccols)}
    if old is not None:
        fns["old"] = lambda: old.solve_many(ccols)
    tt = interleaved(fns)
    cc = dict(CPU)
    t, cpu = tt["new"], cc["new"]
    out = mech.solve_many(ccols)
    base = versus(baseline, n, tt, cc, out, old.solve_many(ccols) if old else None)
    keys = (*REF_KEYS, "soil.cohesion", "wall.adhesion", "backfill.fixed_wall_adhesion")
    errs = [abs(out["thrust"][i] / brute_force_narrow(*(float(ccols[k][i]) for k in keys))[0]
                - 1) for i in idx[: n_ref // 2]]  # fmt: skip
    print(
        f"[3b] narrow-wedge passive kernel, c–φ with adhesions: {n / t:.2e} scenes/s "
        f"({n / cpu:.2e} per CPU-second); "
        f"max rel. error vs brute force on {n_ref // 2}: {max(errs):.1e}{base}"
    )
    acols = with_cohesion(random_columns(n, rng, active=True), rng)
    acols["soil.cohesion"] = np.where(rng.uniform(0, 1, n) < 0.5, 0.0, acols["soil.cohesion"])
    acols["wall.adhesion"] = np.minimum(acols["wall.adhesion"], acols["soil.cohesion"])
    acols["backfill.fixed_wall_adhesion"] = np.minimum(
        acols["backfill.fixed_wall_adhesion"], acols["soil.cohesion"]
    )
    a0 = {k: v for k, v in acols.items() if k not in ("soil.cohesion", "wall.adhesion")}
    fns = {
        "c0": lambda: mech.solve_many(a0, mode="active"),
        "c": lambda: mech.solve_many(acols, mode="active"),
    }
    if old is not None:
        fns["old c0"] = lambda: old.solve_many(a0, mode="active")
        fns["old c"] = lambda: old.solve_many(acols, mode="active")
    t = interleaved(fns)
    cpu = dict(CPU)
    out0 = mech.solve_many(a0, mode="active")
    out = mech.solve_many(acols, mode="active")
    e0, ec = [], []
    for i in idx[: n_ref // 2]:
        args = [float(acols[k][i]) for k in REF_KEYS]
        e0.append(abs(out0["thrust"][i] - brute_force_narrow(*args, active=True)[0])
                  / out0["thrust"][i])  # fmt: skip
        e = brute_force_narrow(*args, float(acols["soil.cohesion"][i]),
                               float(acols["wall.adhesion"][i]), active=True)[0]  # fmt: skip
        scale = 0.5 * args[1] * args[0] ** 2  # zero thrust: the error in E/(½γH²)
        ec.append(abs(out["thrust"][i] - e) / (e if e > 0 else scale))
    print(
        f"[3c] narrow-wedge active kernel: cohesionless {n / t['c0']:.2e} scenes/s "
        f"({n / cpu['c0']:.2e} per CPU-second), half of them c–φ with adhesion and cracks "
        f"{n / t['c']:.2e} scenes/s ({n / cpu['c']:.2e} per CPU-second) (goal >= 5e6/s); max "
        f"rel. error vs brute force on {n_ref // 2} each: {max(e0):.1e}, {max(ec):.1e}"
    )
    if old is not None:
        for label, key, cc in (("cohesionless", "c0", a0), ("half c–φ", "c", acols)):
            o = old.solve_many(cc, mode="active")
            new_out = out0 if key == "c0" else out
            tk = {"new": t[key], "old": t["old " + key]}
            ck = {"new": cpu[key], "old": cpu["old " + key]}
            print(f"     [3c] active {label}{versus(baseline, n, tk, ck, new_out, o)}")
    arch = Arching()
    ar = {**acols, "wall.friction_angle": acols["wall.friction_angle"]}
    fns = {"new": lambda: arch.solve_many(ar, mode="active")}
    old_arch = baseline_mechanism(baseline, "arching").Arching() if baseline else None
    if old_arch is not None:
        fns["old"] = lambda: old_arch.solve_many(ar, mode="active")
    tt = interleaved(fns)
    cc = dict(CPU)
    t, cpu = tt["new"], cc["new"]
    out = arch.solve_many(ar, mode="active")
    base = versus(
        baseline, n, tt, cc, out, old_arch.solve_many(ar, mode="active") if old_arch else None
    )
    errs = []
    for i in idx[: n_ref // 4]:
        phi, d, d1 = (
            float(ar[k][i])
            for k in (
                "soil.friction_angle",
                "wall.friction_angle",
                "backfill.fixed_wall_friction_angle",
            )
        )
        c, cw, cw1 = (float(ar[k][i]) for k in (
            "soil.cohesion", "wall.adhesion", "backfill.fixed_wall_adhesion"))  # fmt: skip
        cd = np.cos(np.radians(d))
        k = brute_force_coulomb(phi, d, 0, 0, passive=False)[0] * cd
        kc = c * _kc_planar(phi, d, cw / c, passive=False) * cd if c > 0 else 0.0
        e, _ = brute_force_janssen(
            float(ar["wall.height"][i]), float(ar["soil.unit_weight"][i]),
            float(ar["backfill.width"][i]), float(ar["backfill.surcharge"][i]), k, kc,
            np.tan(np.radians(d)), np.tan(np.radians(d1)), cw, cw1,
        )  # fmt: skip
        scale = 0.5 * float(ar["soil.unit_weight"][i]) * float(ar["wall.height"][i]) ** 2
        errs.append(abs(out["horizontal_thrust"][i] - e) / (e if e > 0 else scale))
    print(
        f"[3d] arching kernel (active, half c–φ): {n / t:.2e} scenes/s ({n / cpu:.2e} per "
        f"CPU-second) (goal >= 5e6/s); max "
        f"rel. error vs the integrated slice equation on {n_ref // 4}: {max(errs):.1e}{base}"
    )
    # the sweep a user runs: widths × displacements on the paper's scene, softening on,
    # through the public, validating ep.sweep
    m = round(n**0.5)
    scene = ep.default_scene()
    vary = {
        "backfill.width": np.linspace(1.0, 30.0, m),
        "wall.displacement": np.linspace(0.0, 1.2, m),
    }
    ep.sweep(scene, "narrow-wedge", {k: v[:10] for k, v in vary.items()})
    fns = {"new": lambda: ep.sweep(scene, "narrow-wedge", vary)}
    if baseline:
        host = ep.PluginHost(
            load_entrypoints=False, plugins=[("old", baseline_mechanism(baseline))]
        )
        old_scene = scene.with_values({"soil.softening.kp1_angle": "softened"})
        fns["old"] = lambda: ep.sweep(old_scene, "narrow-wedge", vary, host=host)
        fns["new softened"] = lambda: ep.sweep(old_scene, "narrow-wedge", vary)
        # the same scene (a baseline that knows soil.softening.kp1_angle)
        fns["old default"] = lambda: ep.sweep(scene, "narrow-wedge", vary, host=host)
    t = interleaved(fns)
    cpu = dict(CPU)
    res = ep.sweep(scene, "narrow-wedge", vary)
    errs = []
    for i in rng.choice(m * m, n_ref // 4, replace=False):
        s = scene.with_values(
            {
                "backfill.width": float(res["backfill.width"][i]),
                "wall.displacement": float(res["wall.displacement"][i]),
            }
        )
        errs.append(abs(res["thrust"][i] / mech.solve(s).thrust - 1))
    base = ""
    if baseline:
        same = np.array_equal(
            fns["old"]()["thrust"], ep.sweep(old_scene, "narrow-wedge", vary)["thrust"]
        )
        o = ep.sweep(scene, "narrow-wedge", vary, host=host)
        tk = {"new": t["new"], "old": t["old default"]}
        ck = {"new": cpu["new"], "old": cpu["old default"]}
        base = versus(baseline, m * m, tk, ck, res, o) + (
            f"; with kp1_angle = softened (a baseline from before that option): {baseline} "
            f"{m * m / t['old']:.2e} scenes/s, this code {m * m / t['new softened']:.2e} "
            f"(speed-up {t['old'] / t['new softened']:.2f}, thrust bit-identical: {same})"
        )
    print(
        f"[3e] ep.sweep width × displacement ({m}×{m} = {m * m:.0e} scenes, softening on): "
        f"{m * m / t['new']:.2e} scenes/s (goal >= 5e6/s; {m * m / cpu['new']:.2e} per "
        f"CPU-second){base}; max rel. difference from "
        f"scalar solves on {n_ref // 4} rows: {max(errs):.1e}"
    )
    print(f"      load average after [3]: {os.getloadavg()[0]:.2f}")


def bench_scalar(n: int) -> None:
    import earthpressure as ep
    from earthpressure.core.models import scene_columns
    from earthpressure.plugins.narrow_wedge import NarrowWedge
    from earthpressure.testing.reference import brute_force_wedge

    scene = ep.default_scene()
    mech = NarrowWedge()
    mech.solve(scene)
    t = best_of(lambda: [mech.solve(scene) for _ in range(n)]) / n
    cols = scene_columns(scene)
    tk = best_of(lambda: [mech.solve_many(cols) for _ in range(n)]) / n
    te = best_of(lambda: [ep.solve(scene) for _ in range(n)]) / n
    e, _ = brute_force_wedge(8.0, 18.5, 33.0, 11.0, 11.0, 4.0)
    err = abs(mech.solve(scene).thrust / e - 1)
    print(
        f"[4] one scalar solve: NarrowWedge().solve {t * 1e6:.1f} µs, the numpy kernel on "
        f"one scene {tk * 1e6:.1f} µs, ep.solve(auto) {te * 1e6:.1f} µs (goal < 20 µs); rel. error "
        f"vs brute force {err:.1e}"
    )
    # active and c–φ scenes are solved one at a time through the numpy kernel
    active = scene.with_values({"mode": "active", "soil.softening": None, "soil.cohesion": 10.0})
    clay = scene.with_values({"soil.cohesion": 10.0})
    ta = best_of(lambda: [mech.solve(active) for _ in range(n // 4)]) / (n // 4)
    tc = best_of(lambda: [mech.solve(clay) for _ in range(n // 4)]) / (n // 4)
    from earthpressure.plugins.arching import Arching

    arch = Arching()
    tj = best_of(lambda: [arch.solve(active) for _ in range(n // 4)]) / (n // 4)
    print(
        f"    one solve through the numpy kernels: narrow-wedge active c–φ {ta * 1e6:.0f} µs, "
        f"passive c–φ {tc * 1e6:.0f} µs, arching {tj * 1e6:.0f} µs"
    )


def bench_mechanisms(n: int) -> None:
    """Every built-in mechanism: largest relative error against an independent reference
    over n random valid scenes, and the cost of one solve."""
    import math
    import timeit

    import earthpressure as ep
    from earthpressure.testing.reference import brute_force_coulomb, brute_force_wedge

    rng = np.random.default_rng(11)
    host = ep.default_host()
    rows = []

    def scene(mode, **kw):
        d = {
            "mode": mode,
            "wall": {
                "height": kw.pop("H", 6.0),
                "friction_angle": kw.pop("d", 0.0),
                "batter": kw.pop("a", 0.0),
            },
            "soil": {
                "unit_weight": 19.0,
                "friction_angle": kw.pop("phi"),
                "cohesion": kw.pop("c", 0.0),
            },
            "backfill": {"slope": kw.pop("b", 0.0), "surcharge": kw.pop("q", 0.0)},
        }
        if "B" in kw:
            d["backfill"]["width"] = kw.pop("B")
        return ep.Scene.model_validate(d)

    def run(name, mech, make, ref):
        errs, scenes = [], []
        while len(scenes) < n:
            s = make()
            if host.mechanism(mech).applies(s):
                scenes.append(s)
        m = host.mechanism(mech)
        for s in scenes:
            e_ref = ref(s)
            # relative error; where the reference thrust is 0 (a tension crack over the
            # whole wall), the error in E/(½γH²) instead
            scale = abs(e_ref) if e_ref != 0 else 0.5 * 19.0 * s.wall.height**2
            errs.append(abs(m.solve(s).thrust - e_ref) / scale)
        t = min(timeit.repeat(lambda: m.solve(scenes[0]), number=200, repeat=3)) / 200
        rows.append((name, max(errs), t))

    def coulomb_ref(s):
        k, _ = brute_force_coulomb(
            s.soil.friction_angle,
            s.wall.friction_angle,
            s.wall.batter,
            s.backfill.slope,
            passive=s.mode == "passive",
        )
        a, b = math.radians(s.wall.batter), math.radians(s.backfill.slope)
        H = s.wall.height
        return k * (
            0.5 * 19 * H * H
            + s.backfill.surcharge * H * math.cos(a) * math.cos(b) / math.cos(a - b)
        )

    def coul(mode):
        phi = rng.uniform(15, 45)
        return scene(
            mode,
            phi=phi,
            d=rng.uniform(0, 0.66) * phi,
            a=rng.uniform(-10, 10),
            b=rng.uniform(-10, 0.8 * phi if mode == "active" else 10),
            q=rng.choice([0.0, 20.0]),
        )

    run("coulomb active", "coulomb", lambda: coul("active"), coulomb_ref)
    run("coulomb passive", "coulomb", lambda: coul("passive"), coulomb_ref)

    def rankine_level_ref(s):
        # p(z) = max(0, Ka(γz + q) − 2c√Ka), trapezoids on 2·10⁶ points (their error at
        # the tension-crack kink, ~1e-11 relative, bounds what this row can show)
        ka = math.tan(math.radians(45 - s.soil.friction_angle / 2)) ** 2
        z = np.linspace(0, s.wall.height, 2_000_001)
        p = np.maximum(
            ka * (19 * z + s.backfill.surcharge) - 2 * s.soil.cohesion * math.sqrt(ka), 0
        )
        return float(np.trapezoid(p, z))

    run(
        "rankine c-φ level",
        "rankine",
        lambda: scene(
            "active", phi=rng.uniform(15, 40), c=rng.uniform(0, 30), q=rng.choice([0.0, 20.0])
        ),
        rankine_level_ref,
    )

    def rankine_slope_ref(s):  # Rankine on a slope = Coulomb with δ = β (vertical wall)
        k, _ = brute_force_coulomb(
            s.soil.friction_angle, s.backfill.slope, 0.0, s.backfill.slope, passive=False
        )
        return k * 0.5 * 19 * s.wall.height**2

    def slope_scene():
        phi = rng.uniform(15, 40)
        return scene("active", phi=phi, b=rng.uniform(0, 0.9) * phi)

    run("rankine sloping", "rankine", slope_scene, rankine_slope_ref)
    run(
        "at-rest",
        "at-rest",
        lambda: scene("at-rest", phi=rng.uniform(15, 45)),
        lambda s: (1 - math.sin(math.radians(s.soil.friction_angle))) * 0.5 * 19 * 36,
    )

    def nw():
        phi = rng.uniform(15, 45)
        return scene(
            "passive",
            phi=phi,
            d=rng.uniform(0, 0.66) * phi,
            B=rng.uniform(0.5, 30),
            q=rng.choice([0.0, 20.0]),
        )

    run(
        "narrow-wedge",
        "narrow-wedge",
        nw,
        lambda s: brute_force_wedge(
            s.wall.height,
            19.0,
            s.soil.friction_angle,
            s.wall.friction_angle,
            s.fixed_wall_friction_angle,
            s.backfill.width,
            s.backfill.surcharge,
        )[0],
    )
    from earthpressure.testing.reference import (
        _kc_planar,
        brute_force_janssen,
        brute_force_narrow_scene,
    )

    def narrow_ref(s):
        return brute_force_narrow_scene(s)[0]

    def clay(mode):
        def make():
            s = nw().with_values({"mode": mode})
            c = float(rng.choice([0.0, 5.0, 20.0]))
            return s.with_values({"soil.cohesion": c, "wall.adhesion": c * rng.uniform(0, 1)})

        return make

    run("narrow-wedge c-φ", "narrow-wedge", clay("passive"), narrow_ref)
    run("narrow-wedge active", "narrow-wedge", clay("active"), narrow_ref)

    def janssen_ref(s):
        phi, d = s.soil.friction_angle, s.wall.friction_angle
        cd = math.cos(math.radians(d))
        k = brute_force_coulomb(phi, d, 0, 0, passive=False)[0] * cd
        c = s.soil.cohesion
        kc = c * _kc_planar(phi, d, s.wall.adhesion / c, passive=False) * cd if c > 0 else 0.0
        e, _ = brute_force_janssen(
            s.wall.height, 19.0, s.backfill.width, s.backfill.surcharge, k, kc,
            math.tan(math.radians(d)), math.tan(math.radians(s.fixed_wall_friction_angle)),
            s.wall.adhesion, s.fixed_wall_adhesion,
        )  # fmt: skip
        return e / cd

    run("arching", "arching", clay("active"), janssen_ref)
    print(
        f"[5] every built-in mechanism on {n} random valid scenes: largest relative error "
        "against an independent reference, and the cost of one solve()"
    )
    for name, err, t in rows:
        print(f"      {name:20s} max rel. error {err:8.1e}   {t * 1e6:7.1f} µs/solve")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="smaller sizes (smoke run)")
    ap.add_argument(
        "--baseline",
        metavar="REV",
        default=None,
        help="also time the narrow wedge of git revision REV (e.g. main) in the same run",
    )
    ap.add_argument(
        "--only", choices=["sweep", "log-spiral"], default=None, help="run only this part"
    )
    a = ap.parse_args()
    if a.only == "sweep":
        bench_sweep(10**5 if a.quick else 10**6, 50 if a.quick else 400, a.baseline)
        return
    if a.only == "log-spiral":
        bench_log_spiral(10**4 if a.quick else 10**5, 200 if a.quick else 1000, a.baseline)
        return
    n = 10**5 if a.quick else 10**6
    bench_kp(n)
    bench_cli(3 if a.quick else 11)
    bench_sweep(n, 50 if a.quick else 400, a.baseline)
    bench_scalar(200 if a.quick else 2000)
    bench_mechanisms(20 if a.quick else 200)
    bench_log_spiral(10**4 if a.quick else 10**5, 200 if a.quick else 1000, a.baseline)


def baseline_log_spiral(rev: str):
    """The ``log_spiral`` module of git revision ``rev`` (loaded under another name), for
    before/after timings in one run."""
    import importlib.util

    code = subprocess.run(
        ["git", "show", f"{rev}:src/earthpressure/plugins/log_spiral.py"], cwd=ROOT,
        check=True, capture_output=True, text=True,
    ).stdout  # fmt: skip
    spec = importlib.util.spec_from_loader("ep_baseline_log_spiral", loader=None)
    assert spec is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # before running it: dataclasses look their module up
    exec(compile(code, spec.name, "exec"), mod.__dict__)
    return mod


def bench_log_spiral(n: int, n_scalar: int, baseline: str | None = None) -> None:
    """[6] log-spiral: one scalar solve through the library, interleaved with one
    narrow-wedge solve (ratio), and the kernel alone; solve_many on n random scenes of
    the whole domain (φ, δ, α, β, q, c); the largest difference from scalar solves.
    With ``baseline`` (a git revision), the kernels of that revision are timed in the
    same run, interleaved with today's, on the same scenes (ratios, largest difference)."""
    import os

    import earthpressure as ep
    from earthpressure.core.models import scene_columns
    from earthpressure.plugins.classical import Coulomb
    from earthpressure.plugins.log_spiral import (
        ACTIVE_DOMAIN,
        DOMAIN,
        LogSpiral,
        solve_spiral_active_scalar,
        solve_spiral_scalar,
    )
    from earthpressure.plugins.narrow_wedge import NarrowWedge

    load0 = os.getloadavg()[0]
    m, nw = LogSpiral(), NarrowWedge()
    s = ep.Scene.model_validate(
        {"mode": "passive", "wall": {"height": 6, "friction_angle": 20},
         "soil": {"unit_weight": 19, "friction_angle": 30}}
    )  # fmt: skip
    base = ep.default_scene()
    cs = scene_columns(s)
    sa = s.model_copy(update={"mode": "active"})  # φ = 30°, δ = 20°: Θ* = 10.9°
    csa, co = scene_columns(sa), Coulomb()
    # c–φ with a tension crack (c = 20 kPa, q = 10 kPa: crack 3.1 m of 6)
    sc = sa.with_values({"soil.cohesion": 20.0, "backfill.surcharge": 10.0})
    m.solve(s), nw.solve(base), solve_spiral_scalar(cs)
    m.solve(sa), co.solve(sa), solve_spiral_active_scalar(csa), m.solve(sc)
    # interleaved, so that machine noise hits all alike; batches of `per` calls short
    # enough (~ms) to fit in one time slice of a shared machine: the best batch is the
    # cost, and the CPU time of the best batch is printed beside it
    per = n_scalar // 7 + 1
    best = interleaved(
        {
            "ls": lambda: [m.solve(s) for _ in range(per)],
            "nw": lambda: [nw.solve(base) for _ in range(per)],
            "k": lambda: [solve_spiral_scalar(cs) for _ in range(per)],
            "la": lambda: [m.solve(sa) for _ in range(per)],
            "ka": lambda: [solve_spiral_active_scalar(csa) for _ in range(per)],
            "co": lambda: [co.solve(sa) for _ in range(per)],
            "lc": lambda: [m.solve(sc) for _ in range(max(per // 10, 1))],
        },
        rounds=7,
    )
    tlc, clc = best["lc"] / max(per // 10, 1), CPU["lc"] / max(per // 10, 1)
    t1, t2, t3 = (best[k] / per for k in ("ls", "nw", "k"))
    c1, c3 = CPU["ls"] / per, CPU["k"] / per
    ta, tka, tco = (best[k] / per for k in ("la", "ka", "co"))
    ca, cka = CPU["la"] / per, CPU["ka"] / per
    rng = np.random.default_rng(3)
    cols = {k: np.full(n, v) for k, v in cs.items()}
    phi = rng.uniform(*DOMAIN["friction_angle"], n)
    cols["soil.friction_angle"] = phi
    cols["wall.friction_angle"] = phi * rng.uniform(0, 1, n)
    cols["wall.batter"] = rng.uniform(*DOMAIN["batter"], n)
    cols["backfill.slope"] = phi * rng.uniform(*DOMAIN["slope_over_phi"], n)
    cols["backfill.surcharge"] = rng.choice([0.0, 10.0, 50.0], n)
    m.solve_many({k: v[:1000] for k, v in cols.items()}, mode="passive")  # warm-up
    t = best_of(lambda: m.solve_many(cols, mode="passive"), repeat=2)
    out = m.solve_many(cols, mode="passive")
    errs = []
    for i in rng.choice(n, 200, replace=False):
        ci = {k: float(v[i]) for k, v in cols.items()}
        errs.append(abs(out["thrust"][i] / solve_spiral_scalar(ci).thrust - 1))
    if baseline is not None:
        from earthpressure.plugins.log_spiral import solve_spiral

        old = baseline_log_spiral(baseline)
        nb = min(n, 2 * 10**4)
        sub = {k: v[:nb] for k, v in cols.items()}
        sub0 = dict(sub, **{"backfill.surcharge": np.zeros(nb)})
        for label, cc in (("q in {0, 10, 50}", sub), ("q = 0", sub0)):
            best = interleaved(
                {"old": lambda cc=cc: old.solve_spiral(cc), "new": lambda cc=cc: solve_spiral(cc)}
            )
            cpu = dict(CPU)
            diff = np.nanmax(np.abs(solve_spiral(cc).thrust / old.solve_spiral(cc).thrust - 1))
            print(
                f"[6] solve_spiral on {nb:.0e} scenes, {label}: {baseline} {nb / best['old']:.3g}"
                f" scenes/s, now {nb / best['new']:.3g} scenes/s (ratio "
                f"{best['old'] / best['new']:.2f}); per CPU-second {nb / cpu['old']:.3g} → "
                f"{nb / cpu['new']:.3g} (ratio {cpu['old'] / cpu['new']:.2f}); max rel. "
                f"difference {diff:.1e}"
            )
        fns = {
            "old": lambda: [old.solve_spiral_scalar(cs) for _ in range(per)],
            "new": lambda: [solve_spiral_scalar(cs) for _ in range(per)],
        }
        best = interleaved(fns, rounds=7)
        to, tn = best["old"] / per, best["new"] / per
        co, cn = CPU["old"] / per, CPU["new"] / per
        print(
            f"[6] solve_spiral_scalar: {baseline} {to * 1e6:.0f} µs, now {tn * 1e6:.0f} µs "
            f"(ratio {to / tn:.2f}); CPU time {co * 1e6:.0f} → {cn * 1e6:.0f} µs"
        )
    # active: random scenes of the active domain (δ from max(0, β) to φ)
    ca_cols = {k: np.full(n, v) for k, v in csa.items()}
    phi = rng.uniform(*ACTIVE_DOMAIN["friction_angle"], n)
    beta = phi * rng.uniform(*ACTIVE_DOMAIN["slope_over_phi"], n)
    dmin = np.maximum(beta, 0.0)
    ca_cols["soil.friction_angle"] = phi
    ca_cols["backfill.slope"] = beta
    ca_cols["wall.friction_angle"] = dmin + rng.uniform(0, 1, n) * (phi - dmin)
    ca_cols["wall.batter"] = rng.uniform(*ACTIVE_DOMAIN["batter"], n)
    ca_cols["backfill.surcharge"] = rng.choice([0.0, 10.0, 50.0], n)
    # c–φ rows on level ground, half of them with a tension crack, vectorised
    nc = max(n // 100, 100)
    cc_cols = {k: v[:nc].copy() for k, v in ca_cols.items()}
    cc_cols["backfill.slope"] = np.zeros(nc)
    cc_cols["wall.friction_angle"] = cc_cols["soil.friction_angle"] * rng.uniform(0, 1, nc)
    cc_cols["soil.cohesion"] = rng.uniform(0.0, 20.0, nc)
    tcc = best_of(lambda: m.solve_many(cc_cols, mode="active"), repeat=2)
    ncrack = int(np.sum(m.solve_many(cc_cols, mode="active")["tension_crack_depth"] > 0))
    m.solve_many({k: v[:1000] for k, v in ca_cols.items()}, mode="active")  # warm-up
    bm = interleaved(
        {"p": lambda: m.solve_many(cols, mode="passive"),
         "a": lambda: m.solve_many(ca_cols, mode="active")},
        rounds=2,
    )  # fmt: skip
    tam, tpm = bm["a"], bm["p"]
    outa = m.solve_many(ca_cols, mode="active")
    erra = []
    for i in rng.choice(n, 200, replace=False):
        ci = {k: float(v[i]) for k, v in ca_cols.items()}
        erra.append(abs(outa["thrust"][i] / solve_spiral_active_scalar(ci).thrust - 1))
    load1 = os.getloadavg()[0]
    print(
        f"[6] log-spiral active (same rounds): one LogSpiral.solve {ta * 1e6:.0f} µs (CPU "
        f"{ca * 1e6:.0f} µs), Coulomb.solve {tco * 1e6:.0f} µs (ratio {ta / tco:.1f}), "
        f"kernel alone {tka * 1e6:.0f} µs (CPU {cka * 1e6:.0f} µs), ratio to the passive "
        f"kernel {tka / t3:.2f}; solve_many on {n:.0e} random scenes of the active domain "
        f"{n / tam:.2e} scenes/s (passive, interleaved: {n / tpm:.2e}); max rel. "
        f"difference from scalar solves on 200 rows {max(erra):.1e}"
    )
    print(
        f"[6] log-spiral active c–φ: one solve with a tension crack {tlc * 1e3:.2f} ms (CPU "
        f"{clc * 1e3:.2f} ms); solve_many on {nc} c–φ rows ({ncrack} with a crack) "
        f"{nc / tcc:.3g} rows/s"
    )
    print(
        f"[6] log-spiral (load {load0:.1f} → {load1:.1f} on {os.cpu_count()} cores): one "
        f"LogSpiral.solve {t1 * 1e6:.0f} µs (CPU {c1 * 1e6:.0f} µs), NarrowWedge.solve "
        f"{t2 * 1e6:.0f} µs (ratio {t1 / t2:.1f}), kernel alone {t3 * 1e6:.0f} µs (CPU "
        f"{c3 * 1e6:.0f} µs; goal < 100 µs); solve_many on "
        f"{n:.0e} random scenes of the domain {n / t:.2e} scenes/s (goal >= 1e6/s); max rel. "
        f"difference from scalar solves on 200 rows {max(errs):.1e}"
    )


if __name__ == "__main__":
    main()
