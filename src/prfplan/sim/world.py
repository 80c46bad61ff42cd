"""The true, dynamic world of a simulation: obstacles in time, exact distances and raycasts.

:class:`DynamicWorld` holds the scenario's obstacles (:class:`~prfplan.world.obstacles.Circle`,
``Rectangle``, ``Polygon`` with ``hidden``, ``appear_at``, ``vanish_at`` in seconds) and,
optionally, the blocked squares of an occupancy :class:`~prfplan.grid.Grid` (static and
always present; a blocked cell is the square of side ``cell`` centred on its node).

* :meth:`DynamicWorld.active` -- indices of the obstacles present at ``t``
  (``appear_at <= t < vanish_at``; a missing bound means "always").
* :meth:`DynamicWorld.events_between` -- appear / vanish instants in ``(t0, t1]``.
* :meth:`DynamicWorld.distance` -- exact distance (m) from points to the nearest active
  obstacle or blocked square (``inf`` when there is none).  This is the *independent*
  collision check of a driven trace: it uses the true geometry (circles analytically,
  rectangles analytically, polygons by their edges), never the planner's grid.
* Moving obstacles (``motion``, or :meth:`DynamicWorld.set_motion` for other robots) are
  shifted to where they are at ``t`` in every query; :meth:`DynamicWorld.distance_along`
  gives each point its own time (a driven trace against the true motion).
* :meth:`DynamicWorld.raycast` -- exact first hits of rays: analytic ray-circle and
  ray-segment intersections, vectorised in numpy over all rays x all edges (obstacles and
  blocked squares far from the origin are culled by their bounding boxes first).

A ray hits an obstacle at its first boundary point at distance ``r >= 0``; a ray whose
origin lies inside an obstacle hits it at ``r = 0``.  A ray that hits nothing within
``max_range`` reports ``range = max_range`` and ``hit = -1``; ``hit = -2`` marks a blocked
square of the occupancy map.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from prfplan.curve.collision import obstacles_from_occupancy
from prfplan.errors import InputError
from prfplan.grid.inflate import grid_from_occupancy_map
from prfplan.grid.lattice import Grid
from prfplan.jit import kernel_for
from prfplan.sim.kernels import (
    KIND_CIRCLE,
    KIND_EDGES,
    KIND_OTHER,
    motion_offsets_kernel,
    motion_velocities_kernel,
    nearest_kernel,
    pack_motions,
    raycast_kernel,
)
from prfplan.world.maps import load_map
from prfplan.world.obstacles import Circle, Polygon, Rectangle, as_points

__all__ = ["HIT_MAP", "HIT_NONE", "DynamicWorld", "WorldEvent"]

#: ``hit_index`` of a ray that hits nothing within range
HIT_NONE = -1
#: ``hit_index`` of a ray that hits a blocked square of the occupancy map
HIT_MAP = -2

_NONE_SEEN = np.zeros(0, np.int64)  # no ray looked through anything
_NONE_SEEN.setflags(write=False)
_CHUNK = 1 << 19  # max point x shape pairs evaluated at once in distance()


@dataclass(frozen=True)
class WorldEvent:
    """An obstacle ``obstacle`` (index) ``appeared`` or ``vanished`` at time ``t`` (s)."""

    t: float
    kind: str
    obstacle: int


def _rect_edges(lo, hi) -> np.ndarray:
    x0, y0 = lo
    x1, y1 = hi
    return np.array([[x0, y0, x1, y0], [x1, y0, x1, y1], [x1, y1, x0, y1], [x0, y1, x0, y0]],
                    float)


class DynamicWorld:
    """The true world (see the module doc).  ``obstacles``: a sequence of obstacle shapes
    (their indices are the obstacle indices used everywhere); ``grid``: an optional
    :class:`~prfplan.grid.Grid` whose ``occupied`` squares are static obstacles."""

    def __init__(self, obstacles: Iterable[Any] = (), grid: Grid | None = None) -> None:
        obs = tuple(obstacles)
        for ob in obs:
            if not isinstance(ob, (Circle, Rectangle, Polygon)):
                raise InputError(f"obstacles: expected Circle, Rectangle or Polygon, found {ob!r}")
        self.obstacles = obs
        self.grid = grid
        squares: tuple = ()
        if grid is not None:
            if not isinstance(grid, Grid):
                raise InputError(f"grid: expected a prfplan Grid or None, found {grid!r}")
            squares = obstacles_from_occupancy(grid)
        self.squares: tuple[Rectangle, ...] = squares
        J = len(obs)
        self._appear = np.array([-np.inf if o.appear_at is None else o.appear_at for o in obs])
        self._vanish = np.array([np.inf if o.vanish_at is None else o.vanish_at for o in obs])
        self._dynamic = bool(np.any(np.isfinite(self._appear)) or np.any(np.isfinite(self._vanish)))
        # slots: obstacles 0..J-1, then the blocked squares J..J+Q-1
        shapes = list(obs) + list(squares)
        S = len(shapes)
        self._n_slots = S
        self._slot_hit = np.concatenate([np.arange(J), np.full(len(squares), HIT_MAP)]).astype(
            np.int64)
        self._bbox = np.array([s.bounds for s in shapes], float).reshape(S, 4)
        self._is_circle = np.array([isinstance(s, Circle) for s in shapes], bool)
        self._circ_slots = np.flatnonzero(self._is_circle)
        self._circ_c = np.array([shapes[k].center for k in self._circ_slots], float).reshape(-1, 2)
        self._circ_r = np.array([shapes[k].radius for k in self._circ_slots], float)
        edges, owner = [], []
        for k, s in enumerate(shapes):
            if isinstance(s, Rectangle):
                e = _rect_edges(s.min, s.max)
            elif isinstance(s, Polygon):
                p = np.asarray(s.points, float)
                e = np.hstack([p, np.roll(p, -1, axis=0)])
            else:
                continue
            edges.append(e)
            owner.append(np.full(len(e), k, np.int64))
        self._edges = np.vstack(edges) if edges else np.zeros((0, 4))
        self._edge_slot = np.concatenate(owner) if owner else np.zeros(0, np.int64)
        # rectangles (obstacles + squares) for the analytic distance
        self._rect_slots = np.array([k for k, s in enumerate(shapes) if isinstance(s, Rectangle)],
                                    np.int64)
        self._rect_lo = self._bbox[self._rect_slots, :2] if len(self._rect_slots) else \
            np.zeros((0, 2))
        self._rect_hi = self._bbox[self._rect_slots, 2:] if len(self._rect_slots) else \
            np.zeros((0, 2))
        self._poly_slots = np.array([k for k, s in enumerate(shapes) if isinstance(s, Polygon)],
                                    np.int64)
        self._shapes = shapes
        # the compiled kernels' view: per slot its kind, geometry and range of edges
        self._kind = np.array([KIND_CIRCLE if isinstance(s, Circle) else KIND_EDGES
                               for s in shapes], np.int64)
        self._geom = np.zeros((S, 4))
        for k, s in enumerate(shapes):
            self._geom[k] = (*s.center, s.radius, 0.0) if isinstance(s, Circle) else s.bounds
        counts = np.bincount(self._edge_slot, minlength=S) if S else np.zeros(0, np.int64)
        self._e1 = np.cumsum(counts).astype(np.int64)
        self._e0 = (self._e1 - counts).astype(np.int64)
        self._is_rect = np.array([isinstance(s, Rectangle) for s in shapes], bool)
        # obstacles only (the trace check): polygons are measured in Python
        self._ob_kind = np.array([KIND_OTHER if isinstance(o, Polygon) else self._kind[k]
                                  for k, o in enumerate(obs)], np.int64)
        self._zero_off = np.zeros((S, 2))
        self._zero_off.setflags(write=False)
        self._ray_work = 0  # (ray, shape) pairs cast so far: the kernels' size (jit.py)
        # moving slots: an offset function of time each (obstacle motion, or set later)
        self._offset_fns: dict[int, Callable[[float], Any]] = {
            k: ob.motion.offset for k, ob in enumerate(obs) if ob.motion is not None}
        self._velocity_fns: dict[int, Callable[[float], Any]] = {
            k: ob.motion.velocity_at for k, ob in enumerate(obs) if ob.motion is not None}
        if self._offset_fns:
            self._dynamic = True
        self._off_cache: tuple[float, np.ndarray] | None = None
        self._vel_cache: tuple[float, np.ndarray] | None = None
        self._act_cache: tuple[float, np.ndarray] | None = None
        self._all_cache: tuple[np.ndarray, bool] | None = None
        times = np.concatenate([self._appear, self._vanish])
        times = times[np.isfinite(times)]
        #: the last appear / vanish instant (s): nothing changes after it
        self._last_change = float(times.max()) if len(times) else -np.inf
        self._pack_motions()

    def _pack_motions(self) -> None:
        """The obstacles moved by their own :class:`Motion`, packed for the kernel; the
        others that move (:meth:`set_motion`) are asked in Python."""
        own = [(k, self.obstacles[k].motion) for k, fn in sorted(self._offset_fns.items())
               if k < len(self.obstacles) and self.obstacles[k].motion is not None
               and fn == self.obstacles[k].motion.offset]
        self._motion_pack = pack_motions(own)
        self._py_movers = tuple(k for k in sorted(self._offset_fns)
                                if k not in {j for j, _ in own})

    # ------------------------------------------------------------------ motion
    @property
    def moving(self) -> tuple[int, ...]:
        """Indices of the obstacles that move."""
        return tuple(sorted(self._offset_fns))

    def set_motion(self, index: int, offset: Callable[[float], Any],
                   velocity: Callable[[float], Any]) -> None:
        """Make obstacle ``index`` move: ``offset(t)`` its shift (m) and ``velocity(t)``
        (m/s) at time ``t`` (s) -- e.g. another robot whose course is only known as it
        drives."""
        self._offset_fns[int(index)] = offset
        self._velocity_fns[int(index)] = velocity
        self._dynamic = True
        self._off_cache = None
        self._vel_cache = None
        self._pack_motions()

    def offset(self, index: int, t: float) -> np.ndarray:
        """``(2,)`` shift (m) of obstacle ``index`` at time ``t`` (s)."""
        off = self._slot_offsets(t)
        return np.zeros(2) if off is None else off[int(index)]

    def velocity(self, index: int, t: float) -> np.ndarray:
        """``(2,)`` velocity (m/s) of obstacle ``index`` at time ``t`` (s)."""
        fn = self._velocity_fns.get(int(index))
        return np.zeros(2) if fn is None else np.asarray(fn(float(t)), float).reshape(2)

    def velocities(self, t: float) -> np.ndarray:
        """``(J, 2)`` velocity (m/s) of every obstacle at ``t`` (s), zero for those that do
        not move (read-only; the last time's are kept)."""
        t = float(t)
        cached = self._vel_cache
        if cached is not None and cached[0] == t:
            return cached[1]
        vel = np.zeros((len(self.obstacles), 2))
        pack = self._motion_pack
        if len(pack[0]):
            kernel_for(motion_velocities_kernel, len(pack[0]))(t, *pack, vel)
        for k in self._py_movers:
            if k < len(self.obstacles):
                vel[k] = np.asarray(self._velocity_fns[k](t), float).reshape(2)
        vel.setflags(write=False)
        self._vel_cache = (t, vel)
        return vel

    def motion_state(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """``(offsets (J, 2) m, velocities (J, 2) m/s)`` of the obstacles at ``t`` (s)."""
        off = self._slot_offsets(t)
        J = len(self.obstacles)
        return (np.zeros((J, 2)) if off is None else off[:J]), self.velocities(t)

    def kernel_shapes(self) -> tuple[np.ndarray, np.ndarray]:
        """``(kind (J,), geometry (J, 4))`` of the obstacles as the kernels read them
        (:mod:`prfplan.sim.kernels`: a circle's ``cx, cy, r``, a rectangle's bounds;
        polygons are :data:`~prfplan.sim.kernels.KIND_OTHER`)."""
        return self._ob_kind, self._geom[:len(self.obstacles)]

    def shape_at(self, index: int, t: float) -> Any:
        """The static shape of obstacle ``index`` where it is at time ``t`` (s)."""
        ob = self.obstacles[index]
        if int(index) not in self._offset_fns:
            return ob
        dx, dy = self.offset(index, t)
        return ob.shifted(float(dx), float(dy))

    def _slot_offsets(self, t: float) -> np.ndarray | None:
        """``(S, 2)`` shift of every slot at ``t`` (None: nothing moves; the last time's
        shifts are kept, several queries ask for the same time)."""
        if not self._offset_fns:
            return None
        t = float(t)
        cached = self._off_cache
        if cached is not None and cached[0] == t:
            return cached[1]
        off = self._offsets_table(np.array([t]), self._n_slots)[:, 0, :]
        self._off_cache = (t, off)
        return off

    def _offsets_table(self, ts: np.ndarray, rows: int) -> np.ndarray:
        """``(rows, N, 2)`` shift of obstacles / slots ``0..rows-1`` at times ``ts (N,)``
        (zero for those that do not move)."""
        off = np.zeros((rows, len(ts), 2))
        pack = self._motion_pack
        if len(pack[0]):
            kernel_for(motion_offsets_kernel, len(pack[0]) * len(ts))(ts, *pack, off)
        for k in self._py_movers:
            if k < rows:
                fn: Any = self._offset_fns[k]
                if len(ts) == 1:
                    off[k, 0] = np.asarray(fn(float(ts[0])), float).reshape(2)
                elif getattr(fn, "vectorized", False):
                    off[k] = np.asarray(fn(ts), dtype=float).reshape(-1, 2)
                else:
                    off[k] = [np.asarray(fn(float(t)), float).reshape(2) for t in ts]
        return off

    def distance_along(self, points: Any, times: Any) -> tuple[np.ndarray, np.ndarray]:
        """Exact distance (m) from each point ``(N, 2)`` at its own time ``times (N,)`` (s)
        to the nearest obstacle active then (moved to where it is then) or blocked square;
        and the nearest one's index (``-1`` none, ``-2`` a blocked square)."""
        pts = as_points(points)
        ts = np.asarray(times, float).reshape(-1)
        best = np.full(len(pts), np.inf)
        arg = np.full(len(pts), HIT_NONE, np.int64)
        if len(pts) == 0:
            return best, arg
        if self.squares:
            best = np.min(np.stack([sq.distance(pts) for sq in self.squares]), axis=0) \
                if len(self.squares) < 64 else self._squares_distance(pts)
            arg = np.where(np.isfinite(best), HIT_MAP, HIT_NONE).astype(np.int64)
        J = len(self.obstacles)
        if J == 0:
            return best, arg
        off = self._offsets_table(ts, J)
        for k in self._poly_slots[self._poly_slots < J]:  # polygons here, the rest compiled
            d = self.obstacles[k].distance(pts - off[k])
            d = np.where((self._appear[k] <= ts) & (ts < self._vanish[k]), d, np.inf)
            better = d < best
            best = np.where(better, d, best)
            arg = np.where(better, k, arg).astype(np.int64)
        kernel_for(nearest_kernel, J * len(pts))(
            np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]), ts,
            self._appear, self._vanish, self._ob_kind, self._geom, off, best, arg)
        return best, arg

    def _squares_distance(self, pts: np.ndarray) -> np.ndarray:
        lo = self._bbox[len(self.obstacles):, :2]
        hi = self._bbox[len(self.obstacles):, 2:]
        best = np.full(len(pts), np.inf)
        step = max(1, _CHUNK // max(len(lo), 1))
        for s in range(0, len(pts), step):
            p = pts[s:s + step]
            dx = np.maximum(np.maximum(lo[None, :, 0] - p[:, None, 0],
                                       p[:, None, 0] - hi[None, :, 0]), 0.0)
            dy = np.maximum(np.maximum(lo[None, :, 1] - p[:, None, 1],
                                       p[:, None, 1] - hi[None, :, 1]), 0.0)
            best[s:s + step] = np.hypot(dx, dy).min(axis=1)
        return best

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_scenario(cls, scenario: Any) -> DynamicWorld:
        """The true world of a :class:`~prfplan.world.scenario.Scenario`: all its obstacles
        (hidden and timed ones included) and the blocked squares of its map, if any."""
        grid = None
        if getattr(scenario, "map", None) is not None:
            omap = scenario.occupancy
            if omap is None:
                omap = load_map(scenario.map)
            grid = grid_from_occupancy_map(omap)
        return cls(scenario.obstacles, grid)

    def __len__(self) -> int:
        return len(self.obstacles)

    @property
    def last_change(self) -> float:
        """The last appear / vanish instant (s; ``-inf`` when there is none): no obstacle
        appears or vanishes after it."""
        return self._last_change

    @property
    def is_dynamic(self) -> bool:
        """True if some obstacle appears, vanishes or moves."""
        return self._dynamic

    # ------------------------------------------------------------------ time
    def active_mask(self, t: float) -> np.ndarray:
        """``(J,)`` bool: obstacle present at time ``t`` (s)."""
        t = float(t)
        return (self._appear <= t) & (t < self._vanish)

    def active(self, t: float) -> tuple[int, ...]:
        """Indices of the obstacles present at time ``t`` (s)."""
        return tuple(int(k) for k in np.flatnonzero(self.active_mask(t)))

    def defer_appearances(self, t0: float, t1: float, center: Any, radius: float,
                          scheduled: dict[int, float] | None = None,
                          max_delay: float = np.inf, goal: Any = None) -> list[int]:
        """Postpone, to half a window after ``t1``, each obstacle due to appear in
        ``(t0, t1]`` that would appear within ``radius`` (m) of ``center``: things do not
        materialise on top of the robot; they appear once it has moved clear -- but not
        more than ``max_delay`` s after their ``scheduled`` time (obstacle -> s, the first
        scheduled time of those already postponed), nor when it would also land within
        ``radius`` of ``goal`` (the robot's destination: it would never be clear of it).
        Returns the postponed indices."""
        if t0 >= self._last_change:
            return []
        due = np.flatnonzero((self._appear > t0) & (self._appear <= t1))
        deferred: list[int] = []
        point = np.asarray(center, float).reshape(1, 2)
        scheduled = scheduled or {}
        for k in due.tolist():
            first = scheduled.get(k, float(self._appear[k]))
            if t1 - first >= max_delay:
                continue
            shape = self.shape_at(k, t1)
            if goal is not None and float(shape.distance(
                    np.asarray(goal, float).reshape(1, 2))[0]) < radius:
                continue
            if float(shape.distance(point)[0]) < radius:
                self._appear[k] = t1 + 0.5 * (t1 - t0)
                self._act_cache = None
                self._last_change = max(self._last_change, float(self._appear[k]))
                deferred.append(k)
        return deferred

    def events_between(self, t0: float, t1: float) -> list[WorldEvent]:
        """Appear / vanish events with ``t0 < t <= t1``, in time order (ties: appear first,
        then by index)."""
        t0, t1 = float(t0), float(t1)
        out: list[WorldEvent] = []
        if t0 >= self._last_change:
            return out
        for kind, times in (("appeared", self._appear), ("vanished", self._vanish)):
            for k in np.flatnonzero((times > t0) & (times <= t1)):
                out.append(WorldEvent(float(times[k]), kind, int(k)))
        out.sort(key=lambda e: (e.t, e.kind != "appeared", e.obstacle))
        return out

    def _all_active(self, t: float) -> bool:
        """True if every obstacle is present at ``t`` (kept with :meth:`_slot_active`)."""
        mask = self._slot_active(t)
        cached = self._all_cache
        if cached is not None and cached[0] is mask:
            return cached[1]
        every = bool(mask[:len(self.obstacles)].all())
        self._all_cache = (mask, every)
        return every

    def _slot_active(self, t: float) -> np.ndarray:
        """``(S,)`` bool: slot present at ``t`` (the last time's mask is kept; a deferral
        drops it)."""
        t = float(t)
        cached = self._act_cache
        if cached is not None and cached[0] == t:
            return cached[1]
        mask = np.ones(self._n_slots, bool)
        mask[: len(self.obstacles)] = self.active_mask(t)
        mask.setflags(write=False)
        self._act_cache = (t, mask)
        return mask

    # ------------------------------------------------------------------ distance
    def distance(self, points: Any, t: float, *, which: bool = False) -> Any:
        """Exact distance (m) from each point ``(N, 2)`` to the nearest active obstacle or
        blocked square at time ``t`` (``inf`` when none).  With ``which=True`` also returns
        the nearest one's index (``-1`` none, ``-2`` a blocked square)."""
        pts = as_points(points)
        n = len(pts)
        best = np.full(n, np.inf)
        arg = np.full(n, -1, np.int64)
        act = self._slot_active(t)
        off = self._slot_offsets(t)

        if n == 0:
            return (best, arg) if which else best
        cs = self._circ_slots[act[self._circ_slots]]
        if len(cs):
            sel = act[self._circ_slots]
            c, r = self._circ_c[sel], self._circ_r[sel]
            if off is not None:
                c = c + off[cs]
            step = max(1, _CHUNK // len(cs))
            for s in range(0, n, step):
                p = pts[s:s + step]
                d = np.maximum(np.hypot(p[:, None, 0] - c[None, :, 0],
                                        p[:, None, 1] - c[None, :, 1]) - r, 0.0)
                b, a = best[s:s + step], arg[s:s + step]
                k = np.argmin(d, axis=1)
                dk = d[np.arange(len(d)), k]
                better = dk < b
                best[s:s + step] = np.where(better, dk, b)
                arg[s:s + step] = np.where(better, self._slot_hit[cs[k]], a)
        if len(self._rect_slots):
            sel = act[self._rect_slots]
            rs = self._rect_slots[sel]
            if len(rs):
                lo, hi = self._rect_lo[sel], self._rect_hi[sel]
                if off is not None:
                    lo, hi = lo + off[rs], hi + off[rs]
                step = max(1, _CHUNK // len(rs))
                for s in range(0, n, step):
                    p = pts[s:s + step]
                    dx = np.maximum(np.maximum(lo[None, :, 0] - p[:, None, 0],
                                               p[:, None, 0] - hi[None, :, 0]), 0.0)
                    dy = np.maximum(np.maximum(lo[None, :, 1] - p[:, None, 1],
                                               p[:, None, 1] - hi[None, :, 1]), 0.0)
                    d = np.hypot(dx, dy)
                    b, a = best[s:s + step], arg[s:s + step]
                    k = np.argmin(d, axis=1)
                    dk = d[np.arange(len(d)), k]
                    better = dk < b
                    best[s:s + step] = np.where(better, dk, b)
                    arg[s:s + step] = np.where(better, self._slot_hit[rs[k]], a)
        for k in self._poly_slots:
            if act[k]:
                d = self._shapes[k].distance(pts if off is None else pts - off[k])
                better = d < best
                best = np.where(better, d, best)
                arg = np.where(better, self._slot_hit[k], arg)
        return (best, arg) if which else best

    # ------------------------------------------------------------------ rays
    def _cast(self, origin: np.ndarray, angles: np.ndarray, max_range: float, t: float,
              through: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """First hits of the rays against the geometry active at ``t`` (compiled,
        :func:`prfplan.sim.kernels.raycast_kernel`), and, with ``through``, the inactive
        obstacles some ray reaches before its first hit."""
        args = self.raycast_args(origin, angles, max_range, t, through)
        self._ray_work += len(angles) * max(self._n_slots, 1)
        kernel_for(raycast_kernel, self._ray_work)(*args)
        return args[-3], args[-2], np.flatnonzero(args[-1]) if args[6] else _NONE_SEEN

    def raycast_args(self, origin: Any, angles: np.ndarray, max_range: float, t: float,
                     through: bool) -> tuple:
        """The arguments of :func:`prfplan.sim.kernels.raycast_kernel` for these rays at
        ``t``, its outputs (ranges, hits, seen) last."""
        ox, oy = float(origin[0]), float(origin[1])
        act = self._slot_active(t)
        off = self._slot_offsets(t)
        off = self._zero_off if off is None else off
        S = self._n_slots
        J = len(self.obstacles)
        through = bool(through) and J > 0 and not self._all_active(t)
        inside = np.zeros(S, bool)  # the origin inside a polygon (rectangles: the kernel)
        for s in self._poly_slots.tolist():
            x0, y0, x1, y1 = self._bbox[s]
            px, py = ox - off[s, 0], oy - off[s, 1]
            if x0 < px < x1 and y0 < py < y1:
                inside[s] = bool(self._shapes[s].contains(np.array([[px, py]]))[0])
        K = len(angles)
        return (ox, oy, np.cos(angles), np.sin(angles), float(max_range), act, through,
                self._kind, self._geom, self._bbox, self._is_rect, inside, self._e0, self._e1,
                self._edges, off, self._slot_hit, np.empty(K), np.empty(K, np.int64),
                np.zeros(S, bool))

    def raycast(self, origin: Any, angles: Any, max_range: float,
                t: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact first hits of rays from ``origin`` (2,) at world ``angles`` (K,) rad against
        the geometry active at ``t``.  Returns ``(ranges (K,), hit_index (K,) int)``:
        ``ranges`` in m (``max_range`` where nothing is hit), ``hit_index`` the obstacle
        index, ``-1`` nothing, ``-2`` a blocked square of the occupancy map."""
        o = np.asarray(origin, float).reshape(-1)
        if o.shape != (2,) or not np.all(np.isfinite(o)):
            raise InputError(f"origin: expected two finite numbers [x, y] (m), found {origin!r}")
        ang = np.asarray(angles, float).reshape(-1)
        R = float(max_range)
        if not (np.isfinite(R) and R > 0):
            raise InputError(f"max_range: expected a finite number > 0 (m), found {max_range!r}")
        ranges, hit, _ = self._cast(o, ang, R, t, through=False)
        return ranges, hit

    def raycast_all(self, origin: Any, angles: Any, max_range: float,
                    t: float) -> tuple[np.ndarray, np.ndarray, Any]:
        """Like :meth:`raycast`, plus the obstacles *not* active at ``t`` whose region some
        ray reaches before its first hit: ``(ranges, hit_index, seen_through)`` where
        ``seen_through`` is a sorted int array of inactive obstacle indices."""
        o = np.asarray(origin, float).reshape(-1)
        ang = np.asarray(angles, float).reshape(-1)
        return self._cast(o, ang, float(max_range), t, through=True)
