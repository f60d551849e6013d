"""LAMMPS instances on one or several MPI ranks, driven from rank 0.

Only rank 0 runs Python protocol code (the experiment, the servo, files, progress). Each
engine owns a :class:`Session`: a :class:`Node` (one LAMMPS instance) on every rank of a
communicator. An operation of the engine is a method of :class:`Node` called with the same
arguments on every rank (:meth:`Session.call` broadcasts the call, then makes it on rank
0); the operations that read atoms gather them on rank 0, ordered by atom ID.

The worker ranks come from a :class:`Pool`:

* ``--ranks N`` in an ordinary process: rank 0 is this process, the N − 1 workers are
  spawned (``MPI_Comm_spawn`` of ``python -m earthpressure.plugins.dem_lammps.worker``
  through MPICH's ``mpiexec``), once per process and rank count;
* under ``mpirun -np N python -m earthpressure.plugins.dem_lammps.launch ...`` (a
  cluster): rank 0 of ``MPI_COMM_WORLD`` runs the command line, the others serve.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import pickle
import time
from typing import Any

import numpy as np

from ._lib import load_lammps

__all__ = ["LAUNCH_ENV", "Node", "Pool", "Session", "pool_for", "serve"]

#: set by the launcher on every rank of an ``mpirun``-started run
LAUNCH_ENV = "EARTHPRESSURE_LAMMPS_LAUNCHED"
#: LAMMPS's Python constants (lammps.constants), repeated to keep imports lazy
_STYLE_ATOM, _STYLE_LOCAL, _TYPE_ARRAY, _SIZE_ROWS = 1, 2, 2, 4

_CMDARGS = ["-log", "none", "-screen", "none", "-nocite"]
#: the history fix of pair_style gran/hooke/history, without its instance number
_HISTORY = "NEIGH_HISTORY_HH"
#: a box in which throw-away pair styles can be created
_SCRATCH = [
    "units si",
    "dimension 2",
    "atom_style sphere",
    "boundary f f p",
    "region b block 0 1 0 1 -0.5 0.5",
    "create_box 1 b",
]


def _rename(blob: bytes, old: str, new: str) -> bytes:
    """A restart file with every length-prefixed string ``old`` renamed to ``new``."""
    enc = np.dtype("<i4")
    a = np.array([len(old) + 1], dtype=enc).tobytes() + old.encode() + b"\0"
    b = np.array([len(new) + 1], dtype=enc).tobytes() + new.encode() + b"\0"
    if a not in blob:
        raise RuntimeError(f"{old} is not in the restart file")
    return blob.replace(a, b)


def _mpi() -> Any:
    load_lammps()  # MPICH first, then mpi4py binds to the same library
    from mpi4py import MPI

    return MPI


#: the largest instance number k of the pair style's history fix (NEIGH_HISTORY_HH<k>)
#: created in this process so far (LAMMPS counts pair styles per process, not per instance)
_last_pair = -1


def _history_index(lmp: Any) -> int | None:
    """k of the history fix (or its placeholder) of ``lmp``'s pair style, if any."""
    best = None
    for f in lmp.available_ids("fix"):
        if f.startswith(_HISTORY):
            tail = f[len(_HISTORY) :].removeprefix("_DUMMY")
            if tail.isdigit():
                best = max(int(tail), best if best is not None else -1)
    return best


