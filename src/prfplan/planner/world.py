"""What one planning call works on: :class:`PlanningWorld` and how sources resolve to it.

A source is a :class:`~prfplan.world.scenario.Scenario`, a :class:`~prfplan.grid.Grid`,
or a path to a scenario YAML or a map file (ROS map_server YAML, MovingAI ``.map``,
image).  The world carries the grid with its fault nodes (OB-PRF), an independent
collision checker of the true geometry and the required clearance (m).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from prfplan.curve.collision import Checker, CombinedChecker, GeometryChecker
from prfplan.curve.occupancy import OccupancyChecker
from prfplan.errors import InputError
from prfplan.grid.cache import GRID_CACHE
from prfplan.grid.inflate import grid_from_occupancy_map, inflate
from prfplan.grid.lattice import Grid
from prfplan.grid.obprf import grid_from_obstacles, grid_from_scenario
from prfplan.world.maps import OccupancyMap, is_map_path, load_map
from prfplan.world.obstacles import Circle, Polygon, Rectangle
from prfplan.world.scenario import Robot, Scenario, load_scenario

Point = tuple[float, float]
Source = Scenario | Grid | OccupancyMap | str | Path

__all__ = [
    "PlanningWorld",
    "Point",
    "Source",
    "is_map_path",
    "resolve_world",
    "world_from_grid",
    "world_from_map_scenario",
    "world_from_scenario",
]


@dataclass(frozen=True, eq=False)
class PlanningWorld:
    """What one planning call works on: the grid with its faults, an independent
    collision ``checker`` of the geometry, the ``required`` clearance (m) and the
    ``route`` (world points visited, m)."""

    grid: Grid
    checker: Checker
    required: float
    route: tuple[Point, ...]
    name: str = ""
    robot: Robot | None = None  # a point robot when None
    occupancy_only: bool = False  # the geometry is exactly grid.occupied's blocked squares
    start_heading: float | None = None  # rad: the curve's tangent asked at route[0]
    goal_heading: float | None = None  # rad: the curve's tangent asked at route[-1]

    @property
    def robot_radius(self) -> float:
        """Radius (m) of the robot's circle: the robot's own, else the required clearance
        (a grid whose cells were grown beforehand; 0 for a point robot)."""
        return float(self.robot.radius) if self.robot is not None else float(self.required)

    def gap(self, centre_clearance: float) -> float:
        """``min_clearance`` (m) from a certified distance of the robot's centre path: the
        gap between the robot's circle and the obstacles (negative: they overlap), the
        same quantity as the simulator's ``min_clearance``."""
        return float(centre_clearance) - self.robot_radius

    def verdict(self, points: np.ndarray, deviation: float) -> tuple[bool, float]:
        """``(ok, certified clearance m)`` of the polyline ``points`` at the required
        clearance, the curve straying at most ``deviation`` (m) from it."""
        return self.checker.verdict(points, self.required, deviation)

    def collides_at(self, points: np.ndarray) -> bool:
        """True if one of ``points`` itself is in collision at the required clearance."""
        return self.checker.collides_at(points, self.required)

    def node_point(self, node: tuple[int, int]) -> Point:
        """World position (m) of grid node ``(i, j)`` (the floats of ``Grid.node_xy``:
        ``origin + (i, j) * cell`` in float64)."""
        grid = self.grid
        return (grid.origin[0] + float(node[0]) * grid.cell,
                grid.origin[1] + float(node[1]) * grid.cell)


def _fault_squares_grid(grid: Grid) -> Grid:
    """The grid whose occupied cells are its fault nodes (geometry of a bare fault grid)."""
    return Grid(grid.m, grid.n, grid.cell, grid.origin, grid.fault, grid.blocked_right,
                grid.blocked_up, grid.fault, 0.0)


def world_from_grid(grid: Grid, route: Sequence[Point], robot: Robot | None = None,
                    name: str = "") -> PlanningWorld:
    """A grid source: occupied cells (or, without them, fault nodes) are the geometry.

    ``robot`` (a :class:`~prfplan.world.scenario.Robot`) grows the occupied cells by its
    radius + margin when the grid was not grown already (``grid.clearance == 0``).  The
    planning grid and its checker are built once per grid content and robot clearance
    (:data:`prfplan.grid.cache.GRID_CACHE`) and shared by later calls.
    """
    route = tuple(route)
    clearance = 0.0
    if grid.occupied is not None and robot is not None and robot.clearance > 0 \
            and grid.clearance == 0:
        clearance = float(robot.clearance)
    planning, checker, required = GRID_CACHE.get(grid, ("world", clearance),
                                                 lambda: _grid_geometry(grid, clearance))
    return PlanningWorld(planning, checker, required, route, name, robot, True)


def _grid_geometry(grid: Grid, clearance: float) -> tuple[Grid, Checker, float]:
    """``(planning grid, checker, required clearance m)`` of a grid source, the occupied
    cells grown by ``clearance`` (m) when it is positive."""
    if grid.occupied is None:
        bare = _fault_squares_grid(grid)
        return bare, GeometryChecker([bare]), 0.0
    if clearance > 0:
        grown = _grown(grid, clearance)
        return grown, OccupancyChecker(grown), clearance
    return grid, OccupancyChecker(grid), grid.clearance


def _grown(grid: Grid, clearance: float) -> Grid:
    """``grid`` with its occupied squares grown by ``clearance`` (m) into fault nodes."""
    fault = grid.fault | inflate(grid.occupied, grid.cell, clearance)
    return Grid(grid.m, grid.n, grid.cell, grid.origin, fault, grid.blocked_right,
                grid.blocked_up, grid.occupied, clearance)


