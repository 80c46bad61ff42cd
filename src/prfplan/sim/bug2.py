"""Bug2 baseline (Lumelsky & Stepanov 1990), sensor based, in the same simulator as PRF.

The paper (Khalil & Kazem 2009) compares PRF with the Bug algorithm; this module drives
the same differential-drive robot (:class:`~prfplan.robot.model.DiffDrive`: wheel speed and
acceleration limits, exact arc step) at the same control rate through the same true world
(:class:`~prfplan.sim.world.DynamicWorld`) with Bug2 instead of a planned curve.

Algorithm (one leg per pair of consecutive route points; ``m-line`` = the segment from the
leg's start to its goal):

* **motion to goal** -- track the m-line (heading feedback on the cross-track error),
  braking to rest at the goal.  A 360 degree ring of ``rays`` range rays
  (``DynamicWorld.raycast`` at fixed world bearings; range = the scenario camera's range,
  at least what the hit look-ahead needs) is cast every step; when a sensed point lies in
  the capsule of half-width ``w = radius + margin + lateral_buffer`` around the next
  ``lookahead`` metres towards the goal, the robot *hits*: the hit point ``H`` (the robot
  position) and its distance to the goal are recorded.  ``lookahead`` covers the braking
  distance at top speed plus ``buffer``.
* **boundary following** -- keep the obstacle on the ``side`` of the robot (``"left"``:
  left hand on the wall, the robot turns right at the hit; ``"right"``: the mirror) at
  ``d_follow = radius + margin + buffer`` from its boundary.  Law (from the ring): with the
  nearest sensed point at range ``d`` and bearing ``phi`` the wanted heading is the
  tangent ``phi -/+ pi/2`` turned towards the obstacle by
  ``clip(k_dist (d - d_follow), +-max_correction)``; ``omega = k_heading * error``,
  ``v = follow_speed * v_max * max(cos(error), 0)^2``, further capped by the free travel
  ahead of the disc of radius ``radius + margin`` (``k_front * free``; a sensed point at
  lateral offset ``l`` is met after ``along - sqrt((radius + margin)^2 - l^2)``).  Concave
  corners work because the nearest point switches to the wall ahead, convex corners
  because it stays on the vertex.
* **clusters** -- obstacles whose gaps the follower does not pass are one obstacle at the
  following offset, and Bug2 follows the boundary of that union: the wall point is the
  nearest sensed point of the obstacle being followed (at the hit: the one that blocks the
  way), and the wall goes on onto another obstacle when a point of that one is nearer,
  lies ahead along the current wall's tangent (within ``[-side_window, pi/2)`` of it) and
  the two are joined (smallest gap between their sensed points ``< 2 d_follow``).  So the
  follower passes the concave junctions of a cluster (a row of boxes with gaps narrower
  than the robot, circles packed together) without stalling, and does not switch to the
  obstacle it just left or to the opposite wall of a passage it fits through.
* **leave** -- when the robot crosses the m-line (cross-track sign change) at a point
  closer to the goal than ``H`` by ``leave_eps`` and the obstacle being followed is clear
  of the capsule towards the goal (longer and wider than the hit capsule: hysteresis), it
  resumes motion to goal; another obstacle ahead then simply gives the next hit point.
  ("The obstacle being followed" is the cluster: every obstacle that was the wall since
  the hit.)  The follower never heads into a short capsule that is not free.
* **failure** -- back within ``loop_radius`` of ``H`` after having been more than
  ``2 loop_radius`` away and having driven ``4 loop_radius`` since the hit: the goal is
  unreachable, status ``no_path`` (event ``no_path`` with ``reason="loop"``).  After
  ``t_max`` s: ``timeout``.  If the obstacle being followed disappears from the sensor
  (vanished, out of range), the robot returns to motion to goal.  The scenario's grid is
  only the planning box: Bug2 senses and drives outside it as well.

Timed obstacles follow the simulator's rule (as for PRF): nothing appears on top of the
robot or closer than it can stop after the next sensing (``radius + margin + 2 v dt +
v^2 / (2 a_max)``); such an appearance waits until the robot is clear of it
(:meth:`DynamicWorld.defer_appearances`).

Every step is checked independently against the true geometry: ``DynamicWorld.distance``
of the robot centre below the robot radius is a ``collision`` (status ``collision``, the
run stops).  The commands pass the drive's output stage like the PRF controllers:
:meth:`DiffDrive.saturate` (wheel speeds) then :meth:`DiffDrive.accel_limit` (wheel
accelerations), so the wheel limits hold at every logged step.

The result is the PRF simulator's :class:`~prfplan.sim.simulate.SimResult`: ``status``
(``reached`` | ``collision`` | ``timeout`` | ``no_path``), ``trajectory`` (``t, x, y,
theta, v, omega, wl, wr``: the state at ``t`` and the command applied from ``t``, every
control step), ``events`` (:class:`~prfplan.sim.simulate.SimEvent`; Bug2 adds the kinds
``hit`` and ``leave``, see :data:`BUG2_EVENT_KINDS`), ``plans`` (``()``: Bug2 plans
nothing), ``detections`` (``(t, obstacle, x, y)``: first ray hit of each obstacle),
``metrics`` and ``scenario``.  Metrics: ``time`` (s), ``distance`` (m driven),
``min_clearance`` (m, smallest gap between the robot circle and the true geometry),
``collisions``, ``detections``, ``plans`` (0), ``waypoints``, ``max_wheel_speed``
(rad/s), ``hits``, ``leaves``, ``straight_distance`` (m, the m-lines' total length),
``wall_seconds``, ``real_time_factor``, ``algorithm`` (``"bug2"``) and ``side``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from prfplan.errors import InputError
from prfplan.robot.model import DiffDrive, arc_step, positive_finite, wrap_angle
from prfplan.sim.result import RunStatus, SimEvent, SimResult
from prfplan.sim.world import DynamicWorld

__all__ = ["BUG2_DEFAULTS", "BUG2_EVENT_KINDS", "Bug2Params", "simulate_bug2", "with_params"]

_TWO_PI = 2.0 * math.pi
#: event kinds of a Bug2 run
BUG2_EVENT_KINDS = ("detected", "appeared", "vanished", "hit", "leave", "waypoint",
                    "collision", "reached", "no_path", "timeout")
_SAFETY_STEP = math.radians(5.0)
_SAFETY_STEPS = 72


@dataclass(frozen=True)
class Bug2Params:
    """Tuning of :func:`simulate_bug2` (lengths m, angles rad, gains as documented).

    ``rays`` -- rays in the sensor ring (evenly spaced over 360 degrees).
    ``sensor_range`` -- ray range (m); ``None`` = the scenario camera's range.
    ``buffer`` -- ``d_follow = radius + margin + buffer``, and extra look-ahead at the hit.
    ``lateral_buffer`` -- half-width of the hit capsule beyond ``radius + margin``.
    ``follow_speed`` -- boundary-following speed as a fraction of the top speed.
    ``k_dist`` (rad/m), ``max_correction`` (rad) -- distance feedback of the wall follower.
    ``k_heading`` (1/s) -- heading feedback of both modes.
    ``k_line`` (1/m) -- cross-track feedback on the m-line.
    ``k_front`` (1/s) -- speed cap per metre of free space ahead while following.
    ``brake`` -- fraction of the top deceleration used to stop at the goal.
    ``goal_tol`` (m) -- remaining distance along the m-line at which the robot stops.
    ``leave_eps`` (m) -- how much closer to the goal than ``H`` a leave point must be.
    ``free_extra`` (m), ``free_widen`` (m) -- the leave capsule is longer / wider than
    the hit capsule by these.
    ``side_window`` (rad) -- the wall goes on onto another (nearer, joined) obstacle only
    when its nearest point lies within ``[-side_window, pi/2)`` of the current wall's
    tangent, towards the followed side (see the module doc: clusters).
    ``safety_lookahead`` (m) -- the follower's wanted heading is turned away from the
    followed side (5 degree steps) until the capsule of this length and half-width
    ``radius + margin + lateral_buffer`` in that direction is free.
    ``loop_radius`` (m) -- "back at the hit point" radius; ``None`` = the gap between
    the hit look-ahead and ``d_follow`` plus ``buffer``.
    """

    rays: int = 120
    sensor_range: float | None = None
    buffer: float = 0.10
    lateral_buffer: float = 0.03
    follow_speed: float = 0.6
    k_dist: float = 5.0
    max_correction: float = 1.0
    k_heading: float = 6.0
    k_line: float = 3.0
    k_front: float = 2.0
    brake: float = 0.8
    goal_tol: float = 0.01
    leave_eps: float = 0.05
    free_extra: float = 0.20
    free_widen: float = 0.02
    loop_radius: float | None = None
    side_window: float = 0.5 * math.pi
    safety_lookahead: float = 0.15

    def __post_init__(self) -> None:
        if isinstance(self.rays, bool) or not isinstance(self.rays, int) or self.rays < 8:
            raise InputError(f"rays: expected an integer >= 8, found {self.rays!r}")
        for f in fields(self):
            if f.name == "rays":
                continue
            value = getattr(self, f.name)
            if value is None and f.name in ("sensor_range", "loop_radius"):
                continue
            object.__setattr__(self, f.name, positive_finite(f.name, value))
        if self.follow_speed > 1.0:
            raise InputError(f"follow_speed: expected a fraction in (0, 1], "
                             f"found {self.follow_speed!r}")
        if self.brake > 1.0:
            raise InputError(f"brake: expected a fraction in (0, 1], found {self.brake!r}")


#: the default parameters, as a dict (for reports)
BUG2_DEFAULTS = {f.name: getattr(Bug2Params(), f.name) for f in fields(Bug2Params)}


# ------------------------------------------------------------------ geometry helpers
def _capsule_hits(px: float, py: float, hx: np.ndarray, hy: np.ndarray, ux: float, uy: float,
                  length: float, width: float, end_width: float) -> np.ndarray:
    """Mask of the sensed points ``(hx, hy)`` ahead of ``(px, py)`` (along ``u``) within
    ``width`` of the segment ``p -> p + length u`` or within ``end_width`` of its end."""
    dx = hx - px
    dy = hy - py
    along = dx * ux + dy * uy
    lat = np.abs(dx * uy - dy * ux)
    ahead = along > 0.0
    side = ahead & (along <= length) & (lat < width)
    cap = ahead & (along > length) & (np.hypot(along - length, lat) < end_width)
    return side | cap


def _capsule_blocked(px: float, py: float, hx: np.ndarray, hy: np.ndarray, ux: float,
                     uy: float, length: float, width: float, end_width: float) -> bool:
    """Is any sensed point in the capsule of :func:`_capsule_hits`?"""
    if hx.size == 0:
        return False
    return bool(np.any(_capsule_hits(px, py, hx, hy, ux, uy, length, width, end_width)))


def _gap(hx: np.ndarray, hy: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Smallest distance between the sensed points ``a`` (indices) and ``b`` (mask)."""
    bx = hx[b]
    if bx.size == 0 or a.size == 0:
        return math.inf
    d2 = (hx[a][:, None] - bx[None, :]) ** 2 + (hy[a][:, None] - hy[b][None, :]) ** 2
    return float(math.sqrt(float(d2.min())))


