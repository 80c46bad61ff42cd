"""``curve="smooth"``: relax the PRF control polygon, then blend it with G2 spirals.

The PRF legs (lattice nodes, engines) stay the feasible backbone.  Their joined node
sequence, per pair of consecutive route points, is

1. *shortcut* (:func:`shortcut`): from each kept point, greedily to the farthest node in
   exact line of sight (the world's checker at the required clearance);
2. *tightened* (:func:`tighten`): a few sweeps move every interior vertex towards the
   segment joining its neighbours, as far as both adjacent segments stay certified
   (bisection on the move fraction), so the polyline approaches the taut (shortest) path
   of the PRF route's homotopy class, touching obstacle corners;
3. *smoothed* (:func:`prfplan.curve.smooth.smooth_route`): straight segments joined by
   G2 cubic spiral pairs, every piece certified like a BC-PRF piece
   (:func:`prfplan.curve.bcprf.certify_piece`), with ``min_turn_radius`` (default one
   cell) and ``slack = tolerance + cell / SLACK_CELL_FRACTION`` outside every vertex:
   the tolerance pays for the certification's chord bound, the small extra keeps the
   curve off the obstacles the taut polyline touches.  Steps 1 and 2 keep that same
   margin beyond the required clearance, so the polygon never threads a zero-width
   pinch (two blocked squares meeting at a corner) that a smooth curve could not pass.

For a point robot among exactly the grid's blocked squares (``world.occupancy_only``,
required clearance 0) the polygon of steps 1-2 is replaced, when possible, by the exact
Euclidean shortest path (:func:`taut_route`: the pinch-closed exact reference of
:mod:`prfplan.planner.optimal`).  On legs cut along that optimum (``legs="optimal"``)
it is always used: a leg's PRF path may pass an obstacle inside its corridor on the other
side, and following it cost up to 16 % of length.  On the paper's legs it is used only
when it passes every obstacle on the same side as the PRF route (:func:`same_way_round`),
so the curve still follows the route.
Where the exact path with the pinches *open* is shorter (it passes diagonal pinches),
it is split at each pinch (:func:`pinch_gates`) and the curve runs through the pinch
on a straight piece ending exactly at the shared corner (fixed route points of
:func:`~prfplan.curve.smooth.smooth_route`; the blends sit before and after it); the
shorter certified of the two curves is kept.  When neither certifies, the relaxed
polygon is used as before.  A point robot's failing pieces are located at the
blocked-square corner they cut (:func:`square_corner`), so the repair puts back the
touched corner on the right side.  A robot with clearance > 0 always uses steps 1-3.

All checks are vectorised: the checkers take many segments per call.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass

import numpy as np

from prfplan.curve.bcprf import certify_piece, join_samples
from prfplan.curve.bezier import BezierCurve, trusted_curve
from prfplan.curve.collision import Checker
from prfplan.curve.fused import certify_rows_occupancy
from prfplan.curve.occupancy import OccupancyChecker
from prfplan.curve.smooth import Certify, CertifyBatch, max_piece_curvature, smooth_route
from prfplan.errors import InputError
from prfplan.grid.cache import GridCache
from prfplan.grid.exact import ExactPath, ExactReference
from prfplan.grid.lattice import Grid
from prfplan.planner.optimal import (
    diagonal_pinches,
    exact_reference,
    obstacle_points,
    open_reference,
)
from prfplan.planner.world import PlanningWorld

#: slack of the smooth curve outside each relaxed vertex: ``tolerance + cell / this``
SLACK_CELL_FRACTION = 50.0
#: tightening sweeps and bisection steps per sweep
SWEEPS = 16
#: before tightening, segments are cut to at most this many cells
SUBDIVIDE_CELLS = 2.0
BISECTIONS = 10
#: repair rounds allowed to :func:`smooth_route`
MAX_REPAIRS = 12
#: loop vertices x obstacle points per winding-number batch (memory bound)
WINDING_CHUNK = 200_000
#: half-length (cells) of the straight piece through a pinch, at most
GATE_CELLS = 0.5
#: least |component| of a pinch gate's unit direction (keeps it inside the free cone)
GATE_MIN_COMPONENT = 0.2


@dataclass(frozen=True, eq=False)
class SmoothFit:
    """The smooth curve of a whole plan: pieces in travel order, the certified samples
    (at most the sample spacing apart), and its metrics."""

    pieces: tuple[BezierCurve, ...]
    samples: np.ndarray
    ok: bool
    min_clearance: float
    length: float
    max_curvature: float
    radius_met: bool


def _violations(checker: Checker, points: np.ndarray, required: float) -> np.ndarray:
    """Per segment of ``points`` (S, 2): True where it is not certified at ``required``."""
    return np.asarray(checker.segment_violations(points, required), bool)


def visible(world: PlanningWorld, a: np.ndarray, b: np.ndarray,
            margin: float = 0.0) -> np.ndarray:
    """``(n,)`` True where segment ``a[k] -> b[k]`` clears the required clearance plus
    ``margin`` (m) (one checker call)."""
    if len(a) == 0:
        return np.zeros(0, bool)
    points = np.stack((a, b), axis=1).reshape(-1, 2)  # a0 b0 a1 b1 ...: even segments
    return ~_violations(world.checker, points, world.required + margin)[0::2]


def shortcut(world: PlanningWorld, nodes: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Greedy line-of-sight shortcut: from each kept node to the farthest visible one
    (clearing the required clearance plus ``margin`` m)."""
    nodes = np.asarray(nodes, float)
    kept = [0]
    i = 0
    while i < len(nodes) - 1:
        later = np.arange(i + 1, len(nodes))
        ok = visible(world, np.repeat(nodes[i:i + 1], len(later), axis=0), nodes[later],
                     margin)
        ok[0] = True  # the lattice edge itself is free (PRF), whatever rounding says
        i = int(later[np.flatnonzero(ok)[-1]])
        kept.append(i)
    return nodes[kept]


