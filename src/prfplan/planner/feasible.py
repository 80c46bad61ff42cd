"""The sorted optimum-paths vector of a lattice from its feasible paths alone.

:func:`prfplan.ranking.sorted_paths` scans every one of the ``C(m + n, n)`` paths of a
lattice and keeps the feasible ones; in a corridor most paths are not.  Here a compiled
depth-first walk visits the feasible paths only, in PRF order (Up before Right at each
node, so move strings come out in lexicographic order), never entering a node from which
the goal cannot be reached.  Each path's 0-based PRF rank is the number of paths, feasible
or not, that precede it: at a Right move taken where an Up was possible, all paths that
take the Up there precede it.  Sorted stably by vertices descending (ranks are ascending
already) this is the same vector as :func:`~prfplan.ranking.sorted_paths` (tested), with
the moves of a path rebuilt from its rank only when a candidate is asked for.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import comb

import numpy as np
from numba import njit

from prfplan.engine.codes import MOVE_UP, MOVES_DTYPE
from prfplan.engine.count import check_grid
from prfplan.engine.rank import check_rank, ups_of_valid_rank
from prfplan.grid.lattice import Lattice
from prfplan.jit import kernel_for

__all__ = ["FeasibleVector", "HEAD_PATHS", "MAX_RANKED_PATHS", "descending_order",
           "feasible_vector", "unrank_moves", "unrank_valid_moves"]

#: Lattices with more paths than this (all paths, feasible or not) are beyond int64 ranks.
MAX_RANKED_PATHS = 2**62


@njit(cache=True, nogil=True)
def _walk(fault, br, bu):  # noqa: C901 pragma: no cover - compiled
    """``(ranks int64, vertices int32)``, one entry per feasible path, in PRF order:
    a depth-first walk (Up before Right) that enters only nodes with a feasible way on."""
    rows, cols = fault.shape
    n, m = rows - 1, cols - 1
    # count[b, a]: feasible paths from (a, b) to the goal (inline: the Python body of this
    # kernel, run for small lattices before numba is set up, must call no other kernel)
    count = np.zeros((rows, cols), np.int64)
    for b in range(n, -1, -1):
        for a in range(m, -1, -1):
            if fault[b, a]:
                continue
            if b == n and a == m:
                count[b, a] = 1
                continue
            if b < n and not bu[b, a]:
                count[b, a] += count[b + 1, a]
            if a < m and not br[b, a]:
                count[b, a] += count[b, a + 1]
    ranks = np.empty(count[0, 0], np.int64)
    verts = np.empty(count[0, 0], np.int32)
    if count[0, 0] == 0:
        return ranks, verts
    depth = m + n + 1
    pa = np.zeros(depth, np.int64)
    pb = np.zeros(depth, np.int64)
    stage = np.zeros(depth, np.int64)
    rank = np.zeros(depth, np.int64)
    vert = np.zeros(depth, np.int64)
    last = np.full(depth, -1, np.int64)
    # paths from (a, b + 1) to the goal: C((m - a) + (n - b - 1), n - b - 1)
    binom = np.zeros((m + n + 1, n + 1), np.int64)
    for k in range(m + n + 1):
        binom[k, 0] = 1
        for r in range(1, min(k, n) + 1):
            binom[k, r] = binom[k - 1, r - 1] + (binom[k - 1, r] if r <= k - 1 else 0)
    d = 0
    out = 0
    while d >= 0:
        a, b = pa[d], pb[d]
        if a == m or b == n:  # one straight way on (feasible: the goal is reachable)
            turn = a < m and last[d] == 0 or b < n and last[d] == 1
            ranks[out] = rank[d]  # a straight run of Ups or Rights skips no path
            verts[out] = vert[d] + (1 if turn else 0)
            out += 1
            d -= 1
            continue
        if stage[d] == 0:
            stage[d] = 1
            if b < n and not bu[b, a] and count[b + 1, a] > 0:
                pa[d + 1], pb[d + 1], stage[d + 1] = a, b + 1, 0
                rank[d + 1] = rank[d]
                vert[d + 1] = vert[d] + (1 if last[d] == 1 else 0)
                last[d + 1] = 0
                d += 1
                continue
        if stage[d] == 1:
            stage[d] = 2
            if a < m and not br[b, a] and count[b, a + 1] > 0:
                skip = binom[(m - a) + (n - b - 1), n - b - 1] if b < n else 0
                pa[d + 1], pb[d + 1], stage[d + 1] = a + 1, b, 0
                rank[d + 1] = rank[d] + skip
                vert[d + 1] = vert[d] + (1 if last[d] == 0 else 0)
                last[d + 1] = 1
                d += 1
                continue
        d -= 1
    return ranks, verts


#: The vector's first entries whose moves and engines :func:`feasible_vector` unranks in
#: its compiled call (the candidates a leg tries first).
HEAD_PATHS = 8


def _no_moves() -> np.ndarray:
    return np.zeros((0, 0), MOVES_DTYPE)


def _no_engines() -> np.ndarray:
    return np.zeros((0, 0), np.int64)


@dataclass(frozen=True, eq=False)
class FeasibleVector:
    """The sorted optimum-paths vector of an ``m`` x ``n`` lattice: the 0-based PRF
    ``ranks`` and ``vertices`` of its feasible paths, by vertices descending, ties by rank;
    ``head_moves`` ``(k, m + n)`` uint8 and ``head_engines`` ``(k, n)`` int64: the moves
    and engines of its first ``k`` entries, unranked already (``k`` may be 0)."""

    m: int
    n: int
    ranks: np.ndarray
    vertices: np.ndarray
    head_moves: np.ndarray = field(default_factory=_no_moves)
    head_engines: np.ndarray = field(default_factory=_no_engines)

    def __len__(self) -> int:
        return int(self.ranks.shape[0])

    def moves(self, k: int) -> np.ndarray:
        """Moves ``(m + n,)`` uint8 of the ``k``-th path of the vector."""
        return self.path(k)[0]

    def path(self, k: int) -> tuple[np.ndarray, tuple[int, ...]]:
        """Moves ``(m + n,)`` uint8 and engine (Python ints) of the ``k``-th path."""
        if 0 <= k < self.head_moves.shape[0]:
            return self.head_moves[k], tuple(self.head_engines[k].tolist())
        return unrank_valid_moves(int(self.ranks[k]), self.m, self.n)


def unrank_moves(rank: int, m: int, n: int) -> tuple[np.ndarray, tuple[int, ...]]:
    """Moves ``(m + n,)`` uint8 (0 Up, 1 Right) and engine ``(i_n, ..., i_1)`` (the gaps
    between Up moves) of the path of 0-based PRF ``rank``
    (:func:`prfplan.engine.moves_of_rank`, :func:`prfplan.engine.moves_to_engine`)."""
    m, n = check_grid(m, n)
    return unrank_valid_moves(check_rank(rank, m, n), m, n)


def unrank_valid_moves(rank: int, m: int, n: int) -> tuple[np.ndarray, tuple[int, ...]]:
    """:func:`unrank_moves` of checked Python ints (``0 <= rank < C(m + n, n)``, e.g. a
    rank of the vector's own walk), not checked again."""
    ups = ups_of_valid_rank(rank, m, n)
    moves = np.ones(m + n, dtype=MOVES_DTYPE)  # as moves_of_rank builds them
    moves[ups] = MOVE_UP
    return moves, tuple([u - p for u, p in zip(ups, [-1, *ups], strict=False)])


def feasible_vector(lattice: Lattice) -> FeasibleVector:
    """:class:`FeasibleVector` of ``lattice`` (all its paths must number at most
    :data:`MAX_RANKED_PATHS`): the same paths in the same order as
    :func:`prfplan.ranking.sorted_paths`."""
    m, n = lattice.m, lattice.n
    paths = comb(m + n, n)
    if paths > MAX_RANKED_PATHS:
        raise ValueError(f"feasible_vector: {m} x {n} has more than 2**62 paths")
    work = (m + 1) * (n + 1) + paths * (m + n)  # at most: every path walked
    ranks, verts = kernel_for(_walk, work)(lattice.fault, lattice.blocked_right,
                                           lattice.blocked_up)
    order = descending_order(verts)  # ranks already ascending
    head = min(HEAD_PATHS, len(order))
    ranks, verts, moves, engines = kernel_for(_sorted_head, len(order) + head * (m + n))(
        ranks, verts, order, m, n, head)
    return FeasibleVector(m, n, ranks, verts, moves, engines)


@njit(cache=True, nogil=True)
def _sorted_head(ranks, verts, order, m, n, head):  # pragma: no cover - compiled
    """``(ranks[order], verts[order], moves (head, m + n) uint8, engines (head, n)
    int64)``: the sorted entries and the moves / engines of the first ``head`` of them,
    unranked as :func:`unrank_valid_moves` does (an Up at ``pos`` when the rank is below
    the count of the paths that put one there, from a table of path counts
    ``C(r + u, u)``, all at most ``C(m + n, n)``: no overflow)."""
    count = order.shape[0]
    out_ranks = np.empty(count, np.int64)
    out_verts = np.empty(count, verts.dtype)
    for k in range(count):
        out_ranks[k] = ranks[order[k]]
        out_verts[k] = verts[order[k]]
    length = m + n
    moves = np.ones((head, length), np.uint8)
    engines = np.zeros((head, n), np.int64)
    if head == 0 or n == 0:
        return out_ranks, out_verts, moves, engines
    paths = np.ones((m + 1, n), np.int64)  # paths[r, u] = C(r + u, u)
    for r in range(1, m + 1):
        for u in range(1, n):
            paths[r, u] = paths[r - 1, u] + paths[r, u - 1]
    for e in range(head):
        rank = out_ranks[e]
        ups = n  # Up moves still to place
        prev = -1
        pos = 0
        while ups:
            with_up = paths[length - pos - ups, ups - 1]  # C(length - pos - 1, ups - 1)
            if rank < with_up:
                moves[e, pos] = 0
                engines[e, n - ups] = pos - prev
                prev = pos
                ups -= 1
            else:
                rank -= with_up
            pos += 1
    return out_ranks, out_verts, moves, engines


#: :func:`descending_order` counts keys up to this span (else a stable merge sort).
_COUNTING_SPAN = 1 << 20


@njit(cache=True, nogil=True)
def _descending_kernel(vertices, max_span):  # pragma: no cover - compiled
    """The stable order of ``vertices`` (N,) descending: a counting sort of the keys
    ``max - vertices`` when they span at most ``max_span``, else a stable sort of
    ``-vertices``."""
    count = vertices.shape[0]
    if count == 0:
        return np.empty(0, np.int64)
    top = low = np.int64(vertices[0])
    for k in range(count):
        top = max(top, np.int64(vertices[k]))
        low = min(low, np.int64(vertices[k]))
    span = top - low
    if span > max_span:
        return np.argsort(-vertices.astype(np.int64), kind="mergesort")
    starts = np.zeros(span + 2, np.int64)
    for k in range(count):
        starts[top - np.int64(vertices[k]) + 1] += 1
    for key in range(1, span + 2):
        starts[key] += starts[key - 1]
    order = np.empty(count, np.int64)
    for k in range(count):
        key = top - np.int64(vertices[k])
        order[starts[key]] = k
        starts[key] += 1
    return order


def descending_order(vertices: np.ndarray) -> np.ndarray:
    """The stable argsort of integer ``vertices`` (N,) descending: the same permutation
    (int64) as ``np.argsort(-vertices, kind="stable")``, in one compiled call (a counting
    sort of the keys ``max - vertices`` when their span is at most
    :data:`_COUNTING_SPAN`)."""
    return kernel_for(_descending_kernel, 2 * vertices.size)(vertices, _COUNTING_SPAN)
