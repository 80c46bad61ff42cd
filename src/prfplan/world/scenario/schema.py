"""The scenario file format (SPEC section 3): a strict YAML loader and the validator that
turns the plain data into :mod:`prfplan.world.scenario.model` dataclasses.

Every key of the format is understood and every other key is an error.  Errors are one
line, raised as :class:`prfplan.errors.ConfigError`::

    FILE: KEY: expected EXPECTED, found FOUND
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Any, NoReturn

import yaml

from prfplan.errors import ConfigError, ConfigLimitError, InputError
from prfplan.io import limit
from prfplan.world.maps import MAX_CELLS, OccupancyMap, load_map
from prfplan.world.obstacles import (
    OBSTACLE_TYPES,
    Circle,
    Motion,
    Obstacle,
    Polygon,
    Rectangle,
)
from prfplan.world.safeload import current, parse_yaml, read_text_file
from prfplan.world.scenario.model import (
    NODE_TOLERANCE,
    Camera,
    FleetRobot,
    GridSpec,
    Lidar,
    Mission,
    Point,
    Robot,
    Scenario,
)

_MISSING = object()


def describe(value) -> str:
    """A short description of a found value for error messages."""
    if value is _MISSING:
        return "nothing (key missing)"
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"{str(value).lower()} (a boolean)"
    if isinstance(value, str):
        if len(value) > 40:
            return f"a string of {len(value)} characters"
        return f"{value!r} (a string)"
    if isinstance(value, (int, float)):
        return _number_text(value)
    if isinstance(value, dict):
        shown = [_key_text(k) for k in list(value)[:6]]
        more = ", ..." if len(value) > 6 else ""
        return f"a mapping with keys {{{', '.join(shown)}{more}}}" if value else \
            "an empty mapping"
    if isinstance(value, list):
        if _size(value, 16) > 16:
            return f"a list of {len(value)}"
        text = yaml.safe_dump(value, default_flow_style=True, width=10_000).strip()
        return f"{text} (a list of {len(value)})"
    return repr(value)


def _key_text(key) -> str:
    """A mapping key for a message: plain words as they are, anything else quoted and
    escaped (no control characters), at most 30 characters."""
    text = str(key)
    if not (text.isidentifier() or text.replace("_", "").isalnum()):
        text = repr(key)
    return text if len(text) <= 30 else text[:27] + "..."


def _number_text(value: float) -> str:
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    text = repr(value)
    return text if len(text) <= 40 else f"an integer of {len(text)} digits"


def _size(value, budget: int) -> int:
    """Scalars in ``value`` (lists walked, counting stops past ``budget``; a mapping or a
    long string counts as too many), so that found values are quoted only when small."""
    if isinstance(value, list):
        total = 0
        for v in value:
            total += _size(v, budget - total)
            if total > budget:
                break
        return total
    if isinstance(value, dict) or (isinstance(value, str) and len(value) > 20):
        return budget + 1
    return 1


def _top_level(value) -> str:
    """A whole document that is not a mapping, described without quoting its text."""
    if isinstance(value, str):
        return f"a string of {len(value)} characters (not a scenario)"
    return f"{describe(value)} (not a scenario)"


class _Checker:
    """Validates the plain YAML data, raising :class:`ConfigError` on the first problem."""

    def __init__(self, file: str | None, base_dir: Path):
        self.file = file
        self.base_dir = base_dir

    def fail(self, key: str | None, expected: str, found: object) -> NoReturn:
        raise ConfigError(self.file, key, expected, describe(found))

    # ----------------------------------------------------------------- primitives
    def mapping(self, data, key: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()):
        if not isinstance(data, dict):
            self.fail(key, f"a mapping with keys {', '.join(allowed)}", data)
        for k in data:
            if not isinstance(k, str) or k not in allowed:
                sub = f"{key}.{k}" if key else str(k)
                close = difflib.get_close_matches(str(k), allowed, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise ConfigError(self.file, sub[:80], f"one of the keys {', '.join(allowed)}"
                                  f"{hint}", f"unknown key {describe(k)}")
        for k in required:
            if k not in data:
                self.fail(f"{key}.{k}" if key else k, self._expect_required(key, k), _MISSING)
        return data

    @staticmethod
    def _expect_required(parent: str, key: str) -> str:
        what = {
            "size": "a required [size_x, size_y] (m)",
            "cell": "a required cell size > 0 (m)",
            "grid": "a required grid: {origin, size, cell}",
            "type": "a required obstacle type (circle, rectangle or polygon)",
            "center": "a required center [x, y] (m)",
            "radius": "a required radius > 0 (m)",
            "min": "a required min corner [x, y] (m)",
            "max": "a required max corner [x, y] (m)",
            "points": "a required list of >= 3 vertices [[x, y], ...] (m)",
            "waypoints": "a required list of >= 2 waypoints [[x, y], ...] (m)",
        }
        return what.get(key, f"a required key {key!r}")

    def number(self, value, key: str, *, minimum: float | None = None, open_min: bool = True,
               maximum: float | None = None, unit: str = "") -> float:
        rel = ""
        if minimum is not None:
            rel = f" > {minimum:g}" if open_min else f" >= {minimum:g}"
        if maximum is not None:
            rel += f" and <= {maximum:g}" if rel else f" <= {maximum:g}"
        expected = f"a finite number{rel}{f' ({unit})' if unit else ''}"
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, expected, value)
        v = float(value)
        if not math.isfinite(v):
            self.fail(key, expected, value)
        if minimum is not None and (v <= minimum if open_min else v < minimum):
            self.fail(key, expected, value)
        if maximum is not None and v > maximum:
            self.fail(key, expected, value)
        return v

    def point(self, value, key: str, what: str = "[x, y] (m)") -> Point:
        expected = f"a point {what} of two finite numbers"
        if not isinstance(value, list) or len(value) != 2:
            self.fail(key, expected, value)
        for v in value:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                self.fail(key, expected, value)
        return (float(value[0]), float(value[1]))

    def boolean(self, value, key: str) -> bool:
        if not isinstance(value, bool):
            self.fail(key, "true or false", value)
        return value

    def time(self, value, key: str) -> float | None:
        if value is None:
            return None
        return self.number(value, key, minimum=0.0, open_min=False, unit="s")

    # ----------------------------------------------------------------- sections
    def grid(self, data) -> GridSpec:
        self.mapping(data, "grid", ("origin", "size", "cell"), ("size", "cell"))
        origin = self.point(data.get("origin", [0.0, 0.0]), "grid.origin")
        size_raw = data["size"]
        expected = "[size_x, size_y]: two finite numbers > 0 (m)"
        if not isinstance(size_raw, list) or len(size_raw) != 2:
            self.fail("grid.size", expected, size_raw)
        size = tuple(self.number(v, "grid.size", minimum=0.0, unit="m") for v in size_raw)
        cell = self.number(data["cell"], "grid.cell", minimum=0.0, unit="m")
        for axis, s in zip("xy", size, strict=True):
            k = s / cell
            if abs(k - round(k)) > NODE_TOLERANCE or round(k) < 1:
                raise ConfigError(
                    self.file, "grid.size",
                    f"size {axis} a whole number (>= 1) of cells of {cell:g} m (within 1e-9)",
                    f"{s:g} / {cell:g} = {k:.12g} cells",
                )
        self.grid_limits(origin, (size[0], size[1]), cell)
        return GridSpec(origin, (size[0], size[1]), cell)

    def grid_limits(self, origin: Point, size: Point, cell: float, key: str = "grid") -> None:
        """The grid's cell, coordinates and node count within the documented limits."""
        min_cell = current("MIN_CELL")
        if cell < min_cell:
            raise ConfigLimitError(self.file, f"{key}.cell", f"a cell of at least {min_cell:g} m "
                                   "(PRFPLAN_MIN_CELL)", f"{cell:g}")
        top = current("MAX_COORDINATE")
        for axis, o, s in (("x", origin[0], size[0]), ("y", origin[1], size[1])):
            if not max(abs(o), abs(o + s)) <= top:
                raise ConfigLimitError(self.file, f"{key}.origin", f"{axis} from {-top:g} to "
                                       f"{top:g} m across the grid (PRFPLAN_MAX_COORDINATE)",
                                       f"{o:g} .. {o + s:g}")
        cols, rows = round(size[0] / cell) + 1, round(size[1] / cell) + 1
        most = limit("MAX_CELLS", MAX_CELLS)
        if cols * rows > most:
            raise ConfigLimitError(self.file, f"{key}.cell", f"at most {most:.0f} grid nodes "
                                   "(PRFPLAN_MAX_CELLS)",
                                   f"{cols} x {rows} = {cols * rows} nodes")

    def node(self, value, key: str, grid: GridSpec) -> Point:
        p = self.point(value, key)
        try:
            grid.node_of(p, key)
        except InputError:
            raise ConfigError(self.file, key, f"a point that must lie on a node (within 1e-9) of "
                                              f"the grid, {grid.node_rule()}",
                              describe(value)) from None
        return p

    def anywhere(self, value, key: str, grid: GridSpec) -> Point:
        """A start or goal: a point inside the grid (m), on a node or not."""
        p = self.point(value, key)
        try:
            grid.inside(p, key)
        except InputError:
            raise ConfigError(self.file, key, f"a point inside the grid, {grid.box_rule()}",
                              describe(value)) from None
        return p

    def headings(self, data: dict) -> tuple[float | None, float | None]:
        """``(start_heading, goal_heading)`` (rad or None); only with start/goal."""
        out: list[float | None] = []
        for k in ("start_heading", "goal_heading"):
            if data.get(k) is None:
                out.append(None)
                continue
            if "mission" in data:
                self.fail(k, "no heading with a mission (headings go with start/goal)",
                          data[k])
            out.append(self.number(data[k], k, unit="rad"))
        return out[0], out[1]

    def robot(self, data) -> Robot:
        if data is None:
            return Robot()
        keys = ("radius", "margin", "track", "wheel_radius", "max_wheel_speed",
                "max_wheel_accel", "camera", "lidar", "stop_within_sensing")
        self.mapping(data, "robot", keys)
        extra = self.robot_sensing(data)
        units = {"radius": "m", "margin": "m", "track": "m", "wheel_radius": "m",
                 "max_wheel_speed": "rad/s", "max_wheel_accel": "rad/s^2"}
        kwargs: dict[str, Any] = {}
        for k, unit in units.items():
            if k in data:
                zero_ok = k in ("radius", "margin")
                kwargs[k] = self.number(data[k], f"robot.{k}", minimum=0.0,
                                        open_min=not zero_ok, unit=unit)
        if "camera" in data and data["camera"] is not None:
            cam = self.mapping(data["camera"], "robot.camera", ("fov_deg", "range"))
            ck: dict[str, float] = {}
            if "fov_deg" in cam:
                ck["fov_deg"] = self.number(cam["fov_deg"], "robot.camera.fov_deg", minimum=0.0,
                                            maximum=360.0, unit="degrees")
            if "range" in cam:
                ck["range"] = self.number(cam["range"], "robot.camera.range", minimum=0.0,
                                          unit="m")
            return Robot(**kwargs, camera=Camera(**ck), **extra)
        if "camera" in data:  # camera: null turns the camera off
            return Robot(**kwargs, camera=None, **extra)
        return Robot(**kwargs, **extra)

    def robot_sensing(self, data: dict) -> dict:
        """``lidar`` and ``stop_within_sensing`` of a robot section (SPEC section 7)."""
        out: dict = {}
        if "stop_within_sensing" in data:
            out["stop_within_sensing"] = self.boolean(data["stop_within_sensing"],
                                                      "robot.stop_within_sensing")
        if data.get("lidar") is None:
            return out
        keys = ("range", "beams", "fov_deg", "rate_hz", "noise_std", "dropout")
        raw = self.mapping(data["lidar"], "robot.lidar", keys)
        kw: dict = {}
        limits = {"range": (0.0, True, None, "m"), "fov_deg": (0.0, True, 360.0, "degrees"),
                  "rate_hz": (0.0, True, None, "Hz"), "noise_std": (0.0, False, None, "m"),
                  "dropout": (0.0, False, 0.999, "probability")}
        for k, (lo, open_lo, hi, unit) in limits.items():
            if k in raw:
                kw[k] = self.number(raw[k], f"robot.lidar.{k}", minimum=lo, open_min=open_lo,
                                    maximum=hi, unit=unit)
        if "beams" in raw:
            beams = raw["beams"]
            if isinstance(beams, bool) or not isinstance(beams, int) or not 1 <= beams <= 100_000:
                self.fail("robot.lidar.beams", "an integer in [1, 100000]", beams)
            kw["beams"] = beams
        out["lidar"] = Lidar(**kw)
        return out

    def motion(self, data, key: str) -> Motion:
        """An obstacle's ``motion``: ``{velocity}`` or ``{waypoints, speed, loop}``."""
        if not isinstance(data, dict) or ("velocity" in data) == ("waypoints" in data):
            self.fail(key, "a mapping {velocity: [vx, vy]} or {waypoints: [[x, y], ...], "
                           "speed, loop}", data)
        if "velocity" in data:
            self.mapping(data, key, ("velocity",))
            return Motion(velocity=self.point(data["velocity"], f"{key}.velocity",
                                              "[vx, vy] (m/s)"))
        self.mapping(data, key, ("waypoints", "speed", "loop"), ("waypoints", "speed"))
        raw = data["waypoints"]
        if not isinstance(raw, list) or len(raw) < 2:
            self.fail(f"{key}.waypoints", "a list of >= 2 points [[x, y], ...] (m)", raw)
        wps = tuple(self.point(p, f"{key}.waypoints[{k}]") for k, p in enumerate(raw))
        for k in range(1, len(wps)):
            if wps[k] == wps[k - 1]:
                self.fail(f"{key}.waypoints[{k}]", "a point different from the previous one",
                          raw[k])
        if data.get("loop") and wps[-1] == wps[0]:
            self.fail(f"{key}.waypoints", "a last point different from the first with loop "
                                          "(the loop closes itself)", raw)
        speed = self.number(data["speed"], f"{key}.speed", minimum=0.0, unit="m/s")
        loop = self.boolean(data.get("loop", False), f"{key}.loop")
        return Motion(waypoints=wps, speed=speed, loop=loop)

    def obstacle(self, data, key: str):
        common = ("type", "hidden", "appear_at", "vanish_at")
        shape_keys = {"circle": ("center", "radius"), "rectangle": ("min", "max"),
                      "polygon": ("points",)}
        if not isinstance(data, dict):
            self.fail(key, "a mapping {type: circle|rectangle|polygon, ...}", data)
        if "type" not in data:
            self.fail(f"{key}.type", self._expect_required(key, "type"), _MISSING)
        kind = data["type"]
        if not isinstance(kind, str) or kind not in OBSTACLE_TYPES:
            self.fail(f"{key}.type", "one of circle, rectangle, polygon", kind)
        own = shape_keys[kind]
        self.mapping(data, key, common + own + ("motion",), own)
        kw: dict = {
            "hidden": self.boolean(data.get("hidden", False), f"{key}.hidden"),
            "appear_at": self.time(data.get("appear_at"), f"{key}.appear_at"),
            "vanish_at": self.time(data.get("vanish_at"), f"{key}.vanish_at"),
        }
        if kw["appear_at"] is not None and kw["vanish_at"] is not None \
                and not kw["appear_at"] < kw["vanish_at"]:
            self.fail(f"{key}.vanish_at", f"a time after appear_at = {kw['appear_at']:g} s",
                      data["vanish_at"])
        if data.get("motion") is not None:
            kw["motion"] = self.motion(data["motion"], f"{key}.motion")
        if kind == "circle":
            center = self.point(data["center"], f"{key}.center")
            radius = self.number(data["radius"], f"{key}.radius", minimum=0.0, unit="m")
            return Circle(center, radius, **kw)
        if kind == "rectangle":
            lo = self.point(data["min"], f"{key}.min")
            hi = self.point(data["max"], f"{key}.max")
            if not (lo[0] < hi[0] and lo[1] < hi[1]):
                self.fail(f"{key}.max", f"a corner above and right of min = {list(lo)} "
                                        f"(both coordinates greater)", data["max"])
            return Rectangle(lo, hi, **kw)
        pts_raw = data["points"]
        if not isinstance(pts_raw, list) or len(pts_raw) < 3:
            self.fail(f"{key}.points", "a list of >= 3 vertices [[x, y], ...] (m)", pts_raw)
        pts = tuple(self.point(p, f"{key}.points[{k}]") for k, p in enumerate(pts_raw))
        try:
            return Polygon(pts, **kw)
        except InputError as exc:
            msg = str(exc).split("found ", 1)[-1]
            raise ConfigError(self.file, f"{key}.points",
                              "a simple (non-self-intersecting) polygon with non-zero area",
                              msg) from None

    def mission(self, data, grid: GridSpec) -> Mission:
        self.mapping(data, "mission", ("waypoints", "repeat"), ("waypoints",))
        raw = data["waypoints"]
        if not isinstance(raw, list) or len(raw) < 2:
            self.fail("mission.waypoints", "a list of >= 2 waypoints [[x, y], ...] (m)", raw)
        if len(raw) > current("MAX_MISSION_LEGS") + 1:
            raise ConfigLimitError(self.file, "mission.waypoints", f"at most "
                                   f"{current('MAX_MISSION_LEGS') + 1:.0f} waypoints "
                                   "(PRFPLAN_MAX_MISSION_LEGS)", f"{len(raw)}")
        wps = [self.node(p, f"mission.waypoints[{k}]", grid) for k, p in enumerate(raw)]
        for k in range(1, len(wps)):
            if wps[k] == wps[k - 1]:
                self.fail(f"mission.waypoints[{k}]", "a waypoint different from the previous one",
                          raw[k])
        repeat = data.get("repeat", 1)
        if isinstance(repeat, bool) or not isinstance(repeat, int) or repeat < 1:
            self.fail("mission.repeat", "an integer >= 1", repeat)
        most = current("MAX_MISSION_LEGS")
        if repeat * len(wps) - 1 > most:  # no Mission.visits built for a huge repeat
            raise ConfigLimitError(self.file, "mission.repeat", f"at most {most:.0f} legs "
                                   "(waypoints x repeat, PRFPLAN_MAX_MISSION_LEGS)",
                                   f"{len(wps)} waypoints x {repeat}")
        return Mission(tuple(wps), repeat)

    def map_path(self, value) -> Path:
        if not isinstance(value, str) or not value.strip():
            self.fail("map", "a path to an occupancy map (ROS map_server YAML, MovingAI .map "
                             "or an image), relative to the scenario file", value)
        path = Path(value).expanduser()
        if not path.is_absolute():
            path = self.base_dir / path
        try:
            path = path.resolve()
        except (OSError, RuntimeError):  # RuntimeError: a symlink loop before Python 3.13
            raise ConfigError(self.file, "map", "a map file (relative to the scenario file)",
                              f"{describe(value)}: a symbolic link loop") from None
        if not path.is_file():
            raise ConfigError(self.file, "map", "an existing map file (relative to the scenario "
                                                "file)", f"{value!r} (no file at {path})")
        return path

    # ----------------------------------------------------------------- whole file
    def name(self, data: dict, source: Path | None) -> str:
        name = data.get("name")
        if name is None:
            return source.stem if source is not None else "scenario"
        if not isinstance(name, str):
            self.fail("name", "a string", name)
        return name

    def world(self, data: dict) -> tuple[GridSpec, Path | None, OccupancyMap | None]:
        """The grid, and the map path and loaded map when a ``map`` is given."""
        if data.get("map") is None:
            if "grid" not in data:
                self.fail("grid", "a grid section {origin, size, cell} (or a map)", _MISSING)
            return self.grid(data["grid"]), None, None
        map_path = self.map_path(data["map"])
        occupancy = load_map(map_path)
        if "grid" in data:
            self.fail("grid", "no grid section when a map is given (the map's origin and "
                              "resolution define the grid)", data["grid"])
        height, width = occupancy.shape
        res = occupancy.resolution
        grid = GridSpec(origin=occupancy.origin,
                        size=((width - 1) * res, (height - 1) * res), cell=res)
        return grid, map_path, occupancy

    def route(self, data: dict, grid: GridSpec) -> tuple[Point | None, Point | None,
                                                         Mission | None]:
        """``(start, goal, None)`` or ``(None, None, mission)``."""
        has_start, has_goal, has_mission = ("start" in data, "goal" in data, "mission" in data)
        if has_mission and (has_start or has_goal):
            self.fail("mission", "either start/goal or a mission, not both",
                      "mission together with " + ("start" if has_start else "goal"))
        if has_mission:
            return None, None, self.mission(data["mission"], grid)
        if not (has_start or has_goal):
            self.fail("start", "a route: start and goal points [x, y], or a mission", _MISSING)
        for k in ("start", "goal"):
            if k not in data:
                other = "goal" if k == "start" else "start"
                self.fail(k, f"a point [x, y] (m) inside the grid (since {other} is given)",
                          _MISSING)
        return (self.anywhere(data["start"], "start", grid),
                self.anywhere(data["goal"], "goal", grid), None)

    def obstacles(self, raw_obs: object) -> tuple[Obstacle, ...]:
        if raw_obs is None:
            raw_obs = []
        if not isinstance(raw_obs, list):
            self.fail("obstacles", "a list of obstacles [{type: circle|rectangle|polygon, ...}]",
                      raw_obs)
        most = current("MAX_OBSTACLES")
        if len(raw_obs) > most:
            raise ConfigLimitError(self.file, "obstacles", f"at most {most:.0f} obstacles "
                                   "(PRFPLAN_MAX_OBSTACLES)", f"{len(raw_obs)}")
        vertices = sum(len(o["points"]) for o in raw_obs
                       if isinstance(o, dict) and isinstance(o.get("points"), list))
        most = current("MAX_VERTICES")
        if vertices > most:
            raise ConfigLimitError(self.file, "obstacles", f"at most {most:.0f} polygon "
                                   "vertices in all (PRFPLAN_MAX_VERTICES)", f"{vertices}")
        return tuple(self.obstacle(o, f"obstacles[{k}]") for k, o in enumerate(raw_obs))

    def scenario(self, data: object, source: Path | None) -> Scenario:
        top = ("name", "grid", "start", "goal", "start_heading", "goal_heading", "robot",
               "obstacles", "mission", "map", "seed", "robots")
        if data is None:
            self.fail("top level", "a mapping of scenario keys (" + ", ".join(top) + ")",
                      "an empty document")
        if not isinstance(data, dict):
            raise ConfigError(self.file, "top level", "a mapping of scenario keys ("
                              + ", ".join(top) + ")", _top_level(data))
        self.mapping(data, "", top)
        name = self.name(data, source)
        grid, map_path, occupancy = self.world(data)
        seed = self.seed(data.get("seed"))
        fleet = self.fleet(data, grid) if "robots" in data else ()
        if fleet:
            first = fleet[0]
            start, goal, mission, robot = first.start, first.goal, first.mission, first.robot
        else:
            start, goal, mission = self.route(data, grid)
            robot = self.robot(data.get("robot"))
        start_heading, goal_heading = self.headings(data)
        obstacles = self.obstacles(data.get("obstacles"))
        return Scenario(name=name, grid=grid, start=start, goal=goal, robot=robot,
                        obstacles=obstacles, mission=mission, map=map_path, source=source,
                        occupancy=occupancy, start_heading=start_heading,
                        goal_heading=goal_heading, seed=seed, robots=fleet)

    def seed(self, value) -> int | None:
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            self.fail("seed", "an integer >= 0", value)
        return value

    def fleet(self, data: dict, grid: GridSpec) -> tuple[FleetRobot, ...]:
        """``robots:`` (instead of robot/start/goal/mission): names, routes, robots."""
        for k in ("robot", "start", "goal", "mission", "start_heading", "goal_heading"):
            if k in data:
                self.fail(k, "no top-level robot/start/goal/mission/headings with robots: "
                             "(give them per robot)", data[k])
        raw = data["robots"]
        if not isinstance(raw, list) or not raw:
            self.fail("robots", "a non-empty list of robots [{name, start, goal | mission, "
                                "robot}]", raw)
        out: list[FleetRobot] = []
        for index, entry in enumerate(raw):
            key = f"robots[{index}]"
            self.mapping(entry, key, ("name", "start", "goal", "mission", "robot"))
            name = entry.get("name", f"r{index + 1}")
            if not isinstance(name, str) or not name or name in {r.name for r in out}:
                self.fail(f"{key}.name", "a non-empty string, distinct from the other robots'",
                          name)
            start, goal, mission = self.route(entry, grid)
            robot = self.robot(entry.get("robot"))
            out.append(FleetRobot(name, start, goal, mission, robot))
        return tuple(out)


def scenario_from_dict(data, file: str | Path | None = None,
                       base_dir: str | Path | None = None) -> Scenario:
    """Validate plain data (as parsed from YAML) into a :class:`Scenario`.

    ``file`` names the source in error messages and is recorded as ``Scenario.source``;
    relative ``map`` paths are resolved against ``base_dir`` (default: the directory of
    ``file``, else the current directory).
    """
    source = Path(file) if file is not None else None
    if base_dir is None:
        base_dir = source.parent if source is not None else Path.cwd()
    checker = _Checker(str(file) if file is not None else None, Path(base_dir))
    return checker.scenario(data, source)


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate the scenario YAML file at ``path`` (a regular file of at most
    :data:`~prfplan.world.safeload.MAX_YAML_BYTES`, read by the safe loader of
    :mod:`prfplan.world.safeload`)."""
    path = Path(path)
    file = str(path)
    text = read_text_file(path, int(current("MAX_YAML_BYTES")), file=file)
    data = parse_yaml(text, file)
    return scenario_from_dict(data, file=path, base_dir=path.parent)