def _closest_on_chord(a: np.ndarray, v: np.ndarray, c: np.ndarray) -> np.ndarray:
    d = c - a
    dd = np.einsum("ij,ij->i", d, d)
    t = np.clip(np.einsum("ij,ij->i", v - a, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    return a + t[:, None] * d


def _both_visible(world: PlanningWorld, a: np.ndarray, m: np.ndarray,
                  c: np.ndarray, margin: float) -> np.ndarray:
    """Segments ``a->m`` and ``m->c`` of every triple certified?  With ``c[k] == a[k+1]``
    (every other vertex) the joining segments are degenerate, so one call suffices."""
    points = np.stack((a, m, c), axis=1).reshape(-1, 2)
    bad = _violations(world.checker, points, world.required + margin)
    n = len(a)
    return ~(bad[0::3][:n] | bad[1::3][:n])


def _drop_collinear(P: np.ndarray, eps: float) -> np.ndarray:
    while len(P) > 2:
        a, v, c = P[:-2], P[1:-1], P[2:]
        gap = np.hypot(*(_closest_on_chord(a, v, c) - v).T)
        flat = np.flatnonzero(gap <= eps)
        if flat.size == 0:
            break
        P = np.delete(P, flat[0] + 1, axis=0)
    return P


def tighten(world: PlanningWorld, P: np.ndarray, margin: float = 0.0, sweeps: int = SWEEPS,
            bisections: int = BISECTIONS) -> np.ndarray:
    """Pull every interior vertex towards its neighbours' chord while both adjacent
    segments clear the required clearance plus ``margin`` (m) (odd / even vertices
    alternately, all at once)."""
    P = np.asarray(P, float).copy()
    eps = 1e-9 * world.grid.cell
    for _ in range(sweeps):
        before = P.copy() if len(P) > 2 else None
        for parity in (1, 2):
            idx = np.arange(parity, len(P) - 1, 2)
            if idx.size == 0:
                continue
            a, v, c = P[idx - 1], P[idx], P[idx + 1]
            step = _closest_on_chord(a, v, c) - v
            lo = _both_visible(world, a, v + step, c, margin).astype(float)
            hi = np.ones(len(idx))
            for _b in range(bisections):
                mid = np.where(lo == 1.0, 1.0, 0.5 * (lo + hi))
                ok = _both_visible(world, a, v + mid[:, None] * step, c, margin)
                lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
            P[idx] = v + lo[:, None] * step
        P = _drop_collinear(P, eps)
        if before is not None and len(before) == len(P) \
                and np.abs(before - P).max() <= 1e-6 * world.grid.cell:
            break
    return P


def subdivide(P: np.ndarray, step: float) -> np.ndarray:
    """``P`` with points inserted so no segment is longer than ``step`` (m)."""
    out = [P[:1]]
    for a, b in zip(P[:-1], P[1:], strict=True):
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / step)))
        out.append(a + np.outer(np.arange(1, n + 1) / n, b - a))
    out[-1][-1] = P[-1]
    return np.vstack(out)