# ------------------------------------------------------------------ the run's constants
def _robot_sensor_range(robot: Any) -> float:
    """The robot's sensing range (m): its camera's, else its lidar's, else 2 m."""
    for sensor in (getattr(robot, "camera", None), getattr(robot, "lidar", None)):
        if sensor is not None:
            return float(sensor.range)
    return 2.0


@dataclass(frozen=True)
class _Limits:
    """Lengths (m), speeds (m/s) and the sensor ring derived from the robot and the
    parameters (module doc)."""

    radius: float
    clear: float  # radius + margin
    v_max: float
    a_brake: float
    v_follow: float
    d_follow: float
    width: float  # hit capsule half-width
    hit_len: float
    free_len: float
    free_width: float
    loop_r: float
    sensor_range: float
    ring: np.ndarray = field(repr=False)
    sgn: float  # +1: obstacle on the left (tangent = phi - pi/2)

    @classmethod
    def of(cls, robot: Any, drive: DiffDrive, p: Bug2Params, dt: float, side: str) -> _Limits:
        clear = float(robot.clearance)
        v_max = drive.v_max
        d_follow = clear + p.buffer
        width = clear + p.lateral_buffer
        if width >= d_follow:  # the wall being followed must not look like a wall ahead
            width = 0.5 * (clear + d_follow)
        brake_dist = v_max * v_max / (2.0 * drive.a_max)
        hit_len = max(brake_dist + p.buffer + d_follow - width, 0.0)
        # the hit happens ~ brake_dist + buffer farther out than the followed offset curve
        loop_r = brake_dist + 2.0 * p.buffer if p.loop_radius is None else p.loop_radius
        sensor_range = _robot_sensor_range(robot) if p.sensor_range is None else p.sensor_range
        return cls(
            radius=float(robot.radius), clear=clear, v_max=v_max,
            a_brake=p.brake * drive.a_max, v_follow=p.follow_speed * v_max,
            d_follow=d_follow, width=width, hit_len=hit_len,
            free_len=hit_len + p.free_extra,
            free_width=min(width + p.free_widen, 0.5 * (width + d_follow)),
            loop_r=max(loop_r, 2.0 * v_max * dt),
            sensor_range=max(sensor_range, d_follow + hit_len + width + 0.05),
            ring=np.linspace(0.0, _TWO_PI, p.rays, endpoint=False),
            sgn=1.0 if side == "left" else -1.0,
        )


