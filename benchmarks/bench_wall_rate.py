"""Convergence of the DEM retaining-wall test in loading rate (issue 11 item 1): a slow
benchmark (tens of minutes to hours on 2 shared cores).

For the ``paper`` preset (17,463 disks, H = 5 m, B = 3 m, to 0.1H) the target inertial
number I is halved from ``--start`` ``--halvings`` times; each run's peak thrust, Sp/H, the
post-peak slip angle θ, the post-peak minimum and its run time are printed, with the change
of the peak between consecutive rates. Stop criterion: a change below 3 % between the last
two; otherwise (and always, as a check) the peak is extrapolated to I → 0 from the last
three rates (Richardson with the observed order; the error stated is the difference to
the extrapolation from a first-order fit of the last two). ``--seeds`` repeats given rates
with other specimens (the scatter of one realization). Every seed with two or more rates
gets its own changes and stop criterion, with three or more its own extrapolation; over
the seeds: mean ± sd at every rate they all ran, the mean of their extrapolations (error:
the seeds' sd and the largest extrapolation error in quadrature) and, with ``--compare``,
the extrapolated peak over each seed's narrow wedge.

Each run keeps its final state as ``OUT/<label>/checkpoint.npz`` (engine, histories,
displacement snapshots): ``--analyse-only`` re-analyses them with the current code (for
example after a change of the slip-surface detector) without running the DEM again; a run
whose checkpoint exists is not run again.

    python benchmarks/bench_wall_rate.py --out runs/rate [--start 6.25e-5] [--halvings 2]
        [--seeds 1] [--seed-rates 3.125e-5] [--threads 2] [--analyse-only] [--json-out F]

Figures are printed (and written as JSON), not asserted.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

KEEP = (
    "seed",
    "particles",
    "inertial_number",
    "wall_speed",
    "peak_found",
    "peak_thrust",
    "peak_displacement",
    "peak_displacement_ratio",
    "post_peak_extreme",
    "post_peak_extreme_displacement",
    "slip_angle",
    "slip_start",
    "slip_residual",
    "slip_angle_heel_plane",
    "slip_residual_heel_plane",
    "fixed_wall_depth",
    "slip_angles_later",
    "final_thrust",
    "at_rest_thrust",
    "fixed_wall_peak",
    "wall_time",
    "time_generation",
    "time_settling",
    "time_push",
    "steps",
    "load",
)


def label(inum: float, seed: int, smax: float | None = None) -> str:
    return f"I={inum:g}_seed={seed}" + ("" if smax is None else f"_S={smax:g}H")


def load() -> str:
    try:
        return Path("/proc/loadavg").read_text().split(" ", 3)[:3].__str__()
    except OSError:  # pragma: no cover - not Linux
        return "?"


def calibration(run: Any, out: Path, seed: int) -> dict[str, Any]:
    """The biaxial calibration (φp, φr, κ) of a seed's disks, computed once per seed
    (``OUT/calibration_seed<S>.json``): it does not depend on the wall's speed."""
    from earthpressure.dem.theory import calibrate_material
    from earthpressure.errors import SimulationError

    f = out / f"calibration_seed{seed}.json"
    if not f.exists():
        t0 = time.perf_counter()
        strain = run.p["calibration_axial_strain"]
        try:
            cal = calibrate_material(run, out / f"calibration_seed{seed}")
        except SimulationError as exc:  # a specimen that reaches its residual later
            if exc.cause != "calibration" or strain >= 0.2:
                raise
            print(f"seed {seed}: {exc}; calibrating again to 20 % axial strain", flush=True)
            run.p["calibration_axial_strain"] = strain = 0.2
            cal = calibrate_material(run, out / f"calibration_seed{seed}")
        cal["axial_strain"] = strain
        cal["elapsed"] = time.perf_counter() - t0
        f.write_text(json.dumps(cal, indent=1))
    out_: dict[str, Any] = json.loads(f.read_text())
    return out_


