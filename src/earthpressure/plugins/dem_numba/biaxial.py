"""Servo-controlled biaxial test of the paper (section 3.2, Figures 4-6).

Phases
------
1. specimen: radius expansion in a rigid W×H box to the target porosity (specimen.py),
   friction lowered to ``generation_friction``;
2. consolidation: all four walls servo-controlled to σ3 until every wall is within
   ``tolerance`` of σ3 and the mean unbalanced-force ratio is below ``threshold``;
3. shearing: friction set to μ (disks) and μ_wall; the platens approach each other at a
   constant speed (axial strain rate ε̇ each side moving ε̇·H0/2), the side walls keep σ3
   by the servo. Recorded every ``record_every`` steps:
     εa = (H0 − H)/H0,  εv = 1 − W·H/(W0·H0) (compression positive),
     σ1 = mean platen stress, σ3 = mean side-wall stress (force / current loaded length),
     φ = asin((σ1 − σ3)/(σ1 + σ3))  (paper's eq. 3),
     I = ε̇·d_mean/√(p/ρ), p = (σ1 + σ3)/2 (inertial number, quasi-static if < 1e-3),
     each wall's stress and moment (N·m/m about its midpoint), and a measurement circle
     at the centre (radius 0.2·min(W, H)): σ_xx, σ_yy, porosity, coordination number.

Checkpoints (every ``checkpoint_every`` steps of any phase, on Ctrl-C and before a
SimulationError propagates) hold the whole engine state plus this driver's state and
the phase it is in, so a test resumed in any phase ends bit for bit where an
uninterrupted one ends.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from earthpressure.errors import ConfigurationError, InvalidInputError, SimulationError

from . import io
from .engine import Material, Simulation, Wall, contact_stiffness
from .specimen import GenerationState, box_walls, generate_specimen

__all__ = ["BIAXIAL_DEFAULTS", "run_biaxial"]

#: Paper Table 1 (per-entity values, PFC 2D style) and the test's geometry.
BIAXIAL_DEFAULTS: dict[str, Any] = {
    "confining": 100e3,
    "particles": 9726,
    "width": 2.5,
    "height": 4.0,
    "axial_strain": 0.15,
    "seed": 1,
    "density": 2650.0,
    "kn": 2e7,
    "ks": 1.5e7,
    "mu": 0.75,
    "wall_kn": 2e8,
    "wall_ks": 1.5e8,
    "wall_mu": 0.15,
    "porosity": 0.15,
    "stiffness_convention": "series",
    "local_damping": 0.7,
    "rolling_friction": 0.0,
    "generation_friction": 0.1,
    "inertial_number": 5e-4,
    "strain_rate": None,
    "safety": 0.25,
    "record_every": 100,
    "vtk_every": 0,
    "checkpoint_every": 0,
    "threshold": 1e-3,
    "tolerance": 0.005,
    "servo_gain": 0.8,
    "servo_integral": 0.02,
}

WALLS = ("bottom", "top", "left", "right")


def contact_material(p: dict[str, Any]) -> tuple[Material, float, float]:
    """Contact kn, ks (disk-disk) and wall kn, ks under the chosen convention."""
    conv = p["stiffness_convention"]
    kn = contact_stiffness(p["kn"], p["kn"], conv)
    ks = contact_stiffness(p["ks"], p["ks"], conv)
    if conv == "series":
        wkn = contact_stiffness(p["kn"], p["wall_kn"], conv)
        wks = contact_stiffness(p["ks"], p["wall_ks"], conv)
    else:
        wkn, wks = p["wall_kn"], p["wall_ks"]
    mat = Material(
        kn=kn,
        ks=ks,
        mu=p["mu"],
        density=p["density"],
        local_damping=p["local_damping"],
        rolling_friction=p["rolling_friction"],
        stiffness_convention=conv,
    )
    return mat, wkn, wks


def _validate(p: dict[str, Any]) -> None:
    checks = [
        ("confining", p["confining"] > 0, "> 0 Pa"),
        ("particles", int(p["particles"]) >= 50, ">= 50"),
        ("width", p["width"] > 0, "> 0 m"),
        ("height", p["height"] > 0, "> 0 m"),
        ("axial_strain", 0 < p["axial_strain"] < 0.5, "0 < strain < 0.5"),
        ("mu", p["mu"] >= 0, ">= 0"),
        ("wall_mu", p["wall_mu"] >= 0, ">= 0"),
        ("local_damping", 0 <= p["local_damping"] < 1, "0 <= alpha < 1"),
        ("rolling_friction", p["rolling_friction"] >= 0, ">= 0"),
        ("inertial_number", 0 < p["inertial_number"] <= 1e-2, "0 < I <= 1e-2"),
        ("safety", 0 < p["safety"] <= 1, "0 < safety <= 1"),
        ("record_every", int(p["record_every"]) >= 1, ">= 1"),
        ("servo_gain", 0 < p["servo_gain"] <= 1, "0 < gain <= 1"),
        ("servo_integral", 0 <= p["servo_integral"] <= 0.2, "0 <= integral <= 0.2"),
    ]
    for name, ok, valid in checks:
        if not ok:
            raise InvalidInputError(name, p[name], valid)
    if p["strain_rate"] is not None and not p["strain_rate"] > 0:
        raise InvalidInputError("strain_rate", p["strain_rate"], "> 0 1/s")


def _stresses(sim: Simulation) -> tuple[float, float, list[float]]:
    s = [sim.wall_stress(b) for b in range(4)]
    return 0.5 * (s[0] + s[1]), 0.5 * (s[2] + s[3]), s


def _geometry(sim: Simulation) -> tuple[float, float]:
    h = float(sim.wp0[1, 1] - sim.wp0[0, 1])
    w = float(sim.wp0[3, 0] - sim.wp0[2, 0])
    return w, h


def consolidate(
    sim: Simulation, sigma3: float, *, tolerance: float, threshold: float, max_steps: int,
    start_step: int, progress: Any = None,
    on_chunk: Callable[[Simulation], None] | None = None,
) -> int:  # fmt: skip
    """Run the servo-controlled walls (:func:`servo_walls`) until every wall is within
    tolerance of σ3 and the packing is in equilibrium; returns the steps it took.

    The walls and the criterion are checked every 500 steps counted from ``start_step``
    (the step at which the walls were switched to servo). A consolidation resumed from a
    checkpoint passes the saved start step and makes the same checks at the same steps;
    a check is a function of the state only, so repeating one after a resume changes
    nothing. ``on_chunk(sim)`` is called after each check that does not end it.
    """
    chunk = 500
    while True:
        steps = sim.step - start_step
        if steps > 0 and steps % chunk == 0:
            _, _, s = _stresses(sim)
            dev = max(abs(v - sigma3) for v in s) / sigma3
            ratio = sim.unbalanced_ratio()
            if dev < tolerance and ratio < threshold:
                return steps
            if steps >= max_steps:
                raise SimulationError(
                    f"consolidation to {sigma3 / 1e3:g} kPa did not converge in {max_steps} "
                    f"steps (wall deviation {dev:.2%}, unbalanced ratio {ratio:.1e})",
                    step=sim.step,
                    cause="servo did not converge",
                )
            if on_chunk is not None:
                on_chunk(sim)
            if progress is not None:
                progress(min(steps, max_steps), max_steps, f"consolidation (dev {dev:.1%})")
        sim.advance(chunk - steps % chunk)


def _walls(p: dict[str, Any]) -> list[Wall]:
    """The specimen box of the parameters p (their positions come from a checkpoint)."""
    _, wkn, wks = contact_material(p)
    return box_walls(p["width"], p["height"], wkn, wks, p["wall_mu"])


def servo_walls(sim: Simulation, sigma3: float) -> None:
    """Switch all four walls to servo control at the target stress σ3."""
    for b in range(4):
        sim.set_wall(b, mode=1, target_stress=sigma3)


class BiaxialRun:
    """Driver of one biaxial test; its state is checkpointable between chunks."""

    def __init__(self, params: dict[str, Any], out_dir: Path | None, progress: Any = None):
        self.p = params
        self.out = Path(out_dir) if out_dir is not None else None
        self.progress = progress
        self.hist: dict[str, list[float]] = {
            k: []
            for k in (
                "step", "time", "axial_strain", "volumetric_strain", "sigma1", "sigma3",
                "friction_angle", "inertial_number", "sigma_bottom", "sigma_top",
                "sigma_left", "sigma_right", "coordination_number", "unbalanced_ratio",
                "moment_bottom", "moment_top", "moment_left", "moment_right",
                "mc_sigma_xx", "mc_sigma_yy", "mc_porosity", "mc_coordination",
            )
        }  # fmt: skip
        self.meta: dict[str, Any] = {"phase": "specimen"}
        self.vtk: list[tuple[float, str]] = []
        self.sim: Simulation | None = None
        self.gen: GenerationState | None = None
        self._t0 = time.perf_counter()
        self._last_checkpoint = 0

    # -------------------------------------------------------------- phases 1-2
    def prepare(self) -> None:
        """Phases 1 and 2 (or what is left of them after a resume), then the set-up of
        the shearing; a checkpoint is written on Ctrl-C or a SimulationError."""
        try:
            if self.meta["phase"] == "specimen":
                self._specimen()
            if self.meta["phase"] == "consolidation":
                self._consolidation()
        except (KeyboardInterrupt, SimulationError):
            self._clock()
            if self.out is not None and self.sim is not None:
                self.checkpoint()
            raise
        if self.meta["phase"] == "consolidated":
            self._setup_shear()

    def _clock(self) -> None:
        """Add the time since the last call to the current phase's wall time."""
        now = time.perf_counter()
        key = {"specimen": "time_specimen", "consolidation": "time_consolidation"}.get(
            self.meta["phase"], "time_shear"
        )
        self.meta[key] = self.meta.get(key, 0.0) + (now - self._t0)
        self._t0 = now

    def _maybe_checkpoint(self) -> None:
        """Checkpoint at the first chunk boundary after every ``checkpoint_every`` steps."""
        every = int(self.p["checkpoint_every"])
        sim = self.sim
        if self.out is None or not every or sim is None:
            return
        if sim.step // every > self._last_checkpoint // every:
            self._clock()
            self.checkpoint()

    def _specimen(self) -> None:
        p = self.p
        mat, wkn, wks = contact_material(p)

        def chunk(sim: Simulation, st: GenerationState) -> None:
            self.sim, self.gen = sim, st
            self._maybe_checkpoint()

        resume = (self.sim, self.gen) if self.sim is not None and self.gen is not None else None
        sim, rep = generate_specimen(
            int(p["particles"]), p["width"], p["height"], mat, wkn, wks, p["wall_mu"],
            porosity=p["porosity"], seed=int(p["seed"]), friction=p["generation_friction"],
            threshold=p["threshold"], safety=p["safety"],
            progress=self._prog("specimen"), on_chunk=chunk, resume=resume,
        )  # fmt: skip
        self.sim, self.gen = sim, None
        self._clock()
        # PI servo: gain 0.8 and integral 0.02 hold each side wall within ~0.4 % of σ3
        # (measured at 2,000 disks, 200 kPa; 0.5/0.002 gave 1.7 %)
        sim.servo_gain = p["servo_gain"]
        sim.servo_integral = p["servo_integral"]
        sim.update_params()
        self.meta.update({"phase": "consolidation", "specimen": rep.to_dict(),
                          "consolidation_start": None})  # fmt: skip

    def _consolidation(self) -> None:
        sim = self.sim
        assert sim is not None
        m = self.meta
        if m["consolidation_start"] is None:
            servo_walls(sim, self.p["confining"])
            m["consolidation_start"] = sim.step
        m["consolidation_steps"] = consolidate(
            sim, self.p["confining"], tolerance=self.p["tolerance"],
            threshold=self.p["threshold"], max_steps=400_000,
            start_step=m["consolidation_start"], progress=self._prog("consolidation"),
            on_chunk=lambda _sim: self._maybe_checkpoint(),
        )  # fmt: skip
        self._clock()
        m["phase"] = "consolidated"

    def _setup_shear(self) -> None:
        p = self.p
        sim = self.sim
        assert sim is not None
        w0, h0 = _geometry(sim)
        sim.set_friction(mu=p["mu"], wall_mu=p["wall_mu"])
        sim.x_ref[:] = sim.x
        d_mean = 2.0 * float(np.mean(sim.r))
        rate = p["strain_rate"]
        if rate is None:  # ε̇ giving the requested inertial number at p = σ3
            rate = p["inertial_number"] * math.sqrt(p["confining"] / p["density"]) / d_mean
        nsteps = math.ceil(p["axial_strain"] / (rate * sim.dt))
        vplat = 0.5 * rate * h0
        sim.set_wall(0, mode=0, velocity=(0.0, vplat))
        sim.set_wall(1, mode=0, velocity=(0.0, -vplat))
        for b in (2, 3):
            sim.set_wall(b, mode=1, target_stress=p["confining"])
        self.meta.update({
            "phase": "shear",
            "W0": w0,
            "H0": h0,
            "strain_rate": rate,
            "d_mean": d_mean,
            "shear_steps": nsteps,
            "shear_start_step": sim.step,
            "porosity_consolidated": float(1.0 - np.sum(math.pi * sim.r**2) / (w0 * h0)),
            "coordination_consolidated": sim.coordination_number(),
        })  # fmt: skip
        self._clock()
        self.record()
        if self.out is not None and self.p["vtk_every"]:
            self.snapshot()

    def _prog(self, phase: str) -> Any:
        if self.progress is None:
            return None
        cp = float(self.p["confining"]) / 1e3

        def f(done: float, total: float, msg: str) -> None:
            self.progress(done, total, f"{cp:g} kPa: {msg}")

        return f

    # ---------------------------------------------------------------- phase 3
    def record(self) -> None:
        sim = self.sim
        assert sim is not None
        m = self.meta
        s1, s3, s = _stresses(sim)
        w, h = _geometry(sim)
        ea = (m["H0"] - h) / m["H0"]
        ev = 1.0 - (w * h) / (m["W0"] * m["H0"])
        den = s1 + s3
        phi = math.degrees(math.asin(max(-1.0, min(1.0, (s1 - s3) / den)))) if den > 0 else 0.0
        pmean = max(0.5 * den, 1e-30)
        inum = m["strain_rate"] * m["d_mean"] / math.sqrt(pmean / self.p["density"])
        # measurement circle at the specimen's centre, radius 0.4·min(W, H)/2
        x0 = 0.5 * (sim.wp0[2, 0] + sim.wp0[3, 0])
        y0 = 0.5 * (sim.wp0[0, 1] + sim.wp0[1, 1])
        mc = sim.measure((float(x0), float(y0)), 0.2 * min(w, h))
        row = [
            sim.step, sim.time, ea, ev, s1, s3, phi, inum, *s,
            sim.coordination_number(), sim.unbalanced_ratio(), *sim.wM.tolist(),
            mc["stress"][0, 0], mc["stress"][1, 1], mc["porosity"], mc["coordination"],
        ]  # fmt: skip
        for k, v in zip(self.hist, row, strict=True):
            self.hist[k].append(float(v))

    def shear(self) -> None:
        sim = self.sim
        assert sim is not None
        m = self.meta
        end = m["shear_start_step"] + m["shear_steps"]
        every = int(self.p["record_every"])
        vtk_every = int(self.p["vtk_every"])
        try:
            while sim.step < end:
                n = min(every, end - sim.step)
                sim.advance(n)
                self.record()
                done = sim.step - m["shear_start_step"]
                if self.progress is not None:
                    cp = float(self.p["confining"]) / 1e3
                    self.progress(done, m["shear_steps"], f"{cp:g} kPa: shearing")
                if self.out is not None and vtk_every and done % vtk_every < every:
                    self.snapshot()
                self._maybe_checkpoint()
        except (KeyboardInterrupt, SimulationError):
            self._clock()
            if self.out is not None:
                self.checkpoint()
            raise
        self._clock()

    # ------------------------------------------------------------ persistence
    def checkpoint(self) -> Path:
        assert self.out is not None and self.sim is not None
        meta = {
            "params": self.p,
            "meta": self.meta,
            "hist": self.hist,
            "vtk": self.vtk,
            "walls": [w.name for w in self.sim.walls],
            "generation_stage": self.gen.stage if self.gen is not None else None,
        }
        extra = {"generation_r_final": self.gen.r_final} if self.gen is not None else None
        self._last_checkpoint = self.sim.step
        return io.save_simulation(self.out / "checkpoint.npz", self.sim, meta, extra)

    @classmethod
    def resume(cls, path: Path, out_dir: Path | None, progress: Any = None) -> BiaxialRun:
        """The driver of a checkpointed test, ready to continue in the phase it was in."""
        sim, extra, meta = io.load_simulation(path, _walls)
        self = cls(meta["params"], out_dir if out_dir is not None else Path(path).parent,
                   progress)  # fmt: skip
        self.sim = sim
        self.meta = meta["meta"]
        if meta.get("generation_stage") is not None:
            self.gen = GenerationState(int(meta["generation_stage"]),
                                       np.array(extra["generation_r_final"]))  # fmt: skip
        self.hist = {k: list(v) for k, v in meta["hist"].items()}
        self.vtk = [tuple(e) for e in meta["vtk"]]
        self._last_checkpoint = self.sim.step
        return self

    def snapshot(self) -> None:
        assert self.out is not None and self.sim is not None
        name = f"particles_{self.sim.step:09d}.vtu"
        io.write_vtu(self.out / "vtk" / name, self.sim.x, io.snapshot_fields(self.sim))
        self.vtk.append((self.sim.time, f"vtk/{name}"))
        io.write_pvd(self.out / "particles.pvd", self.vtk)

    # ---------------------------------------------------------------- summary
    def summary(self) -> dict[str, Any]:
        sim = self.sim
        assert sim is not None
        h = {k: np.asarray(v) for k, v in self.hist.items()}
        p, m = self.p, self.meta
        ea, phi = h["axial_strain"], h["friction_angle"]
        ipk = int(np.argmax(phi))
        tail = ea >= ea[-1] - 0.25 * (ea[-1] - ea[ipk]) if ipk < len(ea) - 1 else ea >= ea[-1]
        s3dev = np.max(
            np.abs(np.column_stack([h["sigma_left"], h["sigma_right"]]) - p["confining"])
        )
        s3mean = np.max(np.abs(h["sigma3"] - p["confining"]))
        out: dict[str, Any] = {
            "experiment": "biaxial",
            "backend": "numba",
            "confining": p["confining"],
            "particles": int(sim.x.shape[0]),
            "width": p["width"],
            "height": p["height"],
            "stiffness_convention": p["stiffness_convention"],
            "contact_kn": sim.material.kn,
            "contact_ks": sim.material.ks,
            "wall_contact_kn": float(sim.wkn[0]),
            "wall_contact_ks": float(sim.wks[0]),
            "mu": p["mu"],
            "wall_mu": p["wall_mu"],
            "local_damping": p["local_damping"],
            "rolling_friction": p["rolling_friction"],
            "dt": sim.dt,
            "dt_critical": sim.dt_crit,
            "strain_rate": m["strain_rate"],
            "peak_friction_angle_raw": float(phi[ipk]),
            "peak_axial_strain_raw": float(ea[ipk]),
            "residual_friction_angle_raw": float(np.mean(phi[tail])),
            "max_inertial_number": float(np.max(h["inertial_number"])),
            # worst |σ − σ3|/σ3 of either side wall at any record, and of their mean
            "sigma3_worst_deviation": float(s3dev / p["confining"]),
            "sigma3_mean_worst_deviation": float(s3mean / p["confining"]),
            "porosity_generated": m["specimen"]["porosity"],
            "coordination_generated": m["specimen"]["coordination_number"],
            "porosity_consolidated": m["porosity_consolidated"],
            "coordination_consolidated": m["coordination_consolidated"],
            "volumetric_strain_final": float(h["volumetric_strain"][-1]),
            "steps": int(sim.step),
            "shear_steps": int(m["shear_steps"]),
            "rebuilds": int(sim.stats.rebuilds),
            "time_specimen": m["time_specimen"],
            "time_consolidation": m["time_consolidation"],
            "time_shear": m["time_shear"],
        }
        wall = m["time_specimen"] + m["time_consolidation"] + m["time_shear"]
        out["wall_time"] = wall
        out["particle_steps_per_second"] = out["particles"] * out["steps"] / wall
        cal = _calibrate(ea, h["sigma1"], h["sigma3"])
        out.update(cal)
        if out.get("peak_friction_angle") is None:
            out["peak_friction_angle"] = out["peak_friction_angle_raw"]
            out["peak_axial_strain"] = out["peak_axial_strain_raw"]
            out["residual_friction_angle"] = out["residual_friction_angle_raw"]
        soft = softening_measures(out)
        out.update({k: soft[k] for k in SOFTENING_KEYS})
        return out

    def write(self, summary: dict[str, Any]) -> dict[str, Path]:
        assert self.out is not None
        files = {
            "curve": io.write_csv(
                self.out / "curve.csv",
                self.hist,
                header=(
                    f"biaxial test, confining {self.p['confining']:g} Pa, "
                    f"stiffness convention {self.p['stiffness_convention']}; stresses in Pa, "
                    "compression positive; friction_angle in degrees (eq. 3)"
                ),
            ),
            "summary": io.write_json(self.out / "summary.json", summary),
        }
        if self.vtk:
            files["pvd"] = self.out / "particles.pvd"
        try:
            from . import plotting

            files.update(
                plotting.biaxial_plots(
                    self.out, {k: np.asarray(v) for k, v in self.hist.items()}, summary
                )
            )
        except ImportError:  # matplotlib is an optional dependency (extra "plot")
            pass
        return files


