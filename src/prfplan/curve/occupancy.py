"""Exact, fast collision checks of polylines against the blocked squares of a big occupancy grid.

:class:`OccupancyChecker` has the same :meth:`~OccupancyChecker.check` interface and
semantics as :class:`prfplan.curve.collision.GeometryChecker` (and returns the same
:class:`~prfplan.curve.collision.CollisionReport`), but never builds geometry: it reads
the occupancy array directly, so a 2000 x 2000 map with 20 % random blocked cells is
ready in milliseconds instead of millions of shapely rectangles.

Geometry (ARCHITECTURE conventions)
    ``occupied[j, i]`` (rows = y, row 0 lowest) marks node ``(i, j)`` at
    ``origin + (i * cell, j * cell)`` as blocked; the blocked region ``U`` is the union of
    the closed squares ``[x_i - cell/2, x_i + cell/2] x [y_j - cell/2, y_j + cell/2]``
    (bounds computed as ``origin + (i -/+ 0.5) * cell``, bit-identical to
    :func:`prfplan.curve.collision.obstacles_from_occupancy`).

Distances and the horizon
    Every reported distance is ``min(true distance to U, horizon)``: exact (up to
    floating-point rounding, ~1e-15 relative) whenever the true distance is below
    ``horizon`` and clamped to exactly ``horizon`` otherwise -- so it is always a lower
    bound, i.e. conservative.  ``horizon`` defaults to ``5 * cell``.  :meth:`check` never
    uses less than ``required + max(deviation) + cell``, so its verdicts (``ok``,
    ``violations``, ``first_violation_index``) are always exact whatever horizon was
    chosen.  A map without any blocked cell (and ``outside_blocked=False``) reports
    ``inf`` everywhere, like ``GeometryChecker`` without obstacles.

Collision rule
    A segment is in collision iff ``distance - deviation < required``; when
    ``required == 0`` also iff it meets the *interior of the union* ``U``.  Touching a
    square (an edge or a corner) is not interior, so a segment squeezing through the
    common corner of two diagonal blocked cells is free; but the seam between two
    adjacent blocked cells is interior (a wall is not hollow).  ``GeometryChecker`` tests the
    interiors of its merged rectangles instead, which differs only on such seams that
    its merging leaves between two rectangles (e.g. inside an L-shaped block).

Outside the map
    By default everything outside the grid is free (distances are still measured to the
    squares at the map's rim).  With ``outside_blocked=True`` the closed complement of
    the open map rectangle ``R = (x_0 - cell/2, x_m + cell/2) x (y_0 - cell/2, y_n + cell/2)``
    is blocked too: a segment reaching ``R``'s boundary has distance 0, one with an end
    strictly outside meets the interior, and the rim of ``R`` along a blocked border
    cell is a seam (interior) while along a free border cell it is only touching.

Method (numba, ``cache=True``)
    Each segment is cut into chunks spanning at most two cells along its major axis
    (only the part within ``horizon`` of the map is searched).  Around each chunk's
    bounding box the cells are visited ring by ring (ring ``k`` lies at least
    ``(k - 1) * cell`` away), stopping as soon as that bound reaches the best distance
    found or the horizon; a summed-area table of the occupancy skips empty strips of a
    ring in O(1), so free areas and large horizons stay cheap.  Segment-to-square
    distances are exact: 0 if the segment meets the closed square (separating-axis
    test: the two axes and the segment's normal, with orientation signs of the
    corners), otherwise the least of the end-point-to-square and corner-to-segment
    distances.  The interior test checks the open interiors of every blocked cell, of
    every pair of adjacent blocked cells and of every 2 x 2 block of blocked cells near
    the segment -- their union is exactly the interior of ``U``.

Cost (``python -m prfplan.curve.occupancy``, 2-core machine, one thread, after JIT):
construction (copy of the occupancy + its summed-area table) ~0.6 ms for 1000 x 1000 and
~3.5 ms for 2000 x 2000 (no copy when given a Grid's frozen array); ``check`` of 10 000
segments of 0.01-0.05 cells, horizon 5 cells, 20 % random blocked: ~2.8 ms (either
``required == 0`` or > 0).  An EDT prefilter (``scipy.ndimage.distance_transform_edt``)
was not used: it alone costs ~120 ms on 1000 x 1000, and the ring search already stops
after one ring on such maps.
"""

from __future__ import annotations

import math
import time

import numba
import numpy as np

from prfplan.curve.collision import (
    CollisionReport,
    build_report,
    segment_deviations,
    segment_ends,
)
from prfplan.errors import InputError, non_negative_metres
from prfplan.grid.lattice import Grid
from prfplan.world.obstacles import as_points

__all__ = ["DEFAULT_HORIZON_CELLS", "OccupancyChecker"]

#: Default ``horizon`` in cells.
DEFAULT_HORIZON_CELLS = 5.0

_TOL = 1e-6  # (fraction of a cell) slack for ring lower bounds and the interior pass


# --------------------------------------------------------------------------- kernels


