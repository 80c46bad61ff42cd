"""Compiled helpers of ``legs="optimal"`` (:mod:`prfplan.planner.optimal`): corridors
around node segments, monotone reachability inside a corridor, and the snapping of the
exact path's vertices to nodes.

A corridor is given as ``segments`` ``(K, 4)`` int64 rows ``(pi, pj, qi, qj)`` (grid
nodes ``p -> q``) and a half-width ``width`` (cells): node ``(i, j)`` is inside when its
distance to one of the segments is at most ``width``.  The distance is computed with the
same floating-point operations, in the same order, as the numpy formula it replaces
(projection parameter clipped to ``[0, 1]``, then ``hypot`` of the offset), so a node on
the boundary is in or out exactly as before.  No grid copy is made: the tests read the
grid's own arrays and the corridor together.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from prfplan.grid.route import in_corridor, near_segment, sweep_row

__all__ = ["corridor_faults", "corridor_legs", "corridor_reach", "hop_widths", "merge_hops",
           "segment_array", "snap_hops", "snap_walk"]


def segment_array(segments) -> np.ndarray:
    """Node segments ``((p, q), ...)`` as a ``(K, 4)`` int64 array of ``(pi, pj, qi, qj)``."""
    return np.array([(p[0], p[1], q[0], q[1]) for p, q in segments], np.int64).reshape(-1, 4)


@njit(cache=True, nogil=True)
def corridor_faults(fault, segments, width):  # pragma: no cover - compiled
    """``fault | ~corridor`` (bool ``(H, W)``, a new array): the node faults ``fault`` with
    every node farther than ``width`` cells from all the node ``segments`` (``(K, 4)``
    rows ``(pi, pj, qi, qj)``) made a fault, in one pass over the corridor's boxes."""
    out = np.ones(fault.shape, np.bool_)
    _clear_corridor(fault, segments, width, out)
    return out


@njit(cache=True, nogil=True)
def _clear_corridor(fault, segments, width, out):  # pragma: no cover - compiled
    """Clear in ``out`` (bool ``(H, W)``) the free nodes of ``fault`` within ``width``
    cells of one of the node ``segments``, in one pass over the corridor's boxes."""
    h, w = fault.shape
    pad = int(math.ceil(width))
    for k in range(segments.shape[0]):
        pi, pj, qi, qj = segments[k, 0], segments[k, 1], segments[k, 2], segments[k, 3]
        i0, i1 = max(0, min(pi, qi) - pad), min(w - 1, max(pi, qi) + pad)
        j0, j1 = max(0, min(pj, qj) - pad), min(h - 1, max(pj, qj) + pad)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                if out[j, i] and not fault[j, i] and near_segment(i, j, pi, pj, qi, qj, width):
                    out[j, i] = False


@njit(cache=True, nogil=True)
def _reach_box(fault, br, bu, si, sj, gi, gj, segments, width):  # pragma: no cover - compiled
    """Monotone reachability from ``(si, sj)`` towards ``(gi, gj)`` over free nodes of the
    corridor (``width < 0``: no corridor) and open edges: whether the goal is reached
    (the rows of :func:`prfplan.grid.route.sweep_row`, two kept at a time)."""
    sx = 1 if gi >= si else -1
    sy = 1 if gj >= sj else -1
    na, nb = abs(gi - si), abs(gj - sj)
    pad = int(math.ceil(width)) if width >= 0 else 0
    if fault[sj, si] or fault[gj, gi]:
        return False
    if width >= 0 and not (in_corridor(si, sj, segments, pad, width)
                           and in_corridor(gi, gj, segments, pad, width)):
        return False
    prev = np.zeros(na + 1, np.bool_)
    row = np.zeros(na + 1, np.bool_)
    lo_prev = 0
    hi_prev = -1
    for b in range(nb + 1):
        lo, hi = sweep_row(fault, br, bu, si, sj, sx, sy, na, b, prev, row, lo_prev,
                           hi_prev, segments, pad, width)
        if lo < 0:
            return False
        lo_prev = lo
        hi_prev = hi
        prev, row = row, prev
    return bool(prev[na])


