"""Dynamic programming PRF over (node, last move): the paper's answers without enumeration.

Everything here agrees exactly with exhaustive PRF enumeration (tested on every small
lattice) but never lists all ``C(m+n, n)`` paths:

* :func:`best_path` -- the first entry of the sorted optimum-paths vector: most vertices
  (direction changes), ties broken by the smallest PRF index (lexicographic order of the
  move strings, ``0`` = Up < ``1`` = Right).  One compiled backward sweep over
  ``(node, last move)`` plus a greedy forward walk that prefers Up whenever Up keeps the
  optimum: O((m+1)(n+1)) time, 2 small integers per node.
* :func:`min_vertices_path` -- fewest direction changes (straightest path), same tie-break.
* :func:`feasible_path_count` (exact Python ``int``, multi-limb addition compiled) and
  :func:`log10_feasible_path_count` (float, for any size).
* :func:`iter_sorted_paths` -- the whole sorted optimum-paths vector, lazily, best first.
* :func:`max_vertices_table` / :func:`min_vertices_table` -- the DP tables themselves.

Conventions (see ``docs/ARCHITECTURE.md``): moves ``0`` = Up, ``1`` = Right; node arrays
``[row=j, col=i]``; start ``(0, 0)``, goal ``(m, n)``; PRF ``rank`` is 0-based and the
paper's ``index`` is ``rank + 1``; engine ``[i_n ... i_1]``: ``i_k - 1`` Right moves
precede the corresponding Up move.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from prfplan.engine import _dp_kernels as _k
from prfplan.engine.codes import moves_to_engine, moves_to_nodes
from prfplan.engine.count import check_lattice
from prfplan.engine.rank import rank_of_moves
from prfplan.errors import InputError
from prfplan.grid.lattice import Lattice

__all__ = [
    "BestPath",
    "SortedEntry",
    "best_path",
    "min_vertices_path",
    "max_vertices",
    "max_vertices_table",
    "min_vertices_table",
    "feasible_path_count",
    "log10_feasible_path_count",
    "iter_sorted_paths",
    "prf_rank",
    "engine_of",
    "path_nodes",
]


# --------------------------------------------------------------------------- helpers


def _moves_array(moves) -> np.ndarray:
    a = np.asarray(moves)
    if a.ndim != 1:
        raise InputError(
            f"moves: expected a 1-D sequence of 0 (Up) / 1 (Right), found shape {a.shape}"
        )
    if a.size and not np.isin(a, (0, 1)).all():
        raise InputError(
            f"moves: expected only 0 (Up) and 1 (Right), found {np.unique(a).tolist()}"
        )
    return a.astype(np.uint8, copy=False)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


# The engine's own conversions (one implementation for the whole package).
prf_rank = rank_of_moves
engine_of = moves_to_engine
path_nodes = moves_to_nodes


def _vertices(moves: np.ndarray) -> int:
    return int(np.count_nonzero(moves[1:] != moves[:-1])) if moves.size > 1 else 0


# --------------------------------------------------------------------------- results


@dataclass(frozen=True, eq=False)
class BestPath:
    """An optimal path: ``moves`` (read-only uint8, 0 = Up, 1 = Right), its ``vertices``
    (direction changes) and, when asked for, its 0-based PRF ``rank``."""

    moves: np.ndarray
    vertices: int
    rank: int | None = None

    @property
    def index(self) -> int | None:
        """The paper's 1-based PRF index (``rank + 1``), if the rank was computed."""
        return None if self.rank is None else self.rank + 1

    @property
    def engine(self) -> tuple[int, ...]:
        return engine_of(self.moves)

    @property
    def nodes(self) -> np.ndarray:
        """Visited nodes ``(i, j)``, ``(m+n+1, 2)``."""
        return path_nodes(self.moves)


@dataclass(frozen=True, eq=False)
class SortedEntry:
    """One entry of the sorted optimum-paths vector (vertices desc, then PRF rank asc).

    ``moves`` (read-only uint8) and ``vertices`` are set on creation; the exact 0-based
    PRF ``rank`` (an O(L)-bit integer, O(L) big-integer steps) and the ``engine`` tuple are
    computed on first access and cached, so walking the vector costs O(L) per entry.
    """

    moves: np.ndarray
    vertices: int

    @cached_property
    def rank(self) -> int:
        return prf_rank(self.moves)

    @cached_property
    def engine(self) -> tuple[int, ...]:
        return engine_of(self.moves)

    @property
    def index(self) -> int:
        """The paper's 1-based PRF index."""
        return self.rank + 1

    @property
    def nodes(self) -> np.ndarray:
        return path_nodes(self.moves)


# --------------------------------------------------------------------------- tables

#: the largest int16 (``np.iinfo`` builds an object per call: read once)
_INT16_MAX = int(np.iinfo(np.int16).max)


def _table_dtype(lattice: Lattice):
    return np.int16 if lattice.m + lattice.n < _INT16_MAX else np.int32


