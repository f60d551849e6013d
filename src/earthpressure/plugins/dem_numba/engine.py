"""Python side of the engine: state arrays, neighbour-list upkeep, chunked time loop.

:class:`Simulation` owns plain numpy arrays and calls the compiled kernels. Everything a
run depends on is in :meth:`Simulation.state_dict`, so a checkpoint written between
chunks restores the run bit for bit (same thread count not even required: every sum is
formed in a fixed order, independent of the number of threads).
"""

from __future__ import annotations

import math
import signal
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from typing import Any

import numba
import numpy as np

from earthpressure.errors import InvalidInputError, SimulationError

from . import _cells, _contacts, _integrate
from ._contacts import N_PRM

__all__ = ["OVERLAP_LIMIT", "Material", "Simulation", "Wall", "contact_stiffness"]

#: largest overlap / smaller radius before a run is stopped (SimulationError "overlap")
OVERLAP_LIMIT = 0.9


@contextmanager
def interrupts_deferred() -> Iterator[None]:
    """Hold Ctrl-C (SIGINT) until the block ends, then raise KeyboardInterrupt.

    Compiled kernels do not see signals: Python raises the KeyboardInterrupt at the next
    bytecode after a kernel returns, which could be between the kernel and the step
    counter's update. Inside this block the state stays consistent, so that a
    checkpoint written on Ctrl-C continues exactly. (Only in the main thread, where
    Python delivers signals.)
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught:
        raise KeyboardInterrupt


def contact_stiffness(k_a: float, k_b: float, convention: str) -> float:
    """Contact stiffness of entities with stiffnesses k_a, k_b.

    ``"series"`` (PFC 2D 3.x/4.x linear model): k_a·k_b/(k_a + k_b);
    ``"direct"``: the values are contact stiffnesses already (k_a is used).
    """
    if convention == "series":
        return k_a * k_b / (k_a + k_b)
    if convention == "direct":
        return k_a
    raise InvalidInputError("stiffness_convention", convention, "'series' or 'direct'")


@dataclass
class Material:
    """Contact parameters *as contact values* (convert with :func:`contact_stiffness`).

    Damping: ``zeta_n``/``zeta_s`` are viscous damping ratios (c = 2ζ√(m*k));
    ``gamma_n`` [1/s] is LAMMPS's normal damping (c = γ_n·m*); ``local_damping`` is
    Cundall's α. ``rolling_friction`` μ_r > 0 switches linear rolling resistance on.
    """

    kn: float = 1.0e7
    ks: float = 0.75e7
    mu: float = 0.75
    density: float = 2650.0
    zeta_n: float = 0.0
    zeta_s: float = 0.0
    gamma_n: float = 0.0
    local_damping: float = 0.0
    rolling_friction: float = 0.0
    no_tension: bool = False
    stiffness_convention: str = "direct"

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass
class Wall:
    """A segment wall p0-p1 with contact kn, ks, μ.

    ``mode``: 0 = prescribed velocity ``velocity``; 1 = servo to ``target_stress`` [Pa]
    (compression positive) along ``normal`` (the unit normal pointing into the sample).
    ``length_ref``: (a, b) wall indices whose separation along a's normal is the loaded
    length used for the stress, or (-1, -1) for the segment length.
    """

    p0: tuple[float, float]
    p1: tuple[float, float]
    kn: float
    ks: float
    mu: float
    normal: tuple[float, float] = (0.0, 1.0)
    velocity: tuple[float, float] = (0.0, 0.0)
    mode: int = 0
    target_stress: float = 0.0
    length_ref: tuple[int, int] = (-1, -1)
    name: str = ""


@dataclass
class RunStats:
    steps: int = 0
    rebuilds: int = 0
    kernel_time: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)


class Simulation:
    """2D disks of unit thickness between segment walls."""

    def __init__(
        self,
        x: np.ndarray,
        radius: np.ndarray,
        material: Material,
        walls: list[Wall] | None = None,
        *,
        gravity: tuple[float, float] = (0.0, 0.0),
        dt: float | None = None,
        safety: float = 0.25,
        skin: float | None = None,
        servo_gain: float = 0.5,
        servo_integral: float = 0.002,
        servo_vmax: float = 1.0,
        mass: np.ndarray | None = None,
        bounds: tuple[float, float, float, float] | None = None,
    ):
        x = np.ascontiguousarray(x, dtype=np.float64)
        r = np.ascontiguousarray(radius, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != 2 or r.shape != (x.shape[0],):
            raise InvalidInputError("x", x.shape, "an (N, 2) array with N radii")
        if x.shape[0] < 1 or np.any(r <= 0) or not np.all(np.isfinite(x)):
            raise InvalidInputError("radius", "non-positive or non-finite", "r > 0, finite x")
        n = x.shape[0]
        self.material = material
        self.walls = list(walls or [])
        # particle record: x, y, vx, vy, ω, r, 1/m, 1/I; x, v, w, r are views of it
        self.P = np.zeros((n, 8))
        self._views()
        self.x[:] = x
        self.r[:] = r
        self.mass = (
            np.ascontiguousarray(mass, dtype=np.float64).copy()
            if mass is not None
            else material.density * math.pi * r**2
        )
        self.inertia = 0.5 * self.mass * r**2
        self.P[:, 6] = 1.0 / self.mass
        self.P[:, 7] = 1.0 / self.inertia
        self.rot = np.zeros(n)
        self.f = np.zeros((n, 2))
        self.tq = np.zeros(n)
        self.x_ref = self.x.copy()
        self.xb = self.x.copy()
        self.step = 0
        self.time = 0.0
        self.gravity = tuple(float(g) for g in gravity)
        self.skin = float(skin) if skin is not None else 0.3 * float(np.mean(r))
        self.bounds = bounds
        self.dt_crit = self.critical_dt()
        self.dt = float(dt) if dt is not None else safety * self.dt_crit
        if not (self.dt > 0) or self.dt > self.dt_crit:
            raise SimulationError(
                f"time step {self.dt:.3g} s is above the critical time step "
                f"{self.dt_crit:.3g} s = sqrt(m_min/k_max)",
                step=0,
                cause="dt above critical",
            )
        self.servo_gain = servo_gain
        self.servo_integral = servo_integral
        self.servo_vmax = servo_vmax
        self._set_walls()
        self.prm = self._params()
        self.pi = np.zeros(0, np.int64)
        self.pj = np.zeros(0, np.int64)
        self.ps = np.zeros(0)
        self.pm = np.zeros(0)
        self.pstart = np.zeros(n + 1, np.int64)
        self.qi = np.zeros(0, np.int64)
        self.qw = np.zeros(0, np.int64)
        self.qs = np.zeros(0)
        self.qm = np.zeros(0)
        self.qstart = np.zeros(n + 1, np.int64)
        self.stats = RunStats()
        self.ids = np.arange(n, dtype=np.int64)
        #: renumber the disks in spatial order every this many list builds (0 = never)
        self.sort_every = 25
        self.n_builds = 0
        #: the last step of an ``advance`` flagged the lists: rebuilt at the start of the
        #: next one, so that the contact forces read between chunks belong to the lists
        self.rebuild_pending = False
        self.rebuild()

    # ------------------------------------------------------------------ set-up
    def _views(self) -> None:
        self.x = self.P[:, 0:2]
        self.v = self.P[:, 2:4]
        self.w = self.P[:, 4]
        self.r = self.P[:, 5]

    def _set_walls(self) -> None:
        ws = self.walls
        nw = len(ws)
        self.wp0 = np.array([w.p0 for w in ws], dtype=np.float64).reshape(nw, 2)
        self.wp1 = np.array([w.p1 for w in ws], dtype=np.float64).reshape(nw, 2)
        self.wv = np.array([w.velocity for w in ws], dtype=np.float64).reshape(nw, 2)
        self.wkn = np.array([w.kn for w in ws], dtype=np.float64)
        self.wks = np.array([w.ks for w in ws], dtype=np.float64)
        self.wmu = np.array([w.mu for w in ws], dtype=np.float64)
        self.wmode = np.array([w.mode for w in ws], dtype=np.int64)
        self.wtarget = np.array([w.target_stress for w in ws], dtype=np.float64)
        nrm = np.array([w.normal for w in ws], dtype=np.float64).reshape(nw, 2)
        ln = np.linalg.norm(nrm, axis=1) if nw else np.zeros(0)
        self.wnorm = nrm / np.where(ln > 0, ln, 1.0)[:, None]
        self.wlref = np.array([w.length_ref for w in ws], dtype=np.int64).reshape(nw, 2)
        self.wF = np.zeros((nw, 2))
        self.wM = np.zeros(nw)
        self.wnc = np.zeros(nw, np.int64)
        self.wdisp = np.zeros((nw, 2))
        self.wint = np.zeros(nw)

    def _params(self) -> np.ndarray:
        m = self.material
        p = np.zeros(N_PRM)
        p[_contacts.P_DT] = self.dt
        p[_contacts.P_KN] = m.kn
        p[_contacts.P_KS] = m.ks
        p[_contacts.P_MU] = m.mu
        p[_contacts.P_ZN] = 2.0 * m.zeta_n
        p[_contacts.P_ZS] = 2.0 * m.zeta_s
        p[_contacts.P_GN] = m.gamma_n
        p[_contacts.P_MUR] = m.rolling_friction
        p[_contacts.P_GX] = self.gravity[0]
        p[_contacts.P_GY] = self.gravity[1]
        p[_contacts.P_ALPHA] = m.local_damping
        p[_contacts.P_SKIN] = self.skin
        p[_contacts.P_SERVO_GAIN] = self.servo_gain
        p[_contacts.P_SERVO_VMAX] = self.servo_vmax
        p[_contacts.P_SERVO_INT] = self.servo_integral
        p[_contacts.P_NOTENSION] = 1.0 if m.no_tension else 0.0
        return p

    def update_params(self) -> None:
        """Re-read material/dt/gravity/servo settings (call after changing them)."""
        self.prm = self._params()
        _contacts.pair_coefficients(self.prm, self.inv_m, self.pi, self.pj, self.pcoef)

    def critical_dt(self) -> float:
        """sqrt(m_min / k_max), k_max the largest of k_n and 2·k_s (rotation) of all contacts.

        (A single mass on a spring is stable up to 2·sqrt(m/k); the factor 2 is the margin
        for several contacts per disk, as in PFC's estimate.)
        """
        m = self.material
        ks = [m.kn, 2.0 * m.ks]
        for w in self.walls:
            ks += [w.kn, 2.0 * w.ks]
        kmax = max(ks)
        return math.sqrt(float(np.min(self.mass)) / kmax)

    def set_wall(self, b: int, **kw: Any) -> None:
        """Change a wall's mode, velocity or target stress between chunks."""
        if "mode" in kw:
            self.wmode[b] = int(kw["mode"])
            self.wint[b] = 0.0
        if "velocity" in kw:
            self.wv[b] = kw["velocity"]
        if "target_stress" in kw:
            self.wtarget[b] = float(kw["target_stress"])
        if "mu" in kw:
            self.wmu[b] = float(kw["mu"])

    def set_radii(self, r: np.ndarray) -> None:
        """Change the radii (radius expansion; masses are kept) and rebuild the lists."""
        self.r[:] = r
        self.rebuild()

    def set_friction(self, mu: float | None = None, wall_mu: float | None = None) -> None:
        """Change the disk-disk and/or every wall's friction coefficient."""
        if mu is not None:
            self.material.mu = float(mu)
        if wall_mu is not None:
            self.wmu[:] = float(wall_mu)
        self.update_params()

    # ------------------------------------------------------------- neighbours
    def rebuild(self) -> None:
        """Rebuild pair and wall-candidate lists, carrying the spring histories.

        Every ``sort_every`` builds the disks are first renumbered in spatial order (rows
        of cells, then x), which keeps the neighbours of a disk close in memory as the
        packing deforms; ``ids`` keeps each disk's original number.
        """
        self.n_builds += 1
        self.rebuild_pending = False
        if self.sort_every and self.n_builds % self.sort_every == 0 and self.pi.shape[0]:
            self.reorder()
            return
        pi, pj, pstart = _cells.build_pairs(self.x, self.r, self.skin)
        ps = np.zeros(pi.shape[0])
        pm = np.zeros(pi.shape[0])
        if self.pi.shape[0]:
            _cells.carry_history(pi, pj, self.pj, self.pstart, self.ps, self.pm, ps, pm)
        qi, qw, qstart = self._wall_candidates()
        qs = np.zeros(qi.shape[0])
        qm = np.zeros(qi.shape[0])
        if self.qi.shape[0]:
            _cells.carry_history(qi, qw, self.qw, self.qstart, self.qs, self.qm, qs, qm)
        self._install_lists(pi, pj, ps, pm, pstart, qi, qw, qs, qm, qstart)
        self.xb[:] = self.x
        self.wdisp[:] = 0.0
        self.stats.rebuilds += 1

    def _wall_candidates(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Disk–wall candidate pairs within the skin (empty lists without walls)."""
        if len(self.walls):
            return _cells.build_wall_candidates(self.x, self.r, self.wp0, self.wp1, self.skin)
        n = self.x.shape[0]
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(n + 1, np.int64)

    _PER_DISK = ("P", "mass", "inertia", "rot", "f", "tq", "x_ref", "xb", "ids")

    def reorder(self) -> None:
        """Renumber the disks in spatial order and rebuild the lists (histories kept)."""
        cs = 2.0 * float(self.r.max()) + self.skin
        row = np.floor((self.x[:, 1] - self.x[:, 1].min()) / cs)
        perm = np.lexsort((self.x[:, 0], row)).astype(np.int64)
        for k in self._PER_DISK:
            setattr(self, k, np.ascontiguousarray(getattr(self, k)[perm]))
        self._views()
        pi, pj, pstart = _cells.build_pairs(self.x, self.r, self.skin)
        ps = np.zeros(pi.shape[0])
        pm = np.zeros(pi.shape[0])
        _cells.carry_history_permuted(pi, pj, perm, self.pj, self.pstart, self.ps, self.pm,
                                      ps, pm, True)  # fmt: skip
        qi, qw, qstart = self._wall_candidates()
        qs = np.zeros(qi.shape[0])
        qm = np.zeros(qi.shape[0])
        if self.qi.shape[0]:
            _cells.carry_history_permuted(qi, qw, perm, self.qw, self.qstart, self.qs, self.qm,
                                          qs, qm, False)  # fmt: skip
        self._install_lists(pi, pj, ps, pm, pstart, qi, qw, qs, qm, qstart)
        self.xb[:] = self.x
        self.wdisp[:] = 0.0
        self.stats.rebuilds += 1

    def _install_lists(self, pi, pj, ps, pm, pstart, qi, qw, qs, qm, qstart) -> None:
        self.pi, self.pj, self.ps, self.pm, self.pstart = pi, pj, ps, pm, pstart
        self.qi, self.qw, self.qs, self.qm, self.qstart = qi, qw, qs, qm, qstart
        npair = pi.shape[0]
        self.po = np.zeros((npair, 4))
        self.pfn = np.zeros(npair)
        self.pcoef = np.zeros((npair, 2))
        self.inv_m = 1.0 / self.mass
        self.inv_I = 1.0 / self.inertia
        _contacts.pair_coefficients(self.prm, self.inv_m, pi, pj, self.pcoef)
        self.jstart, self.jidx = _cells.gather_index(self.x.shape[0], pj)
        nq = qi.shape[0]
        self.qf = np.zeros((nq, 2))
        self.qt = np.zeros(nq)
        self.qc = np.zeros((nq, 2))
        self.qfn = np.zeros(nq)

    # ---------------------------------------------------------------- running
    def _blocks(self, threads: int) -> tuple[np.ndarray, np.ndarray]:
        """Block bounds of the pairs and the disks, one block per thread.

        Disk block b holds the disks ib[b] ≤ i < ib[b + 1] and pair block b their pairs as
        first disk (kb = pstart[ib]), so that a thread's gather reads mostly the pair
        slots it wrote. The cut balances the work measured per disk: a touching pair
        costs about three times a pair inside the skin only (11.8 against 3.5 ns), and
        each pair is gathered twice.
        """
        n = self.x.shape[0]
        if threads <= 1 or n < 2 * threads:
            return _integrate.blocks(self.pi.shape[0], 1), _integrate.blocks(n, 1)
        cost = np.where(self.pfn != 0.0, 3.0, 1.0)
        first = np.bincount(self.pi, cost, minlength=n)
        touched = np.bincount(self.pi, minlength=n) + np.bincount(self.pj, minlength=n)
        work = np.cumsum(first + 0.5 * touched + 1.0)
        cuts = np.searchsorted(work, work[-1] * np.arange(1, threads) / threads)
        ib = np.concatenate([[0], cuts, [n]]).astype(np.int64)
        return self.pstart[ib].astype(np.int64), ib

    def _chunk(self, n: int) -> tuple[int, int]:
        kb, ib = self._blocks(numba.get_num_threads())
        return _integrate.run_chunk(
            n, kb, ib, self.prm, self.P, self.rot, self.f, self.tq, self.mass, self.xb,
            self.pi, self.pj, self.pcoef, self.ps, self.pm, self.po, self.pfn,
            self.pstart, self.jstart, self.jidx,
            self.qi, self.qw, self.qs, self.qm, self.qf, self.qt, self.qc, self.qfn,
            self.qstart,
            self.wp0, self.wp1, self.wv, self.wkn, self.wks, self.wmu, self.wmode,
            self.wtarget, self.wnorm, self.wlref, self.wF, self.wM, self.wnc, self.wdisp,
            self.wint,
        )  # fmt: skip

    def advance(self, nsteps: int, *, check: bool = True) -> None:
        """Advance exactly nsteps steps (rebuilding lists when needed), then check.

        Ctrl-C is held until the steps are done (see :func:`interrupts_deferred`)."""
        with interrupts_deferred():
            self._advance(nsteps)
        if check:
            self.check()

    def _advance(self, nsteps: int) -> None:
        self.prm[_contacts.P_DT] = self.dt
        left = int(nsteps)
        t0 = time.perf_counter()
        if self.rebuild_pending and left > 0:
            self.rebuild()
        while left > 0:
            done, flag = self._chunk(left)
            left -= done
            self.step += done
            self.time += done * self.dt
            if flag:
                if left > 0:
                    self.rebuild()
                else:
                    self.rebuild_pending = True
        self.stats.kernel_time += time.perf_counter() - t0
        self.stats.steps += int(nsteps)

    def check(self) -> None:
        """Stop with SimulationError on NaN, escaping disks or excessive overlap."""
        if not (np.all(np.isfinite(self.x)) and np.all(np.isfinite(self.v))):
            raise SimulationError(
                f"non-finite positions or velocities at step {self.step}",
                step=self.step,
                cause="NaN",
            )
        if self.bounds is not None:
            x0, x1, y0, y1 = self.bounds
            out = (
                (self.x[:, 0] < x0)
                | (self.x[:, 0] > x1)
                | (self.x[:, 1] < y0)
                | (self.x[:, 1] > y1)
            )
            if np.any(out):
                raise SimulationError(
                    f"{int(out.sum())} disk(s) escaped the domain at step {self.step}",
                    step=self.step,
                    cause="escape",
                )
        ov = self.max_overlap_ratio()
        # A soft contact under a strong force chain can legitimately reach half a radius
        # (k_n = 1e7 N/m, 2e5 Pa confinement and rolling resistance: measured 0.5); at
        # 0.9 r the pair is about to pass through each other: the state is meaningless.
        if ov > OVERLAP_LIMIT:
            raise SimulationError(
                f"overlap of {ov:.2f} radii at step {self.step} (energy blow-up or dt too large)",
                step=self.step,
                cause="overlap",
            )

    def max_overlap_ratio(self) -> float:
        """Largest overlap divided by the smaller radius of the contact."""
        best = 0.0
        if self.pi.shape[0]:
            d = np.linalg.norm(self.x[self.pj] - self.x[self.pi], axis=1)
            ov = (self.r[self.pi] + self.r[self.pj] - d) / np.minimum(
                self.r[self.pi], self.r[self.pj]
            )
            best = max(best, float(np.max(ov)))
        if self.qi.shape[0]:
            act = self.qfn != 0.0
            if np.any(act):
                d = np.linalg.norm(self.x[self.qi[act]] - self.qc[act], axis=1)
                ov = (self.r[self.qi[act]] - d) / self.r[self.qi[act]]
                best = max(best, float(np.max(ov)))
        return best

    def run(
        self,
        nsteps: int,
        *,
        every: int = 1000,
        callback: Callable[[Simulation], None] | None = None,
        checkpoint: Callable[[Simulation], None] | None = None,
        checkpoint_every: int = 0,
    ) -> None:
        """Advance nsteps in chunks of ``every``; callback after each chunk.

        ``checkpoint(sim)`` is called every ``checkpoint_every`` steps, on Ctrl-C (then
        KeyboardInterrupt propagates) and before a SimulationError propagates.
        """
        end = self.step + int(nsteps)
        try:
            while self.step < end:
                n = min(every, end - self.step)
                if checkpoint_every:
                    n = min(n, checkpoint_every - self.step % checkpoint_every)
                self.advance(n)
                if callback is not None:
                    callback(self)
                if (
                    checkpoint is not None
                    and checkpoint_every
                    and (self.step % checkpoint_every == 0)
                ):
                    checkpoint(self)
        except KeyboardInterrupt:
            if checkpoint is not None:
                checkpoint(self)
            raise
        except SimulationError:
            if checkpoint is not None:
                checkpoint(self)
            raise

    # ------------------------------------------------------------ diagnostics
    def contact_count(self) -> int:
        return int(np.count_nonzero(self.pfn != 0.0) + np.count_nonzero(self.qfn != 0.0))

    def active_pairs(self) -> np.ndarray:
        """Boolean mask of touching pairs (overlap > 0) of the current pair list."""
        d = np.linalg.norm(self.x[self.pj] - self.x[self.pi], axis=1)
        return d < self.r[self.pi] + self.r[self.pj]

    def coordination_number(self, mask: np.ndarray | None = None) -> float:
        """2·N_c/N_p over the disks in ``mask`` (disk-disk and disk-wall contacts)."""
        n = self.x.shape[0]
        z = self.contacts_per_particle()
        m = np.ones(n, bool) if mask is None else mask
        return float(np.sum(z[m]) / max(1, np.count_nonzero(m)))

    def contacts_per_particle(self) -> np.ndarray:
        n = self.x.shape[0]
        act = self.pfn != 0.0
        z = np.bincount(self.pi[act], minlength=n) + np.bincount(self.pj[act], minlength=n)
        qa = self.qfn != 0.0
        z = z + np.bincount(self.qi[qa], minlength=n)
        return z.astype(np.float64)

    def unbalanced_ratio(self) -> float:
        """Mean unbalanced force / mean contact force (PFC's 'mean ratio')."""
        act = self.pfn != 0.0
        fc = np.concatenate([np.abs(self.pfn[act]), np.abs(self.qfn[self.qfn != 0.0])])
        if fc.size == 0:
            return 0.0 if np.all(self.f == 0) else math.inf
        return float(np.mean(np.linalg.norm(self.f, axis=1)) / np.mean(fc))

    def contact_force_magnitude(self) -> np.ndarray:
        """Per disk: sum of |normal force| of its contacts (for VTK)."""
        n = self.x.shape[0]
        a = np.abs(self.pfn)
        out = np.bincount(self.pi, a, minlength=n) + np.bincount(self.pj, a, minlength=n)
        out += np.bincount(self.qi, np.abs(self.qfn), minlength=n)
        return out

    def kinetic_energy(self, synchronised: bool = True) -> float:
        """½Σ(m v² + I ω²); synchronised: velocities at the current time, v(t) =
        v(t−dt/2) + (dt/2)·F(t)/m, from a force evaluation at x(t) (leapfrog)."""
        v, w = self.v, self.w
        if synchronised:
            f, t = self.forces_now()
            v = v + 0.5 * self.dt * f / self.mass[:, None]
            w = w + 0.5 * self.dt * t / self.inertia
        return float(0.5 * np.sum(self.mass[:, None] * v**2) + 0.5 * np.sum(self.inertia * w**2))

    def forces_now(self) -> tuple[np.ndarray, np.ndarray]:
        """Net force and torque at the current positions without advancing the state."""
        save = {k: getattr(self, k).copy() for k in ("ps", "pm", "qs", "qm")}
        prm = self.prm.copy()
        prm[_contacts.P_ALPHA] = 0.0
        _contacts.pair_forces(
            0, self.pi.shape[0], prm, self.P.reshape(-1), self.pi, self.pj,
            self.pcoef.reshape(-1), self.ps, self.pm, self.po.reshape(-1), self.pfn,
        )  # fmt: skip
        _contacts.wall_forces(
            prm, self.P, self.mass, self.qi, self.qw, self.wp0,
            self.wp1, self.wv, self.wkn, self.wks, self.wmu, self.qs, self.qm, self.qf,
            self.qt, self.qc, self.qfn,
        )  # fmt: skip
        n = self.x.shape[0]
        f = self.mass[:, None] * np.array(self.gravity)[None, :]
        pf = self.po[:, :2]
        f = f + _scatter2(self.pi, pf, n) - _scatter2(self.pj, pf, n)
        t = np.bincount(self.pi, self.po[:, 2], minlength=n) + np.bincount(
            self.pj, self.po[:, 3], minlength=n
        )
        if self.qi.size:
            f += _scatter2(self.qi, self.qf, n)
            t = t + np.bincount(self.qi, self.qt, minlength=n)
        for k, val in save.items():
            getattr(self, k)[:] = val
        return f, t

    def potential_energy(self) -> float:
        """Gravity + elastic normal-spring energy ½k_n·U_n² (shear springs: ½F_s²/k_s)."""
        g = np.array(self.gravity)
        e = -float(np.sum(self.mass * (self.x @ g)))
        m = self.material
        if self.pi.size:
            d = np.linalg.norm(self.x[self.pj] - self.x[self.pi], axis=1)
            un = np.maximum(self.r[self.pi] + self.r[self.pj] - d, 0.0)
            e += 0.5 * m.kn * float(np.sum(un**2))
            if m.ks > 0:
                e += 0.5 * float(np.sum(self.ps**2)) / m.ks
        for q in range(self.qi.size):
            i, b = self.qi[q], self.qw[q]
            _, _, d = _cells.segment_distance(
                self.x[i, 0], self.x[i, 1], *self.wp0[b], *self.wp1[b]
            )
            un = max(self.r[i] - d, 0.0)
            e += 0.5 * self.wkn[b] * un**2
            if self.wks[b] > 0:
                e += 0.5 * self.qs[q] ** 2 / self.wks[b]
        return e

    def wall_stress(self, b: int) -> float:
        """Normal stress on wall b (compression positive) over its loaded length."""
        ll = _integrate.wall_length(b, self.wp0, self.wp1, self.wnorm, self.wlref)
        return float(-(self.wF[b] @ self.wnorm[b]) / ll)

    # ------------------------------------------------------------ measurement
    def measure(self, centre: tuple[float, float], radius: float) -> dict[str, Any]:
        """PFC-style measurement circle.

        Each disk weighs w_p = A_p∩circle / A_p (exact lens area); with the contact
        forces F on disk p at points x_c (disk-disk: the middle of the overlap),
            σ = −(1/A) Σ_p w_p Σ_c (x_c − x_p) ⊗ F_c      (compression positive),
        porosity n = 1 − Σ_p A_p∩circle / A, coordination 2N_c/N_p over disks whose centre
        is inside (disk-disk and disk-wall contacts).
        """
        cx, cy = centre
        area = math.pi * radius**2
        d = np.hypot(self.x[:, 0] - cx, self.x[:, 1] - cy)
        inter = _lens_area(d, self.r, radius)
        wgt = inter / (math.pi * self.r**2)
        n = self.x.shape[0]
        s = np.zeros((n, 2, 2))
        act = self.pfn != 0.0
        pi, pj = self.pi[act], self.pj[act]
        fi = self.po[act, :2]
        dx = self.x[pj] - self.x[pi]
        dist = np.linalg.norm(dx, axis=1)
        nrm = dx / dist[:, None]
        # contact point in the middle of the overlap (PFC): the two arms add up to the
        # branch vector, so that a box of disks in equilibrium gives its wall stresses
        half = 0.5 * (self.r[pi] + self.r[pj] - dist)
        arm_i = (self.r[pi] - half)[:, None] * nrm
        arm_j = -(self.r[pj] - half)[:, None] * nrm
        np.add.at(s, pi, arm_i[:, :, None] * fi[:, None, :])
        np.add.at(s, pj, arm_j[:, :, None] * (-fi)[:, None, :])
        qa = self.qfn != 0.0
        if np.any(qa):
            qi = self.qi[qa]
            arm = self.qc[qa] - self.x[qi]
            np.add.at(s, qi, arm[:, :, None] * self.qf[qa][:, None, :])
        sigma = -np.einsum("p,pij->ij", wgt, s) / area
        sigma = 0.5 * (sigma + sigma.T)
        inside = d < radius
        return {
            "stress": sigma,
            "porosity": float(1.0 - np.sum(inter) / area),
            "coordination": self.coordination_number(inside),
            "particles": int(np.count_nonzero(inside)),
        }

    # ------------------------------------------------------------- checkpoint
    _STATE = (
        "P", "mass", "inertia", "rot", "f", "tq", "x_ref", "xb", "ids",
        "pi", "pj", "ps", "pm", "pstart", "qi", "qw", "qs", "qm", "qstart",
        "wp0", "wp1", "wv", "wkn", "wks", "wmu", "wmode", "wtarget", "wnorm", "wlref",
        "wF", "wM", "wnc", "wdisp", "wint", "prm",
    )  # fmt: skip

    #: the last evaluated contact forces (read between chunks: unbalanced ratio,
    #: measurement circles, coordination); restored with the state when present
    _FORCES = ("po", "pfn", "qf", "qt", "qc", "qfn")

    def state_dict(self) -> dict[str, np.ndarray]:
        d = {k: np.array(getattr(self, k)) for k in self._STATE + self._FORCES}
        d["scalars"] = np.array(
            [self.step, self.time, self.dt, self.skin, self.dt_crit, self.sort_every,
             self.n_builds, float(self.rebuild_pending)]
        )  # fmt: skip
        if self.bounds is not None:
            d["bounds"] = np.array(self.bounds, dtype=np.float64)
        return d

    @classmethod
    def split_state(
        cls, arrays: dict[str, np.ndarray]
    ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        """(the engine's arrays of a checkpoint, the arrays a driver saved beside them)."""
        own = {*cls._STATE, *cls._FORCES, "scalars", "bounds"}
        return (
            {k: v for k, v in arrays.items() if k in own},
            {k: v for k, v in arrays.items() if k not in own},
        )

    @classmethod
    def from_state(
        cls,
        state: dict[str, np.ndarray],
        material: Material,
        walls: list[Wall],
        *,
        bounds: tuple[float, float, float, float] | None = None,
    ) -> Simulation:
        """A simulation restored from :meth:`state_dict` (a checkpoint): continuing it
        gives the same bits as continuing the one that was saved. ``material`` and
        ``walls`` are the settings the saved run had at that moment (the wall positions,
        velocities and servo states come from the state); gravity, dt, the servo
        constants and the escape bounds come from the state (``bounds`` overrides)."""
        sim = cls.__new__(cls)
        sim.material = material
        sim.walls = list(walls)
        if bounds is None and "bounds" in state:
            bounds = tuple(float(v) for v in state["bounds"])  # type: ignore[assignment]
        sim.bounds = bounds
        prm = state["prm"]
        sim.gravity = (float(prm[_contacts.P_GX]), float(prm[_contacts.P_GY]))
        sim.servo_gain = float(prm[_contacts.P_SERVO_GAIN])
        sim.servo_vmax = float(prm[_contacts.P_SERVO_VMAX])
        sim.servo_integral = float(prm[_contacts.P_SERVO_INT])
        sim.stats = RunStats()
        sim.load_state(state)
        return sim

    def load_state(self, d: dict[str, np.ndarray]) -> None:
        for k in self._STATE:
            setattr(self, k, np.array(d[k]))
        self._views()
        step, t, dt, skin, dtc, se, nb, *pending = d["scalars"]
        self.step, self.time, self.dt, self.skin, self.dt_crit = int(step), t, dt, skin, dtc
        self.sort_every, self.n_builds = int(se), int(nb)
        self.rebuild_pending = bool(pending and pending[0])
        self._install_lists(
            self.pi, self.pj, self.ps, self.pm, self.pstart,
            self.qi, self.qw, self.qs, self.qm, self.qstart,
        )  # fmt: skip
        for k in self._FORCES:
            if k in d:
                setattr(self, k, np.array(d[k]))


def _scatter2(idx: np.ndarray, val: np.ndarray, n: int) -> np.ndarray:
    out = np.zeros((n, 2))
    out[:, 0] = np.bincount(idx, val[:, 0], minlength=n)
    out[:, 1] = np.bincount(idx, val[:, 1], minlength=n)
    return out


def _lens_area(d: np.ndarray, r: np.ndarray, big: float) -> np.ndarray:
    """Area of the intersection of disks (radius r, centre distance d) with a circle."""
    d = np.asarray(d, float)
    r = np.asarray(r, float)
    out = np.zeros_like(d)
    inside = d <= big - r
    out[inside] = math.pi * r[inside] ** 2
    part = (~inside) & (d < big + r)
    if np.any(part):
        dd, rr = d[part], r[part]
        a1 = rr**2 * np.arccos(np.clip((dd**2 + rr**2 - big**2) / (2 * dd * rr), -1, 1))
        a2 = big**2 * np.arccos(np.clip((dd**2 + big**2 - rr**2) / (2 * dd * big), -1, 1))
        a3 = 0.5 * np.sqrt(
            np.maximum((-dd + rr + big) * (dd + rr - big) * (dd - rr + big) * (dd + rr + big), 0)
        )
        out[part] = a1 + a2 - a3
    return out