def run_one(
    inum: float,
    seed: int,
    out: Path,
    threads: int,
    smax: float | None = None,
    compare: bool = False,
) -> dict[str, Any]:
    """Run (unless its checkpoint exists) and analyse one rate and seed (to ``smax``·H,
    default the preset's 0.1H)."""
    from earthpressure.dem import start_run, wall_spec
    from earthpressure.dem.experiments.retaining_wall import RetainingWallRun
    from earthpressure.dem.runner import get_backend

    d = out / label(inum, seed, smax)
    ck = d / "checkpoint.npz"
    options = {"threads": threads} if threads else {}
    info_f = d / "run_info.json"
    if not info_f.exists():  # not finished: run it, or continue a stopped run
        d.mkdir(parents=True, exist_ok=True)
        l0 = load()
        t0 = time.perf_counter()
        extra = {} if smax is None else {"max_displacement": smax}
        spec = wall_spec("paper", inertial_number=inum, seed=seed, vtk_every=0, **extra)
        if ck.exists():
            run, _ = start_run(resume=ck, options=options)
        else:
            run, _ = start_run(spec, out_dir=d, options=options)
        elapsed = time.perf_counter() - t0
        run.checkpoint()  # the final state, for re-analysis
        info_f.write_text(json.dumps({"elapsed": elapsed, "load_start": l0, "load_end": load()}))
    info = json.loads(info_f.read_text()) if info_f.exists() else {}
    run = RetainingWallRun.resume(ck, get_backend("numba"), d, None, options)
    s = run.summary()
    s["seed"] = seed
    s["load"] = [info.get("load_start"), info.get("load_end")]
    run.write(s)
    keep = {k: s.get(k) for k in KEEP}
    keep["inertial_number"] = inum  # the target (the summary's is recomputed: rounding)
    wk = ("from_displacement", "to_displacement", "slip_angle", "slip_start", "residual_rms",
          "slip_angle_heel_plane", "residual_rms_heel_plane", "fixed_wall_depth",
          "slip_angle_by_threshold", "slip_start_by_threshold")  # fmt: skip
    f = run._fields
    keep["windows"] = [{k: w.get(k) for k in wk} for w in f["windows"]]
    for name in ("cumulative", "post_peak"):
        keep[name] = {k: f[name].get(k) for k in wk} if f.get(name) else None
    keep["at_rest_profile"] = run.user_profiles()[0]
    keep["unit_weight"] = s["unit_weight"]
    if compare:  # the theory on this run's scene (its γ, Sp) with its seed's calibration
        from earthpressure.dem.theory import compare_with_theory

        comp = compare_with_theory(run, s, d, calibration=calibration(run, out, seed))
        keep["compare"] = {k: comp[k] for k in ("mechanisms", "table", "calibration")}
        keep["compare"]["softened_branch"] = comp.get("softened_branch")
        keep["compare"]["narrow_wedge"] = comp.get("narrow_wedge")
    return keep


#: below this observed order the three points show no convergence to extrapolate from
MIN_ORDER = 0.3