@dataclass(frozen=True, eq=False)
class _Scan:
    """The ring's hits at one step: ranges ``hr`` (m), bearings ``ha`` (rad), obstacle
    indices ``hidx`` and the points ``(hx, hy)``."""

    hr: np.ndarray
    ha: np.ndarray
    hidx: np.ndarray
    hx: np.ndarray
    hy: np.ndarray


@dataclass(frozen=True)
class _MLine:
    """The robot relative to the m-line: along-track ``s_along`` (m), cross-track
    ``e_cross`` (> 0: left), remaining ``s_rem`` and the distance to the goal."""

    s_along: float
    e_cross: float
    s_rem: float
    d_goal: float


def _check_arguments(side: str, dt: object, params: object) -> tuple[float, Bug2Params]:
    if side not in ("left", "right"):
        raise InputError(f"side: expected 'left' or 'right', found {side!r}")
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not (
        math.isfinite(dt) and dt > 0
    ):
        raise InputError(f"dt: expected a positive finite time step, found {dt!r}")
    p = Bug2Params() if params is None else params
    if not isinstance(p, Bug2Params):
        raise InputError(f"params: expected Bug2Params, found {params!r}")
    return float(dt), p


def _time_limit(scenario: Any, t_max: object, legs: int, v_follow: float) -> float:
    if t_max is None:
        gx, gy = scenario.grid.size
        t_max = legs * (30.0 + 4.0 * 2.0 * (gx + gy) / v_follow)
    if isinstance(t_max, bool) or not isinstance(t_max, (int, float)) or not (
        math.isfinite(t_max) and t_max > 0
    ):
        raise InputError(f"t_max: expected a positive finite time (s), found {t_max!r}")
    return float(t_max)


