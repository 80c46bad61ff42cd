"""Start and goal anywhere in free space, with optional headings (SPEC section 6).

PRF plans between grid nodes.  A start (goal) that is not a node is joined to a node:

* **Which node.**  The :data:`NEAREST_NODES` nearest free (non-fault) nodes within
  :data:`SEARCH_CELLS` cells of the point, nearest first; the first one whose straight
  segment to the point is certified by the world's checker at the required clearance is
  used (``metrics.start_node`` / ``metrics.goal_node``).  A point that itself collides
  (inside an obstacle grown by the robot's clearance) is ``invalid_start`` /
  ``invalid_goal``, as is a free point none of whose nearest nodes it can reach straight.
  A point outside the grid is an :class:`~prfplan.errors.InputError`.  A point within
  ``NODE_TOLERANCE`` of a node *is* that node: node inputs plan exactly as before.
* **Joining the curve (G1).**  The connecting segment ``p -> n`` becomes the first edge
  of the first piece's control polygon ``[p, n, c1, ..., cN]`` (BC-PRF's own rule: path
  nodes are control points), and that edge is split at its midpoint ``m`` as BC-PRF
  splits: the returned curve starts with the straight, certified degree-1 piece
  ``[p, m]``, then the refitted ``[m, n, c1, ..., cN]`` (tangent at ``m`` along
  ``n - p``, so G1 there; the end ``cN`` and its tangent are unchanged, so G1 with the
  rest).  The refit is certified and split like any BC-PRF curve
  (:func:`prfplan.curve.bcprf.fit_curve`); G1 holds everywhere except at polyline
  fallback pieces (``metrics.polyline_pieces``).  Should the refit not certify, the plain
  segment ``[p, n]`` is prepended (G0 at ``n``).  The goal is joined the same way,
  mirrored.
* **Headings.**  ``start_heading`` (rad) puts a control point ``a = p + d (cos, sin)``
  after ``p``: polygon ``[p, a, n, c1, ...]`` (``[p, a, c1, ...]`` when ``p`` is a node),
  split at the midpoint of ``p -> a``, so the curve leaves ``p`` exactly along the
  heading (a degree-1 piece).  ``d`` is tried at :data:`HEADING_REACH` cells (longest
  first) with ``p -> a`` and ``a -> n`` certified and the refit certified; the goal
  mirrors it with ``b = g - d (cos, sin)`` before ``g``.  If no ``d`` works the heading is
  dropped (the joint above) and ``metrics.heading_met`` is False.
* **Curve types.**  ``bspline``: the end pieces are refitted as BC-PRF pieces (the
  interior keeps its B-spline pieces).  ``smooth``: the relaxed polygon simply starts at
  the start and ends at the goal (:func:`prfplan.planner.relax.smooth_pair` certifies
  it); with a heading, the smooth curve is kept only when its end tangents match it, else
  the plan keeps the BC-PRF curve above (``metrics.curve == "bezier"``,
  ``turn_radius_met`` False).
* **Exact ends.**  The returned samples begin and end at the given points bit for bit
  (the pieces do too for an off-node point; a node input's pieces meet its node).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from prfplan.curve.bcprf import CurveFit, certify_piece, fit_curve
from prfplan.curve.bezier import BezierCurve
from prfplan.errors import InputError
from prfplan.grid.lattice import NODE_TOLERANCE
from prfplan.planner.result import PairResult
from prfplan.planner.world import PlanningWorld

Node = tuple[int, int]

#: how many of the nearest free nodes a point off the lattice tries to reach straight
NEAREST_NODES = 8
#: the free nodes looked at lie within this many cells of the point's cell
SEARCH_CELLS = 3
#: heading control point distances tried, in cells (longest first)
HEADING_REACH = (1.0, 0.5, 0.25, 0.1)
#: a heading is met when the curve's end tangent is within this angle (rad)
HEADING_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Endpoint:
    """A start or goal: the given ``point`` (m), the ``node`` planned from / to, whether
    the point is that node (``on_node``: within ``NODE_TOLERANCE``; the curve's pieces
    then meet the node itself and only the returned samples' end is the given point), and
    the asked ``heading`` (rad or None)."""

    point: tuple[float, float]
    node: Node
    on_node: bool
    heading: float | None = None


def _inside(world: PlanningWorld, p: np.ndarray, name: str) -> np.ndarray:
    """``p`` relative to the origin in cells; :class:`InputError` outside the grid."""
    grid = world.grid
    rel = (p - np.asarray(grid.origin, float)) / grid.cell
    slack = NODE_TOLERANCE / grid.cell
    if not (-slack <= rel[0] <= grid.m + slack and -slack <= rel[1] <= grid.n + slack):
        x0, y0 = grid.origin
        raise InputError(
            f"{name}: expected a point inside the grid x in [{x0}, {x0 + grid.m * grid.cell}], "
            f"y in [{y0}, {y0 + grid.n * grid.cell}], found {p.tolist()}")
    return rel


def _node_at(world: PlanningWorld, point: Sequence[float]) -> Node | None:
    """The grid node that a pair of Python floats ``point`` (m) is (within
    ``NODE_TOLERANCE``), by the float arithmetic of :meth:`Grid.node_of`; ``None`` for
    anything else (the general path then answers, or raises)."""
    if type(point) is not tuple or len(point) != 2 \
            or type(point[0]) is not float or type(point[1]) is not float:
        return None
    grid = world.grid
    cell = float(grid.cell)
    rx = (point[0] - float(grid.origin[0])) / cell
    ry = (point[1] - float(grid.origin[1])) / cell
    if not (math.isfinite(rx) and math.isfinite(ry)):
        return None
    i, j = round(rx), round(ry)  # half to even, as np.rint
    if abs(rx - i) * cell > NODE_TOLERANCE or abs(ry - j) * cell > NODE_TOLERANCE \
            or not (0 <= i <= grid.m and 0 <= j <= grid.n):
        return None
    return i, j


def locate(world: PlanningWorld, point: Sequence[float], name: str,
           heading: float | None = None,
           toward: Sequence[float] | None = None) -> Endpoint | None:
    """The :class:`Endpoint` of world ``point`` (m), or None when it is not usable (in
    collision, or no near free node reachable straight).  With ``toward`` (the other end
    of the leg, m) the reachable node with the shortest detour ``|point - node| + |node -
    toward|`` is used, so the curve does not start by heading away; else the nearest.
    Raises :class:`InputError` for a point that is not two finite numbers or lies outside
    the grid."""
    node = _node_at(world, point)
    if node is not None:
        return Endpoint((float(point[0]), float(point[1])), node, True, heading)
    p = np.asarray(point, dtype=float).reshape(-1)
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise InputError(f"{name}: expected two finite numbers [x, y] (m), found {point!r}")
    rel = _inside(world, p, name)
    grid = world.grid
    xy = (float(p[0]), float(p[1]))
    ij = np.rint(rel)
    if np.all(np.abs(rel - ij) * grid.cell <= NODE_TOLERANCE):
        node = grid.node_of(p, name)  # the node, planned from as before
        return Endpoint(xy, node, True, heading)
    if world.collides_at(p[None, :]):
        return None
    base = np.floor(rel).astype(int)
    lo = np.maximum(base - SEARCH_CELLS + 1, 0)
    hi = np.minimum(base + SEARCH_CELLS, [grid.m, grid.n])
    mesh = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1))
    ii, jj = mesh[0].ravel(), mesh[1].ravel()
    free = ~grid.fault[jj, ii]
    ii, jj = ii[free], jj[free]
    d2 = (ii - rel[0]) ** 2 + (jj - rel[1]) ** 2
    best: tuple[float, tuple[int, int]] | None = None
    for k in np.argsort(d2, kind="stable")[:NEAREST_NODES]:
        node = (int(ii[k]), int(jj[k]))
        q = world.node_point(node)
        if not world.verdict(np.array([p, q]), 0.0)[0]:
            continue
        if toward is None:
            return Endpoint(xy, node, False, heading)
        detour = float(np.hypot(*(q - p)) + np.hypot(*(np.asarray(toward, float) - q)))
        if best is None or detour < best[0]:
            best = (detour, node)
    return None if best is None else Endpoint(xy, best[1], False, heading)


# ------------------------------------------------------------------ joining the curve
@dataclass(frozen=True)
class _Fit:
    """Pieces with their certified samples, clearance and polyline-fallback indices."""

    pieces: tuple[BezierCurve, ...]
    samples: tuple[np.ndarray, ...]
    clearance: float
    fallback: tuple[int, ...]
    ok: bool


def _segment(world: PlanningWorld, a: np.ndarray, b: np.ndarray, tolerance: float,
             spacing: float) -> _Fit:
    piece = BezierCurve(np.vstack((a, b)))
    ok, clearance, points = certify_piece(piece, world.verdict, tolerance, spacing)
    points = points.copy()
    points[0], points[-1] = a, b  # exact ends
    return _Fit((piece,), (points,), clearance, (), ok)


def _refit(world: PlanningWorld, control: np.ndarray, tolerance: float,
           spacing: float) -> _Fit:
    fit = fit_curve(control, world.verdict, tolerance, max_spacing=spacing,
                    reject=world.collides_at)
    return _Fit(fit.pieces, fit.samples, fit.min_clearance, fit.polyline_pieces, fit.ok)


def _concat(parts: Sequence[_Fit]) -> _Fit:
    pieces: list[BezierCurve] = []
    samples: list[np.ndarray] = []
    fallback: list[int] = []
    for part in parts:
        fallback.extend(len(pieces) + k for k in part.fallback)
        pieces.extend(part.pieces)
        samples.extend(part.samples)
    return _Fit(tuple(pieces), tuple(samples), min((p.clearance for p in parts), default=np.inf),
                tuple(fallback), all(p.ok for p in parts))


def _free(world: PlanningWorld, *points: np.ndarray) -> bool:
    """True if the polyline through ``points`` is certified at the required clearance."""
    return bool(world.verdict(np.vstack(points), 0.0)[0])


def _unit(angle: float) -> np.ndarray:
    return np.array([np.cos(angle), np.sin(angle)])


def _within(world: PlanningWorld, q: np.ndarray) -> bool:
    grid = world.grid
    rel = (q - np.asarray(grid.origin, float)) / grid.cell
    return bool(0.0 <= rel[0] <= grid.m and 0.0 <= rel[1] <= grid.n)


def _lead(world: PlanningWorld, end: Endpoint, rest: np.ndarray, sign: float,
          tolerance: float, spacing: float) -> tuple[_Fit, bool]:
    """The pieces from ``end.point`` (sign +1, start) through ``rest`` (the old first
    piece's control polygon, from the node), and whether the heading was met.

    For the goal (sign -1) ``rest`` is the last piece's polygon reversed, and the returned
    pieces are in the same reversed order (the caller flips them)."""
    node = rest[0]
    p = node if end.on_node else np.asarray(end.point, float)
    tail = rest if end.on_node else np.vstack((p, rest))  # polygon from p (no heading)
    if end.heading is not None:
        h = sign * _unit(end.heading)
        for reach in HEADING_REACH:
            a = p + reach * world.grid.cell * h
            if not _within(world, a) or not _free(world, p, a, node):
                continue
            polygon = np.vstack((p, a, tail[1:]))
            fit = _split_first(world, polygon, tolerance, spacing)
            if fit.ok:
                return fit, True
    if end.on_node:
        return _Fit((), (), np.inf, (), True), end.heading is None
    fit = _split_first(world, tail, tolerance, spacing)
    if not fit.ok:  # the plain certified segment, then the old piece (G0 at the node)
        fit = _concat([_segment(world, p, node, tolerance, spacing),
                       _refit(world, rest, tolerance, spacing)])
    return fit, end.heading is None


def _split_first(world: PlanningWorld, polygon: np.ndarray, tolerance: float,
                 spacing: float) -> _Fit:
    """``polygon`` split at the midpoint of its first edge: the degree-1 piece, then the
    refitted rest (or just the segment when the polygon is one edge)."""
    if len(polygon) == 2:
        return _segment(world, polygon[0], polygon[1], tolerance, spacing)
    mid = 0.5 * (polygon[0] + polygon[1])
    return _concat([_segment(world, polygon[0], mid, tolerance, spacing),
                    _refit(world, np.vstack((mid, polygon[1:])), tolerance, spacing)])


def _reverse(fit: _Fit) -> _Fit:
    n = len(fit.pieces)
    return _Fit(tuple(BezierCurve(p.control[::-1].copy()) for p in reversed(fit.pieces)),
                tuple(s[::-1].copy() for s in reversed(fit.samples)), fit.clearance,
                tuple(sorted(n - 1 - k for k in fit.fallback)), fit.ok)


def _as_fit(fit: CurveFit) -> _Fit:
    return _Fit(fit.pieces, fit.samples, fit.min_clearance, fit.polyline_pieces, fit.ok)


def _replace_first(fit: _Fit, new: _Fit) -> _Fit:
    """``fit`` with its first piece replaced by ``new``'s pieces."""
    rest = _Fit(fit.pieces[1:], fit.samples[1:], fit.clearance,
                tuple(k - 1 for k in fit.fallback if k > 0), fit.ok)
    return _concat([new, rest]) if fit.pieces else new


def _join_start(world: PlanningWorld, fit: _Fit, end: Endpoint, tolerance: float,
                spacing: float, sign: float = 1.0) -> tuple[_Fit, bool]:
    """``fit`` joined at its start to ``end`` (``sign`` -1: ``fit`` is a reversed curve
    and ``end`` the goal, its heading the direction of arrival)."""
    rest = fit.pieces[0].control if fit.pieces else np.array([world.node_point(end.node)])
    if len(rest) == 1 and end.on_node:
        return fit, end.heading is None
    lead, met = _lead(world, end, rest, sign, tolerance, spacing)
    if not lead.pieces:
        return fit, met
    return _replace_first(fit, lead), met


def _join_goal(world: PlanningWorld, fit: _Fit, end: Endpoint, tolerance: float,
               spacing: float) -> tuple[_Fit, bool]:
    back = _reverse(fit)
    joined, met = _join_start(world, back, end, tolerance, spacing, -1.0)
    return _reverse(joined), met


def join_ends(world: PlanningWorld, results: list[PairResult], start: Endpoint,
              goal: Endpoint, tolerance: float, spacing: float) -> tuple[list[PairResult],
                                                                         bool | None]:
    """``results`` (an ok plan) with the curve joined to the given start and goal points
    (module doc); and ``heading_met`` (None when no heading was asked)."""
    asked = start.heading is not None or goal.heading is not None
    if start.on_node and goal.on_node and not asked:
        return results, None
    if len(results) == 1 and not results[0].fits:  # start node == goal node: no pieces
        return _join_single(world, results, start, goal, tolerance, spacing, asked)
    if any(len(r.fits) != len(r.legs) or not r.fits for r in results):  # nothing to join
        return results, (False if asked else None)
    flat = [(r, k) for r in results for k in range(len(r.legs))]
    first_r, first_k = flat[0]
    last_r, last_k = flat[-1]
    fits = {id(r): [_as_fit(f) for f in r.fits] for r in results}
    head, met_s = _join_start(world, fits[id(first_r)][first_k], start, tolerance, spacing)
    fits[id(first_r)][first_k] = head
    tail, met_g = _join_goal(world, fits[id(last_r)][last_k], goal, tolerance, spacing)
    fits[id(last_r)][last_k] = tail
    out = [_with_fits(r, fits[id(r)]) for r in results]
    return out, (met_s and met_g) if asked else None


def _join_single(world: PlanningWorld, results: list[PairResult], start: Endpoint,
                 goal: Endpoint, tolerance: float, spacing: float,
                 asked: bool) -> tuple[list[PairResult], bool | None]:
    """Start and goal on the same node (no pieces): ``start -> node -> goal`` joined as
    above."""
    empty = _Fit((), (), np.inf, (), True)
    head, met_s = _join_start(world, empty, start, tolerance, spacing)
    tail, met_g = _join_goal(world, head, goal, tolerance, spacing)
    met = (met_s and met_g) if asked else None
    if not tail.pieces:
        return results, (False if asked else None)
    r = results[0]
    fit = CurveFit(tail.pieces, tail.ok, float(tail.clearance), tail.fallback, tail.samples)
    leg = replace(r.legs[0], pieces=tail.pieces)
    return [replace(r, legs=(leg,), fits=(fit,)), *results[1:]], met


def _with_fits(result: PairResult, fits: list[_Fit]) -> PairResult:
    if all(f.pieces is old.pieces for f, old in zip(fits, result.fits, strict=True)):
        return result
    new_fits = tuple(
        old if f.pieces is old.pieces else
        CurveFit(f.pieces, f.ok, float(min(f.clearance, old.min_clearance)), f.fallback,
                 f.samples, old.kind)
        for f, old in zip(fits, result.fits, strict=True))
    legs = tuple(replace(leg, pieces=f.pieces) for leg, f in zip(result.legs, new_fits,
                                                                  strict=True))
    return replace(result, legs=legs, fits=new_fits)


def end_tangents_met(pieces: Sequence[BezierCurve], start: Endpoint, goal: Endpoint) -> bool:
    """True if the curve's tangent at its ends matches the asked headings (within
    :data:`HEADING_TOLERANCE` rad)."""
    if not pieces:
        return False
    checks = ((start.heading, pieces[0].control, 1), (goal.heading, pieces[-1].control[::-1], -1))
    for heading, control, sign in checks:
        if heading is None:
            continue
        steps = np.diff(control, axis=0)
        moving = steps[np.hypot(steps[:, 0], steps[:, 1]) > 0]
        if not len(moving):
            return False
        d = sign * moving[0]
        error = np.angle(np.exp(1j * (np.arctan2(d[1], d[0]) - heading)))
        if abs(error) > HEADING_TOLERANCE:
            return False
    return True
