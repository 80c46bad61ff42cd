"""Closed-loop simulation: plan, drive, see, replan -- in a dynamic world (issue 4).

:func:`simulate` runs one scenario (a start/goal pair or a mission) with the robot's
differential drive, its forward camera and a map that grows as the camera sees:

1. **Plan** with :func:`prfplan.planner.plan` on the *known* obstacles only (a scenario copy
   whose obstacles are the known ones, untimed and not hidden), time-parameterise the curve
   with :func:`prfplan.trajectory.velocity_profile` (wheel speed and acceleration limits)
   and track it with a controller of :mod:`prfplan.sim.controller` (its saturation and
   acceleration limiting, so the wheel limits hold in the log).
2. **See** every ``camera_period``: :func:`prfplan.sim.camera.observe` raycasts the true
   :class:`~prfplan.sim.world.DynamicWorld`; :class:`~prfplan.sim.camera.Knowledge` adds
   what was seen (``detected``) and drops what was seen free (``forgotten``).  World
   ``appeared`` / ``vanished`` events are logged as they happen.
3. **Replan only when blocked**: the rest of the current path -- from the robot's position
   through the path from its progress point on -- is checked against the newly detected
   obstacles with the required clearance ``radius + margin`` (:func:`rest_of_path_blocked`,
   with :class:`prfplan.curve.collision.GeometryChecker`). Obstacles that do not block it never
   trigger a replan.  When blocked, the robot brakes to rest within its wheel limits, then
   replans from where it stands (instantaneous in simulated time).
4. **Replan from an arbitrary pose** (:mod:`prfplan.sim.replan`): the planner works on grid
   nodes, so the robot picks among the free nodes around it (up to two cells away) those
   reachable by a straight segment that is collision-free against the known geometry
   (clearance ``radius + margin``, relaxed to ``radius + margin/2`` and then ``radius`` when
   the robot already stands closer than that), plans from up to ``REPLAN_CANDIDATES`` of
   them (the nearest first) and keeps the one whose whole path ``[pose] + segment + curve``
   is fastest under the velocity profile (including the initial turn in place from the
   robot's heading).  The segment is prepended to the curve; the profile stops and turns in
   place at the node when the segment meets the curve at a sharp angle.  A node within
   ``SNAP`` m of the robot is used directly (the curve's first point is moved onto the
   robot).
5. **Missions**: ``scenario.route`` is visited in order (a ``waypoint`` event at each
   arrival, ``reached`` at the last one); knowledge persists between traversals, so an
   obstacle found on one traversal is planned around on the next.

Status (:class:`~prfplan.sim.result.RunStatus`): ``reached``; ``collision`` (the robot's
circle overlaps the true active geometry, checked exactly at every control step by
:meth:`DynamicWorld.distance` -- independent of the planner and its grid; the run stops
there); ``timeout`` (``t_max``, default ``5 x`` the planned profile time of the whole route
``+ 30`` s); ``no_path`` (no plan from the current knowledge).

Metrics: ``time`` (s, simulated), ``distance`` (m driven), ``min_clearance`` (m, smallest
gap between the robot's circle and the true active obstacles over the trace; negative
would be a collision), ``replans``, ``cross_track_mean`` / ``cross_track_max`` (m, distance
of the robot centre to the path it was following), ``collisions``, ``detections``,
``plans``, ``max_wheel_speed`` (rad/s, the largest wheel speed in the log),
``wall_seconds`` and ``real_time_factor`` (simulated / wall-clock seconds).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from numba.core import event as numba_event

from prfplan.curve.collision import GeometryChecker
from prfplan.errors import InputError
from prfplan.jit import kernel_for
from prfplan.robot.model import DiffDrive, arc_step
from prfplan.sim.camera import Camera, Knowledge
from prfplan.sim.controller import Controller, Reference, cross_track_error, make_controller
from prfplan.sim.kernels import progress_kernel
from prfplan.sim.predict import (
    HORIZON,
    Mover,
    MoverSet,
    first_conflict,
    mover_conflicts,
    movers_at,
    swept_shapes,
    taus,
    timed_path,
)
from prfplan.sim.replan import REPLAN_CANDIDATES, SNAP, KnownWorldPlanner, PlannedPath
from prfplan.sim.result import RunStatus, SimEvent, SimResult
from prfplan.sim.sensors import CameraSensor, Sensor, sensors_of
from prfplan.sim.world import DynamicWorld
from prfplan.trajectory.profile import Profile, velocity_profile
from prfplan.world.scenario import Scenario, load_scenario

__all__ = [
    "EVENT_KINDS",
    "REPLAN_CANDIDATES",
    "SNAP",
    "RunStatus",
    "SimEvent",
    "SimResult",
    "path_progress",
    "rest_of_path_blocked",
    "simulate",
]

#: kinds of :class:`SimEvent` (``forgotten``: a known obstacle was seen free; ``waiting``:
#: stopped to let a moving obstacle pass; ``deferred``: an appearance postponed)
EVENT_KINDS = ("detected", "forgotten", "replan", "appeared", "vanished", "waypoint",
               "collision", "reached", "no_path", "timeout", "waiting", "deferred")

#: seconds between planning attempts while no path exists (in a world that can change)
RETRY_PERIOD = 0.5
#: an appearance is postponed at most this long (s) while it would land on the robot
DEFER_MAX = 30.0
#: a route opened by a vanished obstacle is taken when its time is below this share of the
#: rest of the current route's (minus the time to stop and start again, minus 0.5 s)
SHORTCUT_GAIN = 0.8
#: the delays (s) weighed for waiting: 0, WAIT_STEP, ... up to HORIZON
WAIT_STEP = 0.5
#: while waiting, the way around is weighed again this often (s)
WAIT_REVIEW = 1.0
#: the longest interval (s) between reviews of a way around the same movers
REVIEW_MAX = 2.0
#: look-ahead (s) when deciding between going, waiting and a way around
DECIDE_HORIZON = 2.0 * HORIZON
#: growth (m per s of look-ahead) of the clearance kept from predicted obstacles, and its cap
GROWTH = 0.05
GROWTH_CAP = 0.15

_TRAJ_KEYS = ("t", "x", "y", "theta", "v", "omega", "wl", "wr")
_ROW_KEYS = _TRAJ_KEYS[:6]
Pose3 = tuple[float, float, float]


def rest_of_path_blocked(path: np.ndarray, prog: int, pos: object, obstacles: list[Any],
                         required: float) -> bool:
    """True if the rest of ``path`` (from the robot's position ``pos``, then
    ``path[prog + 1:]``) comes closer than ``required`` (m) to one of ``obstacles``."""
    rest = np.vstack([np.asarray(pos, float).reshape(1, 2), path[prog + 1:]])
    return not GeometryChecker(obstacles).check(rest, required).ok


def path_progress(path: np.ndarray, prog: int, x: float, y: float, window: int = 24) -> int:
    """Index of the path segment nearest to (x, y), searching forward from ``prog``."""
    hi = min(len(path) - 1, prog + window)
    if hi <= prog:
        return prog
    return int(kernel_for(progress_kernel, 64)(path, prog, hi, float(x), float(y)))


def _check_inputs(dt: float, camera_period: float, t_max: float | None) -> None:
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and 0 < dt <= 0.1):
        raise InputError(f"dt: expected a control step in (0, 0.1] s, found {dt!r}")
    if not (isinstance(camera_period, (int, float)) and math.isfinite(camera_period)
            and camera_period > 0):
        raise InputError(f"camera_period: expected a time > 0 (s), found {camera_period!r}")
    if t_max is not None and not (math.isfinite(t_max) and t_max > 0):
        raise InputError(f"t_max: expected a time > 0 (s) or None, found {t_max!r}")


def sensors_for(robot: Any, seed: int | None, camera: object,
                camera_period: float) -> tuple[Sensor, ...]:
    """The robot's sensors: all it carries (``camera=True``), without its camera
    (``False``/``None``), or with the given :class:`Camera` instead of its own."""
    if camera is True:
        return sensors_of(robot, seed, camera_period)
    if camera is False or camera is None:
        return sensors_of(robot, seed, camera_period, only=("lidar",))
    if isinstance(camera, Camera):
        return (CameraSensor(camera, camera_period),) + sensors_of(robot, seed, camera_period,
                                                                 only=("lidar",))
    raise InputError(f"camera: expected True, False or a Camera, found {camera!r}")


def safe_drive(robot: Any, sensors: tuple[Sensor, ...], dt: float) -> DiffDrive:
    """The robot's drive; with ``stop_within_sensing`` its top speed is capped so that it
    can always stop inside what its sensors have seen free: moving at ``v`` for one
    sensor period plus a step ``T`` (latency) and then braking at ``a`` needs
    ``v T + v^2 / (2 a) <= d`` with ``d`` = the longest sensor range minus the clearance,
    i.e. ``v <= a (sqrt(T^2 + 2 d / a) - T)`` (at ``T = 0``: ``v <= sqrt(2 a d)``)."""
    drive = DiffDrive.from_robot(robot)
    if not getattr(robot, "stop_within_sensing", False):
        return drive
    if not sensors:
        raise InputError("robot.stop_within_sensing: expected a robot with a camera or a "
                         "lidar (it limits speed by what they have seen free), found none")
    d = max(s.range for s in sensors) - robot.clearance
    if d <= 0:
        raise InputError(f"robot.stop_within_sensing: expected a sensor range above the "
                         f"clearance {robot.clearance:g} m, found {d + robot.clearance:g} m")
    a = drive.a_max
    lat = max(s.period for s in sensors) + dt
    v = a * (math.sqrt(lat * lat + 2.0 * d / a) - lat)
    if v >= drive.v_max:
        return drive
    return replace(drive, max_wheel_speed=v / drive.wheel_radius)


class _CompileClock(numba_event.Listener):
    """Total wall time (s) of numba compilations while installed (outermost only)."""

    def __init__(self) -> None:
        self.depth = 0
        self.t0 = 0.0
        self.duration = 0.0

    def on_start(self, event: Any) -> None:
        if self.depth == 0:
            self.t0 = time.perf_counter()
        self.depth += 1

    def on_end(self, event: Any) -> None:
        self.depth -= 1
        if self.depth == 0:
            self.duration += time.perf_counter() - self.t0


def simulate(scenario: Scenario | str | Path, *, dt: float = 0.02, camera_period: float = 0.1,
             controller: str = "kanayama", t_max: float | None = None,
             progress: Callable[[float, float], object] | None = None,
             camera: bool | Camera | None = True, plan_options: dict[str, Any] | None = None,
             controller_options: dict[str, Any] | None = None) -> SimResult:
    """Simulate ``scenario`` (a :class:`~prfplan.world.scenario.Scenario` or a scenario YAML
    path) in closed loop (see the module doc).

    ``dt`` (s): control step (<= 0.1 s; the trajectory is logged at every step).
    ``camera_period`` (s): time between camera frames (rounded to a whole number of steps).
    ``controller``: a name in :data:`prfplan.sim.controller.CONTROLLERS`.
    ``t_max`` (s): give up (``timeout``) after this long (default ``5 x`` planned time + 30).
    ``progress``: optional callable ``progress(t, t_max)`` called at every camera frame.
    ``camera``: True (the scenario robot's sensors: camera and/or lidar), False (no camera:
    only a lidar, if the robot has one, adds to its initial map) or a
    :class:`~prfplan.sim.camera.Camera` instead of the robot's.  ``plan_options``: keyword
    options of :func:`prfplan.planner.plan`.  ``controller_options``: controller keywords.
    A scenario with ``robots:`` is run by :func:`prfplan.sim.fleet.simulate_fleet` (the
    package's :func:`prfplan.sim.simulate` chooses).
    """
    wall0 = time.perf_counter()
    if isinstance(scenario, (str, Path)):
        scenario = load_scenario(scenario)
    if not isinstance(scenario, Scenario):
        raise InputError(f"scenario: expected a Scenario or a scenario file path, found "
                         f"{type(scenario).__name__}")
    _check_inputs(dt, camera_period, t_max)
    if scenario.robots:
        raise InputError("scenario: expected one robot here, found a robots: list (simulate "
                         "it with prfplan.sim.simulate or prfplan.sim.fleet.simulate_fleet)")
    sensors = sensors_for(scenario.robot, scenario.seed, camera, camera_period)
    clock = _CompileClock()
    with numba_event.install_listener("numba:compile", clock):
        run = _Run(scenario, float(dt), camera_period, controller, t_max, progress, sensors,
                   plan_options or {}, controller_options or {}, wall0)
        run._compile_timer = clock
        return run.run()


class _Run:
    """One closed-loop run: the robot's state, its knowledge and the log (module doc).

    The loop is split into :meth:`begin`, :meth:`step` (one control step) and
    :meth:`finish`, so that several runs (a fleet, :mod:`prfplan.sim.fleet`) can be
    stepped in lock-step."""

    def __init__(self, scenario: Scenario, dt: float, camera_period: float, controller: str,
                 t_max: float | None, progress: Callable[[float, float], object] | None,
                 sensors: tuple[Sensor, ...], plan_options: dict[str, Any],
                 controller_options: dict[str, Any], wall0: float,
                 world: DynamicWorld | None = None) -> None:
        self.scenario = scenario
        self.dt = dt
        self.cam_every = max(1, int(round(camera_period / dt)))
        self.controller = controller
        self.controller_options = controller_options
        self.t_max = t_max
        self.progress = progress
        self.sensors = sensors
        self.sensor_every = [max(1, int(round(s.period / dt))) for s in sensors]
        self.wall0 = wall0
        self.robot = scenario.robot
        self.drive = safe_drive(scenario.robot, sensors, dt)
        self.world = DynamicWorld.from_scenario(scenario) if world is None else world
        self.movers = frozenset(self.world.moving)
        self.planner = KnownWorldPlanner(scenario, self.world, self.drive, plan_options)
        self.knowledge = Knowledge.initial(self.world)
        self.grid = scenario.grid
        self.route = [self.grid.node_of(p, "route") for p in scenario.route]
        self.events: list[SimEvent] = []
        self.plans: list[tuple[float, np.ndarray]] = []
        self.detections: list[tuple[float, int, float, float]] = []
        self.replans = 0
        self.paths: list[np.ndarray] = []  # per path: its points; per row: the path id
        self.leg = 1
        self.path = np.zeros((0, 2))
        self.prog = 0
        self.t_ref0 = 0.0
        self.ctrl: Controller | None = None
        self.profile: Profile | None = None
        # the loop's state
        self.pose: Pose3 = (0.0, 0.0, 0.0)
        self.prev = (0.0, 0.0)  # the command applied in the previous step
        self.mode = "track"  # track | brake | wait | retry
        self.pending: dict[str, Any] = {}  # data of the replan after braking
        self.retry_at = math.inf
        self.waiting_since: float | None = None
        self.rows: dict[str, list[float]] = {k: [] for k in _ROW_KEYS}
        self.row_path: list[int] = []
        self.checked = 0  # rows already collision-checked
        self.t_cam_prev = 0.0
        self.min_gap = math.inf
        self.deferred: dict[int, float] = {}  # obstacle -> its scheduled appearance (s)
        self.n_max = 0
        self.t_limit = 0.0
        self.status = RunStatus.TIMEOUT
        self.done = False
        self._compile_timer: _CompileClock | None = None
        self._go_memo: tuple[tuple, PlannedPath | None] | None = None
        self._movers_memo: tuple[tuple, MoverSet] | None = None
        self._mover_index_memo: tuple[frozenset[int], np.ndarray] | None = None
        # (next review s, key, fruitless reviews - 1): no way around these movers
        self._around_memo: tuple[float, tuple, int] | None = None
        # worlds that can open a way later (vanishing or moving obstacles): retry no_path
        self.can_retry = bool(self.movers) or any(
            o.vanish_at is not None for o in self.world.obstacles)

    # ------------------------------------------------------------------ helpers
    def event(self, t: float, kind: str, **data: Any) -> None:
        self.events.append(SimEvent(float(t), kind, data))

    def static_known(self) -> frozenset[int]:
        """The known obstacles that do not move (what the planner plans around)."""
        return self.knowledge.known - self.movers

    def start_path(self, path: PlannedPath, t: float) -> None:
        self.path = path.points
        self.paths.append(path.points)
        self.plans.append((float(t), path.points))
        self.prog = 0
        self.t_ref0 = t
        self.profile = path.profile
        self.mode = "track"
        self.waiting_since = None
        if path.profile is None:
            self.ctrl = None
            return
        ref = Reference(path.profile)
        self.ctrl = make_controller(self.controller, ref, self.drive, self.dt,
                                    **self.controller_options)

    def goal_xy(self) -> list[float]:
        return list(self.grid.node_xy(*self.route[self.leg]))

    def set_out(self, path: PlannedPath, t: float, reason: str,
                prev: tuple[float, float] = (0.0, 0.0), **data: Any) -> None:
        """Set out on ``path`` (a ``replan`` event unless it is a new leg)."""
        pose = self.pose
        if reason != "leg":
            self.replans += 1
            if path.heading_met is not None:
                data["heading_met"] = path.heading_met
            self.event(t, "replan", reason=reason, x=pose[0], y=pose[1], theta=pose[2],
                       node=list(path.node), plan=len(self.plans), **data)
        self.start_path(path, t)
        if self.ctrl is not None:
            self.ctrl._prev = (float(prev[0]), float(prev[1]))

    def plan_from(self, pose: Pose3, t: float, reason: str,
                  prev: tuple[float, float] = (0.0, 0.0), **data: Any) -> bool:
        """Plan from ``pose`` to the current leg's goal and set out on it; ``prev`` is the
        command applied in the previous step (the new controller's acceleration limit
        starts from it).  No path: a ``no_path`` event; in a world that can still open a
        way (vanishing or moving obstacles) the robot stands and retries (``retry``)."""
        path = self.planner.from_pose(self.static_known(), pose, self.route[self.leg],
                                      heading=True)
        if path is None:
            if self.mode != "retry":
                self.event(t, "no_path", goal=self.goal_xy(), reason=reason, x=pose[0],
                           y=pose[1], theta=pose[2], retry=self.can_retry)
            self.mode = "retry"
            self.ctrl = None
            self.retry_at = t + RETRY_PERIOD
            self.pending = {"reason": reason}
            return False
        self.set_out(path, t, "retry" if self.mode == "retry" else reason, prev, **data)
        return True

    def default_t_max(self, first: PlannedPath | None) -> float:
        if first is None:
            (ax, ay), (bx, by) = self.grid.node_xy(*self.route[0]), self.grid.node_xy(
                *self.route[-1])
            return 5.0 * math.hypot(bx - ax, by - ay) / self.drive.v_max + 30.0
        total = first.plan_time
        known = self.static_known()
        for a, b in zip(self.route[1:-1], self.route[2:], strict=False):
            curve = self.planner.curve(known, a, b)
            if curve is not None and len(curve) > 1:
                total += velocity_profile(curve, self.drive).total_time
        return 5.0 * total + 30.0

    def first_path(self) -> PlannedPath | None:
        """The first path, planned with the robot aligned with it (None: no path)."""
        x0, y0 = self.grid.node_xy(*self.route[0])
        gx, gy = self.grid.node_xy(*self.route[1])
        known = self.static_known()
        first = self.planner.from_pose(known, (x0, y0, 0.0), self.route[1])
        if first is None:
            self.pose = (x0, y0, math.atan2(gy - y0, gx - x0))  # face the goal, and wait
            return None
        d = np.diff(first.points, axis=0)
        moving = np.flatnonzero(np.hypot(d[:, 0], d[:, 1]) > 1e-12)
        th0 = float(math.atan2(d[moving[0], 1], d[moving[0], 0])) if len(moving) else 0.0
        self.pose = (x0, y0, th0)
        aligned = self.planner.from_pose(known, self.pose, self.route[1])
        return first if aligned is None else aligned

    # ------------------------------------------------------------------ main loop
    def run(self) -> SimResult:
        if not self.begin():
            return self.finish(RunStatus.NO_PATH)
        for i in range(self.n_max):
            if self.step(i):
                break
        return self.finish(self.end_status())

    def begin(self) -> bool:
        """Plan the first path and set the time limit; False: no path and no hope."""
        first = self.first_path()
        self.t_limit = self.t_max if self.t_max is not None else self.default_t_max(first)
        self.n_max = int(math.ceil(self.t_limit / self.dt)) + 1
        if first is None:
            self.event(0.0, "no_path", goal=self.goal_xy(), reason="start", x=self.pose[0],
                       y=self.pose[1], theta=self.pose[2], retry=self.can_retry)
            if not self.can_retry:
                self.min_gap = 0.0  # nothing driven
                return False
            self.mode = "retry"
            self.retry_at = RETRY_PERIOD
            self.pending = {"reason": "start"}
            return True
        self.start_path(first, 0.0)
        return True

    def step(self, i: int) -> bool:
        """Control step ``i`` (time ``i * dt``); True when the run has ended."""
        dt = self.dt
        t = i * dt
        self.defer_appearances(t)
        self.sense(t, i)
        if i % self.cam_every == 0 and self.progress is not None:
            self.progress(t, self.t_limit)
        v, w, ended = self.command(t)
        self.log_row(t, v, w)
        cam_every = self.cam_every
        if ended is not None or i % cam_every == cam_every - 1 or i == self.n_max - 1:
            if self.collided():
                self.status = RunStatus.COLLISION
                self.done = True
                return True
        if ended is not None:
            self.status = ended
            self.done = True
            return True
        self.pose = arc_step(*self.pose, v, w, dt)
        if i == self.n_max - 1:
            self.time_up()
            return True
        return False

    def time_up(self) -> None:
        rt = self.rows["t"]
        t_end = rt[-1] if rt else 0.0
        if self.mode == "retry":
            self.status = RunStatus.NO_PATH
            self.event(t_end, "no_path", goal=self.goal_xy(), reason="time limit",
                       x=self.pose[0], y=self.pose[1], theta=self.pose[2], retry=False)
        else:
            self.event(t_end, "timeout", t_max=self.t_limit)
        self.done = True

    def end_status(self) -> RunStatus:
        return self.status

    def defer_appearances(self, t: float) -> None:
        """Nothing appears on top of the robot or closer than it can stop after the next
        camera frame: such an appearance waits until the robot is clear (a ``deferred``
        event with the ``scheduled`` time), at most :data:`DEFER_MAX` s, and not at all
        when it would also cover the robot's goal (it could never get clear) -- then it
        appears where the robot is, and the collision is reported."""
        if not self.world.is_dynamic or t - self.dt >= self.world.last_change:
            return
        speed = abs(self.prev[0])
        reach = (self.robot.clearance + speed * (self.cam_every + 1) * self.dt
                 + speed * speed / (2.0 * self.drive.a_max))
        goal = self.grid.node_xy(*self.route[min(self.leg, len(self.route) - 1)])
        for k in self.world.defer_appearances(t - self.dt, t, self.pose[:2], reach,
                                              self.deferred, DEFER_MAX, goal):
            if k not in self.deferred:
                scheduled = self.world.obstacles[k].appear_at
                self.deferred[k] = float(scheduled if scheduled is not None else t)
                self.event(t, "deferred", obstacle=k, scheduled=self.deferred[k])

    def sense(self, t: float, i: int) -> None:
        """Every frame: world events since the last one, progress along the path, each
        sensor due, and the prediction check of moving obstacles."""
        cam_every = self.cam_every
        frame = i % cam_every == 0
        if frame:
            for ev in () if i == 0 else self.world.events_between(self.t_cam_prev, t):
                data: dict[str, Any] = {"obstacle": ev.obstacle}
                if ev.kind == "appeared" and ev.obstacle in self.deferred:
                    data["scheduled"] = self.deferred[ev.obstacle]
                self.event(ev.t, ev.kind, **data)
            x, y, _ = self.pose
            if self.mode == "track" and self.ctrl is not None:
                # follow the robot along its path every frame, so that "the rest of the
                # path" below never includes what it has already driven
                self.prog = path_progress(self.path, self.prog, x, y)
            self.t_cam_prev = t
        forgotten = False
        for s, every in zip(self.sensors, self.sensor_every, strict=True):
            if i % every == 0:
                forgotten |= self.look(t, s)
        if frame:
            self.watch_movers(t)
            if forgotten and self.mode == "track":
                self.consider_shortcut(t)
        if self.mode == "wait" and frame:
            self.resolve(t, waiting=True)

    def look(self, t: float, sensor: Sensor) -> bool:
        """One frame of ``sensor``; True if a known obstacle was seen free."""
        obs = sensor.observe(self.pose, self.world, t)
        self.knowledge, detected, forgotten = self.knowledge.update(obs)
        for k in sorted(forgotten):
            self.event(t, "forgotten", obstacle=k)
        if not detected:
            return bool(forgotten)
        new = []
        for k in sorted(detected):
            hx, hy = obs.hit_point(k)
            self.detections.append((t, k, hx, hy))
            self.event(t, "detected", obstacle=k, x=hx, y=hy, sensor=sensor.name)
            if k not in self.movers:
                new.append(k)
        if not new:
            return bool(forgotten)
        if self.mode == "track" and self.ctrl is not None:
            shapes = [self.world.obstacles[k] for k in new]
            if rest_of_path_blocked(self.path, self.prog, self.pose[:2], shapes,
                                    self.robot.clearance):
                self.mode = "brake"
                self.pending = {"reason": "blocked", "obstacles": new}
        elif self.mode == "brake":
            self.pending["obstacles"] = self.pending.get("obstacles", []) + new
        return bool(forgotten)

    # ------------------------------------------------------------------ moving obstacles
    def known_movers(self, t: float) -> MoverSet:
        """The moving obstacles the robot knows at ``t``: tracked ones (not hidden) while
        they exist, hidden ones once sensed (and while they exist); packed once per time
        and knowledge (a frame's check and decision ask for the same)."""
        key = (t, self.knowledge.known)
        if self._movers_memo is not None and self._movers_memo[0] == key:
            return self._movers_memo[1]
        packed = movers_at(self.world, t, self._mover_index(self.knowledge.known))
        self._movers_memo = (key, packed)
        return packed

    def _mover_index(self, known: frozenset[int]) -> np.ndarray:
        """The moving obstacles the robot can know of with ``known``: tracked ones (not
        hidden) and the known hidden ones, ascending (kept per knowledge)."""
        memo = self._mover_index_memo
        if memo is not None and memo[0] is known:
            return memo[1]
        obs = self.world.obstacles
        idx = np.array([k for k in sorted(self.movers) if not obs[k].hidden or k in known],
                       np.int64)
        self._mover_index_memo = (known, idx)
        return idx

    def conflict(self, profile: Profile | None, t_ref: float, movers: MoverSet | list[Mover],
                 tau: np.ndarray) -> tuple[float, int] | None:
        xy = timed_path(profile, t_ref, self.pose[:2], tau)
        if t_ref >= 0.0:
            xy[0] = self.pose[:2]
        return first_conflict(xy, tau, movers, self.robot.clearance, GROWTH, GROWTH_CAP)

    def watch_movers(self, t: float) -> None:
        """While tracking: brake when the rest of the timed path meets a known moving
        obstacle's predicted course within the horizon (then :meth:`resolve`)."""
        if self.mode != "track" or self.ctrl is None:
            return
        movers = self.known_movers(t)
        if not movers:
            return
        hit = self.conflict(self.profile, t - self.t_ref0, movers, taus())
        if hit is not None:
            self.mode = "brake"
            self.pending = {"reason": "moving", "obstacles": [hit[1]], "conflict_in": hit[0]}

    def resolve(self, t: float, waiting: bool = False) -> bool:
        """At rest, a moving obstacle in the way: go now if the way is clear, else the
        sooner of waiting (``waiting`` event: stand until the way is clear) and a replan
        around the obstacle's predicted course.  False: no path at all (retry)."""
        key = (self.pose, self.static_known(), self.leg)
        if self._go_memo is not None and self._go_memo[0] == key:
            go = self._go_memo[1]  # standing still: the same way as a frame ago
        else:
            go = self.planner.from_pose(key[1], self.pose, self.route[self.leg],
                                        heading=True)
            self._go_memo = (key, go)
        if go is None:
            return self.plan_from(self.pose, t, "moving")
        movers = self.known_movers(t)
        tau = taus(DECIDE_HORIZON)
        stand = self.conflict(None, 0.0, movers, tau)
        if waiting and stand is not None:
            waiting = False  # standing is no longer safe: weigh the way around again
        delay, go_hit = self.delay_for(go, movers, stand)
        if delay == 0.0:
            self.set_out(go, t, "moving", choice="go", **self.pending_data())
            return True
        if waiting and t - (self.waiting_since or t) < WAIT_REVIEW:
            return True  # keep waiting; the way around is weighed again every WAIT_REVIEW s
        around = self.around(t, go, movers, tau)
        wait_cost = math.inf if delay is None else delay + go.plan_time
        if around is not None and around.plan_time < wait_cost:
            self.set_out(around, t, "moving", choice="around", **self.pending_data())
            return True
        if delay is None and around is None and stand is not None and \
                (go_hit is None or go_hit[0] > stand[0] + WAIT_STEP):
            # standing is not safe either, and going puts the contact off: take the way and
            # keep watching (when going meets the obstacle no later than standing would,
            # the robot stands: setting out only to brake again a frame later gains nothing)
            self.set_out(go, t, "moving", choice="go", **self.pending_data())
            return True
        if self.mode != "wait":
            self.event(t, "waiting", x=self.pose[0], y=self.pose[1],
                       expected=None if delay is None else delay, **self.pending_data())
        self.mode = "wait"
        self.ctrl = None
        self.waiting_since = t
        return True

    def delay_for(self, go: PlannedPath, movers: MoverSet, stand: tuple[float, int] | None
                  ) -> tuple[float | None, tuple[float, int] | None]:
        """``(delay, go_hit)``: the shortest wait (s, a multiple of :data:`WAIT_STEP` up to
        :data:`HORIZON`; None: none) after which ``go`` is clear of the movers, and the
        predicted contact when going at once.  ``stand``: the contact when standing."""
        go_hit = None
        for d in np.arange(0.0, HORIZON + 1e-9, WAIT_STEP).tolist():
            if d > 0.0 and stand is not None and stand[0] < d:
                break  # standing that long already meets the obstacle: so would waiting d
            # stand d s, then drive: looked at over d + DECIDE_HORIZON s
            hit = self.conflict(go.profile, -d, movers, taus(DECIDE_HORIZON + d))
            if d == 0.0:
                go_hit = hit
            if hit is None:
                return d, go_hit
        return None, go_hit

    def pending_data(self) -> dict[str, Any]:
        return {k: v for k, v in self.pending.items() if k != "reason"}

    def around(self, t: float, go: PlannedPath, movers: MoverSet,
               tau: np.ndarray) -> PlannedPath | None:
        """A path avoiding the predicted course of the movers in ``go``'s way, if it is
        itself clear of them within the horizon.  When there was none for the same movers
        less than :data:`WAIT_REVIEW` s ago, it is not weighed again yet (None)."""
        xy = timed_path(go.profile, 0.0, self.pose[:2], tau)
        xy[0] = self.pose[:2]
        first = mover_conflicts(xy, tau, movers, self.robot.clearance, GROWTH, GROWTH_CAP)
        in_way = [m for m, k in zip(movers, first.tolist(), strict=True) if k >= 0]
        if not in_way:
            return None
        key = (self.leg, self.static_known(), self.pose)
        memo = self._around_memo
        if memo is not None and memo[1] == key and t < memo[0] - 1e-9:
            return None  # no way around these movers a moment ago: weighed again later
        extra: list[Any] = []
        keep_out = self.robot.clearance + self.grid.cell
        for m in in_way:
            extra += swept_shapes(m, DECIDE_HORIZON, self.pose[:2], keep_out,
                                  pad=GROWTH_CAP + 0.05)
        path = None
        if extra:
            path = self.planner.from_pose(self.static_known(), self.pose,
                                          self.route[self.leg], tuple(extra), candidates=1,
                                          heading=True)
        if path is None or self.conflict(path.profile, 0.0, movers, tau) is not None:
            # none: weighed again after WAIT_REVIEW s, doubling while the same movers are
            # in the way (up to REVIEW_MAX s)
            n = memo[2] + 1 if memo is not None and memo[1] == key else 0
            self._around_memo = (t + min(WAIT_REVIEW * 2.0 ** n, REVIEW_MAX), key, n)
            return None
        self._around_memo = None
        return path

    def consider_shortcut(self, t: float) -> None:
        """A known obstacle was seen gone: brake and replan when a route is now clearly
        shorter than the rest of the current one (hysteresis: :data:`SHORTCUT_GAIN`)."""
        if self.profile is None:
            return
        rest = self.profile.total_time - (t - self.t_ref0)
        path = self.planner.from_pose(self.static_known(), self.pose, self.route[self.leg],
                                      heading=True)
        v = abs(self.prev[0])
        stop = v / max(self.drive.a_max, 1e-12)
        if path is not None and path.plan_time + 2.0 * stop < SHORTCUT_GAIN * rest - 0.5:
            self.mode = "brake"
            self.pending = {"reason": "shortcut", "saves": rest - path.plan_time}

    # ------------------------------------------------------------------ commands
    def command(self, t: float) -> tuple[float, float, RunStatus | None]:
        """``(v, omega, end)``: the command for this step, and the status when the run
        ends here (at most a few hand-overs, leg done -> next leg, per step)."""
        v = w = 0.0
        for _ in range(4):
            if self.mode in ("brake", "wait", "retry"):
                if self.prev != (0.0, 0.0):  # brake within the wheel limits
                    v, w = self.drive.accel_limit(0.0, 0.0, self.prev[0], self.prev[1], self.dt)
                    return v, w, None
                if not self.at_rest(t):
                    return 0.0, 0.0, None
                continue
            if self.ctrl is None:  # degenerate path: already at the leg's goal
                done, reached = True, True
            else:
                v, w = self.ctrl.command(self.pose, t - self.t_ref0)
                done, reached = self.ctrl.done, self.ctrl.reached
            if not done:
                return v, w, None
            v, w = 0.0, 0.0
            ended = self.hand_over(t, reached)
            if ended is not None:
                return 0.0, 0.0, ended
            if self.mode == "retry":
                return 0.0, 0.0, None
        return v, w, None

    def at_rest(self, t: float) -> bool:
        """Standing: decide (after braking), or keep waiting / retrying; True when the
        robot set out on a path in this step."""
        if self.mode == "brake":
            reason = self.pending.get("reason", "blocked")
            if reason == "moving":
                self.resolve(t)
            else:
                self.mode = "track"
                self.plan_from(self.pose, t, reason, self.prev, **self.pending_data())
            return self.mode == "track"
        if self.mode == "retry" and t >= self.retry_at - 1e-9:
            if self.plan_from(self.pose, t, self.pending.get("reason", "retry")):
                return True
        return False

    def hand_over(self, t: float, reached: bool) -> RunStatus | None:
        """The controller is done: next leg (or the end), or a replan when it gave up."""
        x, y, _ = self.pose
        if not reached:  # the controller gave up (settled off the path): replan from here
            ok = self.plan_from(self.pose, t, "tracking", self.prev)
            return None if ok or self.can_retry else RunStatus.NO_PATH
        wx, wy = self.grid.node_xy(*self.route[self.leg])
        self.event(t, "waypoint", index=self.leg, x=wx, y=wy)
        if self.leg == len(self.route) - 1:
            self.event(t, "reached", x=x, y=y)
            return RunStatus.REACHED
        self.leg += 1
        ok = self.plan_from(self.pose, t, "leg", self.prev)
        return None if ok or self.can_retry else RunStatus.NO_PATH

    def log_row(self, t: float, v: float, w: float) -> None:
        x, y, th = self.pose
        for key, value in zip(_ROW_KEYS, (t, x, y, th, v, w), strict=True):
            self.rows[key].append(value)
        self.row_path.append(len(self.paths) - 1)
        self.prev = (v, w)

    def collided(self) -> bool:
        """Check the rows logged since the last check; on a hit, cut the log there and
        log the collision (the clearance counts only the rows kept)."""
        hit, gap = self.check(self.rows, self.checked)
        self.min_gap = min(self.min_gap, gap)
        if hit is None:
            self.checked = len(self.rows["t"])
            return False
        k, ob = hit
        for rows in self.rows.values():
            del rows[k + 1:]
        del self.row_path[k + 1:]
        data: dict[str, Any] = {"obstacle": ob}
        if ob in self.movers:
            data["moving"] = True
        if ob in self.deferred:
            data["deferred"] = True
        self.event(self.rows["t"][k], "collision", x=self.rows["x"][k], y=self.rows["y"][k],
                   **data)
        return True

    def check(self, rows: dict[str, list[float]],
              start: int) -> tuple[tuple[int, int] | None, float]:
        """Exact collision check of rows[start:]: ``(hit (row, obstacle) or None, min gap
        over the rows up to and including the hit)``."""
        T = np.asarray(rows["t"][start:])
        if len(T) == 0:
            return None, math.inf
        P = np.column_stack([rows["x"][start:], rows["y"][start:]])
        world = self.world
        radius = self.robot.radius
        if world.is_dynamic:
            dist, which = world.distance_along(P, T)
        else:
            dist, which = world.distance(P, T[-1], which=True)
        gap = dist - radius
        bad = np.flatnonzero(gap < 0.0)
        if len(bad):
            k = int(bad[0])
            return (start + k, int(which[k])), float(gap[:k + 1].min())
        return None, float(gap.min())

    def finish(self, status: RunStatus) -> SimResult:
        rows, row_path, min_gap = self.rows, self.row_path, self.min_gap
        traj = {k: np.asarray(rows[k], float) for k in rows}
        if len(traj["t"]) == 0:
            traj = {k: np.zeros(0) for k in rows}
        wl, wr = self.drive.body_to_wheels(traj["v"], traj["omega"])
        traj["wl"], traj["wr"] = np.asarray(wl, float), np.asarray(wr, float)
        for a in traj.values():
            a.setflags(write=False)
        xy = np.column_stack([traj["x"], traj["y"]])
        cte = np.zeros(len(xy))
        rp = np.asarray(row_path, np.int64)
        for pid in np.unique(rp):
            sel = rp == pid
            cte[sel] = cross_track_error(xy[sel], self.paths[pid])
        steps = np.hypot(*np.diff(xy, axis=0).T) if len(xy) > 1 else np.zeros(0)
        wall = time.perf_counter() - self.wall0
        compile_s = min(self.compile_seconds(), wall)
        t_end = float(traj["t"][-1]) if len(traj["t"]) else 0.0
        wheels = np.concatenate([np.abs(traj["wl"]), np.abs(traj["wr"])])
        metrics = {
            "time": t_end,
            "distance": float(steps.sum()),
            "min_clearance": float(min_gap),
            "replans": int(self.replans),
            "cross_track_mean": float(cte.mean()) if len(cte) else 0.0,
            "cross_track_max": float(cte.max()) if len(cte) else 0.0,
            "collisions": int(sum(e.kind == "collision" for e in self.events)),
            "detections": len(self.detections),
            "plans": len(self.plans),
            "waypoints": int(sum(e.kind == "waypoint" for e in self.events)),
            "waits": int(sum(e.kind == "waiting" for e in self.events)),
            "max_wheel_speed": float(wheels.max()) if len(wheels) else 0.0,
            "plan_calls": self.planner.calls,
            "plan_seconds": self.planner.seconds,
            "wall_seconds": wall,
            "compile_seconds": compile_s,
            "real_time_factor": t_end / max(wall - compile_s, 1e-12),
        }
        self.events.sort(key=lambda e: e.t)  # stable: same-time events keep their order
        return SimResult(status, traj, tuple(self.events), tuple(self.plans),
                         tuple(self.detections), metrics, self.scenario)

    def compile_seconds(self) -> float:
        """One-off numba compilation time (s) spent during this run (0 when unknown)."""
        timer = self._compile_timer
        return 0.0 if timer is None else float(timer.duration)