def richardson(i: list[float], f: list[float]) -> dict[str, float | None]:
    """F(I) = F0 + c·I^p through the last three points of a halving sequence (I, I/2,
    I/4): p = log2((F1 − F2)/(F2 − F3)), F0 = F3 − (F2 − F3)/(2^p − 1). The error stated
    is |F0 − F0_lin|, F0_lin the first-order (p = 1) extrapolation of the last two. With
    the changes not shrinking by at least 2^MIN_ORDER per halving (or of mixed sign) there
    is nothing to extrapolate: F0 and its error are None."""
    f1, f2, f3 = f[-3:]
    lin = f3 - (f2 - f3)
    d12, d23 = f1 - f2, f2 - f3
    if d23 == 0 or d12 / d23 < 2.0**MIN_ORDER:
        p = math.log2(d12 / d23) if d23 != 0 and d12 / d23 > 0 else None
        return {"order": p, "extrapolated": None, "first_order": lin, "error": None}
    p = math.log2(d12 / d23)
    f0 = f3 - d23 / (2.0**p - 1.0)
    return {"order": p, "extrapolated": f0, "first_order": lin, "error": abs(f0 - lin)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--start", type=float, default=6.25e-5, help="first target I")
    ap.add_argument("--halvings", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1, help="seed of the halving sequence")
    ap.add_argument("--seeds", default="", help="more seeds, e.g. 2,3")
    ap.add_argument("--seed-rates", default="", help="the rates run with --seeds")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument(
        "--runs",
        default="",
        help="instead of the sequence: I:seed[:S/H] items, e.g. 1.5625e-5:1:0.07,6.25e-5:2",
    )
    ap.add_argument("--analyse-only", action="store_true", help="only runs already done")
    ap.add_argument(
        "--compare", action="store_true", help="and the theory (a biaxial calibration per seed)"
    )
    ap.add_argument("--json-out", type=Path, default=None)
    a = ap.parse_args()
    rates = [a.start / 2**k for k in range(a.halvings + 1)]
    todo: list[tuple[float, int, float | None]] = [(r, a.seed, None) for r in rates]
    seeds = [int(s) for s in a.seeds.split(",") if s]
    srates = [float(r) for r in a.seed_rates.split(",") if r] or rates[-1:]
    todo += [(r, s, None) for s in seeds for r in srates]
    if a.runs:
        todo = []
        for item in a.runs.split(","):
            f = item.split(":")
            todo.append((float(f[0]), int(f[1]), float(f[2]) if len(f) > 2 else None))
    if a.analyse_only:  # every run in --out
        todo = []
        for ck in sorted(a.out.glob("I=*_seed=*/run_info.json")):  # finished runs
            f = dict(kv.split("=") for kv in ck.parent.name.split("_"))
            sm = float(f["S"].rstrip("H")) if "S" in f else None
            todo.append((float(f["I"]), int(f["seed"]), sm))
    rows = []
    for inum, seed, smax in todo:
        r = run_one(inum, seed, a.out, a.threads, smax, a.compare)
        rows.append(r)
        kn = 1e3
        th = r["slip_angle"]
        mn = r["post_peak_extreme"]
        print(
            f"I={inum:9.4e} seed={seed}: peak {r['peak_thrust'] / kn:7.1f} kN/m "
            f"(found {r['peak_found']}) Sp/H {r['peak_displacement_ratio']:.4f} "
            f"theta {'—' if th is None else f'{th:.1f}'} deg  post-peak min "
            f"{'—' if mn is None else f'{mn / kn:.1f}'} kN/m  time {r['wall_time']:.0f} s "
            f"(load {r['load']})",
            flush=True,
        )
        for w in [r["cumulative"], *r["windows"], r["post_peak"]]:
            if w and w["slip_angle"] is not None:
                print(
                    f"    S {w['from_displacement']:.3f}->{w['to_displacement']:.3f} m: theta "
                    f"{w['slip_angle']:.1f} from {w['slip_start']:.2f} m along the base "
                    f"(rms {w['residual_rms']:.3f} m; heel plane {w['slip_angle_heel_plane']:.1f}"
                    f", rms {w['residual_rms_heel_plane']:.3f}), fixed-wall depth "
                    f"{w['fixed_wall_depth']:.2f} m",
                    flush=True,
                )
    out: dict[str, Any] = {"runs": rows, "seeds": {}}
    for seed in sorted({r["seed"] for r in rows}):
        chain = {r["inertial_number"]: r for r in rows if r["seed"] == seed}  # one per rate
        out["seeds"][seed] = study_of_seed(
            seed, sorted(chain.values(), key=lambda r: -r["inertial_number"])
        )
    across_seeds(out)
    if a.json_out:
        a.json_out.write_text(json.dumps(out, indent=1))


#: the figures extrapolated to I → 0
EXTRAPOLATED = ("peak_thrust", "peak_displacement_ratio", "post_peak_extreme", "slip_angle")


def narrow_wedge_peak(r: dict[str, Any]) -> float | None:
    """The narrow wedge's horizontal thrust on a run's scene (with --compare) in N/m, as
    the DEM's ``peak_thrust``; or None."""
    nw = (r.get("compare") or {}).get("narrow_wedge") or {}
    v = nw.get("horizontal_thrust")  # kN/m
    return 1e3 * float(v) if isinstance(v, int | float) else None


def study_of_seed(seed: int, chain: list[dict[str, Any]]) -> dict[str, Any]:
    """One seed's halving sequence (fastest first): the change of the peak per halving,
    the stop criterion and, from the last three rates, the extrapolation to I → 0."""
    res: dict[str, Any] = {"rates": [r["inertial_number"] for r in chain]}
    if len(chain) >= 2:
        print(f"\nseed {seed}: change of the peak per halving")
        for r0, r1 in itertools.pairwise(chain):
            ch = (r1["peak_thrust"] - r0["peak_thrust"]) / r0["peak_thrust"]
            print(f"  I {r0['inertial_number']:.4e} -> {r1['inertial_number']:.4e}: {ch:+.1%}")
        last = (chain[-1]["peak_thrust"] - chain[-2]["peak_thrust"]) / chain[-2]["peak_thrust"]
        res["last_change"] = last
        res["converged"] = abs(last) < 0.03
        print(f"  converged (|change| < 3 %): {res['converged']}")
    if len(chain) >= 3:
        ext = {}
        for k in EXTRAPOLATED:
            vals = [r[k] for r in chain]
            if any(v is None for v in vals[-3:]):
                continue
            ext[k] = richardson([r["inertial_number"] for r in chain], vals)
            e = ext[k]
            order = "—" if e["order"] is None else f"{e['order']:.2f}"
            if e["extrapolated"] is None:
                print(f"  I -> 0, {k}: not converging (order {order}); no extrapolation")
            else:
                print(f"  I -> 0, {k}: {e['extrapolated']:.6g} ± {e['error']:.3g} (order {order})")
        res["extrapolation"] = ext
    nw = narrow_wedge_peak(chain[-1]) if chain else None
    if nw is not None:
        res["narrow_wedge_peak"] = nw
    return res


def mean_sd(xs: list[float]) -> tuple[float, float]:
    m = sum(xs) / len(xs)
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1)) if len(xs) > 1 else 0.0
    return m, sd