@numba.njit(cache=True, nogil=True)
def _summed_area(occ):  # pragma: no cover - compiled
    rows, cols = occ.shape
    sat = np.zeros((rows + 1, cols + 1), np.int32)
    for j in range(rows):
        run = 0
        for i in range(cols):
            if occ[j, i]:
                run += 1
            sat[j + 1, i + 1] = sat[j, i + 1] + run
    return sat


@numba.njit(cache=True, nogil=True)
def _point_seg(px, py, ax, ay, ex, ey):  # pragma: no cover - compiled
    dd = ex * ex + ey * ey
    if dd == 0.0:
        return math.hypot(px - ax, py - ay)
    t = ((px - ax) * ex + (py - ay) * ey) / dd
    if t < 0.0:
        t = 0.0
    elif t > 1.0:
        t = 1.0
    return math.hypot(px - (ax + t * ex), py - (ay + t * ey))


@numba.njit(cache=True, nogil=True)
def _point_box(px, py, x0, y0, x1, y1):  # pragma: no cover - compiled
    dx = max(x0 - px, 0.0, px - x1)
    dy = max(y0 - py, 0.0, py - y1)
    return math.hypot(dx, dy)


@numba.njit(cache=True, nogil=True)
def _meets_closed(ax, ay, bx, by, x0, y0, x1, y1):  # pragma: no cover - compiled
    """Separating-axis test: does the closed segment meet the closed box?"""
    if max(ax, bx) < x0 or min(ax, bx) > x1 or max(ay, by) < y0 or min(ay, by) > y1:
        return False
    ex = bx - ax
    ey = by - ay
    if ex == 0.0 and ey == 0.0:
        return True
    o1 = ex * (y0 - ay) - ey * (x0 - ax)
    o2 = ex * (y0 - ay) - ey * (x1 - ax)
    o3 = ex * (y1 - ay) - ey * (x0 - ax)
    o4 = ex * (y1 - ay) - ey * (x1 - ax)
    if o1 > 0.0 and o2 > 0.0 and o3 > 0.0 and o4 > 0.0:
        return False
    if o1 < 0.0 and o2 < 0.0 and o3 < 0.0 and o4 < 0.0:
        return False
    return True


@numba.njit(cache=True, nogil=True)
def _meets_open(ax, ay, bx, by, x0, y0, x1, y1):  # pragma: no cover - compiled
    """Separating-axis test: does the closed segment meet the open box?"""
    if max(ax, bx) <= x0 or min(ax, bx) >= x1 or max(ay, by) <= y0 or min(ay, by) >= y1:
        return False
    ex = bx - ax
    ey = by - ay
    if ex == 0.0 and ey == 0.0:
        return True
    o1 = ex * (y0 - ay) - ey * (x0 - ax)
    o2 = ex * (y0 - ay) - ey * (x1 - ax)
    o3 = ex * (y1 - ay) - ey * (x0 - ax)
    o4 = ex * (y1 - ay) - ey * (x1 - ax)
    if o1 >= 0.0 and o2 >= 0.0 and o3 >= 0.0 and o4 >= 0.0:
        return False
    if o1 <= 0.0 and o2 <= 0.0 and o3 <= 0.0 and o4 <= 0.0:
        return False
    return True


@numba.njit(cache=True, nogil=True)
def _seg_box(ax, ay, bx, by, x0, y0, x1, y1):  # pragma: no cover - compiled
    """Exact distance between the closed segment and the closed box."""
    if _meets_closed(ax, ay, bx, by, x0, y0, x1, y1):
        return 0.0
    ex = bx - ax
    ey = by - ay
    d = min(_point_box(ax, ay, x0, y0, x1, y1), _point_box(bx, by, x0, y0, x1, y1))
    d = min(d, _point_seg(x0, y0, ax, ay, ex, ey))
    d = min(d, _point_seg(x1, y0, ax, ay, ex, ey))
    d = min(d, _point_seg(x0, y1, ax, ay, ex, ey))
    d = min(d, _point_seg(x1, y1, ax, ay, ex, ey))
    return d


@numba.njit(cache=True, nogil=True)
def _strip(ax, ay, bx, by, occ, sat, ox, oy, c, i0, i1, j0, j1, best, bcell):  # pragma: no cover
    rows, cols = occ.shape
    i0 = max(i0, 0)
    j0 = max(j0, 0)
    i1 = min(i1, cols - 1)
    j1 = min(j1, rows - 1)
    if i0 > i1 or j0 > j1:
        return best, bcell
    if sat[j1 + 1, i1 + 1] - sat[j0, i1 + 1] - sat[j1 + 1, i0] + sat[j0, i0] == 0:
        return best, bcell
    # a square whose gap to the segment's bounding box (along x or y) exceeds ``best`` by
    # more than the rounding of these numbers (``slack``) is farther than ``best``: its
    # exact distance could not replace it, so it is not computed
    sx0 = min(ax, bx)
    sx1 = max(ax, bx)
    sy0 = min(ay, by)
    sy1 = max(ay, by)
    scale = abs(ax) + abs(ay) + abs(bx) + abs(by) + abs(ox) + abs(oy) + (rows + cols + 2) * c
    slack = 1e-9 * c + 1e-12 * scale
    for j in range(j0, j1 + 1):
        y0 = oy + (j - 0.5) * c
        y1 = oy + (j + 0.5) * c
        if max(y0 - sy1, sy0 - y1) > best + slack:
            continue
        for i in range(i0, i1 + 1):
            if occ[j, i]:
                x0 = ox + (i - 0.5) * c
                x1 = ox + (i + 0.5) * c
                if max(x0 - sx1, sx0 - x1) > best + slack:
                    continue
                d = _seg_box(ax, ay, bx, by, x0, y0, x1, y1)
                if d < best:
                    best = d
                    bcell = j * cols + i
                    if best == 0.0:
                        return best, bcell
    return best, bcell


