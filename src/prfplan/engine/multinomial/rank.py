"""Exact multinomial PRF rank and unrank (big integers, no enumeration)."""

from __future__ import annotations

import numpy as np

from prfplan.engine.count import check_grid
from prfplan.engine.multinomial.codes import (
    MOVE_DIAG,
    MOVE_RIGHT,
    MOVE_UP,
    MOVES_DTYPE,
    _delannoy,
    as_multinomial_moves,
    multinomial_grid_of,
)
from prfplan.engine.rank import rank_below
from prfplan.errors import InputError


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
    rank = rank_below(rank, _delannoy(m, n), m, n)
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