# ------------------------------------------------------------------ simulation
def simulate_bug2(scenario: Any, *, dt: float = 0.02, t_max: float | None = None,
                  side: str = "left", params: Bug2Params | None = None,
                  world: DynamicWorld | None = None,
                  progress: Callable[[float, float], object] | None = None) -> SimResult:
    """Drive ``scenario``'s robot along its route with Bug2 (see the module docstring).

    ``dt`` control step (s, the PRF simulator's rate); ``t_max`` time limit (s; default
    ``30 + 4 * perimeter(grid box) / follow speed`` per leg); ``side`` ``"left"`` (keep the
    obstacle on the robot's left) or ``"right"``; ``params`` tuning (:class:`Bug2Params`);
    ``world`` the true world (default: built from the scenario).  The robot starts at rest
    at the first route point facing the first m-line.  Returns a
    :class:`~prfplan.sim.simulate.SimResult`.
    """
    wall0 = time.perf_counter()
    dt, p = _check_arguments(side, dt, params)
    if world is None:
        world = DynamicWorld.from_scenario(scenario)
    return _Bug2Run(scenario, world, dt, t_max, side, p, wall0).run(progress)


class _Bug2Run:
    """The state of one Bug2 run (module doc)."""

    def __init__(self, scenario: Any, world: DynamicWorld, dt: float, t_max: float | None,
                 side: str, p: Bug2Params, wall0: float) -> None:
        self.scenario = scenario
        self.world = world
        self.dt = dt
        self.side = side
        self.p = p
        self.wall0 = wall0
        self.drive = DiffDrive.from_robot(scenario.robot)
        self.dynamic = bool(getattr(world, "is_dynamic", False))
        self.route = [tuple(map(float, q)) for q in scenario.route]
        self.legs = len(self.route) - 1
        self.lim = _Limits.of(scenario.robot, self.drive, p, dt, side)
        self.t_max = _time_limit(scenario, t_max, self.legs, self.lim.v_follow)
        # ---- state
        self.leg = 0
        sx, sy = self.route[0]
        gx, gy = self.route[1]
        self.th = math.atan2(gy - sy, gx - sx)
        self.x, self.y = sx, sy
        self.v_prev = self.w_prev = 0.0
        self.events: list[SimEvent] = []
        self.detections: list[tuple[float, int, float, float]] = []
        self.seen: set[int] = set()
        self.rows: list[tuple[float, ...]] = []
        self.mode = "line"
        self.latched = False
        self.hit: tuple[float, float, float, float] | None = None  # (x, y, d_goal, travelled)
        self.follow_id: int | None = None  # obstacle of the wall point (-2: occupancy map)
        self.cluster: set[int] = set()  # obstacles that formed the followed wall since the hit
        self.max_away = 0.0
        self.travelled = 0.0
        self.e_prev = 0.0
        self.hits = self.leaves = 0
        self.straight = sum(math.dist(self.route[k], self.route[k + 1])
                            for k in range(self.legs))
        self.status = RunStatus.TIMEOUT
        self.min_gap = math.inf
        self.collisions = 0
        self.set_leg(self.route[0], self.route[1])

    def set_leg(self, a: tuple[float, ...], b: tuple[float, ...]) -> None:
        """The m-line from ``a`` to ``b``."""
        self.ax, self.ay = a
        self.bx, self.by = b
        self.leg_len = math.hypot(self.bx - self.ax, self.by - self.ay)
        self.ux = (self.bx - self.ax) / self.leg_len
        self.uy = (self.by - self.ay) / self.leg_len

    def event(self, t: float, kind: str, **data: Any) -> None:
        self.events.append(SimEvent(t, kind, data))

    def stop_row(self, t: float) -> None:
        """The last row of a run that ends before commanding (the previous command)."""
        self.rows.append((t, self.x, self.y, self.th, self.v_prev, self.w_prev))

    # ------------------------------------------------------------------ the loop
    def run(self, progress: Callable[[float, float], object] | None = None) -> SimResult:
        n_max = int(math.ceil(self.t_max / self.dt))
        per_second = max(1, int(round(1.0 / self.dt)))
        for i in range(n_max + 1):
            t = i * self.dt
            if progress is not None and i % per_second == 0:
                progress(t, self.t_max)
            if i > 0:
                self.world_events(t)
            if self.collided(t):
                break
            if i == n_max:
                self.event(t, "timeout", t_max=float(self.t_max), x=self.x, y=self.y)
                self.stop_row(t)
                break
            scan = self.sense(t)
            ml = self.mline()
            if self.switch_mode(t, scan, ml):
                break
            if self.drive_step(t, scan, ml):
                break
        return self.result()

    def world_events(self, t: float) -> None:
        if self.dynamic:
            # the simulator's rule (as for PRF): nothing appears on top of the robot or
            # closer than it can stop after the next sensing; such an appearance waits
            # until the robot is clear of it
            speed = abs(self.v_prev)
            self.world.defer_appearances(
                t - self.dt, t, (self.x, self.y),
                self.lim.clear + 2.0 * speed * self.dt + speed * speed / (2.0 * self.drive.a_max))
        for ev in self.world.events_between(t - self.dt, t):
            self.events.append(SimEvent(float(ev.t), ev.kind, {"obstacle": int(ev.obstacle)}))

    def collided(self, t: float) -> bool:
        """The independent collision check against the true geometry."""
        x, y = self.x, self.y
        dist, which = self.world.distance(np.array([[x, y]]), t, which=True)
        gap = float(dist[0]) - self.lim.radius
        self.min_gap = min(self.min_gap, gap)
        if gap >= 0.0:
            return False
        self.collisions += 1
        self.status = RunStatus.COLLISION
        self.event(t, "collision", obstacle=int(which[0]), x=x, y=y, clearance=gap)
        self.stop_row(t)
        return True

    def sense(self, t: float) -> _Scan:
        """Cast the ring; log the first detection of each obstacle."""
        x, y = self.x, self.y
        angles = self.lim.ring
        sensor_range = self.lim.sensor_range
        ranges, index = self.world.raycast(np.array([x, y]), angles, sensor_range, t)
        ranges = np.asarray(ranges, dtype=float)
        index = np.asarray(index)
        ok = (index != -1) & np.isfinite(ranges) & (ranges <= sensor_range)
        hr = ranges[ok]
        ha = angles[ok]
        for k in np.flatnonzero(ok & (index >= 0)):
            o = int(index[k])
            if o not in self.seen:
                self.seen.add(o)
                px_ = float(x + ranges[k] * math.cos(angles[k]))
                py_ = float(y + ranges[k] * math.sin(angles[k]))
                self.detections.append((t, o, px_, py_))
                self.event(t, "detected", obstacle=o, x=px_, y=py_)
        return _Scan(hr, ha, index[ok], x + hr * np.cos(ha), y + hr * np.sin(ha))

    def mline(self) -> _MLine:
        rx, ry = self.x - self.ax, self.y - self.ay
        s_along = rx * self.ux + ry * self.uy
        return _MLine(s_along, -rx * self.uy + ry * self.ux, self.leg_len - s_along,
                      math.hypot(self.bx - self.x, self.by - self.y))

    # ------------------------------------------------------------------ mode changes
    def switch_mode(self, t: float, scan: _Scan, ml: _MLine) -> bool:
        """Hit, leave, loss of the wall; True when the run ends here (``no_path``)."""
        ended = False
        if self.mode == "line" and not self.latched and ml.s_rem > self.p.goal_tol:
            self.try_hit(t, scan, ml)
        elif self.mode == "follow":
            ended = self.follow_checks(t, scan, ml)
        self.e_prev = ml.e_cross
        return ended

    def try_hit(self, t: float, scan: _Scan, ml: _MLine) -> None:
        lim = self.lim
        end = min(lim.hit_len, ml.s_rem)
        end_w = lim.width if lim.hit_len < ml.s_rem else lim.clear
        blocking = _capsule_hits(self.x, self.y, scan.hx, scan.hy, self.ux, self.uy, end,
                                 lim.width, end_w)
        if not blocking.any():
            return
        self.mode = "follow"
        self.hits += 1
        self.hit = (self.x, self.y, ml.d_goal, self.travelled)
        # follow the obstacle that blocks the way (nearest blocking ray)
        kb = np.flatnonzero(blocking)
        self.follow_id = int(scan.hidx[kb[np.argmin(scan.hr[kb])]])
        self.cluster = {self.follow_id}
        self.max_away = 0.0
        self.event(t, "hit", x=self.x, y=self.y, goal_distance=ml.d_goal, leg=self.leg)

    def follow_checks(self, t: float, scan: _Scan, ml: _MLine) -> bool:
        assert self.hit is not None
        hxp, hyp, _, hit_trav = self.hit
        away = math.hypot(self.x - hxp, self.y - hyp)
        self.max_away = max(self.max_away, away)
        self.try_leave(t, scan, ml)
        loop_r = self.lim.loop_r
        if self.mode == "follow" and (
            away < loop_r and self.max_away > 2.0 * loop_r
            and self.travelled - hit_trav > 4.0 * loop_r
        ):
            self.status = RunStatus.NO_PATH
            self.event(t, "no_path", reason="loop", x=self.x, y=self.y, hit=[hxp, hyp],
                       leg=self.leg)
            self.stop_row(t)
            return True
        if self.mode == "follow" and scan.hr.size == 0:
            self.mode = "line"  # nothing left to follow (vanished / out of range)
            self.event(t, "leave", x=self.x, y=self.y, goal_distance=ml.d_goal, leg=self.leg,
                       reason="lost")
        return False

    def try_leave(self, t: float, scan: _Scan, ml: _MLine) -> None:
        assert self.hit is not None
        s_along, d_goal = ml.s_along, ml.d_goal
        crossed = ((self.e_prev * ml.e_cross <= 0.0)
                   and -1e-9 <= s_along <= self.leg_len + 1e-9)
        if not (crossed and d_goal < self.hit[2] - self.p.leave_eps):
            return
        if d_goal > 1e-12:
            gux, guy = (self.bx - self.x) / d_goal, (self.by - self.y) / d_goal
        else:
            gux, guy = self.ux, self.uy
        lim = self.lim
        end = min(lim.free_len, d_goal)
        end_w = lim.free_width if lim.free_len < d_goal else lim.clear
        # the obstacle being followed must be clear of the (longer, wider) leave
        # capsule; any other obstacle ahead simply makes the next hit point
        mine = np.isin(scan.hidx, list(self.cluster))
        if not _capsule_blocked(self.x, self.y, scan.hx[mine], scan.hy[mine], gux, guy, end,
                                lim.free_width, end_w):
            self.mode = "line"
            self.leaves += 1
            self.event(t, "leave", x=self.x, y=self.y, goal_distance=d_goal, leg=self.leg)

    # ------------------------------------------------------------------ commands
    def drive_step(self, t: float, scan: _Scan, ml: _MLine) -> bool:
        """Command, log and move one step; True when the run ends (``reached``)."""
        if self.latched or (self.mode == "line" and ml.s_rem <= self.p.goal_tol):
            self.latched = True
            v_cmd = w_cmd = 0.0
        elif self.mode == "line":
            v_cmd, w_cmd = self.line_command(ml)
        else:
            v_cmd, w_cmd = self.follow_command(scan)
        v, w = self.drive.saturate(v_cmd, w_cmd)
        v, w = self.drive.accel_limit(v, w, self.v_prev, self.w_prev, self.dt)
        self.rows.append((t, self.x, self.y, self.th, v, w))
        if self.latched and abs(v) < 1e-9 and abs(w) < 1e-9:
            if self.arrive(t, ml):
                return True
            v, w = 0.0, 0.0
        x_new, y_new, self.th = arc_step(self.x, self.y, self.th, v, w, self.dt)
        self.travelled += math.hypot(x_new - self.x, y_new - self.y)
        self.x, self.y = x_new, y_new
        self.v_prev, self.w_prev = v, w
        return False

    def arrive(self, t: float, ml: _MLine) -> bool:
        """At rest at the leg's goal: ``reached`` (True) or on to the next leg."""
        last = self.leg == self.legs - 1
        # as PRF's simulator: a waypoint event at every leg's end (index = leg number from
        # 1), then reached at the last
        self.event(t, "waypoint", index=self.leg + 1, x=self.x, y=self.y, leg=self.leg,
                   goal=[self.bx, self.by], error=ml.d_goal)
        if last:
            self.event(t, "reached", x=self.x, y=self.y, leg=self.leg,
                       goal=[self.bx, self.by], error=ml.d_goal)
            self.status = RunStatus.REACHED
            return True
        self.leg += 1
        # the new m-line starts where the robot stands
        self.set_leg((self.x, self.y), self.route[self.leg + 1])
        self.latched = False
        self.mode = "line"
        self.e_prev = 0.0
        return False

    def line_command(self, ml: _MLine) -> tuple[float, float]:
        """Motion to goal: heading feedback on the cross-track error, braking at the goal."""
        p = self.p
        psi = math.atan2(self.uy, self.ux) - math.atan(p.k_line * ml.e_cross)
        err = wrap_angle(psi - self.th)
        v_cmd = min(self.lim.v_max,
                    math.sqrt(2.0 * self.lim.a_brake * max(ml.s_rem - p.goal_tol, 0.0)))
        v_cmd *= max(math.cos(err), 0.0) ** 2
        return v_cmd, p.k_heading * err

    def wall_point(self, scan: _Scan) -> int:
        """Index of the wall point: the nearest sensed point of the obstacle being followed.

        The wall goes on onto another obstacle -- a concave junction of a cluster whose
        gaps the follower does not pass: one obstacle at the following offset, and Bug2
        follows the boundary of that union -- when a point of it is nearer, lies ahead
        along the current wall's tangent (within [-side_window, pi/2) of it) and the two
        obstacles are joined at the offset (sensed gap < 2 d_follow).  Other nearer points
        (the obstacle just left, the opposite wall of a passage the robot fits through)
        are not the wall being followed."""
        hr, ha, hidx = scan.hr, scan.ha, scan.hidx
        k = int(np.argmin(hr))
        if self.follow_id is None or hidx[k] == self.follow_id:
            return k
        mine = np.flatnonzero(hidx == self.follow_id)
        if not mine.size:
            return k
        k1 = int(mine[np.argmin(hr[mine])])
        sgn = self.lim.sgn
        tangent = float(ha[k1]) - sgn * 0.5 * math.pi
        rel = sgn * wrap_angle(float(ha[k]) - tangent)
        if (hr[k] < hr[k1] and -self.p.side_window <= rel < 0.5 * math.pi
                and _gap(scan.hx, scan.hy, mine, hidx == hidx[k]) < 2.0 * self.lim.d_follow):
            return k
        return k1

    def follow_command(self, scan: _Scan) -> tuple[float, float]:
        """Boundary following (module doc)."""
        p, lim = self.p, self.lim
        k = self.wall_point(scan)
        self.follow_id = int(scan.hidx[k])
        self.cluster.add(self.follow_id)
        d = float(scan.hr[k])
        phi = float(scan.ha[k])
        corr = max(-p.max_correction, min(p.max_correction, p.k_dist * (d - lim.d_follow)))
        psi = self.safe_heading(phi - lim.sgn * (0.5 * math.pi - corr), scan)
        err = wrap_angle(psi - self.th)
        v_cmd = lim.v_follow * max(math.cos(err), 0.0) ** 2
        free = self.free_ahead(scan)
        if free is not None:
            v_cmd = min(v_cmd, max(0.0, p.k_front * free))
        return v_cmd, p.k_heading * err

    def safe_heading(self, psi: float, scan: _Scan) -> float:
        """Turn away from the followed side until the short capsule is free."""
        for _ in range(_SAFETY_STEPS):
            if not _capsule_blocked(self.x, self.y, scan.hx, scan.hy, math.cos(psi),
                                    math.sin(psi), self.p.safety_lookahead, self.lim.width,
                                    self.lim.width):
                break
            psi -= self.lim.sgn * _SAFETY_STEP
        return psi

    def free_ahead(self, scan: _Scan) -> float | None:
        """Free travel (m) straight ahead of the disc of radius ``radius + margin``: a point
        at lateral offset ``lat < clear`` is met after ``along - sqrt(clear^2 - lat^2)``
        (``None``: nothing ahead)."""
        clear = self.lim.clear
        c, s = math.cos(self.th), math.sin(self.th)
        dx = scan.hx - self.x
        dy = scan.hy - self.y
        along = dx * c + dy * s
        lat = np.abs(-dx * s + dy * c)
        inside = (along > 0.0) & (lat < clear)
        if not inside.any():
            return None
        return float(np.min(along[inside] - np.sqrt(clear * clear - lat[inside] ** 2)))

    # ------------------------------------------------------------------ the result
    def result(self) -> SimResult:
        drive = self.drive
        arr = np.array(self.rows, dtype=np.float64).reshape(-1, 6)
        T, X, Y, TH, V, W = (arr[:, k].copy() for k in range(6))
        wl, wr = drive.body_to_wheels(V, W)
        traj = {"t": T, "x": X, "y": Y, "theta": TH, "v": V, "omega": W,
                "wl": np.asarray(wl, dtype=np.float64), "wr": np.asarray(wr, dtype=np.float64)}
        for a in traj.values():
            a.setflags(write=False)
        dist = float(np.sum(np.hypot(np.diff(X), np.diff(Y)))) if len(X) > 1 else 0.0
        wall = time.perf_counter() - self.wall0
        sim_time = float(T[-1]) if len(T) else 0.0
        wheels = np.concatenate([np.abs(traj["wl"]), np.abs(traj["wr"])])
        metrics = {
            "time": sim_time,
            "distance": dist,
            "min_clearance": float(self.min_gap),
            "collisions": self.collisions,
            "detections": len(self.detections),
            "plans": 0,
            "waypoints": int(sum(e.kind == "waypoint" for e in self.events)),
            "max_wheel_speed": float(wheels.max()) if len(wheels) else 0.0,
            "hits": self.hits,
            "leaves": self.leaves,
            "straight_distance": self.straight,
            "wall_seconds": wall,
            "real_time_factor": sim_time / max(wall, 1e-12),
            "algorithm": "bug2",
            "side": self.side,
        }
        return SimResult(status=self.status, trajectory=traj, events=tuple(self.events),
                         plans=(), detections=tuple(self.detections), metrics=metrics,
                         scenario=self.scenario)


def with_params(**changes: Any) -> Bug2Params:
    """Default :class:`Bug2Params` with some fields changed (convenience)."""
    return replace(Bug2Params(), **changes)
