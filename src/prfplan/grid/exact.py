"""The exact reference optimum: Euclidean shortest path of a point among blocked grid squares.

What.  ``occupied[row = y, col = x]`` (bool, row 0 the lowest row) marks blocked cells; cell
``(i, j)`` is the closed square of side ``cell`` (m) centred on node ``origin + (i, j) * cell``.
The world is the closed map rectangle (the union of all cells); everything outside it counts as
blocked.  A path is valid iff it stays in that rectangle and never meets the *interior of the
union* of the blocked squares and the outside: it may touch edges and corners, pass through the
single shared corner of two diagonally touching squares and run along walls and along the map
border beside free cells, but not along the shared edge of two edge-adjacent blocked squares,
nor along the map border beneath a blocked border cell (that edge is shared with the outside).
:func:`exact_shortest_path` returns the shortest such path from ``start`` to ``goal`` (world
``(x, y)``, m) as an :class:`ExactPath`: ``length`` (m, ``math.inf`` if unreachable) and
``points`` ``(K, 2)`` float64 ``(x, y)``.

Method.  Shortest paths bend only at lattice points where the free set is locally non-convex
("vertices": the convex corners of the blocked region, the pinch points of diagonal pairs and a
few border points).  A* with the Euclidean heuristic runs over the visibility graph of these
vertices plus start and goal, generating neighbours lazily.  A vertex's neighbour list, made
on its first expansion and kept by the :class:`ExactReference` for all later queries, holds
the vertices in sight for which the edge is tangent at both ends (some way into the vertex
makes the bend there taut, and the candidate can be left tautly); an expansion then only
checks, per listed edge, that the bend from the actual parent is taut (it turns around an
obstacle at the vertex) and relaxes.  The start's neighbours are the vertices in sight and
tangent from it (none but the goal when the goal is in sight); the goal is tried from every
expanded vertex.  Sight is decided by an exact line-of-sight walk (integer / half-integer
coordinates are decided exactly by cross products; between two lattice points, such as two
vertices, the same walk runs in integer arithmetic from both ends at once, meeting in the
middle).  Internally coordinates are in cells
with the map's lower-left corner at ``(0, 0)``.  :class:`ExactReference` precomputes the
per-map data once and grows its neighbour lists over queries (at most :data:`EDGES_KEPT`
entries); ``exact_shortest_path`` is a thin wrapper.  A disc robot of any radius
> 0 is answered by :mod:`prfplan.grid.exact_disc` (the tangent graph of the corner
circles).
"""

from __future__ import annotations

import heapq
import math
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from functools import cache

import numpy as np
from numba import njit

from prfplan.errors import require
from prfplan.grid.exact_disc import DiscReference
from prfplan.grid.exact_path import ExactPath, checked_map, world_point

__all__ = ["ExactPath", "ExactReference", "exact_shortest_path", "remembered_queries"]

#: Answers kept by :func:`remembered_queries` (the memo is emptied when full).
RECENT_QUERIES = 64
#: Disc references (one per radius) kept by an :class:`ExactReference` (then emptied).
DISCS_KEPT = 4
#: Neighbour-list entries (int32 vertex ids) an :class:`ExactReference` keeps across
#: queries: 2**21 entries are 8 MB; a vertex first expanded once the store is full is
#: expanded without keeping its list.
EDGES_KEPT = 1 << 21

#: Sight prefilter: a vertex's shadow mask marks the directions (bins of the diamond angle
#: :func:`_diamond`) whose ray from the vertex meets the interior of a blocked cell lying
#: within SHADOW_REACH cells (Chebyshev) of it; a segment to a point farther away in such a
#: direction is out of sight without a walk.  SHADOW_WORDS uint64 words (64 bins each).
SHADOW_REACH = 8
SHADOW_WORDS = 8
_BINS = 64 * SHADOW_WORDS
_BIN_SCALE = _BINS / 4.0  # bins per unit of diamond angle (a power of two: exact)
#: bins are marked only when they lie inside a shadow by this much (the diamond angles of
#: integer directions carry rounding errors of about 1e-15)
_SHADOW_MARGIN = 1e-9

#: the memo of :func:`remembered_queries` (None outside such a block); a context variable,
#: so threads and tasks each have their own
_MEMO: ContextVar[dict | None] = ContextVar("prfplan_exact_queries", default=None)


@contextmanager
def remembered_queries() -> Iterator[None]:
    """Within the block, an :meth:`ExactReference.path` query asked again (same reference,
    same ends, same radius) gets the first answer: one plan asks for the same pair up to
    three times.  Only within the block, so separate calls (a benchmark's repeats) each
    pay for their searches."""
    token = _MEMO.set({})
    try:
        yield
    finally:
        _MEMO.reset(token)


# ------------------------------------------------------------------------- local geometry
# Directions around a lattice point: ray k along E[k]; quadrant k between E[k] and E[k+1].
_EX = np.array([1.0, 0.0, -1.0, 0.0])
_EY = np.array([0.0, 1.0, 0.0, -1.0])


@njit(cache=True)
def _status(occ, i, j):
    """0 free, 1 blocked, 2 outside the map."""
    h, w = occ.shape
    if i < 0 or j < 0 or i >= w or j >= h:
        return 2
    return 1 if occ[j, i] else 0


@njit(cache=True)
def _pattern(occ, a, b):
    """Bit k: ray k in the free cone at lattice point (a, b); bit 4 + k: quadrant k free."""
    q = (
        _status(occ, a, b),
        _status(occ, a - 1, b),
        _status(occ, a - 1, b - 1),
        _status(occ, a, b - 1),
    )
    pat = 0
    for k in range(4):
        if q[k] == 0:
            pat |= 1 << (4 + k)
        s0, s1 = q[(k + 3) % 4], q[k]
        if not (s0 == s1 and s0 != 0):
            pat |= 1 << k
    return pat


@njit(cache=True)
def _cr(ax, ay, bx, by):
    return ax * by - ay * bx