def relax(world: PlanningWorld, nodes: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """The relaxed control polygon of a node sequence: shortcut, subdivided (so vertices
    can slide onto the corners the taut path wraps), tightened, shortcut again and
    tightened once more, every segment clearing the required clearance plus ``margin``
    (m; a margin > 0 keeps the polygon out of the zero-width pinches between blocked
    squares that only touch at a corner, which no smooth curve can pass)."""
    P = shortcut(world, nodes, margin)
    P = tighten(world, subdivide(P, SUBDIVIDE_CELLS * world.grid.cell), margin)
    return tighten(world, shortcut(world, P, margin), margin)


def _length(P: np.ndarray) -> float:
    return float(np.hypot(*np.diff(P, axis=0).T).sum())


def _lattice_points(p: np.ndarray, q: np.ndarray) -> list[tuple[float, float]]:
    """Square corners ``(x, y)`` (integer corner coordinates, see :func:`pinch_gates`)
    on the segment ``p -> q`` (corner coordinates), ends included, in travel order.
    Plain float arithmetic on the two coordinates (numpy's operations, element by
    element: the same numbers as its vectorised form, which costs more on so few)."""
    px, py, qx, qy = float(p[0]), float(p[1]), float(q[0]), float(q[1])
    dx, dy = qx - px, qy - py
    start, end, delta = (px, qx, dx) if abs(dx) >= abs(dy) else (py, qy, dy)
    if delta == 0:
        return []
    lo, hi = sorted((start, end))
    first, last = math.ceil(lo - 1e-9), math.floor(hi + 1e-9)
    found = []
    for tick in range(first, last + 1):
        t = (float(tick) - start) / delta
        x, y = px + t * dx, py + t * dy
        rx, ry = float(round(x)), float(round(y))  # round half to even, as numpy's
        if abs(x - rx) <= 1e-9 and abs(y - ry) <= 1e-9:
            found.append((t, rx, ry))
    found.sort()
    return [(x, y) for _, x, y in found]


def _pinch_sign(occ: np.ndarray, a: int, b: int) -> tuple[int, int] | None:
    """At square corner ``(a, b)``: ``(sx, sy)`` with the free quadrants ``(sx, sy)`` and
    ``(-sx, -sy)`` when the other two are blocked (a diagonal pinch), else ``None``."""
    h, w = occ.shape

    def blocked(i: int, j: int) -> bool:
        return not (0 <= i < w and 0 <= j < h) or bool(occ[j, i])

    ll, lr, ul, ur = blocked(a - 1, b - 1), blocked(a, b - 1), blocked(a - 1, b), blocked(a, b)
    if ll and ur and not lr and not ul:
        return 1, -1
    if lr and ul and not ll and not ur:
        return 1, 1
    return None


def _gate_direction(sign: tuple[int, int], d_in: np.ndarray, d_out: np.ndarray) -> np.ndarray:
    """Unit direction through a pinch: the mean of the path's directions, pushed strictly
    inside the free cone (every component at least :data:`GATE_MIN_COMPONENT`)."""
    s = np.asarray(sign, float)
    mean = d_in + d_out
    if float(mean @ s) < 0:
        s = -s
    u = s * np.maximum(s * mean / max(float(np.hypot(*mean)), 1e-300), GATE_MIN_COMPONENT)
    return u / float(np.hypot(*u))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / max(float(np.hypot(*v)), 1e-300)


def pinch_gates(world: PlanningWorld, path: np.ndarray
                ) -> list[tuple[np.ndarray, list[int]]] | None:
    """Split an exact shortest path ``path`` ``(K, 2)`` (m) at the diagonal pinches it
    passes into routes for :func:`smooth_route`, each with its fixed points.

    At a pinch ``P`` (two blocked squares touching at one corner only) the curve must run
    straight: the route before it ends ``..., P - l u, P - l u / 2, P`` and the one after
    it starts ``P, P + l u / 2, P + l u, ...`` with those points fixed, ``u`` the gate
    direction (:func:`_gate_direction`) and ``l`` at most :data:`GATE_CELLS` cells (and
    0.4 of the path's distance to its neighbouring points).  The straight pieces end at
    ``P`` exactly, computed as the checker computes square corners, so they only touch the
    two squares.  ``None`` when the path passes no pinch."""
    grid = world.grid
    cell = float(grid.cell)
    origin = np.asarray(grid.origin, float)
    occ = np.asarray(grid.fault, bool)
    q = (path - origin) / cell + 0.5  # square corners at integers
    stops: list[tuple[int, np.ndarray, tuple[int, int]]] = []  # (segment, corner, sign)
    seen: list[tuple[float, float]] = []  # the stops' corners
    for k in range(len(q) - 1):
        here = (float(np.round(q[k, 0])), float(np.round(q[k, 1])))
        for c in _lattice_points(q[k], q[k + 1]):
            if k > 0 and c == here and seen and seen[-1] == c:
                continue
            sign = _pinch_sign(occ, int(c[0]), int(c[1]))
            if sign is not None and c not in seen:
                stops.append((k, np.array(c), sign))
                seen.append(c)
    if not stops:
        return None
    return _gate_routes(path, q, stops, origin, cell)


def _near(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    """``np.allclose(a, b, rtol=0, atol=tol)`` of two finite points (m)."""
    return abs(float(a[0]) - float(b[0])) <= tol and abs(float(a[1]) - float(b[1])) <= tol


def _gate_routes(path: np.ndarray, q: np.ndarray, stops, origin: np.ndarray,
                 cell: float) -> list[tuple[np.ndarray, list[int]]]:
    """The routes of :func:`pinch_gates` from its pinch ``stops``."""
    # the path's points with the pinches among them: (point m, is it a pinch, sign)
    points: list[tuple[np.ndarray, tuple[int, int] | None]] = [(path[0], None)]
    for k in range(len(path) - 1):
        inner = [s for s in stops if s[0] == k]
        for _, c, sign in inner:
            P = origin + (c - 0.5) * cell  # exactly as the checker computes corners
            if _near(P, points[-1][0], 1e-9 * cell):
                points[-1] = (P, sign)
            else:
                points.append((P, sign))
        end = path[k + 1]
        if not _near(end, points[-1][0], 1e-9 * cell):
            points.append((end, None))
    routes: list[tuple[np.ndarray, list[int]]] = []
    current: list[np.ndarray] = [points[0][0]]
    fixed: list[int] = []
    for k in range(1, len(points)):
        P, sign = points[k]
        if sign is None:
            current.append(P)
            continue
        nxt = points[k + 1][0]
        prev = points[k - 1][0]
        u = _gate_direction(sign, _unit(P - prev), _unit(nxt - P))
        ell = min(GATE_CELLS * cell, 0.4 * float(np.hypot(*(P - prev))),
                  0.4 * float(np.hypot(*(nxt - P))))
        fixed += [len(current), len(current) + 1]
        current += [P - ell * u, P - 0.5 * ell * u, P]
        routes.append((np.array(current), fixed))
        current, fixed = [P, P + 0.5 * ell * u, P + ell * u], [1, 2]
    routes.append((np.array(current), fixed))
    return routes


def point_robot_on_squares(world: PlanningWorld) -> bool:
    """A point robot (required clearance 0) among exactly the grid's blocked squares?"""
    return world.occupancy_only and world.required == 0.0


def square_corner(world: PlanningWorld, point: np.ndarray) -> np.ndarray:
    """The blocked-square corner nearest to ``point`` (m), or ``point`` itself when no
    blocked square meets that corner.  A curve that cuts into a square near a corner the
    taut route touches gets that corner back as its repair vertex (the point where the
    curve meets the square says little about the side to pass it on)."""
    grid = world.grid
    cell = grid.cell
    (ox, oy), (px, py) = np.asarray(grid.origin, float).tolist(), np.asarray(point, float).tolist()
    # the corner between nodes k and k + 1, in plain floats (numpy's operations)
    kx, ky = math.floor((px - ox) / cell), math.floor((py - oy) / cell)
    occ = np.asarray(grid.occupied if grid.occupied is not None else grid.fault, bool)
    h, w = occ.shape
    near = any(occ[j, i] for i in (kx, kx + 1) for j in (ky, ky + 1)
               if 0 <= i < w and 0 <= j < h)
    cx, cy = ox + (kx + 0.5) * cell, oy + (ky + 0.5) * cell
    if near and float(np.hypot(cx - px, cy - py)) <= 0.5 * cell:
        return np.array([cx, cy])
    return point


def taut_route(world: PlanningWorld, nodes: np.ndarray, *,
               any_side: bool = False) -> np.ndarray | None:
    """The exact shortest path from ``nodes[0]`` to ``nodes[-1]`` among the grid's fault
    squares with the diagonal pinches closed (:func:`prfplan.planner.optimal.exact_reference`),
    for a point robot among the grid's squares only, when it passes every obstacle on the
    same side as the polyline ``nodes`` (or ``any_side``); ``None`` otherwise."""
    if not point_robot_on_squares(world):
        return None
    ref = exact_reference(world.grid)
    if ref is None:
        return None
    path = _exact_path(ref, nodes)
    if path is None:
        return None
    nodes = np.asarray(nodes, float)
    points = np.array(path.points, float)
    points[0], points[-1] = nodes[0], nodes[-1]
    return points if any_side or same_way_round(world, nodes, points) else None


def _exact_path(ref: ExactReference, nodes: np.ndarray) -> ExactPath | None:
    """``ref``'s shortest path from ``nodes[0]`` to ``nodes[-1]`` (``None`` when the ends
    are refused or unreachable)."""
    nodes = np.asarray(nodes, float)
    try:
        path = ref.path(nodes[0], nodes[-1])
    except InputError:
        return None
    return path if path.found and len(path.points) >= 2 else None


def same_way_round(world: PlanningWorld, route: np.ndarray, other: np.ndarray) -> bool:
    """Do polylines ``route`` and ``other`` (same ends, both in free space) pass every
    obstacle on the same side?  (The loop ``route`` + ``other`` reversed winds around no
    :func:`~prfplan.planner.optimal.obstacle_points` point: the two are homotopic when
    diagonal pinches count as closed.)"""
    centres = obstacle_points(world.grid)
    if len(centres) == 0:
        return True
    loop = np.vstack((route, other[::-1]))
    step = max(1, WINDING_CHUNK // len(loop))
    for k in range(0, len(centres), step):  # (chunk, M, 2) at a time: bounded memory
        v = loop[None, :, :] - centres[k:k + step, None, :]
        a, b = v[:, :-1], v[:, 1:]
        cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
        dot = np.einsum("cmk,cmk->cm", a, b)
        if np.any(np.abs(np.arctan2(cross, dot).sum(axis=1)) >= np.pi):  # |winding| >= 1/2
            return False
    return True


#: per grid content: its diagonal pinches (see :func:`pinch_corners`)
_PINCHES = GridCache(max_entries=8)
#: margin (cells) on the length bound of :func:`_pinch_may_shorten`: far above the
#: rounding of path lengths and the 1e-9 cell of :func:`_lattice_points`
PINCH_BOUND_CELLS = 1e-6


def pinch_corners(grid: Grid) -> np.ndarray:
    """The diagonal pinches ``(P, 2)`` (m) of ``grid``: the corners where two fault squares
    touch at that corner only, the pattern :func:`_pinch_sign` looks for (at the map's
    border the outside blocks two neighbouring quadrants, so no pinch lies there).
    Cached per grid content."""
    def build() -> np.ndarray:
        (jj, ii), (kk, ll) = diagonal_pinches(np.asarray(grid.fault, bool))
        nodes = np.column_stack((np.concatenate((ii, ll)), np.concatenate((jj, kk))))
        corners = np.asarray(grid.origin, float) + (nodes + 0.5) * grid.cell
        corners.setflags(write=False)
        return corners

    return _PINCHES.get(grid, "pinches", build)


def _pinch_may_shorten(world: PlanningWorld, nodes: np.ndarray, taut: np.ndarray) -> bool:
    """Can :func:`_through_pinches` give a curve?  Only along an exact path through a
    pinch ``P`` (:func:`pinch_gates`) shorter than ``taut`` by 1e-9 cell; such a path is
    at least ``|start P| + |P goal|`` long (less the 1e-9 cell it may pass ``P`` by), so
    without a pinch, or when that bound exceeds the length of ``taut`` for every pinch
    (plus :data:`PINCH_BOUND_CELLS`), it is ``None`` and need not be tried."""
    corners = pinch_corners(world.grid)
    if len(corners) == 0:
        return False
    start, goal = np.asarray(nodes[0], float), np.asarray(nodes[-1], float)
    via = np.hypot(*(corners - start).T) + np.hypot(*(corners - goal).T)
    return bool(via.min() < _length(taut) + PINCH_BOUND_CELLS * world.grid.cell)


_FAILED = SmoothFit((), np.empty((0, 2)), False, -np.inf, np.inf, np.inf, False)


def smooth_pair(world: PlanningWorld, nodes: np.ndarray, tolerance: float, spacing: float,
                min_turn_radius: float, follows_optimum: bool = False) -> SmoothFit:
    """The certified smooth curve over one pair's PRF nodes (from ``nodes[0]`` exactly to
    ``nodes[-1]``).  A route it cannot smooth (a U-turn) gives ``ok=False``.

    ``follows_optimum``: the pair's legs were cut along the exact optimum
    (``legs="optimal"``), so the curve follows it even where a leg's PRF path passes an
    obstacle inside its corridor on the other side; else only where the optimum goes round
    the obstacles as the PRF route does (:func:`taut_route`)."""
    margin = tolerance + world.grid.cell / SLACK_CELL_FRACTION
    taut = taut_route(world, nodes, any_side=follows_optimum)
    if taut is not None:
        fit = fit_route(world, taut, tolerance, spacing, min_turn_radius, margin)
        gated = _through_pinches(world, nodes, taut, tolerance, spacing, min_turn_radius,
                                 margin) if _pinch_may_shorten(world, nodes, taut) else None
        fits = [f for f in (fit, gated) if f is not None and f.ok]
        if fits:
            return min(fits, key=lambda f: f.length)
    return fit_route(world, relax(world, nodes, margin), tolerance, spacing, min_turn_radius,
                     margin)


def _through_pinches(world: PlanningWorld, nodes: np.ndarray, taut: np.ndarray,
                     tolerance: float, spacing: float, min_turn_radius: float,
                     margin: float) -> SmoothFit | None:
    """The smooth curve along the exact shortest path *through* the diagonal pinches it
    passes (:func:`pinch_gates`), when that path is shorter than ``taut`` (the path with
    the pinches closed); ``None`` when it is not, or without an exact reference."""
    ref = open_reference(world.grid)
    if ref is None:
        return None
    path = _exact_path(ref, nodes)
    if path is None or path.length >= _length(taut) - 1e-9 * world.grid.cell:
        return None
    nodes = np.asarray(nodes, float)
    points = np.array(path.points, float)
    points[0], points[-1] = nodes[0], nodes[-1]
    routes = pinch_gates(world, points)
    if routes is None:
        return None
    fits = [fit_route(world, r, tolerance, spacing, min_turn_radius, margin, fixed)
            for r, fixed in routes]
    return join_fits(fits) if all(f.ok for f in fits) else None


_CONTROL = operator.attrgetter("control")


class _Samples:
    """The certified sample points of one :func:`fit_route`'s pieces: per control points
    (``known``, by their bytes) and per compiled batch (``batches``: the controls, the
    points (S, 2) and the cuts, piece ``k``'s points ``points[cuts[k]:cuts[k + 1]]``), so
    a batch's pieces need no key unless they are looked up one by one."""

    __slots__ = ("batches", "known")

    def __init__(self) -> None:
        self.known: dict[bytes, np.ndarray] = {}
        self.batches: list[tuple[list[np.ndarray], np.ndarray, list[int]]] = []

    def joined(self, pieces: tuple[BezierCurve, ...]) -> np.ndarray | None:
        """``join_samples`` of the pieces' samples (``None`` when one has none): at once
        from the last batch when it certified exactly these control points (the same
        arrays), else piece by piece."""
        if self.batches:
            controls, points, cuts = self.batches[-1]
            if len(controls) == len(pieces) and all(
                    map(operator.is_, map(_CONTROL, pieces), controls)):
                keep = np.ones(len(points), bool)
                keep[cuts[1:-1]] = False  # each later piece's first point: the join
                return points[keep]
            for controls, points, cuts in self.batches:
                for c, i, j in zip(controls, cuts[:-1], cuts[1:], strict=True):
                    self.known[c.tobytes()] = points[i:j]
            self.batches.clear()
        chunks = [self.known.get(p.control.tobytes()) for p in pieces]
        if any(c is None for c in chunks):
            return None
        return join_samples(chunks)


def _batch_certifier(checker: OccupancyChecker, required: float, tolerance: float,
                     spacing: float, certify: Certify, samples: _Samples) -> CertifyBatch:
    """``certify_batch`` for :func:`smooth_route`: the pieces of a round certified in one
    compiled call (:func:`certify_rows_occupancy`, the verdicts and sample points
    :func:`certify_piece` gives with ``checker.verdict(.., required, ..)``), their samples
    kept in ``samples``; ``certify`` piece by piece before numba is set up."""

    def certify_batch(controls: list[np.ndarray]) -> list[tuple[bool, float]]:
        found = certify_rows_occupancy(controls, checker, required, tolerance, spacing)
        if found is None:  # numba not set up yet: the Python path, piece by piece
            return [certify(trusted_curve(c, copy=False)) for c in controls]
        oks, clearances, points, cuts = found
        samples.batches.append((controls, points, cuts))
        return list(zip(oks, clearances, strict=True))

    return certify_batch


def fit_route(world: PlanningWorld, route: np.ndarray, tolerance: float, spacing: float,
              min_turn_radius: float, margin: float, fixed=None) -> SmoothFit:
    """The certified smooth curve around the polyline ``route`` (slack ``margin`` m;
    ``fixed``: indices of route points that stay put, see :func:`smooth_route`)."""
    samples = _Samples()

    def certify(piece: BezierCurve) -> tuple[bool, float]:
        ok, clearance, points = certify_piece(piece, world.verdict, tolerance, spacing)
        samples.known[piece.control.tobytes()] = points
        return ok, clearance

    def locate(points: np.ndarray) -> np.ndarray | None:
        checker = world.checker
        point = checker.worst_point(points, world.required) \
            if type(checker) is OccupancyChecker else \
            np.asarray(checker.check(points, world.required).worst_point, float)
        if not np.all(np.isfinite(point)):
            return None
        return square_corner(world, point) if point_robot_on_squares(world) else point

    # world.verdict is checker.verdict(points, world.required, deviation): for exactly an
    # occupancy checker the compiled batch gives the same verdicts and samples
    checker = world.checker
    batch = _batch_certifier(checker, world.required, tolerance, spacing, certify, samples) \
        if type(checker) is OccupancyChecker else None
    try:
        curve = smooth_route(route, certify, min_turn_radius=min_turn_radius, slack=margin,
                             max_repairs=MAX_REPAIRS, locate=locate, fixed=fixed,
                             certify_batch=batch)
    except InputError:
        return _FAILED
    joined = samples.joined(curve.pieces)
    if joined is None:
        # no layout settled: the route itself came back, never certified
        return _FAILED
    kappa = max_piece_curvature(curve)
    return SmoothFit(curve.pieces, joined, curve.ok, curve.min_clearance,
                     curve.length, max(curve.max_curvature, kappa), curve.radius_met)


def join_fits(fits: list[SmoothFit]) -> SmoothFit:
    """One plan's smooth curve from its pairs' curves, in route order."""
    return SmoothFit(
        tuple(p for f in fits for p in f.pieces),
        join_samples([f.samples for f in fits]),
        all(f.ok for f in fits),
        min((f.min_clearance for f in fits), default=np.inf),
        float(sum(f.length for f in fits)),
        max((f.max_curvature for f in fits), default=0.0),
        all(f.radius_met for f in fits),
    )
