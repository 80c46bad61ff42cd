"""Blocked diagonal edges for the multinomial (Up/Right/Diagonal) PRF.

``blocked_diag[j, i]`` is the diagonal edge ``(i, j) -> (i + 1, j + 1)``; shape ``(n, m)``,
indexed ``[row=j (y), col=i (x)]`` like every node/edge array (``docs/ARCHITECTURE.md``).
The engine side is :mod:`prfplan.engine.multinomial`.

Rule.  A diagonal edge is **blocked** iff either end node is a fault node, or its segment
collides under the project's collision rule: with clearance ``c`` (radius + margin, m) its
distance to an obstacle is ``< c``, or, for ``c == 0``, it meets an obstacle's open
interior.  Unlike an axis-aligned edge, a diagonal between two free nodes *can* collide:
it passes through the shared corner of the two other cells of its unit cell, so e.g. a
blocked square centred on ``(i + 1, j)`` is at distance 0 from it.

* :func:`blocked_diagonals` -- obstacles (circles, rectangles, polygons), exact distances
  via each obstacle's ``segment_distance`` / ``segment_meets_interior`` (the same
  windowed, Lipschitz-pruned test as OB-PRF's axis edges, with edge length
  ``cell * sqrt(2)``).  A :class:`~prfplan.grid.Grid` passed as the spec contributes its
  fault nodes and, if it has ``occupied``, the occupancy test below at ``grid.clearance``.
* :func:`blocked_frame_diagonals` -- the diagonals of a direction-pair frame's local lattice
  (local ``(a, b) -> (a + 1, b + 1)``, which is a grid anti-diagonal in the up/left and
  down/right frames), measured by a caller's segment-distance function (the planner passes
  its world's collision checker: grid stays below the curve package).
* :func:`blocked_diagonals_from_occupancy` -- occupancy ``occupied[y, x]`` whose blocked
  cells are the closed squares of side ``cell`` centred on their nodes (as in
  :mod:`prfplan.grid.inflate`).  Exact: in cell units the squared distance between the
  diagonal from ``(0, 0)`` to ``(1, 1)`` and the square centred at the integer offset
  ``(p, q)`` is a multiple of 1/4 (:func:`diagonal_square_d2`, exact in float64), so a
  diagonal is blocked iff some blocked cell at an offset with ``d2(p, q) < (c / cell)^2``
  exists -- a dilation of the occupancy by a small exact stencil.  For ``c == 0`` the
  segment meets a square's *interior* only for the squares of its own end nodes (it
  touches the other two corner squares in one point), so it is blocked iff an end node
  is blocked -- unless ``corner_touch=True``, which also blocks diagonals touching the
  squares of ``(i + 1, j)`` or ``(i, j + 1)`` (the usual "no corner cutting" rule).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from prfplan.errors import InputError, non_negative_metres, require
from prfplan.grid.frames import Frame
from prfplan.grid.lattice import Grid, Lattice
from prfplan.grid.obprf import _edge_hits, _geometry, _window, grid_from_obstacles
from prfplan.world.obstacles import select_obstacles

#: segment function(polyline (S, 2)) -> (S - 1,) per segment: distance (m) or bool
SegmentFunction = Callable[[np.ndarray], np.ndarray]

__all__ = [
    "SegmentFunction",
    "blocked_diagonals",
    "blocked_frame_diagonals",
    "blocked_diagonals_from_occupancy",
    "diagonal_square_d2",
    "diagonal_stencil",
]


# ------------------------------------------------------------------------ obstacles
def _diagonal_hits(obstacle, xs: np.ndarray, ys: np.ndarray, c: float, length: float):
    """``((j0, j1, i0, i1), hits)``: diagonals ``[j0:j1, i0:i1]`` hit by ``obstacle`` (or None)."""
    x0, y0, x1, y1 = obstacle.bounds
    i0, i1 = _window(xs, x0, x1, c)
    j0, j1 = _window(ys, y0, y1, c)
    # grow by one node: every diagonal that can be hit has both end nodes in the window
    i0, i1 = max(i0 - 1, 0), min(i1 + 1, len(xs))
    j0, j1 = max(j0 - 1, 0), min(j1 + 1, len(ys))
    if i1 - i0 < 2 or j1 - j0 < 2:
        return None
    X, Y = np.meshgrid(xs[i0:i1], ys[j0:j1])
    P = np.stack((X, Y), axis=-1)
    D = obstacle.distance(P.reshape(-1, 2)).reshape(X.shape)
    inside = D == 0
    if inside.any():
        inside[inside] = obstacle.contains(P[inside])
    hits = _edge_hits(obstacle, D[:-1, :-1].ravel(), D[1:, 1:].ravel(),
                      inside[:-1, :-1].ravel(), inside[1:, 1:].ravel(),
                      P[:-1, :-1].reshape(-1, 2), P[1:, 1:].reshape(-1, 2), c, length)
    return (j0, j1 - 1, i0, i1 - 1), hits.reshape(D.shape[0] - 1, D.shape[1] - 1)


def _end_faults(fault: np.ndarray) -> np.ndarray:
    return fault[:-1, :-1] | fault[1:, 1:]


def blocked_frame_diagonals(grid: Grid, frame: Frame, lattice: Lattice,
                            segment_distance: SegmentFunction, required: float,
                            meets_interior: SegmentFunction | None = None) -> np.ndarray:
    """``(n, m)`` bool of ``frame``'s local lattice: local diagonal ``(a, b) -> (a+1, b+1)``
    blocked.

    Blocked iff an end node is a fault of ``lattice`` (the frame's local lattice, possibly
    restricted by an objective), or the segment comes closer than ``required`` (m) to the
    geometry by ``segment_distance``, or -- for ``required == 0`` -- ``meets_interior``
    says it enters an obstacle's interior.  Both functions take one polyline holding every
    diagonal as a segment pair ``p0, q0, p1, q1, ...`` (world m) and answer per segment;
    only the even segments (the diagonals) are read.
    """
    m, n = frame.m, frame.n
    if m == 0 or n == 0:
        return np.zeros((n, m), bool)
    bb, aa = np.mgrid[0:n, 0:m]
    low = np.column_stack((aa.ravel(), bb.ravel()))
    p = grid.node_xy(frame.to_grid(low))
    q = grid.node_xy(frame.to_grid(low + 1))
    points = np.empty((2 * len(p), 2))
    points[0::2], points[1::2] = p, q
    blocked = np.asarray(segment_distance(points))[0::2] < required
    if required == 0 and meets_interior is not None:
        blocked |= np.asarray(meets_interior(points), bool)[0::2]
    return blocked.reshape(n, m) | _end_faults(lattice.fault)


def blocked_diagonals(grid_or_spec, obstacles, clearance=0.0, *, at_time: float | None = 0.0,
                      include_hidden: bool = False) -> np.ndarray:
    """``(n, m)`` bool: diagonal ``(i, j) -> (i+1, j+1)`` blocked by ``obstacles``.

    ``grid_or_spec``: a :class:`~prfplan.world.scenario.GridSpec`, a ``Scenario`` (its
    grid), ``(m, n, cell, origin)`` or a :class:`Grid` (whose fault nodes count, and whose
    ``occupied`` squares, if any, are tested at the grid's own ``clearance`` with
    :func:`blocked_diagonals_from_occupancy`).  ``clearance`` (m, or anything with a
    ``.clearance``) is the radius + margin for ``obstacles``; ``at_time`` /
    ``include_hidden`` select obstacles as in :func:`~prfplan.grid.grid_from_obstacles`.

    Blocked iff an end node is a fault (of the grid or of the obstacles at ``clearance``)
    or the segment's exact distance to an obstacle is ``< clearance`` (``clearance == 0``:
    the segment meets an obstacle's open interior).
    """
    m, n, cell, origin, base = _geometry(grid_or_spec)
    c = non_negative_metres(clearance, "clearance")
    spec = base if base is not None else (m, n, cell, origin)
    grid = grid_from_obstacles(spec, obstacles, c, at_time=at_time,
                               include_hidden=include_hidden)
    out = _end_faults(grid.fault)
    if m == 0 or n == 0:
        return out
    if base is not None and base.occupied is not None:
        out |= blocked_diagonals_from_occupancy(base.occupied, base.cell, base.clearance)
    xs = origin[0] + np.arange(m + 1, dtype=float) * cell
    ys = origin[1] + np.arange(n + 1, dtype=float) * cell
    length = cell * math.sqrt(2.0)
    for ob in select_obstacles(obstacles, at_time=at_time, include_hidden=include_hidden):
        res = _diagonal_hits(ob, xs, ys, c, length)
        if res is None:
            continue
        (j0, j1, i0, i1), hits = res
        out[j0:j1, i0:i1] |= hits
    return out


# ------------------------------------------------------------------------ occupancy
def _point_box_d2(x: float, y: float, p: float, q: float) -> float:
    dx = max(abs(x - p) - 0.5, 0.0)
    dy = max(abs(y - q) - 0.5, 0.0)
    return dx * dx + dy * dy


def diagonal_square_d2(p: int, q: int) -> float:
    """Exact squared distance (cells^2) between the diagonal segment ``(0,0)-(1,1)`` and the
    closed unit square centred at integer offset ``(p, q)``; a multiple of 1/4.

    0 iff they meet: ``max(0, p - 1/2, q - 1/2) <= min(1, p + 1/2, q + 1/2)``.  Otherwise
    the distance between two disjoint convex polygons is attained at a vertex of one of
    them: a segment end to the square, or a square corner to the segment (projection
    parameter ``t = (x + y) / 2`` clipped to ``[0, 1]``).
    """
    p, q = int(p), int(q)
    if max(0.0, p - 0.5, q - 0.5) <= min(1.0, p + 0.5, q + 0.5):
        return 0.0
    best = min(_point_box_d2(0.0, 0.0, p, q), _point_box_d2(1.0, 1.0, p, q))
    for sx in (-0.5, 0.5):
        for sy in (-0.5, 0.5):
            x, y = p + sx, q + sy
            t = min(max((x + y) / 2.0, 0.0), 1.0)
            best = min(best, (x - t) ** 2 + (y - t) ** 2)
    return best


def diagonal_stencil(cell: float, clearance: float, corner_touch: bool = False) -> np.ndarray:
    """Offsets ``(K, 2)`` int64 of ``(p, q)`` (x, y, in cells, relative to the diagonal's
    lower-left node) whose blocked square blocks the diagonal at ``clearance`` (m)."""
    cell_f = float(cell)
    require(math.isfinite(cell_f) and cell_f > 0, "cell", "a finite number > 0 (m)", cell)
    c = non_negative_metres(clearance, "clearance")
    if c == 0:
        offs = [(0, 0), (1, 1)] + ([(1, 0), (0, 1)] if corner_touch else [])
        return np.asarray(offs, dtype=np.int64)
    r = c / cell_f
    r2 = r * r
    if not math.isfinite(r2):
        raise InputError(f"clearance: expected clearance / cell to be finite, found {r}")
    R = int(math.ceil(r)) + 1
    offs = [(p, q) for q in range(-R, R + 2) for p in range(-R, R + 2)
            if diagonal_square_d2(p, q) < r2]
    return np.asarray(offs, dtype=np.int64).reshape(-1, 2)


def blocked_diagonals_from_occupancy(occupied, cell: float = 1.0, clearance: float = 0.0, *,
                                     fault=None, corner_touch: bool = False) -> np.ndarray:
    """``(H - 1, W - 1)`` bool blocked diagonals of an occupancy array ``occupied[y, x]``.

    Blocked cells are closed squares of side ``cell`` centred on their nodes (cells outside
    the array are free).  A diagonal is blocked iff its segment is closer than
    ``clearance`` (m) to a blocked square -- exact, see the module docstring -- or, for
    ``clearance == 0``, meets a square's interior (= an end node's own cell is blocked;
    ``corner_touch=True`` also blocks a diagonal touching the two other cells' squares).
    ``fault`` (optional ``(H, W)`` bool, e.g. ``Grid.fault``) adds the end-node rule for
    extra fault nodes (the exact :func:`~prfplan.grid.inflate` faults are implied).
    """
    occ = np.asarray(occupied)
    if occ.ndim != 2 or occ.shape[0] < 1 or occ.shape[1] < 1:
        raise InputError(f"occupied: expected a non-empty 2-D array [y, x], found shape "
                         f"{occ.shape}")
    occ = occ.astype(bool)
    h, w = occ.shape
    offs = diagonal_stencil(cell, clearance, corner_touch)
    out = np.zeros((h - 1, w - 1), bool)
    if out.size and occ.any() and offs.size:
        pad = int(np.abs(offs).max()) + 1
        big = np.zeros((h + 2 * pad, w + 2 * pad), bool)
        big[pad:pad + h, pad:pad + w] = occ
        for p, q in offs.tolist():
            out |= big[pad + q:pad + q + h - 1, pad + p:pad + p + w - 1]
    if fault is not None:
        f = np.asarray(fault, dtype=bool)
        if f.shape != occ.shape:
            raise InputError(f"fault: expected shape {occ.shape} (rows=y, cols=x), found "
                             f"{f.shape}")
        out |= _end_faults(f)
    return out

