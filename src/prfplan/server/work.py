"""What the playground's endpoints compute, free of any web framework (plain data in, plain
data out), so that it can be tested and reused on its own.

A request body is a scenario as JSON (the YAML schema of SPEC section 3, validated by
:func:`prfplan.world.scenario.scenario_from_dict`), or an envelope
``{"scenario": {...}, "files": {NAME: BASE64, ...}}`` carrying uploaded map files that the
scenario's ``map`` key names.  Without ``files``, ``map`` may only name a map shipped in the
package's examples folder (``warehouse.map``, ``maps/small_lab.yaml``): the server never
reads a path a client chose.
"""

from __future__ import annotations

import base64
import binascii
import math
import re
import tempfile
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from prfplan.errors import InputError, LimitError
from prfplan.io import parse_pose
from prfplan.server.limits import Limits, check_nodes
from prfplan.world.maps import MAP_LOADERS, OccupancyMap, load_map
from prfplan.world.scenario import Scenario, scenario_from_dict

#: The package's examples folder (scenario YAML files and a few maps).
EXAMPLES = Path(str(resources.files("prfplan") / "examples"))

#: Bundled maps offered as examples: name -> (map file relative to EXAMPLES, start, goal,
#: robot radius) with start and goal in world metres.
MAP_EXAMPLES: dict[str, tuple[str, tuple[float, float], tuple[float, float], float]] = {
    "warehouse": ("warehouse.map", (2.0, 27.0), (37.0, 2.0), 0.3),
    "small_lab": ("maps/small_lab.yaml", (-1.5, -1.0), (3.5, 2.0), 0.1),
}

_FILE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,99}$")
_ENVELOPE_KEYS = ("scenario", "files")


class NotFound(InputError):
    """A name (an example) the server does not have."""


class Cancelled(Exception):
    """Raised inside a simulation whose request was abandoned (time limit)."""


# ============================================================================ examples
def list_examples() -> list[dict[str, Any]]:
    """The bundled examples: ``{"name", "title", "kind": "scenario" | "map", "about"}``."""
    out: list[dict[str, Any]] = []
    for path in sorted(EXAMPLES.glob("*.yaml")):
        text = path.read_text(encoding="utf-8")
        data = yaml.safe_load(text)
        about = " ".join(line.lstrip("# ").strip() for line in text.splitlines()
                         if line.startswith("#"))
        out.append({"name": path.stem, "title": (data or {}).get("name", path.stem),
                    "kind": "scenario", "about": about})
    for name, (file, _s, _g, _r) in MAP_EXAMPLES.items():
        out.append({"name": name, "title": name.replace("_", " "), "kind": "map",
                    "about": f"the bundled map {file}"})
    return out


def example_document(name: str) -> dict[str, Any]:
    """One bundled example as scenario JSON (the YAML schema); :class:`NotFound` if none."""
    if name in MAP_EXAMPLES:
        file, start, goal, radius = MAP_EXAMPLES[name]
        return {"name": name, "map": file, "start": list(start), "goal": list(goal),
                "robot": {"radius": radius, "margin": 0.0}}
    path = EXAMPLES / f"{name}.yaml"
    if not _FILE_NAME.match(name) or not path.is_file():
        known = [e["name"] for e in list_examples()]
        raise NotFound(f"example: expected one of {', '.join(known)}, found {name!r}")
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    if not isinstance(data, dict):  # pragma: no cover - the shipped files are mappings
        raise InputError(f"example {name}: expected a scenario mapping")
    return data


# ============================================================================ request bodies
@dataclass(frozen=True)
class Body:
    """A parsed request: the scenario data and the uploaded files (name -> bytes)."""

    scenario: Any
    files: dict[str, bytes]


def parse_body(data: Any, limits: Limits) -> Body:
    """Split a request document into the scenario data and decoded map files."""
    if not (isinstance(data, dict) and "scenario" in data):
        return Body(data, {})
    unknown = [k for k in data if k not in _ENVELOPE_KEYS]
    if unknown:
        raise InputError(f"request: expected only the keys scenario, files, found {unknown[0]!r}")
    return Body(data["scenario"], decode_files(data.get("files"), limits))


