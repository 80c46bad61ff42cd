"""The scenario as frozen dataclasses: grid, robot (camera), mission, and the whole scenario.

Constructors validate their arguments and raise :class:`prfplan.errors.InputError`; the file
format and its one-line ``ConfigError`` messages live in :mod:`prfplan.world.scenario.schema`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from prfplan.errors import InputError, finite_number, finite_point
from prfplan.world.maps import OccupancyMap
from prfplan.world.obstacles import Obstacle, select_obstacles

#: how far (m) a start, goal or waypoint may sit from its grid node, and how far
#: ``size / cell`` may be from an integer
NODE_TOLERANCE = 1e-9

Point = tuple[float, float]


@dataclass(frozen=True)
class GridSpec:
    """The grid box: node (0, 0) at ``origin`` (m), extent ``size`` (m), spacing ``cell`` (m).

    ``size`` must be a whole number of cells in each direction: ``m = size[0] / cell`` and
    ``n = size[1] / cell``.  Node ``(i, j)`` is at ``origin + (i * cell, j * cell)``.
    """

    origin: Point
    size: Point
    cell: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "origin", finite_point(self.origin, "origin"))
        size = finite_point(self.size, "size")
        if not (size[0] > 0 and size[1] > 0):
            raise InputError(f"size: expected two numbers > 0 (m), found {list(size)}")
        object.__setattr__(self, "size", size)
        cell = finite_number(self.cell, "cell", minimum=0.0)
        object.__setattr__(self, "cell", cell)
        for axis, s in zip("xy", size, strict=True):
            k = s / cell
            if abs(k - round(k)) > NODE_TOLERANCE or round(k) < 1:
                raise InputError(
                    f"size: expected size {axis} a whole number (>= 1) of cells of {cell:g} m, "
                    f"found {s:g} / {cell:g} = {k:.12g}"
                )

    @classmethod
    def from_segments(cls, m: int, n: int, cell: float = 1.0, origin=(0.0, 0.0)) -> GridSpec:
        """The spec of an ``m`` x ``n``-segment grid."""
        return cls(origin, (m * float(cell), n * float(cell)), cell)

    @property
    def m(self) -> int:
        """Number of x-segments (columns of nodes minus one)."""
        return int(round(self.size[0] / self.cell))

    @property
    def n(self) -> int:
        """Number of y-segments (rows of nodes minus one)."""
        return int(round(self.size[1] / self.cell))

    @property
    def shape(self) -> tuple[int, int]:
        """Node-array shape ``(n + 1, m + 1)`` (rows = y, cols = x)."""
        return (self.n + 1, self.m + 1)

    def node_xy(self, i: int, j: int) -> Point:
        """World position (m) of node ``(i, j)``."""
        return (self.origin[0] + i * self.cell, self.origin[1] + j * self.cell)

    def node_of(self, point, name: str = "point") -> tuple[int, int]:
        """The node ``(i, j)`` at ``point`` (within 1e-9 m); :class:`InputError` otherwise."""
        x, y = finite_point(point, name)
        ij = []
        for v, o, top in ((x, self.origin[0], self.m), (y, self.origin[1], self.n)):
            k = round((v - o) / self.cell)
            if abs(o + k * self.cell - v) > NODE_TOLERANCE or not 0 <= k <= top:
                raise InputError(f"{name}: expected a point that must lie on a node (within 1e-9) "
                                 f"of the grid, {self.node_rule()}, found {[x, y]}")
            ij.append(int(k))
        return (ij[0], ij[1])

    def inside(self, point, name: str = "point") -> Point:
        """``point`` (m) as a tuple when it lies inside the grid box (within 1e-9 m);
        :class:`InputError` otherwise."""
        x, y = finite_point(point, name)
        (x0, y0), (sx, sy) = self.origin, self.size
        if not (x0 - NODE_TOLERANCE <= x <= x0 + sx + NODE_TOLERANCE
                and y0 - NODE_TOLERANCE <= y <= y0 + sy + NODE_TOLERANCE):
            raise InputError(f"{name}: expected a point inside the grid, {self.box_rule()}, "
                             f"found {[x, y]}")
        return (x, y)

    def nearest_node(self, point, name: str = "point") -> tuple[int, int]:
        """The node ``(i, j)`` nearest to ``point`` (m) inside the grid."""
        x, y = self.inside(point, name)
        i = min(max(round((x - self.origin[0]) / self.cell), 0), self.m)
        j = min(max(round((y - self.origin[1]) / self.cell), 0), self.n)
        return (int(i), int(j))

    def box_rule(self) -> str:
        """Human description of the grid box (for error messages)."""
        (x0, y0), (sx, sy) = self.origin, self.size
        return f"x in [{x0:g}, {x0 + sx:g}], y in [{y0:g}, {y0 + sy:g}]"

    def node_rule(self) -> str:
        """Human description of where nodes are (for error messages)."""
        (x0, y0), c = self.origin, self.cell
        return (f"x = {x0:g} + i*{c:g} in [{x0:g}, {x0 + self.size[0]:g}], "
                f"y = {y0:g} + j*{c:g} in [{y0:g}, {y0 + self.size[1]:g}]")


@dataclass(frozen=True)
class Camera:
    """Forward camera: field of view ``fov_deg`` in (0, 360] degrees and ``range`` > 0 m."""

    fov_deg: float = 60.0
    range: float = 2.0

    def __post_init__(self):
        object.__setattr__(self, "fov_deg",
                           finite_number(self.fov_deg, "fov_deg", minimum=0.0, maximum=360.0))
        object.__setattr__(self, "range", finite_number(self.range, "range", minimum=0.0))

    @property
    def fov(self) -> float:
        """Field of view in radians."""
        return math.radians(self.fov_deg)


@dataclass(frozen=True)
class Lidar:
    """A 2D scanning range finder (SPEC section 7): ``range`` > 0 m, ``beams`` >= 1 spread
    over ``fov_deg`` in (0, 360] degrees centred on the heading, a scan every
    ``1 / rate_hz`` s, Gaussian range noise ``noise_std`` >= 0 m and a probability
    ``dropout`` in [0, 1) that a beam returns nothing (both drawn from the scenario's
    ``seed``)."""

    range: float = 4.0
    beams: int = 360
    fov_deg: float = 360.0
    rate_hz: float = 10.0
    noise_std: float = 0.0
    dropout: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "range", finite_number(self.range, "range", minimum=0.0))
        if isinstance(self.beams, bool) or not isinstance(self.beams, int) or self.beams < 1:
            raise InputError(f"beams: expected an integer >= 1, found {self.beams!r}")
        object.__setattr__(self, "fov_deg",
                           finite_number(self.fov_deg, "fov_deg", minimum=0.0, maximum=360.0))
        object.__setattr__(self, "rate_hz", finite_number(self.rate_hz, "rate_hz", minimum=0.0))
        object.__setattr__(self, "noise_std", finite_number(self.noise_std, "noise_std",
                                                            minimum=0.0, open_min=False))
        object.__setattr__(self, "dropout", finite_number(self.dropout, "dropout", minimum=0.0,
                                                          open_min=False, maximum=0.999))

    @property
    def period(self) -> float:
        """Time between scans (s)."""
        return 1.0 / self.rate_hz


@dataclass(frozen=True)
class Robot:
    """A differential-drive robot.  Lengths in m, wheel speed rad/s, acceleration rad/s^2."""

    radius: float = 0.15
    margin: float = 0.05
    track: float = 0.30
    wheel_radius: float = 0.05
    max_wheel_speed: float = 10.0
    max_wheel_accel: float = 20.0
    camera: Camera | None = field(default_factory=Camera)
    lidar: Lidar | None = None
    stop_within_sensing: bool = False

    def __post_init__(self):
        for name in ("radius", "margin"):
            object.__setattr__(self, name, finite_number(getattr(self, name), name, minimum=0.0,
                                                   open_min=False))
        for name in ("track", "wheel_radius", "max_wheel_speed", "max_wheel_accel"):
            object.__setattr__(self, name, finite_number(getattr(self, name), name, minimum=0.0))
        if self.camera is not None and not isinstance(self.camera, Camera):
            raise InputError(f"camera: expected a Camera or None, found {self.camera!r}")
        if self.lidar is not None and not isinstance(self.lidar, Lidar):
            raise InputError(f"lidar: expected a Lidar or None, found {self.lidar!r}")
        if not isinstance(self.stop_within_sensing, bool):
            raise InputError(f"stop_within_sensing: expected true or false, found "
                             f"{self.stop_within_sensing!r}")

    @classmethod
    def point(cls) -> Robot:
        """A point robot (radius 0, margin 0) with the default drive."""
        return cls(radius=0.0, margin=0.0)

    @property
    def clearance(self) -> float:
        """Required clearance from obstacles: ``radius + margin`` (m)."""
        return self.radius + self.margin

    @property
    def max_speed(self) -> float:
        """Top forward speed (m/s): ``wheel_radius * max_wheel_speed``."""
        return self.wheel_radius * self.max_wheel_speed

    @property
    def max_accel(self) -> float:
        """Top forward acceleration (m/s^2): ``wheel_radius * max_wheel_accel``."""
        return self.wheel_radius * self.max_wheel_accel


@dataclass(frozen=True)
class Mission:
    """Waypoints (>= 2, on grid nodes) visited in order; the whole tour ``repeat`` times."""

    waypoints: tuple[Point, ...]
    repeat: int = 1

    def __post_init__(self):
        try:
            wps = tuple(finite_point(p, f"waypoints[{k}]") for k, p in enumerate(self.waypoints))
        except TypeError:
            raise InputError(f"waypoints: expected a list of points, found {self.waypoints!r}") \
                from None
        if len(wps) < 2:
            raise InputError(f"waypoints: expected at least 2 points, found {len(wps)}")
        for k in range(1, len(wps)):
            if wps[k] == wps[k - 1]:
                raise InputError(f"waypoints[{k}]: expected a point different from the previous "
                                 f"waypoint, found {list(wps[k])}")
        object.__setattr__(self, "waypoints", wps)
        if isinstance(self.repeat, bool) or not isinstance(self.repeat, int) or self.repeat < 1:
            raise InputError(f"repeat: expected an integer >= 1, found {self.repeat!r}")

    @property
    def visits(self) -> tuple[Point, ...]:
        """Every point visited, in order: the waypoints ``repeat`` times back to back.

        ``[A, B]`` x 3 is ``A B A B A B`` (a shuttle); a closed tour ``[A, B, C, A]`` x 2 is
        ``A B C A B C A`` (a repeated point where one tour meets the next is merged).
        """
        out: list[Point] = []
        for _ in range(self.repeat):
            for p in self.waypoints:
                if not out or out[-1] != p:
                    out.append(p)
        return tuple(out)


@dataclass(frozen=True)
class FleetRobot:
    """One robot of a ``robots:`` list: its ``name``, its route (``start`` and ``goal``, or
    a ``mission``) and its ``robot`` (drive, size, sensors)."""

    name: str
    start: Point | None = None
    goal: Point | None = None
    mission: Mission | None = None
    robot: Robot = field(default_factory=Robot)

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise InputError(f"name: expected a non-empty string, found {self.name!r}")
        if not isinstance(self.robot, Robot):
            raise InputError(f"robot: expected a Robot, found {self.robot!r}")
        if (self.mission is None) == (self.start is None or self.goal is None):
            raise InputError(f"robots.{self.name}: expected start and goal, or a mission")

    @property
    def route(self) -> tuple[Point, ...]:
        """Points visited in order."""
        if self.mission is not None:
            return self.mission.visits
        assert self.start is not None and self.goal is not None
        return (self.start, self.goal)


@dataclass(frozen=True)
class Scenario:
    """A planning / simulation scenario (SPEC section 3).

    Exactly one route is given: ``start`` and ``goal``, or a ``mission``.  ``start`` and
    ``goal`` are any points inside the grid (m; the planner joins them to nodes), mission
    waypoints lie on nodes.  ``start_heading`` / ``goal_heading`` (rad, optional, only with
    start/goal) ask the curve's tangent at its ends.  ``map`` is an optional occupancy map
    path (absolute, resolved against the scenario file), ``source`` the scenario file
    itself (``None`` when built in Python).
    """

    name: str
    grid: GridSpec
    start: Point | None = None
    goal: Point | None = None
    robot: Robot = field(default_factory=Robot)
    obstacles: tuple[Obstacle, ...] = ()
    mission: Mission | None = None
    map: Path | None = None
    source: Path | None = None
    occupancy: OccupancyMap | None = field(default=None, repr=False, compare=False)
    start_heading: float | None = None
    goal_heading: float | None = None
    seed: int | None = None
    robots: tuple[FleetRobot, ...] = ()

    def __post_init__(self):
        if not isinstance(self.grid, GridSpec):
            raise InputError(f"grid: expected a GridSpec, found {self.grid!r}")
        if not isinstance(self.robot, Robot):
            raise InputError(f"robot: expected a Robot, found {self.robot!r}")
        obstacles = tuple(self.obstacles)
        select_obstacles(obstacles, at_time=None, include_hidden=True)  # type check
        object.__setattr__(self, "obstacles", obstacles)
        has_pair = self.start is not None or self.goal is not None
        if has_pair and self.mission is not None:
            raise InputError("mission: expected either start/goal or a mission, found both")
        if self.mission is None:
            for name in ("start", "goal"):
                if getattr(self, name) is None:
                    raise InputError(f"{name}: expected a point [x, y] (or a mission instead), "
                                     f"found nothing")
                object.__setattr__(self, name, self.grid.inside(getattr(self, name), name))
        else:
            if not isinstance(self.mission, Mission):
                raise InputError(f"mission: expected a Mission, found {self.mission!r}")
            for k, p in enumerate(self.mission.waypoints):
                self.grid.node_of(p, f"mission.waypoints[{k}]")
        self._check_headings()
        self._check_fleet()
        if self.map is not None:
            object.__setattr__(self, "map", Path(self.map))
        if self.source is not None:
            object.__setattr__(self, "source", Path(self.source))

    def _check_fleet(self) -> None:
        """``seed`` an integer or None; ``robots`` distinct names, routes in the grid."""
        if self.seed is not None and (isinstance(self.seed, bool)
                                      or not isinstance(self.seed, int)):
            raise InputError(f"seed: expected an integer, found {self.seed!r}")
        robots = tuple(self.robots)
        names = [r.name for r in robots]
        if len(set(names)) != len(names):
            raise InputError(f"robots: expected distinct names, found {names}")
        for r in robots:
            if not isinstance(r, FleetRobot):
                raise InputError(f"robots: expected FleetRobot entries, found {r!r}")
            for k, p in enumerate(r.route):
                self.grid.inside(p, f"robots.{r.name}.route[{k}]")
        object.__setattr__(self, "robots", robots)

    def _check_headings(self) -> None:
        """``start_heading`` / ``goal_heading``: finite angles (rad), only with start/goal."""
        for name in ("start_heading", "goal_heading"):
            value = getattr(self, name)
            if value is None:
                continue
            if self.mission is not None:
                raise InputError(f"{name}: expected no heading with a mission (headings go "
                                 f"with start/goal), found {value!r}")
            object.__setattr__(self, name, finite_number(value, name))

    @property
    def grid_m(self) -> int:
        return self.grid.m

    @property
    def grid_n(self) -> int:
        return self.grid.n

    @property
    def clearance(self) -> float:
        """The robot's required clearance ``radius + margin`` (m)."""
        return self.robot.clearance

    @property
    def start_node(self) -> tuple[int, int] | None:
        """The node at ``start``, or the nearest node when ``start`` is off the lattice
        (the planner may use another free one: ``metrics.start_node``)."""
        return None if self.start is None else self.grid.nearest_node(self.start, "start")

    @property
    def goal_node(self) -> tuple[int, int] | None:
        """The node at ``goal``, or the nearest node (see :attr:`start_node`)."""
        return None if self.goal is None else self.grid.nearest_node(self.goal, "goal")

    @property
    def route(self) -> tuple[Point, ...]:
        """Points visited in order: ``(start, goal)`` or the mission's :attr:`Mission.visits`."""
        if self.mission is not None:
            return self.mission.visits
        assert self.start is not None and self.goal is not None  # checked on construction
        return (self.start, self.goal)

    def obstacles_at(self, t: float = 0.0, include_hidden: bool = False) -> list[Obstacle]:
        """Obstacles active at time ``t`` (s); hidden ones only if ``include_hidden``."""
        return select_obstacles(self.obstacles, at_time=t, include_hidden=include_hidden)
