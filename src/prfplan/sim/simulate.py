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
from pathlib import Path
from typing import Any

import numpy as np

from prfplan.curve.collision import GeometryChecker
from prfplan.errors import InputError
from prfplan.robot.model import DiffDrive, arc_step
from prfplan.sim.camera import Camera, Knowledge, observe
from prfplan.sim.controller import Controller, Reference, cross_track_error, make_controller
from prfplan.sim.replan import REPLAN_CANDIDATES, SNAP, KnownWorldPlanner, PlannedPath
from prfplan.sim.result import RunStatus, SimEvent, SimResult
from prfplan.sim.world import DynamicWorld
from prfplan.trajectory.profile import velocity_profile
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

#: kinds of :class:`SimEvent` (``forgotten``: a known obstacle was seen free)
EVENT_KINDS = ("detected", "forgotten", "replan", "appeared", "vanished", "waypoint",
               "collision", "reached", "no_path", "timeout")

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
    a = path[prog:hi]
    b = path[prog + 1:hi + 1]
    d = b - a
    L2 = np.einsum("ij,ij->i", d, d)
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.clip(((x - a[:, 0]) * d[:, 0] + (y - a[:, 1]) * d[:, 1]) / np.where(L2 > 0, L2, 1),
                    0.0, 1.0)
    e = np.hypot(a[:, 0] + f * d[:, 0] - x, a[:, 1] + f * d[:, 1] - y)
    return prog + int(np.argmin(e))


def _check_inputs(dt: float, camera_period: float, t_max: float | None) -> None:
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and 0 < dt <= 0.1):
        raise InputError(f"dt: expected a control step in (0, 0.1] s, found {dt!r}")
    if not (isinstance(camera_period, (int, float)) and math.isfinite(camera_period)
            and camera_period > 0):
        raise InputError(f"camera_period: expected a time > 0 (s), found {camera_period!r}")
    if t_max is not None and not (math.isfinite(t_max) and t_max > 0):
        raise InputError(f"t_max: expected a time > 0 (s) or None, found {t_max!r}")


