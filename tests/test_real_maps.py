"""End to end on the shared real maps: MovingAI .scen pairs and ROS map_server maps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import prfplan
from prfplan.cli.main import main
from prfplan.curve import GeometryChecker
from prfplan.grid.inflate import grid_from_occupancy_map
from prfplan.world.maps import load_movingai_map, load_movingai_scen, load_ros_map

MAPS = Path(__file__).resolve().parents[1] / ".." / "shared" / "maps"
needs_maps = pytest.mark.skipif(not MAPS.is_dir(), reason="../shared/maps not present")

SCEN = [
    ("random-32-32-20", "random-32-32-20-random-1"),
    ("room-32-32-4", "room-32-32-4-even-10"),
    ("maze-32-32-2", "maze-32-32-2-even-10"),
    ("den312d", "den312d-even-10"),
    ("warehouse-10-20-10-2-1", "warehouse-10-20-10-2-1-even-10"),
]


def independent_clearance(grid, result) -> float:
    """Distance of densely sampled pieces to the blocked squares (geometric checker)."""
    points = np.vstack([p.evaluate(np.linspace(0, 1, 64 * max(p.degree, 1) + 1))
                        for p in result.pieces])
    return GeometryChecker([grid]).check(points).min_distance


@needs_maps
@pytest.mark.parametrize("name,scen", SCEN)
def test_scen_pairs_are_solved_collision_free_and_short(name, scen):
    omap = load_movingai_map(MAPS / "movingai" / f"{name}.map")
    entries = load_movingai_scen(MAPS / "movingai" / f"{scen}.scen", omap)
    grid = grid_from_occupancy_map(omap)
    picks = entries[:: max(1, len(entries) // 6)][:6]
    ratios = []
    for entry in picks:
        start, goal = grid.node_xy([entry.start])[0], grid.node_xy([entry.goal])[0]
        result = prfplan.plan(grid, start, goal)
        assert result.status == "ok", (name, entry.line, result.status)
        assert result.metrics["collision_free"]
        if result.pieces:
            assert independent_clearance(grid, result) >= 0.0
        np.testing.assert_allclose(result.curve[0], start)
        np.testing.assert_allclose(result.curve[-1], goal)
        if entry.optimal_length > 0:
            ratios.append(result.metrics["curve_length"] / entry.optimal_length)
    assert np.median(ratios) <= 1.05



@needs_maps
@pytest.mark.parametrize("start,goal", [((31.0, 22.0), (27.0, 9.0)), ((11.0, 21.0), (5.0, 1.0)),
                                        ((18.0, 7.0), (28.0, 24.0))])
def test_the_curve_follows_the_optimum_where_a_leg_goes_round_the_other_side(start, goal):
    """On legs cut along the exact optimum, a leg's PRF path may pass an obstacle inside its
    corridor on the other side (here: random-32-32-20, whose curves along the PRF route
    were 1.11-1.16x the optimum); the curve still follows the optimum's side."""
    from prfplan.grid.exact import ExactReference
    from prfplan.planner.optimal import exact_reference
    from prfplan.planner.relax import same_way_round
    from prfplan.planner.world import resolve_world

    omap = load_movingai_map(MAPS / "movingai" / "random-32-32-20.map")
    grid = grid_from_occupancy_map(omap)
    result = prfplan.plan(grid, start, goal)
    assert result.ok and result.metrics["legs_from"] == "optimal"
    assert result.metrics["curve"] == "smooth" and result.metrics["collision_free"]
    assert independent_clearance(grid, result) >= -1e-9
    exact = ExactReference(np.array(omap.blocked)).path(start, goal).length
    assert result.metrics["curve_length"] <= 1.06 * exact
    closed = exact_reference(grid).path(start, goal).points
    world = resolve_world(grid, start, goal, None, None, None)
    assert not same_way_round(world, result.nodes, closed)  # the PRF route: the other side

@needs_maps
def test_ros_depot_plans_with_robot_clearance():
    omap = load_ros_map(MAPS / "ros" / "nav2_depot" / "depot.yaml")
    grid = grid_from_occupancy_map(omap)
    robot = prfplan.Robot(radius=0.2, margin=0.05)
    start, goal = grid.snap((2.0, 2.0)), grid.snap((20.0, 10.0))
    result = prfplan.plan(grid, start, goal, robot=robot)
    assert result.status == "ok" and result.metrics["collision_free"]
    # min_clearance is the gap from the robot's circle: at least the margin
    assert result.metrics["min_clearance"] >= 0.05 - 1e-9
    assert independent_clearance(grid, result) >= 0.25 - 1e-6