def _turn_table(lattice: Lattice, maximize: bool) -> np.ndarray:
    out = np.empty((lattice.n + 1, lattice.m + 1, 2), _table_dtype(lattice))
    kernel = _k.max_turn_table if maximize else _k.min_turn_table
    kernel(lattice.fault, lattice.blocked_right, lattice.blocked_up, out)
    return out


def max_vertices_table(lattice: Lattice) -> np.ndarray:
    """``T[j, i, d]``: most direction changes still possible from node ``(i, j)`` to the
    goal on a feasible path that arrived at ``(i, j)`` by move ``d`` (0 Up, 1 Right);
    ``-1`` where no feasible completion exists.  Shape ``(n+1, m+1, 2)``, int16 (int32
    beyond 32766 moves), read-only.  An exact bound for any objective that rewards turns.
    """
    return _frozen(_turn_table(check_lattice(lattice), True))


def min_vertices_table(lattice: Lattice) -> np.ndarray:
    """Like :func:`max_vertices_table` with the *fewest* remaining direction changes."""
    return _frozen(_turn_table(check_lattice(lattice), False))


def _best(lattice: Lattice, maximize: bool, with_rank: bool) -> BestPath | None:
    lat = check_lattice(lattice)
    T = _turn_table(lat, maximize)
    f, br, bu = lat.fault, lat.blocked_right, lat.blocked_up
    v = int(_k.start_value(f, br, bu, T, maximize))
    if v < 0:
        return None
    moves = np.empty(lat.m + lat.n, np.uint8)
    turns = int(_k.complete_path(f, br, bu, T, moves, 0, v))
    assert turns == v
    rank = prf_rank(moves) if with_rank else None
    return BestPath(_frozen(moves), v, rank)


def best_path(lattice: Lattice, *, with_rank: bool = False) -> BestPath | None:
    """The feasible path with the most vertices; ties -> smallest PRF index.

    Exactly the first entry of the enumerator's sorted optimum-paths vector.  ``None`` when
    no feasible path exists (also when the start or the goal is a fault node).
    ``with_rank=True`` also computes the exact 0-based PRF rank (O(L) big-int steps).
    Cost: one compiled O((m+1)(n+1)) sweep; ~2 ms for 1000 x 1000 (see ``bench/dp.py``).
    """
    return _best(lattice, True, with_rank)


def min_vertices_path(lattice: Lattice, *, with_rank: bool = False) -> BestPath | None:
    """The feasible path with the fewest vertices (straightest); ties -> smallest PRF index."""
    return _best(lattice, False, with_rank)


def max_vertices(lattice: Lattice) -> int | None:
    """The largest vertex count of a feasible path, ``None`` if there is none."""
    lat = check_lattice(lattice)
    T = _turn_table(lat, True)
    v = int(_k.start_value(lat.fault, lat.blocked_right, lat.blocked_up, T, True))
    return None if v < 0 else v


# --------------------------------------------------------------------------- counting


def _log2_comb(a: int, b: int) -> float:
    return (math.lgamma(a + 1) - math.lgamma(b + 1) - math.lgamma(a - b + 1)) / math.log(2)