def decode_files(raw: Any, limits: Limits) -> dict[str, bytes]:
    """``{NAME: BASE64}`` as ``{NAME: bytes}``: plain file names with a map suffix only."""
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise InputError(f"files: expected a mapping {{NAME: BASE64 text}}, found "
                         f"{type(raw).__name__}")
    if len(raw) > limits.max_map_files:
        raise LimitError(f"files: expected at most {limits.max_map_files} files, "
                         f"found {len(raw)}")
    out: dict[str, bytes] = {}
    suffixes = ", ".join(sorted(MAP_LOADERS))
    for name, text in raw.items():
        if not isinstance(name, str) or not _FILE_NAME.match(name) \
                or Path(name).suffix.lower() not in MAP_LOADERS:
            raise InputError(f"files: expected plain file names ending in {suffixes}, "
                             f"found {name!r}")
        if not isinstance(text, str):
            raise InputError(f"files.{name}: expected base64 text, found {type(text).__name__}")
        try:
            out[name] = base64.b64decode(text, validate=True)
        except (binascii.Error, ValueError):
            raise InputError(f"files.{name}: expected base64 text, found undecodable "
                             "characters") from None
    return out


@contextmanager
def map_folder(body: Body, limits: Limits) -> Iterator[Path]:
    """The folder the scenario's ``map`` is resolved against: a temporary folder holding the
    uploaded files (removed afterwards), or the examples folder when nothing was uploaded.
    The map named is checked (kind, place, size from its header) before it is loaded."""
    name = body.scenario.get("map") if isinstance(body.scenario, dict) else None
    if not body.files:
        if name is not None:
            _bundled_map(name)
        yield EXAMPLES
        return
    if name is not None and name not in body.files:
        raise InputError(f"map: expected one of the uploaded files {', '.join(body.files)}, "
                         f"found {name!r}")
    with tempfile.TemporaryDirectory(prefix="prfplan-serve-") as tmp:
        folder = Path(tmp)
        for file, data in body.files.items():
            (folder / file).write_bytes(data)
        if isinstance(name, str) and Path(name).suffix.lower() in (".yaml", ".yml"):
            _check_ros_image(folder / name, body.files)
        yield folder


def _bundled_map(name: object) -> Path:
    bundled = sorted(file for file, *_ in MAP_EXAMPLES.values())
    if isinstance(name, str):
        path = (EXAMPLES / name).resolve()
        if path.is_file() and path.is_relative_to(EXAMPLES.resolve()) \
                and path.suffix.lower() in MAP_LOADERS:
            return path
    raise InputError(f"map: expected an uploaded file (send files) or a bundled map "
                     f"({', '.join(bundled)}), found {name!r}")


def _check_ros_image(path: Path, files: dict[str, bytes]) -> None:
    """A ROS map YAML must name its image as one of the uploaded files."""
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError):
        return  # the map loader reports it in its own words
    image = doc.get("image") if isinstance(doc, dict) else None
    if isinstance(image, str) and image not in files:
        raise InputError(f"{path.name}: image: expected one of the uploaded files "
                         f"{', '.join(files)}, found {image!r}")


def build_scenario(body: Body, folder: Path, limits: Limits) -> Scenario:
    """Validate the scenario (one-line :class:`~prfplan.errors.ConfigError` otherwise) and
    refuse one beyond the limits before anything is allocated: a map's size is read from
    its header (``max_cells``), a grid's node count from its spec."""
    data = body.scenario
    if isinstance(data, dict) and isinstance(data.get("map"), str):
        load_map(folder / data["map"], max_cells=limits.max_nodes)  # header checked first
    if isinstance(data, dict) and isinstance(data.get("grid"), dict):
        _precheck_grid(data["grid"], limits)
    if isinstance(data, dict) and isinstance(data.get("obstacles"), list) \
            and len(data["obstacles"]) > limits.max_obstacles:
        raise LimitError(f"obstacles: expected at most {limits.max_obstacles} on this "
                         f"server, found {len(data['obstacles'])}")
    scenario = scenario_from_dict(data, base_dir=folder)
    check_nodes(scenario.grid.m, scenario.grid.n, limits.max_nodes)
    if scenario.mission is not None:
        legs = len(scenario.mission.waypoints) * scenario.mission.repeat
        if legs > limits.max_route_points:
            raise LimitError(f"mission: expected at most {limits.max_route_points} waypoint "
                             f"visits (waypoints x repeat) on this server, found {legs}")
    return scenario