def test_asymmetric_ros_map_orientation_and_plan(tmp_path):
    # 5 x 4 pixels; a wall of occupied pixels in image column 2, rows 0..2 (image row 0 is
    # the TOP), so in the world the wall spans y = 1..3 cells and the gap is at the bottom.
    pixels = np.full((4, 5), 254, np.uint8)
    pixels[0:3, 2] = 0
    (tmp_path / "m.pgm").write_bytes(b"P5\n5 4\n255\n" + pixels.tobytes())
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 1.0\norigin: [10.0, -5.0, 0]\n"
                                     "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    omap = load_ros_map(tmp_path / "m.yaml")
    grid = grid_from_occupancy_map(omap)
    assert grid.origin == (10.5, -4.5)
    assert grid.occupied[1:4, 2].all() and not grid.occupied[0, 2]
    result = prfplan.plan(tmp_path / "m.yaml", (10.5, -1.5), (14.5, -1.5))
    assert result.status == "ok"
    # the only way round the wall is the free bottom row (world y = -4.5)
    assert result.nodes[:, 1].min() == pytest.approx(-4.5)
    assert result.metrics["legs"] >= 2


BAD_MAPS = {
    "truncated.pgm": b"P5\n4 4\n255\n" + bytes(5),
    "badmagic.pgm": b"P9\n4 4\n255\n" + bytes(16),
    "huge.pgm": b"P5\n100000 100000\n255\n" + bytes(16),
}


@pytest.mark.parametrize("image,needle", [("truncated.pgm", "truncated.pgm"),
                                          ("badmagic.pgm", "badmagic.pgm"),
                                          ("huge.pgm", "huge.pgm")])
def test_bad_map_files_give_one_line(tmp_path, capsys, image, needle):
    (tmp_path / image).write_bytes(BAD_MAPS[image])
    (tmp_path / "m.yaml").write_text(f"image: {image}\nresolution: 0.05\norigin: [0, 0, 0]\n"
                                     "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.2\n")
    out = tmp_path / "plan.json"
    code = main(["plan", str(tmp_path / "m.yaml"), "--start", "0,0", "--goal", "0.1,0.1",
                 "--json", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and needle in err
    assert not out.exists()


def test_nan_origin_and_mismatched_scen(tmp_path, capsys):
    (tmp_path / "m.pgm").write_bytes(b"P5\n2 2\n255\n" + bytes([254] * 4))
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.05\norigin: [.nan, 0, 0]\n"
                                     "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.2\n")
    code = main(["plan", str(tmp_path / "m.yaml"), "--start", "0,0", "--goal", "0,0"])
    err = capsys.readouterr().err
    assert code == 2 and "origin" in err and err.count("\n") == 1
    (tmp_path / "a.map").write_text("type octile\nheight 2\nwidth 2\nmap\n..\n..\n")
    (tmp_path / "a.scen").write_text("version 1\n0\ta.map\t3\t2\t0\t0\t1\t1\t1.4\n")
    with pytest.raises(prfplan.ConfigError, match="a.scen"):
        load_movingai_scen(tmp_path / "a.scen", load_movingai_map(tmp_path / "a.map"))


def test_scenario_on_a_map_with_extra_obstacles_plans_and_drives(tmp_path):
    from prfplan.sim import simulate

    pixels = np.full((20, 30), 254, np.uint8)  # 30 x 20 cells of 0.1 m, all free ...
    pixels[5:15, 12] = 0  # ... but a wall in image column 12 (world x = 1.2 m)
    (tmp_path / "room.pgm").write_bytes(b"P5\n30 20\n255\n" + pixels.tobytes())
    (tmp_path / "room.yaml").write_text("image: room.pgm\nresolution: 0.1\n"
                                        "origin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                                        "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    (tmp_path / "s.yaml").write_text(
        "name: room\nmap: room.yaml\nstart: [0.25, 0.95]\ngoal: [2.75, 0.95]\n"
        "robot: {radius: 0.1, margin: 0.02}\n"
        "obstacles:\n  - {type: circle, center: [2.0, 0.5], radius: 0.15}\n")
    scenario = prfplan.load_scenario(tmp_path / "s.yaml")
    assert scenario.grid.cell == 0.1 and scenario.grid.origin == (0.05, 0.05)
    result = prfplan.plan(scenario)
    assert result.status == "ok" and result.metrics["collision_free"]
    assert result.metrics["min_clearance"] >= 0.02 - 1e-9  # the gap: at least the margin
    wall = GeometryChecker([grid_from_occupancy_map(scenario.occupancy)])
    circle = GeometryChecker([prfplan.Circle((2.0, 0.5), 0.15)])
    dense = np.vstack([p.evaluate(np.linspace(0, 1, 400)) for p in result.pieces])
    assert wall.check(dense).min_distance >= 0.12 - 1e-6
    assert circle.check(dense).min_distance >= 0.12 - 1e-6
    run = simulate(scenario)
    assert run.status == "reached" and run.metrics["collisions"] == 0
