"""Vertices of a path: the number of direction changes (turns) in its move string.

This is the reading that reproduces Table II of the paper exactly (3x2 grid: ``00111`` has
1 vertex, ``10101`` has 4).  A path with no moves or a straight path has 0 vertices; the
maximum over an ``m`` x ``n`` grid is ``2 min(m, n) - (m == n)`` (:func:`max_vertices`).
"""

from __future__ import annotations

import numba
import numpy as np

from prfplan.engine.codes import as_moves, as_moves2d
from prfplan.engine.count import check_grid
from prfplan.jit import kernel_for

VERTEX_DTYPE = np.int32


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _vertex_kernel(moves, out):  # pragma: no cover - compiled
    rows, length = moves.shape
    for r in range(rows):
        c = 0
        for t in range(1, length):
            c += moves[r, t] != moves[r, t - 1]
        out[r] = c


def vertex_count(moves) -> int:
    """Direction changes of one path (0/1 array, list or string ``"0110101"``)."""
    a = as_moves(moves)
    return int(np.count_nonzero(a[1:] != a[:-1]))


def vertex_counts(moves2d) -> np.ndarray:
    """Direction changes ``(R,)`` int32 of a batch of paths ``(R, m + n)`` uint8."""
    return vertex_counts_unchecked(as_moves2d(moves2d))


def vertex_counts_unchecked(moves: np.ndarray) -> np.ndarray:
    """:func:`vertex_counts` without validation (``moves`` already a 0/1 uint8 batch)."""
    out = np.empty(moves.shape[0], dtype=VERTEX_DTYPE)
    if moves.shape[0]:
        kernel_for(_vertex_kernel, moves.size)(np.ascontiguousarray(moves), out)
    return out


def max_vertices(m, n) -> int:
    """Largest vertex count of any path of the ``m`` x ``n`` grid: ``2 min(m,n) - (m == n)``."""
    m, n = check_grid(m, n)
    k = min(m, n)
    return 0 if k == 0 else 2 * k - (m == n)


__all__ = ["VERTEX_DTYPE", "vertex_count", "vertex_counts", "vertex_counts_unchecked",
           "max_vertices"]
