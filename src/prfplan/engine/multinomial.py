"""Multinomial PRF: lattice paths with a third, diagonal move (the paper's future work).

Khalil & Kazem (2009) close with "extend the PRF functionality from binomial to
multinomial"; this module is that extension with the move alphabet

* ``0`` = **Up**       ``(i, j) -> (i, j + 1)``,
* ``1`` = **Right**    ``(i, j) -> (i + 1, j)``,
* ``2`` = **Diagonal** ``(i, j) -> (i + 1, j + 1)`` (up-right),

so a path from ``(0, 0)`` to ``(m, n)`` with ``d`` diagonals (``0 <= d <= min(m, n)``) has
``n - d`` Ups, ``m - d`` Rights and ``L = m + n - d`` moves.  With ``d = 0`` it is exactly a
binomial PRF path (same codes ``0`` / ``1``, same order).

Counting
    There are ``sum_d (m + n - d)! / (d! (m - d)! (n - d)!)`` paths -- the Delannoy number
    ``D(m, n) = sum_k C(m, k) C(n, k) 2^k`` (``D(1,1) = 3``, ``D(2,2) = 13``, ``D(3,3) = 63``,
    ``D(4,4) = 321``; :func:`multinomial_path_count`, exact Python ``int``).
    :func:`diagonal_path_count` is the ``d``-th term.

Order (multinomial PRF order)
    Paths are ordered **lexicographically by their move strings with 0 < 1 < 2**.  No path
    is a proper prefix of another (every move increases ``i + j``), so strings of different
    lengths compare without ambiguity.  ``rank`` is 0-based (``0 .. D(m, n) - 1``); the
    paper-style 1-based index is ``rank + 1``.  Restricted to paths without diagonals the
    order is the binomial PRF order.

Rank / unrank (:func:`multinomial_rank`, :func:`multinomial_unrank`)
    Exact big-integer arithmetic, no enumeration.  The completions from a node with ``r``
    Rights and ``u`` Ups still to go number ``D(r, u)``; a move ``1`` skips the ``D(r, u-1)``
    completions starting with Up, a move ``2`` also the ``D(r-1, u)`` starting with Right.
    The needed Delannoy numbers are carried along the path in a 2 x 2 window updated with
    the holonomic recurrence ``(u+1) D(r, u+1) = (2r+1) D(r, u) + u D(r, u-1)`` (and its
    mirror in ``r``), so a rank costs O(m + n) big-integer steps plus O(min(m, n)) to start.

Arrays
    A single path is a 1-D ``uint8`` array of its ``L`` moves.  A batch (one enumeration
    chunk) is ``(R, m + n)`` ``uint8``: row ``r`` holds its ``lengths[r]`` moves, then
    :data:`MOVE_PAD` (= 255) padding.  Node coordinates are ``(i, j)`` = (x index, y index).

Feasibility (:func:`multinomial_feasible_mask`)
    Against a :class:`~prfplan.grid.Lattice` plus ``blocked_diag``, a ``(n, m)`` bool array
    with ``blocked_diag[j, i]`` = the diagonal edge ``(i, j) -> (i + 1, j + 1)`` is blocked
    (``[row=j (y), col=i (x)]`` like every node/edge array; ``None`` = no diagonal blocked).
    A path is infeasible if it visits a fault node (start and goal included) or uses a
    blocked Up, Right or Diagonal edge.  World-geometry diagonals come from
    :mod:`prfplan.grid.diagonal`.

Vertices (:func:`multinomial_vertex_counts`)
    The number of direction changes among the three move types: positions ``t >= 1`` with
    ``moves[t] != moves[t - 1]`` (so ``"0202"`` has 3, ``"0011"`` has 1).

Optimum (:func:`best_multinomial_path`), criterion ``"shortest-most-vertices"`` (default)
    1. **shortest polyline** -- an Up or Right move is one cell long, a diagonal ``sqrt(2)``
       cells, so the length ``m + n - (2 - sqrt(2)) d`` strictly decreases with the number
       of diagonals ``d``: the shortest paths are exactly those with the **most diagonals**
       (compared as integers, no floating point);
    2. then the **most vertices** (the paper's criterion);
    3. then the **lexicographically smallest** move string (= smallest multinomial rank).

    ``"shortest-fewest-vertices"`` replaces 2. by the fewest vertices (smoothest).  The
    solver is a compiled backward sweep over ``(node, last move)`` with the additive key
    ``d * (m + n + 1) +- vertices`` (exact int64: a vertex never outweighs a diagonal)
    followed by a greedy forward walk that takes the smallest move keeping the optimum --
    exact, O((m+1)(n+1)) time, tested against brute force.

:func:`feasible_multinomial_count` is the exact number of feasible paths (compiled
multi-limb big-integer sweep, converted to a Python ``int``).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numba
import numpy as np

from prfplan.engine.count import check_count, check_grid
from prfplan.engine.enumerate import _check_chunk_size, _check_range
from prfplan.errors import InputError, LimitError
from prfplan.grid.lattice import Lattice

__all__ = [
    "MOVE_UP",
    "MOVE_RIGHT",
    "MOVE_DIAG",
    "MOVE_PAD",
    "MOVES_DTYPE",
    "DEFAULT_CHUNK_SIZE",
    "DEFAULT_MAX_PATHS",
    "CRITERIA",
    "DEFAULT_CRITERION",
    "multinomial_path_count",
    "diagonal_path_count",
    "as_multinomial_moves",
    "parse_multinomial_moves",
    "multinomial_moves_to_str",
    "multinomial_grid_of",
    "multinomial_moves_to_nodes",
    "multinomial_path_length",
    "multinomial_rank",
    "multinomial_unrank",
    "MultinomialChunk",
    "iter_multinomial_chunks",
    "check_multinomial_limit",
    "multinomial_paths",
    "multinomial_vertex_count",
    "multinomial_vertex_counts",
    "check_blocked_diag",
    "MultinomialFeasibility",
    "multinomial_feasible_mask",
    "MultinomialBest",
    "best_multinomial_path",
    "feasible_multinomial_count",
]

MOVE_UP = 0
MOVE_RIGHT = 1
MOVE_DIAG = 2
MOVE_PAD = 255
"""Padding after the last move of a row of a ``(R, m + n)`` batch."""
MOVES_DTYPE = np.uint8

DEFAULT_CHUNK_SIZE = 1 << 16
DEFAULT_MAX_PATHS = 10_000_000
"""Default limit on the number of paths a caller may materialise (``max_paths=``)."""

CRITERIA = ("shortest-most-vertices", "shortest-fewest-vertices")
DEFAULT_CRITERION = "shortest-most-vertices"

_NEG = -(1 << 62)  # "no feasible completion" in the DP table


# ============================================================================ counting
def _delannoy(r: int, u: int) -> int:
    """``D(r, u) = sum_k C(r, k) C(u, k) 2^k`` (0 if ``r < 0`` or ``u < 0``); O(min) steps."""
    if r < 0 or u < 0:
        return 0
    term, total = 1, 1
    for k in range(min(r, u)):
        term = term * 2 * (r - k) * (u - k) // ((k + 1) * (k + 1))
        total += term
    return total


def multinomial_path_count(m, n) -> int:
    """Exact number of Up/Right/Diagonal paths from ``(0, 0)`` to ``(m, n)``.

    ``sum_d (m + n - d)! / (d! (m - d)! (n - d)!)`` = the Delannoy number ``D(m, n)``.

    >>> [multinomial_path_count(k, k) for k in range(5)]
    [1, 3, 13, 63, 321]
    """
    m, n = check_grid(m, n)
    return _delannoy(m, n)


def diagonal_path_count(m, n, d) -> int:
    """Paths with exactly ``d`` diagonals: ``(m + n - d)! / (d! (m - d)! (n - d)!)``."""
    m, n = check_grid(m, n)
    d = check_count(d, "d")
    if d > min(m, n):
        return 0
    return math.comb(m + n - d, d) * math.comb(m + n - 2 * d, m - d)


# ============================================================================ codes
def parse_multinomial_moves(text: str) -> np.ndarray:
    """``"0210"`` -> uint8 moves; whitespace ignored, anything but ``0``/``1``/``2`` an error."""
    if not isinstance(text, str):
        raise InputError(f"moves: expected a string of 0 (Up) / 1 (Right) / 2 (Diagonal), "
                         f"found {text!r}")
    s = "".join(text.split())
    for k, ch in enumerate(s):
        if ch not in "012":
            raise InputError(f"moves: expected only '0' (Up), '1' (Right) and '2' (Diagonal), "
                             f"found {ch!r} at position {k} of {text!r}")
    return (np.frombuffer(s.encode("ascii"), dtype=np.uint8) - ord("0")).astype(MOVES_DTYPE)


def as_multinomial_moves(moves, name: str = "moves") -> np.ndarray:
    """``moves`` (0/1/2 sequence, array or string) as a 1-D ``uint8`` array; validates.

    Trailing :data:`MOVE_PAD` entries (a row of a chunk) are dropped.
    """
    if isinstance(moves, str):
        return parse_multinomial_moves(moves)
    a = np.asarray(moves)
    if a.ndim != 1:
        raise InputError(f"{name}: expected a 1-D sequence of 0/1/2 moves, found shape {a.shape}")
    if a.size and not (np.issubdtype(a.dtype, np.integer) or a.dtype == bool):
        raise InputError(f"{name}: expected integer moves 0/1/2, found dtype {a.dtype}")
    a = a.astype(np.int64, copy=False)
    if a.size and a[-1] == MOVE_PAD:
        pad = a == MOVE_PAD
        first = int(np.argmax(pad))
        if not pad[first:].all():
            raise InputError(f"{name}: expected padding ({MOVE_PAD}) only after the last move, "
                             f"found a move after the padding at position {first}")
        a = a[:first]
    if a.size and (a.min() < 0 or a.max() > 2):
        bad = int(np.flatnonzero((a < 0) | (a > 2))[0])
        raise InputError(f"{name}: expected only 0 (Up), 1 (Right), 2 (Diagonal), found "
                         f"{a[bad].item()!r} at position {bad}")
    return a.astype(MOVES_DTYPE)


def multinomial_moves_to_str(moves) -> str:
    """uint8 moves -> ``"0210"``."""
    a = as_multinomial_moves(moves)
    return (a + ord("0")).astype(np.uint8).tobytes().decode("ascii")


def multinomial_grid_of(moves) -> tuple[int, int]:
    """``(m, n)`` reached by ``moves``: ``m`` = Rights + Diagonals, ``n`` = Ups + Diagonals."""
    a = as_multinomial_moves(moves)
    counts = np.bincount(a, minlength=3)
    return int(counts[1] + counts[2]), int(counts[0] + counts[2])


def multinomial_moves_to_nodes(moves) -> np.ndarray:
    """Nodes ``(L + 1, 2)`` int64 of rows ``(i, j)`` visited, from ``(0, 0)`` to ``(m, n)``."""
    a = as_multinomial_moves(moves).astype(np.int64)
    nodes = np.zeros((a.size + 1, 2), dtype=np.int64)
    np.cumsum(a >= 1, out=nodes[1:, 0])
    np.cumsum(a != 1, out=nodes[1:, 1])
    return nodes


def multinomial_path_length(moves, cell: float = 1.0) -> float:
    """Polyline length: ``cell`` per Up/Right move, ``sqrt(2) * cell`` per diagonal."""
    a = as_multinomial_moves(moves)
    d = int(np.count_nonzero(a == MOVE_DIAG))
    return float(cell) * ((a.size - d) + math.sqrt(2.0) * d)


# ============================================================================ rank / unrank
class _Window:
    """``D(r', u')`` for ``r' in {r-1, r}``, ``u' in {u-1, u}``, carried along a path.

    Updated with ``D(r, u-2) = (u D(r, u) - (2r+1) D(r, u-1)) / (u - 1)`` (exact) and its
    mirror in ``r``, both from ``(u+1) D(r, u+1) = (2r+1) D(r, u) + u D(r, u-1)``.
    """

    __slots__ = ("r", "u", "a", "b", "c", "e")

    def __init__(self, r: int, u: int):
        self.r, self.u = r, u
        # a = D(r-1, u-1), b = D(r-1, u), c = D(r, u-1), e = D(r, u)
        self.a, self.b = _delannoy(r - 1, u - 1), _delannoy(r - 1, u)
        self.c, self.e = _delannoy(r, u - 1), _delannoy(r, u)

    def up(self) -> None:  # u -> u - 1
        r, u = self.r, self.u
        if u >= 2:
            na = (u * self.b - (2 * r - 1) * self.a) // (u - 1) if r >= 1 else 0
            nc = (u * self.e - (2 * r + 1) * self.c) // (u - 1)
        else:
            na = nc = 0
        self.b, self.e = self.a, self.c
        self.a, self.c = na, nc
        self.u = u - 1

    def right(self) -> None:  # r -> r - 1
        r, u = self.r, self.u
        if r >= 2:
            na = (r * self.c - (2 * u - 1) * self.a) // (r - 1) if u >= 1 else 0
            nb = (r * self.e - (2 * u + 1) * self.b) // (r - 1)
        else:
            na = nb = 0
        self.c, self.e = self.a, self.b
        self.a, self.b = na, nb
        self.r = r - 1


def multinomial_rank(moves, m=None, n=None) -> int:
    """0-based multinomial PRF rank (lexicographic, ``0 < 1 < 2``) of a path.

    ``(m, n)`` default to the end point of ``moves``; when given they are checked.
    O(m + n) big-integer steps, nothing enumerated.
    """
    a = as_multinomial_moves(moves)
    mm, nn = multinomial_grid_of(a)
    if m is not None or n is not None:
        m, n = check_grid(m if m is not None else mm, n if n is not None else nn)
        if (m, n) != (mm, nn):
            raise InputError(f"moves: expected a path to ({m}, {n}), found one to ({mm}, {nn})")
    w = _Window(mm, nn)
    rank = 0
    for mv in a.tolist():
        if mv == MOVE_UP:
            w.up()
        elif mv == MOVE_RIGHT:
            rank += w.c  # completions starting with Up
            w.right()
        else:
            rank += w.c + w.b  # ... with Up, with Right
            w.up()
            w.right()
    return rank


def multinomial_unrank(rank, m, n) -> np.ndarray:
    """Moves (1-D uint8) of the path of 0-based multinomial PRF ``rank`` to ``(m, n)``."""
    m, n = check_grid(m, n)
    total = _delannoy(m, n)
    if isinstance(rank, (bool, np.bool_)) or not isinstance(rank, (int, np.integer)):
        raise InputError(f"rank: expected an integer in [0, {total}) for the {m}x{n} grid, "
                         f"found {rank!r}")
    rank = int(rank)
    if not 0 <= rank < total:
        raise InputError(f"rank: expected an integer in [0, {total}) for the {m}x{n} grid "
                         f"(0-based; index = rank + 1), found {rank}")
    w = _Window(m, n)
    out = []
    while w.r or w.u:
        if rank < w.c:  # Up first (w.c == 0 when u == 0)
            out.append(MOVE_UP)
            w.up()
            continue
        rank -= w.c
        if rank < w.b:
            out.append(MOVE_RIGHT)
            w.right()
            continue
        rank -= w.b
        out.append(MOVE_DIAG)
        w.up()
        w.right()
    return np.asarray(out, dtype=MOVES_DTYPE)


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
class MultinomialChunk:
    """``R`` consecutive paths to ``(m, n)`` in multinomial PRF order.

    ``moves`` ``(R, m + n)`` uint8 (row ``r``: ``lengths[r]`` moves 0/1/2, then
    :data:`MOVE_PAD`); ``lengths`` ``(R,)`` int32 = ``m + n - diagonals``; row ``r`` has
    0-based rank ``first_rank + r``.
    """

    m: int
    n: int
    first_rank: int
    moves: np.ndarray
    lengths: np.ndarray

    def __len__(self) -> int:
        return int(self.moves.shape[0])

    @property
    def stop_rank(self) -> int:
        return self.first_rank + len(self)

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


# ============================================================================ vertices
def multinomial_vertex_count(moves) -> int:
    """Direction changes of one path (0/1/2 array, list or string ``"0212"``)."""
    a = as_multinomial_moves(moves)
    return int(np.count_nonzero(a[1:] != a[:-1]))


def multinomial_vertex_counts(moves2d) -> np.ndarray:
    """Direction changes ``(R,)`` int32 of a padded batch ``(R, W)`` (e.g. ``chunk.moves``)."""
    a = np.asarray(moves2d)
    if a.ndim != 2:
        raise InputError(f"moves2d: expected a 2-D array (paths, moves), found shape {a.shape}")
    if a.shape[1] < 2:
        return np.zeros(a.shape[0], np.int32)
    a = a.astype(np.int64, copy=False)
    change = (a[:, 1:] != a[:, :-1]) & (a[:, 1:] != MOVE_PAD)
    return change.sum(axis=1, dtype=np.int64).astype(np.int32)


# ============================================================================ feasibility
def _check_lattice(lattice) -> Lattice:
    if not isinstance(lattice, Lattice):
        raise InputError(f"lattice: expected a prfplan.grid.Lattice, found "
                         f"{type(lattice).__name__}")
    return lattice


def check_blocked_diag(lattice, blocked_diag) -> np.ndarray:
    """``blocked_diag`` as a ``(n, m)`` bool array (``None`` -> all open); validates shape."""
    lat = _check_lattice(lattice)
    shape = (lat.n, lat.m)
    if blocked_diag is None:
        return np.zeros(shape, bool)
    a = np.asarray(blocked_diag)
    if a.shape != shape:
        raise InputError(f"blocked_diag: expected shape {shape} (rows=y, cols=x; [j, i] = edge "
                         f"(i, j)->(i+1, j+1)), found {a.shape}")
    return np.ascontiguousarray(a, dtype=bool)


def _bad3(lat: Lattice, diag: np.ndarray) -> np.ndarray:
    """``bad[j, i, mv]``: move ``mv`` from node ``(i, j)`` is forbidden (blocked edge, fault
    at its target, or leaving the box).  Shape ``(n + 1, m + 1, 3)`` bool."""
    m, n = lat.m, lat.n
    bad = np.ones((n + 1, m + 1, 3), np.bool_)
    bad[:n, :, MOVE_UP] = lat.blocked_up | lat.fault[1:, :]
    bad[:, :m, MOVE_RIGHT] = lat.blocked_right | lat.fault[:, 1:]
    bad[:n, :m, MOVE_DIAG] = diag | lat.fault[1:, 1:]
    return bad


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _feasible_kernel(moves, bad, stride, start_bad, out):  # pragma: no cover - compiled
    rows, width = moves.shape
    for r in range(rows):
        ok = not start_bad
        node = 0
        if ok:
            for t in range(width):
                mv = moves[r, t]
                if mv == 255:
                    break
                if mv > 2 or bad[3 * node + mv]:
                    ok = False
                    break
                if mv == 0:
                    node += stride
                elif mv == 1:
                    node += 1
                else:
                    node += stride + 1
        out[r] = ok


class MultinomialFeasibility:
    """Reusable feasibility test of padded batches ``(R, W)`` for one lattice + diagonals.

    Rows are assumed to be paths to ``(m, n)`` (e.g. enumeration chunks); not validated.
    """

    def __init__(self, lattice: Lattice, blocked_diag=None):
        self.lattice = _check_lattice(lattice)
        self.blocked_diag = check_blocked_diag(lattice, blocked_diag)
        self.bad = _bad3(lattice, self.blocked_diag).reshape(-1)
        self.stride = lattice.m + 1
        self.start_bad = bool(lattice.fault[0, 0])

    def __call__(self, moves: np.ndarray) -> np.ndarray:
        out = np.empty(moves.shape[0], np.bool_)
        if moves.shape[0]:
            _feasible_kernel(np.ascontiguousarray(moves, dtype=MOVES_DTYPE), self.bad,
                             self.stride, self.start_bad, out)
        return out


def multinomial_feasible_mask(lattice: Lattice, blocked_diag, moves2d) -> np.ndarray:
    """``(R,)`` bool: which paths of the padded batch ``moves2d`` are feasible.

    Every row must be a path from ``(0, 0)`` to ``(m, n)`` (checked).  Infeasible = visits a
    fault node (start/goal included) or uses a blocked Up/Right edge of ``lattice`` or a
    diagonal with ``blocked_diag[j, i]`` (``(n, m)``, ``None`` = none blocked).
    """
    lat = _check_lattice(lattice)
    a = np.asarray(moves2d)
    if a.ndim == 1:
        a = a.reshape(1, -1)
    if a.ndim != 2:
        raise InputError(f"moves2d: expected a 2-D array (paths, moves), found shape {a.shape}")
    for r in range(a.shape[0]):
        end = multinomial_grid_of(a[r])
        if end != (lat.m, lat.n):
            raise InputError(f"moves2d: expected paths to ({lat.m}, {lat.n}), found row {r} "
                             f"ending at {end}")
    return MultinomialFeasibility(lat, blocked_diag)(a.astype(MOVES_DTYPE))


# ============================================================================ optimum (DP)
@numba.njit(cache=True, nogil=True, boundscheck=False)
def _dp_table(bad, big, sign, F):  # pragma: no cover - compiled
    """``F[j, i, c]``: best key of a feasible completion from ``(i, j)`` entered by move
    ``c`` (3 = start, no previous move); key = ``big * diagonals + sign * vertices``."""
    n = F.shape[0] - 1
    m = F.shape[1] - 1
    neg = -(1 << 62)
    g = np.empty(3, np.int64)
    for j in range(n, -1, -1):
        for i in range(m, -1, -1):
            if i == m and j == n:
                for c in range(4):
                    F[j, i, c] = 0
                continue
            g[0] = neg
            g[1] = neg
            g[2] = neg
            if j < n and not bad[j, i, 0] and F[j + 1, i, 0] != neg:
                g[0] = F[j + 1, i, 0]
            if i < m and not bad[j, i, 1] and F[j, i + 1, 1] != neg:
                g[1] = F[j, i + 1, 1]
            if i < m and j < n and not bad[j, i, 2] and F[j + 1, i + 1, 2] != neg:
                g[2] = F[j + 1, i + 1, 2] + big
            for c in range(4):
                best = neg
                for mv in range(3):
                    if g[mv] != neg:
                        v = g[mv]
                        if c != 3 and c != mv:
                            v += sign
                        if v > best:
                            best = v
                F[j, i, c] = best


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _dp_walk(bad, big, sign, F, out):  # pragma: no cover - compiled
    """Greedy forward walk: the smallest move keeping the optimum; returns the length."""
    n = F.shape[0] - 1
    m = F.shape[1] - 1
    neg = -(1 << 62)
    i = 0
    j = 0
    c = 3
    p = 0
    while i != m or j != n:
        want = F[j, i, c]
        taken = -1
        for mv in range(3):
            if bad[j, i, mv]:
                continue
            ni = i + (1 if mv >= 1 else 0)
            nj = j + (1 if mv != 1 else 0)
            f = F[nj, ni, mv]
            if f == neg:
                continue
            v = f + (big if mv == 2 else 0) + (sign if (c != 3 and c != mv) else 0)
            if v == want:
                taken = mv
                break
        if taken < 0:
            return -1  # cannot happen for a table from _dp_table
        out[p] = taken
        p += 1
        i += 1 if taken >= 1 else 0
        j += 1 if taken != 1 else 0
        c = taken
    return p


@dataclass(frozen=True, eq=False)
class MultinomialBest:
    """An optimal multinomial path: ``moves`` (read-only uint8, 0 Up / 1 Right / 2 Diagonal,
    no padding), its ``diagonals``, ``vertices`` and, when asked for, its 0-based ``rank``."""

    moves: np.ndarray
    diagonals: int
    vertices: int
    rank: int | None = None

    @property
    def length_cells(self) -> float:
        """Polyline length in cells: ``(L - d) + sqrt(2) d``."""
        return (self.moves.size - self.diagonals) + math.sqrt(2.0) * self.diagonals

    @property
    def nodes(self) -> np.ndarray:
        """Visited nodes ``(i, j)``, ``(L + 1, 2)`` int64."""
        return multinomial_moves_to_nodes(self.moves)

    @property
    def index(self) -> int | None:
        return None if self.rank is None else self.rank + 1


def _criterion_sign(criterion) -> int:
    if criterion not in CRITERIA:
        raise InputError(f"criterion: expected one of {', '.join(CRITERIA)}, found {criterion!r}")
    return 1 if criterion == "shortest-most-vertices" else -1


def best_multinomial_path(lattice: Lattice, blocked_diag=None, criterion=DEFAULT_CRITERION, *,
                          with_rank: bool = False) -> MultinomialBest | None:
    """The optimal feasible Up/Right/Diagonal path of ``lattice`` (``None`` if none).

    Criterion (module docstring): shortest polyline (most diagonals) first, then most
    vertices (``"shortest-most-vertices"``, default) or fewest (``"shortest-fewest-
    vertices"``), then the lexicographically smallest move string.  ``blocked_diag``:
    ``(n, m)`` bool, ``[j, i]`` = diagonal ``(i, j) -> (i+1, j+1)`` blocked (``None``: all
    open).  Exact; one compiled O((m+1)(n+1)) sweep (table ``(n+1, m+1, 4)`` int64).
    ``with_rank=True`` adds the exact multinomial rank.
    """
    lat = _check_lattice(lattice)
    diag = check_blocked_diag(lat, blocked_diag)
    sign = _criterion_sign(criterion)
    m, n = lat.m, lat.n
    if lat.fault[0, 0] or lat.fault[n, m]:
        return None
    bad = _bad3(lat, diag)
    big = m + n + 1
    F = np.empty((n + 1, m + 1, 4), np.int64)
    _dp_table(bad, big, sign, F)
    if F[0, 0, 3] == _NEG:
        return None
    out = np.empty(m + n, MOVES_DTYPE)
    length = int(_dp_walk(bad, big, sign, F, out))
    if length < 0:  # pragma: no cover - the walk always succeeds on a valid table
        raise AssertionError("DP walk lost the optimum")
    moves = out[:length].copy()
    moves.setflags(write=False)
    d = m + n - length
    v = multinomial_vertex_count(moves)
    assert big * d + sign * v == int(F[0, 0, 3])
    return MultinomialBest(moves, d, v, multinomial_rank(moves) if with_rank else None)


# ============================================================================ counting (DP)
@numba.njit(cache=True, nogil=True, boundscheck=False)
def _add_into(dst, src, used, nl):  # pragma: no cover - compiled
    """``dst += src`` on ``used`` uint32 limbs; returns the new ``used`` (-1: overflow)."""
    mask = np.uint64(0xFFFFFFFF)
    carry = np.uint64(0)
    for k in range(used):
        s = np.uint64(dst[k]) + np.uint64(src[k]) + carry
        dst[k] = np.uint32(s & mask)
        carry = s >> np.uint64(32)
    if carry != 0:
        if used == nl:
            return -1
        dst[used] = np.uint32(carry)
        used += 1
    return used


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _count_limbs(bad, start_bad, prev, cur):  # pragma: no cover - compiled
    """Exact path counts in base-2^32 limbs, two rolled rows ``(m+1, nl)``; the goal's
    count ends in ``prev[m]``.  Returns the limbs used (-1 on capacity overflow)."""
    n = bad.shape[0] - 1
    m = bad.shape[1] - 1
    nl = prev.shape[1]
    used = 1
    for j in range(n + 1):
        for i in range(m + 1):
            for k in range(used):
                cur[i, k] = 0
            if i == 0 and j == 0:
                cur[0, 0] = 0 if start_bad else 1
                continue
            # bad[.., mv] includes a fault at the target node, i.e. at (i, j)
            if j > 0 and not bad[j - 1, i, 0]:
                used = _add_into(cur[i], prev[i], used, nl)
            if used > 0 and i > 0 and not bad[j, i - 1, 1]:
                used = _add_into(cur[i], cur[i - 1], used, nl)
            if used > 0 and i > 0 and j > 0 and not bad[j - 1, i - 1, 2]:
                used = _add_into(cur[i], prev[i - 1], used, nl)
            if used < 0:
                return -1
        for i in range(m + 1):
            for k in range(used):
                prev[i, k] = cur[i, k]
    return used


def feasible_multinomial_count(lattice: Lattice, blocked_diag=None) -> int:
    """Exact number of feasible Up/Right/Diagonal paths of ``lattice`` (Python ``int``).

    Sweep ``N(i, j) = N(i, j-1) + N(i-1, j) + N(i-1, j-1)`` over open edges into free nodes
    in compiled multi-limb arithmetic (uint32 limbs sized by ``C(m+n, n) 2^min(m, n) >=
    D(m, n)``).  0 when the start or the goal is a fault node.
    """
    lat = _check_lattice(lattice)
    diag = check_blocked_diag(lat, blocked_diag)
    m, n = lat.m, lat.n
    if lat.fault[0, 0] or lat.fault[n, m]:
        return 0
    bits = (math.lgamma(m + n + 1) - math.lgamma(m + 1) - math.lgamma(n + 1)) / math.log(2)
    limbs = int((bits + min(m, n)) // 32) + 2
    prev = np.zeros((m + 1, limbs), np.uint32)
    cur = np.zeros((m + 1, limbs), np.uint32)
    used = int(_count_limbs(_bad3(lat, diag), False, prev, cur))
    if used < 0:  # pragma: no cover - the capacity is a proven bound
        raise AssertionError("limb capacity exceeded")
    return int.from_bytes(prev[m, :used].astype("<u4").tobytes(), "little")