@njit(cache=True, nogil=True)
def corridor_reach(fault, br, bu, si, sj, gi, gj, segments, width):  # pragma: no cover
    """Whether a monotone path joins ``(si, sj)`` and ``(gi, gj)`` over free nodes inside
    the corridor ``segments`` / ``width`` and open edges (the grid's ``fault``,
    ``blocked_right``, ``blocked_up``); the same answer as
    :func:`~prfplan.grid.route.monotone_path_exists` on the grid with the nodes outside
    the corridor made faults."""
    return _reach_box(fault, br, bu, si, sj, gi, gj, segments, float(width))


@njit(cache=True, nogil=True)
def _unit(x, y):  # pragma: no cover - compiled
    norm = math.hypot(x, y)
    if norm > 1e-12:
        return x / norm, y / norm
    return 0.0, 0.0


@njit(cache=True, nogil=True)
def _candidates(fault, px, py, cx, cy, nx, ny, out):  # pragma: no cover - compiled
    """:func:`prfplan.planner.optimal.snap_candidates` of corner ``(cx, cy)`` (cell
    coordinates) into ``out`` ``(9, 2)`` (up to 3 x 3 nodes when a coordinate ends in
    .5), best first; returns how many."""
    ax, ay = _unit(cx - px, cy - py)
    bx, by = _unit(nx - cx, ny - cy)
    ux, uy = _unit(ax - bx, ay - by)
    tx, ty = cx + 0.5 * ux, cy + 0.5 * uy
    h, w = fault.shape
    dist = np.empty(9)
    count = 0
    for j in range(max(0, math.ceil(cy - 1.5)), min(h - 1, math.floor(cy + 0.5)) + 1):
        for i in range(max(0, math.ceil(cx - 1.5)), min(w - 1, math.floor(cx + 0.5)) + 1):
            if fault[j, i]:
                continue
            d = math.hypot(i + 0.5 - tx, j + 0.5 - ty)
            k = count  # insertion keeps equal distances in scan order (a stable sort)
            while k > 0 and dist[k - 1] > d:
                dist[k] = dist[k - 1]
                out[k, 0], out[k, 1] = out[k - 1, 0], out[k - 1, 1]
                k -= 1
            dist[k] = d
            out[k, 0], out[k, 1] = i, j
            count += 1
    return count


@njit(cache=True, nogil=True)
def snap_walk(fault, br, bu, cells, si, sj, gi, gj):  # pragma: no cover - compiled
    """The snapped nodes ``(K, 2)`` int64 of the exact path's vertices ``cells`` ``(V, 2)``
    (cell coordinates, ends included): ``start``, each interior vertex's best
    snap candidate that a monotone path joins to the previous node (the best one when
    none does), repeats dropped, ``goal``; ``(0, 2)`` when a vertex has no free node
    around it."""
    nodes = np.empty((cells.shape[0] + 1, 2), np.int64)
    nodes[0, 0], nodes[0, 1] = si, sj
    count = 1
    found = np.empty((9, 2), np.int64)
    empty = np.empty((0, 4), np.int64)
    for k in range(1, cells.shape[0] - 1):
        n = _candidates(fault, cells[k - 1, 0], cells[k - 1, 1], cells[k, 0], cells[k, 1],
                        cells[k + 1, 0], cells[k + 1, 1], found)
        if n == 0:
            return nodes[:0]
        li, lj = nodes[count - 1, 0], nodes[count - 1, 1]
        pick = 0
        for c in range(n):
            if _reach_box(fault, br, bu, li, lj, found[c, 0], found[c, 1], empty, -1.0):
                pick = c
                break
        if found[pick, 0] != li or found[pick, 1] != lj:
            nodes[count, 0], nodes[count, 1] = found[pick, 0], found[pick, 1]
            count += 1
    if count > 1 and nodes[count - 1, 0] == gi and nodes[count - 1, 1] == gj:
        count -= 1
    nodes[count, 0], nodes[count, 1] = gi, gj
    return nodes[:count + 1].copy()


