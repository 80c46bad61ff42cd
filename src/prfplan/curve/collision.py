"""Certified collision checking of polylines against obstacle geometry (independent of grids).

A polyline of ``S`` points has ``S - 1`` segments (one degenerate segment when ``S == 1``).
For every segment the *exact* distance to the nearest obstacle is computed -- the whole
segment, not only its end points: circles analytically (distance from the centre to the
segment minus the radius), rectangles and polygons with shapely 2 (an STRtree nearest-
neighbour query, exact for polygons).

The caller states ``deviation`` (m), a bound on how far the true curve can stray from the
polyline (e.g. a Bezier curve versus its samples).  With required clearance ``c`` (m,
radius + margin) a segment is in collision iff ``distance - deviation < c``; when
``c == 0`` also iff it meets an obstacle's open interior (ARCHITECTURE collision rule).

Occupancy grids count as obstacles too: each blocked cell is the square of side ``cell``
centred on its node (:func:`obstacles_from_occupancy` merges them into rectangles).

Every checker implements the one :class:`Checker` protocol: :class:`GeometryChecker`
(obstacle shapes, here), :class:`~prfplan.curve.occupancy.OccupancyChecker` (blocked
squares of an occupancy grid) and :class:`CombinedChecker` (several checkers as one).
Words: a *clearance* is a number (m); the object that measures it is a *checker*.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Protocol, runtime_checkable

import numpy as np
import shapely

from prfplan.errors import InputError, non_negative_metres
from prfplan.grid.lattice import Grid
from prfplan.world.obstacles import (
    Circle,
    Polygon,
    Rectangle,
    as_points,
    point_segment_distance,
    select_obstacles,
)

_CHUNK = 1 << 20  # max segment x circle pairs evaluated at once


@runtime_checkable
class Checker(Protocol):
    """What the planner asks of a collision checker (all distances and clearances in m).

    ``points`` are polylines ``(S, 2)`` of world ``(x, y)``; ``required`` is the required
    clearance (radius + margin, m); ``deviation`` bounds how far the true curve strays from
    the polyline (m).  Implemented by :class:`GeometryChecker`,
    :class:`~prfplan.curve.occupancy.OccupancyChecker` and :class:`CombinedChecker`.
    """

    def check(self, points, required: float = 0.0, deviation=0.0) -> CollisionReport:
        """The full :class:`CollisionReport` of the polyline ``points``."""
        ...

    def verdict(self, points: np.ndarray, required: float,
                deviation: float) -> tuple[bool, float]:
        """``(ok, certified clearance m)`` for trusted input (the planner's inner loop)."""
        ...

    def collides_at(self, points: np.ndarray, required: float) -> bool:
        """True if some point itself is in collision (a proof for any curve through it)."""
        ...

    def segment_violations(self, points: np.ndarray, required: float) -> np.ndarray:
        """Per segment, trusted input: True where it is not clear at ``required`` (the
        ``violations`` of :meth:`check` at zero deviation, without building the report)."""
        ...

    def segment_distances(self, points) -> tuple[np.ndarray, np.ndarray | None]:
        """Per-segment distance (m) to the nearest obstacle, and what it is (or None)."""
        ...

    def meets_interior(self, points) -> np.ndarray:
        """Per segment: True where it meets the open interior of an obstacle."""
        ...

    def clearance(self, points) -> np.ndarray:
        """Per point ``(N,)``: its clearance, the distance (m) to the nearest obstacle."""
        ...


@dataclass(frozen=True, eq=False)
class CollisionReport:
    """Result of :meth:`GeometryChecker.check`.

    * ``ok`` -- no segment in collision.
    * ``min_distance`` (m) -- exact minimum distance from the polyline to any obstacle
      (``inf`` without obstacles).
    * ``min_clearance`` (m) -- the certified clearance ``min(distance - deviation)``.
    * ``worst_point`` -- ``(2,)`` point of the polyline where ``min_clearance`` is attained
      (the closest point to the obstacle; ``nan`` without obstacles).
    * ``worst_obstacle`` -- index into :attr:`GeometryChecker.obstacles` (``None`` without any).
    * ``first_violation_index`` -- the first segment ``k`` (``points[k] -> points[k+1]``)
      in collision, or ``None``.
    * ``distances`` -- ``(S - 1,)`` exact per-segment distances (m).
    """

    ok: bool
    min_clearance: float
    worst_point: np.ndarray
    first_violation_index: int | None
    min_distance: float = float("inf")
    worst_obstacle: int | None = None
    required: float = 0.0
    deviation: float = 0.0
    distances: np.ndarray | None = field(default=None, repr=False)
    violations: np.ndarray | None = field(default=None, repr=False)

    def __bool__(self) -> bool:
        return self.ok


_nonneg = non_negative_metres


def build_report(dist: np.ndarray, dev_k: np.ndarray, required: float, inside, locate
                 ) -> CollisionReport:
    """The :class:`CollisionReport` of exact per-segment distances ``dist`` (m).

    A segment is in collision iff ``dist - dev_k < required`` or (``inside``, given for
    ``required == 0``) it meets an obstacle's interior.  ``locate(k) -> (obstacle index or
    None, closest point (2,))`` names what segment ``k`` is nearest to; ``None`` when there
    is nothing to be near (no obstacles: clearances are ``inf``).
    """
    cert = dist - dev_k
    viol = cert < required
    if inside is not None:
        viol |= inside
    first = int(np.flatnonzero(viol)[0]) if viol.any() else None
    if locate is None:
        worst, worst_point = None, np.full(2, np.nan)
        min_cl = min_d = float("inf")
    else:
        k = int(np.argmin(cert))
        worst, worst_point = locate(k)
        min_cl, min_d = float(cert[k]), float(dist.min())
    return CollisionReport(
        ok=first is None,
        min_clearance=min_cl,
        worst_point=worst_point,
        first_violation_index=first,
        min_distance=min_d,
        worst_obstacle=worst,
        required=required,
        deviation=float(dev_k.max()) if len(dev_k) else 0.0,
        distances=dist,
        violations=viol,
    )


def segment_ends(points) -> tuple[np.ndarray, np.ndarray]:
    """Validated polyline ``(S, 2)`` -> segment start and end points, each ``(S - 1, 2)``
    contiguous (one point gives one degenerate segment)."""
    pts = as_points(points)
    if len(pts) == 0:
        raise InputError("points: expected at least one point, found an empty array")
    if not np.all(np.isfinite(pts)):
        raise InputError("points: expected finite coordinates, found nan or inf")
    if len(pts) == 1:
        return pts, pts
    return np.ascontiguousarray(pts[:-1]), np.ascontiguousarray(pts[1:])


def segment_deviations(deviation, segments: int) -> np.ndarray:
    """A deviation bound (m, scalar or one per segment) as ``(segments,)`` float64."""
    dev = np.asarray(deviation, dtype=float)
    if dev.ndim == 0:
        dev_k = np.full(segments, float(dev))
    elif dev.shape == (segments,):
        dev_k = dev
    else:
        raise InputError(f"deviation: expected a number or one per segment ({segments},), "
                         f"found shape {dev.shape}")
    if not (np.all(np.isfinite(dev_k)) and np.all(dev_k >= 0)):
        raise InputError(f"deviation: expected finite numbers >= 0 (m), found {deviation!r}")
    return dev_k


def obstacles_from_occupancy(grid: Grid) -> tuple[Rectangle, ...]:
    """The blocked cells of ``grid.occupied`` as rectangles (m).

    A blocked cell is the square of side ``cell`` centred on its node; horizontal runs of
    cells, and runs repeated in consecutive rows, are merged into one rectangle each (the
    union -- and so every distance -- is unchanged).  A grid without ``occupied`` gives
    ``()``: its fault nodes are already grown and are not geometry.
    """
    if not isinstance(grid, Grid):
        raise InputError(f"grid: expected a prfplan Grid, found {grid!r}")
    occ = grid.occupied
    if occ is None or not occ.any():
        return ()
    rows, _ = occ.shape
    spans: list[tuple[int, int, int, int]] = []  # (i0, i1, j0, j1) inclusive cell indices
    open_runs: dict[tuple[int, int], int] = {}
    for j in range(rows + 1):
        runs: set[tuple[int, int]] = set()
        if j < rows:
            d = np.diff(np.concatenate(([0], occ[j].astype(np.int8), [0])))
            starts = np.flatnonzero(d == 1)
            ends = np.flatnonzero(d == -1) - 1
            runs = set(zip(starts.tolist(), ends.tolist(), strict=True))
        still = {}
        for run, j0 in open_runs.items():
            if run in runs:
                still[run] = j0
            else:
                spans.append((run[0], run[1], j0, j - 1))
        for run in runs:
            still.setdefault(run, j)
        open_runs = still
    spans.sort(key=lambda s: (s[2], s[0]))
    (ox, oy), c = grid.origin, grid.cell
    return tuple(
        Rectangle((ox + (i0 - 0.5) * c, oy + (j0 - 0.5) * c),
                  (ox + (i1 + 0.5) * c, oy + (j1 + 0.5) * c))
        for i0, i1, j0, j1 in spans
    )


class GeometryChecker:
    """A reusable checker for a fixed set of obstacles.

    ``obstacles`` holds :class:`Circle`, :class:`Rectangle`, :class:`Polygon` and/or
    :class:`Grid` entries (a grid contributes its occupied cells).  Every obstacle given is
    checked; pass ``at_time`` (s) and/or ``include_hidden=False`` to keep only those active /
    known, as :func:`prfplan.grid.obprf.grid_from_obstacles` does.
    """

    def __init__(self, obstacles=(), *, at_time: float | None = None,
                 include_hidden: bool = True):
        if isinstance(obstacles, (Circle, Rectangle, Polygon, Grid)):
            obstacles = [obstacles]
        flat: list = []
        for ob in obstacles:
            if isinstance(ob, Grid):
                flat.extend(obstacles_from_occupancy(ob))
            else:
                flat.append(ob)
        self.obstacles: tuple = tuple(select_obstacles(flat, at_time=at_time,
                                                       include_hidden=include_hidden))
        circ = [k for k, ob in enumerate(self.obstacles) if isinstance(ob, Circle)]
        poly = [k for k, ob in enumerate(self.obstacles) if not isinstance(ob, Circle)]
        self._circ_idx = np.asarray(circ, dtype=np.int64)
        self._circ_c = np.array([self.obstacles[k].center for k in circ], float).reshape(-1, 2)
        self._circ_r = np.array([self.obstacles[k].radius for k in circ], float)
        self._poly_idx = np.asarray(poly, dtype=np.int64)
        self._poly_geoms = np.array([self.obstacles[k].geometry for k in poly], dtype=object)
        self._tree = shapely.STRtree(self._poly_geoms) if poly else None

    def __len__(self) -> int:
        return len(self.obstacles)

    # ----------------------------------------------------------------- internals

    @staticmethod
    def _geoms(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        geoms = shapely.linestrings(np.stack([a, b], axis=1))
        point = np.all(a == b, axis=1)
        if point.any():
            geoms[point] = shapely.points(a[point])
        return geoms

    def _circle_center_distance(self, a, b):
        """(K, C) distances from circle centres to segments, computed in chunks."""
        k, c = len(a), len(self._circ_r)
        out = np.empty((k, c))
        step = max(1, _CHUNK // max(c, 1))
        cen = self._circ_c[None, :, :]
        for s in range(0, k, step):
            sa, sb = a[s:s + step, None, :], b[s:s + step, None, :]
            out[s:s + step] = point_segment_distance(cen, sa, sb)
        return out

    # ----------------------------------------------------------------- queries
    def segment_distances(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Exact per-segment distance (m) to the nearest obstacle and that obstacle's index.

        Returns ``(distance (K,), obstacle (K,) int)``, ``K = max(S - 1, 1)``; without
        obstacles the distances are ``inf`` and the indices ``-1``.
        """
        a, b = segment_ends(points)
        best = np.full(len(a), np.inf)
        which = np.full(len(a), -1, dtype=np.int64)
        if len(self._circ_r):
            d = np.maximum(self._circle_center_distance(a, b) - self._circ_r, 0.0)
            arg = np.argmin(d, axis=1)
            best = d[np.arange(len(a)), arg]
            which = self._circ_idx[arg]
        if self._tree is not None:
            geoms = self._geoms(a, b)
            with np.errstate(all="ignore"):  # GEOS flags subnormal products
                (src, dst), dist = self._tree.query_nearest(geoms, return_distance=True,
                                                            all_matches=False)
            better = dist < best[src]
            best[src[better]] = dist[better]
            which[src[better]] = self._poly_idx[dst[better]]
        return best, which

    def meets_interior(self, points) -> np.ndarray:
        """Per segment: True where it meets the open interior of some obstacle."""
        a, b = segment_ends(points)
        hit = np.zeros(len(a), bool)
        if len(self._circ_r):
            hit |= np.any(self._circle_center_distance(a, b) < self._circ_r, axis=1)
        if self._tree is not None:
            geoms = self._geoms(a, b)
            src, dst = self._tree.query(geoms, predicate="intersects")
            if len(src):
                with np.errstate(all="ignore"):
                    inside = shapely.relate_pattern(geoms[src], self._poly_geoms[dst],
                                                    "T********")
                hit[src[inside]] = True
        return hit

    def distance(self, points) -> np.ndarray:
        """Exact distance (m) from each point to the nearest obstacle (``inf`` if none)."""
        return self._point_distances(as_points(points))

    def clearance(self, points) -> np.ndarray:
        """The :class:`Checker` name of :meth:`distance`: per point, m (``inf`` if none)."""
        return self.distance(points)

    def _point_distances(self, pts: np.ndarray) -> np.ndarray:
        best = np.full(len(pts), np.inf)
        if len(self._circ_r):
            d = np.hypot(pts[:, None, 0] - self._circ_c[None, :, 0],
                         pts[:, None, 1] - self._circ_c[None, :, 1]) - self._circ_r
            best = np.maximum(d.min(axis=1), 0.0)
        if self._tree is not None and len(pts):
            (src, _), dist = self._tree.query_nearest(shapely.points(pts), return_distance=True,
                                                      all_matches=False)
            best[src] = np.minimum(best[src], dist)
        return best

    def _closest_point(self, a: np.ndarray, b: np.ndarray, k: int) -> np.ndarray:
        ob = self.obstacles[k]
        if isinstance(ob, Circle):
            c = np.asarray(ob.center)
            d = b - a
            dd = float(d @ d)
            t = 0.0 if dd == 0 else float(np.clip((c - a) @ d / dd, 0.0, 1.0))
            return a + t * d
        geom = shapely.points(a) if np.array_equal(a, b) else shapely.linestrings([a, b])
        with np.errstate(all="ignore"):
            line = shapely.shortest_line(geom, ob.geometry)
        return np.asarray(shapely.get_coordinates(line)[0], float)

    def collides_at(self, points: np.ndarray, required: float) -> bool:
        """True if some point itself is in collision (closer than ``required`` m, or for
        ``required == 0`` inside an obstacle): a proof of collision for any curve through
        these points."""
        if required > 0:
            return bool(np.any(self.distance(points) < required))
        return any(bool(np.any(ob.contains(points))) for ob in self.obstacles)

    def segment_violations(self, points: np.ndarray, required: float) -> np.ndarray:
        """Per segment: ``distance < required`` (or, at 0, meeting an interior)."""
        dist, _which = self.segment_distances(points)
        violations = np.asarray(dist, float) < required
        if required == 0:
            violations |= np.asarray(self.meets_interior(points), bool)
        return violations

    def verdict(self, points: np.ndarray, required: float, deviation: float) -> tuple[bool, float]:
        """``(ok, certified clearance m)`` of :meth:`check` for a scalar ``deviation``,
        trusted input (the planner's inner loop).

        The minimum over segments of the distance is the distance of the whole polyline,
        so one nearest-obstacle query on a single line replaces one per segment.
        """
        pts = np.asarray(points, dtype=float)
        if len(pts) < 2:
            report = self.check(pts, required, deviation)
            return report.ok, report.min_clearance
        dist = np.inf
        if len(self._circ_r):
            a, b = pts[:-1], pts[1:]
            dist = float(np.min(self._circle_center_distance(a, b) - self._circ_r))
        if self._tree is not None:
            line = shapely.linestrings(pts)
            with np.errstate(all="ignore"):
                _idx, d = self._tree.query_nearest(line, return_distance=True,
                                                   all_matches=False)
            if len(d):
                dist = min(dist, float(np.min(d)))
        dist = max(dist, 0.0) if np.isfinite(dist) else dist
        clearance = dist - deviation
        ok = clearance >= required
        if ok and required == 0 and dist == 0.0:  # touching: collision only if inside
            ok = not bool(np.any(self.meets_interior(pts)))
        return ok, clearance

    def check(self, points, required=0.0, deviation=0.0) -> CollisionReport:
        """Check the polyline ``points`` ``(S, 2)`` for required clearance ``required`` (m).

        ``deviation`` (m, scalar or per segment ``(S - 1,)``) bounds how far the true curve
        strays from each segment; a segment is in collision iff
        ``distance - deviation < required`` (and, for ``required == 0``, also iff it meets
        an obstacle's interior).
        """
        req = _nonneg(required, "required")
        a, b = segment_ends(points)
        dev_k = segment_deviations(deviation, len(a))
        dist, which = self.segment_distances(points)
        inside = self.meets_interior(points) if req == 0 else None

        def locate(k: int):
            return int(which[k]), self._closest_point(a[k], b[k], int(which[k]))

        return build_report(dist, dev_k, req, inside, locate if len(self.obstacles) else None)


class CombinedChecker:
    """Several checkers as one: a point is as clear as its clearance to the nearest of all."""

    def __init__(self, checkers: tuple[Checker, ...] | list[Checker]):
        self.checkers: tuple[Checker, ...] = tuple(checkers)

    def check(self, points, required: float = 0.0, deviation=0.0) -> CollisionReport:
        """The worst checker's report (clearance, worst point and obstacle), with the
        per-segment ``distances`` / ``violations`` and the first violation of all."""
        reports = [c.check(points, required, deviation) for c in self.checkers]
        worst = min(reports, key=lambda r: (r.ok, r.min_clearance))
        if any(r.violations is None or r.distances is None for r in reports):
            return worst
        violations = np.logical_or.reduce([np.asarray(r.violations, bool) for r in reports])
        first = int(np.flatnonzero(violations)[0]) if violations.any() else None
        distances = np.minimum.reduce([np.asarray(r.distances, float) for r in reports])
        return replace(worst, first_violation_index=first, distances=distances,
                       violations=violations)

    def verdict(self, points: np.ndarray, required: float,
                deviation: float) -> tuple[bool, float]:
        verdicts = [c.verdict(points, required, deviation) for c in self.checkers]
        return min(verdicts, key=lambda v: (v[0], v[1]))

    def collides_at(self, points: np.ndarray, required: float) -> bool:
        return any(c.collides_at(points, required) for c in self.checkers)

    def segment_violations(self, points: np.ndarray, required: float) -> np.ndarray:
        return np.logical_or.reduce([np.asarray(c.segment_violations(points, required), bool)
                                     for c in self.checkers])

    def segment_distances(self, points) -> tuple[np.ndarray, None]:
        results = [c.segment_distances(points) for c in self.checkers]
        return np.minimum.reduce([np.asarray(r[0]) for r in results]), None

    def meets_interior(self, points) -> np.ndarray:
        return np.logical_or.reduce([np.asarray(c.meets_interior(points))
                                     for c in self.checkers])

    def clearance(self, points) -> np.ndarray:
        return np.minimum.reduce([np.asarray(c.clearance(points)) for c in self.checkers])


def check_polyline(points, obstacles, required=0.0, deviation=0.0) -> CollisionReport:
    """One-shot :meth:`GeometryChecker.check` of ``points`` against every obstacle given."""
    return GeometryChecker(obstacles).check(points, required, deviation)