def feasible_path_count(lattice: Lattice) -> int:
    """Exact number of feasible monotone paths from ``(0, 0)`` to ``(m, n)``.

    Forward sweep ``N(i, j) = N(i-1, j) + N(i, j-1)`` over open edges and free nodes, in
    compiled multi-limb arithmetic (uint32 limbs, uint64 carries, one rolled row of
    ``m+1`` numbers sized by ``C(m+n, n)``); converted to a Python ``int`` at the end.
    0 when the start or the goal is a fault node.  1000 x 1000: ~0.1 s.
    """
    lat = check_lattice(lattice)
    m, n = lat.m, lat.n
    if lat.fault[0, 0] or lat.fault[n, m]:
        return 0
    limbs = int(_log2_comb(m + n, n) // 32) + 2
    row = np.zeros((m + 1, limbs), np.uint32)
    used = int(_k.count_limbs(lat.fault, lat.blocked_right, lat.blocked_up, row))
    if used < 0:  # pragma: no cover - the capacity is a proven bound
        raise AssertionError("limb capacity exceeded")
    return int.from_bytes(row[m, :used].astype("<u4").tobytes(), "little")


def log10_feasible_path_count(lattice: Lattice) -> float:
    """``log10`` of :func:`feasible_path_count` (``-inf`` for none), in float64 log-space
    (log-add-exp per node, so no overflow or underflow for any grid size)."""
    lat = check_lattice(lattice)
    if lat.fault[0, 0] or lat.fault[lat.n, lat.m]:
        return float("-inf")
    row = np.empty(lat.m + 1, np.float64)
    ln = float(_k.count_log(lat.fault, lat.blocked_right, lat.blocked_up, row))
    return ln / math.log(10) if np.isfinite(ln) else float("-inf")


# --------------------------------------------------------------------------- sorted vector


class _Record:
    """A produced path and its not-yet-opened Lawler children (sorted, best first)."""

    __slots__ = ("moves", "child_t", "child_v", "size", "next")

    def __init__(self, moves, child_t, child_v, size):
        self.moves = moves
        self.child_t = child_t
        self.child_v = child_v
        self.size = size
        self.next = 0


def iter_sorted_paths(lattice: Lattice) -> Iterator[SortedEntry]:
    """The sorted optimum-paths vector, lazily: feasible paths by vertices descending,
    ties by PRF index ascending -- exactly the enumerator's order, complete, no repeats.

    Method (Lawler/Murty partition with exact DP completions).  The space of feasible
    paths is kept as disjoint *cylinders* (all paths with a given move prefix).  The best
    path of a cylinder -- most vertices, then lexicographically smallest -- is its prefix
    followed by the greedy completion over the max-vertices table ``T`` of
    :func:`max_vertices_table`, and its vertex count is known in O(1) from ``T`` before
    the path is built.  Producing the best path ``p`` of a cylinder with prefix length
    ``q`` splits the rest of that cylinder into the cylinders ``p[:t] + flip(p[t])``,
    ``t >= q`` (only those holding a feasible path, checked in O(1) each with ``T``).
    Disjoint cylinders are never prefixes of one another, so their lexicographic order is
    the order of their prefixes (compared as bit-packed bytes) and the order of their best
    paths; one heap keyed by ``(-vertices, prefix)`` therefore always holds the next entry.

    Complexity (``L = m + n`` moves, ``k`` entries produced so far), after the one-off
    O((m+1)(n+1)) compiled table sweep:

    * per entry, O(L) compiled work: the greedy completion, the children's exact values,
      and a stable counting sort of the children by (vertices, lexicographic position) --
      inside one parent the lexicographic order of the children is known from the
      positions alone (a Right flipped to Up precedes all later children, an Up flipped
      to Right follows them);
    * children are opened lazily: the heap holds one entry per produced path (its next
      child) plus one, so each entry costs 2 pushes and 1 pop, O(log k) comparisons of
      O(L/8)-byte keys, and O(L) bytes to build the pushed keys;
    * the exact PRF ``rank`` (and the engine) of an entry is computed only when read
      (:class:`SortedEntry`): O(L) steps (multiply/divide of an O(L)-bit number by a
      small integer), O(L^2 / 32) machine words, in compiled 32-bit limbs once numba is
      set up (:mod:`prfplan.engine._rank_kernel`, about 0.25 ms for L = 2000);
    * memory O(k L) for the produced paths that still have unopened children.

    So the first k entries cost O(k (L + log k)) (amortised O(L + log k) per entry; the
    log k term is heap comparisons, memcmp on keys that differ early) -- independent of
    the number of feasible paths; no path is built that is not output.  Measured on a
    1000 x 1000 lattice with 20% faults (L = 2000): ~25 us per entry after the ~2 ms sweep.
    """
    lat = check_lattice(lattice)
    m, n = lat.m, lat.n
    L = m + n
    f, br, bu = lat.fault, lat.blocked_right, lat.blocked_up
    T = _turn_table(lat, True)
    v0 = int(_k.start_value(f, br, bu, T, True))
    if v0 < 0:
        return
    if L == 0:
        yield SortedEntry(_frozen(np.empty(0, np.uint8)), 0)
        return

    heap: list = []
    seq = itertools.count()

    def expand(moves: np.ndarray, q: int, target: int) -> tuple[int, _Record]:
        child_t = np.empty(L, np.int64)
        child_v = np.empty(L, np.int64)
        total, size = _k.expand(f, br, bu, T, moves, q, target, child_t, child_v)
        size = int(size)
        rec = _Record(_frozen(moves), child_t[:size].copy(), child_v[:size].copy(), size)
        return int(total), rec

    def push_next(rec: _Record) -> None:
        if rec.next >= rec.size:
            return
        idx = rec.next
        t = int(rec.child_t[idx])
        key = np.zeros(L, np.uint8)
        key[:t] = rec.moves[:t]
        key[t] = 1 - rec.moves[t]
        heapq.heappush(
            heap, (-int(rec.child_v[idx]), np.packbits(key).tobytes(), next(seq), rec, idx)
        )

    moves = np.empty(L, np.uint8)
    total, rec = expand(moves, 0, v0)
    yield SortedEntry(rec.moves, total)
    push_next(rec)
    while heap:
        negv, _key, _s, parent, idx = heapq.heappop(heap)
        t = int(parent.child_t[idx])
        flip = 1 - int(parent.moves[t])
        moves = np.empty(L, np.uint8)
        moves[:t] = parent.moves[:t]
        moves[t] = flip
        # remaining-turn value after the prefix moves[:t+1] (ends at the flipped move)
        i = int(np.count_nonzero(moves[: t + 1]))
        j = t + 1 - i
        target = int(T[j, i, flip])
        total, rec = expand(moves, t + 1, target)
        assert total == -negv
        parent.next += 1
        push_next(parent)
        push_next(rec)
        yield SortedEntry(rec.moves, total)