class Node:
    """One LAMMPS instance on one rank, with the collective operations of the engine.

    Every method is called on every rank of ``comm`` with the same arguments; return
    values are meaningful on rank 0.
    """

    def __init__(self, comm: Any | None):
        lammps = load_lammps()
        self.comm = comm
        self.root = comm is None or comm.Get_rank() == 0
        if comm is None:
            self.lmp = lammps.lammps(cmdargs=_CMDARGS)
        else:
            self.lmp = lammps.lammps(cmdargs=_CMDARGS, comm=comm)
        #: names, IDs and rows of the owned atoms' arrays that a set-up must not change
        self._kept: tuple[list[str], np.ndarray | None, list[np.ndarray]] | None = None

    # ------------------------------------------------------------------ basics
    def commands(self, lines: list[str]) -> None:
        self.lmp.commands_list(lines)

    def note_pair(self) -> None:
        """Record the instance number of the pair style just created (see _last_pair)."""
        global _last_pair
        k = _history_index(self.lmp)
        if k is not None:
            _last_pair = max(_last_pair, k)

    def align_pairs(self) -> None:
        """Make the next pair style get the same instance number on every rank.

        A restart file gives the tangential springs back to the history fix of the same
        name, which holds the number of pair styles its process created before. Rank 0
        also creates the pair styles of its one-rank engines, the workers do not: the
        ranks behind create throw-away pair styles until they all count the same.
        """
        global _last_pair
        if self.comm is None:
            return
        mpi = _mpi()
        target = int(self.comm.allreduce(_last_pair, op=mpi.MAX))
        if _last_pair >= target:
            return
        scratch = load_lammps().lammps(cmdargs=_CMDARGS, comm=mpi.COMM_SELF)
        scratch.commands_list(_SCRATCH)
        while _last_pair < target:
            scratch.commands_list(["pair_style gran/hooke/history 1.0 0.0 0.0 0.0 0.0 0",
                                   "pair_style none"])  # fmt: skip
            _last_pair += 1
        scratch.close()

    def set_internal(self, values: list[tuple[str, float]]) -> None:
        for name, v in values:
            self.lmp.set_internal_variable(name, float(v))

    def close(self) -> None:
        self.lmp.close()

    def nlocal(self) -> int:
        return int(self.lmp.extract_setting("nlocal"))

    def _atom(self, name: str) -> np.ndarray:
        a: np.ndarray = self.lmp.numpy.extract_atom(name)
        return a

    def _local(self, name: str) -> np.ndarray:
        """A per-atom array of the owned atoms; ``fix:ID`` names a fix's per-atom array."""
        nl = self.nlocal()
        if name.startswith("fix:"):
            if nl == 0:
                return np.zeros((0, 1))
            a = self.lmp.numpy.extract_fix(name[4:], _STYLE_ATOM, _TYPE_ARRAY)
            return np.asarray(a)[:nl]
        if nl == 0:
            return np.zeros((0,))
        return np.asarray(self._atom(name))[:nl]

    # ------------------------------------------------------------------ atoms
    def create_atoms(self, ids: np.ndarray, x: np.ndarray) -> None:
        n = int(ids.shape[0])
        x3 = np.zeros((n, 3))
        x3[:, :2] = x
        self.lmp.create_atoms(n, [int(i) for i in ids], [1] * n, x3.ravel().tolist())

    def gather(self, names: list[str]) -> dict[str, np.ndarray] | None:
        """Per-atom arrays of every rank, on rank 0, ordered by atom ID (IDs 1 … N)."""
        ids = self._local("id").astype(np.int64)
        vals = [np.array(self._local(k)) for k in names]
        if self.comm is not None:
            parts = self.comm.gather((ids, vals), root=0)
            if not self.root:
                return None
            ids = np.concatenate([p[0] for p in parts])
            vals = [np.concatenate([p[1][k] for p in parts]) for k in range(len(names))]
        out: dict[str, np.ndarray] = {}
        order = np.argsort(ids, kind="stable")
        for k, v in zip(names, vals, strict=True):
            out[k] = v[order]
        out["id"] = ids[order]
        return out

    def scatter(self, values: dict[str, np.ndarray]) -> None:
        """Write per-atom values given for every atom by ID (row k: ID k + 1)."""
        ids = self._local("id").astype(np.int64) - 1
        if ids.size == 0:
            return
        for name, full in values.items():
            if name.startswith("fix:"):
                a = np.asarray(self.lmp.numpy.extract_fix(name[4:], _STYLE_ATOM, _TYPE_ARRAY))
            else:
                a = self._atom(name)
            if a.ndim == 2 and full.ndim == 2:
                a[: ids.shape[0], : full.shape[1]] = full[ids]
            elif a.ndim == 2:
                a[: ids.shape[0], 2] = full[ids]  # omega, torque: the z component
            else:
                a[: ids.shape[0]] = full[ids]

    # ------------------------------------------------------------------ running
    def run(
        self,
        nsteps: int,
        sync: tuple[list[str], list[str], list[str]] | None = None,
        values: list[tuple[str, float]] | None = None,
        nwalls: int = 0,
    ) -> np.ndarray | None:
        """``nsteps`` steps continuing the previous run exactly (``pre no``): first the
        internal variables ``values`` (the walls' motion), then, if ``sync`` is given, a
        neighbour-list rebuild that changes nothing else (:meth:`resync` with its three
        arguments); after it, the sums of the first ``nwalls`` walls (:meth:`wall_sums`):
        one call (one message to the workers) per chunk of steps."""
        if values:
            self.set_internal(values)
        if sync is not None:
            self.resync(*sync)
        self.lmp.command(f"run {int(nsteps)} pre no post no")
        return self.wall_sums(nwalls) if nwalls else None

    def setup(self) -> None:
        """LAMMPS's setup: re-initialise, rebuild the lists, evaluate the forces."""
        self.lmp.command("run 0 pre yes post no")

    def keep(self, names: list[str]) -> None:
        """Remember the per-atom arrays ``names`` (``f``, ``torque``, ``fix:ID``) of the
        owned atoms, with their IDs (a set-up may move atoms to another rank:
        :meth:`put_back` finds them by ID)."""
        nl = self.nlocal()
        ids = np.asarray(self._atom("id")[:nl], dtype=np.int64).copy() if nl else None
        rows = [np.array(self._local(k)).reshape(nl, -1) for k in names] if nl else []
        self._kept = (names, ids, rows)

    def put_back(self) -> None:
        """Write back what :meth:`keep` kept (on several ranks: every rank's kept rows,
        by atom ID, onto the atoms it owns now)."""
        assert self._kept is not None
        names, ids, rows = self._kept
        self._kept = None
        nl = self.nlocal()
        if self.comm is not None:
            parts = [p for p in self.comm.allgather((ids, rows)) if p[0] is not None]
            if not nl or not parts:
                return
            ids = np.concatenate([p[0] for p in parts])
            rows = [np.concatenate([p[1][k] for p in parts]) for k in range(len(names))]
            slot = np.empty(int(ids.max()) + 1, dtype=np.int64)
            slot[ids] = np.arange(ids.shape[0])
            at = slot[np.asarray(self._atom("id")[:nl], dtype=np.int64)]
            rows = [r[at] for r in rows]
        if not nl:
            return
        for name, r in zip(names, rows, strict=True):
            if name.startswith("fix:"):
                a = np.asarray(self.lmp.numpy.extract_fix(name[4:], _STYLE_ATOM, _TYPE_ARRAY))
            else:
                a = self._atom(name)
            a[:nl] = r.reshape(a[:nl].shape)

    def quiet_setup(self, before: list[str], after: list[str]) -> None:
        """LAMMPS's set-up (lists rebuilt from the present positions) that leaves the
        springs as they are: a set-up evaluates the contacts without updating their
        springs but re-caps a sliding one (F_s rescaled to μF_n where the last step's cap
        is exceeded by round-off). ``before``: the pair style with a friction no spring
        reaches and the walls' group emptied (their fixes skip the atoms, keeping their
        springs); ``after``: the pair style and the group back."""
        self.lmp.commands_list(before)
        self.setup()
        self.lmp.commands_list(after)

    def resync(self, keep: list[str], before: list[str], after: list[str]) -> None:
        """Rebuild the neighbour lists from the present positions, changing nothing else:
        a :meth:`quiet_setup` with the per-atom arrays ``keep`` (the last step's forces and
        torques, the fixes' last values) put back after it, so that the trajectory
        continues exactly as without it.

        Done at the start of a chunk whose lists were not built from its first step's
        positions (see the engine's ``REBUILD_EVERY``): at every chunk boundary, a
        possible checkpoint, the state is then the one a restore of it gives (whose lists
        are built by its set-up): bit-identical resume.
        """
        self.keep(keep)
        self.quiet_setup(before, after)
        self.put_back()

    def half_step_back(self, dtf: float) -> None:
        """v ← v − (Δt/2)·F/m, ω ← ω − (Δt/2)·T/I: the velocities of the last half step
        (leapfrog's v(t − Δt/2)), with the forces the last step used."""
        nl = self.nlocal()
        if not nl:
            return
        self._kick(-dtf, nl)

    def half_step_forward(self, dtf: float) -> None:
        """Inverse of :meth:`half_step_back` with the forces now in place."""
        nl = self.nlocal()
        if not nl:
            return
        self._kick(dtf, nl)

    def _kick(self, dtf: float, nl: int) -> None:
        m = self._atom("rmass")[:nl]
        r = self._atom("radius")[:nl]
        v = self._atom("v")
        w = self._atom("omega")
        f = self._atom("f")
        t = self._atom("torque")
        v[:nl, 0] += dtf * f[:nl, 0] / m
        v[:nl, 1] += dtf * f[:nl, 1] / m
        w[:nl, 2] += dtf * t[:nl, 2] / (0.5 * m * r * r)

    def refresh(self, lines: list[str], values: dict[str, np.ndarray], dtf: float) -> None:
        """Apply ``lines`` and per-atom ``values`` and re-evaluate the forces at the
        current state as a leapfrog step would: with the velocities of the last half step
        (the forces' velocity-dependent parts, here Cundall's damping, see those), the
        next half kick from them with the new forces."""
        self.half_step_back(dtf)
        if values:
            self.scatter(values)
        if lines:
            self.lmp.commands_list(lines)
        self.setup()
        self.half_step_forward(dtf)

    # ------------------------------------------------------------------ contacts
    def wall_sums(self, nwalls: int) -> np.ndarray | None:
        """Per wall (rows): Σf_x, Σf_y, Σ(c_x f_y − c_y f_x) of the forces f on the disks
        at their contact points c, and the number of contacts; summed over the ranks."""
        out = np.zeros((nwalls, 4))
        if self.nlocal():
            for b in range(nwalls):
                c = self._local(f"fix:EPwf{b}")
                fx, fy, cx, cy = c[:, 1], c[:, 2], c[:, 4], c[:, 5]
                out[b] = (fx.sum(), fy.sum(), (cx * fy - cy * fx).sum(),
                          np.count_nonzero(c[:, 0] != 0.0))  # fmt: skip
        if self.comm is not None:
            total = np.zeros_like(out)
            self.comm.Reduce(out, total, op=_mpi().SUM, root=0)
            return total if self.root else None
        return out

    def pairs(self) -> dict[str, np.ndarray] | None:
        """The pairs of the pair/local and property/local computes, on rank 0: atom IDs,
        normal force on the first atom (fx, fy) and tangential force on it (p1, p2)."""
        lmp = self.lmp
        rows = int(lmp.extract_compute("EPpl", _STYLE_LOCAL, _SIZE_ROWS) or 0)
        a = np.zeros((0, 4))
        b = np.zeros((0, 2))
        if rows:
            pa = lmp.numpy.extract_compute("EPpl", _STYLE_LOCAL, _TYPE_ARRAY)
            pb = lmp.numpy.extract_compute("EPpp", _STYLE_LOCAL, _TYPE_ARRAY)
            if pa is not None and pb is not None:
                a = np.array(pa).reshape(rows, 4)
                b = np.array(pb).reshape(rows, 2)
        if self.comm is not None:
            parts = self.comm.gather((a, b), root=0)
            if not self.root:
                return None
            a = np.concatenate([p[0] for p in parts]) if parts else a
            b = np.concatenate([p[1] for p in parts]) if parts else b
        return {"ids": b.astype(np.int64), "f": a}

    # ------------------------------------------------------------------ restart
    def write_restart(self, path: str) -> None:
        self.lmp.command(f"write_restart {path}")

    def history_fix(self) -> str:
        """The ID of the pair style's history fix (``NEIGH_HISTORY_HH<k>``)."""
        ids = [f for f in self.lmp.available_ids("fix") if f.startswith(_HISTORY)]
        ids = [f for f in ids if not f.startswith(_HISTORY + "_DUMMY")]
        return ids[0] if ids else ""

    def read_restart(self, blob: bytes | None, old_id: str, path: str) -> None:
        """``read_restart`` of the file ``blob`` (rank 0 writes it to ``path``).

        ``pair_style gran/hooke/history`` names its history fix after a count of the pair
        styles created in the process (``NEIGH_HISTORY_HH<k>``), and a restart file gives
        the springs back only to a fix of the same ID: the file is read once to learn the
        count the new pair style got, then, if it differs, read again (after ``clear``)
        with the ID in the file renamed to the one the next pair style will get.
        """
        self.align_pairs()
        self._write(blob, path)
        self.lmp.command(f"read_restart {path}")
        self.note_pair()
        k = self._dummy_index()
        if not old_id or k is None or old_id == f"{_HISTORY}{k}":
            return
        new_id = f"{_HISTORY}{k + 1}"
        if blob is not None:
            blob = _rename(blob, old_id, new_id)
        self._write(blob, path)
        self.lmp.command("clear")
        self.lmp.command(f"read_restart {path}")
        self.note_pair()
        if self._dummy_index() != k + 1:  # pragma: no cover - LAMMPS changed its naming
            raise RuntimeError("cannot give the tangential springs back to LAMMPS")

    def _write(self, blob: bytes | None, path: str) -> None:
        if self.root and blob is not None:
            with open(path, "wb") as fh:
                fh.write(blob)
        if self.comm is not None:
            self.comm.Barrier()

    def _dummy_index(self) -> int | None:
        for f in self.lmp.available_ids("fix"):
            if f.startswith(_HISTORY + "_DUMMY"):
                return int(f[len(_HISTORY + "_DUMMY") :])
        return None