@njit(cache=True)
def _in_quadrant(k, wx, wy):
    k1 = (k + 1) % 4
    return _cr(_EX[k], _EY[k], wx, wy) > 0 and _cr(wx, wy, _EX[k1], _EY[k1]) > 0


@njit(cache=True)
def _in_wedge(ax, ay, bx, by, s, wx, wy):
    return _cr(ax, ay, wx, wy) * s > 0 and _cr(wx, wy, bx, by) * s > 0


@njit(cache=True)
def _wedge_blocked(pat, ax, ay, bx, by, s):
    """Whether the open wedge from a to b (turning by sign s, < 180 deg) holds a blocked
    direction of the cone ``pat``."""
    for k in range(4):
        if not (pat >> k) & 1 and _in_wedge(ax, ay, bx, by, s, _EX[k], _EY[k]):
            return True
        if not (pat >> (4 + k)) & 1:
            k1 = (k + 1) % 4
            mx, my = _EX[k] + _EX[k1], _EY[k] + _EY[k1]
            if _in_quadrant(k, ax, ay) or _in_quadrant(k, bx, by):
                return True
            if _in_wedge(ax, ay, bx, by, s, mx, my):
                return True
    return False


@njit(cache=True)
def _taut(pat, ux, uy, vx, vy):
    """Bend at a vertex, back-direction u (to the previous point), out-direction v: taut iff
    the turn wraps a blocked direction (otherwise a local shortcut exists)."""
    c = _cr(ux, uy, vx, vy)
    if c == 0:
        return False
    return _wedge_blocked(pat, ux, uy, vx, vy, 1.0 if c > 0 else -1.0)


@njit(cache=True)
def _halfplane_blocked(pat, ux, uy, s):
    for k in range(4):
        k1 = (k + 1) % 4
        side0 = _cr(ux, uy, _EX[k], _EY[k]) * s > 0
        side1 = _cr(ux, uy, _EX[k1], _EY[k1]) * s > 0
        if not (pat >> k) & 1 and side0:
            return True
        if not (pat >> (4 + k)) & 1 and (side0 or side1):
            return True
    return False


@njit(cache=True)
def _quadrant_of(x, y):
    if x > 0:
        return 0 if y > 0 else 3
    return 1 if y > 0 else 2


@njit(cache=True)
def _tangent(pat, ux, uy):
    """Whether some out-direction makes a taut bend at a vertex entered with back-dir u."""
    for si in range(2):
        s = 1.0 if si == 0 else -1.0
        for k in range(4):
            if (pat >> k) & 1 and _cr(ux, uy, _EX[k], _EY[k]) * s > 0:
                if _wedge_blocked(pat, ux, uy, _EX[k], _EY[k], s):
                    return True
        qx = -ux if ux != 0 else -s * uy
        qy = -uy if uy != 0 else s * ux
        if (pat >> (4 + _quadrant_of(qx, qy))) & 1 and _halfplane_blocked(pat, ux, uy, s):
            return True
    return False


@njit(cache=True)
def _vertex_table():
    """Which of the 256 cone patterns make a vertex (some taut bend is possible)."""
    out = np.zeros(256, np.bool_)
    for pat in range(256):
        for k in range(4):
            k1 = (k + 1) % 4
            if (pat >> k) & 1 and _tangent(pat, _EX[k], _EY[k]):
                out[pat] = True
            if (pat >> (4 + k)) & 1:
                for t in (0.01, 0.5, 0.99):
                    ux = (1 - t) * _EX[k] + t * _EX[k1]
                    uy = (1 - t) * _EY[k] + t * _EY[k1]
                    if _tangent(pat, ux, uy):
                        out[pat] = True
    return out


@njit(cache=True)
def _inner_patterns():
    """:func:`_pattern` of a lattice point whose four cells are all in the map, by the code
    ``q0 + 2 q1 + 4 q2 + 8 q3`` of their blocked flags (cells (a, b), (a - 1, b),
    (a - 1, b - 1), (a, b - 1), as in :func:`_pattern`): int64 (16,)."""
    out = np.zeros(16, np.int64)
    occ = np.zeros((2, 2), np.bool_)
    for code in range(16):
        occ[1, 1], occ[1, 0] = code & 1 != 0, code & 2 != 0
        occ[0, 0], occ[0, 1] = code & 4 != 0, code & 8 != 0
        out[code] = _pattern(occ, 1, 1)
    return out


@njit(cache=True)
def _vertices(occ, table):
    """The lattice points whose pattern ``table`` marks as vertices: ``(x, y, pattern)``
    arrays, row by row.  Points off the map's rim by the four blocked flags of their cells
    (:func:`_inner_patterns`), the rim by :func:`_pattern`."""
    h, w = occ.shape
    inner = _inner_patterns()
    xs = np.empty((h + 1) * (w + 1))
    ys = np.empty((h + 1) * (w + 1))
    pats = np.empty((h + 1) * (w + 1), np.int64)
    n = 0
    for b in range(h + 1):
        rim = b == 0 or b == h
        for a in range(w + 1):
            if rim or a == 0 or a == w:
                pat = _pattern(occ, a, b)
            else:
                pat = inner[int(occ[b, a]) + 2 * int(occ[b, a - 1])
                            + 4 * int(occ[b - 1, a - 1]) + 8 * int(occ[b - 1, a])]
            if table[pat]:
                xs[n], ys[n], pats[n] = a, b, pat
                n += 1
    return xs[:n].copy(), ys[:n].copy(), pats[:n].copy()