def _calibrate(ea: np.ndarray, s1: np.ndarray, s3: np.ndarray) -> dict[str, Any]:
    """κ etc. from the calibration of the softening law (eq. 1) on the shear branch."""
    try:
        from earthpressure.calibration import calibrate
    except ImportError as exc:  # pragma: no cover - the module is part of the package
        return {"kappa": None, "calibration_error": f"calibration unavailable: {exc}"}
    keep = np.concatenate([[True], np.diff(ea) > 0])  # strictly increasing strain
    try:
        res = calibrate(ea[keep], s1[keep], s3[keep])
    except ConfigurationError as exc:  # e.g. no peak: a result of the test, reported
        return {"kappa": None, "calibration_error": str(exc)}
    d = res.to_dict()
    d["calibration"] = dict(d)
    return {
        "peak_friction_angle": res.peak_friction_angle,
        "residual_friction_angle": res.residual_friction_angle,
        "peak_axial_strain": res.peak_axial_strain,
        "kappa": res.kappa,
        "calibration": d["calibration"],
    }


def _passive_ratio(phi_deg: float) -> float:
    """σ1/σ3 at failure for a friction angle φ: (1 + sin φ)/(1 − sin φ) (eq. 3 inverted)."""
    sn = math.sin(math.radians(phi_deg))
    return (1.0 + sn) / (1.0 - sn)


