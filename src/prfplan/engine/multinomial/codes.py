"""Multinomial move codes: constants, the Delannoy counts, parsing/validation of 0/1/2 move
strings and arrays, nodes, lengths and vertices (see :mod:`prfplan.engine.multinomial`)."""

from __future__ import annotations

import math

import numpy as np

from prfplan.engine.codes import MOVE_RIGHT, MOVE_UP, MOVES_DTYPE, parse_moves
from prfplan.engine.count import check_count, check_grid
from prfplan.engine.enumerate import DEFAULT_CHUNK_SIZE, DEFAULT_MAX_PATHS
from prfplan.errors import InputError

__all__ = [
    "MOVE_UP",
    "MOVE_RIGHT",
    "MOVE_DIAG",
    "MOVE_PAD",
    "MOVES_DTYPE",
    "DEFAULT_CHUNK_SIZE",
    "DEFAULT_MAX_PATHS",
]

MOVE_DIAG = 2
MOVE_PAD = 255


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
    return parse_moves(text, diagonal=True)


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

