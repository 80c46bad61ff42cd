"""Project-made baselines for :mod:`prfplan.bench.suite`: A* + line-of-sight shortcut.

``astar-los`` (SPEC: "A* + line-of-sight shortcut"), for a point robot among the blocked
unit squares of ``occupied[y, x]`` (cell ``(i, j)`` centred on ``(i, j)``):

1. octile-optimal 8-connected A* over the free cells (straight cost 1, diagonal cost
   sqrt 2, octile heuristic -- admissible and consistent, so the first expansion of the goal
   is optimal).  A diagonal step is allowed where the exact line of sight between the two
   cell centres allows it (:func:`prfplan.grid.exact.segment_visible`): the segment never
   enters a blocked square's open interior, so two blocked squares touching only at a corner
   do not block it (this graph contains the no-corner-cutting one, hence its optimum is at
   most the MovingAI octile optimum);
2. greedy shortcut: from the current path point jump to the farthest later path point in
   exact line of sight, until the goal.

The result is a collision-free polyline, never longer than the A* path, never shorter than
the exact Euclidean optimum (:class:`prfplan.grid.exact.ExactReference`).
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from numba import njit

from prfplan.grid.exact import segment_visible

__all__ = ["AstarLosSolver", "astar_octile", "los_shortcut"]

SQRT2 = math.sqrt(2.0)


@njit(cache=True)
def _octile(i, j, gi, gj):
    dx = abs(i - gi)
    dy = abs(j - gj)
    return max(dx, dy) + (SQRT2 - 1.0) * min(dx, dy)


@njit(cache=True)
def _step(occ, ui, uj, di, dj):
    """Cost of the move from cell (ui, uj) by (di, dj), or -1 when it is not allowed."""
    h, w = occ.shape
    vi, vj = ui + di, uj + dj
    if vi < 0 or vj < 0 or vi >= w or vj >= h or occ[vj, vi]:
        return -1.0
    if di == 0 or dj == 0:
        return 1.0
    if not segment_visible(occ, float(ui), float(uj), float(vi), float(vj)):
        return -1.0
    return SQRT2


@njit(cache=True)
def _trace(parent, s, t, w):
    k = 1
    u = t
    while u != s:
        u = parent[u]
        k += 1
    out = np.empty((k, 2), np.int64)
    u = t
    for m in range(k - 1, -1, -1):
        out[m, 0] = u % w
        out[m, 1] = u // w
        u = parent[u]
    return out


@njit(cache=True)
def _astar(occ, si, sj, gi, gj):
    """Cells ``(K, 2)`` int (i, j) of an octile-optimal path, or ``(0, 2)`` if none."""
    h, w = occ.shape
    n = h * w
    g = np.full(n, np.inf)
    parent = np.full(n, -1, np.int64)
    closed = np.zeros(n, np.bool_)
    s, t = sj * w + si, gj * w + gi
    g[s] = 0.0
    heap = [(_octile(si, sj, gi, gj), s)]
    while len(heap):
        _f, u = heapq.heappop(heap)
        if closed[u]:
            continue
        closed[u] = True
        if u == t:
            return _trace(parent, s, t, w)
        ui, uj = u % w, u // w
        for d in range(9):
            di, dj = d % 3 - 1, d // 3 - 1
            step = _step(occ, ui, uj, di, dj) if d != 4 else -1.0
            if step < 0:
                continue
            v = (uj + dj) * w + ui + di
            nd = g[u] + step
            if not closed[v] and nd < g[v]:
                g[v] = nd
                parent[v] = u
                heapq.heappush(heap, (nd + _octile(ui + di, uj + dj, gi, gj), v))
    return np.zeros((0, 2), np.int64)


@njit(cache=True)
def _shortcut(occ, pts):
    """Indices of the greedy farthest-visible shortcut of polyline ``pts`` (float cells)."""
    n = pts.shape[0]
    keep = np.empty(n, np.int64)
    keep[0] = 0
    m = 1
    i = 0
    while i < n - 1:
        j = n - 1
        while j > i + 1 and not segment_visible(occ, pts[i, 0], pts[i, 1], pts[j, 0],
                                                pts[j, 1]):
            j -= 1
        keep[m] = j
        m += 1
        i = j
    return keep[:m].copy()


def astar_octile(occupied, start, goal) -> np.ndarray | None:
    """Octile-optimal 8-connected A* cells ``(K, 2)`` float (x, y), or ``None``."""
    occ = np.ascontiguousarray(np.asarray(occupied, dtype=bool))
    (si, sj), (gi, gj) = (int(start[0]), int(start[1])), (int(goal[0]), int(goal[1]))
    h, w = occ.shape
    for i, j in ((si, sj), (gi, gj)):
        if not (0 <= i < w and 0 <= j < h) or occ[j, i]:
            return None
    cells = _astar(occ, si, sj, gi, gj)
    return cells.astype(float) if len(cells) else None


def los_shortcut(occupied, points) -> np.ndarray:
    """Greedy exact line-of-sight shortcut of a collision-free polyline (cells)."""
    occ = np.ascontiguousarray(np.asarray(occupied, dtype=bool))
    pts = np.ascontiguousarray(np.asarray(points, dtype=float).reshape(-1, 2))
    if len(pts) < 3:
        return pts.copy()
    return pts[_shortcut(occ, pts)]


class AstarLosSolver:
    """Per-map solver: ``solver(start, goal) -> (K, 2)`` float points (cells) or ``None``;
    ``last_astar`` keeps the A* polyline before shortcutting."""

    def __init__(self, occupied) -> None:
        self.occ = np.ascontiguousarray(np.asarray(occupied, dtype=bool))
        self.last_astar: np.ndarray | None = None

    def __call__(self, start, goal):
        path = astar_octile(self.occ, start, goal)
        self.last_astar = path
        if path is None:
            return None
        return los_shortcut(self.occ, path)


_WARM = {"done": False}


def prepare_astar_los(occ, diagonal=None, **_):
    """Peer ``prepare``: JIT warm-up once, then a per-map :class:`AstarLosSolver`."""
    if not _WARM["done"]:
        warm = np.zeros((6, 6), bool)
        warm[2:4, 2:4] = True
        AstarLosSolver(warm)((0, 0), (5, 5))
        _WARM["done"] = True
    return AstarLosSolver(occ)