@numba.njit(cache=True, nogil=True)
def _blocked(occ, i, j, outside):  # pragma: no cover - compiled
    rows, cols = occ.shape
    if i < 0 or j < 0 or i >= cols or j >= rows:
        return outside
    return occ[j, i]


@numba.njit(cache=True, nogil=True)
def _interior_near(ax, ay, bx, by, occ, ox, oy, c, i0, i1, j0, j1,  # noqa: C901 numba
                   outside):  # pragma: no cover - compiled hot loop
    """Does the segment meet the interior of U through cells in [i0..i1] x [j0..j1]?"""
    rows, cols = occ.shape
    i0 = max(i0, 0)
    j0 = max(j0, 0)
    i1 = min(i1, cols - 1)
    j1 = min(j1, rows - 1)
    for j in range(j0, j1 + 1):
        for i in range(i0, i1 + 1):
            if not occ[j, i]:
                continue
            x0 = ox + (i - 0.5) * c
            y0 = oy + (j - 0.5) * c
            x1 = ox + (i + 0.5) * c
            y1 = oy + (j + 0.5) * c
            # every open rectangle below that the segment meets makes it touch the closed
            # square of one of its cells that is tested too: skip untouched cells
            if not _meets_closed(ax, ay, bx, by, x0, y0, x1, y1):
                continue
            if _meets_open(ax, ay, bx, by, x0, y0, x1, y1):
                return True
            for s in (-1, 1):
                # pair with the horizontal / vertical neighbour (the seam between them)
                if _blocked(occ, i + s, j, outside):
                    lo = min(i, i + s)
                    if _meets_open(ax, ay, bx, by, ox + (lo - 0.5) * c, oy + (j - 0.5) * c,
                                   ox + (lo + 1.5) * c, oy + (j + 0.5) * c):
                        return True
                if _blocked(occ, i, j + s, outside):
                    lo = min(j, j + s)
                    if _meets_open(ax, ay, bx, by, ox + (i - 0.5) * c, oy + (lo - 0.5) * c,
                                   ox + (i + 0.5) * c, oy + (lo + 1.5) * c):
                        return True
            for si in (-1, 1):
                for sj in (-1, 1):
                    # 2 x 2 block (its centre vertex)
                    if (_blocked(occ, i + si, j, outside) and _blocked(occ, i, j + sj, outside)
                            and _blocked(occ, i + si, j + sj, outside)):
                        li = min(i, i + si)
                        lj = min(j, j + sj)
                        if _meets_open(ax, ay, bx, by, ox + (li - 0.5) * c,
                                       oy + (lj - 0.5) * c, ox + (li + 1.5) * c,
                                       oy + (lj + 1.5) * c):
                            return True
    return False


@numba.njit(cache=True, nogil=True)
def _cell_index(v, lo, hi):  # pragma: no cover - compiled
    """floor(v + 0.5) clamped to [lo, hi] (safe for huge v)."""
    v = v + 0.5
    if v < lo:
        return lo
    if v > hi:
        return hi
    return int(math.floor(v))


@numba.njit(cache=True, nogil=True)
def _clip(p, e, q0, q1, t0, t1):  # pragma: no cover - compiled
    """Liang-Barsky: restrict [t0, t1] to p + t e in [q0, q1] (empty: t0 > t1)."""
    if e == 0.0:
        if p < q0 or p > q1:
            return 1.0, 0.0
        return t0, t1
    ta = (q0 - p) / e
    tb = (q1 - p) / e
    if ta > tb:
        ta, tb = tb, ta
    return max(t0, ta), min(t1, tb)