# ---------------------------------------------------------------------------- line of sight
@njit(cache=True)
def _los_axis(occ, p, q0, q1, horizontal):
    """Axis-parallel segment on line ``p`` (y if horizontal else x) from q0 to q1."""
    lo, hi = min(q0, q1), max(q0, q1)
    on_line = p == math.floor(p)
    r = int(math.floor(p))
    for t in range(int(math.floor(lo)), int(math.ceil(hi))):
        if on_line:
            a = _status(occ, t, r - 1) if horizontal else _status(occ, r - 1, t)
            b = _status(occ, t, r) if horizontal else _status(occ, r, t)
            if a == 1 and b == 1:
                return False
        else:
            s = _status(occ, t, r) if horizontal else _status(occ, r, t)
            if s != 0:
                return False
    return True


@njit(cache=True)
def _first_cell(p, d):
    return int(math.floor(p)) if d > 0 else int(math.ceil(p)) - 1


@njit(cache=True)
def _los(occ, px, py, qx, qy):
    """Exact: the segment never meets the interior of the union of blocked squares (both ends
    in the map rectangle)."""
    dx, dy = qx - px, qy - py
    if dy == 0:
        return _los_axis(occ, py, px, qx, True)
    if dx == 0:
        return _los_axis(occ, px, py, qy, False)
    sx = 1 if dx > 0 else -1
    sy = 1 if dy > 0 else -1
    i, j = _first_cell(px, dx), _first_cell(py, dy)
    lx = float(i + 1 if sx > 0 else i)
    ly = float(j + 1 if sy > 0 else j)
    adx, ady = abs(dx), abs(dy)
    while True:
        if _status(occ, i, j) != 0:
            return False
        endx = qx <= lx if sx > 0 else qx >= lx
        endy = qy <= ly if sy > 0 else qy >= ly
        if endx and endy:
            return True
        ex = abs(lx - px) * ady
        ey = abs(ly - py) * adx
        if ex <= ey:
            i += sx
            lx += sx
        if ey <= ex:
            j += sy
            ly += sy


@njit(cache=True)
def _run_tables(occ):
    """The blocked-run tables of :func:`_los_runs`: ``rows[j, i]`` the blocked cells of row j
    left of column i, ``cols[i, j]`` those of column i below row j (int32)."""
    h, w = occ.shape
    rows = np.empty((h, w + 1), np.int32)
    cols = np.empty((w, h + 1), np.int32)
    for j in range(h):
        rows[j, 0] = 0
        for i in range(w):
            rows[j, i + 1] = rows[j, i] + occ[j, i]
    for i in range(w):
        cols[i, 0] = 0
        for j in range(h):
            cols[i, j + 1] = cols[i, j] + occ[j, i]
    return rows, cols


@njit(cache=True)
def _los_runs(rows, cols, a, b, c, d):
    """:func:`_los` of a segment between lattice points ``(a, b)`` and ``(c, d)`` (integer
    cell coordinates in the map rectangle, ``a != c`` and ``b != d``), decided line by
    line of the minor axis in integer arithmetic.  Take the major axis u (x unless the
    segment is steeper than 45 degrees), ends ordered by u, extent ``du`` along u and
    ``e <= du`` along the minor axis v.  Between the minor grid lines k and k + 1 from the
    start (k = 0 .. e - 1) the open segment spans u in the open interval
    ``(u0 + k du / e, u0 + (k + 1) du / e)``, so the cells whose interior it meets there (the
    cells :func:`_los` walks) are the run of columns ``floor(k du / e)`` to
    ``ceil((k + 1) du / e) - 1`` from ``u0`` in that line of cells: one look-up in the
    blocked-run table of that line (``rows`` for a major x, ``cols`` for a major y, see
    :func:`_run_tables`).  Lines are taken from both ends in turn (a blocked cell near
    either end is found early); the floors and ceilings step by ``du // e`` with the
    remainder carried, no division per line."""
    shallow = abs(d - b) <= abs(c - a)
    if shallow:
        u0, v0, u1, v1 = a, b, c, d
        pre = rows
    else:
        u0, v0, u1, v1 = b, a, d, c
        pre = cols
    if u0 > u1:
        u0, v0, u1, v1 = u1, v1, u0, v0
    du = u1 - u0
    s = 1 if v1 > v0 else -1
    e = (v1 - v0) * s
    base = v0 if s > 0 else v0 - 1  # line k of cells is base + s * k
    dq, dr = du // e, du % e
    # front line kf: floor(kf du / e) = f0; (kf + 1) du = f1 * e + r1
    kf, f0, f1, r1 = 0, 0, dq, dr
    # back line kb: ceil((kb + 1) du / e) = b1; kb du = b0 * e + r0
    kb, b1, b0, r0 = e - 1, du, du - dq, -dr
    if r0 < 0:
        b0 -= 1
        r0 += e
    while True:
        line = base + s * kf
        if pre[line, u0 + f1 + (1 if r1 > 0 else 0)] != pre[line, u0 + f0]:
            return False
        line = base + s * kb
        if pre[line, u0 + b1] != pre[line, u0 + b0]:
            return False
        kf += 1
        kb -= 1
        if kf > kb:
            return True
        f0 = f1
        f1 += dq
        r1 += dr
        if r1 >= e:
            f1 += 1
            r1 -= e
        b1 = b0 + (1 if r0 > 0 else 0)
        b0 -= dq
        r0 -= dr
        if r0 < 0:
            b0 -= 1
            r0 += e


@njit(cache=True)
def _sight(occ, runs, px, py, qx, qy):
    """:func:`_los`, by :func:`_los_runs` (``runs``: the tables of :func:`_run_tables`) when
    both ends are lattice points off a common axis line (all vertices, and the start and
    goal of a plan's node queries)."""
    if px != qx and py != qy and px == math.floor(px) and py == math.floor(py) \
            and qx == math.floor(qx) and qy == math.floor(qy):
        return _los_runs(runs[0], runs[1], int(px), int(py), int(qx), int(qy))
    return _los(occ, px, py, qx, qy)


