"""Obstacle shapes: circles, axis-aligned rectangles and simple polygons (metres, y up).

Every obstacle is a frozen dataclass with

* ``hidden`` -- unknown to the map until the robot's camera sees it;
* ``appear_at`` / ``vanish_at`` -- seconds; the obstacle exists for
  ``appear_at <= t < vanish_at`` (``None`` = since forever / for ever);
* ``motion`` -- an optional :class:`Motion` (a constant velocity or a patrol along
  waypoints); the geometry as written is the shape at ``t = 0`` (at the first waypoint),
  :meth:`at` gives the static shape at time ``t``;
* exact geometry queries on ``(N, 2)`` point arrays and segment arrays:
  :meth:`distance` (0 inside), :meth:`segment_distance`, :meth:`contains` (open
  interior), :meth:`segment_meets_interior`.

Circles are exact: distances use the centre and radius analytically.  Their
:attr:`geometry` (shapely) is a polygon *circumscribing* the disk -- conservative, for
drawing and spatial indexing only, never for distances.  Rectangles use analytic formulas
for points and axis-aligned segments and shapely for other segments; polygons use shapely 2
(exact for polygons, up to floating point rounding).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np
import shapely

from prfplan.errors import InputError, finite_point, positive_metres

#: segments of the circumscribing polygon of a circle's ``geometry`` per quarter circle
CIRCLE_QUAD_SEGS = 32


# ----------------------------------------------------------------------------- helpers
def as_points(points, name: str = "points") -> np.ndarray:
    """``points`` as a float64 ``(N, 2)`` array (a single ``(2,)`` point becomes ``(1, 2)``)."""
    a = np.asarray(points, dtype=float)
    if a.ndim == 1 and a.shape == (2,):
        a = a.reshape(1, 2)
    if a.ndim != 2 or a.shape[1] != 2:
        raise InputError(f"{name}: expected an (N, 2) array of (x, y) rows, found shape {a.shape}")
    return a


def _segments(a, b) -> tuple[np.ndarray, np.ndarray]:
    a = as_points(a, "a")
    b = as_points(b, "b")
    if a.shape != b.shape:
        raise InputError(
            f"segments: expected a and b of equal shape, found {a.shape} and {b.shape}"
        )
    return a, b


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points ``p`` to segments ``a``-``b`` (broadcasting over leading axes)."""
    d = b - a
    dd = np.sum(d * d, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(dd > 0, np.sum((p - a) * d, axis=-1) / np.where(dd > 0, dd, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    q = a + t[..., None] * d
    return np.hypot(p[..., 0] - q[..., 0], p[..., 1] - q[..., 1])


def _time(value, name: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{name}: expected a number of seconds or None, found {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise InputError(f"{name}: expected a finite number of seconds, found {value!r}")
    return v


# ----------------------------------------------------------------------------- motion
@dataclass(frozen=True)
class Motion:
    """How an obstacle moves, a function of absolute time ``t`` (s) from 0 (SPEC section 7),
    whether or not the obstacle exists yet.

    Either ``velocity`` (vx, vy) m/s -- the shape is shifted by ``v * t`` -- or
    ``waypoints`` (>= 2 points, m) with ``speed`` > 0 m/s: the shape as written sits at the
    first waypoint; at time ``t`` it is shifted by ``p(t) - waypoints[0]`` where ``p(t)``
    moves along the waypoints at ``speed`` and, with ``loop``, from the last back to the
    first and round again (otherwise it stops at the last one).
    """

    velocity: tuple[float, float] | None = None
    waypoints: tuple[tuple[float, float], ...] | None = None
    speed: float | None = None
    loop: bool = False
    _legs: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if (self.velocity is None) == (self.waypoints is None):
            raise InputError("motion: expected either velocity or waypoints (with speed), "
                             f"found {self!r}")
        if self.velocity is not None:
            object.__setattr__(self, "velocity", finite_point(self.velocity, "velocity"))
            if self.speed is not None or self.loop:
                raise InputError("motion: expected speed and loop only with waypoints, "
                                 f"found speed={self.speed!r}, loop={self.loop!r}")
            object.__setattr__(self, "_legs", np.zeros((0, 5)))
            return
        assert self.waypoints is not None
        wps = tuple(finite_point(p, f"waypoints[{k}]") for k, p in enumerate(self.waypoints))
        if len(wps) < 2:
            raise InputError(f"waypoints: expected at least 2 points, found {len(wps)}")
        object.__setattr__(self, "waypoints", wps)
        object.__setattr__(self, "speed", positive_metres(self.speed, "speed"))
        if not isinstance(self.loop, (bool, np.bool_)):
            raise InputError(f"loop: expected true or false, found {self.loop!r}")
        object.__setattr__(self, "loop", bool(self.loop))
        pts = np.asarray(wps + ((wps[0],) if self.loop else ()), float)
        d = np.diff(pts, axis=0)
        length = np.hypot(d[:, 0], d[:, 1])
        if not np.all(length > 0):
            raise InputError("waypoints: expected consecutive waypoints to differ, found "
                             f"{[list(p) for p in wps]}")
        s0 = np.concatenate([[0.0], np.cumsum(length)[:-1]])
        # per leg: start arc length, length, start point (relative to waypoints[0])
        legs = np.column_stack([s0, length, pts[:-1] - pts[0]])
        object.__setattr__(self, "_legs", legs)

    @cached_property
    def length(self) -> float:
        """Path length (m) of one pass over the waypoints (a closed loop with ``loop``)."""
        return float(self._legs[-1, 0] + self._legs[-1, 1]) if len(self._legs) else 0.0

    def offset(self, t) -> np.ndarray:
        """Shift (m) of the shape at time(s) ``t`` (s): ``(2,)`` for a scalar, ``(N, 2)``
        for an array of times."""
        if isinstance(t, (int, float)):
            return np.array(self._offset_scalar(float(t)))
        ts = np.asarray(t, float)
        flat = ts.reshape(-1)
        if self.velocity is not None:
            out = flat[:, None] * np.asarray(self.velocity)[None, :]
        else:
            out = self._along(flat)
        return out[0] if ts.ndim == 0 else out

    def _offset_scalar(self, t: float) -> tuple[float, float]:
        """:meth:`offset` of one time, in plain floats (the simulator's hot path)."""
        if self.velocity is not None:
            return (self.velocity[0] * t, self.velocity[1] * t)
        assert self.speed is not None
        legs = self._leg_list
        total = self.length
        s = max(t, 0.0) * self.speed
        s = s % total if self.loop else min(s, total)
        k = max(0, min(bisect.bisect_right(self._leg_starts, s) - 1, len(legs) - 1))
        s0, length, ax, ay, bx, by = legs[k]
        f = (s - s0) / length
        return (ax + f * (bx - ax), ay + f * (by - ay))

    @cached_property
    def _leg_list(self) -> list[tuple[float, float, float, float, float, float]]:
        legs = self._legs
        out = []
        for k in range(len(legs)):
            a = legs[k, 2:4]
            b = legs[k + 1, 2:4] if k + 1 < len(legs) else a + self._last_dir()
            out.append((float(legs[k, 0]), float(legs[k, 1]), float(a[0]), float(a[1]),
                        float(b[0]), float(b[1])))
        return out

    @cached_property
    def _leg_starts(self) -> list[float]:
        return [float(v) for v in self._legs[:, 0]]

    def _along(self, ts: np.ndarray) -> np.ndarray:
        legs, total = self._legs, self.length
        assert self.speed is not None
        s = np.maximum(ts, 0.0) * self.speed
        s = np.mod(s, total) if self.loop else np.minimum(s, total)
        k = np.clip(np.searchsorted(legs[:, 0], s, side="right") - 1, 0, len(legs) - 1)
        f = (s - legs[k, 0]) / legs[k, 1]
        start = legs[k, 2:4]
        nxt = np.vstack([legs[1:, 2:4], [legs[-1, 2:4] + self._last_dir()]])[k]
        return start + f[:, None] * (nxt - start)

    def _last_dir(self) -> np.ndarray:
        assert self.waypoints is not None
        w = np.asarray(self.waypoints, float)
        end = w[0] if self.loop else w[-1]
        return end - w[-2 if not self.loop else -1]

    def velocity_at(self, t: float) -> tuple[float, float]:
        """Velocity (m/s) at time ``t`` (s): zero once a non-looping patrol has stopped."""
        if self.velocity is not None:
            return (float(self.velocity[0]), float(self.velocity[1]))
        assert self.speed is not None
        total = self.length
        s = max(float(t), 0.0) * self.speed
        if not self.loop and s >= total:
            return (0.0, 0.0)
        if self.loop:
            s = s % total
        legs = self._leg_list
        k = max(0, min(bisect.bisect_right(self._leg_starts, s) - 1, len(legs) - 1))
        _s0, length, ax, ay, bx, by = legs[k]
        f = self.speed / length
        return ((bx - ax) * f, (by - ay) * f)

    def to_dict(self) -> dict:
        if self.velocity is not None:
            return {"velocity": list(self.velocity)}
        assert self.waypoints is not None
        return {"waypoints": [list(p) for p in self.waypoints], "speed": self.speed,
                "loop": self.loop}


class _Common:
    """Behaviour shared by all obstacle shapes (timing, visibility, shapely helpers)."""

    hidden: bool
    appear_at: float | None
    vanish_at: float | None
    motion: Motion | None
    geometry: shapely.Geometry  # provided by each shape

    def _check_common(self) -> None:
        if not isinstance(self.hidden, (bool, np.bool_)):
            raise InputError(f"hidden: expected true or false, found {self.hidden!r}")
        object.__setattr__(self, "hidden", bool(self.hidden))
        appear = _time(self.appear_at, "appear_at")
        vanish = _time(self.vanish_at, "vanish_at")
        if appear is not None and vanish is not None and not appear < vanish:
            raise InputError(
                f"vanish_at: expected a time after appear_at = {appear} s, found {vanish}"
            )
        object.__setattr__(self, "appear_at", appear)
        object.__setattr__(self, "vanish_at", vanish)
        if self.motion is not None and not isinstance(self.motion, Motion):
            raise InputError(f"motion: expected a Motion or None, found {self.motion!r}")

    @property
    def moving(self) -> bool:
        """True if the obstacle has a :class:`Motion`."""
        return self.motion is not None

    def offset_at(self, t: float) -> tuple[float, float]:
        """Shift (m) of the shape at time ``t`` (s); ``(0, 0)`` without motion."""
        if self.motion is None:
            return (0.0, 0.0)
        o = self.motion.offset(float(t))
        return (float(o[0]), float(o[1]))

    def velocity_at(self, t: float) -> tuple[float, float]:
        """Velocity (m/s) at time ``t`` (s); ``(0, 0)`` without motion."""
        return (0.0, 0.0) if self.motion is None else self.motion.velocity_at(t)

    def shifted(self, dx: float, dy: float):
        """The shape moved by ``(dx, dy)`` m, without motion (each shape defines it)."""
        raise NotImplementedError

    def at(self, t: float):
        """The static shape where this obstacle is at time ``t`` (s): moved, no motion."""
        if self.motion is None:
            return self
        dx, dy = self.offset_at(t)
        return self.shifted(dx, dy)

    def active_at(self, t: float) -> bool:
        """True if the obstacle exists at time ``t`` (s): ``appear_at <= t < vanish_at``."""
        if self.appear_at is not None and t < self.appear_at:
            return False
        return not (self.vanish_at is not None and t >= self.vanish_at)

    @property
    def is_dynamic(self) -> bool:
        """True if the obstacle appears or vanishes at some time."""
        return self.appear_at is not None or self.vanish_at is not None

    def _common_dict(self) -> dict:
        out: dict = {}
        if self.hidden:
            out["hidden"] = True
        if self.appear_at is not None:
            out["appear_at"] = self.appear_at
        if self.vanish_at is not None:
            out["vanish_at"] = self.vanish_at
        if self.motion is not None:
            out["motion"] = self.motion.to_dict()
        return out

    # shapely fall-backs (exact for polygonal geometry) -----------------------------
    def _shapely_distance(self, pts: np.ndarray) -> np.ndarray:
        if len(pts) == 0:
            return np.zeros(0)
        with np.errstate(all="ignore"):  # GEOS may flag subnormal coordinates
            return shapely.distance(shapely.points(pts), self.geometry)

    def _shapely_segment_distance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        if len(a) == 0:
            return np.zeros(0)
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        with np.errstate(all="ignore"):
            return shapely.distance(lines, self.geometry)

    def _shapely_segment_meets_interior(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        if len(a) == 0:
            return np.zeros(0, bool)
        out = np.zeros(len(a), bool)
        point = np.all(a == b, axis=1)
        if point.any():
            out[point] = shapely.contains_xy(self.geometry, a[point, 0], a[point, 1])
        line = ~point
        if line.any():
            lines = shapely.linestrings(np.stack([a[line], b[line]], axis=1))
            # DE-9IM: the interiors intersect
            with np.errstate(all="ignore"):
                out[line] = shapely.relate_pattern(lines, self.geometry, "T********")
        return out


# ----------------------------------------------------------------------------- shapes
@dataclass(frozen=True)
class Circle(_Common):
    """A disk of ``radius`` (m) > 0 centred at ``center`` (m)."""

    center: tuple[float, float]
    radius: float
    hidden: bool = False
    appear_at: float | None = None
    vanish_at: float | None = None
    motion: Motion | None = None

    kind = "circle"

    def __post_init__(self):
        object.__setattr__(self, "center", finite_point(self.center, "center"))
        object.__setattr__(self, "radius", positive_metres(self.radius, "radius"))
        self._check_common()

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the disk (m)."""
        (x, y), r = self.center, self.radius
        return (x - r, y - r, x + r, y + r)

    @cached_property
    def geometry(self) -> shapely.Polygon:
        """A polygon circumscribing the disk (contains it) -- for drawing and indexing only."""
        n = 4 * CIRCLE_QUAD_SEGS
        return shapely.Point(self.center).buffer(
            self.radius / math.cos(math.pi / n) * (1 + 1e-12), quad_segs=CIRCLE_QUAD_SEGS
        )

    def center_distance(self, points) -> np.ndarray:
        """Distance (m) from each point to the centre."""
        p = as_points(points)
        return np.hypot(p[:, 0] - self.center[0], p[:, 1] - self.center[1])

    def distance(self, points) -> np.ndarray:
        """Exact distance (m) from each point to the disk; 0 inside."""
        return np.maximum(self.center_distance(points) - self.radius, 0.0)

    def contains(self, points) -> np.ndarray:
        """True where a point lies in the open disk."""
        return self.center_distance(points) < self.radius

    def _segment_center_distance(self, a, b) -> np.ndarray:
        a, b = _segments(a, b)
        return point_segment_distance(np.asarray(self.center), a, b)

    def segment_distance(self, a, b) -> np.ndarray:
        """Exact distance (m) from each segment ``a[k]``-``b[k]`` to the disk; 0 if they meet."""
        return np.maximum(self._segment_center_distance(a, b) - self.radius, 0.0)

    def segment_meets_interior(self, a, b) -> np.ndarray:
        """True where segment ``a[k]``-``b[k]`` enters the open disk."""
        return self._segment_center_distance(a, b) < self.radius

    def shifted(self, dx: float, dy: float) -> Circle:
        """This disk moved by ``(dx, dy)`` m, without motion."""
        return replace(self, center=(self.center[0] + dx, self.center[1] + dy), motion=None)

    def to_dict(self) -> dict:
        return {"type": "circle", "center": list(self.center), "radius": self.radius,
                **self._common_dict()}


@dataclass(frozen=True)
class Rectangle(_Common):
    """An axis-aligned rectangle ``min`` = (xmin, ymin) to ``max`` = (xmax, ymax) (m)."""

    min: tuple[float, float]
    max: tuple[float, float]
    hidden: bool = False
    appear_at: float | None = None
    vanish_at: float | None = None
    motion: Motion | None = None

    kind = "rectangle"

    def __post_init__(self):
        lo = finite_point(self.min, "min")
        hi = finite_point(self.max, "max")
        if not (lo[0] < hi[0] and lo[1] < hi[1]):
            raise InputError(f"max: expected both coordinates greater than min = {list(lo)}, "
                             f"found {list(hi)}")
        object.__setattr__(self, "min", lo)
        object.__setattr__(self, "max", hi)
        self._check_common()

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        return (self.min[0], self.min[1], self.max[0], self.max[1])

    @cached_property
    def geometry(self) -> shapely.Polygon:
        g = shapely.box(*self.bounds)
        shapely.prepare(g)
        return g

    def distance(self, points) -> np.ndarray:
        """Exact distance (m) from each point to the rectangle; 0 inside or on it."""
        p = as_points(points)
        dx = np.maximum(np.maximum(self.min[0] - p[:, 0], p[:, 0] - self.max[0]), 0.0)
        dy = np.maximum(np.maximum(self.min[1] - p[:, 1], p[:, 1] - self.max[1]), 0.0)
        return np.hypot(dx, dy)

    def contains(self, points) -> np.ndarray:
        """True where a point lies in the open rectangle."""
        p = as_points(points)
        return ((p[:, 0] > self.min[0]) & (p[:, 0] < self.max[0])
                & (p[:, 1] > self.min[1]) & (p[:, 1] < self.max[1]))

    def segment_distance(self, a, b) -> np.ndarray:
        """Exact distance (m) from each segment to the rectangle (analytic if axis-aligned)."""
        a, b = _segments(a, b)
        axis = (a[:, 0] == b[:, 0]) | (a[:, 1] == b[:, 1])
        out = np.empty(len(a))
        if axis.any():
            lo = np.minimum(a[axis], b[axis])
            hi = np.maximum(a[axis], b[axis])
            dx = np.maximum(np.maximum(self.min[0] - hi[:, 0], lo[:, 0] - self.max[0]), 0.0)
            dy = np.maximum(np.maximum(self.min[1] - hi[:, 1], lo[:, 1] - self.max[1]), 0.0)
            out[axis] = np.hypot(dx, dy)
        if not axis.all():
            out[~axis] = self._shapely_segment_distance(a[~axis], b[~axis])
        return out

    def segment_meets_interior(self, a, b) -> np.ndarray:
        """True where a segment enters the open rectangle."""
        a, b = _segments(a, b)
        axis = (a[:, 0] == b[:, 0]) | (a[:, 1] == b[:, 1])
        out = np.empty(len(a), bool)
        if axis.any():
            lo = np.minimum(a[axis], b[axis])
            hi = np.maximum(a[axis], b[axis])
            # a degenerate (zero-width) axis needs the coordinate strictly inside; a proper
            # extent [lo, hi] needs to overlap the open interval (min, max).
            ok = np.ones(len(lo), bool)
            for k in (0, 1):
                ok &= (lo[:, k] < self.max[k]) & (hi[:, k] > self.min[k])
            out[axis] = ok
        if not axis.all():
            out[~axis] = self._shapely_segment_meets_interior(a[~axis], b[~axis])
        return out

    def shifted(self, dx: float, dy: float) -> Rectangle:
        """This rectangle moved by ``(dx, dy)`` m, without motion."""
        return replace(self, min=(self.min[0] + dx, self.min[1] + dy),
                       max=(self.max[0] + dx, self.max[1] + dy), motion=None)

    def to_dict(self) -> dict:
        return {"type": "rectangle", "min": list(self.min), "max": list(self.max),
                **self._common_dict()}


@dataclass(frozen=True)
class Polygon(_Common):
    """A simple polygon with vertices ``points`` ((x, y) m, >= 3, either orientation)."""

    points: tuple[tuple[float, float], ...] = field()
    hidden: bool = False
    appear_at: float | None = None
    vanish_at: float | None = None
    motion: Motion | None = None

    kind = "polygon"

    def __post_init__(self):
        try:
            pts = np.asarray(self.points, dtype=float)
        except (TypeError, ValueError):
            raise InputError(
                f"points: expected a list of >= 3 points [x, y] (m), found {self.points!r}"
            ) from None
        if pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)):
            raise InputError(
                f"points: expected a list of >= 3 finite points [x, y] (m), found {self.points!r}"
            )
        if len(pts) >= 2 and np.array_equal(pts[0], pts[-1]):
            pts = pts[:-1]  # an explicitly closed ring
        if len(pts) < 3:
            raise InputError(f"points: expected >= 3 distinct vertices, found {len(pts)}")
        geom = shapely.Polygon(pts)
        if not geom.is_valid or not geom.area > 0:
            reason = shapely.is_valid_reason(geom)
            raise InputError(
                f"points: expected a simple polygon with non-zero area, found {reason} "
                f"(area {geom.area:g})"
            )
        object.__setattr__(self, "points", tuple((float(x), float(y)) for x, y in pts))
        self._check_common()

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        x0, y0, x1, y1 = (float(v) for v in self.geometry.bounds)
        return (x0, y0, x1, y1)

    @cached_property
    def geometry(self) -> shapely.Polygon:
        g = shapely.Polygon(self.points)
        shapely.prepare(g)
        return g

    @cached_property
    def _edges(self) -> tuple[np.ndarray, np.ndarray]:
        a = np.asarray(self.points, float)
        return a, np.roll(a, -1, axis=0)

    def distance(self, points) -> np.ndarray:
        """Exact distance (m) from each point to the polygon; 0 inside or on it.

        Outside, the distance to the nearest edge (numpy, like GEOS); inside via shapely.
        """
        p = as_points(points)
        out = np.empty(len(p))
        if len(p) == 0:
            return out
        ea, eb = self._edges
        step = max(1, (1 << 20) // len(ea))
        for s in range(0, len(p), step):
            q = p[s:s + step, None, :]
            out[s:s + step] = point_segment_distance(q, ea[None], eb[None]).min(axis=1)
        out[self.contains(p)] = 0.0
        return out

    def contains(self, points) -> np.ndarray:
        """True where a point lies in the open polygon (not on its boundary)."""
        p = as_points(points)
        if len(p) == 0:
            return np.zeros(0, bool)
        with np.errstate(all="ignore"):
            return shapely.contains_xy(self.geometry, p[:, 0], p[:, 1])

    def segment_distance(self, a, b) -> np.ndarray:
        a, b = _segments(a, b)
        return self._shapely_segment_distance(a, b)

    def segment_meets_interior(self, a, b) -> np.ndarray:
        a, b = _segments(a, b)
        return self._shapely_segment_meets_interior(a, b)

    def shifted(self, dx: float, dy: float) -> Polygon:
        """This polygon moved by ``(dx, dy)`` m, without motion."""
        return replace(self, points=tuple((x + dx, y + dy) for x, y in self.points),
                       motion=None)

    def to_dict(self) -> dict:
        return {"type": "polygon", "points": [list(p) for p in self.points],
                **self._common_dict()}


Obstacle = Circle | Rectangle | Polygon
OBSTACLE_TYPES: dict[str, type] = {"circle": Circle, "rectangle": Rectangle, "polygon": Polygon}


def select_obstacles(obstacles, at_time: float | None = 0.0, include_hidden: bool = False) -> list:
    """The obstacles active at ``at_time`` (``None``: ignore timing), hidden ones optional."""
    out = []
    for ob in obstacles:
        if not isinstance(ob, (Circle, Rectangle, Polygon)):
            raise InputError(f"obstacles: expected Circle, Rectangle or Polygon, found {ob!r}")
        if ob.hidden and not include_hidden:
            continue
        if at_time is not None and not ob.active_at(at_time):
            continue
        out.append(ob)
    return out