@numba.njit(cache=True, nogil=True)
def _query(ax, ay, bx, by, occ, sat, ox, oy, c, h,  # noqa: C901 numba hot loop
           outside, want_inside, stop):  # pragma: no cover - compiled
    """(distance clamped to h, nearest cell flat index or -1, meets interior) of a segment;
    the search ends as soon as a distance below ``stop`` (m) is found (a yes/no question
    needs no more: the distance returned is then some distance below ``stop``)."""
    rows, cols = occ.shape
    best = h
    bcell = -1
    rx0 = ox - 0.5 * c
    ry0 = oy - 0.5 * c
    rx1 = ox + (cols - 0.5) * c
    ry1 = oy + (rows - 0.5) * c
    if outside:
        ma = min(ax - rx0, rx1 - ax, ay - ry0, ry1 - ay)
        mb = min(bx - rx0, rx1 - bx, by - ry0, ry1 - by)
        if ma < 0.0 or mb < 0.0:
            return 0.0, -1, True
        if min(ma, mb) < best:
            best = min(ma, mb)
    ex = bx - ax
    ey = by - ay
    # clip the parameter range to the map grown by h + c: the rest is farther than h
    marg = h + c
    t0 = 0.0
    t1 = 1.0
    t0, t1 = _clip(ax, ex, rx0 - marg, rx1 + marg, t0, t1)
    t0, t1 = _clip(ay, ey, ry0 - marg, ry1 + marg, t0, t1)
    if t0 > t1:
        return best, bcell, False
    span = max(abs(ex), abs(ey)) * (t1 - t0)
    nch = max(1, int(math.ceil(span / (2.0 * c))))
    tol = _TOL * c
    kmax = int(math.ceil(h / c)) + 3
    ilo_cap = -kmax - 2
    jlo_cap = -kmax - 2
    ihi_cap = cols + kmax + 2
    jhi_cap = rows + kmax + 2
    for q in range(nch):
        ta = t0 + (t1 - t0) * q / nch
        tb = t0 + (t1 - t0) * (q + 1) / nch
        pax = ax if ta == 0.0 else ax + ta * ex
        pay = ay if ta == 0.0 else ay + ta * ey
        pbx = bx if tb == 1.0 else ax + tb * ex
        pby = by if tb == 1.0 else ay + tb * ey
        ci0 = _cell_index((min(pax, pbx) - ox) / c, ilo_cap, ihi_cap)
        ci1 = _cell_index((max(pax, pbx) - ox) / c, ilo_cap, ihi_cap)
        cj0 = _cell_index((min(pay, pby) - oy) / c, jlo_cap, jhi_cap)
        cj1 = _cell_index((max(pay, pby) - oy) / c, jlo_cap, jhi_cap)
        k = 0
        while best > 0.0:
            if (k - 1) * c - tol >= best or best < stop:
                break
            ilo = ci0 - k
            ihi = ci1 + k
            jlo = cj0 - k
            jhi = cj1 + k
            if k == 0:
                best, bcell = _strip(ax, ay, bx, by, occ, sat, ox, oy, c, ilo, ihi, jlo, jhi,
                                     best, bcell)
            else:
                if ilo < 0 and jlo < 0 and ihi >= cols and jhi >= rows:
                    break
                best, bcell = _strip(ax, ay, bx, by, occ, sat, ox, oy, c, ilo, ihi, jlo, jlo,
                                     best, bcell)
                best, bcell = _strip(ax, ay, bx, by, occ, sat, ox, oy, c, ilo, ihi, jhi, jhi,
                                     best, bcell)
                best, bcell = _strip(ax, ay, bx, by, occ, sat, ox, oy, c, ilo, ilo, jlo + 1,
                                     jhi - 1, best, bcell)
                best, bcell = _strip(ax, ay, bx, by, occ, sat, ox, oy, c, ihi, ihi, jlo + 1,
                                     jhi - 1, best, bcell)
            k += 1
        if (best == 0.0 or best < stop) and not want_inside:
            break
    inside = False
    if want_inside and best <= tol:
        for q in range(nch):
            ta = t0 + (t1 - t0) * q / nch
            tb = t0 + (t1 - t0) * (q + 1) / nch
            pax = ax if ta == 0.0 else ax + ta * ex
            pay = ay if ta == 0.0 else ay + ta * ey
            pbx = bx if tb == 1.0 else ax + tb * ex
            pby = by if tb == 1.0 else ay + tb * ey
            ci0 = _cell_index((min(pax, pbx) - ox) / c, ilo_cap, ihi_cap)
            ci1 = _cell_index((max(pax, pbx) - ox) / c, ilo_cap, ihi_cap)
            cj0 = _cell_index((min(pay, pby) - oy) / c, jlo_cap, jhi_cap)
            cj1 = _cell_index((max(pay, pby) - oy) / c, jlo_cap, jhi_cap)
            # the chunk's own cells first (the common case: inside a blocked cell), then
            # everything whose square can touch it
            if _interior_near(ax, ay, bx, by, occ, ox, oy, c, ci0, ci1, cj0, cj1, outside) or \
                    _interior_near(ax, ay, bx, by, occ, ox, oy, c, ci0 - 2, ci1 + 2, cj0 - 2,
                                   cj1 + 2, outside):
                inside = True
                break
    return best, bcell, inside


@numba.njit(cache=True, nogil=True)
def _query_all(a, b, occ, sat, ox, oy, c, h, outside, want_inside, stop):  # pragma: no cover
    k = a.shape[0]
    dist = np.empty(k)
    cell = np.empty(k, np.int64)
    inside = np.zeros(k, np.bool_)
    for s in range(k):
        d, ci, ins = _query(a[s, 0], a[s, 1], b[s, 0], b[s, 1], occ, sat, ox, oy, c, h,
                            outside, want_inside, stop)
        dist[s] = d
        cell[s] = ci
        inside[s] = ins
    return dist, cell, inside