# ------------------------------------------------------------------- shadows (a prefilter)
@njit(cache=True, inline="always")
def _diamond(dx, dy):
    """The diamond angle of the direction (dx, dy) != (0, 0): in [0, 4), 0 along +x, strictly
    increasing with the angle counter-clockwise (1 along +y, 2 along -x, 3 along -y), up to
    rounding (a few 1e-16).  Selects, no branches (it is asked per candidate)."""
    t = dy / (abs(dx) + abs(dy))
    p = t if dx >= 0 else 2.0 - t
    return p + 4.0 if p < 0 else p


@njit(cache=True)
def _shadow_mask(occ, cx, cy, words):
    """The shadow mask of the point (cx, cy) (not inside a blocked cell) into ``words``
    (SHADOW_WORDS uint64): bin k (diamond angles [k, k + 1) / _BIN_SCALE) is set iff it lies,
    with _SHADOW_MARGIN to spare, inside the open angle under which some blocked cell with
    every corner within SHADOW_REACH (Chebyshev) of the point is seen from it.  A ray in
    that angle enters the cell's interior (a convex square; the point is not inside it),
    so a segment from the point in a set bin's direction, reaching farther than
    SHADOW_REACH, meets the interior of a blocked square: it is out of sight.  Left out
    (the mask only decides less): cells whose row holds the point strictly inside (their
    angle may wrap around 0) and cells whose four edge neighbours are blocked (a ray into
    one crosses a neighbour first, but for single directions through corners)."""
    h, w = occ.shape
    words[:] = 0
    j0, j1 = max(int(math.ceil(cy - SHADOW_REACH)), 0), min(int(cy + SHADOW_REACH), h)
    i0, i1 = max(int(math.ceil(cx - SHADOW_REACH)), 0), min(int(cx + SHADOW_REACH), w)
    for j in range(j0, j1):
        if j < cy < j + 1:
            continue
        below = j + 1 <= cy  # angles in [2, 4]: the direction +x is 4 here, not 0
        for i in range(i0, i1):
            if not occ[j, i]:
                continue
            if 0 < i < w - 1 and 0 < j < h - 1 and occ[j, i - 1] and occ[j, i + 1] \
                    and occ[j - 1, i] and occ[j + 1, i]:
                continue
            # the corners seen at the least and the greatest angle (never the point)
            if below:
                if i + 1 <= cx:  # left
                    lo, hi = _diamond(i - cx, j + 1 - cy), _diamond(i + 1 - cx, j - cy)
                elif i >= cx:  # right
                    lo, hi = _diamond(i - cx, j - cy), _diamond(i + 1 - cx, j + 1 - cy)
                else:  # across the point's column
                    lo, hi = _diamond(i - cx, j + 1 - cy), _diamond(i + 1 - cx, j + 1 - cy)
                if hi == 0.0:
                    hi = 4.0  # the direction +x, after the angles below the point
            elif i + 1 <= cx:
                lo, hi = _diamond(i + 1 - cx, j + 1 - cy), _diamond(i - cx, j - cy)
            elif i >= cx:
                lo, hi = _diamond(i + 1 - cx, j - cy), _diamond(i - cx, j + 1 - cy)
            else:
                lo, hi = _diamond(i + 1 - cx, j - cy), _diamond(i - cx, j - cy)
            k0 = int(math.ceil((lo + _SHADOW_MARGIN) * _BIN_SCALE))
            k1 = int(math.floor((hi - _SHADOW_MARGIN) * _BIN_SCALE))  # bins k0 .. k1 - 1
            _set_bins(words, k0, k1)


@njit(cache=True)
def _set_bins(words, k0, k1):
    """Set bins k0 .. k1 - 1 of the mask ``words``."""
    ones = ~np.uint64(0)
    for wd in range(k0 >> 6, ((k1 - 1) >> 6) + 1 if k1 > k0 else 0):
        lo, hi = max(k0 - 64 * wd, 0), min(k1 - 64 * wd, 64)
        bits = ones if hi - lo == 64 else ((np.uint64(1) << np.uint64(hi - lo)) - np.uint64(1))
        words[wd] |= bits << np.uint64(lo)


@njit(cache=True, inline="always")
def _in_shadow(masks, v, dx, dy):
    """Whether the segment from node v by (dx, dy) is out of sight by v's shadow mask
    ``masks[v]`` (made): it reaches farther than SHADOW_REACH and its direction's bin is
    set.  False means undecided (walk)."""
    if max(abs(dx), abs(dy)) <= SHADOW_REACH:
        return False
    k = min(int(_diamond(dx, dy) * _BIN_SCALE), _BINS - 1)
    return (masks[v, k >> 6] >> np.uint64(k & 63)) & np.uint64(1) != 0

# ------------------------------------------------------------------------ direction classes
# A direction's class: 2m exactly along special direction m (angle 45 m deg: the axes and
# the diagonals), 2m + 1 strictly between m and m + 1.  The cone tests above depend on a
# direction only through the signs of its cross products with the axes and the diagonals
# (computed exactly, also for floats), i.e. only through its class.
_REPX = np.array([1.0, 2.0, 1.0, 1.0, 0.0, -1.0, -1.0, -2.0,
                  -1.0, -2.0, -1.0, -1.0, 0.0, 1.0, 1.0, 2.0])
_REPY = np.array([0.0, 1.0, 1.0, 2.0, 1.0, 2.0, 1.0, 1.0,
                  0.0, -1.0, -1.0, -2.0, -1.0, -2.0, -1.0, -1.0])


@njit(cache=True)
def _dir_class(dx, dy):
    """Class 0..15 of the direction (dx, dy) != (0, 0)."""
    if dy == 0:
        return 0 if dx > 0 else 8
    if dx == 0:
        return 4 if dy > 0 else 12
    base = _quadrant_of(dx, dy) * 4
    ax, ay = abs(dx), abs(dy)
    if ax == ay:
        return base + 2
    # the first half of a quadrant (counter-clockwise) is nearer its first axis
    near = ay < ax if base % 8 == 0 else ax < ay
    return base + 1 if near else base + 3


