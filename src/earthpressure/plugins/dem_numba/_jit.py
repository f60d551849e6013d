"""The one place where the numba compilation flags of the DEM kernels are set.

``fastmath`` stays off: the kernels must give the same bits for the same inputs (no
re-association of sums), and IEEE semantics make NaN detection reliable.
"""

from __future__ import annotations

import numba

#: Flags of every serial kernel.
JIT_FLAGS: dict[str, object] = {
    "cache": True,
    "fastmath": False,
    "error_model": "numpy",
    "boundscheck": False,
}

#: Flags of the kernels with ``prange`` loops (same as JIT_FLAGS plus ``parallel``).
PAR_FLAGS: dict[str, object] = {**JIT_FLAGS, "parallel": True}

njit = numba.njit(**JIT_FLAGS)
pnjit = numba.njit(**PAR_FLAGS)
prange = numba.prange

#: Unsigned index type of the hot loops. numba wraps negative *signed* indices (a[-1]) at
#: run time, a sign test and a select per access; unsigned indices skip that, and with
#: the flat (1D) arrays of the pair and gather kernels an element address is one shift
#: and add instead of a multiply by a runtime row stride: a step is 29 % faster
#: (measured, same bits).
u64 = numba.uint64
