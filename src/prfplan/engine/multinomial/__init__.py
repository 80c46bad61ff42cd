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

from prfplan.engine.multinomial.best import (
    CRITERIA,
    DEFAULT_CRITERION,
    MultinomialBest,
    best_multinomial_path,
)
from prfplan.engine.multinomial.codes import (
    DEFAULT_CHUNK_SIZE,
    DEFAULT_MAX_PATHS,
    MOVE_DIAG,
    MOVE_PAD,
    MOVE_RIGHT,
    MOVE_UP,
    MOVES_DTYPE,
    as_multinomial_moves,
    diagonal_path_count,
    multinomial_grid_of,
    multinomial_moves_to_nodes,
    multinomial_moves_to_str,
    multinomial_path_count,
    multinomial_path_length,
    multinomial_vertex_count,
    multinomial_vertex_counts,
    parse_multinomial_moves,
)
from prfplan.engine.multinomial.count import feasible_multinomial_count
from prfplan.engine.multinomial.enumerate import (
    MultinomialChunk,
    check_multinomial_limit,
    iter_multinomial_chunks,
    multinomial_paths,
)
from prfplan.engine.multinomial.feasible import (
    MultinomialFeasibility,
    check_blocked_diag,
    multinomial_feasible_mask,
)
from prfplan.engine.multinomial.rank import multinomial_rank, multinomial_unrank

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
