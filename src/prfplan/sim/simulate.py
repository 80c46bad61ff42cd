"""Closed-loop simulation: plan, drive, see, replan -- in a dynamic world (issue 4).

:func:`simulate` runs one scenario (a start/goal pair or a mission) with the robot's
differential drive, its forward camera and a map that grows as the camera sees:

1. **Plan** with :func:`prfplan.planner.plan` on the *known* obstacles only (a scenario
   copy whose obstacles are the known ones, untimed and not hidden), time-parameterise the
   curve with :func:`prfplan.trajectory.velocity_profile` (wheel speed and acceleration
   limits) and track it with a controller of :mod:`prfplan.sim.controller` (its
   saturation and acceleration limiting, so the wheel limits hold in the log).
2. **See** every ``camera_period``: :func:`prfplan.sim.camera.observe` raycasts the true
   :class:`~prfplan.sim.world.DynamicWorld`; :class:`~prfplan.sim.camera.Knowledge` adds
   what was seen (``detected``) and drops what was seen free (``forgotten``).  World
   ``appeared`` / ``vanished`` events are logged as they happen.
3. **Replan only when blocked**: the rest of the current path -- from the robot's
   position through the path from its progress point on -- is checked against the newly
   detected obstacles with the required clearance ``radius + margin``
   (:class:`prfplan.curve.collision.GeometryChecker`).  Obstacles that do not block it never
   trigger a replan.  When blocked, the robot brakes to rest within its wheel limits,
   then replans from where it stands (instantaneous in simulated time).
4. **Replan from an arbitrary pose**: the planner works on grid nodes, so the robot
   picks among the free nodes around it (up to two cells away) those reachable by a
   straight segment that is collision-free against the known geometry (clearance
   ``radius + margin``, relaxed to ``radius + margin/2`` and then ``radius`` when the robot
   already stands closer than that), plans from up to ``REPLAN_CANDIDATES`` of them (the
   nearest first) and keeps the one whose whole path ``[pose] + segment + curve`` is
   fastest under the velocity profile (including the initial turn in place from the
   robot's heading).  The segment is prepended to the curve; the profile stops and turns in
   place at the node when the segment meets the curve at a sharp angle.  A node within
   ``SNAP`` m of the robot is used directly (the curve's first point is moved onto the
   robot).
5. **Missions**: ``scenario.route`` is visited in order (a ``waypoint`` event at each
   arrival, ``reached`` at the last one); knowledge persists between traversals, so an
   obstacle found on one traversal is planned around on the next.

Status: ``reached``; ``collision`` (the robot's circle overlaps the true active geometry,
checked exactly at every control step by :meth:`DynamicWorld.distance` -- independent of
the planner and its grid; the run stops there); ``timeout`` (``t_max``, default
``5 x`` the planned profile time of the whole route ``+ 30`` s); ``no_path`` (no plan from
the current knowledge).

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
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from prfplan.errors import InputError
from prfplan.io import to_jsonable
from prfplan.robot.model import DiffDrive, _scalar_step
from prfplan.sim.camera import Camera, Knowledge, observe
from prfplan.sim.controller import Reference, cross_track_error, make_controller
from prfplan.sim.world import DynamicWorld
from prfplan.trajectory.profile import velocity_profile

__all__ = ["EVENT_KINDS", "REPLAN_CANDIDATES", "SNAP", "SimEvent", "SimResult", "simulate"]

#: kinds of :class:`SimEvent` (``forgotten``: a known obstacle was seen free)
EVENT_KINDS = ("detected", "forgotten", "replan", "appeared", "vanished", "waypoint",
               "collision", "reached", "no_path", "timeout")
#: how many nearby nodes a replan from an off-node pose plans from (the nearest first)
REPLAN_CANDIDATES = 3
#: a node closer than this (m) to the robot is used as the plan start without a segment
SNAP = 0.05

_TRAJ_KEYS = ("t", "x", "y", "theta", "v", "omega", "wl", "wr")


@dataclass(frozen=True)
class SimEvent:
    """Something that happened at time ``t`` (s): ``kind`` (see :data:`EVENT_KINDS`) and
    its ``data`` (JSON-able: obstacle index, position, reason, ...)."""

    t: float
    kind: str
    data: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        return {"t": float(self.t), "kind": self.kind, **to_jsonable(self.data)}


@dataclass(frozen=True, eq=False)
class SimResult:
    """The outcome of :func:`simulate` (see the module doc).

    ``trajectory``: dict of equal-length float arrays ``t, x, y, theta, v, omega, wl, wr``
    (one row per control step: the state at ``t`` and the command applied from ``t``).
    ``events``: :class:`SimEvent` in time order.  ``plans``: ``(t, path (S, 2))`` for each
    path the robot set out on (the first at ``t = 0``).  ``detections``: ``(t, obstacle,
    x, y)`` with the nearest point of the obstacle the camera saw first.
    """

    status: str
    trajectory: dict = field(repr=False)
    events: tuple = ()
    plans: tuple = field(default=(), repr=False)
    detections: tuple = ()
    metrics: dict = field(default_factory=dict)
    scenario: object = field(default=None, repr=False)

    @property
    def reached(self) -> bool:
        return self.status == "reached"

    def events_of(self, kind: str) -> list[SimEvent]:
        """The events of one kind, in time order."""
        return [e for e in self.events if e.kind == kind]

    @property
    def xy(self) -> np.ndarray:
        """``(T, 2)`` driven positions."""
        return np.column_stack([self.trajectory["x"], self.trajectory["y"]])

    def to_json(self) -> dict:
        """The ``prfplan simulate --json`` document (SPEC section 3)."""
        return {
            "status": self.status,
            "trajectory": {k: np.asarray(self.trajectory[k], float).tolist()
                           for k in ("t", "x", "y", "theta", "v", "omega")},
            "events": [e.to_json() for e in self.events],
            "metrics": to_jsonable(self.metrics),
        }


# ============================================================================ planning
@dataclass(frozen=True, eq=False)
class _Path:
    points: np.ndarray  # (P, 2) the path driven: [pose] + segment + curve
    node: tuple[int, int]  # the grid node the plan starts from
    plan_time: float  # profile time (s) from the robot's heading
    profile: object


class _Planner:
    """Plans on the known obstacles; caches plans by (start node, goal node, knowledge)."""

    def __init__(self, scenario, world: DynamicWorld, drive: DiffDrive, options: dict):
        self.scenario = scenario
        self.world = world
        self.drive = drive
        self.options = dict(options)
        self.occupancy = None
        if scenario.map is not None:
            self.occupancy = scenario.occupancy
            if self.occupancy is None:
                from prfplan.world.maps import load_map

                self.occupancy = load_map(scenario.map)
        self._cache: dict = {}
        self._worlds: dict = {}
        self.seconds = 0.0
        self.calls = 0

    def known_scenario(self, known: frozenset, goal):
        from prfplan.world.scenario import Scenario

        obs = [replace(self.world.obstacles[k], hidden=False, appear_at=None, vanish_at=None)
               for k in sorted(known)]
        sc = self.scenario
        return Scenario(name=sc.name, grid=sc.grid, start=goal, goal=goal, robot=sc.robot,
                        obstacles=tuple(obs), map=sc.map, occupancy=self.occupancy)

    def planning_world(self, known: frozenset, goal):
        if known not in self._worlds:
            from prfplan.planner import world_from_scenario

            self._worlds.clear()
            self._worlds[known] = world_from_scenario(self.known_scenario(known, goal))
        return self._worlds[known]

    def curve(self, known: frozenset, node, goal_node):
        """The planner's curve from ``node`` to ``goal_node`` on the known obstacles, or
        ``None`` (plan failed)."""
        key = (node, goal_node, known)
        if key in self._cache:
            return self._cache[key]
        from prfplan.planner import plan

        grid = self.scenario.grid
        start_xy = grid.node_xy(*node)
        goal_xy = grid.node_xy(*goal_node)
        t0 = time.perf_counter()
        result = plan(self.known_scenario(known, goal_xy), start_xy, goal_xy, **self.options)
        self.seconds += time.perf_counter() - t0
        self.calls += 1
        curve = np.asarray(result.curve, float) if result.ok else None
        if len(self._cache) > 256:
            self._cache.clear()
        self._cache[key] = curve
        return curve

    def from_pose(self, known: frozenset, pose, goal_node) -> _Path | None:
        """The fastest path from ``pose`` (x, y, theta) to ``goal_node`` (module doc, 4)."""
        grid = self.scenario.grid
        x, y, th = pose
        p = np.array([x, y], float)
        goal_xy = grid.node_xy(*goal_node)
        pw = self.planning_world(known, goal_xy)
        fault = pw.grid.fault
        gi = (x - grid.origin[0]) / grid.cell
        gj = (y - grid.origin[1]) / grid.cell
        i0, j0 = int(math.floor(gi)), int(math.floor(gj))
        nodes = [(i, j) for i in range(i0 - 1, i0 + 3) for j in range(j0 - 1, j0 + 3)
                 if 0 <= i <= grid.m and 0 <= j <= grid.n and not fault[j, i]]
        nodes.sort(key=lambda n: (math.hypot(grid.node_xy(*n)[0] - x,
                                             grid.node_xy(*n)[1] - y), n))
        robot = self.scenario.robot
        levels = (robot.clearance, robot.radius + 0.5 * robot.margin, robot.radius)
        valid: list[tuple[tuple[int, int], bool]] = []
        for level in levels:
            for n in nodes:
                q = np.asarray(grid.node_xy(*n))
                d = float(np.hypot(*(q - p)))
                if d <= SNAP:
                    valid.append((n, True))
                elif pw.checker.check(np.vstack([p, q]), level).ok:
                    valid.append((n, False))
            if valid:
                break
        if valid and valid[0][1]:
            valid = valid[:1]  # the robot stands on a node: plan from it
        best: _Path | None = None
        tried = 0
        for n, snap in valid:
            if tried >= REPLAN_CANDIDATES:
                break
            curve = self.curve(known, n, goal_node)
            if curve is None:
                continue
            tried += 1
            if snap:
                pts = curve.copy()
                pts[0] = p
            else:
                pts = np.vstack([p, curve])
            if len(pts) < 2 or np.all(np.hypot(*(pts - p).T) <= 1e-9):
                pts = np.vstack([p, p])
            prof = velocity_profile(pts, self.drive, start_heading=th) \
                if np.any(np.hypot(*(pts - p).T) > 1e-9) else None
            total = prof.total_time if prof is not None else 0.0
            if best is None or total < best.plan_time:
                best = _Path(pts, n, total, prof)
        return best


# ============================================================================ the loop
def _remaining_blocked(path: np.ndarray, prog: int, pos, obstacles, required: float):
    """True if the rest of ``path`` (from the robot's position, then path[prog + 1:]) comes
    closer than ``required`` to one of ``obstacles``."""
    from prfplan.curve.collision import GeometryChecker

    rest = np.vstack([np.asarray(pos, float).reshape(1, 2), path[prog + 1:]])
    return not GeometryChecker(obstacles).check(rest, required).ok


def _progress(path: np.ndarray, prog: int, x: float, y: float, window: int = 24) -> int:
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


def simulate(scenario, *, dt: float = 0.02, camera_period: float = 0.1,
             controller: str = "kanayama", t_max: float | None = None, progress=None,
             camera=True, plan_options: dict | None = None,
             controller_options: dict | None = None) -> SimResult:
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
    from prfplan.world.scenario import Scenario, load_scenario

    if isinstance(scenario, (str, Path)):
        scenario = load_scenario(scenario)
    if not isinstance(scenario, Scenario):
        raise InputError(f"scenario: expected a Scenario or a scenario file path, found "
                         f"{type(scenario).__name__}")
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and 0 < dt <= 0.1):
        raise InputError(f"dt: expected a control step in (0, 0.1] s, found {dt!r}")
    if not (isinstance(camera_period, (int, float)) and math.isfinite(camera_period)
            and camera_period > 0):
        raise InputError(f"camera_period: expected a time > 0 (s), found {camera_period!r}")
    if t_max is not None and not (math.isfinite(t_max) and t_max > 0):
        raise InputError(f"t_max: expected a time > 0 (s) or None, found {t_max!r}")
    if camera is True:
        cam = Camera.from_config(scenario.robot.camera)
    elif camera is False or camera is None:
        cam = None
    elif isinstance(camera, Camera):
        cam = camera
    else:
        raise InputError(f"camera: expected True, False or a Camera, found {camera!r}")
    return _Run(scenario, float(dt), camera_period, controller, t_max, progress, cam,
                plan_options or {}, controller_options or {}, wall0).run()


class _Run:
    def __init__(self, scenario, dt, camera_period, controller, t_max, progress, cam,
                 plan_options, controller_options, wall0):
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
        self.planner = _Planner(scenario, self.world, self.drive, plan_options)
        self.knowledge = Knowledge.initial(self.world)
        self.grid = scenario.grid
        self.route = [self.grid.node_of(p, "route") for p in scenario.route]
        self.events: list[SimEvent] = []
        self.plans: list[tuple[float, np.ndarray]] = []
        self.detections: list[tuple] = []
        self.replans = 0
        # per path: (points) ; per row: path id
        self.paths: list[np.ndarray] = []

    # ------------------------------------------------------------------ helpers
    def event(self, t, kind, **data):
        self.events.append(SimEvent(float(t), kind, data))

    def start_path(self, path: _Path, t: float):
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

    def plan_from(self, pose, t, reason, prev=(0.0, 0.0), **data) -> bool:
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

    def default_t_max(self, first: _Path) -> float:
        total = first.plan_time
        known = self.knowledge.known
        for a, b in zip(self.route[1:-1], self.route[2:], strict=False):
            curve = self.planner.curve(known, a, b)
            if curve is not None and len(curve) > 1:
                total += velocity_profile(curve, self.drive).total_time
        return 5.0 * total + 30.0

    # ------------------------------------------------------------------ main loop
    def run(self) -> SimResult:
        x0, y0 = self.grid.node_xy(*self.route[0])
        self.leg = 1
        # initial heading: along the first path (the robot starts aligned with it)
        first = self.planner.from_pose(self.knowledge.known, (x0, y0, 0.0), self.route[1])
        rows = {k: [] for k in _TRAJ_KEYS[:6]}
        if first is None:
            self.event(0.0, "no_path", goal=list(self.grid.node_xy(*self.route[1])),
                       reason="start", x=x0, y=y0, theta=0.0)
            return self.finish("no_path", rows, [], 0.0)
        d = np.diff(first.points, axis=0)
        moving = np.flatnonzero(np.hypot(d[:, 0], d[:, 1]) > 1e-12)
        th0 = float(math.atan2(d[moving[0], 1], d[moving[0], 0])) if len(moving) else 0.0
        first = self.planner.from_pose(self.knowledge.known, (x0, y0, th0), self.route[1])
        t_max = self.t_max if self.t_max is not None else self.default_t_max(first)
        self.start_path(first, 0.0)

        x, y, th = x0, y0, th0
        dt = self.dt
        drive = self.drive
        clearance = self.robot.clearance
        world = self.world
        n_max = int(math.ceil(t_max / dt)) + 1
        rt, rx, ry, rth, rv, rw = (rows[k] for k in ("t", "x", "y", "theta", "v", "omega"))
        row_path: list[int] = []
        mode = "track"  # track | brake
        pending: dict = {}
        prev = (0.0, 0.0)
        status = "timeout"
        checked = 0  # rows already collision-checked
        t_cam_prev = 0.0
        min_gap = math.inf
        cam_every = self.cam_every
        for i in range(n_max):
            t = i * dt
            if world.is_dynamic:
                # Nothing appears on top of the robot or closer than it can stop after the
                # next camera frame: such an appearance waits until the robot is clear.
                speed = abs(prev[0])
                reach = (clearance + speed * (cam_every + 1) * dt
                         + speed * speed / (2.0 * drive.a_max))
                world.defer_appearances(t - dt, t, (x, y), reach)
            # ---------------------------------------------------------- sensing
            if i % cam_every == 0:
                for ev in world.events_between(t_cam_prev, t) if i else ():
                    self.event(ev.t, ev.kind, obstacle=ev.obstacle)
                if mode == "track" and self.ctrl is not None:
                    # follow the robot along its path every frame, so that "the rest of the
                    # path" below never includes what it has already driven
                    self.prog = _progress(self.path, self.prog, x, y)
                if self.cam is not None:
                    obs = observe(self.cam, (x, y, th), world, t)
                    self.knowledge, detected, forgotten = self.knowledge.update(obs)
                    for k in sorted(forgotten):
                        self.event(t, "forgotten", obstacle=k)
                    if detected:
                        new = []
                        for k in sorted(detected):
                            hx, hy = obs.hit_point(k)
                            self.detections.append((t, k, hx, hy))
                            self.event(t, "detected", obstacle=k, x=hx, y=hy)
                            new.append(k)
                        if mode == "track" and self.ctrl is not None:
                            shapes = [world.obstacles[k] for k in new]
                            if _remaining_blocked(self.path, self.prog, (x, y), shapes,
                                                  clearance):
                                mode = "brake"
                                pending = {"obstacles": new}
                        elif mode == "brake":
                            pending["obstacles"] = pending.get("obstacles", []) + new
                t_cam_prev = t
                if self.progress is not None:
                    self.progress(t, t_max)
            # ---------------------------------------------------------- command
            v = w = 0.0
            finished = False
            for _ in range(4):  # at most a few hand-overs (leg done -> next leg) per step
                if mode == "brake":
                    if prev != (0.0, 0.0):  # brake within the wheel limits, then replan
                        v, w = drive.accel_limit(0.0, 0.0, prev[0], prev[1], dt)
                        break
                    mode = "track"
                    if not self.plan_from((x, y, th), t, "blocked", prev, **pending):
                        status, finished = "no_path", True
                        break
                    pending = {}
                    continue
                if self.ctrl is None:  # degenerate path: already at the leg's goal
                    done, reached = True, True
                else:
                    v, w = self.ctrl.command((x, y, th), t - self.t_ref0)
                    done, reached = self.ctrl.done, self.ctrl.reached
                if not done:
                    break
                v, w = 0.0, 0.0
                if reached:
                    wx, wy = self.grid.node_xy(*self.route[self.leg])
                    self.event(t, "waypoint", index=self.leg, x=wx, y=wy)
                    if self.leg == len(self.route) - 1:
                        self.event(t, "reached", x=x, y=y)
                        status, finished = "reached", True
                        break
                    self.leg += 1
                    if not self.plan_from((x, y, th), t, "leg", prev):
                        status, finished = "no_path", True
                        break
                else:  # the controller gave up (settled off the path): replan from here
                    if not self.plan_from((x, y, th), t, "tracking", prev):
                        status, finished = "no_path", True
                        break
            rt.append(t)
            rx.append(x)
            ry.append(y)
            rth.append(th)
            rv.append(v)
            rw.append(w)
            row_path.append(len(self.paths) - 1)
            prev = (v, w)
            # ---------------------------------------------------------- collision check
            if finished or i % cam_every == cam_every - 1 or i == n_max - 1:
                hit, gap = self.check(rows, checked)
                min_gap = min(min_gap, gap)
                if hit is not None:
                    k, ob = hit
                    del rt[k + 1:], rx[k + 1:], ry[k + 1:], rth[k + 1:], rv[k + 1:], rw[k + 1:]
                    del row_path[k + 1:]
                    self.event(rt[k], "collision", obstacle=ob, x=rx[k], y=ry[k])
                    status = "collision"
                    break
                checked = len(rt)
            if finished:
                break
            x, y, th = _scalar_step(x, y, th, v, w, dt)
        else:
            self.event(rt[-1] if rt else 0.0, "timeout", t_max=t_max)
        return self.finish(status, rows, row_path, min_gap)

    def check(self, rows, start: int):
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

    def finish(self, status, rows, row_path, min_gap) -> SimResult:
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