@numba.njit(cache=True, nogil=True)
def _any_collision(p, occ, sat, ox, oy, c, h, outside, required):  # pragma: no cover
    """Is some point of ``p`` (S, 2) closer than ``required`` to the blocked region (for
    ``required == 0``: in its interior)?  Stops at the first one.  ``h`` (m) caps the
    distance search: ``required`` itself (a distance below it is found exactly below any
    cap at least that large), or for ``required == 0`` anything above the tolerance
    ``_TOL * c`` that the interior test compares the distance with."""
    want_inside = required == 0.0
    for s in range(p.shape[0]):
        d, _ci, ins = _query(p[s, 0], p[s, 1], p[s, 0], p[s, 1], occ, sat, ox, oy, c, h,
                             outside, want_inside, -1.0 if want_inside else required)
        if (ins if want_inside else d < required):
            return True
    return False


@numba.njit(cache=True, nogil=True)
def _closest_on_segment(ax, ay, bx, by, x0, y0, x1, y1):  # pragma: no cover - compiled
    """A point of the segment closest to the closed box."""
    ex = bx - ax
    ey = by - ay
    if _meets_closed(ax, ay, bx, by, x0, y0, x1, y1):
        t0 = 0.0
        t1 = 1.0
        if ex != 0.0:
            ta = (x0 - ax) / ex
            tb = (x1 - ax) / ex
            t0 = max(t0, min(ta, tb))
            t1 = min(t1, max(ta, tb))
        if ey != 0.0:
            ta = (y0 - ay) / ey
            tb = (y1 - ay) / ey
            t0 = max(t0, min(ta, tb))
        t = min(max(t0, 0.0), 1.0)
        return ax + t * ex, ay + t * ey
    best = _point_box(ax, ay, x0, y0, x1, y1)
    px, py = ax, ay
    d = _point_box(bx, by, x0, y0, x1, y1)
    if d < best:
        best, px, py = d, bx, by
    dd = ex * ex + ey * ey
    if dd > 0.0:
        for cx, cy in ((x0, y0), (x1, y0), (x0, y1), (x1, y1)):
            t = min(max(((cx - ax) * ex + (cy - ay) * ey) / dd, 0.0), 1.0)
            qx = ax + t * ex
            qy = ay + t * ey
            d = math.hypot(cx - qx, cy - qy)
            if d < best:
                best, px, py = d, qx, qy
    return px, py


@numba.njit(cache=True, nogil=True)
def _far_box(x0, y0, x1, y1, r, sat, ox, oy, c, outside):  # pragma: no cover - compiled
    """True when no blocked square (nor, ``outside``, the outside region) comes within
    ``r`` (m) of the box ``[x0, x1] x [y0, y1]``: one summed-area lookup over the cells
    meeting the box grown by ``r`` (and a margin of 1e-9 cell for rounding).  Every
    blocked square is then farther than ``r`` from anything in the box (in L-inf, hence
    in Euclidean distance), so its exact query can only give more than ``r``."""
    rows = sat.shape[0] - 1
    cols = sat.shape[1] - 1
    g = r + 1e-9 * c
    u0 = (x0 - g - ox) / c
    u1 = (x1 + g - ox) / c
    v0 = (y0 - g - oy) / c
    v1 = (y1 + g - oy) / c
    if outside and (u0 <= -0.5 or v0 <= -0.5 or u1 >= cols - 0.5 or v1 >= rows - 0.5):
        return False
    if u1 < -0.5 or v1 < -0.5 or u0 > cols - 0.5 or v0 > rows - 0.5:
        return True  # the grown box misses the map: no square comes near
    i0 = _cell_index(u0, 0, cols - 1)
    i1 = _cell_index(u1, 0, cols - 1)
    j0 = _cell_index(v0, 0, rows - 1)
    j1 = _cell_index(v1, 0, rows - 1)
    return sat[j1 + 1, i1 + 1] - sat[j0, i1 + 1] - sat[j1 + 1, i0] + sat[j0, i0] == 0


@numba.njit(cache=True, nogil=True)
def _worst_point_kernel(pts, occ, sat, ox, oy, c, h, outside):  # pragma: no cover
    """The ``worst_point`` of :meth:`OccupancyChecker.check` (zero deviation, horizon
    ``h``) of the polyline ``pts`` (S >= 1, 2) on a map with something blocked: ``(x,
    y)``, ``nan`` when nothing lies within ``h``.

    ``check`` takes the first segment of least distance (``np.argmin``); a segment
    :func:`_far_box` by more than the least distance found so far cannot be that one
    (its distance is larger), so its query is skipped.  Every other segment is queried
    as ``check`` queries it (the same horizon: the same cells, in the same order), and
    replaces the best only when strictly nearer -- the same segment, distance and
    cell.  The interior test does not change distances or cells, so it is not run."""
    rows, cols = occ.shape
    n = max(pts.shape[0] - 1, 1)
    last = pts.shape[0] - 1
    best = h
    best_k = -1
    best_cell = -1
    for s in range(n):
        ax = pts[s, 0]
        ay = pts[s, 1]
        bx = pts[min(s + 1, last), 0]
        by = pts[min(s + 1, last), 1]
        if _far_box(min(ax, bx), min(ay, by), max(ax, bx), max(ay, by),
                                    best, sat, ox, oy, c, outside):
            continue
        d, ci, _ins = _query(ax, ay, bx, by, occ, sat, ox, oy, c, h, outside, False, -1.0)
        if d < best:
            best = d
            best_k = s
            best_cell = ci
    if best_k < 0:  # every distance is the horizon: nothing within it
        return math.nan, math.nan
    return _segment_worst_point(pts[best_k, 0], pts[best_k, 1], pts[min(best_k + 1, last), 0],
                                pts[min(best_k + 1, last), 1], best_cell, rows, cols, ox,
                                oy, c)


