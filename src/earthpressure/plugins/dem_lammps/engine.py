""":class:`LammpsEngine`: the :class:`~earthpressure.dem.engine.DEMEngine` of LAMMPS.

The engine drives LAMMPS through its Python library, chunk by chunk, on one or several MPI
ranks (:mod:`._session`). Every option of :class:`~earthpressure.dem.engine.ContactMaterial`
and :class:`~earthpressure.dem.engine.EngineSetup` maps exactly onto LAMMPS or is refused by
name (the mapping and its derivation: ``docs/dem-lammps.md``):

* 2D disks of unit thickness: ``dimension 2``, ``atom_style sphere``, per-atom mass m
  (ρπr² unless given), ``fix nve/sphere disc`` (I = m r²/2), ``fix enforce2d``;
* disk–disk: ``pair_style gran/hooke/history k_n k_s 0 0 μ 0``: F_n = k_n U_n, the
  incremental tangential spring F_s ← F_s − k_s v_t Δt carried in the contact plane,
  capped at μ F_n, its moment about each centre at the full radius — the numba engine's
  law term for term. (``pair_style granular`` puts that moment at r − U_n/2 in LAMMPS
  2025, which is why it is not used; rolling resistance, which needs it, is refused.)
* walls: one moving region per segment (a block, or a prism for an inclined segment,
  whose face is the segment) with ``fix wall/gran/region hooke/history`` and its
  ``contacts`` array (the force on each disk and the contact point);
* Cundall's local damping: ``fix damping/cundall α α``, after a ``store/force`` fix
  that keeps the undamped net force (:meth:`net_forces`).

Velocity Verlet and leapfrog: LAMMPS evaluates F(t + Δt) with v(t + Δt/2), as the
leapfrog of the numba engine does with its stored velocity; each ``advance`` continues the
previous one exactly (``run N pre no``), so that chunks, checkpoints and restores do not
change the trajectory. A restored engine's set-up builds the neighbour lists from the
positions of its step; so, at every chunk boundary (a possible checkpoint), the running
engine's lists are built from that step's positions too. For chunks of the servo's length
(:data:`REBUILD_EVERY` steps or fewer, starting at a multiple of it) LAMMPS rebuilds them
inside every step that is a multiple of REBUILD_EVERY (``fix balance`` with a threshold
never reached: a forced rebuild, no re-balancing), so that such a chunk needs no set-up;
any other chunk begins with a set-up that rebuilds them and changes nothing else
(``_session.Node.resync``), and so does a switch between the two. A
set-up also re-caps the sliding springs (F_s rescaled to μF_n where the last step's cap is
exceeded by round-off; measured: it changes the trajectory at μ = 0.5, not at μ = 100):
that of a restore or a resync runs with a friction no spring reaches and with the walls'
fixes skipping every atom, and the forces and the fixes' per-atom values are put back. Each
chunk is one call on the ranks: the walls' variables set since the last chunk, the rebuild
if any, the run and the wall sums.
"""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
from typing import Any

import numpy as np

from earthpressure.dem.engine import (
    ContactMaterial,
    ContactSnapshot,
    DEMEngine,
    EngineSetup,
    EngineState,
    WallSpec,
)
from earthpressure.dem.loop import interrupts_deferred
from earthpressure.errors import CapabilityError, InvalidInputError, SimulationError

from ._session import Session

__all__ = ["CAPABILITIES", "LammpsEngine", "check_material"]

#: what the LAMMPS engine can do (keys of earthpressure.dem.engine.CAPABILITIES)
CAPABILITIES = frozenset({"local-damping", "set-radii", "wall-moment", "restart", "mpi"})

#: depth of a wall's region behind its face, in units of the largest of the segment's
#: length and 1 m (disks never reach its back)
_DEPTH = 10.0

_I64 = np.int64

#: while the chunks are this long or shorter (the servo's), LAMMPS rebuilds the neighbour
#: lists inside every step that is a multiple of this: a chunk starting there needs no
#: set-up before it (a rebuild costs about half a set-up: not worth it for long chunks)
REBUILD_EVERY = 10
#: the friction of the pair style during a set-up that must not re-cap springs (the
#: largest gran/hooke/history accepts; a spring reaches at most μ ≤ 1e4 times F_n)
_FREE_MU = 1e4