#: :func:`_dir_class` by the signs of dx, dy and |dx| - |dy| (each -1, 0, 1): entry
#: 9 (sx + 1) + 3 (sy + 1) + (sd + 1); the entries no direction has (the zero vector's
#: among them) are 0
_SIGN_CLASS = np.array([11, 10, 9, 0, 0, 8, 5, 6, 7,
                        12, 0, 0, 0, 0, 0, 4, 0, 0,
                        13, 14, 15, 0, 0, 0, 3, 2, 1], np.int64)


@njit(cache=True, inline="always")
def _class_of(dx, dy):
    """:func:`_dir_class` of (dx, dy) != (0, 0) by one table look-up, no branches (it is
    asked per candidate of a neighbour list)."""
    ax, ay = abs(dx), abs(dy)
    return _SIGN_CLASS[9 * (int(dx > 0) - int(dx < 0)) + 3 * (int(dy > 0) - int(dy < 0))
                       + int(ax > ay) - int(ax < ay) + 13]


@njit(cache=True)
def _class_bits(pats, table):
    """Per vertex, bit ``cls`` set iff ``table[pats[v], cls]`` (int64, 16 bits)."""
    bits = np.zeros(pats.shape[0], np.int64)
    for v in range(pats.shape[0]):
        for cls in range(16):
            if table[pats[v], cls]:
                bits[v] |= 1 << cls
    return bits