def _precheck_grid(grid: dict, limits: Limits) -> None:
    """The node count of a raw grid spec, refused early when it is clearly too big (the
    validated spec is checked again exactly)."""
    size, cell = grid.get("size"), grid.get("cell")
    if not (isinstance(size, list) and len(size) == 2 and isinstance(cell, (int, float))):
        return
    if not all(isinstance(s, (int, float)) for s in size) or not cell > 0:
        return
    m, n = (s / cell for s in size)
    if all(math.isfinite(v) and v > 0 for v in (m, n)):
        check_nodes(int(round(m)), int(round(n)), limits.max_nodes)


# ============================================================================ plan
@dataclass(frozen=True)
class PlanQuery:
    """Plan options as ``prfplan plan`` has them (the same names and values)."""

    method: str = "auto"
    objective: str = "vertices"
    moves: str = "binomial"
    curve: str = "auto"
    legs: str = "auto"
    max_candidates: int | None = None
    start: str | None = None
    goal: str | None = None
    trajectory: bool = False
    pieces: bool = False


def _pose(text: str | None, name: str) -> tuple[tuple[float, float] | None, float | None]:
    """The query's ``X,Y[,YAW]`` (:func:`prfplan.io.parse_pose`); ``None``: the scenario's."""
    if text is None:
        return None, None
    try:
        return parse_pose(text)
    except ValueError as exc:
        raise InputError(f"{name}: {exc}") from None


def plan_options(query: PlanQuery) -> tuple[dict[str, Any], Any, Any]:
    """``(options for plan(), start, goal)`` from the query (start/goal None: the
    scenario's)."""
    options: dict[str, Any] = dict(method=query.method, max_candidates=query.max_candidates,
                                   objective=query.objective, curve=query.curve,
                                   moves=query.moves, legs=query.legs)
    (start, start_heading), (goal, goal_heading) = (_pose(query.start, "start"),
                                                    _pose(query.goal, "goal"))
    if start_heading is not None:
        options["start_heading"] = start_heading
    if goal_heading is not None:
        options["goal_heading"] = goal_heading
    return options, start, goal


@dataclass(frozen=True)
class PlanOutcome:
    """A plan and what its exports need."""

    plan: Any
    scenario: Scenario
    trajectory: Any
    pieces: bool = False


def compute_plan(data: Any, query: PlanQuery, limits: Limits) -> PlanOutcome:
    """Plan the scenario in ``data`` (a request document) with the query's options."""
    from prfplan.planner import plan

    body = parse_body(data, limits)
    options, start, goal = plan_options(query)
    with map_folder(body, limits) as folder:
        scenario = build_scenario(body, folder, limits)
        result = plan(scenario, start, goal, **options)
    trajectory = None
    if result.ok and query.trajectory:
        trajectory = result.trajectory(scenario.robot)
    return PlanOutcome(result, scenario, trajectory, query.pieces)


def plan_document(outcome: PlanOutcome) -> dict[str, Any]:
    """The ``prfplan plan --json`` document, with ``trajectory`` when one was asked for and
    ``pieces`` (each curve piece's control points ``[[x, y], ...]``) when asked."""
    from prfplan.io import to_jsonable

    document = outcome.plan.to_json()
    if outcome.trajectory is not None:
        document["trajectory"] = outcome.trajectory.to_json()
    if outcome.pieces:
        document["pieces"] = [np.asarray(p.control, float).tolist()
                              for p in outcome.plan.pieces]
    return to_jsonable(document)


