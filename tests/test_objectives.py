"""The objective registry: what each objective optimises, on cases where it matters."""

from __future__ import annotations

import numpy as np
import pytest

import prfplan
from prfplan.curve import GeometryChecker
from prfplan.errors import InputError
from prfplan.planner.defaults import PAPER_PIPELINE
from prfplan.planner.objectives import OBJECTIVES, get_objective
from prfplan.world import Circle, Rectangle
from prfplan.world.scenario import GridSpec, Robot, Scenario


def scenario(obstacles, m=8, n=6, cell=0.5):
    return Scenario("t", GridSpec.from_segments(m, n, cell), (0.0, 0.0), (m * cell, n * cell),
                    Robot(radius=0.1, margin=0.0), tuple(obstacles))


def node_clearance_min(result, obstacles) -> float:
    return float(GeometryChecker(obstacles).distance(result.nodes).min())


OBSTACLES = [Circle((1.5, 1.5), 0.3), Rectangle((2.6, 0.3), (3.0, 1.2)),
             Circle((1.0, 2.4), 0.25)]


def test_registry_and_unknown_name():
    assert set(OBJECTIVES) == {"vertices", "clearance", "length", "time", "genetic"}
    with pytest.raises(InputError, match="objective: expected one of"):
        get_objective("fastest")
    with pytest.raises(InputError, match="objective"):
        prfplan.plan(scenario(OBSTACLES), objective="fastest")


def test_vertices_is_the_paper_default():
    a = prfplan.plan(scenario(OBSTACLES))
    b = prfplan.plan(scenario(OBSTACLES), objective="vertices")
    assert a.engine == b.engine and a.metrics["index"] == b.metrics["index"]


def test_clearance_objective_maximises_the_bottleneck():
    sc = scenario(OBSTACLES)
    base = prfplan.plan(sc, **PAPER_PIPELINE)
    safe = prfplan.plan(sc, objective="clearance", **PAPER_PIPELINE)
    assert safe.status == "ok"
    assert node_clearance_min(safe, OBSTACLES) >= node_clearance_min(base, OBSTACLES) - 1e-12
    # brute force over every feasible path: none keeps a larger minimum node clearance
    from prfplan.engine import moves_to_nodes
    from prfplan.grid import frame_for
    from prfplan.grid.obprf import grid_from_scenario
    from prfplan.ranking import sorted_paths

    grid = grid_from_scenario(sc)
    frame = frame_for(sc.start_node, sc.goal_node)
    vector = sorted_paths(frame.lattice(grid))
    checker = GeometryChecker(OBSTACLES)
    best = max(float(checker.distance(grid.node_xy(frame.to_grid(moves_to_nodes(mv)))).min())
               for mv in vector.moves())
    assert node_clearance_min(safe, OBSTACLES) == pytest.approx(best)


@pytest.mark.parametrize("name", ["length", "time"])
def test_rerank_objectives_pick_the_best_certified_candidate(name):
    sc = scenario(OBSTACLES)
    default = prfplan.plan(sc, max_candidates=8)
    chosen = prfplan.plan(sc, objective=name, max_candidates=8)
    assert chosen.status == "ok" and chosen.metrics["collision_free"]
    if name == "length":
        assert chosen.metrics["curve_length"] <= default.metrics["curve_length"] + 1e-9
    else:
        from prfplan.robot.model import DiffDrive
        from prfplan.trajectory.profile import traversal_time

        drive = DiffDrive.from_robot(sc.robot)
        assert traversal_time(chosen.curve, drive) <= traversal_time(default.curve, drive) + 1e-6


def test_objectives_on_a_grid_source():
    occ = np.zeros((12, 16), bool)
    occ[3:6, 4:7] = True
    grid = prfplan.Grid.from_occupancy(occ, cell=0.25)
    for name in OBJECTIVES:
        result = prfplan.plan(grid, (0.0, 0.0), (3.75, 2.75), objective=name)
        assert result.status == "ok" and result.metrics["collision_free"], name


def test_genetic_objective_is_never_longer_than_the_length_objective():
    for sc in (scenario(OBSTACLES), scenario([Rectangle((1.2, 0.8), (2.2, 1.6))], m=7, n=5)):
        by_length = prfplan.plan(sc, objective="length", max_candidates=8)
        by_ga = prfplan.plan(sc, objective="genetic")
        assert by_ga.status == "ok" and by_ga.metrics["collision_free"]
        if by_length.metrics["pieces"] == 1 and by_ga.metrics["pieces"] == 1:
            assert by_ga.metrics["curve_length"] <= by_length.metrics["curve_length"] + 1e-9


def test_time_objective_for_a_point_robot_uses_the_default_drive():
    # A Grid without robot plans for a point robot: the time objective must time the
    # candidates with the default differential drive (it raised InputError before).
    from prfplan.robot.model import DiffDrive
    from prfplan.trajectory.profile import traversal_time

    grid = prfplan.Grid.from_occupancy(np.zeros((5, 7), bool), cell=0.5)
    default = prfplan.plan(grid, (0.0, 0.0), (3.0, 2.0), max_candidates=8)
    chosen = prfplan.plan(grid, (0.0, 0.0), (3.0, 2.0), objective="time", max_candidates=8)
    assert chosen.status == "ok" and chosen.metrics["candidates_tried"] > 1
    drive = DiffDrive()
    assert traversal_time(chosen.curve, drive) <= traversal_time(default.curve, drive) + 1e-6


def test_time_objective_with_a_point_robot():
    """A radius-0 robot has a drive too: ``objective="time"`` ranks its candidates (it
    raised InputError on ``radius`` before; seen on den312d (46,40)->(52,37))."""
    point_robot = Scenario("t", GridSpec.from_segments(8, 6, 0.5), (0.0, 0.0), (4.0, 3.0),
                           Robot(radius=0.0, margin=0.0), tuple(OBSTACLES))
    by_time = prfplan.plan(point_robot, objective="time")
    by_length = prfplan.plan(point_robot, objective="length")
    assert by_time.ok and by_length.ok
    assert node_clearance_min(by_time, OBSTACLES) >= 0.0
    # both rank the same certified candidates: none is shorter than the length objective's
    assert by_time.metrics["curve_length"] >= by_length.metrics["curve_length"] - 1e-9