def world_from_scenario(scenario: Scenario) -> PlanningWorld:
    """A scenario source: OB-PRF of its known obstacles at t = 0 (hidden ones are unknown)."""
    known = scenario.obstacles_at(0.0, include_hidden=False)
    if scenario.map is not None:
        return world_from_map_scenario(scenario, known)
    grid = grid_from_scenario(scenario)
    return PlanningWorld(grid, GeometryChecker(known), scenario.robot.clearance,
                         scenario.route, scenario.name, scenario.robot, False,
                         *_scenario_headings(scenario))


def _scenario_headings(scenario: Scenario) -> tuple[float | None, float | None]:
    """The scenario's ``(start_heading, goal_heading)`` (rad or None)."""
    return scenario.start_heading, scenario.goal_heading


def world_from_map_scenario(scenario: Scenario,
                            known: Sequence[Circle | Rectangle | Polygon]) -> PlanningWorld:
    """A scenario on an occupancy map: the map's blocked cells grown by the robot's
    radius + margin, plus the scenario's known obstacles (OB-PRF) on the same grid."""
    omap = scenario.occupancy if scenario.occupancy is not None else load_map(scenario.map)
    clearance = scenario.robot.clearance
    grid = grid_from_occupancy_map(omap)
    grid = _grown(grid, clearance) if clearance > 0 else grid
    checker: Checker = OccupancyChecker(grid)
    if known:
        grid = grid_from_obstacles(grid, known, clearance)
        checker = CombinedChecker((checker, GeometryChecker(known)))
    return PlanningWorld(grid, checker, clearance, scenario.route, scenario.name,
                         scenario.robot, not known, *_scenario_headings(scenario))


def _as_point(value: object, name: str) -> Point:
    if type(value) is tuple and len(value) == 2 and type(value[0]) is float \
            and type(value[1]) is float and math.isfinite(value[0]) \
            and math.isfinite(value[1]):  # already a point: the tuple itself
        return value
    if isinstance(value, (tuple, list)) and len(value) == 2 \
            and all(isinstance(v, (float, int)) and not isinstance(v, bool)
                    for v in value):  # the common case (numpy floats too), no numpy
        x, y = float(value[0]), float(value[1])
        if math.isfinite(x) and math.isfinite(y):
            return x, y
    p = np.asarray(value, dtype=float).reshape(-1)
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise InputError(f"{name}: expected two finite numbers [x, y] (m), found {value!r}")
    return float(p[0]), float(p[1])


def _heading(value: object, name: str) -> float | None:
    """``value`` as a finite angle (rad) or None; :class:`InputError` otherwise."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) \
            or not np.isfinite(float(value)):
        raise InputError(f"{name}: expected a finite angle (rad) or None, found {value!r}")
    return float(value)


def _with_headings(world: PlanningWorld, start_heading: object,
                   goal_heading: object) -> PlanningWorld:
    """``world`` with the given headings (rad) replacing its own; None keeps them."""
    if start_heading is None and goal_heading is None:
        return world
    start_h, goal_h = _heading(start_heading, "start_heading"), _heading(goal_heading,
                                                                         "goal_heading")
    if start_h is None and goal_h is None:
        return world
    return replace(world, start_heading=start_h if start_h is not None else world.start_heading,
                   goal_heading=goal_h if goal_h is not None else world.goal_heading)


def _load_source(source: str | Path) -> Scenario | Grid:
    path = Path(source)
    if is_map_path(path):
        return grid_from_occupancy_map(load_map(path))
    return load_scenario(path)


def resolve_world(source: Source, start: object = None, goal: object = None,
                  robot: Robot | None = None, start_heading: float | None = None,
                  goal_heading: float | None = None) -> PlanningWorld:
    """Turn a scenario / Grid / map or scenario path plus start, goal into a PlanningWorld.

    A map file (ROS map_server YAML, MovingAI ``.map``, image) or an
    :class:`~prfplan.world.maps.OccupancyMap` (what :func:`prfplan.load_map` returns) plans
    for ``robot`` (a point robot when None) between ``start`` and ``goal`` (world points in
    the grid, m).  ``start_heading`` / ``goal_heading`` (rad or None) override a scenario's
    headings.
    """
    if isinstance(source, (str, Path)):
        source = _load_source(source)
    if isinstance(source, OccupancyMap):  # what prfplan.load_map returns
        source = grid_from_occupancy_map(source)
    if isinstance(source, Scenario):
        world = world_from_scenario(source)
        if start is not None or goal is not None:
            if start is None or goal is None:
                raise InputError("start/goal: expected both or neither, found only one")
            world = replace(world, route=(_as_point(start, "start"), _as_point(goal, "goal")),
                            start_heading=None, goal_heading=None)
        return _with_headings(world, start_heading, goal_heading)
    if isinstance(source, Grid):
        if start is None or goal is None:
            raise InputError("start/goal: expected two points [x, y] (m) for a Grid or map "
                             f"source, found start={start!r}, goal={goal!r}")
        route = (_as_point(start, "start"), _as_point(goal, "goal"))
        return _with_headings(world_from_grid(source, route, robot), start_heading,
                              goal_heading)
    raise InputError(
        "source: expected a Scenario, a Grid, an OccupancyMap (prfplan.load_map), or a "
        "scenario or map file path, "
        f"found {type(source).__name__}"
    )