def plan_export(outcome: PlanOutcome, fmt: str) -> str:
    """The plan as ``csv`` (``x,y,yaw,s,curvature``; ``t,x,y,yaw,v,omega`` with a
    trajectory) or ``nav_path`` (ROS 2 ``nav_msgs/msg/Path`` YAML) text, as
    ``prfplan plan --csv / --nav-path`` write them."""
    from prfplan.export import nav_path_yaml, path_csv, trajectory_csv

    result = outcome.plan
    if not result.ok:
        raise InputError(f"format: expected a plan that succeeded for a {fmt} export, found "
                         f"status {result.status}")
    if fmt == "csv":
        if outcome.trajectory is not None:
            return trajectory_csv(outcome.trajectory)
        return path_csv(result.path_table())
    table = result.path_table()
    return nav_path_yaml(table.points, table.yaw, "map")


# ============================================================================ simulate
@dataclass(frozen=True)
class SimulateQuery:
    """Simulation options as ``prfplan simulate`` has them, plus ``plans`` (add each path
    the robot set out on to the JSON, for drawing)."""

    dt: float = 0.02
    controller: str = "kanayama"
    camera: bool = True
    start: str | None = None
    goal: str | None = None
    plans: bool = False


def compute_simulation(data: Any, query: SimulateQuery, limits: Limits,
                       cancel: threading.Event | None = None) -> Any:
    """Simulate the scenario in ``data``; :class:`Cancelled` once ``cancel`` is set."""
    from prfplan.sim import simulate

    body = parse_body(data, limits)
    (start, _), (goal, _) = _pose(query.start, "start"), _pose(query.goal, "goal")
    if (start is None) != (goal is None):
        raise InputError(f"start/goal: expected both or neither for a scenario, found "
                         f"start={query.start}, goal={query.goal}")

    def progress(_t: float, _t_max: float) -> None:
        if cancel is not None and cancel.is_set():
            raise Cancelled

    with map_folder(body, limits) as folder:
        scenario = build_scenario(body, folder, limits)
        if start is not None:
            scenario = replace(scenario, start=start, goal=goal, mission=None)
        return simulate(scenario, dt=query.dt, controller=query.controller,
                        camera=query.camera, progress=progress)


def simulation_document(result: Any, plans: bool = False) -> dict[str, Any]:
    """The ``prfplan simulate --json`` document; with ``plans``, also
    ``"plans": [{"t": s, "path": [[x, y], ...]}, ...]`` (each path the robot set out on)."""
    from prfplan.io import to_jsonable

    document = result.to_json()
    if plans:
        document["plans"] = [{"t": float(t), "path": np.asarray(p, float).tolist()}
                             for t, p in result.plans]
    return to_jsonable(document)


def simulation_export(result: Any, fmt: str) -> str:
    """The driven trajectory as ``csv`` (``t,x,y,yaw,v,omega``) or ``nav_path`` YAML (poses
    stamped with sim time), as ``prfplan simulate --csv / --nav-path`` write them."""
    from prfplan.export import nav_path_yaml, trajectory_csv

    samples = result.timed_samples()
    if fmt == "csv":
        return trajectory_csv(samples)
    points = np.column_stack([samples.x, samples.y])
    return nav_path_yaml(points, samples.yaw, "map", 0.0, samples.t)


# ============================================================================ maps
def map_document(data: Any, limits: Limits) -> dict[str, Any]:
    """A map to draw: ``{"map", "kind", "origin" (centre of cell (0, 0), m), "resolution"
    (m), "width", "height", "cells"}`` with ``cells`` the base64 of ``width * height``
    bytes, row 0 the lowest row: 0 free, 1 occupied, 2 unknown.  ``data``: ``{"map": NAME,
    "files": {...}}`` (an upload) or ``{"map": NAME}`` (a bundled map)."""
    if not isinstance(data, dict) or not isinstance(data.get("map"), str):
        raise InputError("request: expected {\"map\": NAME, \"files\": {NAME: BASE64}}, found "
                         f"{type(data).__name__ if not isinstance(data, dict) else list(data)}")
    unknown = [k for k in data if k not in ("map", "files")]
    if unknown:
        raise InputError(f"request: expected only the keys map, files, found {unknown[0]!r}")
    body = Body({"map": data["map"]}, decode_files(data.get("files"), limits))
    with map_folder(body, limits) as folder:
        omap = load_map(folder / data["map"], max_cells=limits.max_nodes)
    return _describe_map(data["map"], omap)