@njit(cache=True)
def _in_cone(pat, ux, uy):
    """Whether the direction u lies in the free cone ``pat`` (a free ray or free quadrant)."""
    cls = _dir_class(ux, uy)
    if cls % 4 == 0:
        return (pat >> (cls // 4)) & 1 == 1
    return (pat >> (4 + _quadrant_of(ux, uy))) & 1 == 1


@njit(cache=True)
def _class_tables():
    """``tan[pat, cls]``: :func:`_tangent` for a back-direction of class ``cls``.
    ``out[pat, cls]``: some back-direction u in the free cone ``pat`` makes the bend with
    out-direction v of class ``cls`` taut (:func:`_taut`).  A path's back-direction at a
    vertex always lies in its free cone: the edge it came along passed the exact sight test,
    and a segment leaving the vertex into a blocked quadrant, or along the shared edge of two
    blocked squares, meets their interior.  So an edge c -> n with ``out`` false at c (for
    the class of n - c) is never relaxed for any parent of c.  The u tried (integer steps up
    to 6) meet every arc between the axes, the diagonals and +-v, hence every class of
    bends :func:`_taut` tells apart."""
    tan = np.zeros((256, 16), np.bool_)
    out = np.zeros((256, 16), np.bool_)
    for pat in range(256):
        for cls in range(16):
            vx, vy = _REPX[cls], _REPY[cls]
            tan[pat, cls] = _tangent(pat, vx, vy)
            for ux in range(-6, 7):
                for uy in range(-6, 7):
                    if (ux != 0 or uy != 0) and _in_cone(pat, float(ux), float(uy)):
                        if _taut(pat, float(ux), float(uy), vx, vy):
                            out[pat, cls] = True
    return tan, out


# ------------------------------------------------------------------------------------ A*
# st: (g, parent, closed, px, py, goal, occ, pats, nv, tan, out, masks, made, runs)
# (runs: the tables of :func:`_run_tables`); the candidate passes also take vbits, the
# vertices' integer coordinates and class bits ``(ix, iy, outbits, tanbits)`` (see
# :func:`_class_bits`), and tmp, a scratch of nv ids, apart (every call of a compiled
# function passes a tuple's members one by one: the hot _relax and _expand_listed get only
# what they use); nodes
# 0..nv-1 are the vertices, nv the start, nv + 1 the goal; masks[v] is node v's shadow mask
# if made[v] (a vertex's is kept across queries, the start's and the goal's are made per
# query).
@njit(cache=True)
def _relax(st, c, n, nx, ny, heap):
    """Try the edge c -> n (n a node id with position (nx, ny)); push on improvement."""
    g, parent, closed, px, py, goal = st[0], st[1], st[2], st[3], st[4], st[5]
    occ, pats, nv = st[6], st[7], st[8]
    if closed[n]:
        return
    cx, cy = px[c], py[c]
    d = math.hypot(nx - cx, ny - cy)
    if d == 0.0:
        return
    nd = g[c] + d
    f = nd + math.hypot(px[goal] - nx, py[goal] - ny)
    if nd >= g[n] or f >= g[goal]:
        return
    if c < nv and not _taut(pats[c], px[parent[c]] - cx, py[parent[c]] - cy, nx - cx, ny - cy):
        return
    if n < nv and not _tangent(pats[n], cx - nx, cy - ny):
        return
    masks, made = st[11], st[12]
    if made[c] and _in_shadow(masks, c, nx - cx, ny - cy):
        return
    if made[n] and _in_shadow(masks, n, cx - nx, cy - ny):
        return
    if not _sight(occ, st[13], cx, cy, nx, ny):
        return
    g[n] = nd
    parent[n] = c
    heapq.heappush(heap, (f, np.int64(n)))


@njit(cache=True)
def _make_mask(occ, px, py, masks, made, v):
    """Node v's shadow mask ``masks[v]`` (call when not ``made[v]``)."""
    _shadow_mask(occ, px[v], py[v], masks[v])
    made[v] = True


@njit(cache=True)
def _expand_listed(st, c, edges, first, count, heap):
    """The parent-dependent half of :func:`_relax` for the edges c -> n of vertex c's
    neighbour list ``edges[first : first + count]``: the same arithmetic and order of tests,
    the parent-free ones (tangency at n, sight) passed when the list was made."""
    g, parent, closed, px, py, goal, pats = st[0], st[1], st[2], st[3], st[4], st[5], st[7]
    cx, cy, gc, pc = px[c], py[c], g[c], pats[c]
    ux, uy = px[parent[c]] - cx, py[parent[c]] - cy
    gx, gy, bound = px[goal], py[goal], g[goal]
    for i in range(first, first + count):
        n = edges[i]
        if closed[n]:
            continue
        nx, ny = px[n], py[n]
        nd = gc + math.hypot(nx - cx, ny - cy)
        f = nd + math.hypot(gx - nx, gy - ny)
        if nd >= g[n] or f >= bound or not _taut(pc, ux, uy, nx - cx, ny - cy):
            continue
        g[n] = nd
        parent[n] = c
        heapq.heappush(heap, (f, np.int64(n)))


@njit(cache=True)
def _on_list(edges, first, count, c):
    """Whether vertex c is on the sorted list ``edges[first : first + count]``."""
    lo, hi = first, first + count
    while lo < hi:
        mid = (lo + hi) // 2
        if edges[mid] < c:
            lo = mid + 1
        else:
            hi = mid
    return lo < first + count and edges[lo] == c


@njit(cache=True)
def _candidates(st, vbits, cx, cy, oc, row, tmp):
    """The vertices n that pass the parent-free cone tests of the edge from the point
    (cx, cy) to n (bit ``cls`` of ``oc``: the point may be left in direction class ``cls``;
    n's tangency bits of ``vbits``, :func:`_class_bits`) and that the point's shadow mask
    ``row`` (made) does not hide, into ``tmp`` in ascending order; returns their count.
    The point itself (a vertex at it) is left out.  No branches per vertex: a flag per
    vertex, the shadow test of :func:`_in_shadow` spelled out (most vertices fail a test)."""
    nv = st[8]
    ix, iy, tanbits = vbits[0], vbits[1], vbits[3]
    cnt = 0
    for n in range(nv):
        dx, dy = ix[n] - cx, iy[n] - cy
        to_n = _class_of(dx, dy)
        cone = (oc >> to_n) & (tanbits[n] >> ((to_n + 8) & 15)) & 1
        ax, ay = abs(dx), abs(dy)
        far = int(max(ax, ay) > SHADOW_REACH)
        other = int(ax + ay > 0)
        k = min(int(_diamond(float(dx), float(dy) if other else 1.0) * _BIN_SCALE), _BINS - 1)
        dark = (row[k >> 6] >> np.uint64(k & 63)) & np.uint64(1)
        tmp[cnt] = n
        cnt += cone & (1 - (far & int(dark))) & other
    return cnt


@njit(cache=True)
def _collect_all(st, vbits, c, tmp, lists, edges):
    """Vertex c's neighbour list into ``tmp`` (ascending ids; returns its length): the
    vertices n for which some back-direction at c makes the bend towards n taut (``out``),
    n is tangent when entered from c (``tan``, :func:`_tangent`) and the segment is in
    sight (:func:`_candidates`, then n's shadow mask and the walk).  Sight is symmetric:
    when n's list is made and the reverse edge passes the same cone tests, c is in sight
    iff it is on that list (no second walk)."""
    px, py, occ = st[3], st[4], st[6]
    masks, made, runs = st[11], st[12], st[13]
    ix, iy, outbits, tanbits = vbits
    first, count = lists[0], lists[1]
    cx, cy, tc = ix[c], iy[c], tanbits[c]
    if not made[c]:
        _make_mask(occ, px, py, masks, made, c)
    cnt = 0
    for i in range(_candidates(st, vbits, cx, cy, outbits[c], masks[c], tmp)):
        n = tmp[i]
        dx, dy = ix[n] - cx, iy[n] - cy
        to_n = _class_of(dx, dy)
        if first[n] >= 0 and (outbits[n] >> ((to_n + 8) & 15)) & (tc >> to_n) & 1:
            seen = _on_list(edges, first[n], count[n], c)
        else:
            if not made[n]:
                _make_mask(occ, px, py, masks, made, n)
            seen = not _in_shadow(masks, n, -dx, -dy) and (
                _los_runs(runs[0], runs[1], cx, cy, ix[n], iy[n]) if dx != 0 and dy != 0
                else _los(occ, px[c], py[c], px[n], py[n]))
        if seen:  # cnt <= i: in place
            tmp[cnt] = n
            cnt += 1
    return cnt


@njit(cache=True)
def _grown(edges, need, budget):
    e = np.empty(min(budget, max(need, 2 * edges.shape[0])), np.int32)
    e[: edges.shape[0]] = edges
    return e


@njit(cache=True)
def _expand_vertex(st, vbits, c, heap, lists, edges, tmp, budget):
    """Expand vertex c over its neighbour list, made on its first expansion (of any query)
    unless the store would pass ``budget`` entries; returns the (maybe grown) store."""
    first, count, used = lists
    px, py, goal = st[3], st[4], st[5]
    if not st[12][goal]:
        _make_mask(st[6], px, py, st[11], st[12], goal)
    _relax(st, c, goal, px[goal], py[goal], heap)
    if first[c] < 0:
        cnt = _collect_all(st, vbits, c, tmp, lists, edges)
        o = used[0]
        if o + cnt > budget:  # the store is full: use the list once, do not keep it
            _expand_listed(st, c, tmp, 0, cnt, heap)
            return edges
        if o + cnt > edges.shape[0]:
            edges = _grown(edges, o + cnt, budget)
        edges[o : o + cnt] = tmp[:cnt]
        first[c], count[c], used[0] = o, cnt, o + cnt
    _expand_listed(st, c, edges, first[c], count[c], heap)
    return edges


@njit(cache=True)
def _expand_start(st, vbits, tmp, heap):
    """The goal if in sight (then the straight segment is the answer and nothing else is
    pushed: every vertex would come after it), else every vertex in sight and tangent when
    entered from the start: :func:`_relax` from the start (no bend there, nothing closed, no
    bound yet), its tangency and the start's shadow by :func:`_candidates`, unrolled."""
    g, parent, px, py, goal, occ, nv = st[0], st[1], st[3], st[4], st[5], st[6], st[8]
    masks, made = st[11], st[12]
    sx, sy, gx, gy = px[nv], py[nv], px[goal], py[goal]
    if _sight(occ, st[13], sx, sy, gx, gy):
        _relax(st, nv, goal, gx, gy, heap)
        return
    if not made[nv]:
        _make_mask(occ, px, py, masks, made, nv)
    for i in range(_candidates(st, vbits, sx, sy, 0xFFFF, masks[nv], tmp)):
        n = tmp[i]
        nx, ny = px[n], py[n]
        if not made[n]:
            _make_mask(occ, px, py, masks, made, n)
        if _in_shadow(masks, n, sx - nx, sy - ny) or not _sight(occ, st[13], sx, sy, nx, ny):
            continue
        nd = g[nv] + math.hypot(nx - sx, ny - sy)
        g[n] = nd
        parent[n] = nv
        heapq.heappush(heap, (nd + math.hypot(gx - nx, gy - ny), np.int64(n)))


@njit(cache=True)
def _search(sx, sy, gx, gy, edges, budget, occ, rows, cols, vx, vy, pats, tan, out, first,
            count, used, tmp, masks, made, ix, iy, outbits, tanbits):
    """A* from (sx, sy) to (gx, gy) (cell coordinates of the walled map ``occ``): the
    length, the path's cells ``(K, 2)`` (see :func:`_chain`) and the (maybe grown) store
    of neighbour lists.  The per-query values first, then the per-map arrays (flat:
    :attr:`ExactReference._kernel_arrays`)."""
    runs, lists, shadows = (rows, cols), (first, count, used), (masks, made)
    vbits, tables = (ix, iy, outbits, tanbits), (tan, out)
    nv = vx.shape[0]
    px = np.concatenate((vx, np.array([sx, gx])))
    py = np.concatenate((vy, np.array([sy, gy])))
    g = np.full(nv + 2, np.inf)
    parent = -np.ones(nv + 2, np.int64)
    closed = np.zeros(nv + 2, np.bool_)
    start, goal = nv, nv + 1
    st = (g, parent, closed, px, py, goal, occ, pats, nv, tables[0], tables[1],
          shadows[0], shadows[1], runs)
    shadows[1][start] = shadows[1][goal] = False  # made when first needed
    g[start] = 0.0
    heap = [(math.hypot(gx - sx, gy - sy), np.int64(start))]
    while len(heap) > 0:
        f, c = heapq.heappop(heap)
        if closed[c]:
            continue
        closed[c] = True
        if c == goal:
            break
        if c == start:
            _expand_start(st, vbits, tmp, heap)
        else:
            edges = _expand_vertex(st, vbits, c, heap, lists, edges, tmp, budget)
    return g[goal], _chain(parent, px, py, goal), edges


@njit(cache=True)
def _chain(parent, px, py, goal):
    """Cell coordinates ``(K, 2)`` of the path from the start to ``goal`` by ``parent``
    links (``(0, 2)`` when the goal was not reached)."""
    if parent[goal] < 0:
        return np.zeros((0, 2))
    count = 1
    node = goal
    while parent[node] >= 0:
        node = parent[node]
        count += 1
    cells = np.empty((count, 2))
    node = goal
    for k in range(count - 1, -1, -1):
        cells[k, 0], cells[k, 1] = px[node], py[node]
        node = parent[node]
    return cells


# ---------------------------------------------------------------------------- public API
def _in_wall(occ: np.ndarray, x: float, y: float) -> bool:
    """Whether cell-coordinate point (x, y) lies in the interior of the union of blocked
    cells: every cell whose closure holds it is in the map and blocked."""
    h, w = occ.shape
    fx, fy = math.floor(x), math.floor(y)
    cols = (fx - 1, fx) if x == fx else (fx,)
    rows = (fy - 1, fy) if y == fy else (fy,)
    for i in cols:
        if not 0 <= i < w:
            return False
        for j in rows:
            if not (0 <= j < h and occ[j, i]):
                return False
    return True


class ExactReference:
    """Per-map precomputation (vertices, patterns) for many exact shortest-path queries.

    ``occupied[y, x]`` bool (row 0 lowest), ``cell`` m per cell, ``origin`` world (x, y) of
    the centre of cell (0, 0).  :meth:`path` answers one query.

    The reference learns its visibility graph as it answers: the first time a vertex is
    expanded (in any query) its neighbour list is made and kept, so later queries on the same
    map expand it without line-of-sight walks (answers are the same as a fresh reference's).
    The lists hold at most :data:`EDGES_KEPT` vertex ids in all (:attr:`cached_edges` so
    far); past that, vertices are expanded without keeping their lists.  One reference may
    be shared by threads: searches take turns on a lock (they would hold the GIL anyway).
    """

    def __init__(self, occupied, cell: float = 1.0, origin=(0.0, 0.0)):
        self.occupied, self.cell = checked_map(occupied, cell)
        self.origin = world_point(origin, "origin")
        # The search runs on the map ringed by one blocked cell (the outside is blocked), so
        # internal cell coordinates are shifted by one.
        self._walled = np.pad(self.occupied, 1, constant_values=True)
        self._vx, self._vy, self._pats = _vertices(self._walled, _table())
        self._runs = _run_tables(self._walled)
        tan, out = _class_table()
        self._vbits = (self._vx.astype(np.int64), self._vy.astype(np.int64),
                       _class_bits(self._pats, out), _class_bits(self._pats, tan))
        self._discs: dict[float, DiscReference] = {}
        # Each vertex's neighbour list (the vertices in sight and tangent at both ends), made
        # on its first expansion and kept for every later query: entries first[v] ..
        # first[v] + count[v] - 1 of the store of vertex ids; first[v] = -1 not made yet.
        # The store grows by doubling up to EDGES_KEPT entries.  Searches mutate it, so
        # they hold the lock (they hold the GIL anyway: numba code without nogil).
        nv = self.vertex_count
        self._lists = (np.full(nv, -1, np.int64), np.zeros(nv, np.int64),
                       np.zeros(1, np.int64))
        size = min(EDGES_KEPT, max(4096, 16 * nv))
        self._edges = np.empty(size, np.int32)
        self._tmp = np.empty(max(nv, 1), np.int32)
        # Each vertex's shadow mask (a sight prefilter, the same for every query), made on
        # first use and kept; rows nv, nv + 1: the start's and the goal's, made per query.
        # (masks, made); searches hold the lock.
        self._shadows = (np.zeros((nv + 2, SHADOW_WORDS), np.uint64),
                         np.zeros(nv + 2, np.bool_))
        self._lock = threading.Lock()
        # the kernel's per-map array arguments, in its order
        self._kernel_arrays: tuple[np.ndarray, ...] = (
            self._walled, *self._runs, self._vx, self._vy, self._pats, tan, out,
            *self._lists, self._tmp, *self._shadows, *self._vbits)

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        del state["_lock"]  # a lock does not pickle; a copy gets its own
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._lock = threading.Lock()

    def disc(self, radius: float) -> DiscReference:
        """The :class:`~prfplan.grid.exact_disc.DiscReference` of this map for ``radius``
        (m, finite and > 0), built on first use and kept."""
        found = self._discs.get(radius)
        if found is None:
            found = DiscReference(self.occupied, self.cell,
                                  (float(self.origin[0]), float(self.origin[1])),
                                  float(radius))
            if len(self._discs) >= DISCS_KEPT:
                self._discs.clear()
            self._discs[radius] = found
        return found

    @property
    def vertex_count(self) -> int:
        return int(self._vx.shape[0])

    def _to_cells(self, p: np.ndarray, name: str) -> tuple[float, float]:
        # scalar arithmetic (the same IEEE operations as on arrays, without their overhead)
        px, py = p.tolist()
        ox, oy = self.origin.tolist()
        ux = (px - ox) / self.cell + 0.5
        uy = (py - oy) / self.cell + 0.5
        h, w = self.occupied.shape
        if not (0 <= ux <= w and 0 <= uy <= h):
            require(False, name, f"a point inside the map rectangle ({self._extent()})",
                    tuple(p))
        if _in_wall(self._walled, ux + 1.0, uy + 1.0):
            require(False, name,
                    "a point not inside a blocked cell (or a wall between blocked cells)",
                    tuple(p))
        return ux, uy

    def _extent(self) -> str:
        h, w = self.occupied.shape
        x0, y0 = self.origin - 0.5 * self.cell
        return f"x {x0:g}..{x0 + w * self.cell:g}, y {y0:g}..{y0 + h * self.cell:g}"

    def path(self, start, goal, *, radius: float = 0.0) -> ExactPath:
        """Shortest path from world ``start`` to ``goal`` (m); see the module docstring.
        ``radius`` (m) > 0: a disc robot's centre path instead
        (:class:`prfplan.grid.exact_disc.DiscReference`, built once per radius)."""
        if radius != 0:
            return self.disc(radius).path(start, goal)
        sx, sy = self._to_cells(world_point(start, "start"), "start")
        gx, gy = self._to_cells(world_point(goal, "goal"), "goal")
        if (sx, sy) == (gx, gy):
            return ExactPath(0.0, np.array([start, goal], dtype=float).reshape(2, 2))
        memo = _MEMO.get()
        if memo is None:
            return self._search(sx, sy, gx, gy)
        key = (id(self), sx, sy, gx, gy)
        found = memo.get(key)
        if found is None:
            found = self._search(sx, sy, gx, gy)
            if len(memo) >= RECENT_QUERIES:
                memo.clear()
            memo[key] = found
        return found

    @property
    def cached_edges(self) -> int:
        """Neighbour-list entries kept so far (at most :data:`EDGES_KEPT`)."""
        return int(self._lists[2][0])

    def _search(self, sx: float, sy: float, gx: float, gy: float) -> ExactPath:
        with self._lock:
            length, cells, self._edges = _search(
                sx + 1.0, sy + 1.0, gx + 1.0, gy + 1.0, self._edges, EDGES_KEPT,
                *self._kernel_arrays)
        if not math.isfinite(length):
            return ExactPath(math.inf, np.zeros((0, 2)))
        points = self.origin + (cells - 1.5) * self.cell
        points.flags.writeable = False  # answers are shared by the memo of recent queries
        return ExactPath(float(length) * self.cell, points)


def exact_shortest_path(
    occupied, start, goal, cell: float = 1.0, origin=(0.0, 0.0), *, radius: float = 0.0
) -> ExactPath:
    """Exact Euclidean shortest path among the blocked squares (thin wrapper over
    :class:`ExactReference`)."""
    return ExactReference(occupied, cell, origin).path(start, goal, radius=radius)


@cache
def _table() -> np.ndarray:
    """:func:`_vertex_table`, computed on first use (not at import: it is compiled code,
    and importing the planner must not set numba up)."""
    return _vertex_table()


@cache
def _class_table() -> tuple[np.ndarray, np.ndarray]:
    """:func:`_class_tables`, computed on first use (like :func:`_table`)."""
    return _class_tables()


@njit(cache=True)
def segment_visible(occ, px, py, qx, qy):
    """Exact line of sight between two points in **cell coordinates** (cell ``(i, j)`` centred
    on ``(i, j)``, ``occ[y, x]`` bool): True iff the segment stays in the map rectangle and
    never meets the interior of the union of blocked squares (numba; callable from jitted
    code).  Touching edges and corners, and passing through the single shared corner of two
    diagonally touching squares, is allowed."""
    h, w = occ.shape
    ax, ay, bx, by = px + 0.5, py + 0.5, qx + 0.5, qy + 0.5
    if min(ax, bx) < 0.0 or min(ay, by) < 0.0 or max(ax, bx) > w or max(ay, by) > h:
        return False
    return _los(occ, ax, ay, bx, by)
