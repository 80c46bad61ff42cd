"""Streaming enumeration of all Up/Right/Diagonal paths in multinomial PRF order."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numba
import numpy as np

from prfplan.engine.count import check_count, check_grid
from prfplan.engine.enumerate import MoveChunk, _check_chunk_size, _check_range
from prfplan.engine.multinomial.codes import (
    DEFAULT_CHUNK_SIZE,
    DEFAULT_MAX_PATHS,
    MOVES_DTYPE,
    _delannoy,
    multinomial_moves_to_nodes,
)
from prfplan.engine.multinomial.rank import multinomial_unrank
from prfplan.errors import LimitError


# ============================================================================ enumeration
@numba.njit(cache=True, nogil=True, boundscheck=False)
def _successor(cur, ax, by, ell, m, n):  # pragma: no cover - compiled
    """Advance ``cur[:ell]`` (nodes ``ax``/``by`` before each move) to the next path in
    lexicographic order; return its length, or -1 if ``cur`` was the last path."""
    t = ell - 1
    while t >= 0:
        c = cur[t]
        a = ax[t]
        b = by[t]
        if c == 0 and a < m:
            nc = 1
        elif c <= 1 and a < m and b < n:
            nc = 2
        else:
            t -= 1
            continue
        cur[t] = nc
        a += 1
        if nc == 2:
            b += 1
        p = t + 1
        while b < n:  # smallest completion: all Ups, then all Rights
            ax[p] = a
            by[p] = b
            cur[p] = 0
            b += 1
            p += 1
        while a < m:
            ax[p] = a
            by[p] = b
            cur[p] = 1
            a += 1
            p += 1
        ax[p] = a
        by[p] = b
        return p
    return -1


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _fill_chunk(cur, ax, by, ell, m, n, moves, lengths):  # pragma: no cover - compiled
    """Write ``moves.shape[0]`` consecutive paths from state ``cur[:ell]``; return the
    length of the successor of the last row written (state advanced), or -1 if none."""
    rows, width = moves.shape
    for r in range(rows):
        for p in range(ell):
            moves[r, p] = cur[p]
        for p in range(ell, width):
            moves[r, p] = 255
        lengths[r] = ell
        ell = _successor(cur, ax, by, ell, m, n)
        if ell < 0:
            return -1
    return ell


@dataclass(frozen=True, eq=False)
class MultinomialChunk(MoveChunk):
    """``R`` consecutive paths to ``(m, n)`` in multinomial PRF order.

    ``moves`` ``(R, m + n)`` uint8 (row ``r``: ``lengths[r]`` moves 0/1/2, then
    :data:`MOVE_PAD`); ``lengths`` ``(R,)`` int32 = ``m + n - diagonals``.
    """

    lengths: np.ndarray

    @property
    def diagonals(self) -> np.ndarray:
        """Diagonal moves per row ``(R,)`` int32 (``m + n - lengths``)."""
        return (self.m + self.n - self.lengths).astype(np.int32)

    def path(self, r: int) -> np.ndarray:
        """The moves of row ``r`` without padding (a view)."""
        return self.moves[r, : int(self.lengths[r])]


def iter_multinomial_chunks(m, n, chunk_size=DEFAULT_CHUNK_SIZE, start=0, stop=None
                            ) -> Iterator[MultinomialChunk]:
    """Yield the paths of ranks ``start <= rank < stop`` to ``(m, n)`` in multinomial PRF order.

    Chunks of at most ``chunk_size`` rows, each owning fresh arrays.  ``stop`` defaults to
    ``D(m, n)``; the first path is found by :func:`multinomial_unrank`, the rest by a
    compiled successor kernel (only the changed tail of each string is rewritten).  No
    limit applies here (memory stays one chunk); see :func:`check_multinomial_limit`.
    """
    m, n = check_grid(m, n)
    chunk_size = _check_chunk_size(chunk_size)
    start, stop = _check_range(start, stop, _delannoy(m, n), m, n)
    return _iter_chunks(m, n, chunk_size, start, stop)


def _iter_chunks(m, n, chunk_size, start, stop):
    if start >= stop:
        return
    width = m + n
    first = multinomial_unrank(start, m, n)
    cur = np.zeros(width + 1, np.uint8)
    cur[: first.size] = first
    nodes = multinomial_moves_to_nodes(first)
    ax = np.zeros(width + 1, np.int64)
    by = np.zeros(width + 1, np.int64)
    ax[: nodes.shape[0]] = nodes[:, 0]
    by[: nodes.shape[0]] = nodes[:, 1]
    ell = int(first.size)
    rank = start
    while rank < stop:
        count = min(chunk_size, stop - rank)
        moves = np.empty((count, width), MOVES_DTYPE)
        lengths = np.empty(count, np.int32)
        ell = int(_fill_chunk(cur, ax, by, ell, m, n, moves, lengths))
        yield MultinomialChunk(m, n, rank, moves, lengths)
        rank += count


def check_multinomial_limit(m, n, limit=DEFAULT_MAX_PATHS) -> int:
    """Return ``D(m, n)``; raise :class:`LimitError` if it exceeds ``limit`` (None: no limit)."""
    m, n = check_grid(m, n)
    total = _delannoy(m, n)
    if limit is None:
        return total
    limit = check_count(limit, "limit")
    if total > limit:
        raise LimitError(
            f"the {m}x{n} grid has D({m}, {n}) = {total} Up/Right/Diagonal paths, more than "
            f"the enumeration limit of {limit}; pass max_paths= to raise the limit, or use "
            f"best_multinomial_path / feasible_multinomial_count, which never enumerate"
        )
    return total


def multinomial_paths(m, n, max_paths=DEFAULT_MAX_PATHS) -> MultinomialChunk:
    """Every path to ``(m, n)`` as one chunk (guarded by ``max_paths``, LimitError)."""
    total = check_multinomial_limit(m, n, max_paths)
    chunks = list(iter_multinomial_chunks(m, n, chunk_size=max(total, 1)))
    return chunks[0]