class Pool:
    """Worker ranks serving the Nodes of this process's engines (see the module doc)."""

    def __init__(self, comm: Any, inter: Any | None):
        self.comm = comm
        self.inter = inter
        self.size = int(comm.Get_size())
        self._next = 0
        self.closed = False

    def send(self, msg: tuple[Any, ...]) -> None:
        """Broadcast ``msg`` to the workers: its length, then its pickle (see _receive)."""
        data = pickle.dumps(msg, protocol=pickle.HIGHEST_PROTOCOL)
        self.comm.Ibcast(np.array([len(data)], dtype=np.int64), root=0).Wait()
        self.comm.Bcast(bytearray(data), root=0)

    def new(self) -> int:
        self._next += 1
        self.send(("new", self._next))
        return self._next

    def call(self, handle: int, op: str, args: tuple[Any, ...]) -> None:
        self.send(("call", handle, op, args))

    def close_node(self, handle: int) -> None:
        if not self.closed:
            self.send(("close", handle))

    def shutdown(self) -> None:
        if self.closed:
            return
        self.closed = True
        self.send(("exit",))
        if self.inter is not None:
            self.comm.Free()
            self.inter.Disconnect()


_pools: dict[int, Pool] = {}


def launched() -> bool:
    """Whether this process is rank 0 of an ``mpirun``-started launcher run."""
    return os.environ.get(LAUNCH_ENV) == "1"


