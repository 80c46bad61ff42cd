"""Planning from where the robot stands, on what it knows (the simulator's step 4).

:class:`KnownWorldPlanner` plans with :func:`prfplan.planner.plan` on the *known*
obstacles only (a scenario copy whose obstacles are the known ones, untimed and not
hidden) and caches the plans by (start node, goal node, knowledge).
:meth:`KnownWorldPlanner.from_pose` replans from an arbitrary pose: the planner works on
grid nodes, so the robot picks among the free nodes around it (up to two cells away) those
reachable by a straight segment that is collision-free against the known geometry
(clearance ``radius + margin``, relaxed to ``radius + margin/2`` and then ``radius`` when
the robot already stands closer than that), plans from up to :data:`REPLAN_CANDIDATES` of
them (the nearest first) and keeps the one whose whole path ``[pose] + segment + curve`` is
fastest under the velocity profile (including the initial turn in place from the robot's
heading).  A node within :data:`SNAP` m of the robot is used directly (the curve's first
point is moved onto the robot).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from prfplan.planner import PAPER_PIPELINE, PlanOptions, plan, plan_world, world_from_scenario
from prfplan.robot.model import DiffDrive
from prfplan.sim.world import DynamicWorld
from prfplan.trajectory.profile import Profile, velocity_profile
from prfplan.world.maps import load_map
from prfplan.world.scenario import Scenario

__all__ = ["REPLAN_CANDIDATES", "SNAP", "WORLDS_KEPT", "KnownWorldPlanner", "PlannedPath"]

#: how many nearby nodes a replan from an off-node pose plans from (the nearest first)
REPLAN_CANDIDATES = 3
#: a node closer than this (m) to the robot is used as the plan start without a segment
SNAP = 0.05
#: planning worlds kept (by knowledge and extra shapes), the least recently used dropped
WORLDS_KEPT = 4

Node = tuple[int, int]
_OPTION_FIELDS = frozenset(f.name for f in fields(PlanOptions))


@dataclass(frozen=True, eq=False)
class PlannedPath:
    """A path to drive: ``points`` (P, 2) ``[pose] + segment + curve``, the grid ``node``
    the plan starts from, its profile time ``plan_time`` (s, from the robot's heading) and
    the ``profile`` (``None`` when the robot already stands at the goal)."""

    points: np.ndarray
    node: Node
    plan_time: float
    profile: Profile | None
    #: planned from the pose with its heading: whether the curve leaves tangent to it
    #: (None: planned from a node, :meth:`KnownWorldPlanner.from_pose` without heading)
    heading_met: bool | None = None


class KnownWorldPlanner:
    """Plans on the known obstacles; caches plans by (start node, goal node, knowledge).

    ``seconds`` and ``calls`` count the planner's wall-clock time and invocations."""

    def __init__(self, scenario: Scenario, world: DynamicWorld, drive: DiffDrive,
                 options: dict[str, Any]) -> None:
        self.scenario = scenario
        self.world = world
        self.drive = drive
        # replans use the paper's pipeline unless the options say otherwise (fast, and the
        # PRF-vs-Bug2 comparisons are the paper's)
        self.options = {**PAPER_PIPELINE, **options}
        self.occupancy = None
        if scenario.map is not None:
            self.occupancy = scenario.occupancy
            if self.occupancy is None:
                self.occupancy = load_map(scenario.map)
        #: the options as :class:`PlanOptions` when they are only those (then a plan reuses
        #: the planning world, as :func:`plan` would build it); None: through :func:`plan`
        self._options = PlanOptions(**self.options) if set(self.options) <= _OPTION_FIELDS \
            else None
        self._cache: dict[tuple, Any] = {}  # curves by node, paths by pose
        self._worlds: dict[tuple[frozenset[int], tuple], Any] = {}
        self.seconds = 0.0
        self.calls = 0

    def known_scenario(self, known: frozenset[int], goal: tuple[float, float],
                       extra: tuple = ()) -> Scenario:
        """The scenario with only the ``known`` obstacles (untimed, not hidden, where they
        are at ``t = 0``) and the static shapes ``extra``."""
        obs = [replace(self.world.obstacles[k], hidden=False, appear_at=None, vanish_at=None,
                       motion=None) for k in sorted(known)]
        obs += [replace(o, hidden=False, appear_at=None, vanish_at=None, motion=None)
                for o in extra]
        sc = self.scenario
        return Scenario(name=sc.name, grid=sc.grid, start=goal, goal=goal, robot=sc.robot,
                        obstacles=tuple(obs), map=sc.map, occupancy=self.occupancy)

    def planning_world(self, known: frozenset[int], goal: tuple[float, float],
                       extra: tuple = ()) -> Any:
        """The planner's world of :meth:`known_scenario` (the last :data:`WORLDS_KEPT`
        are kept: a decision weighs the known world and one with a mover's course)."""
        key = (known, extra)
        pw = self._worlds.pop(key, None)
        if pw is None:
            pw = world_from_scenario(self.known_scenario(known, goal, extra))
            while len(self._worlds) >= WORLDS_KEPT:
                del self._worlds[next(iter(self._worlds))]  # the least recently used
        self._worlds[key] = pw
        return pw

    def curve(self, known: frozenset[int], node: Node, goal_node: Node,
              extra: tuple = ()) -> np.ndarray | None:
        """The planner's curve from ``node`` to ``goal_node`` on the known obstacles (and
        the static shapes ``extra``), or ``None`` (plan failed)."""
        key = (node, goal_node, known, extra)
        if key in self._cache:
            return self._cache[key]
        grid = self.scenario.grid
        start_xy = grid.node_xy(*node)
        goal_xy = grid.node_xy(*goal_node)
        t0 = time.perf_counter()
        if self._options is None:  # options plan() alone reads (or refuses)
            result = plan(self.known_scenario(known, goal_xy, extra), start_xy, goal_xy,
                          **self.options)
        else:  # the same call on the planning world already built (no second grid)
            pw = self.planning_world(known, goal_xy, extra)
            result = plan_world(replace(pw, route=(start_xy, goal_xy), start_heading=None,
                                        goal_heading=None), self._options, t0)
        self.seconds += time.perf_counter() - t0
        self.calls += 1
        curve = np.asarray(result.curve, float) if result.ok else None
        if len(self._cache) > 256:
            self._cache.clear()
        self._cache[key] = curve
        return curve

    def from_pose(self, known: frozenset[int], pose: tuple[float, float, float],
                  goal_node: Node, extra: tuple = (),
                  candidates: int = REPLAN_CANDIDATES,
                  heading: bool = False) -> PlannedPath | None:
        """The fastest path from ``pose`` (x, y, theta) to ``goal_node`` (module doc),
        also avoiding the static shapes ``extra`` (e.g. a moving obstacle's course),
        planned from up to ``candidates`` nearby nodes.

        With ``heading`` (a replan, SPEC section 7) the planner first plans from the pose
        itself with ``start_heading`` = the robot's heading, so that the curve leaves
        tangent to it (``heading_met`` says whether it could; the curve starts at the
        pose either way); only when that plan fails are the nodes around tried."""
        x, y, th = pose
        p = np.array([x, y], float)
        if heading and self._options is not None:
            path = self._from_pose_heading(known, pose, goal_node, extra)
            if path is not None:
                return path
        pw = self.planning_world(known, self.scenario.grid.node_xy(*goal_node), extra)
        starts = self._start_nodes(pw, self._nearby_nodes(pw.grid.fault, x, y), p)
        return self._fastest(known, starts, p, th, goal_node, extra, candidates)

    def _from_pose_heading(self, known: frozenset[int], pose: tuple[float, float, float],
                           goal_node: Node, extra: tuple) -> PlannedPath | None:
        """The planner's curve from the pose (x, y) leaving along its heading, or None."""
        x, y, th = (float(v) for v in pose)
        key = ((x, y, th), goal_node, known, extra)
        if key in self._cache:
            cached = self._cache[key]
            return cached if isinstance(cached, PlannedPath) or cached is None else None
        grid = self.scenario.grid
        (x0, y0), c = grid.origin, grid.cell
        if not (x0 <= x <= x0 + grid.m * c and y0 <= y <= y0 + grid.n * c):
            return None  # just past the border (an overshoot): the nodes around it
        goal_xy = grid.node_xy(*goal_node)
        t0 = time.perf_counter()
        pw = self.planning_world(known, goal_xy, extra)
        assert self._options is not None
        result = plan_world(replace(pw, route=((x, y), goal_xy), start_heading=th,
                                    goal_heading=None), self._options, t0)
        self.seconds += time.perf_counter() - t0
        self.calls += 1
        path = None
        if result.ok and len(result.curve) > 1:
            pts = np.asarray(result.curve, float).copy()
            pts[0] = (x, y)
            nx, ny = result.metrics.start_node or (x, y)
            node = (int(round((nx - grid.origin[0]) / grid.cell)),
                    int(round((ny - grid.origin[1]) / grid.cell)))
            prof = velocity_profile(pts, self.drive, start_heading=th)
            path = PlannedPath(pts, node, prof.total_time, prof,
                               bool(result.metrics.heading_met))
        if len(self._cache) > 256:
            self._cache.clear()
        self._cache[key] = path
        return path

    def _nearby_nodes(self, fault: np.ndarray, x: float, y: float) -> list[Node]:
        """Free grid nodes up to two cells around ``(x, y)``, the nearest first."""
        grid = self.scenario.grid
        gi = (x - grid.origin[0]) / grid.cell
        gj = (y - grid.origin[1]) / grid.cell
        i0, j0 = int(math.floor(gi)), int(math.floor(gj))
        nodes = [(i, j) for i in range(i0 - 1, i0 + 3) for j in range(j0 - 1, j0 + 3)
                 if 0 <= i <= grid.m and 0 <= j <= grid.n and not fault[j, i]]
        nodes.sort(key=lambda n: (math.hypot(grid.node_xy(*n)[0] - x,
                                             grid.node_xy(*n)[1] - y), n))
        return nodes

    def _start_nodes(self, pw: Any, nodes: list[Node],
                     p: np.ndarray) -> Iterator[tuple[Node, bool]]:
        """``(node, snap)`` of the nodes the robot can drive to straight (at the strictest
        clearance level that admits one), nearest first; only the snapped node when it
        stands on one.  Lazy: a plan needs only the first few."""
        grid = self.scenario.grid
        robot = self.scenario.robot
        levels = (robot.clearance, robot.radius + 0.5 * robot.margin, robot.radius)
        for level in levels:
            found = False
            for n in nodes:
                q = np.asarray(grid.node_xy(*n))
                d = float(np.hypot(*(q - p)))
                if d <= SNAP:
                    if not found:  # the robot stands on a node: plan from it
                        yield n, True
                        return
                    yield n, True
                elif pw.checker.check(np.vstack([p, q]), level).ok:
                    found = True
                    yield n, False
            if found:
                return

    def _fastest(self, known: frozenset[int], starts: Iterable[tuple[Node, bool]],
                 p: np.ndarray,
                 th: float, goal_node: Node, extra: tuple = (),
                 candidates: int = REPLAN_CANDIDATES) -> PlannedPath | None:
        best: PlannedPath | None = None
        tried = 0
        for n, snap in starts:
            if tried >= candidates:
                break
            curve = self.curve(known, n, goal_node, extra)
            if curve is None:
                continue
            tried += 1
            path = self._path_via(curve, n, snap, p, th)
            if best is None or path.plan_time < best.plan_time:
                best = path
        return best

    def _path_via(self, curve: np.ndarray, node: Node, snap: bool, p: np.ndarray,
                  th: float) -> PlannedPath:
        """``[p] + curve`` (or the curve moved onto ``p`` when snapped) and its profile."""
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
        return PlannedPath(pts, node, total, prof)
