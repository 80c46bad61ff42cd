"""Scenario YAML: the SPEC example, defaults, and one clear error line per bad input."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from prfplan.errors import ConfigError, InputError
from prfplan.world.obstacles import Circle, Polygon, Rectangle
from prfplan.world.scenario import (
    Camera,
    GridSpec,
    Mission,
    Robot,
    Scenario,
    load_scenario,
    scenario_from_dict,
)

SPEC_EXAMPLE = """\
name: two-obstacles               # optional
grid:
  origin: [0.0, 0.0]              # m, world position of node (0, 0)
  size: [4.0, 3.0]                # m, extent in x and y  (m = 4, n = 3 here)
  cell: 1.0                       # m between neighbouring nodes
start: [0.0, 0.0]                 # m; anywhere inside the grid
start_heading: 0.0                # rad, optional: the curve's tangent at the start
goal: [4.0, 3.0]
robot:                            # every key optional, defaults documented
  radius: 0.15                    # m, footprint circle
  margin: 0.05                    # m, extra clearance kept from obstacles
  track: 0.30                     # m, distance between the wheels
  wheel_radius: 0.05              # m
  max_wheel_speed: 10.0           # rad/s
  max_wheel_accel: 20.0           # rad/s^2
  camera: {fov_deg: 60, range: 2.0}   # forward camera, m
obstacles:
  - {type: circle, center: [1.5, 1.5], radius: 0.3}
  - {type: rectangle, min: [2.2, 0.4], max: [2.8, 1.2]}
  - {type: polygon, points: [[0.5, 2.0], [1.0, 2.6], [0.2, 2.8]]}
  - {type: circle, center: [3.0, 2.0], radius: 0.2, hidden: true}   # unknown until seen
  - {type: rectangle, min: [1, 1], max: [2, 2], appear_at: 5.0, vanish_at: 20.0}  # s