@njit(cache=True, nogil=True)
def hop_widths(fault, br, bu, nodes, widths):  # pragma: no cover - compiled
    """Per consecutive pair of ``nodes`` ``(N, 2)``: the first of ``widths`` (cells,
    ascending) whose corridor around the pair's segment holds a monotone path between
    them, ``-1.0`` when none does."""
    out = np.full(max(nodes.shape[0] - 1, 0), -1.0)
    segment = np.empty((1, 4), np.int64)
    for k in range(nodes.shape[0] - 1):
        segment[0, 0], segment[0, 1] = nodes[k, 0], nodes[k, 1]
        segment[0, 2], segment[0, 3] = nodes[k + 1, 0], nodes[k + 1, 1]
        for width in widths:
            if _reach_box(fault, br, bu, nodes[k, 0], nodes[k, 1], nodes[k + 1, 0],
                          nodes[k + 1, 1], segment, width):
                out[k] = width
                break
    return out


@njit(cache=True, nogil=True)
def merge_hops(fault, br, bu, segments, widths):  # pragma: no cover - compiled
    """Greedy merging of consecutive hops (``segments`` ``(H, 4)`` rows ``p -> q``, each
    hop's end the next one's start; ``widths`` ``(H,)`` cells, ``< 0``: a full-grid hop,
    never merged): a hop joins the current group while a monotone path joins the group's
    start to its end inside the union of their corridors at the larger width.  Returns
    ``(first hop, last hop, width)`` per group ``(G, 3)`` float64."""
    count = segments.shape[0]
    groups = np.empty((count, 3))
    g = 0
    first = 0
    width = widths[0] if count else -1.0
    for k in range(1, count):
        if width >= 0 and widths[k] >= 0:
            wider = max(width, widths[k])
            if _reach_box(fault, br, bu, segments[first, 0], segments[first, 1],
                          segments[k, 2], segments[k, 3], segments[first:k + 1], wider):
                width = wider
                continue
        groups[g, 0], groups[g, 1], groups[g, 2] = first, k - 1, width
        g += 1
        first = k
        width = widths[k]
    if count:
        groups[g, 0], groups[g, 1], groups[g, 2] = first, count - 1, width
        g += 1
    return groups[:g].copy()


@njit(cache=True, nogil=True)
def snap_hops(fault, br, bu, points, ox, oy, cell, si, sj, gi, gj,
              widths):  # pragma: no cover - compiled
    """:func:`snap_walk` of the exact path's vertices ``points`` ``(V, 2)`` (world m; a
    grid of ``cell`` m with node ``(0, 0)`` at ``(ox, oy)``: cell coordinates
    ``(p - o) / cell + 0.5``, as numpy computes them), then :func:`hop_widths` of the
    snapped nodes: ``(segments (H, 4) int64 rows (pi, pj, qi, qj), widths (H,), all
    found)`` (``all found``: no width is ``-1``; ``H = 0``: a vertex without a free
    node around it)."""
    cells = np.empty((points.shape[0], 2))
    for k in range(points.shape[0]):
        cells[k, 0] = (points[k, 0] - ox) / cell + 0.5
        cells[k, 1] = (points[k, 1] - oy) / cell + 0.5
    nodes = snap_walk(fault, br, bu, cells, si, sj, gi, gj)
    hops = max(nodes.shape[0] - 1, 0)
    segments = np.empty((hops, 4), np.int64)
    for k in range(hops):
        segments[k, 0], segments[k, 1] = nodes[k, 0], nodes[k, 1]
        segments[k, 2], segments[k, 3] = nodes[k + 1, 0], nodes[k + 1, 1]
    found = hop_widths(fault, br, bu, nodes, widths)
    return segments, found, bool(np.all(found >= 0))


@njit(cache=True, nogil=True)
def corridor_legs(fault, br, bu, segments, widths):  # pragma: no cover - compiled
    """:func:`merge_hops` of the hops ``segments`` / ``widths``, and each group's
    :func:`corridor_faults` (around its hops, at its width): ``(groups (G, 3), faults
    (G, H, W) bool)``; a full-grid group's (width ``< 0``) faults are all True (unused)."""
    groups = merge_hops(fault, br, bu, segments, widths)
    h, w = fault.shape
    faults = np.ones((groups.shape[0], h, w), np.bool_)
    for g in range(groups.shape[0]):
        width = groups[g, 2]
        if width >= 0:
            first, last = int(groups[g, 0]), int(groups[g, 1])
            _clear_corridor(fault, segments[first:last + 1], width, faults[g])
    return groups, faults