@numba.njit(cache=True, nogil=True)
def _segment_worst_point(ax, ay, bx, by, cell, rows, cols, ox, oy, c):  # pragma: no cover
    """The worst point ``(x, y)`` of segment ``a``-``b`` whose nearest blocked cell is the
    flat index ``cell`` (``j * cols + i``; negative: the outside region): the segment's
    point closest to that square, else the end point nearest to (or beyond) the map's
    rim."""
    if cell >= 0:
        j = cell // cols
        i = cell - j * cols
        return _closest_on_segment(ax, ay, bx, by, ox + (i - 0.5) * c, oy + (j - 0.5) * c,
                                   ox + (i + 0.5) * c, oy + (j + 0.5) * c)
    lx = ox - 0.5 * c
    ly = oy - 0.5 * c
    hx = ox + (cols - 0.5) * c
    hy = oy + (rows - 0.5) * c
    ma = min(ax - lx, ay - ly, hx - ax, hy - ay)
    mb = min(bx - lx, by - ly, hx - bx, hy - by)
    if ma <= mb:
        return ax, ay
    return bx, by


# --------------------------------------------------------------------------- API


_nonneg = non_negative_metres


class OccupancyChecker:
    """Exact polyline clearance against the blocked squares of an occupancy grid.

    ``grid_or_occupied`` is a :class:`~prfplan.grid.lattice.Grid` (its ``occupied``
    array, ``cell`` and ``origin`` are used; a grid without ``occupied`` has no blocked
    cells, as in ``GeometryChecker``) or a 2-D boolean array ``occupied[y, x]`` together with
    ``cell`` (m, default 1) and ``origin`` (m, default (0, 0)).  ``horizon`` (m, default
    ``5 * cell``) caps the distance search; ``outside_blocked`` makes everything
    outside the map blocked.  See the module docstring for the exact semantics.
    """

    def __init__(self, grid_or_occupied, *, cell: float | None = None, origin=None,
                 horizon: float | None = None, outside_blocked: bool = False):
        if isinstance(grid_or_occupied, Grid):
            g = grid_or_occupied
            if cell is not None and float(cell) != g.cell:
                raise InputError(f"cell: expected None or the grid's cell {g.cell}, found {cell!r}")
            if origin is not None and tuple(np.asarray(origin, float).reshape(-1)) != g.origin:
                raise InputError(f"origin: expected None or the grid's origin {list(g.origin)}, "
                                 f"found {origin!r}")
            cell, origin = g.cell, g.origin
            occ = g.occupied if g.occupied is not None else np.zeros(g.shape, bool)
        else:
            occ = np.asarray(grid_or_occupied)
            if occ.ndim != 2 or occ.shape[0] < 1 or occ.shape[1] < 1:
                raise InputError("grid_or_occupied: expected a Grid or a 2-D array [y, x], "
                                 f"found {type(grid_or_occupied).__name__} of shape {occ.shape}")
            cell = 1.0 if cell is None else cell
            origin = (0.0, 0.0) if origin is None else origin
        try:
            c = float(cell)
        except (TypeError, ValueError):
            raise InputError(f"cell: expected a finite number > 0 (m), found {cell!r}") from None
        if not (np.isfinite(c) and c > 0):
            raise InputError(f"cell: expected a finite number > 0 (m), found {cell!r}")
        o = np.asarray(origin, dtype=float).reshape(-1)
        if o.shape != (2,) or not np.all(np.isfinite(o)):
            raise InputError(f"origin: expected two finite numbers (m), found {origin!r}")
        if horizon is None:
            h = DEFAULT_HORIZON_CELLS * c
        else:
            try:
                h = float(horizon)
            except (TypeError, ValueError):
                raise InputError(f"horizon: expected a finite number > 0 (m), found "
                                 f"{horizon!r}") from None
            if not (np.isfinite(h) and h > 0):
                raise InputError(f"horizon: expected a finite number > 0 (m), found {horizon!r}")
        self.cell: float = c
        self.origin: tuple[float, float] = (float(o[0]), float(o[1]))
        self.horizon: float = h
        self.outside_blocked: bool = bool(outside_blocked)
        if occ.dtype == np.bool_ and occ.flags.c_contiguous and not occ.flags.writeable:
            self.occupied: np.ndarray = occ  # e.g. a Grid's frozen array: no copy
        else:
            self.occupied = np.array(occ, dtype=np.bool_, order="C", copy=True)
            self.occupied.setflags(write=False)
        self._sat = _summed_area(self.occupied)
        self.blocked_count: int = int(self._sat[-1, -1])

    @property
    def shape(self) -> tuple[int, int]:
        """Occupancy shape ``(rows = y, cols = x)``."""
        return self.occupied.shape

    @property
    def empty(self) -> bool:
        """True when nothing is blocked (no blocked cell and ``outside_blocked=False``)."""
        return self.blocked_count == 0 and not self.outside_blocked

    # ----------------------------------------------------------------- internals

    def _horizon(self, horizon) -> float:
        if horizon is None:
            return self.horizon
        h = _nonneg(horizon, "horizon")
        if h <= 0:
            raise InputError(f"horizon: expected a finite number > 0 (m), found {horizon!r}")
        return h

    def _run(self, a, b, h: float, want_inside: bool, stop: float = -1.0):
        dist, cell, inside = _query_all(a, b, self.occupied, self._sat, self.origin[0],
                                        self.origin[1], self.cell, float(h),
                                        self.outside_blocked, want_inside, float(stop))
        if self.empty:
            dist[:] = np.inf
        return dist, cell, inside

    # ----------------------------------------------------------------- queries
    def segment_distances(self, points, horizon=None) -> tuple[np.ndarray, np.ndarray]:
        """Per segment: distance (m) to the blocked region, clamped to ``horizon``.

        Returns ``(distance (K,), cell (K,) int)``, ``K = max(S - 1, 1)``; ``cell`` is the
        flat index ``j * cols + i`` of the nearest blocked cell, ``-1`` where the nearest
        blocked thing is the outside region or nothing lies within the horizon.
        """
        a, b = segment_ends(points)
        dist, cell, _ = self._run(a, b, self._horizon(horizon), False)
        return dist, cell

    def meets_interior(self, points) -> np.ndarray:
        """Per segment: True where it meets the interior of the blocked region."""
        a, b = segment_ends(points)
        return self._run(a, b, self.cell, True)[2]

    def distance(self, points, horizon=None) -> np.ndarray:
        """Distance (m) from each point ``(N, 2)`` to the blocked region, clamped to
        ``horizon`` (default: the constructor's); ``inf`` on an empty map."""
        pts = as_points(points)
        if not np.all(np.isfinite(pts)):
            raise InputError("points: expected finite coordinates, found nan or inf")
        pts = np.ascontiguousarray(pts)
        return self._run(pts, pts, self._horizon(horizon), False)[0]

    def clearance(self, points) -> np.ndarray:
        """The :class:`~prfplan.curve.collision.Checker` name of :meth:`distance` (m)."""
        return self.distance(points)

    def cell_of(self, flat: int) -> tuple[int, int]:
        """Node ``(i, j)`` of a flat cell index as returned in ``worst_obstacle``."""
        j, i = np.unravel_index(int(flat), self.shape)
        return int(i), int(j)

    def _worst_point(self, a, b, cell: int, dist: float) -> np.ndarray:
        rows, cols = self.shape
        p = _segment_worst_point(float(a[0]), float(a[1]), float(b[0]), float(b[1]), cell,
                                 rows, cols, self.origin[0], self.origin[1], self.cell)
        return np.array(p, float)

    def collides_at(self, points: np.ndarray, required: float) -> bool:
        """True if some point itself is in collision (closer than ``required`` m, or for
        ``required == 0`` in the interior of the blocked region): a proof of collision for
        any curve through these points.  Trusted input, as :meth:`verdict`.

        Only "closer than ``required``" (or "within the tolerance of a blocked cell", which
        the interior test needs) matters, so the distance search stops at that radius
        instead of the horizon, and at the first point in collision: the same answer as
        :meth:`_collides_at_reference` for less work."""
        if self.empty:
            return False
        pts = np.ascontiguousarray(points, dtype=float)
        h = float(required) if required > 0 else 0.25 * self.cell
        return bool(_any_collision(pts, self.occupied, self._sat, self.origin[0],
                                   self.origin[1], self.cell, h, self.outside_blocked,
                                   float(required)))

    def _collides_at_reference(self, points: np.ndarray, required: float) -> bool:
        """:meth:`collides_at` by the full distance query of every point (the reference
        the tests compare it with)."""
        pts = np.ascontiguousarray(points)
        dist, _cell, inside = self._run(pts, pts, max(self.horizon, required + self.cell),
                                        required == 0)
        if required > 0:
            return bool(np.any(dist < required))
        return bool(np.any(inside))

    def segment_violations(self, points: np.ndarray, required: float) -> np.ndarray:
        """Per segment, trusted input: True where it is not clear at ``required`` (m); the
        ``violations`` of :meth:`check` at zero deviation, without the report."""
        if len(points) < 2:
            return np.asarray(self.check(points, required).violations, bool)
        a = np.ascontiguousarray(points[:-1])
        b = np.ascontiguousarray(points[1:])
        if required > 0:  # yes/no: distances need only be exact up to ``required``
            dist, _cell, _inside = self._run(a, b, required + self.cell, False, required)
            return dist < required
        dist, _cell, inside = self._run(a, b, max(self.horizon, self.cell), True)
        return (dist < required) | inside

    def verdict(self, points: np.ndarray, required: float, deviation: float) -> tuple[bool, float]:
        """``(ok, certified clearance m)`` of :meth:`check`, without validation or report.

        For trusted callers (the planner's inner loop): ``points`` (S >= 2, 2) finite
        float64, ``required`` and ``deviation`` finite numbers >= 0 (m).
        """
        a = np.ascontiguousarray(points[:-1])
        b = np.ascontiguousarray(points[1:])
        h = max(self.horizon, required + deviation + self.cell)
        dist, _cell, inside = self._run(a, b, h, required == 0)
        clearance = float(dist.min()) - deviation
        ok = clearance >= required and not (required == 0 and bool(inside.any()))
        return ok, clearance

    def worst_point(self, points, required: float = 0.0) -> np.ndarray:
        """``check(points, required).worst_point`` (m, ``(2,)``), in one compiled call
        without the report: a point of the polyline nearest to the blocked region (``nan``
        when nothing lies within the horizon or nothing is blocked)."""
        req = _nonneg(required, "required")
        pts = points
        if not (type(pts) is np.ndarray and pts.dtype == np.float64 and pts.ndim == 2
                and pts.shape[1] == 2 and pts.flags.c_contiguous):
            pts = np.ascontiguousarray(as_points(points))
        if len(pts) == 0:
            raise InputError("points: expected at least one point, found an empty array")
        if not np.isfinite(pts).all():
            raise InputError("points: expected finite coordinates, found nan or inf")
        if self.empty:
            return np.full(2, np.nan)
        h = max(self.horizon, req + self.cell)
        x, y = _worst_point_kernel(pts, self.occupied, self._sat, self.origin[0],
                                   self.origin[1], self.cell, h, self.outside_blocked)
        return np.array((x, y))

    def check(self, points, required=0.0, deviation=0.0) -> CollisionReport:
        """Check the polyline ``points`` ``(S, 2)`` for required clearance ``required`` (m).

        Same interface and semantics as :meth:`prfplan.curve.collision.GeometryChecker.check`:
        ``deviation`` (m, scalar or one per segment) is subtracted from each segment's
        distance; a segment is in collision iff ``distance - deviation < required`` (and,
        for ``required == 0``, iff it meets the interior of the blocked region).
        Distances are exact below the horizon ``max(horizon, required + max(deviation) +
        cell)`` and clamped to it beyond.  ``worst_obstacle`` is the flat index
        ``j * cols + i`` of the nearest blocked cell (:meth:`cell_of`), ``None`` when that
        is the outside region or nothing lies within the horizon; ``worst_point`` is then
        ``nan`` in the latter case.
        """
        req = _nonneg(required, "required")
        a, b = segment_ends(points)
        dev_k = segment_deviations(deviation, len(a))
        dev_max = float(dev_k.max()) if len(dev_k) else 0.0
        h = max(self.horizon, req + dev_max + self.cell)
        dist, cell, inside = self._run(a, b, h, req == 0)

        def locate(k: int):
            if dist[k] >= h:  # nothing within the horizon
                return None, np.full(2, np.nan)
            worst = int(cell[k]) if cell[k] >= 0 else None
            return worst, self._worst_point(a[k], b[k], int(cell[k]), float(dist[k]))

        return build_report(dist, dev_k, req, inside if req == 0 else None,
                            None if self.empty else locate)