def world_pool() -> Pool:
    """The pool of an ``mpirun``-started run: every rank of MPI_COMM_WORLD."""
    if -1 not in _pools:
        mpi = _mpi()
        _pools[-1] = Pool(mpi.COMM_WORLD, None)
    return _pools[-1]


def pool_for(ranks: int) -> Pool | None:
    """The pool of ``ranks`` ranks (None for one rank in an ordinary process)."""
    if launched():
        return world_pool()
    if ranks <= 1:
        return None
    if ranks not in _pools:
        import sys

        mpi = _mpi()
        inter = mpi.COMM_SELF.Spawn(
            sys.executable,
            args=["-m", "earthpressure.plugins.dem_lammps.worker"],
            maxprocs=ranks - 1,
        )
        comm = inter.Merge(high=False)
        _pools[ranks] = Pool(comm, inter)
        if len(_pools) == 1:
            atexit.register(shutdown_pools)
    return _pools[ranks]


def shutdown_pools() -> None:
    """Stop every spawned worker (at exit)."""
    for key in list(_pools):
        if key != -1:
            _pools.pop(key).shutdown()


class Session:
    """The LAMMPS instance(s) of one engine (see the module docstring)."""

    def __init__(self, ranks: int):
        self.pool = pool_for(ranks)
        if self.pool is None:
            self.handle = 0
            comm = None
            if launched():  # pragma: no cover - world pool always exists then
                comm = _mpi().COMM_SELF
            self.node = Node(comm)
            self.ranks = 1
        else:
            self.handle = self.pool.new()
            self.node = Node(self.pool.comm)
            self.ranks = self.pool.size
        self.closed = False

    def call(self, op: str, *args: Any) -> Any:
        """Make ``Node.op(*args)`` on every rank; rank 0's result."""
        if self.pool is not None:
            self.pool.call(self.handle, op, args)
        return getattr(self.node, op)(*args)

    def call_root_data(self, op: str, data: Any, *args: Any) -> Any:
        """As :meth:`call`, with a first argument that only rank 0 needs (not broadcast)."""
        if self.pool is not None:
            self.pool.call(self.handle, op, (None, *args))
        return getattr(self.node, op)(data, *args)

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        if self.pool is not None:
            if self.pool.closed:
                return
            self.pool.close_node(self.handle)
        self.node.close()


