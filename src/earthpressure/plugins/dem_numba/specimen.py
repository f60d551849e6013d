"""Specimen generation by radius expansion (PFC's classic procedure).

Disks with radii uniform in [r_min, r_max] (ratio 1.75 as in the peer packings, mean
radius set so that the disks fill (1 − n)·W·H exactly) are placed at random in the box at
half their final radius without overlap (random sequential addition), then expanded in
stages with a low friction coefficient and
Cundall damping, and finally cycled until the mean unbalanced-force ratio
mean|F_unbalanced| / mean|F_contact| is below a threshold. Porosity is the 2D area
porosity of the disks (overlaps not subtracted), as in PFC.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from earthpressure.errors import InvalidInputError, SimulationError

from . import _cells
from .engine import Material, Simulation, Wall, interrupts_deferred

__all__ = [
    "GenerationState",
    "SpecimenReport",
    "box_walls",
    "generate_specimen",
    "radii_for_porosity",
    "specimen_bounds",
]

#: radius ratio r_max / r_min of the peer packings (0.021 / 0.012)
RADIUS_RATIO = 0.021 / 0.012
#: below this 2D porosity a polydisperse disk packing cannot be reached without large
#: overlaps (random close packing of disks is near n = 0.16; hexagonal is 0.093)
MIN_POROSITY = 0.10
#: disks are placed at this fraction of their final radius, then expanded
START_FRACTION = 0.5


@dataclass
class SpecimenReport:
    particles: int
    porosity: float
    coordination_number: float
    unbalanced_ratio: float
    steps: int
    r_mean: float
    r_min: float
    r_max: float

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def radii_for_porosity(
    n: int, width: float, height: float, porosity: float, rng: np.random.Generator
) -> np.ndarray:
    """N radii, uniform in [r_min, 1.75·r_min], with Σπr² = (1 − porosity)·W·H."""
    if not (MIN_POROSITY <= porosity < 0.9):
        raise InvalidInputError(
            "porosity", porosity, f"{MIN_POROSITY} <= n < 0.9 (2D disk packings)"
        )
    if n < 4:
        raise InvalidInputError("particles", n, "at least 4")
    if width <= 0 or height <= 0:
        raise InvalidInputError("width/height", (width, height), "positive sizes")
    base = rng.uniform(1.0, RADIUS_RATIO, n)
    scale = math.sqrt((1.0 - porosity) * width * height / (math.pi * np.sum(base**2)))
    r = base * scale
    if 2 * r.max() > 0.25 * min(width, height):
        raise InvalidInputError(
            "particles", n, "enough disks for the box (largest diameter > 1/4 of the box)"
        )
    return r


def box_walls(
    width: float, height: float, kn: float, ks: float, mu: float, ext: float = 0.25
) -> list[Wall]:
    """bottom, top, left, right segment walls; platens/sides extended by ext·size."""
    ew, eh = ext * width, ext * height
    return [
        Wall((-ew, 0.0), (width + ew, 0.0), kn, ks, mu, normal=(0, 1), length_ref=(2, 3),
             name="bottom"),
        Wall((-ew, height), (width + ew, height), kn, ks, mu, normal=(0, -1),
             length_ref=(2, 3), name="top"),
        Wall((0.0, -eh), (0.0, height + eh), kn, ks, mu, normal=(1, 0), length_ref=(0, 1),
             name="left"),
        Wall((width, -eh), (width, height + eh), kn, ks, mu, normal=(-1, 0),
             length_ref=(0, 1), name="right"),
    ]  # fmt: skip


@dataclass
class GenerationState:
    """Where a specimen generation is: what a checkpoint must hold to continue it.

    ``stage``: radius-expansion stages whose radii were set (stage s runs the steps
    (s − 1)·steps_per_stage … s·steps_per_stage); ``r_final``: the final radii by original
    disk number (``Simulation.ids``). The equilibrium cycling after the last stage checks
    the unbalanced ratio every 500 steps, counted from the end of the expansion, so a
    generation resumed at any step makes the same decisions at the same steps.
    """

    stage: int
    r_final: np.ndarray


def generate_specimen(
    n: int,
    width: float,
    height: float,
    material: Material,
    wall_kn: float,
    wall_ks: float,
    wall_mu: float,
    *,
    porosity: float = 0.15,
    seed: int = 1,
    friction: float = 0.1,
    stages: int = 40,
    steps_per_stage: int = 150,
    threshold: float = 1e-3,
    max_steps: int = 200_000,
    safety: float = 0.25,
    progress: Any = None,
    on_chunk: Callable[[Simulation, GenerationState], None] | None = None,
    resume: tuple[Simulation, GenerationState] | None = None,
) -> tuple[Simulation, SpecimenReport]:
    """Build a specimen in a rigid W×H box; returns the simulation (walls fixed).

    ``on_chunk(sim, state)`` is called after every stage and every equilibrium chunk
    (the caller may checkpoint there); ``resume=(sim, state)`` continues a generation
    from such a point (or from any step: the schedule is a function of ``sim.step``).
    """
    if resume is None:
        sim, st = _place_specimen(n, width, height, material, wall_kn, wall_ks, wall_mu,
                                  porosity, seed, friction, safety)  # fmt: skip
    else:
        sim, st = resume
    start = START_FRACTION
    total = stages * steps_per_stage
    while True:
        end = st.stage * steps_per_stage
        if sim.step < end:  # finish the stage whose radii are set
            sim.advance(end - sim.step)
            if on_chunk is not None:
                on_chunk(sim, st)
            if progress is not None:
                progress(sim.step, total, "radius expansion")
        if st.stage == stages:
            break
        f = start + (1.0 - start) * (st.stage + 1) / stages
        with interrupts_deferred():  # the radii and the stage counter change together
            sim.set_radii(f * st.r_final[sim.ids])  # the engine may renumber the disks
            st.stage += 1
    chunk = 500
    ratio = sim.unbalanced_ratio()
    while True:
        done = sim.step - total
        if done % chunk:  # resumed inside a chunk: finish it first
            sim.advance(chunk - done % chunk)
            ratio = sim.unbalanced_ratio()
        if ratio <= threshold:
            break
        if sim.step >= max_steps:
            raise SimulationError(
                f"specimen did not reach equilibrium (unbalanced ratio {ratio:.2e} > "
                f"{threshold:.0e}) within {max_steps} steps",
                step=sim.step,
                cause="no equilibrium",
            )
        sim.advance(chunk)
        ratio = sim.unbalanced_ratio()
        if on_chunk is not None:
            on_chunk(sim, st)
    rep = SpecimenReport(
        particles=sim.x.shape[0],
        porosity=float(1.0 - np.sum(math.pi * sim.r**2) / (width * height)),
        coordination_number=sim.coordination_number(),
        unbalanced_ratio=ratio,
        steps=sim.step,
        r_mean=float(sim.r.mean()),
        r_min=float(sim.r.min()),
        r_max=float(sim.r.max()),
    )
    return sim, rep


def _place_specimen(
    n: int, width: float, height: float, material: Material, wall_kn: float, wall_ks: float,
    wall_mu: float, porosity: float, seed: int, friction: float, safety: float,
) -> tuple[Simulation, GenerationState]:  # fmt: skip
    """Disks at half their final radius, placed without overlap; walls of the box."""
    rng = np.random.default_rng(seed)
    r_final = radii_for_porosity(n, width, height, porosity, rng)
    r0 = START_FRACTION * r_final
    x, placed = _cells.random_sequential(r0, width, height, int(rng.integers(2**31 - 1)), 10_000)
    if placed < n:
        raise SimulationError(
            f"could not place disk {placed} of {n} without overlap at half radius",
            step=0,
            cause="placement",
        )
    # row-major spatial order: neighbours are close in memory (faster, not required)
    order = np.lexsort((x[:, 0], np.floor(x[:, 1] / (4 * r_final.mean()))))
    x, r_final, r0 = x[order], r_final[order], r0[order]
    mat = Material(**{**material.to_dict(), "mu": friction})
    walls = box_walls(width, height, wall_kn, wall_ks, wall_mu)
    mass = mat.density * math.pi * r_final**2
    sim = Simulation(
        x, r0, mat, walls, mass=mass, safety=safety, skin=0.25 * float(r_final.mean()),
        bounds=specimen_bounds(width, height),
    )  # fmt: skip
    return sim, GenerationState(stage=0, r_final=r_final)


def specimen_bounds(width: float, height: float) -> tuple[float, float, float, float]:
    """The escape check of a specimen box: half the larger side around it."""
    pad = 0.5 * max(width, height)
    return (-pad, width + pad, -pad, height + pad)