# --------------------------------------------------------------------------- timing


def _bench(size: int = 1000, segments: int = 10_000, density: float = 0.2,
           horizon_cells: float = 5.0, repeat: int = 20, seed: int = 0) -> dict:
    """Median construction / check times (s) on a random map (``python -m`` entry point)."""
    rng = np.random.default_rng(seed)
    occ = rng.random((size, size)) < density
    cell, origin = 0.05, (-3.0, 2.0)
    OccupancyChecker(occ[:4, :4], cell=cell, origin=origin).check([[0, 0], [1, 1]])  # JIT
    build = []
    for _ in range(max(3, repeat // 4)):
        t = time.perf_counter()
        oc = OccupancyChecker(occ, cell=cell, origin=origin, horizon=horizon_cells * cell)
        build.append(time.perf_counter() - t)
    start = origin + rng.random(2) * (size - 1) * cell * 0.5
    steps = rng.uniform(0.01, 0.05, segments + 1)[:, None] * cell
    ang = np.cumsum(rng.normal(0, 0.05, segments + 1))
    pts = start + np.cumsum(steps * np.stack([np.cos(ang), np.sin(ang)], axis=1), axis=0)
    times = {}
    for req in (0.0, 2 * cell):
        ts = []
        for _ in range(repeat):
            t = time.perf_counter()
            oc.check(pts, required=req, deviation=0.001 * cell)
            ts.append(time.perf_counter() - t)
        times[req] = float(np.median(ts))
    return {"size": size, "segments": segments, "build_s": float(np.median(build)),
            "check_required0_s": times[0.0], "check_required2cells_s": times[2 * cell]}


if __name__ == "__main__":  # pragma: no cover
    for n in (1000, 2000):
        print(_bench(size=n))
