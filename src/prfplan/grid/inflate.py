"""Growing occupancy by the robot's clearance (radius + margin): fault nodes, blocked edges.

Geometry (``docs/ARCHITECTURE.md``): node ``(i, j)`` sits at ``origin + (i, j) * cell``; a
blocked cell is the closed square of side ``cell`` centred on its node.  With clearance
``c`` (m), a node is a **fault** iff the robot disc of radius ``c`` around it meets a blocked
square, i.e. iff its distance to the nearest blocked square is ``< c``; for ``c == 0`` iff it
lies in a square's interior, which for a node means its own cell is blocked.

Exact rule.  In cell units, the node offset from a blocked cell's centre is an integer
vector ``(k, l)`` and its squared distance to that square is exactly

    f(k, l) = g(k) + g(l),   g(k) = max(|k| - 1/2, 0)^2        (a quarter-integer)

— *not* ``(sqrt(k^2 + l^2) - 1/2)^2``: the nearest point of a square is a corner or an edge
point, and the centre distance only brackets it, ``d_centre - cell*sqrt(2)/2 <= d_square <=
d_centre - cell/2``.  A node is a fault iff ``min f < (c / cell)^2``; ``f`` is exact in
float64, so the only rounding is in ``(c / cell)^2`` (an exact tie ``d_square == c`` may go
either way by one ulp).  The result is exact, hence never marks a colliding node free.

Algorithms (same answer, tested against each other and a shapely brute force):

* ``"scan"`` (default, numba-compiled; ``"numpy"`` is the vectorised numpy twin): since
  ``g`` is non-decreasing in ``|k|``, ``min_k g(k)`` over a row is ``g`` of the horizontal
  distance ``t`` to the row's nearest blocked cell (one pass per row); then a node is a fault
  iff some row offset ``dy`` has ``t[y + dy, x] <= K(dy)``, ``K(dy)`` the largest ``t`` with
  ``g(t) + g(dy) < r^2``.  Cost ``O(H * W * (2r + 2))`` with ``r = c / cell``.
* ``"edt"``: :func:`scipy.ndimage.distance_transform_edt` on a half-cell lattice.  The nearest
  point of a square to a node is the node clamped to the square, whose coordinates are
  integers or half-integers; so mark every half-cell lattice point covered by a blocked
  (closed) square and the Euclidean distance transform at the node points is *exactly* the
  distance to the union of squares.  Slower (4x the pixels), kept as an independent check
  and for :func:`square_distance`.

Edges.  For an axis-aligned edge between neighbouring nodes the distance to any blocked
square is minimised at an endpoint: along the edge, the offset perpendicular to it is
constant and the offset along it (a gap between an interval ``[p, p+1]`` and a square's
``[q - 1/2, q + 1/2]`` with ``q`` an integer, never strictly between ``p`` and ``p + 1``)
is smallest at the end nearest ``q``.  For ``c == 0`` an edge meets a square's interior only
through an endpoint's own cell.  Hence **an axis-aligned edge between two free nodes of an
exactly (or conservatively) inflated grid never clips a grown square**;
:func:`blocked_edges_from_clearance` returns all-False arrays for such a fault array and is
tested against a shapely brute force.  (Diagonal moves would need their own check.)
"""

from __future__ import annotations

import math

import numba
import numpy as np

from prfplan.errors import InputError, require
from prfplan.grid.lattice import Grid

__all__ = [
    "INFLATE_METHODS",
    "blocked_edges_from_clearance",
    "grid_from_occupancy_map",
    "inflate",
    "square_distance",
]

INFLATE_METHODS = ("auto", "scan", "numba", "numpy", "edt")
_BIG = 1 << 40


# ------------------------------------------------------------------------------- helpers
def _occupancy(occupied) -> np.ndarray:
    occ = np.asarray(occupied)
    if occ.ndim != 2 or occ.shape[0] < 1 or occ.shape[1] < 1:
        raise InputError(
            f"occupied: expected a non-empty 2-D array [y, x], found shape {occ.shape}"
        )
    return np.ascontiguousarray(occ, dtype=bool)


def _check(cell, clearance) -> tuple[float, float]:
    cell_f = float(cell)
    require(math.isfinite(cell_f) and cell_f > 0, "cell", "a finite number > 0 (m)", cell)
    c = float(clearance)
    require(math.isfinite(c) and c >= 0, "clearance", "a finite number >= 0 (m)", clearance)
    return cell_f, c


def _g(k: int) -> float:
    """Squared distance (cells^2) along one axis from offset ``k`` to a unit square."""
    a = abs(k) - 0.5
    return a * a if a > 0 else 0.0


