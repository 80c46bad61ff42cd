"""The exact reference optimum for a disc robot: shortest path of a disc among grid squares.

What.  The same world as :mod:`prfplan.grid.exact` (``occupied[row = y, col = x]`` blocked
cells, closed squares of side ``cell`` m, everything outside the map rectangle blocked), and a
disc robot of any radius ``radius > 0`` (m): its centre must keep a distance of at least
``radius`` from every blocked square and from the outside.  Such a centre path is a chain of
straight segments and circular arcs of radius ``radius`` around the convex corners of the
blocked region (a lattice point with exactly one blocked cell among the four around it; the
arc lies in the diagonally opposite quadrant): a taut path only wraps convex parts of the
grown region, and those are parts of these quarter arcs (the other lattice points, such as a
checkerboard's corners, give concave notches, never wrapped).

Method.  The tangent graph: nodes are start, goal and the tangent points on those corner arcs;
edges are the straight tangents (start / goal to a circle, and the four common tangents of two
circles) whose both ends lie on the arcs and whose segment, ends included, keeps the clearance
from every square (a compiled walk over the cells within ``floor(r) + 1`` cells of the
segment, exact segment-to-square distances), and the arcs between consecutive nodes on one
corner circle.  Below half a cell a quarter arc cannot come nearer than ``radius`` to any
square but its own, so every such arc piece is an edge (:data:`FREE_ARC_CELLS`); from half a
cell on the grown squares merge and an arc piece is an edge only if it keeps the clearance
from every square (exact arc-to-square distances: :func:`_arc_box_distance`).  Every graph
path is then a feasible centre path and the shortest centre path is one of them, so Dijkstra
(scipy) gives the optimum; a radius too large for the map gives unreachable ends (inf).
Clearances are checked with a relative tolerance of :data:`CLEARANCE_RTOL` (tangent segments
touch the grown squares).  The circle-to-circle tangents are built once per map
(:class:`DiscReference`); at most :data:`MAX_CIRCLES` corners are accepted, since the build is
quadratic in them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from prfplan.errors import LimitError, require
from prfplan.grid.exact_path import ExactPath, checked_map, world_point

__all__ = ["CLEARANCE_RTOL", "FREE_ARC_CELLS", "MAX_CIRCLES", "DiscReference"]

#: Relative slack of the clearance test (a tangent touches a grown square exactly).
CLEARANCE_RTOL = 1e-9
#: Radii (cells) below which every quarter arc is free (no arc is checked; module docstring).
FREE_ARC_CELLS = 0.5
#: Corner circles accepted per map (the circle-to-circle tangents are quadratic in them).
MAX_CIRCLES = 2000
#: Circle pairs whose tangents are built at a time (bounds the build's memory).
PAIR_BLOCK = 50_000
#: Points per quarter arc in the returned polyline.
ARC_POINTS = 16

# the quadrant (start angle of the 90-degree arc) facing away from the one blocked cell,
# indexed by which of the four cells around the corner is blocked: LL, LR, UL, UR
_ARC_START = np.array([0.0, 0.5 * math.pi, 1.5 * math.pi, math.pi])


@njit(cache=True, nogil=True)
def _box_distance(ax, ay, bx, by, x0, y0):  # pragma: no cover - compiled
    """Distance from segment a-b to the unit square [x0, x0 + 1] x [y0, y0 + 1]."""
    x1 = x0 + 1.0
    y1 = y0 + 1.0
    # does the segment meet the square? (Liang-Barsky clip)
    t0, t1 = 0.0, 1.0
    ex, ey = bx - ax, by - ay
    meets = True
    for p, e, lo, hi in ((ax, ex, x0, x1), (ay, ey, y0, y1)):
        if e == 0.0:
            if p < lo or p > hi:
                meets = False
        else:
            ta, tb = (lo - p) / e, (hi - p) / e
            if ta > tb:
                ta, tb = tb, ta
            t0, t1 = max(t0, ta), min(t1, tb)
    if meets and t0 <= t1:
        return 0.0
    best = math.inf
    for px, py in ((ax, ay), (bx, by)):  # segment ends to the square
        dx = max(x0 - px, 0.0, px - x1)
        dy = max(y0 - py, 0.0, py - y1)
        best = min(best, math.hypot(dx, dy))
    dd = ex * ex + ey * ey
    if dd > 0.0:
        for cx, cy in ((x0, y0), (x1, y0), (x0, y1), (x1, y1)):  # square corners to it
            t = min(max(((cx - ax) * ex + (cy - ay) * ey) / dd, 0.0), 1.0)
            best = min(best, math.hypot(cx - ax - t * ex, cy - ay - t * ey))
    return best


@njit(cache=True, nogil=True)
def _clear(occ, ax, ay, bx, by, r):  # pragma: no cover - compiled
    """Does segment a-b (cell coordinates of the padded map) keep distance >= r from every
    blocked cell?  Walks the cells within ``k = floor(r) + 1`` cells of the segment (one cell
    for r < 1), column by column (or row by row, along its longer axis): a cell within r of
    the segment lies within k columns of its x range, and within k rows of its y range over
    those columns."""
    h, w = occ.shape
    k = int(math.floor(r)) + 1
    fk = float(k)
    steep = abs(by - ay) > abs(bx - ax)
    if steep:  # walk rows: swap the axes
        ax, ay, bx, by = ay, ax, by, bx
    if ax > bx:
        ax, ay, bx, by = bx, by, ax, ay
    slope = (by - ay) / (bx - ax) if bx > ax else 0.0
    for i in range(int(math.floor(ax)) - k, int(math.floor(bx)) + k + 1):
        xa = min(max(float(i) - fk, ax), bx)
        xb = min(max(float(i) + 1.0 + fk, ax), bx)
        ya, yb = ay + slope * (xa - ax), ay + slope * (xb - ax)
        for j in range(int(math.floor(min(ya, yb))) - k, int(math.floor(max(ya, yb))) + k + 1):
            row, col = (i, j) if steep else (j, i)
            if 0 <= row < h and 0 <= col < w and occ[row, col]:
                x0, y0 = (float(j), float(i)) if steep else (float(i), float(j))
                if steep:
                    d = _box_distance(ay, ax, by, bx, x0, y0)
                else:
                    d = _box_distance(ax, ay, bx, by, x0, y0)
                if d < r:
                    return False
    return True


@njit(cache=True, nogil=True)
def _clear_all(occ, seg, r):  # pragma: no cover - compiled
    out = np.empty(seg.shape[0], np.bool_)
    for k in range(seg.shape[0]):
        out[k] = _clear(occ, seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3], r)
    return out


@njit(cache=True, nogil=True)
def _crossings(cand, n, cu, cv, r, e, lo, hi, vertical):  # pragma: no cover - compiled
    """Append to ``cand[n:]`` the angles where the circle (centre ``(cu, cv)`` in the
    edge's own axes, u across it, v along it) crosses the edge ``u = e``, ``v`` in
    ``[lo, hi]``; returns the new count."""
    du = e - cu
    if abs(du) <= r:
        s = math.sqrt(max(r * r - du * du, 0.0))
        for v in (cv - s, cv + s):
            if lo <= v <= hi:
                cand[n] = math.atan2(v - cv, du) if vertical else math.atan2(du, v - cv)
                n += 1
    return n


@njit(cache=True, nogil=True)
def _arc_box_distance(cx, cy, r, t0, span, x0, y0):  # pragma: no cover - compiled
    """Distance from the arc ``c + r (cos t, sin t)``, ``t`` in ``[t0, t0 + span]``
    (``0 <= span <= 2 pi``), to the unit square [x0, x0 + 1] x [y0, y0 + 1].  Where the arc
    keeps off the square, the distance from its points to the convex square is smallest at
    an arc end, at an angle whose ray from c points at a square corner, or at an axis angle
    (the nearest point inside an edge lies along an axis); where it meets the square, a point
    where the circle crosses an edge (or an end) is in it.  These candidates inside the arc's
    range are evaluated."""
    x1 = x0 + 1.0
    y1 = y0 + 1.0
    cand = np.empty(18)
    cand[0] = t0
    cand[1] = t0 + span
    n = 2
    for qx, qy in ((x0, y0), (x1, y0), (x0, y1), (x1, y1)):  # rays towards the corners
        cand[n] = math.atan2(qy - cy, qx - cx)
        n += 1
    for m in range(4):  # axis angles
        cand[n] = 0.5 * math.pi * m
        n += 1
    for e in (x0, x1):  # the circle crosses a vertical edge, or a horizontal one
        n = _crossings(cand, n, cx, cy, r, e, y0, y1, True)
    for e in (y0, y1):
        n = _crossings(cand, n, cy, cx, r, e, x0, x1, False)
    best = math.inf
    for k in range(n):
        t = cand[k]
        if k >= 2 and (t - t0) % (2.0 * math.pi) > span:
            continue  # outside the arc's range
        px = cx + r * math.cos(t)
        py = cy + r * math.sin(t)
        dx = max(x0 - px, 0.0, px - x1)
        dy = max(y0 - py, 0.0, py - y1)
        best = min(best, math.hypot(dx, dy))
    return best


@njit(cache=True, nogil=True)
def _arcs_clear(occ, centres, t0, span, r, clearance):  # pragma: no cover - compiled
    """Per arc ``k`` (radius r about ``centres[k]``, angles ``[t0[k], t0[k] + span[k]]``):
    does it keep distance >= ``clearance`` from every blocked cell?  Examines the cells
    within ``r + clearance`` of the centre's lattice point."""
    h, w = occ.shape
    out = np.empty(centres.shape[0], np.bool_)
    reach = r + clearance
    for k in range(centres.shape[0]):
        cx, cy = centres[k, 0], centres[k, 1]
        ok = True
        for row in range(max(int(math.floor(cy - reach)) - 1, 0),
                         min(int(math.floor(cy + reach)) + 1, h - 1) + 1):
            for col in range(max(int(math.floor(cx - reach)) - 1, 0),
                             min(int(math.floor(cx + reach)) + 1, w - 1) + 1):
                if occ[row, col] and _arc_box_distance(cx, cy, r, t0[k], span[k], float(col),
                                                       float(row)) < clearance:
                    ok = False
                    break
            if not ok:
                break
        out[k] = ok
    return out


def _on_arc(theta: np.ndarray, start: np.ndarray) -> np.ndarray:
    """Is angle ``theta`` (rad) on the quarter arc ``[start, start + pi/2]``? (tolerant)"""
    rel = np.mod(theta - start, 2.0 * math.pi)
    return (rel <= 0.5 * math.pi + 1e-12) | (rel >= 2.0 * math.pi - 1e-12)


@dataclass(frozen=True)
class _Tangents:
    """Straight candidate edges: ends ``(n, 2)`` each, circles (-1: start/goal), angles."""

    a: np.ndarray
    b: np.ndarray
    circle_a: np.ndarray
    circle_b: np.ndarray
    angle_a: np.ndarray
    angle_b: np.ndarray


def _point_tangents(p: np.ndarray, centres: np.ndarray, starts: np.ndarray, r: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """From point ``p`` to every circle: tangent points ``(2V, 2)``, circle ids, angles
    (those on the circles' arcs only)."""
    d = p[None, :] - centres
    dist = np.hypot(d[:, 0], d[:, 1])
    ok = dist > r
    base = np.arctan2(d[:, 1], d[:, 0])
    alpha = np.arccos(np.clip(r / np.where(ok, dist, 1.0), -1.0, 1.0))
    ids = np.concatenate((np.arange(len(centres)), np.arange(len(centres))))
    theta = np.concatenate((base + alpha, base - alpha))
    keep = np.concatenate((ok, ok)) & _on_arc(theta, starts[ids])
    ids, theta = ids[keep], theta[keep]
    points = centres[ids] + r * np.column_stack((np.cos(theta), np.sin(theta)))
    return points, ids, theta


def _pair_tangents(centres: np.ndarray, starts: np.ndarray, r: float, i: np.ndarray,
                   j: np.ndarray) -> list[tuple[np.ndarray, ...]]:
    """The common tangents of the circle pairs ``(i, j)`` whose both ends lie on the arcs,
    as ``(circle_a, circle_b, angle_a, angle_b)`` per family: outer +, outer -, inner +,
    inner -."""
    d = centres[j] - centres[i]
    dist = np.hypot(d[:, 0], d[:, 1])
    base = np.arctan2(d[:, 1], d[:, 0])
    parts = []
    for side in (1.0, -1.0):  # outer tangents: both ends at base +- pi/2
        th = base + side * 0.5 * math.pi
        parts.append((i, j, th, th))
    inner = dist > 2.0 * r
    beta = np.arccos(np.clip(2.0 * r / np.where(inner, dist, 1.0), -1.0, 1.0))
    for side in (1.0, -1.0):  # inner tangents cross between the circles
        parts.append((i[inner], j[inner], (base + side * beta)[inner],
                      (base + math.pi + side * beta)[inner]))
    return [tuple(x[_on_arc(ta, starts[ci]) & _on_arc(tb, starts[cj])]
                  for x in (ci, cj, ta, tb)) for ci, cj, ta, tb in parts]


def _circle_tangents(centres: np.ndarray, starts: np.ndarray, r: float,
                     walled: np.ndarray) -> _Tangents:
    """The common tangents of every pair of circles whose both ends lie on the arcs and
    whose segment keeps the clearance (in the order: family, then pair ``i < j``).  The
    pairs are taken about :data:`PAIR_BLOCK` at a time, so the candidates of all pairs
    (quadratic in the circles) are never held at once."""
    n = len(centres)
    found: list[list[tuple[np.ndarray, ...]]] = [[], [], [], []]
    row = 0
    while row < n - 1:
        rows = [row]
        size = n - 1 - row
        while rows[-1] + 1 < n - 1 and size + n - 2 - rows[-1] <= PAIR_BLOCK:
            rows.append(rows[-1] + 1)
            size += n - 1 - rows[-1]
        i = np.repeat(np.asarray(rows), [n - 1 - k for k in rows])
        j = np.concatenate([np.arange(k + 1, n) for k in rows])
        for family, (ci, cj, ta, tb) in enumerate(_pair_tangents(centres, starts, r, i, j)):
            a = centres[ci] + r * np.column_stack((np.cos(ta), np.sin(ta)))
            b = centres[cj] + r * np.column_stack((np.cos(tb), np.sin(tb)))
            ok = _clear_all(walled, np.ascontiguousarray(np.hstack((a, b))),
                            r * (1.0 - CLEARANCE_RTOL))
            found[family].append((a[ok], b[ok], ci[ok], cj[ok], ta[ok], tb[ok]))
        row = rows[-1] + 1
    blocks = [block for family in found for block in family]
    if not blocks:
        return _Tangents(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0, np.int64),
                         np.zeros(0, np.int64), np.zeros(0), np.zeros(0))
    return _Tangents(*(np.concatenate([block[k] for block in blocks]) for k in range(6)))


@dataclass(frozen=True, eq=False)
class DiscReference:
    """Per-map tangent graph of a disc robot (module docstring); :meth:`path` answers
    queries.  ``occupied[y, x]`` bool, ``cell`` m, ``origin`` the centre of cell (0, 0),
    ``radius`` m, finite and > 0."""

    occupied: np.ndarray = field(repr=False)
    cell: float
    origin: tuple[float, float]
    radius: float
    _walled: np.ndarray = field(init=False, repr=False)
    _centres: np.ndarray = field(init=False, repr=False)
    _starts: np.ndarray = field(init=False, repr=False)
    _edges: _Tangents = field(init=False, repr=False)

    def __post_init__(self) -> None:
        occ, cell = checked_map(self.occupied, self.cell)
        r = self.radius / cell
        require(math.isfinite(r) and r > 0.0, "radius", "a finite number > 0 (m)",
                self.radius)
        walled = np.pad(occ, 1, constant_values=True)
        blocked = np.stack((walled[:-1, :-1], walled[:-1, 1:], walled[1:, :-1], walled[1:, 1:]))
        single = blocked.sum(axis=0) == 1  # [q, p]: the corner (p + 1, q + 1) of the padded map
        q, p = np.nonzero(single)
        a, b = p + 1, q + 1
        if len(a) > MAX_CIRCLES:
            raise LimitError(f"occupied: expected at most {MAX_CIRCLES} convex corners for the "
                             f"disc reference, found {len(a)}")
        which = np.argmax(blocked[:, q, p], axis=0)
        centres = np.column_stack((a, b)).astype(float)
        starts = _ARC_START[which]
        kept = _circle_tangents(centres, starts, r, walled)
        object.__setattr__(self, "occupied", occ)
        object.__setattr__(self, "cell", cell)
        object.__setattr__(self, "_walled", walled)
        object.__setattr__(self, "_centres", centres)
        object.__setattr__(self, "_starts", starts)
        object.__setattr__(self, "_edges", kept)

    @property
    def circle_count(self) -> int:
        return int(len(self._centres))

    def _to_cells(self, p, name: str) -> np.ndarray:
        q = world_point(p, name)
        return (q - np.asarray(self.origin, float)) / self.cell + 1.5  # padded cell coords

    def _free(self, u: np.ndarray) -> bool:
        h, w = self.occupied.shape
        if not (1.0 <= u[0] <= w + 1.0 and 1.0 <= u[1] <= h + 1.0):
            return False  # outside the map (the padded ring alone is only one cell thick)
        r = self.radius / self.cell * (1.0 - CLEARANCE_RTOL)
        return bool(_clear_all(self._walled, np.array([[u[0], u[1], u[0], u[1]]]), r)[0])

    def path(self, start, goal) -> ExactPath:
        """Shortest centre path from world ``start`` to ``goal`` (m); ``length`` inf when
        an end is too near an obstacle (or outside the map) or the goal is unreachable."""
        s, g = self._to_cells(start, "start"), self._to_cells(goal, "goal")
        if not (self._free(s) and self._free(g)):
            return ExactPath(math.inf, np.zeros((0, 2)))
        r = self.radius / self.cell
        e = self._edges
        ps, cs, ts = _point_tangents(s, self._centres, self._starts, r)
        pg, cg, tg = _point_tangents(g, self._centres, self._starts, r)
        # straight edges: circle-circle (map), start-circle, goal-circle, start-goal
        a = np.vstack((e.a, np.repeat(s[None], len(ps), 0), np.repeat(g[None], len(pg), 0),
                       s[None]))
        b = np.vstack((e.b, ps, pg, g[None]))
        n_map = len(e.a)
        fresh = np.ascontiguousarray(np.hstack((a[n_map:], b[n_map:])))
        ok = np.concatenate((np.ones(n_map, bool),
                             _clear_all(self._walled, fresh, r * (1.0 - CLEARANCE_RTOL))))
        # node ids: 0 start, 1 goal, then one node per end of a straight edge on a circle
        m = len(a)
        circle_a = np.concatenate((e.circle_a, np.full(len(ps) + len(pg) + 1, -1)))
        circle_b = np.concatenate((e.circle_b, cs, cg, [-1]))
        angle_a = np.concatenate((e.angle_a, np.zeros(len(ps) + len(pg) + 1)))
        angle_b = np.concatenate((e.angle_b, ts, tg, [0.0]))
        node_a = np.concatenate((2 + np.arange(n_map), np.zeros(len(ps), int),
                                 np.ones(len(pg), int), [0]))
        node_b = 2 + m + np.arange(m)
        node_b[-1] = 1  # the start-goal edge ends at the goal
        u, v = node_a[ok], node_b[ok]
        w = np.hypot(*(b[ok] - a[ok]).T)
        # arcs: consecutive nodes (by angle from the arc's start) on each circle
        on_circle = np.concatenate((np.flatnonzero(ok & (circle_a >= 0)),
                                    m + np.flatnonzero(ok & (circle_b >= 0))))
        ids = np.concatenate((node_a, node_b))[on_circle]
        circ = np.concatenate((circle_a, circle_b))[on_circle]
        ang = np.concatenate((angle_a, angle_b))[on_circle]
        rel = np.mod(ang - self._starts[circ] + 1e-12, 2.0 * math.pi) - 1e-12
        order = np.lexsort((rel, circ))
        ids, circ, rel = ids[order], circ[order], rel[order]
        same = circ[1:] == circ[:-1]
        span = np.maximum(np.diff(rel)[same], 0.0)
        if r >= FREE_ARC_CELLS:  # the arc piece may pass near another square: check it
            arc_c = circ[:-1][same]
            free = _arcs_clear(self._walled, np.ascontiguousarray(self._centres[arc_c]),
                               self._starts[arc_c] + rel[:-1][same], span, r,
                               r * (1.0 - CLEARANCE_RTOL))
        else:  # below half a cell a quarter arc keeps r from every other square
            free = np.ones(len(span), bool)
        u = np.concatenate((u, ids[:-1][same][free]))
        v = np.concatenate((v, ids[1:][same][free]))
        w = np.concatenate((w, r * span[free]))
        # scipy.sparse takes ~0.5 s to import: only a disc query needs it
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import dijkstra

        n_nodes = 2 + 2 * m
        graph = coo_matrix((w + 1e-300, (u, v)), shape=(n_nodes, n_nodes)).tocsr()
        dist, pred = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
        if not math.isfinite(dist[1]):
            return ExactPath(math.inf, np.zeros((0, 2)))
        where = np.zeros((n_nodes, 2))
        where[0], where[1] = s, g
        node_circle = np.full(n_nodes, -1)
        node_angle = np.zeros(n_nodes)
        for node, point, circle, angle in ((node_a, a, circle_a, angle_a),
                                           (node_b, b, circle_b, angle_b)):
            tangent = node >= 2  # the ends of straight edges on circles (not start / goal)
            where[node[tangent]] = point[tangent]
            node_circle[node[tangent]] = circle[tangent]
            node_angle[node[tangent]] = angle[tangent]
        chain = [1]
        while chain[-1] != 0:
            chain.append(int(pred[chain[-1]]))
        chain.reverse()
        points = [where[0]]
        for p, q in zip(chain[:-1], chain[1:], strict=True):
            c = node_circle[p]
            if c >= 0 and c == node_circle[q] and not np.allclose(where[p], where[q], atol=0):
                points.extend(self._arc(c, node_angle[p], node_angle[q], r)[1:])
            else:
                points.append(where[q])
        cells = np.asarray(points, float)
        world = np.asarray(self.origin, float) + (cells - 1.5) * self.cell
        world[0], world[-1] = np.asarray(start, float), np.asarray(goal, float)
        return ExactPath(float(dist[1]) * self.cell, world)

    def _arc(self, c: int, t0: float, t1: float, r: float) -> list[np.ndarray]:
        start = self._starts[c]
        a0 = np.mod(t0 - start + 1e-12, 2.0 * math.pi) - 1e-12
        a1 = np.mod(t1 - start + 1e-12, 2.0 * math.pi) - 1e-12
        n = max(2, int(math.ceil(abs(a1 - a0) / (0.5 * math.pi) * ARC_POINTS)) + 1)
        th = start + np.linspace(a0, a1, n)
        return list(self._centres[c] + r * np.column_stack((np.cos(th), np.sin(th))))