def softening_measures(summary: dict[str, Any]) -> dict[str, Any]:
    """How much one biaxial test softens, in the three usual measures.

    From the fitted φp, φr (eq. 1) and the servo-held σ3 (eq. 3 inverted,
    σ1 − σ3 = σ3·((1 + sin φ)/(1 − sin φ) − 1)):

    * ``friction_drop`` φp − φr [°] (the strength parameters the earth-pressure model uses),
    * ``deviator_drop`` q_p − q_r [Pa], the fall of σ1 − σ3 seen on a stress-strain curve
      such as the paper's Figure 5,
    * ``brittleness`` I_B = (q_p − q_r)/q_p (Bishop's brittleness index).
    """
    cp = float(summary["confining"])
    fp = float(summary["peak_friction_angle"])
    fr = float(summary["residual_friction_angle"])
    qp = cp * (_passive_ratio(fp) - 1.0)
    qr = cp * (_passive_ratio(fr) - 1.0)
    return {
        "confining": cp,
        "peak_friction_angle": fp,
        "residual_friction_angle": fr,
        "friction_drop": fp - fr,
        "peak_deviator": qp,
        "residual_deviator": qr,
        "deviator_drop": qp - qr,
        "brittleness": (qp - qr) / qp if qp > 0 else math.nan,
    }


