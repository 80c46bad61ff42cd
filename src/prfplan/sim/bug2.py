"""Bug2 baseline (Lumelsky & Stepanov 1990), sensor based, in the same simulator as PRF.

The paper (Khalil & Kazem 2009) compares PRF with the Bug algorithm; this module drives
the same differential-drive robot (:class:`~prfplan.robot.model.DiffDrive`: wheel speed and
acceleration limits, exact arc step) at the same control rate through the same true world
(:class:`~prfplan.sim.world.DynamicWorld`) with Bug2 instead of a planned curve.

Algorithm (one leg per pair of consecutive route points; ``m-line`` = the segment from the
leg's start to its goal):

* **sensing** -- by default (``Bug2Params.sensor = "robot"``) the PRF robot's own: its
  camera and / or lidar (the scenario's, :func:`prfplan.sim.sensors.sensors_of`, at their
  rates) detect obstacles, which are then known whole as for PRF
  (:class:`~prfplan.sim.camera.Knowledge`: the map and the obstacles not hidden are known
  from the start, one seen gone is forgotten); a 360 degree ring of ``rays`` range rays
  at fixed world bearings, cast every step at the *known* static obstacles within the
  sensors' range (not stretched), gives the follower its points.  ``sensor = "ring"`` is
  the paper's baseline: the ring cast at the true world, ``sensor_range`` long (at least
  what the hit look-ahead needs).  On the paper's cases (all obstacles on the map but the
  hidden one, which the camera finds in time) both give the same runs.
* **moving obstacles** it knows (tracked, or hidden and seen) are not followed: its
  course (the wanted command held for ``predict_horizon`` s) is checked against their
  predicted course with the PRF robot's prediction (:mod:`prfplan.sim.predict`); when they
  would meet it stands (``waiting`` event), and when standing would meet one too it
  steps aside, square to the obstacle's course.
* **the grid box** is a wall for the follower only (not for the hit test or leaving): its
  edges, ``radius + margin`` outside the box, join the points it follows, so its centre
  stays inside the box; a way round that would leave the box is not taken (it comes back
  to the hit point: ``no_path``).
* **motion to goal** -- track the m-line (heading feedback on the cross-track error),
  braking to rest at the goal.  When a sensed point lies in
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
  (vanished, out of range), the robot returns to motion to goal.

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
from prfplan.sim.camera import Knowledge
from prfplan.sim.predict import first_conflict, movers_at, taus
from prfplan.sim.result import RunStatus, SimEvent, SimResult
from prfplan.sim.sensors import Sensor, sensors_of
from prfplan.sim.simulate import GROWTH, GROWTH_CAP
from prfplan.sim.world import DynamicWorld

__all__ = ["BUG2_DEFAULTS", "BUG2_EVENT_KINDS", "Bug2Params", "simulate_bug2", "with_params"]

_TWO_PI = 2.0 * math.pi
#: event kinds of a Bug2 run
BUG2_EVENT_KINDS = ("detected", "appeared", "vanished", "hit", "leave", "waypoint",
                    "collision", "reached", "no_path", "timeout", "waiting", "forgotten")
#: Bug2's sensors: the scenario robot's own (camera / lidar, as the PRF robot) or the old
#: 360 degree ring of :attr:`Bug2Params.rays` rays
SENSOR_MODES = ("robot", "ring")
#: ``hidx`` of the grid box's edges in the follower's scan (a wall only while following)
HIT_BOX = -3
_SAFETY_STEP = math.radians(5.0)
_SAFETY_STEPS = 72
_BOX_STEP = 0.02  # m between the points of the box's edges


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
    ``sensor`` -- ``"robot"`` (default): the PRF robot's sensing and perception -- its own
    camera and / or lidar (:func:`prfplan.sim.sensors.sensors_of`) at their rates detect
    obstacles, which are then known whole (as for PRF: :class:`prfplan.sim.camera.
    Knowledge`, the map and the obstacles not hidden known from the start), and the ring
    of ``rays`` rays ranges the known ones within the sensors' range; ``"ring"``: the ring
    cast at the true world every step, ``sensor_range`` long (at least what the hit
    look-ahead needs) -- the paper's baseline, used for the PRF-vs-Bug2 table of
    ``prfplan demo``.
    ``predict_horizon`` (s) -- how far ahead the robot's motion is checked against the
    predicted course of the moving obstacles it knows (it waits when going would meet one).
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
    sensor: str = "robot"
    predict_horizon: float = 2.0

    def __post_init__(self) -> None:
        if isinstance(self.rays, bool) or not isinstance(self.rays, int) or self.rays < 8:
            raise InputError(f"rays: expected an integer >= 8, found {self.rays!r}")
        if self.sensor not in SENSOR_MODES:
            raise InputError(f"sensor: expected one of {', '.join(SENSOR_MODES)}, found "
                             f"{self.sensor!r}")
        for f in fields(self):
            if f.name in ("rays", "sensor"):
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
    def of(cls, robot: Any, drive: DiffDrive, p: Bug2Params, dt: float, side: str,
           sensors: tuple[Sensor, ...] = ()) -> _Limits:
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
        if sensors:  # the robot's own sensors: their range, not stretched
            sensor_range = max(sn.range for sn in sensors)
        else:  # the ring: at least what the hit look-ahead needs
            sensor_range = max(sensor_range, d_follow + hit_len + width + 0.05)
        return cls(
            radius=float(robot.radius), clear=clear, v_max=v_max,
            a_brake=p.brake * drive.a_max, v_follow=p.follow_speed * v_max,
            d_follow=d_follow, width=width, hit_len=hit_len,
            free_len=hit_len + p.free_extra,
            free_width=min(width + p.free_widen, 0.5 * (width + d_follow)),
            loop_r=max(loop_r, 2.0 * v_max * dt),
            sensor_range=sensor_range,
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
                  progress: Callable[[float, float], object] | None = None,
                  camera_period: float = 0.1) -> SimResult:
    """Drive ``scenario``'s robot along its route with Bug2 (see the module docstring).

    ``dt`` control step (s, the PRF simulator's rate); ``t_max`` time limit (s; default
    ``30 + 4 * perimeter(grid box) / follow speed`` per leg); ``side`` ``"left"`` (keep the
    obstacle on the robot's left) or ``"right"``; ``params`` tuning (:class:`Bug2Params`,
    its ``sensor`` the robot's own sensors or the ring); ``world`` the true world (default:
    built from the scenario); ``camera_period`` (s) the camera's frame period, as for PRF.
    The robot starts at rest at the first route point facing the first m-line.  Returns a
    :class:`~prfplan.sim.simulate.SimResult`.
    """
    wall0 = time.perf_counter()
    dt, p = _check_arguments(side, dt, params)
    if world is None:
        world = DynamicWorld.from_scenario(scenario)
    sensors: tuple[Sensor, ...] = ()
    if p.sensor == "robot":
        sensors = sensors_of(scenario.robot, getattr(scenario, "seed", None), camera_period)
        if not sensors:
            raise InputError("robot: expected a camera or a lidar for Bug2 with the robot's "
                             "own sensors, found none (use Bug2Params(sensor='ring'))")
    return _Bug2Run(scenario, world, dt, t_max, side, p, wall0, sensors).run(progress)


class _Bug2Run:
    """The state of one Bug2 run (module doc)."""

    def __init__(self, scenario: Any, world: DynamicWorld, dt: float, t_max: float | None,
                 side: str, p: Bug2Params, wall0: float,
                 sensors: tuple[Sensor, ...] = ()) -> None:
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
        self.sensors = sensors
        self.sensor_every = [max(1, int(round(sn.period / dt))) for sn in sensors]
        self.lim = _Limits.of(scenario.robot, self.drive, p, dt, side, sensors)
        grid = scenario.grid
        (bx0, by0), c = grid.origin, grid.cell
        self.box = (float(bx0), float(by0), float(bx0 + grid.m * c), float(by0 + grid.n * c))
        self.movers = np.array(sorted(getattr(world, "moving", ())), np.int64)
        self.knowledge = Knowledge.initial(world)
        self.known_world: DynamicWorld | None = None  # the known static obstacles
        self.known_ids = np.zeros(0, np.int64)
        self.waiting = False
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
            scan = self.sense(t, i)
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

    def sense(self, t: float, i: int) -> _Scan:
        """The follower's points: the ring's hits, cast every step at the true world
        (``sensor="ring"``) or at the obstacles the robot knows (``"robot"``: the PRF
        robot's perception -- the map and the obstacles not hidden, plus what its own
        camera / lidar detect at their rates, minus what they see gone -- within their
        range); moving obstacles it knows are left out (they are waited for, not
        followed).  Logs the first detection of each obstacle."""
        if not self.sensors:
            return self.cast_ring(t, self.world, None)
        for sensor, every in zip(self.sensors, self.sensor_every, strict=True):
            if i % every == 0:
                self.look(t, sensor)
        if self.known_world is None:
            ids = sorted(self.knowledge.known - set(self.movers.tolist()))
            obs = self.world.obstacles
            self.known_ids = np.array(ids, np.int64)
            self.known_world = DynamicWorld(
                tuple(replace(obs[k], hidden=False, appear_at=None, vanish_at=None,
                              motion=None) for k in ids), self.world.grid)
        return self.cast_ring(t, self.known_world, self.known_ids)

    def look(self, t: float, sensor: Sensor) -> None:
        """One frame of ``sensor`` on the true world: detections and forgotten ones."""
        obs = sensor.observe((self.x, self.y, self.th), self.world, t)
        self.knowledge, detected, forgotten = self.knowledge.update(obs)
        for o in sorted(detected):
            hx, hy = obs.hit_point(o)
            self.detect(t, o, hx, hy, sensor=sensor.name)
        for o in sorted(forgotten):
            self.event(t, "forgotten", obstacle=o)
        if detected or forgotten:
            self.known_world = None

    def cast_ring(self, t: float, world: DynamicWorld, ids: np.ndarray | None) -> _Scan:
        """Cast the ring at ``world`` (its obstacle ``k`` is ``ids[k]``; None: the true
        world, whose first hits are detections)."""
        x, y = self.x, self.y
        angles = self.lim.ring
        sensor_range = self.lim.sensor_range
        ranges, index = world.raycast(np.array([x, y]), angles, sensor_range, t)
        ranges = np.asarray(ranges, dtype=float)
        index = np.asarray(index)
        ok = (index != -1) & np.isfinite(ranges) & (ranges <= sensor_range)
        if ids is not None:
            index = np.where(index >= 0, ids[np.maximum(index, 0)] if len(ids) else -1,
                             index)
        else:
            for k in np.flatnonzero(ok & (index >= 0)):
                self.detect(t, int(index[k]), float(x + ranges[k] * math.cos(angles[k])),
                            float(y + ranges[k] * math.sin(angles[k])))
            if len(self.movers):
                ok &= ~np.isin(index, self.movers)
        hr = ranges[ok]
        ha = angles[ok]
        return _Scan(hr, ha, index[ok], x + hr * np.cos(ha), y + hr * np.sin(ha))

    def detect(self, t: float, o: int, px: float, py: float, **data: Any) -> None:
        """The first sighting of obstacle ``o`` (at ``(px, py)``): a detection."""
        if o not in self.seen:
            self.seen.add(o)
            self.detections.append((t, o, float(px), float(py)))
            self.event(t, "detected", obstacle=o, x=float(px), y=float(py), **data)

    def with_box(self, scan: _Scan) -> _Scan:
        """``scan`` plus the grid box's edges as a wall (:data:`HIT_BOX`) ``radius +
        margin`` outside the box: followed at ``d_follow`` the robot's centre keeps
        ``buffer`` inside the box; only the follower sees it (the m-line lies inside)."""
        x0, y0, x1, y1 = self.box
        off, R, step = self.lim.clear, self.lim.sensor_range, _BOX_STEP
        xs, ys = [], []
        for fixed, lo, hi, vertical in ((x0 - off, y0 - off, y1 + off, True),
                                        (x1 + off, y0 - off, y1 + off, True),
                                        (y0 - off, x0 - off, x1 + off, False),
                                        (y1 + off, x0 - off, x1 + off, False)):
            gap = abs((self.x if vertical else self.y) - fixed)
            if gap > R:
                continue
            half = math.sqrt(R * R - gap * gap)
            mid = self.y if vertical else self.x
            a, b = max(lo, mid - half), min(hi, mid + half)
            if a > b:
                continue
            run = np.linspace(a, b, max(2, int(math.ceil((b - a) / step)) + 1))
            xs.append(np.full(len(run), fixed) if vertical else run)
            ys.append(run if vertical else np.full(len(run), fixed))
        if not xs:
            return scan
        bx, by = np.concatenate(xs), np.concatenate(ys)
        dx, dy = bx - self.x, by - self.y
        return _Scan(np.concatenate([scan.hr, np.hypot(dx, dy)]),
                     np.concatenate([scan.ha, np.arctan2(dy, dx)]),
                     np.concatenate([scan.hidx, np.full(len(bx), HIT_BOX, np.int64)]),
                     np.concatenate([scan.hx, bx]), np.concatenate([scan.hy, by]))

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
        if self.mode == "follow" and scan.hr.size == 0 and HIT_BOX not in self.cluster:
            # nothing left to follow (vanished / out of range; along the box's edge the
            # box is still the wall)
            self.mode = "line"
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
        if len(self.movers):
            v_cmd, w_cmd = self.yield_to_movers(t, v_cmd, w_cmd, scan)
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

    def yield_to_movers(self, t: float, v_cmd: float, w_cmd: float,
                        scan: _Scan) -> tuple[float, float]:
        """The command, given the moving obstacles it knows (tracked, or hidden and seen)
        and their predicted course (:mod:`prfplan.sim.predict`, as for PRF): go on while
        the robot's course (its wanted command held for ``predict_horizon`` s) meets
        none; else stand (brake; a ``waiting`` event when it starts) -- unless standing
        would meet it too: then step aside, square to the obstacle's course and away from
        it, if that course is clear or meets it later than standing (else stand)."""
        known = np.array([k for k in self.movers.tolist()
                          if not self.world.obstacles[k].hidden or k in self.seen], np.int64)
        movers = movers_at(self.world, t, known)
        if not len(movers):
            self.waiting = False
            return v_cmd, w_cmd
        tau = taus(self.p.predict_horizon)
        v, w = self.drive.saturate(max(v_cmd, abs(self.v_prev)), w_cmd)
        go = self.course_conflict(movers, tau, v, w, self.th)
        if go is None:
            self.waiting = False
            return v_cmd, w_cmd
        stand = self.course_conflict(movers, tau, 0.0, 0.0, self.th)
        if stand is not None:  # standing is not safe either
            aside = self.step_aside(movers, tau, stand, scan)
            if aside is not None:
                self.waiting = False
                return aside
        if not self.waiting:
            self.event(t, "waiting", x=self.x, y=self.y, obstacles=[go[1]], conflict_in=go[0])
        self.waiting = True
        return 0.0, 0.0

    def course_conflict(self, movers: Any, tau: np.ndarray, v: float, w: float,
                        th: float) -> tuple[float, int] | None:
        """The first predicted contact (tau s, obstacle) of the arc at ``(v, w)`` from the
        robot's position, leaving at heading ``th``."""
        a = th + w * tau
        if abs(w) > 1e-9:
            gx = self.x + v / w * (np.sin(a) - math.sin(th))
            gy = self.y - v / w * (np.cos(a) - math.cos(th))
        else:
            gx = self.x + v * tau * math.cos(th)
            gy = self.y + v * tau * math.sin(th)
        return first_conflict(np.column_stack([gx, gy]), tau, movers, self.lim.clear, GROWTH,
                              GROWTH_CAP)

    def step_aside(self, movers: Any, tau: np.ndarray, stand: tuple[float, int],
                   scan: _Scan) -> tuple[float, float] | None:
        """A command square to the course of the obstacle that would reach the standing
        robot, away from its line (then the other way), turned clear of the sensed
        geometry and the box; None when neither puts the contact off."""
        m = movers.movers[movers.index.index(stand[1])]
        vx, vy = m.velocity
        speed = math.hypot(vx, vy)
        if speed <= 1e-9:
            return None
        cx, cy = (float(c) for c in np.mean(np.reshape(m.shape.bounds, (2, 2)), axis=0))
        away = 1.0 if vx * (self.y - cy) - vy * (self.x - cx) >= 0.0 else -1.0
        boxed = self.with_box(scan)
        for sgn in (away, -away):
            psi = self.safe_heading(math.atan2(sgn * vx, -sgn * vy), boxed)
            hit = self.course_conflict(movers, tau, self.lim.v_follow, 0.0, psi)
            if hit is None or hit[0] > stand[0]:
                err = wrap_angle(psi - self.th)
                return (self.lim.v_follow * max(math.cos(err), 0.0) ** 2,
                        self.p.k_heading * err)
        return None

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
        scan = self.with_box(scan)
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