# instead of start/goal, a mission of waypoints visited in order, repeated:
# mission: {waypoints: [[0, 0], [4, 3]], repeat: 3}
# instead of (or beside) obstacles, an occupancy map (relative to this file):
# map: maps/depot.yaml            # ROS map_server YAML, MovingAI .map, or an image
"""

MINIMAL = "grid: {size: [4, 3], cell: 1}\nstart: [0, 0]\ngoal: [4, 3]\n"


def write(tmp_path: Path, text: str, name: str = "scn.yaml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def test_spec_example_parses(tmp_path):
    s = load_scenario(write(tmp_path, SPEC_EXAMPLE))
    assert s.name == "two-obstacles"
    assert s.grid == GridSpec((0.0, 0.0), (4.0, 3.0), 1.0)
    assert (s.grid_m, s.grid_n) == (4, 3)
    assert s.start == (0.0, 0.0) and s.goal == (4.0, 3.0)
    assert (s.start_node, s.goal_node) == ((0, 0), (4, 3))
    assert s.robot == Robot()
    assert s.robot.clearance == pytest.approx(0.20)
    assert [type(o) for o in s.obstacles] == [Circle, Rectangle, Polygon, Circle, Rectangle]
    assert s.obstacles[3].hidden and s.obstacles[4].appear_at == 5.0
    assert s.obstacles[4].vanish_at == 20.0
    assert s.mission is None and s.map is None
    assert s.source == tmp_path / "scn.yaml"
    assert len(s.obstacles_at(0.0)) == 3 and len(s.obstacles_at(6.0, include_hidden=True)) == 5


def test_defaults_documented(tmp_path):
    s = load_scenario(write(tmp_path, MINIMAL, "depot.yaml"))
    r = s.robot
    assert (r.radius, r.margin, r.track, r.wheel_radius, r.max_wheel_speed,
            r.max_wheel_accel) == (0.15, 0.05, 0.30, 0.05, 10.0, 20.0)
    assert r.camera == Camera(60.0, 2.0)
    assert s.name == "depot" and s.grid.origin == (0.0, 0.0) and s.obstacles == ()
    assert r.max_speed == pytest.approx(0.5)


def test_mission_on_a_map_takes_the_grid_from_the_map(tmp_path):
    (tmp_path / "maps").mkdir()
    # 6 x 4 pixels, all free (254), resolution 0.5 m, lower-left corner at (-2.25, 1.25)
    pixels = bytes([254] * 24)
    (tmp_path / "maps" / "depot.pgm").write_bytes(b"P5\n6 4\n255\n" + pixels)
    (tmp_path / "maps" / "depot.yaml").write_text(
        "image: depot.pgm\nresolution: 0.5\norigin: [-2.25, 1.25, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    s = load_scenario(write(tmp_path, """\
        mission: {waypoints: [[-2, 1.5], [0.5, 3.0], [-1, 2]], repeat: 2}
        map: maps/depot.yaml
        robot: {radius: 0, margin: 0, camera: {range: 5.0}}
        """))
    assert (s.grid_m, s.grid_n) == (5, 3)
    assert s.grid.origin == (-2.0, 1.5) and s.grid.cell == 0.5
    assert s.mission == Mission(((-2.0, 1.5), (0.5, 3.0), (-1.0, 2.0)), 2)
    assert len(s.route) == 6 and s.start is None
    assert s.map == (tmp_path / "maps" / "depot.yaml").resolve()
    assert s.occupancy is not None and s.occupancy.shape == (4, 6)
    assert s.robot.clearance == 0 and s.robot.camera.range == 5.0
    assert s.robot.camera.fov_deg == 60.0


def test_map_and_grid_together_is_an_error(tmp_path):
    (tmp_path / "m.map").write_text("type octile\nheight 2\nwidth 3\nmap\n...\n...\n")
    path = write(tmp_path, """\
        grid: {size: [2, 1], cell: 1}
        map: m.map
        start: [0, 0]
        goal: [2, 1]
        """)
    with pytest.raises(ConfigError, match="grid: expected no grid section when a map"):
        load_scenario(path)


def test_yaml_1_2_floats_and_from_dict():
    s = scenario_from_dict({"grid": {"size": [1, 1], "cell": 1e-1}, "start": [0, 0],
                            "goal": [1, 1]}, file="x.yaml")
    assert s.grid_m == 10 and s.name == "x"


def test_exponent_float_in_yaml(tmp_path):
    s = load_scenario(write(tmp_path, "grid: {size: [1, 1], cell: 1e-1}\nstart: [0, 0]\n"
                                      "goal: [1, 1]\n"))
    assert s.grid.cell == 0.1


BAD = [
    # (yaml text, key, expected fragment, found fragment)
    ("grid: {size: [4, 3], cell: 1\nstart: [0, 0]\n", "line 2, column 6", "valid YAML", "','"),
    ("- 1\n- 2\n", "top level", "a mapping of scenario keys", "[1, 2]"),
    ("", "top level", "a mapping", "empty"),
    (MINIMAL + "robotz: {}\n", "robotz", "one of the keys name, grid", "unknown key 'robotz'"),
    (MINIMAL + "robot: {wheel_radus: 1}\n", "robot.wheel_radus", "did you mean 'wheel_radius'",
     "unknown key"),
    (MINIMAL + "robot: {camera: {fov: 1}}\n", "robot.camera.fov", "fov_deg, range", "'fov'"),
    ("start: [0, 0]\ngoal: [1, 1]\n", "grid", "a grid section", "nothing (key missing)"),
    ("grid: {size: [4, 3]}\nstart: [0, 0]\ngoal: [4, 3]\n", "grid.cell", "cell size > 0",
     "nothing"),
    ("grid: {size: [4, 3], cell: 0}\nstart: [0, 0]\ngoal: [4, 3]\n", "grid.cell", "> 0", "0"),
    ("grid: {size: [-4, 3], cell: 1}\nstart: [0, 0]\ngoal: [4, 3]\n", "grid.size", "> 0", "-4"),
    ("grid: {size: [4, 3], cell: one}\nstart: [0, 0]\ngoal: [4, 3]\n", "grid.cell",
     "a finite number", "'one' (a string)"),
    ("grid: {size: [4, 3], cell: .nan}\nstart: [0, 0]\ngoal: [4, 3]\n", "grid.cell",
     "a finite number", "nan"),
    ("grid: {size: [4, .inf], cell: 1}\nstart: [0, 0]\ngoal: [4, 3]\n", "grid.size",
     "a finite number", "inf"),
    ("grid: {size: 4, cell: 1}\nstart: [0, 0]\ngoal: [4, 3]\n", "grid.size",
     "[size_x, size_y]", "4"),
    ("grid: {size: [4, 3.25], cell: 0.5}\nstart: [0, 0]\ngoal: [4, 3]\n", "grid.size",
     "size y a whole number", "3.25 / 0.5 = 6.5"),
    ("grid: {size: [4, 3], cell: 1}\nstart: [-0.5, 0]\ngoal: [4, 3]\n", "start",
     "a point inside the grid, x in [0, 4], y in [0, 3]", "[-0.5, 0]"),
    ("grid: {size: [4, 3], cell: 1}\nstart: [0, 0]\ngoal: [5, 3]\n", "goal",
     "inside the grid", "[5, 3]"),
    (MINIMAL + "start_heading: east\n", "start_heading", "a finite number (rad)", "'east'"),
    (MINIMAL + "goal_heading: .nan\n", "goal_heading", "a finite number (rad)", "nan"),
    (MINIMAL + "start_headng: 1\n", "start_headng", "did you mean 'start_heading'?",
     "unknown key"),
    ("grid: {size: [4, 3], cell: 1}\nmission: {waypoints: [[0, 0], [4, 3]]}\n"
     "goal_heading: 1\n", "goal_heading", "no heading with a mission", "1"),
    ("grid: {size: [4, 3], cell: 1}\nstart: [0, 0, 0]\ngoal: [4, 3]\n", "start",
     "two finite numbers", "[0, 0, 0]"),
    ("grid: {size: [4, 3], cell: 1}\nstart: [0, 0]\n", "goal", "since start is given",
     "nothing"),
    ("grid: {size: [4, 3], cell: 1}\n", "start", "start and goal points [x, y], or a mission",
     "nothing"),
    (MINIMAL + "mission: {waypoints: [[0, 0], [4, 3]]}\n", "mission",
     "either start/goal or a mission", "together with start"),
    ("grid: {size: [4, 3], cell: 1}\nmission: {waypoints: [[0, 0]]}\n", "mission.waypoints",
     ">= 2 waypoints", "[[0, 0]]"),
    ("grid: {size: [4, 3], cell: 1}\nmission: {waypoints: [[0, 0], [1, 1]], repeat: 1.5}\n",
     "mission.repeat", "an integer >= 1", "1.5"),
    ("grid: {size: [4, 3], cell: 1}\nmission: {waypoints: [[0, 0], [1, 1.2]]}\n",
     "mission.waypoints[1]", "lie on a node", "[1, 1.2]"),
    (MINIMAL + "robot: {track: 0}\n", "robot.track", "> 0", "0"),
    (MINIMAL + "robot: {radius: -0.1}\n", "robot.radius", ">= 0", "-0.1"),
    (MINIMAL + "robot: {camera: {fov_deg: 0}}\n", "robot.camera.fov_deg", "> 0 and <= 360", "0"),
    (MINIMAL + "robot: {camera: {fov_deg: 361}}\n", "robot.camera.fov_deg", "<= 360", "361"),
    (MINIMAL + "robot: {camera: {range: -1}}\n", "robot.camera.range", "> 0", "-1"),
    (MINIMAL + "robot: {max_wheel_speed: true}\n", "robot.max_wheel_speed", "a finite number",
     "true (a boolean)"),
    (MINIMAL + "obstacles: {type: circle}\n", "obstacles", "a list of obstacles",
     "a mapping with keys"),
    (MINIMAL + "obstacles:\n  - {type: circle, center: [1, 1], radius: 0.1}\n"
     "  - {type: circle, center: [1, 1]}\n", "obstacles[1].radius", "a required radius",
     "nothing"),
    (MINIMAL + "obstacles:\n  - {type: circle, center: [1, 1], radius: 0.1}\n"
     "  - {type: circle, center: [1, 1], radius: 0.1}\n"
     "  - {type: circle, center: [1, 1], radius: -2}\n", "obstacles[2].radius", "> 0", "-2"),
    (MINIMAL + "obstacles:\n  - {type: hexagon, center: [1, 1]}\n", "obstacles[0].type",
     "one of circle, rectangle, polygon", "'hexagon'"),
    (MINIMAL + "obstacles:\n  - {center: [1, 1]}\n", "obstacles[0].type", "obstacle type",
     "nothing"),
    (MINIMAL + "obstacles:\n  - {type: circle, center: [1, 1], radius: 1, min: [0, 0]}\n",
     "obstacles[0].min", "one of the keys type, hidden, appear_at, vanish_at, center, radius",
     "unknown key 'min'"),
    (MINIMAL + "obstacles:\n  - {type: rectangle, min: [1, 1], max: [2, 1]}\n",
     "obstacles[0].max", "both coordinates greater", "[2, 1]"),
    (MINIMAL + "obstacles:\n  - {type: polygon, points: [[0, 0], [1, 1], [1, 0], [0, 1]]}\n",
     "obstacles[0].points", "simple (non-self-intersecting) polygon", "Self-intersection"),
    (MINIMAL + "obstacles:\n  - {type: polygon, points: [[0, 0], [1, 1]]}\n",
     "obstacles[0].points", ">= 3 vertices", "[[0, 0], [1, 1]]"),
    (MINIMAL + "obstacles:\n  - {type: polygon, points: [[0, 0], [1, 1], [1]]}\n",
     "obstacles[0].points[2]", "two finite numbers", "[1]"),
    (MINIMAL + "obstacles:\n  - {type: circle, center: [1, 1], radius: 1, appear_at: 5, "
     "vanish_at: 2}\n", "obstacles[0].vanish_at", "a time after appear_at = 5 s", "2"),
    (MINIMAL + "obstacles:\n  - {type: circle, center: [1, 1], radius: 1, hidden: maybe}\n",
     "obstacles[0].hidden", "true or false", "'maybe'"),
    (MINIMAL + "map: no/such/map.yaml\n", "map", "an existing map file", "no/such/map.yaml"),
    (MINIMAL + "name: 7\n", "name", "a string", "7"),
    (MINIMAL + "goal: [1, 1]\n", "line 4", "unique keys", "duplicate key 'goal' (first at line 3)"),
]


@pytest.mark.parametrize("text, key, expected, found", BAD, ids=[b[1] for b in BAD])
def test_error_message_names_file_key_expected_found(tmp_path, text, key, expected, found):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}: {key}: expected "), msg
    # split at the *last* ", found " so that expected texts may contain commas
    head, tail = msg.rsplit(", found ", 1)
    assert expected in head, msg
    assert found in tail, msg
    assert info.value.file == str(path) and info.value.key == key


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_scenario(tmp_path / "nope.yaml")


def test_start_inside_obstacle_is_not_a_load_error(tmp_path):
    text = MINIMAL + "obstacles:\n  - {type: circle, center: [0, 0], radius: 0.5}\n"
    s = load_scenario(write(tmp_path, text))
    assert s.start_node == (0, 0)


def test_python_construction_validates():
    g = GridSpec((0, 0), (4, 3), 1)
    with pytest.raises(InputError, match="start: expected a point inside the grid"):
        Scenario("x", g, start=(-0.5, 0), goal=(4, 3))
    with pytest.raises(InputError, match="goal_heading"):
        Scenario("x", g, start=(0.5, 0), goal=(4, 3), goal_heading=float("inf"))
    with pytest.raises(InputError, match="start_heading: expected no heading with a mission"):
        Scenario("x", g, mission=Mission(((0, 0), (1, 1))), start_heading=0.0)
    with pytest.raises(InputError, match="both"):
        Scenario("x", g, start=(0, 0), goal=(4, 3), mission=Mission(((0, 0), (1, 1))))
    with pytest.raises(InputError, match="size"):
        GridSpec((0, 0), (4, 3), 0.7)
    with pytest.raises(InputError, match="fov_deg"):
        Camera(fov_deg=400)
    assert GridSpec.from_segments(5, 3, 0.5, (-2, 1.5)).node_of((0.5, 3.0)) == (5, 3)


def test_start_and_goal_anywhere_with_headings(tmp_path):
    text = ("grid: {origin: [-1.975, -0.975], size: [4, 3], cell: 0.5}\n"
            "start: [-1.5, -0.5]\ngoal: [1.3, 1.71]\nstart_heading: -1.5\ngoal_heading: 3\n")
    s = load_scenario(write(tmp_path, text))
    assert s.start == (-1.5, -0.5) and s.goal == (1.3, 1.71)
    assert (s.start_heading, s.goal_heading) == (-1.5, 3.0)
    assert s.start_node == (1, 1)  # the nearest node: (-1.475, -0.475)
    assert s.goal_node == (7, 5)  # (1.525, 1.525)
    assert load_scenario(write(tmp_path, MINIMAL)).start_heading is None