#: the softening measures added to every biaxial summary
SOFTENING_KEYS = ("friction_drop", "peak_deviator", "residual_deviator", "deviator_drop",
                  "brittleness")  # fmt: skip

#: softening measures compared across confinements (see :func:`softening_trend`)
TREND_MEASURES = ("deviator_drop", "friction_drop", "brittleness", "peak_friction_angle")


def softening_trend(summaries: list[dict[str, Any]]) -> dict[str, Any]:
    """Softening measures per confinement and how each changes as σ3 grows.

    ``trend[m]`` is "increases" or "decreases" when measure m changes monotonically
    with σ3 (tests sorted by σ3), "constant" when it does not change (to 1e-9),
    "mixed" otherwise, and "n/a" for a single test. The paper's statement under
    Figure 5 ("strain-softening becomes more obvious with the increase of confining
    pressure") is a statement about the stress-strain curves, i.e. about
    ``deviator_drop``; under Figure 6 it notes that φp decreases slightly with σ3.
    """
    rows = sorted((softening_measures(s) for s in summaries), key=lambda r: r["confining"])
    trend = {}
    for m in TREND_MEASURES:
        v = np.array([r[m] for r in rows])
        d = np.diff(v)
        d[np.abs(d) <= 1e-9 * np.max(np.abs(v), initial=0.0)] = 0.0  # rounding: no change
        trend[m] = (
            "n/a" if len(d) == 0
            else "constant" if np.all(d == 0)
            else "increases" if np.all(d > 0)
            else "decreases" if np.all(d < 0)
            else "mixed"
        )  # fmt: skip
    return {"tests": rows, "trend": trend}


def run_biaxial(
    params: dict[str, Any] | None = None,
    out_dir: Path | None = None,
    progress: Any = None,
    resume: Path | None = None,
) -> tuple[BiaxialRun, dict[str, Any]]:
    """Run (or resume) one biaxial test; returns the driver and its summary."""
    if resume is not None:
        run = BiaxialRun.resume(resume, out_dir, progress)
        run.prepare()  # what is left of phases 1-2 (nothing if it was shearing)
    else:
        p = {**BIAXIAL_DEFAULTS, **(params or {})}
        unknown = set(p) - set(BIAXIAL_DEFAULTS)
        if unknown:
            raise InvalidInputError(
                "biaxial", sorted(unknown), f"keys of {sorted(BIAXIAL_DEFAULTS)}"
            )
        _validate(p)
        run = BiaxialRun(p, out_dir, progress)
        run.prepare()
    run.shear()
    summ = run.summary()
    if run.out is not None:
        files = run.write(summ)
        summ["files"] = {k: str(v) for k, v in files.items()}
    return run, summ