def _row_limits(r2: float) -> np.ndarray:
    """``K[dy]`` = largest horizontal distance ``t`` with ``g(t) + g(dy) < r2``, for
    ``dy = 0 .. R`` (empty if ``r2 == 0``)."""
    limits = []
    dy = 0
    while _g(dy) < r2:
        gy = _g(dy)
        t = max(0, int(math.floor(0.5 + math.sqrt(max(r2 - gy, 0.0)))))
        while t > 0 and not _g(t) + gy < r2:
            t -= 1
        while _g(t + 1) + gy < r2:
            t += 1
        limits.append(t)
        dy += 1
    return np.asarray(limits, dtype=np.int64)


def _row_distance_numpy(occ: np.ndarray) -> np.ndarray:
    """``t[y, x]`` = |x - nearest blocked x in row y| (``_BIG``-ish if the row is free)."""
    w = occ.shape[1]
    idx = np.arange(w, dtype=np.int64)
    left = np.where(occ, idx, -_BIG)
    np.maximum.accumulate(left, axis=1, out=left)
    right = np.where(occ, idx, _BIG)[:, ::-1]
    right = np.minimum.accumulate(right, axis=1)[:, ::-1]
    return np.minimum(idx - left, right - idx)


def _scan_numpy(occ: np.ndarray, limits: np.ndarray) -> np.ndarray:
    h = occ.shape[0]
    out = occ.copy()
    if limits.size == 0 or not occ.any():
        return out
    t = _row_distance_numpy(occ)
    for dy, k in enumerate(limits.tolist()):
        near = t <= k
        if dy == 0:
            out |= near
            continue
        if dy >= h:
            break
        out[: h - dy] |= near[dy:]
        out[dy:] |= near[: h - dy]
    return out


@numba.njit(cache=True, nogil=True)
def _row_transform(occ, cap, t, has):  # pragma: no cover - compiled
    """``t[y, x]``: cells to the nearest blocked cell in row ``y`` (capped at ``cap``);
    ``has[y]``: row ``y`` has a blocked cell."""
    h, w = occ.shape
    for y in range(h):
        d = cap
        for x in range(w):  # distance to the nearest blocked cell on the left
            d = 0 if occ[y, x] else min(d + 1, cap)
            t[y, x] = d
        d = cap
        for x in range(w - 1, -1, -1):  # ... and on the right
            d = 0 if occ[y, x] else min(d + 1, cap)
            t[y, x] = min(t[y, x], d)
            has[y] |= d == 0


@numba.njit(cache=True, nogil=True)
def _scan_kernel(occ, limits, out):  # pragma: no cover - compiled
    h, w = occ.shape
    t = np.empty((h, w), np.int32)
    has = np.zeros(h, np.bool_)
    _row_transform(occ, limits[0] + 1, t, has)  # any t > limits[0] (the largest) is "far"
    R = limits.shape[0] - 1
    for y in range(h):
        for x in range(w):
            out[y, x] = occ[y, x]
        for dy in range(-R, R + 1):
            yy = y + dy
            if yy < 0 or yy >= h or not has[yy]:
                continue
            k = limits[abs(dy)]
            for x in range(w):
                out[y, x] |= t[yy, x] <= k
    return out


def _scan_numba(occ: np.ndarray, limits: np.ndarray) -> np.ndarray:
    out = np.empty_like(occ)
    if limits.size == 0:
        out[...] = occ
        return out
    return _scan_kernel(occ, limits, out)


def _half_cell_cover(occ: np.ndarray) -> np.ndarray:
    """Half-cell lattice ``(2H + 1, 2W + 1)``: point ``(2y + 1, 2x + 1)`` is node ``(x, y)``;
    True where a closed blocked square covers the point."""
    h, w = occ.shape
    fine = np.zeros((2 * h + 1, 2 * w + 1), bool)
    fine[1::2, 1::2] = occ
    grown = fine.copy()
    grown[1:] |= fine[:-1]
    grown[:-1] |= fine[1:]
    cover = grown.copy()
    cover[:, 1:] |= grown[:, :-1]
    cover[:, :-1] |= grown[:, 1:]
    return cover


def _square_distance2_cells(occ: np.ndarray) -> np.ndarray:
    """Exact squared distance (cells^2, quarter-integers) from each node to the nearest
    blocked square via the EDT on the half-cell lattice; ``inf`` if nothing is blocked."""
    from scipy.ndimage import distance_transform_edt  # heavy (~0.2 s): only when used

    if not occ.any():
        return np.full(occ.shape, np.inf)
    d = distance_transform_edt(~_half_cell_cover(occ))[1::2, 1::2]
    return np.rint(d * d) / 4.0  # d^2 is an integer in half-cell units