def across_seeds(out: dict[str, Any]) -> None:
    """Mean ± sd over the seeds at every rate all of them ran, and of their
    extrapolations (the error of the mean's extrapolation: the seeds' sd and the largest
    extrapolation error, added in quadrature)."""
    seeds = out["seeds"]
    if len(seeds) < 2:
        return
    rows = out["runs"]
    common = set.intersection(
        *({r["inertial_number"] for r in rows if r["seed"] == s} for s in seeds)
    )
    summary: dict[str, Any] = {"at_rate": {}, "extrapolated": {}}
    print(f"\nacross seeds {sorted(seeds)}:")
    for inum in sorted(common, reverse=True):
        at = {}
        for k in EXTRAPOLATED:
            vals = [r[k] for r in rows if r["inertial_number"] == inum and r[k] is not None]
            if len(vals) == len(seeds):
                at[k] = mean_sd(vals)
        summary["at_rate"][inum] = at
        pk = at.get("peak_thrust")
        if pk:
            print(f"  I {inum:.4e}: peak {pk[0] / 1e3:.1f} ± {pk[1] / 1e3:.1f} kN/m")
    for k in EXTRAPOLATED:
        ex = [s.get("extrapolation", {}).get(k) for s in seeds.values()]
        if len(ex) < 2 or any(e is None or e["extrapolated"] is None for e in ex):
            continue
        m, sd = mean_sd([e["extrapolated"] for e in ex])
        err = math.hypot(sd, max(e["error"] for e in ex))
        summary["extrapolated"][k] = {"mean": m, "sd": sd, "error": err}
        print(f"  I -> 0, {k}: {m:.6g} ± {err:.3g} (seeds' sd {sd:.3g})")
    ratios = []
    for s in seeds.values():
        e = s.get("extrapolation", {}).get("peak_thrust")
        if e and e["extrapolated"] is not None and s.get("narrow_wedge_peak"):
            ratios.append(e["extrapolated"] / s["narrow_wedge_peak"])
    if len(ratios) == len(seeds):
        summary["peak_over_narrow_wedge"] = mean_sd(ratios)
        print(f"  I -> 0, peak / narrow wedge: {mean_sd(ratios)[0]:.3f} ± {mean_sd(ratios)[1]:.3f}")
    out["across_seeds"] = summary


if __name__ == "__main__":
    main()