def _camera_of(scenario: Scenario, camera: object) -> Camera | None:
    if camera is True:
        return Camera.from_config(scenario.robot.camera)
    if camera is False or camera is None:
        return None
    if isinstance(camera, Camera):
        return camera
    raise InputError(f"camera: expected True, False or a Camera, found {camera!r}")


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
    ``camera``: True (the scenario robot's camera), False (no camera: the robot only knows
    its initial map) or a :class:`~prfplan.sim.camera.Camera`.  ``plan_options``: keyword
    options of :func:`prfplan.planner.plan`.  ``controller_options``: controller keywords.
    """
    wall0 = time.perf_counter()
    if isinstance(scenario, (str, Path)):
        scenario = load_scenario(scenario)
    if not isinstance(scenario, Scenario):
        raise InputError(f"scenario: expected a Scenario or a scenario file path, found "
                         f"{type(scenario).__name__}")
    _check_inputs(dt, camera_period, t_max)
    cam = _camera_of(scenario, camera)
    return _Run(scenario, float(dt), camera_period, controller, t_max, progress, cam,
                plan_options or {}, controller_options or {}, wall0).run()


class _Run:
    """One closed-loop run: the robot's state, its knowledge and the log (module doc)."""

    def __init__(self, scenario: Scenario, dt: float, camera_period: float, controller: str,
                 t_max: float | None, progress: Callable[[float, float], object] | None,
                 cam: Camera | None, plan_options: dict[str, Any],
                 controller_options: dict[str, Any], wall0: float) -> None:
        self.scenario = scenario
        self.dt = dt
        self.cam_every = max(1, int(round(camera_period / dt)))
        self.controller = controller
        self.controller_options = controller_options
        self.t_max = t_max
        self.progress = progress
        self.cam = cam
        self.wall0 = wall0
        self.robot = scenario.robot
        self.drive = DiffDrive.from_robot(scenario.robot)
        self.world = DynamicWorld.from_scenario(scenario)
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
        # the loop's state
        self.pose: Pose3 = (0.0, 0.0, 0.0)
        self.prev = (0.0, 0.0)  # the command applied in the previous step
        self.mode = "track"  # track | brake
        self.pending: dict[str, Any] = {}  # data of the "blocked" replan after braking
        self.rows: dict[str, list[float]] = {k: [] for k in _ROW_KEYS}
        self.row_path: list[int] = []
        self.checked = 0  # rows already collision-checked
        self.t_cam_prev = 0.0
        self.min_gap = math.inf

    # ------------------------------------------------------------------ helpers
    def event(self, t: float, kind: str, **data: Any) -> None:
        self.events.append(SimEvent(float(t), kind, data))

    def start_path(self, path: PlannedPath, t: float) -> None:
        self.path = path.points
        self.paths.append(path.points)
        self.plans.append((float(t), path.points))
        self.prog = 0
        self.t_ref0 = t
        if path.profile is None:
            self.ctrl = None
            return
        ref = Reference(path.profile)
        self.ctrl = make_controller(self.controller, ref, self.drive, self.dt,
                                    **self.controller_options)

    def plan_from(self, pose: Pose3, t: float, reason: str,
                  prev: tuple[float, float] = (0.0, 0.0), **data: Any) -> bool:
        """Plan from ``pose`` to the current leg's goal and set out on it; ``prev`` is the
        command applied in the previous step (the new controller's acceleration limit
        starts from it)."""
        goal = self.route[self.leg]
        path = self.planner.from_pose(self.knowledge.known, pose, goal)
        if path is None:
            self.event(t, "no_path", goal=list(self.grid.node_xy(*goal)), reason=reason,
                       x=pose[0], y=pose[1], theta=pose[2])
            return False
        if reason != "leg":
            self.replans += 1
            self.event(t, "replan", reason=reason, x=pose[0], y=pose[1], theta=pose[2],
                       node=list(path.node), plan=len(self.plans), **data)
        self.start_path(path, t)
        if self.ctrl is not None:
            self.ctrl._prev = (float(prev[0]), float(prev[1]))
        return True

    def default_t_max(self, first: PlannedPath) -> float:
        total = first.plan_time
        known = self.knowledge.known
        for a, b in zip(self.route[1:-1], self.route[2:], strict=False):
            curve = self.planner.curve(known, a, b)
            if curve is not None and len(curve) > 1:
                total += velocity_profile(curve, self.drive).total_time
        return 5.0 * total + 30.0

    def first_path(self) -> PlannedPath | None:
        """The first path, planned with the robot aligned with it (None: no path)."""
        x0, y0 = self.grid.node_xy(*self.route[0])
        first = self.planner.from_pose(self.knowledge.known, (x0, y0, 0.0), self.route[1])
        if first is None:
            self.event(0.0, "no_path", goal=list(self.grid.node_xy(*self.route[1])),
                       reason="start", x=x0, y=y0, theta=0.0)
            return None
        d = np.diff(first.points, axis=0)
        moving = np.flatnonzero(np.hypot(d[:, 0], d[:, 1]) > 1e-12)
        th0 = float(math.atan2(d[moving[0], 1], d[moving[0], 0])) if len(moving) else 0.0
        self.pose = (x0, y0, th0)
        aligned = self.planner.from_pose(self.knowledge.known, self.pose, self.route[1])
        return first if aligned is None else aligned

    # ------------------------------------------------------------------ main loop
    def run(self) -> SimResult:
        first = self.first_path()
        if first is None:
            self.min_gap = 0.0  # nothing driven
            return self.finish(RunStatus.NO_PATH)
        t_max = self.t_max if self.t_max is not None else self.default_t_max(first)
        self.start_path(first, 0.0)
        dt = self.dt
        cam_every = self.cam_every
        n_max = int(math.ceil(t_max / dt)) + 1
        status = RunStatus.TIMEOUT
        for i in range(n_max):
            t = i * dt
            self.defer_appearances(t)
            if i % cam_every == 0:
                self.sense(t, first_frame=i == 0)
                if self.progress is not None:
                    self.progress(t, t_max)
            v, w, ended = self.command(t)
            self.log_row(t, v, w)
            if ended is not None or i % cam_every == cam_every - 1 or i == n_max - 1:
                if self.collided():
                    status = RunStatus.COLLISION
                    break
            if ended is not None:
                status = ended
                break
            self.pose = arc_step(*self.pose, v, w, dt)
        else:
            rt = self.rows["t"]
            self.event(rt[-1] if rt else 0.0, "timeout", t_max=t_max)
        return self.finish(status)

    def defer_appearances(self, t: float) -> None:
        """Nothing appears on top of the robot or closer than it can stop after the next
        camera frame: such an appearance waits until the robot is clear."""
        if not self.world.is_dynamic:
            return
        speed = abs(self.prev[0])
        reach = (self.robot.clearance + speed * (self.cam_every + 1) * self.dt
                 + speed * speed / (2.0 * self.drive.a_max))
        self.world.defer_appearances(t - self.dt, t, self.pose[:2], reach)

    def sense(self, t: float, first_frame: bool) -> None:
        """A camera frame: world events since the last one, progress along the path,
        observation, knowledge update, and braking when a new obstacle blocks the way."""
        for ev in () if first_frame else self.world.events_between(self.t_cam_prev, t):
            self.event(ev.t, ev.kind, obstacle=ev.obstacle)
        x, y, _ = self.pose
        if self.mode == "track" and self.ctrl is not None:
            # follow the robot along its path every frame, so that "the rest of the path"
            # below never includes what it has already driven
            self.prog = path_progress(self.path, self.prog, x, y)
        if self.cam is not None:
            self.look(t)
        self.t_cam_prev = t

    def look(self, t: float) -> None:
        assert self.cam is not None
        obs = observe(self.cam, self.pose, self.world, t)
        self.knowledge, detected, forgotten = self.knowledge.update(obs)
        for k in sorted(forgotten):
            self.event(t, "forgotten", obstacle=k)
        if not detected:
            return
        new = []
        for k in sorted(detected):
            hx, hy = obs.hit_point(k)
            self.detections.append((t, k, hx, hy))
            self.event(t, "detected", obstacle=k, x=hx, y=hy)
            new.append(k)
        if self.mode == "track" and self.ctrl is not None:
            shapes = [self.world.obstacles[k] for k in new]
            if rest_of_path_blocked(self.path, self.prog, self.pose[:2], shapes,
                                    self.robot.clearance):
                self.mode = "brake"
                self.pending = {"obstacles": new}
        elif self.mode == "brake":
            self.pending["obstacles"] = self.pending.get("obstacles", []) + new

    def command(self, t: float) -> tuple[float, float, RunStatus | None]:
        """``(v, omega, end)``: the command for this step, and the status when the run
        ends here (at most a few hand-overs, leg done -> next leg, per step)."""
        v = w = 0.0
        for _ in range(4):
            if self.mode == "brake":
                if self.prev != (0.0, 0.0):  # brake within the wheel limits, then replan
                    v, w = self.drive.accel_limit(0.0, 0.0, self.prev[0], self.prev[1], self.dt)
                    return v, w, None
                self.mode = "track"
                if not self.plan_from(self.pose, t, "blocked", self.prev, **self.pending):
                    return 0.0, 0.0, RunStatus.NO_PATH
                self.pending = {}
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
        return v, w, None

    def hand_over(self, t: float, reached: bool) -> RunStatus | None:
        """The controller is done: next leg (or the end), or a replan when it gave up."""
        x, y, _ = self.pose
        if not reached:  # the controller gave up (settled off the path): replan from here
            ok = self.plan_from(self.pose, t, "tracking", self.prev)
            return None if ok else RunStatus.NO_PATH
        wx, wy = self.grid.node_xy(*self.route[self.leg])
        self.event(t, "waypoint", index=self.leg, x=wx, y=wy)
        if self.leg == len(self.route) - 1:
            self.event(t, "reached", x=x, y=y)
            return RunStatus.REACHED
        self.leg += 1
        ok = self.plan_from(self.pose, t, "leg", self.prev)
        return None if ok else RunStatus.NO_PATH

    def log_row(self, t: float, v: float, w: float) -> None:
        x, y, th = self.pose
        for key, value in zip(_ROW_KEYS, (t, x, y, th, v, w), strict=True):
            self.rows[key].append(value)
        self.row_path.append(len(self.paths) - 1)
        self.prev = (v, w)

    def collided(self) -> bool:
        """Check the rows logged since the last check; on a hit, cut the log there and
        log the collision."""
        hit, gap = self.check(self.rows, self.checked)
        self.min_gap = min(self.min_gap, gap)
        if hit is None:
            self.checked = len(self.rows["t"])
            return False
        k, ob = hit
        for rows in self.rows.values():
            del rows[k + 1:]
        del self.row_path[k + 1:]
        self.event(self.rows["t"][k], "collision", obstacle=ob, x=self.rows["x"][k],
                   y=self.rows["y"][k])
        return True

    def check(self, rows: dict[str, list[float]],
              start: int) -> tuple[tuple[int, int] | None, float]:
        """Exact collision check of rows[start:]: ``(hit (row, obstacle) or None, min gap)``."""
        T = np.asarray(rows["t"][start:])
        if len(T) == 0:
            return None, math.inf
        P = np.column_stack([rows["x"][start:], rows["y"][start:]])
        world = self.world
        radius = self.robot.radius
        if world.is_dynamic and world.events_between(T[0] - 1e-12, T[-1]):
            dist = np.empty(len(T))
            which = np.empty(len(T), np.int64)
            for k in range(len(T)):
                d, wh = world.distance(P[k:k + 1], T[k], which=True)
                dist[k], which[k] = d[0], wh[0]
        else:
            dist, which = world.distance(P, T[-1], which=True)
        gap = dist - radius
        bad = np.flatnonzero(gap < 0.0)
        if len(bad):
            k = int(bad[0])
            return (start + k, int(which[k])), float(gap.min())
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
            "max_wheel_speed": float(wheels.max()) if len(wheels) else 0.0,
            "plan_calls": self.planner.calls,
            "plan_seconds": self.planner.seconds,
            "wall_seconds": wall,
            "real_time_factor": t_end / max(wall, 1e-12),
        }
        self.events.sort(key=lambda e: e.t)  # stable: same-time events keep their order
        return SimResult(status, traj, tuple(self.events), tuple(self.plans),
                         tuple(self.detections), metrics, self.scenario)