# ---------------------------------------------------------------------------------- API
def inflate(
    occupied, cell: float = 1.0, clearance: float = 0.0, *, method: str = "auto"
) -> np.ndarray:
    """Fault nodes ``[y, x]`` (bool) of an occupancy array grown by ``clearance`` metres.

    ``occupied[y, x]``: True where the cell (the square of side ``cell`` centred on node
    ``(x, y)``) is blocked; cells outside the array are free.  A node is a fault iff its
    distance to the nearest blocked square is ``< clearance`` (or, for ``clearance == 0``,
    its own cell is blocked).  Exact (see the module docstring).  ``method``: ``"auto"`` /
    ``"scan"`` (= ``"numba"``), ``"numba"``, ``"numpy"``, ``"edt"``.
    """
    occ = _occupancy(occupied)
    cell_f, c = _check(cell, clearance)
    require(method in INFLATE_METHODS, "method", "one of " + ", ".join(INFLATE_METHODS), method)
    r = c / cell_f
    r2 = r * r
    if not math.isfinite(r2):
        raise InputError(f"clearance: expected clearance / cell to be finite, found {r}")
    if method == "edt":
        return occ | (_square_distance2_cells(occ) < r2)
    limits = _row_limits(r2) if r2 > 0 else np.zeros(0, np.int64)
    if method in ("auto", "scan", "numba"):
        return _scan_numba(occ, limits)
    return _scan_numpy(occ, limits)


def square_distance(occupied, cell: float = 1.0) -> np.ndarray:
    """Exact Euclidean distance (m) ``[y, x]`` from each node to the nearest blocked square
    (0 on blocked cells, ``inf`` when nothing is blocked)."""
    occ = _occupancy(occupied)
    cell_f, _ = _check(cell, 0.0)
    return np.sqrt(_square_distance2_cells(occ)) * cell_f


def blocked_edges_from_clearance(
    occupied,
    cell: float = 1.0,
    clearance: float = 0.0,
    fault=None,
    *,
    include_fault_endpoints: bool = False,
    method: str = "auto",
) -> tuple[np.ndarray, np.ndarray]:
    """``(blocked_right (H, W-1), blocked_up (H-1, W))`` for the axis-aligned grid edges.

    An edge is *in collision* iff its segment comes closer than ``clearance`` to a blocked
    square (or, for 0, meets a square's interior); by the endpoint lemma (module docstring)
    that is iff an endpoint is in collision.  Returned are the edges in collision whose
    endpoints are both free in ``fault`` (default: the exact :func:`inflate`, which makes
    both arrays all False); ``include_fault_endpoints=True`` returns every edge in collision.
    """
    occ = _occupancy(occupied)
    exact = inflate(occ, cell, clearance, method=method)
    if include_fault_endpoints:
        return _edges(exact, None)
    f = exact if fault is None else np.asarray(fault, dtype=bool)
    if f.shape != occ.shape:
        raise InputError(f"fault: expected shape {occ.shape} (rows=y, cols=x), found {f.shape}")
    return _edges(exact, f)


def _edges(exact: np.ndarray, fault: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Edges in collision (an endpoint in collision, by the lemma), minus those with an
    endpoint marked in ``fault`` (when given)."""
    right = exact[:, :-1] | exact[:, 1:]
    up = exact[:-1, :] | exact[1:, :]
    if fault is not None:
        right &= ~(fault[:, :-1] | fault[:, 1:])
        up &= ~(fault[:-1, :] | fault[1:, :])
    return right, up


def grid_from_occupancy_map(omap, clearance: float = 0.0, *, method: str = "auto") -> Grid:
    """A :class:`Grid` from an :class:`prfplan.world.maps.OccupancyMap` (or anything with
    ``blocked`` [y, x], ``resolution`` and ``origin`` = centre of cell (0, 0)).

    Nodes are cell centres (``m = width - 1``, ``n = height - 1``, ``cell = resolution``);
    ``occupied`` = the map's blocked cells (occupied, plus unknown if the map says so),
    ``fault`` = those grown by ``clearance`` (m), edges from
    :func:`blocked_edges_from_clearance`, ``clearance`` recorded.
    """
    blocked = np.asarray(omap.blocked, dtype=bool)
    cell = float(omap.resolution)
    fault = inflate(blocked, cell, clearance, method=method)
    right, up = _edges(fault, fault)  # exact faults: all False (endpoint lemma)
    h, w = blocked.shape
    return Grid(
        m=w - 1,
        n=h - 1,
        cell=cell,
        origin=tuple(omap.origin),
        fault=fault,
        blocked_right=right,
        blocked_up=up,
        occupied=blocked,
        clearance=float(clearance),
    )
