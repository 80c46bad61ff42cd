"""Streamed enumeration of every path of a grid in PRF order, in numpy chunks.

Never builds a Python list of all paths: :func:`iter_path_chunks` yields
:class:`PathChunk` s of at most ``chunk_size`` consecutive paths (by 0-based PRF rank),
each holding the moves ``(R, m + n)`` uint8 and the engines ``(R, n)`` int32.  A compiled
(numba, ``cache=True``) kernel walks the combinations in lexicographic order: each row is
the previous row with only its changed tail rewritten, so the cost per path is a short
copy plus O(1) amortised work (well above 20 M paths/s for engines + moves on one core;
see :mod:`prfplan.bench.enumeration`).

The start of a chunk is found by unranking (exact big-integer arithmetic), so ``start`` /
``stop`` may be any ranks of any grid; the kernel itself only carries Up positions.

:func:`feasible_mask` checks a batch of paths against a :class:`~prfplan.grid.Lattice`
(fault nodes and blocked edges); :func:`check_enumeration_limit` guards callers that
materialise results for every path.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from math import comb

import numba
import numpy as np

from prfplan.engine.codes import MOVE_RIGHT, MOVE_UP, MOVES_DTYPE, as_moves2d
from prfplan.engine.count import check_count, check_grid, check_lattice
from prfplan.engine.rank import ups_of_rank
from prfplan.errors import InputError, LimitError, integer_at_least
from prfplan.grid.lattice import Lattice
from prfplan.jit import kernel_for

ENGINE_DTYPE = np.int32
"""dtype of engine arrays (values ``1 .. m + 1``)."""

DEFAULT_CHUNK_SIZE = 1 << 16
"""Paths per chunk: a few MB per chunk, large enough to amortise per-chunk overhead."""

DEFAULT_MAX_PATHS = 10_000_000
"""Default limit on the number of paths a caller may materialise (``max_paths=``)."""


@dataclass(frozen=True, eq=False)
class MoveChunk:
    """What every chunk of consecutive paths has: ``R`` rows of ``moves`` (uint8) to node
    ``(m, n)``, row ``r`` of 0-based rank ``first_rank + r`` (the paper's index is rank + 1).
    :class:`PathChunk` (Up/Right) and the multinomial chunk extend it."""

    m: int
    n: int
    first_rank: int
    moves: np.ndarray

    def __len__(self) -> int:
        return int(self.moves.shape[0])

    @property
    def stop_rank(self) -> int:
        """Rank one past the last row."""
        return self.first_rank + len(self)

    @property
    def ranks(self) -> np.ndarray:
        """0-based ranks ``(R,)`` int64 (raises :class:`LimitError` past int64)."""
        if self.stop_rank > np.iinfo(np.int64).max:
            raise LimitError(f"ranks: expected ranks below 2**63 for an int64 array, found up "
                             f"to {self.stop_rank}; use first_rank + row (Python ints)")
        return np.arange(self.first_rank, self.stop_rank, dtype=np.int64)


@dataclass(frozen=True, eq=False)
class PathChunk(MoveChunk):
    """``R`` consecutive paths of the ``m`` x ``n`` grid in PRF order.

    ``moves`` is ``(R, m + n)`` uint8 (0 = Up, 1 = Right); ``engines`` is ``(R, n)`` int32
    (``[i_n ... i_1]`` per row).
    """

    engines: np.ndarray

    @property
    def up_positions(self) -> np.ndarray:
        """0-based positions ``(R, n)`` int32 of the Up moves (cumulative engine - 1)."""
        return np.cumsum(self.engines, axis=1, dtype=np.int32) - 1


# ---------------------------------------------------------------------- kernels
@numba.njit(cache=True, nogil=True, boundscheck=False)
def _fill_chunk(ups, moves, engines, count):  # noqa: C901 - one hot loop (split: 6x slower)  # pragma: no cover
    """Write ``count`` paths starting at Up positions ``ups``; advance ``ups`` past them.

    ``ups`` (n,) int64 is updated in place to the successor of the last row written
    (left unchanged when the last row is the last path).  Returns True if a successor exists.
    """
    n = ups.shape[0]
    length = moves.shape[1]
    if count == 0:
        return True
    # row 0 from scratch
    row = moves[0]
    for p in range(length):
        row[p] = 1
    prev = -1
    for k in range(n):
        row[ups[k]] = 0
        engines[0, k] = ups[k] - prev
        prev = ups[k]
    top = length - n  # ups[k] may be at most top + k
    for r in range(1, count + 1):
        # successor of the current state: rightmost Up that can move right
        k = n - 1
        while k >= 0 and ups[k] == top + k:
            k -= 1
        if k < 0:
            return False
        if r == count:
            old_k = ups[k]
            ups[k] = old_k + 1
            for j in range(k + 1, n):
                ups[j] = ups[j - 1] + 1
            return True
        src = moves[r - 1]
        row = moves[r]
        for p in range(length):
            row[p] = src[p]
        esrc = engines[r - 1]
        erow = engines[r]
        for j in range(n):
            erow[j] = esrc[j]
        old_k = ups[k]
        old_last = ups[n - 1]
        ups[k] = old_k + 1
        for j in range(k + 1, n):
            ups[j] = ups[j - 1] + 1
        hi = old_last if old_last > ups[n - 1] else ups[n - 1]
        for p in range(old_k, hi + 1):
            row[p] = 1
        for j in range(k, n):
            row[ups[j]] = 0
        erow[k] += 1
        for j in range(k + 1, n):
            erow[j] = 1
    return True


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _feasible_kernel(moves, bad, stride, start_bad, out):  # pragma: no cover - compiled
    """``out[r]`` = path ``r`` never meets ``bad[2 * node + move]`` (node = y*stride + x)."""
    rows, length = moves.shape
    for r in range(rows):
        ok = not start_bad
        node = 0
        if ok:
            for t in range(length):
                mv = moves[r, t]
                if bad[2 * node + mv]:
                    ok = False
                    break
                node += 1 if mv == 1 else stride
        out[r] = ok


# ---------------------------------------------------------------------- streaming
def _check_chunk_size(chunk_size: object) -> int:
    return integer_at_least(chunk_size, "chunk_size", 1)


def _check_range(start, stop, total: int, m: int, n: int) -> tuple[int, int]:
    start = check_count(start, "start")
    stop = total if stop is None else check_count(stop, "stop")
    if start > total:
        raise InputError(f"start: expected a rank in [0, {total}] for the {m}x{n} grid, "
                         f"found {start}")
    if not start <= stop <= total:
        raise InputError(f"stop: expected a rank in [start={start}, {total}] for the {m}x{n} "
                         f"grid, found {stop}")
    return start, stop


def iter_path_chunks(m, n, chunk_size=DEFAULT_CHUNK_SIZE, start=0, stop=None
                     ) -> Iterator[PathChunk]:
    """Yield the paths of ranks ``start <= rank < stop`` of the ``m`` x ``n`` grid in PRF order.

    Each :class:`PathChunk` has at most ``chunk_size`` rows; every chunk owns fresh arrays
    (safe to keep).  ``stop`` defaults to ``C(m+n, n)``.  No limit is applied here (memory
    stays bounded by one chunk); see :func:`check_enumeration_limit`.
    """
    m, n = check_grid(m, n)
    chunk_size = _check_chunk_size(chunk_size)
    total = comb(m + n, n)
    start, stop = _check_range(start, stop, total, m, n)
    return _iter_chunks(m, n, chunk_size, start, stop)


def _iter_chunks(m: int, n: int, chunk_size: int, start: int, stop: int) -> Iterator[PathChunk]:
    if start >= stop:
        return
    length = m + n
    ups = np.asarray(ups_of_rank(start, m, n), dtype=np.int64)
    rank = start
    while rank < stop:
        count = min(chunk_size, stop - rank)
        moves = np.empty((count, length), dtype=MOVES_DTYPE)
        engines = np.empty((count, n), dtype=ENGINE_DTYPE)
        if n == 0:
            moves.fill(MOVE_RIGHT)
        else:
            kernel_for(_fill_chunk, count * moves.shape[1])(ups, moves, engines, count)
        yield PathChunk(m, n, rank, moves, engines)
        rank += count


def check_enumeration_limit(m, n, limit=DEFAULT_MAX_PATHS) -> int:
    """Return ``C(m+n, n)``; raise :class:`LimitError` if it exceeds ``limit`` (None: no limit)."""
    m, n = check_grid(m, n)
    total = comb(m + n, n)
    if limit is None:
        return total
    limit = check_count(limit, "limit")
    if total > limit:
        raise LimitError(
            f"the {m}x{n} grid has C({m + n}, {n}) = {total} paths, more than the enumeration "
            f"limit of {limit}; pass max_paths= (Python) or --limit (CLI) to raise the limit, "
            f"or use the dynamic-programming planner, which never enumerates"
        )
    return total


# ---------------------------------------------------------------------- feasibility
def _bad_table(lattice: Lattice) -> np.ndarray:
    """``bad[2 * (b * (m+1) + a) + move]``: the move from local node (a, b) is forbidden.

    Forbidden = blocked edge, a fault at the node it reaches, or leaving the box.
    """
    m, n = lattice.m, lattice.n
    bad = np.ones((n + 1, m + 1, 2), dtype=np.bool_)
    # Up from (a, b) -> (a, b + 1): rows b < n
    bad[:n, :, MOVE_UP] = lattice.blocked_up | lattice.fault[1:, :]
    # Right from (a, b) -> (a + 1, b): cols a < m
    bad[:, :m, MOVE_RIGHT] = lattice.blocked_right | lattice.fault[:, 1:]
    return bad.reshape(-1)


def feasible_mask(lattice: Lattice, moves2d) -> np.ndarray:
    """``(R,)`` bool: which paths of ``moves2d`` ``(R, m + n)`` are feasible in ``lattice``.

    A path is infeasible if it visits a fault node (start and goal included) or traverses
    a blocked edge (``blocked_right[j, i]``: (i, j)->(i+1, j); ``blocked_up[j, i]``:
    (i, j)->(i, j+1)).  Rows are validated (width ``m + n``, ``m`` Rights each).
    """
    lattice = check_lattice(lattice)
    moves = as_moves2d(moves2d, lattice.m, lattice.n)
    return _feasible_unchecked(lattice, moves)


class FeasibilityChecker:
    """Reusable, precomputed feasibility test for one lattice (no validation per call)."""

    def __init__(self, lattice: Lattice):
        self.lattice = check_lattice(lattice)
        self.free = lattice.is_free
        self.start_bad = bool(lattice.fault[0, 0])
        self.bad = _bad_table(lattice)
        self.stride = lattice.m + 1

    def __call__(self, moves: np.ndarray) -> np.ndarray:
        rows = moves.shape[0]
        if self.free:
            return np.ones(rows, dtype=np.bool_)
        out = np.empty(rows, dtype=np.bool_)
        if rows:
            kernel_for(_feasible_kernel, moves.size)(
                np.ascontiguousarray(moves, dtype=MOVES_DTYPE), self.bad,
                             self.stride, self.start_bad, out)
        return out


def _feasible_unchecked(lattice: Lattice, moves: np.ndarray) -> np.ndarray:
    return FeasibilityChecker(lattice)(moves)


__all__ = [
    "ENGINE_DTYPE",
    "DEFAULT_CHUNK_SIZE",
    "DEFAULT_MAX_PATHS",
    "MoveChunk",
    "PathChunk",
    "iter_path_chunks",
    "check_enumeration_limit",
    "check_lattice",
    "feasible_mask",
    "FeasibilityChecker",
]