def _receive(comm: Any) -> Any:
    """The next message of rank 0 (see :meth:`Pool.send`), its length waited for without
    spinning: a worker that polls at full speed takes a core from rank 0's Python."""
    n = np.zeros(1, dtype=np.int64)
    req = comm.Ibcast(n, root=0)
    pause = 1e-6
    t0 = time.monotonic()
    while not req.Test():
        time.sleep(pause)
        # rank 0 calls again within microseconds during a run; an idle pool waits longer
        cap = 2e-4 if time.monotonic() - t0 < 0.1 else 5e-3
        pause = min(2.0 * pause, cap)
    buf = bytearray(int(n[0]))
    comm.Bcast(buf, root=0)
    return pickle.loads(buf)


def serve(comm: Any) -> None:
    """The loop of a worker rank: make the calls rank 0 broadcasts, until "exit"."""
    nodes: dict[int, Node] = {}
    while True:
        msg = _receive(comm)
        kind = msg[0]
        if kind == "exit":
            break
        if kind == "new":
            nodes[msg[1]] = Node(comm)
        elif kind == "close":
            node = nodes.pop(msg[1], None)
            if node is not None:
                node.close()
        elif kind == "call":
            _, handle, op, args = msg
            # an error here is LAMMPS's collective one: rank 0 raises it
            with contextlib.suppress(Exception):
                getattr(nodes[handle], op)(*args)
    for node in nodes.values():
        node.close()