def _describe_map(name: str, omap: OccupancyMap) -> dict[str, Any]:
    cells = np.zeros(omap.shape, np.uint8)
    cells[omap.unknown] = 2
    cells[omap.occupied] = 1
    return {"map": name, "kind": omap.kind, "origin": list(omap.origin),
            "resolution": omap.resolution, "width": omap.width, "height": omap.height,
            "unknown_is_blocked": omap.unknown_is_blocked,
            "cells": base64.b64encode(cells.tobytes()).decode("ascii")}



# ============================================================================ V-PRF
#: Grids with at most this many monotone paths get their V-PRF pages and sorted vector.
VPRF_MAX_PATHS = 5_000
#: Grids with at most this many nodes get their fault nodes listed.
FAULTS_MAX_NODES = 40_000
#: Best paths of the sorted vector drawn by the page.
VPRF_TOP_PATHS = 5


def vprf_document(data: Any, limits: Limits) -> dict[str, Any]:
    """OB-PRF and V-PRF of a small scenario (obstacles grown by the robot's clearance):
    ``{"faults": [[x, y], ...], "vprf": {"m", "n", "pages", "sorted"} | null,
    "paths": [[[x, y], ...], ...] (the best few), "note"}``.  The V-PRF is that of the
    box from the start node to the goal node (the paper's single leg), as
    ``prfplan vprf --json`` gives it, for at most :data:`VPRF_MAX_PATHS` paths."""
    from prfplan.engine import moves_to_nodes, path_count
    from prfplan.grid import frame_for
    from prfplan.grid.obprf import grid_from_scenario
    from prfplan.io import to_jsonable
    from prfplan.ranking import sorted_paths, vprf_json

    body = parse_body(data, limits)
    with map_folder(body, limits) as folder:
        scenario = build_scenario(body, folder, limits)
    out: dict[str, Any] = {"faults": [], "vprf": None, "paths": [], "note": ""}
    nodes = (scenario.grid.m + 1) * (scenario.grid.n + 1)
    if scenario.map is not None or nodes > FAULTS_MAX_NODES:
        out["note"] = "no OB-PRF / V-PRF view for maps or grids above " \
                      f"{FAULTS_MAX_NODES:,} nodes"
        return out
    grid = grid_from_scenario(scenario)
    out["faults"] = grid.node_xy(np.argwhere(grid.fault)[:, ::-1]).tolist()
    route = scenario.route  # the first leg of a mission
    a, b = (scenario.grid.nearest_node(p, k) for p, k in ((route[0], "start"),
                                                          (route[1], "goal")))
    frame = frame_for(a, b)
    count = path_count(frame.m, frame.n)
    if count > VPRF_MAX_PATHS:
        out["note"] = (f"V-PRF shown for at most {VPRF_MAX_PATHS:,} paths; the box from the "
                       f"start node to the goal node has {count:,}")
        return out
    lattice = frame.lattice(grid)
    out["vprf"] = vprf_json(lattice, max_paths=VPRF_MAX_PATHS)
    vector = sorted_paths(lattice)
    moves = vector.moves()[:VPRF_TOP_PATHS]
    out["paths"] = [grid.node_xy(frame.to_grid(moves_to_nodes(mv))).tolist() for mv in moves]
    out["note"] = (f"the box from node {list(a)} to node {list(b)}: {count:,} monotone "
                   f"paths, {len(out['vprf']['sorted']):,} feasible")
    return to_jsonable(out)
