"""Compile (or load from numba's cache) the engine's kernels before anything is timed.

The kernels are ``@njit(cache=True)``: the first run on a machine compiles them (several
seconds) and writes numba's cache files (``__pycache__/*.nbi`` / ``*.nbc`` beside the
sources, or under ``$NUMBA_CACHE_DIR``); later runs load them in milliseconds.
:func:`kernel_cache_is_cold` tells the two apart without compiling anything, and
:func:`warm_up` compiles or loads every engine kernel on tiny inputs and returns the
seconds it took, so that callers (the CLI) can report planning time without the one-off
compile time and can say beforehand that compiling is about to happen.
"""

from __future__ import annotations

import os
import time

import numpy as np

from prfplan.engine import _dp_kernels, _rank_kernel, codes, dp
from prfplan.engine import enumerate as enumeration
from prfplan.engine.multinomial import best as multinomial_best
from prfplan.engine.multinomial import (
    best_multinomial_path,
    feasible_multinomial_count,
    iter_multinomial_chunks,
    multinomial_feasible_mask,
)
from prfplan.engine.multinomial import count as multinomial_count
from prfplan.engine.multinomial import enumerate as multinomial_enumeration
from prfplan.engine.multinomial import feasible as multinomial_feasible
from prfplan.grid.lattice import Lattice
from prfplan.jit import use_compiled

__all__ = [
    "COLD_COMPILE_SECONDS",
    "KERNELS",
    "kernel_cache_is_cold",
    "warm_up",
]

#: rough compile time (s) of the engine kernels on a cold cache (2-core laptop class machine)
COLD_COMPILE_SECONDS = 10.0

#: the entry kernels whose cache files decide "cold" (one per module is enough)
KERNELS = (
    _dp_kernels.expand,
    _dp_kernels.count_limbs,
    _rank_kernel.rank_limbs,
    enumeration._fill_chunk,
    multinomial_best._dp_table,
    multinomial_count._count_limbs,
    multinomial_enumeration._fill_chunk,
    multinomial_feasible._feasible_kernel,
)


def _index_path(kernel: object) -> str | None:
    """The numba cache index file of ``kernel`` (``None`` if numba does not say)."""
    try:
        return str(kernel._cache._cache_file._index_path)  # type: ignore[attr-defined]
    except AttributeError:  # not a cached dispatcher (or another numba version)
        return None


def kernel_cache_is_cold() -> bool:
    """True when some engine kernel has no numba cache index file yet, so its first call
    will compile it (on a fresh install or cache directory every kernel of the package is
    cold together).  Nothing is compiled; an unknown cache layout counts as warm."""
    paths = [_index_path(k) for k in KERNELS]
    return any(p is not None and not os.path.exists(p) for p in paths)


def warm_up() -> float:
    """Compile or load every engine kernel by running it on a tiny 2 x 2 lattice; return the
    wall time (s).  Cheap (milliseconds) once numba's cache is warm."""
    t0 = time.perf_counter()
    use_compiled()  # tiny inputs would otherwise run the kernels' Python bodies
    fault = np.zeros((3, 3), bool)
    fault[1, 1] = True
    lattice = Lattice(2, 2, fault, np.zeros((3, 2), bool), np.zeros((2, 3), bool))
    dp.best_path(lattice, with_rank=True)
    _rank_kernel.rank_limbs(np.array([0, 1, 1, 0], np.uint8))  # long paths' rank
    codes._engine_kernel(np.array([0, 1, 1, 0], np.uint8))  # long paths' engine
    dp.min_vertices_path(lattice)
    dp.feasible_path_count(lattice)
    dp.log10_feasible_path_count(lattice)
    for _ in zip(range(3), dp.iter_sorted_paths(lattice), strict=False):
        pass
    chunk = next(enumeration.iter_path_chunks(2, 2))
    enumeration.feasible_mask(lattice, chunk.moves)
    best_multinomial_path(lattice)
    feasible_multinomial_count(lattice)
    mchunk = next(iter_multinomial_chunks(2, 2))
    multinomial_feasible_mask(lattice, None, mchunk.moves)
    return time.perf_counter() - t0
