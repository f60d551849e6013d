"""``earthpressure dem ...``: the numba DEM back-end's commands.

Errors are raised (earthpressure.errors) for the main app to report; JSON goes to stdout
only; the progress bar (rich) goes to stderr and is off with --quiet or --json.
Heavy modules (numba, the kernels, matplotlib) are imported inside the commands.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from earthpressure.errors import InvalidInputError

app = typer.Typer(
    name="dem",
    help="2D DEM (numba back-end): the paper's biaxial test.",
    no_args_is_help=True,
    add_completion=False,
)


@app.callback()
def _group() -> None:
    """2D DEM (numba back-end): the paper's biaxial test."""


SUMMARY_KEYS = (
    "confining", "peak_friction_angle", "residual_friction_angle", "peak_axial_strain",
    "kappa", "friction_drop", "deviator_drop", "brittleness", "sigma3_worst_deviation",
    "max_inertial_number", "porosity_consolidated", "particles", "steps", "wall_time",
    "particle_steps_per_second",
)  # fmt: skip


def parse_confining(text: str) -> list[float]:
    """'100' or '100,150,200' [kPa] -> Pa values."""
    out = []
    for part in text.split(","):
        part = part.strip()
        try:
            v = float(part)
        except ValueError:
            raise InvalidInputError(
                "--confining", text, "kPa values like 100 or 100,150,200"
            ) from None
        if not v > 0:
            raise InvalidInputError("--confining", text, "positive kPa values")
        out.append(v * 1e3)
    if not out:
        raise InvalidInputError("--confining", text, "at least one value")
    return out


class _Progress:
    """A rich progress bar on stderr."""

    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.bar: Any = None
        self.task: Any = None

    def __enter__(self) -> _Progress:
        if self.enabled:
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self.bar = Progress(
                TextColumn("{task.description}"), BarColumn(),
                TextColumn("{task.percentage:>3.0f}%"),
                TimeElapsedColumn(), console=Console(stderr=True), transient=True,
            )  # fmt: skip
            self.bar.__enter__()
            self.task = self.bar.add_task("DEM", total=1.0)
        return self

    def __call__(self, done: float, total: float, message: str) -> None:
        if self.bar is not None:
            self.bar.update(self.task, completed=done, total=max(total, 1), description=message)

    def __exit__(self, *exc: Any) -> None:
        if self.bar is not None:
            self.bar.__exit__(*exc)


@app.command("biaxial")
def biaxial(
    confining: Annotated[
        str, typer.Option(help="σ3 in kPa; a list runs one test each: 100,150,200")
    ] = "100",
    particles: Annotated[int, typer.Option(help="number of disks")] = 9726,
    width: Annotated[float, typer.Option(help="specimen width in m")] = 2.5,
    height: Annotated[float, typer.Option(help="specimen height in m")] = 4.0,
    axial_strain: Annotated[float, typer.Option(help="final axial strain (fraction)")] = 0.15,
    seed: Annotated[int, typer.Option(help="random seed of the specimen")] = 1,
    out: Annotated[Path, typer.Option(help="output directory")] = Path("dem-biaxial"),
    stiffness: Annotated[
        str, typer.Option(help="'series' (PFC: kA·kB/(kA+kB), paper) or 'direct' contact values")
    ] = "series",
    rolling_friction: Annotated[float, typer.Option(help="rolling resistance μr (0 = off)")] = 0.0,
    local_damping: Annotated[float, typer.Option(help="Cundall local damping α")] = 0.7,
    inertial_number: Annotated[
        float, typer.Option(help="target inertial number of shearing")
    ] = 5e-4,
    threads: Annotated[int, typer.Option(help="numba threads (0 = numba's default)")] = 0,
    vtk_every: Annotated[int, typer.Option(help="VTK snapshot every N shear steps (0 = off)")] = 0,
    checkpoint_every: Annotated[
        int, typer.Option(help="checkpoint every N steps, any phase (0 = only on Ctrl-C/error)")
    ] = 0,
    resume: Annotated[Path | None, typer.Option(help="resume from a checkpoint.npz")] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="print the summary as JSON on stdout")
    ] = False,
    quiet: Annotated[bool, typer.Option(help="no progress bar")] = False,
) -> None:
    """Servo-controlled biaxial test with the paper's Table 1 soil (PFC-style DEM)."""
    if stiffness not in ("series", "direct"):
        raise InvalidInputError("--stiffness", stiffness, "'series' or 'direct'")
    if threads < 0:
        raise InvalidInputError("--threads", threads, ">= 0")
    levels = parse_confining(confining)
    import numba

    if threads:
        numba.set_num_threads(threads)
    from .biaxial import run_biaxial

    runs = []
    with _Progress(not (quiet or as_json)) as prog:
        if resume is not None:
            r, s = run_biaxial(None, resume.parent, prog, resume=resume)
            runs.append((r, s))
        else:
            for cp in levels:
                d = out if len(levels) == 1 else out / f"{cp / 1e3:g}kPa"
                params = {
                    "confining": cp, "particles": particles, "width": width, "height": height,
                    "axial_strain": axial_strain, "seed": seed, "stiffness_convention": stiffness,
                    "rolling_friction": rolling_friction, "local_damping": local_damping,
                    "inertial_number": inertial_number, "vtk_every": vtk_every,
                    "checkpoint_every": checkpoint_every,
                }  # fmt: skip
                runs.append(run_biaxial(params, d, prog))
    summaries = [s for _, s in runs]
    for s in summaries:
        s["threads"] = numba.get_num_threads()
    if len(runs) > 1:
        try:
            from . import io as dio
            from .plotting import comparison_plot

            hist = [
                ({k: __import__("numpy").asarray(v) for k, v in r.hist.items()}, s) for r, s in runs
            ]
            comparison_plot(out, hist)
            dio.write_json(
                out / "summary.json", {"runs": summaries, "softening": _softening(summaries)}
            )
        except ImportError:
            pass
    if as_json:
        from .io import to_json

        payload: Any = summaries[0] if len(summaries) == 1 else {
            "runs": summaries, "softening": _softening(summaries)}  # fmt: skip
        sys.stdout.write(to_json(payload) + "\n")
        return
    _print_table(summaries)


def _softening(summaries: list[dict[str, Any]]) -> dict[str, Any]:
    """Softening measures per confinement and their trend with σ3 (see softening_trend)."""
    from .biaxial import softening_trend

    return softening_trend(summaries)


def _print_table(summaries: list[dict[str, Any]]) -> None:
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"DEM biaxial (numba, stiffness {summaries[0]['stiffness_convention']})")
    t.add_column("quantity")
    for s in summaries:
        t.add_column(f"{s['confining'] / 1e3:g} kPa", justify="right")
    for k in SUMMARY_KEYS[1:]:
        row = []
        for s in summaries:
            v = s.get(k)
            row.append("—" if v is None else (f"{v:.4g}" if isinstance(v, float) else str(v)))
        t.add_row(k, *row)
    con = Console()
    con.print(t)
    if len(summaries) > 1:
        tr = _softening(summaries)["trend"]
        con.print("with increasing σ3: " + "; ".join(f"{k} {v}" for k, v in tr.items()))
    for s in summaries:
        if "files" in s:
            print(f"wrote {Path(s['files']['summary']).parent}", file=sys.stderr)


from .wall_cli import wall_command  # noqa: E402  (the retaining-wall test, issue 5)

app.command("wall")(wall_command)