def check_material(material: ContactMaterial) -> None:
    """Refuse, by name, what the LAMMPS engine cannot map exactly."""
    for name in ("zeta_n", "zeta_s", "gamma_n"):
        v = float(getattr(material, name))
        if v != 0.0:
            raise CapabilityError(
                "lammps",
                "viscous-damping",
                f"{name} = {v:g} (LAMMPS caps the tangential force at μ times the damped "
                "normal force and damps the spring while it slides; the numba engine at μ "
                "times the elastic one, undamped while sliding)",
            )
    if material.rolling_friction != 0.0:
        raise CapabilityError(
            "lammps",
            "rolling-resistance",
            f"rolling_friction = {material.rolling_friction:g} (LAMMPS's rolling model lives "
            "in pair_style granular, whose tangential moment arm is r − U_n/2, not r)",
        )
    for name in ("kn", "ks", "mu", "density"):
        v = float(getattr(material, name))
        if not math.isfinite(v) or v < 0 or (name in ("kn", "density") and v == 0):
            raise InvalidInputError(f"material.{name}", v, "finite, > 0 (ks, mu: >= 0)")


def _fmt(v: float) -> str:
    """A float as LAMMPS reads it back to the same bits."""
    return repr(float(v))


class LammpsEngine(DEMEngine):
    """A running LAMMPS simulation (see the module docstring)."""

    backend = "lammps"
    capabilities = CAPABILITIES

    def __init__(self) -> None:  # use create() or restore()
        self.s: Session
        self.walls = ()
        self.bounds = None
        self._mat = ContactMaterial()
        self._n = 0
        self._step = 0
        self._time = 0.0
        self._dt = 0.0
        self._dt_crit = 0.0
        self._skin = 0.0
        self._gravity = (0.0, 0.0)
        self._box: tuple[float, float, float, float] = (0.0, 1.0, 0.0, 1.0)
        #: per wall: displacement x0 (2,) at step s0, velocity (2,)
        self._wx0 = np.zeros((0, 2))
        self._wv = np.zeros((0, 2))
        self._ws0 = np.zeros(0, _I64)
        self._wmu = np.zeros(0)
        self._index: dict[str, int] = {}
        self._version = 0
        self._cache: dict[str, tuple[int, Any]] = {}
        self._broken: str | None = None
        self._servo = (0.5, 0.002, 1.0)
        #: wall variables set since the last run, sent with the next one
        self._pending: dict[str, float] = {}
        #: the lists must be rebuilt before the next run (write_restart re-distributes)
        self._resync = False
        #: whether LAMMPS rebuilds the lists in every REBUILD_EVERY-th step (fix EPnb)
        self._forced = False

    # ================================================================== creation
    @classmethod
    def create(cls, setup: EngineSetup, ranks: int = 1) -> LammpsEngine:
        """An engine of ``setup`` on ``ranks`` MPI ranks."""
        check_material(setup.material)
        x = np.ascontiguousarray(setup.x, dtype=np.float64)
        r = np.ascontiguousarray(setup.radius, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != 2 or r.shape != (x.shape[0],):
            raise InvalidInputError("x", x.shape, "an (N, 2) array with N radii")
        if x.shape[0] < 1 or np.any(r <= 0) or not np.all(np.isfinite(x)):
            raise InvalidInputError("radius", "non-positive or non-finite", "r > 0, finite x")
        n = x.shape[0]
        mat = setup.material
        mass = (
            np.ascontiguousarray(setup.mass, dtype=np.float64).copy()
            if setup.mass is not None
            else mat.density * math.pi * r**2
        )
        if mass.shape != (n,) or np.any(~(mass > 0)):
            raise InvalidInputError("mass", mass.shape, f"({n},) positive masses")
        ids = np.arange(n, dtype=_I64) if setup.ids is None else np.asarray(setup.ids, _I64)
        if ids.shape != (n,) or not np.array_equal(np.sort(ids), np.arange(n)):
            raise InvalidInputError("ids", ids.shape, f"a permutation of 0 … {n - 1}")
        walls = tuple(setup.walls)
        names = [w.name for w in walls]
        if len(set(names)) != len(names):
            raise InvalidInputError("walls", names, "distinct wall names")
        eng = cls()
        eng.walls = walls
        eng.bounds = setup.bounds
        eng._index = {w.name: b for b, w in enumerate(walls)}
        eng._mat = mat
        eng._n = n
        eng._gravity = (float(setup.gravity[0]), float(setup.gravity[1]))
        eng._servo = (setup.servo_gain, setup.servo_integral, setup.servo_vmax)
        ks = [mat.kn, 2.0 * mat.ks] + [k for w in walls for k in (w.kn, 2.0 * w.ks)]
        eng._dt_crit = math.sqrt(float(np.min(mass)) / max(ks))
        eng._dt = float(setup.dt) if setup.dt is not None else setup.safety * eng._dt_crit
        if not (eng._dt > 0) or eng._dt > eng._dt_crit:
            raise SimulationError(
                f"time step {eng._dt:.3g} s is above the critical time step "
                f"{eng._dt_crit:.3g} s = sqrt(m_min/k_max)",
                step=0,
                cause="dt above critical",
            )
        eng._skin = float(setup.skin) if setup.skin is not None else 0.3 * float(np.mean(r))
        nw = len(walls)
        eng._wx0 = np.zeros((nw, 2))
        eng._wv = np.zeros((nw, 2))
        eng._ws0 = np.zeros(nw, _I64)
        eng._wmu = np.array([w.mu for w in walls], dtype=np.float64)
        eng._box = eng._domain(x, r)
        # values by LAMMPS atom ID (ID k + 1 = original disk number k)
        xs = np.empty_like(x)
        xs[ids] = x
        rs = np.empty_like(r)
        rs[ids] = r
        ms = np.empty_like(mass)
        ms[ids] = mass
        vs = np.zeros((n, 2))
        ws = np.zeros(n)
        if setup.velocity is not None:
            vs[ids] = np.asarray(setup.velocity, dtype=np.float64)
        if setup.angular_velocity is not None:
            ws[ids] = np.asarray(setup.angular_velocity, dtype=np.float64)
        eng.s = Session(ranks)
        s = eng.s
        s.call("commands", eng._header())
        s.call("create_atoms", np.arange(1, n + 1, dtype=_I64), xs)
        s.call("scatter", {"radius": rs, "rmass": ms, "v": vs, "omega": ws})
        s.call("align_pairs")
        s.call("commands", eng._model() + eng._wall_commands() + eng._tail())
        s.call("note_pair")
        eng._set_wall_variables()
        # the first setup evaluates F(0) with the given velocities as leapfrog's v(−Δt/2)
        # (their damping term too); then v(0) = v(−Δt/2) + (Δt/2)·F_d(0)/m, so that the
        # first half kick of the next run gives leapfrog's v(Δt/2)
        s.call("setup")
        s.call("half_step_forward", 0.5 * eng._dt)
        return eng

    def _domain(self, x: np.ndarray, r: np.ndarray) -> tuple[float, float, float, float]:
        """The simulation box: the escape bounds, or the disks and walls with a margin
        (shrink-wrapped boundaries grow it if a disk leaves)."""
        if self.bounds is not None:
            x0, x1, y0, y1 = (float(v) for v in self.bounds)
        else:
            pts = [x - r.max(), x + r.max()]
            for w in self.walls:
                pts.append(np.array([w.p0, w.p1], dtype=np.float64))
            allp = np.concatenate(pts)
            x0, y0 = allp.min(axis=0)
            x1, y1 = allp.max(axis=0)
        pad = 0.05 * max(x1 - x0, y1 - y0) + 4.0 * float(r.max())
        return (x0 - pad, x1 + pad, y0 - pad, y1 + pad)

    def _header(self) -> list[str]:
        x0, x1, y0, y1 = self._box
        return [
            "units si",
            "dimension 2",
            "atom_style sphere",
            "atom_modify map array sort 0 0.0",
            "boundary m m p",
            "newton off",
            "comm_modify vel yes",
            f"region EPbox block {_fmt(x0)} {_fmt(x1)} {_fmt(y0)} {_fmt(y1)} -0.5 0.5",
            "create_box 1 EPbox",
        ]

    def _pair_style(self) -> str:
        m = self._mat
        return f"pair_style gran/hooke/history {_fmt(m.kn)} {_fmt(m.ks)} 0.0 0.0 {_fmt(m.mu)} 0"

    def _model(self) -> list[str]:
        lines = [
            self._pair_style(),
            "pair_coeff * *",
            f"neighbor {_fmt(self._skin)} bin",
            "neigh_modify delay 0 every 1 check yes",
            f"timestep {_fmt(self._dt)}",
            "fix EPnve all nve/sphere disc",
        ]
        gx, gy = self._gravity
        g = math.hypot(gx, gy)
        if g > 0:
            lines.append(f"fix EPgrav all gravity {_fmt(g)} vector {_fmt(gx)} {_fmt(gy)} 0.0")
        return lines

    def _wall_region(self, b: int, w: WallSpec) -> str:
        """The region of wall b: a solid behind its face, the face being the segment."""
        (ax, ay), (bx, by) = w.p0, w.p1
        nx, ny = w.normal
        ln = math.hypot(bx - ax, by - ay)
        depth = _DEPTH * max(ln, 1.0)
        move = f"move v_EPw{b}dx v_EPw{b}dy NULL units box side out"
        if ay == by:  # horizontal: block below (normal up) or above
            lo, hi = sorted((ax, bx))
            y0, y1 = (ay - depth, ay) if ny > 0 else (ay, ay + depth)
            return (
                f"region EPw{b} block {_fmt(lo)} {_fmt(hi)} {_fmt(y0)} {_fmt(y1)} -0.5 0.5 {move}"
            )
        if ax == bx:  # vertical
            lo, hi = sorted((ay, by))
            x0, x1 = (ax - depth, ax) if nx > 0 else (ax, ax + depth)
            return (
                f"region EPw{b} block {_fmt(x0)} {_fmt(x1)} {_fmt(lo)} {_fmt(hi)} -0.5 0.5 {move}"
            )
        # inclined: a prism with two horizontal edges and the segment as a tilted side
        if ay > by:
            (ax, ay), (bx, by) = (bx, by), (ax, ay)
        tilt = bx - ax
        if nx < 0:  # sample to the left: the prism extends to the right
            x0, x1 = ax, ax + depth
        else:
            x0, x1 = ax - depth, ax
        return (
            f"region EPw{b} prism {_fmt(x0)} {_fmt(x1)} {_fmt(ay)} {_fmt(by)} -0.5 0.5 "
            f"{_fmt(tilt)} 0.0 0.0 {move}"
        )

    def _wall_fix(self, b: int, w: WallSpec, mu: float) -> str:
        return (
            f"fix EPwf{b} EPwall wall/gran/region granular hooke {_fmt(w.kn)} 0.0 "
            f"tangential linear_history {_fmt(w.ks)} 0.0 {_fmt(mu)} region EPw{b} contacts"
        )

    def _wall_commands(self) -> list[str]:
        # the walls act on the group EPwall (every disk), emptied during a quiet set-up
        lines: list[str] = ["group EPwall type 1"] if self.walls else []
        for b, w in enumerate(self.walls):
            lines += [
                f"variable EPw{b}x0 internal 0.0",
                f"variable EPw{b}y0 internal 0.0",
                f"variable EPw{b}vx internal 0.0",
                f"variable EPw{b}vy internal 0.0",
                f"variable EPw{b}s0 internal 0.0",
                f"variable EPw{b}dx equal v_EPw{b}x0+v_EPw{b}vx*(step-v_EPw{b}s0)*dt",
                f"variable EPw{b}dy equal v_EPw{b}y0+v_EPw{b}vy*(step-v_EPw{b}s0)*dt",
                self._wall_region(b, w),
                self._wall_fix(b, w, float(self._wmu[b])),
            ]
        return lines

    def _damping(self) -> list[str]:
        """Cundall's damping F − α|F|·sign(v), per component, with sign(0) = 0.

        ``fix damping/cundall`` multiplies F by 1 − α·s, s = +1 if F·v ≥ 0 else −1:
        the same for v ≠ 0, but it damps a disk at rest (v = 0). Its per-atom scale
        (an atom-style variable) switches it off where v = 0 (translation) and where
        ω = 0 (rotation, read through a per-atom compute), as two fixes. A disk with
        exactly one of v_x, v_y zero is damped in both components (the numba engine: only
        in the other one).
        """
        a = _fmt(self._mat.local_damping)
        return [
            "variable EPsv atom (vx!=0.0)||(vy!=0.0)",
            "variable EPsw atom c_EPom!=0.0",
            f"fix EPdamp all damping/cundall {a} 0.0 scale v_EPsv",
            f"fix EPdampw all damping/cundall 0.0 {a} scale v_EPsw",
        ]

    def _after_walls(self) -> list[str]:
        """The fixes that must come after the walls (and in this order): the undamped net
        force, the damping, 2D, and a fix that makes computes current at every step (a
        per-atom compute read by a variable during a run is otherwise evaluated once)."""
        lines = ["fix EPsf all store/force"]
        if self._mat.local_damping > 0:
            lines += self._damping()
        return [*lines, "fix EP2d all enforce2d", "fix EPclear all ave/time 1 1 1 v_EPzero"]

    def _unfix_after_walls(self) -> list[str]:
        lines = ["unfix EPsf"]
        if self._mat.local_damping > 0:
            lines += ["unfix EPdamp", "unfix EPdampw"]
        return [*lines, "unfix EP2d", "unfix EPclear"]

    def _tail(self) -> list[str]:
        return [
            "compute EPom all property/atom omegaz",
            "variable EPzero equal 0.0",
            *self._after_walls(),
            "compute EPpl all pair/local fx fy p1 p2",
            "compute EPpp all property/local patom1 patom2",
            "thermo_style custom step",
            "thermo 0",
        ]

    def _forced_rebuilds(self, on: bool) -> list[str]:
        """Commands switching the rebuild inside every REBUILD_EVERY-th step on or off
        (``fix balance`` forces one there; its threshold, the most atoms of a rank over
        their mean, is never met)."""
        if on:
            return [f"fix EPnb all balance {REBUILD_EVERY} 1e30 shift xy 1 1.1"]
        return ["unfix EPnb"]

    def _kept_arrays(self) -> list[str]:
        """The per-atom arrays a rebuild must not change: the last step's forces and
        torques, the undamped net force, the walls' contact arrays."""
        return ["f", "torque", "fix:EPsf", *(f"fix:EPwf{b}" for b in range(len(self.walls)))]

    def _quiet(self) -> tuple[list[str], list[str]]:
        """The commands around a set-up that must leave the springs as they are (see
        ``_session.Node.quiet_setup``)."""
        m = self._mat
        free = f"pair_style gran/hooke/history {_fmt(m.kn)} {_fmt(m.ks)} 0.0 0.0 {_fmt(_FREE_MU)} 0"
        before, after = [free], [self._pair_style()]
        if self.walls:
            before.append("group EPwall clear")
            after.append("group EPwall type 1")
        return before, after

    def _wall_values(self, b: int) -> dict[str, float]:
        return {
            f"EPw{b}x0": float(self._wx0[b, 0]),
            f"EPw{b}y0": float(self._wx0[b, 1]),
            f"EPw{b}vx": float(self._wv[b, 0]),
            f"EPw{b}vy": float(self._wv[b, 1]),
            f"EPw{b}s0": float(self._ws0[b]),
        }

    def _set_wall_variables(self) -> None:
        for b in range(len(self.walls)):
            self._pending.update(self._wall_values(b))
        self._flush()

    def _flush(self) -> None:
        """Send the wall variables set since the last run (before a set-up or a restart
        file, which evaluate them; a run takes them with it)."""
        if self._pending:
            self.s.call("set_internal", list(self._pending.items()))
            self._pending = {}

    # ================================================================== persistence
    def state(self) -> EngineState:
        """LAMMPS's restart file (its bytes) plus what the restart file does not hold: the
        last forces and torques, the last net forces and wall contact arrays (put back
        after the restore's set-up), the walls' motion, the material and the clocks."""
        self._flush()
        fd, path = tempfile.mkstemp(suffix=".restart", prefix="ep-lammps-")
        os.close(fd)
        try:
            self.s.call("write_restart", path)
            with open(path, "rb") as fh:
                blob = np.frombuffer(fh.read(), dtype=np.uint8).copy()
        finally:
            os.unlink(path)
        self._resync = True  # write_restart re-distributed the atoms (and re-initialised)
        kept = tuple(self._kept_arrays())
        g = self._gather(kept)
        arrays = {
            "restart": blob,
            "f": g["f"][:, :2].copy(),
            "torque": g["torque"][:, 2].copy(),
            **{"kept:" + k: g[k].copy() for k in kept[2:]},
            "wall_x0": self._wx0.copy(),
            "wall_v": self._wv.copy(),
            "wall_s0": self._ws0.copy(),
            "wall_mu": self._wmu.copy(),
        }
        meta = {
            "material": self._mat.to_dict(),
            "walls": [w.to_dict() for w in self.walls],
            "step": self._step,
            "time": self._time,
            "dt": self._dt,
            "dt_critical": self._dt_crit,
            "skin": self._skin,
            "gravity": list(self._gravity),
            "bounds": None if self.bounds is None else list(self.bounds),
            "box": list(self._box),
            "n": self._n,
            "servo": list(self._servo),
            "ranks": self.s.ranks,
            "history_fix": self.s.call("history_fix"),
            "forced_rebuilds": self._forced,
        }
        return EngineState(self.backend, arrays, meta)

    @classmethod
    def restore(cls, state: EngineState, ranks: int = 1) -> LammpsEngine:
        """An engine continuing the saved one (bit for bit on the same number of ranks)."""
        m, a = state.meta, state.arrays
        for k in ("restart", "f", "torque", "wall_x0", "wall_v", "wall_s0", "wall_mu"):
            if k not in a:
                raise ValueError(f"engine arrays missing: {k}")
        eng = cls()
        eng.walls = tuple(WallSpec.from_dict(w) for w in m["walls"])
        eng._index = {w.name: b for b, w in enumerate(eng.walls)}
        eng._mat = ContactMaterial(**m["material"])
        check_material(eng._mat)
        eng._n = int(m["n"])
        eng._step = int(m["step"])
        eng._time = float(m["time"])
        eng._dt = float(m["dt"])
        eng._dt_crit = float(m["dt_critical"])
        eng._skin = float(m["skin"])
        eng._gravity = (float(m["gravity"][0]), float(m["gravity"][1]))
        bd = m["bounds"]
        eng.bounds = (
            None if bd is None else (float(bd[0]), float(bd[1]), float(bd[2]), float(bd[3]))
        )
        bx = [float(v) for v in m["box"]]
        eng._box = (bx[0], bx[1], bx[2], bx[3])
        eng._servo = tuple(m.get("servo", eng._servo))
        nw = len(eng.walls)
        eng._wx0 = np.asarray(a["wall_x0"], dtype=np.float64).reshape(nw, 2).copy()
        eng._wv = np.asarray(a["wall_v"], dtype=np.float64).reshape(nw, 2).copy()
        eng._ws0 = np.asarray(a["wall_s0"], dtype=_I64).reshape(nw).copy()
        eng._wmu = np.asarray(a["wall_mu"], dtype=np.float64).reshape(nw).copy()
        f = np.asarray(a["f"], dtype=np.float64)
        t = np.asarray(a["torque"], dtype=np.float64)
        if f.shape != (eng._n, 2) or t.shape != (eng._n,):
            raise ValueError(f"f {f.shape} / torque {t.shape} do not fit {eng._n} disks")
        fd, path = tempfile.mkstemp(suffix=".restart", prefix="ep-lammps-")
        os.close(fd)
        try:
            eng.s = Session(ranks)
            blob = np.asarray(a["restart"], dtype=np.uint8).tobytes()
            eng.s.call_root_data("read_restart", blob, str(m.get("history_fix", "")), path)
        finally:
            os.unlink(path)
        s = eng.s
        # what a restart file does not hold
        s.call("commands", ["newton off", "comm_modify vel yes", "atom_modify sort 0 0.0"])
        eng._forced = bool(m.get("forced_rebuilds", False))
        lines = eng._model()[2:] + eng._wall_commands() + eng._tail()
        s.call("commands", lines + (eng._forced_rebuilds(True) if eng._forced else []))
        eng._set_wall_variables()
        f3 = np.zeros((eng._n, 3))
        f3[:, :2] = f
        t3 = np.zeros((eng._n, 3))
        t3[:, 2] = t
        values = {"f": f3, "torque": t3}
        kept = eng._kept_arrays()[2:]
        if all("kept:" + k in a for k in kept):
            # the set-up builds the lists and leaves the springs as they were saved
            s.call("quiet_setup", *eng._quiet())
            values.update({k: np.asarray(a["kept:" + k], dtype=np.float64) for k in kept})
        else:  # a checkpoint of an earlier version: its set-up re-capped the springs
            s.call("setup")
        s.call("scatter", values)
        return eng

    def close(self) -> None:
        """Free the LAMMPS instance(s) (also done when the engine is collected)."""
        s = getattr(self, "s", None)
        if s is not None:
            s.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):  # at interpreter exit
            self.close()

    # ================================================================== clocks
    @property
    def n(self) -> int:
        return self._n

    @property
    def step(self) -> int:
        return self._step

    @property
    def time(self) -> float:
        return self._time

    @property
    def dt(self) -> float:
        return self._dt

    @property
    def dt_critical(self) -> float:
        return self._dt_crit

    @property
    def skin(self) -> float:
        return self._skin

    @property
    def material(self) -> ContactMaterial:
        return self._mat

    @property
    def ranks(self) -> int:
        """MPI ranks this engine runs on."""
        return self.s.ranks

    # ================================================================== state
    def _gather(self, names: tuple[str, ...]) -> dict[str, np.ndarray]:
        key = "g:" + ",".join(names)
        hit = self._cache.get(key)
        if hit is not None and hit[0] == self._version:
            out: dict[str, np.ndarray] = hit[1]
            return out
        g = self.s.call("gather", list(names))
        assert g is not None
        if g["id"].shape[0] != self._n:
            raise SimulationError(
                f"LAMMPS holds {g['id'].shape[0]} of {self._n} disks at step {self._step}",
                step=self._step,
                cause="escape",
            )
        for k in g:
            g[k].setflags(write=False)
        self._cache[key] = (self._version, g)
        return g  # type: ignore[no-any-return]

    def _atoms(self) -> dict[str, np.ndarray]:
        return self._gather(("x", "v", "omega", "radius", "rmass"))

    def ids(self) -> np.ndarray:
        return np.arange(self._n, dtype=_I64)

    def positions(self) -> np.ndarray:
        return self._atoms()["x"][:, :2]

    def velocities(self) -> np.ndarray:
        """Velocities at the current time (velocity Verlet holds v(t))."""
        return self._atoms()["v"][:, :2]

    def angular_velocities(self) -> np.ndarray:
        return self._atoms()["omega"][:, 2]

    def radii(self) -> np.ndarray:
        return self._atoms()["radius"]

    def masses(self) -> np.ndarray:
        return self._atoms()["rmass"]

    def net_forces(self) -> np.ndarray:
        return self._gather(("fix:EPsf",))["fix:EPsf"][:, :2]

    def synchronised_velocities(self) -> tuple[np.ndarray, np.ndarray]:
        return self.velocities(), self.angular_velocities()

    def _wall_arrays(self) -> dict[str, np.ndarray]:
        return self._gather(tuple(f"fix:EPwf{b}" for b in range(len(self.walls))))

    def contacts(self) -> ContactSnapshot:
        hit = self._cache.get("contacts")
        if hit is not None and hit[0] == self._version:
            snap: ContactSnapshot = hit[1]
            return snap
        x = self.positions()
        r = self.radii()
        p = self.s.call("pairs")
        assert p is not None
        ids, fa = p["ids"], p["f"]
        i = ids[:, 0] - 1 if ids.shape[0] else np.zeros(0, _I64)
        j = ids[:, 1] - 1 if ids.shape[0] else np.zeros(0, _I64)
        d = x[j] - x[i]
        dist = np.sqrt(np.sum(d * d, axis=1))
        touch = dist < r[i] + r[j]
        i, j, fa, d, dist = i[touch], j[touch], fa[touch], d[touch], dist[touch]
        # each pair as (lower, higher) number: the force is the one on the first disk
        flip = i > j
        i, j = np.where(flip, j, i), np.where(flip, i, j)
        fa = np.where(flip[:, None], -fa, fa)
        d = np.where(flip[:, None], -d, d)
        nrm = d / dist[:, None] if dist.size else d
        fn_vec = fa[:, 0:2]
        fs_vec = fa[:, 2:4]
        pair_force = fn_vec + fs_vec
        pair_normal = -np.sum(fn_vec * nrm, axis=1)
        tang = np.column_stack([-nrm[:, 1], nrm[:, 0]]) if dist.size else nrm
        pair_shear = np.sum(fs_vec * tang, axis=1)
        order = np.lexsort((j, i))
        wi: list[np.ndarray] = []
        wb: list[np.ndarray] = []
        wf: list[np.ndarray] = []
        wc: list[np.ndarray] = []
        wa = self._wall_arrays()
        for b in range(len(self.walls)):
            c = wa[f"fix:EPwf{b}"]
            hit_b = np.nonzero(c[:, 0] != 0.0)[0]
            wi.append(hit_b.astype(_I64))
            wb.append(np.full(hit_b.shape[0], b, _I64))
            wf.append(c[hit_b, 1:3])
            wc.append(c[hit_b, 4:6])
        qi = np.concatenate(wi) if wi else np.zeros(0, _I64)
        qb = np.concatenate(wb) if wb else np.zeros(0, _I64)
        qf = np.concatenate(wf) if wf else np.zeros((0, 2))
        qc = np.concatenate(wc) if wc else np.zeros((0, 2))
        dq = x[qi] - qc
        dn = np.sqrt(np.sum(dq * dq, axis=1))
        qn = dq / np.where(dn > 0, dn, 1.0)[:, None]
        wall_normal = np.sum(qf * qn, axis=1)
        wall_shear = qf[:, 1] * qn[:, 0] - qf[:, 0] * qn[:, 1]
        snap = ContactSnapshot(
            pair_i=i[order].astype(_I64),
            pair_j=j[order].astype(_I64),
            pair_force=np.ascontiguousarray(pair_force[order]),
            pair_normal=pair_normal[order],
            pair_shear=pair_shear[order],
            wall_i=qi,
            wall_index=qb,
            wall_force=qf,
            wall_point=qc,
            wall_normal=wall_normal,
            wall_shear=wall_shear,
        )
        self._cache["contacts"] = (self._version, snap)
        return snap

    def _wall_sums(self) -> np.ndarray:
        hit = self._cache.get("wall_sums")
        if hit is not None and hit[0] == self._version:
            out: np.ndarray = hit[1]
            return out
        w = self.s.call("wall_sums", len(self.walls))
        assert w is not None
        self._cache["wall_sums"] = (self._version, w)
        return w  # type: ignore[no-any-return]

    def wall_contact_count(self, wall: str) -> int:
        return int(self._wall_sums()[self._index[wall], 3])

    # ================================================================== control
    def advance(self, nsteps: int) -> None:
        n = int(nsteps)
        if n <= 0:
            return
        if self._broken is not None:
            return
        with interrupts_deferred():
            self._version += 1
            values = list(self._pending.items())
            self._pending = {}
            # the lists at this step are those built from its positions if LAMMPS rebuilt
            # them in it (a servo chunk's boundary); else a set-up rebuilds them
            aligned = self._step % REBUILD_EVERY == 0
            forced = n <= REBUILD_EVERY and aligned
            switch = self._forced_rebuilds(forced) if forced != self._forced else []
            self._forced = forced
            sync = None
            if self._resync or switch or not forced:
                before, after = self._quiet()
                sync = (self._kept_arrays(), switch + before, after)
            try:
                w = self.s.call("run", n, sync, values, len(self.walls))
                self._resync = False
                if w is not None:  # the wall sums after the run, reduced in the same call
                    self._cache["wall_sums"] = (self._version, w)
            except Exception as exc:  # LAMMPS stops on non-finite coordinates
                self._broken = str(exc)
                if "Non-numeric" not in str(exc) and "nan" not in str(exc).lower():
                    raise SimulationError(
                        f"LAMMPS stopped at step {self._step}: {exc}",
                        step=self._step,
                        cause="lammps",
                    ) from exc
            self._step += n
            self._time += n * self._dt

    def check_state(self) -> None:
        if self._broken is not None:
            raise SimulationError(
                f"non-finite positions or velocities at step {self._step} ({self._broken})",
                step=self._step,
                cause="NaN",
            )
        super().check_state()

    def evaluate_forces(self) -> None:
        """The forces of the current state: velocity Verlet evaluated them at the end of the
        last step (or the set-up); nothing to do."""

    def _refresh(self, lines: list[str], values: dict[str, np.ndarray] | None = None) -> None:
        self._flush()
        self._version += 1
        self.s.call("refresh", lines, values or {}, 0.5 * self._dt)

    def _wall_displacement(self, b: int) -> tuple[float, float]:
        k = float(self._step - int(self._ws0[b]))
        dt = self._dt
        return (
            float(self._wx0[b, 0] + self._wv[b, 0] * k * dt),
            float(self._wx0[b, 1] + self._wv[b, 1] * k * dt),
        )

    def set_wall_velocity(self, wall: str, velocity: tuple[float, float]) -> None:
        b = self._index[wall]
        dx, dy = self._wall_displacement(b)
        self._wx0[b] = (dx, dy)
        self._ws0[b] = self._step
        self._wv[b] = (float(velocity[0]), float(velocity[1]))
        self._pending.update(self._wall_values(b))  # sent with the next run

    def set_friction(self, mu: float | None = None, wall_mu: float | None = None) -> None:
        lines: list[str] = []
        if mu is not None and float(mu) != self._mat.mu:
            self._mat = self._mat.replace(mu=float(mu))
            lines.append(self._pair_style())
        if wall_mu is not None and np.any(self._wmu != float(wall_mu)):
            c = self.contacts()
            if c.wall_i.shape[0] and np.any(c.wall_shear != 0.0):
                raise InvalidInputError(
                    "wall_mu",
                    wall_mu,
                    "the walls' present friction while disks touch them with loaded springs "
                    "(LAMMPS re-creates a wall to change its friction, which loses them)",
                )
            self._wmu[:] = float(wall_mu)
            lines += self._unfix_after_walls()
            for b, w in enumerate(self.walls):
                lines += [f"unfix EPwf{b}", self._wall_fix(b, w, float(wall_mu))]
            lines += [
                ln for ln in self._after_walls() if not ln.startswith("variable")
            ]  # the damping's variables exist already
        if lines:
            self._refresh(lines)

    def set_radii(self, radius: np.ndarray) -> None:
        r = np.ascontiguousarray(radius, dtype=np.float64)
        if r.shape != (self._n,) or np.any(~(r > 0)):
            raise InvalidInputError("radius", r.shape, f"({self._n},) positive radii")
        self._refresh([], {"radius": r})

    # ================================================================== walls
    def wall_segment(self, wall: str) -> tuple[np.ndarray, np.ndarray]:
        b = self._index[wall]
        w = self.walls[b]
        dx, dy = self._wall_displacement(b)
        return (
            np.array([w.p0[0] + dx, w.p0[1] + dy]),
            np.array([w.p1[0] + dx, w.p1[1] + dy]),
        )

    def wall_force(self, wall: str) -> np.ndarray:
        fx, fy, _, _ = self._wall_sums()[self._index[wall]]
        return np.array([-float(fx), -float(fy)])

    def wall_moment(self, wall: str) -> float:
        """Σ (c − m) × F of the forces F = −f on the wall at the contact points c, about the
        wall's midpoint m: −Σ(c × f) + m × Σf."""
        fx, fy, cxf, _ = self._wall_sums()[self._index[wall]]
        p0, p1 = self.wall_segment(wall)
        mx, my = 0.5 * (p0 + p1)
        return float(-cxf + mx * fy - my * fx)

    def stats(self) -> dict[str, Any]:
        return {"steps": self._step, "ranks": self.s.ranks}
