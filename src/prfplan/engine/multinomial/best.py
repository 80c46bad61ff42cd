"""The optimal multinomial path: a compiled backward DP sweep and a greedy forward walk."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from prfplan.engine.count import check_lattice
from prfplan.engine.multinomial.codes import (
    MOVES_DTYPE,
    multinomial_moves_to_nodes,
    multinomial_vertex_count,
)
from prfplan.engine.multinomial.feasible import _bad3, check_blocked_diag
from prfplan.engine.multinomial.rank import multinomial_rank
from prfplan.errors import InputError
from prfplan.grid.lattice import Lattice

CRITERIA = ("shortest-most-vertices", "shortest-fewest-vertices")
DEFAULT_CRITERION = "shortest-most-vertices"

_NEG = -(1 << 62)  # "no feasible completion" in the DP table


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _dp_table(bad, big, sign, F):  # noqa: C901 - one hot sweep (split: 2.4x slower)  # pragma: no cover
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
    lat = check_lattice(lattice)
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

