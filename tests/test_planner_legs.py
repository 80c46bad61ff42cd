"""legs="optimal": monotone legs along the exact Euclidean optimum (planner/optimal.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely

from prfplan.errors import InputError
from prfplan.grid.exact import ExactReference
from prfplan.grid.inflate import grid_from_occupancy_map
from prfplan.grid.lattice import Grid
from prfplan.grid.route import monotone_path_exists
from prfplan.io import to_jsonable
from prfplan.planner import plan
from prfplan.planner.defaults import AUTO_MAX_NODES, EXACT_LEGS_MAX_NODES, PAPER_PIPELINE
from prfplan.planner.optimal import (
    clear_cache,
    exact_reference,
    optimal_legs,
    pinch_closed,
    snap_candidates,
)
from prfplan.planner.options import PlanOptions
from prfplan.world.maps import load_movingai_map, load_movingai_scen
from prfplan.world.scenario import Robot

MAPS = Path(__file__).resolve().parents[1] / ".." / "shared" / "maps" / "movingai"
needs_maps = pytest.mark.skipif(not MAPS.is_dir(), reason="../shared/maps not present")

MOVINGAI = [
    ("random-32-32-20", "random-32-32-20-random-1"),
    ("room-32-32-4", "room-32-32-4-even-10"),
    ("maze-32-32-2", "maze-32-32-2-even-10"),
    ("den312d", "den312d-even-10"),
    ("warehouse-10-20-10-2-1", "warehouse-10-20-10-2-1-even-10"),
    ("Berlin_1_256", "Berlin_1_256-even-10"),
]


def wall_grid() -> tuple[Grid, np.ndarray, np.ndarray]:
    """A wall across the pair's box, gaps above and below it: the Manhattan route takes
    the gap the Euclidean optimum does not."""
    occ = np.zeros((14, 20), bool)
    occ[2:10, 10] = True
    grid = Grid.from_occupancy(occ)
    start, goal = grid.node_xy([(8, 9), (19, 2)])
    return grid, start, goal


def blocked_squares(grid: Grid):
    j, i = np.nonzero(np.asarray(grid.occupied))
    centres = grid.node_xy(np.column_stack((i, j)))
    h = 0.5 * grid.cell
    return shapely.box(centres[:, 0] - h, centres[:, 1] - h, centres[:, 0] + h,
                       centres[:, 1] + h)


def assert_point_collision_free(grid: Grid, result) -> None:
    """No dense sample of the returned pieces inside a blocked square's interior."""
    pts = np.vstack([p.evaluate(np.linspace(0.0, 1.0, 400)) for p in result.pieces])
    union = shapely.union_all(blocked_squares(grid))
    inside = shapely.contains_xy(union, pts[:, 0], pts[:, 1])
    assert not inside.any(), pts[inside][:3]


# ------------------------------------------------------------------------------ options


def test_legs_option_is_validated_and_defaults_to_auto():
    assert PlanOptions().legs == "auto" and PlanOptions().curve == "auto"
    assert PlanOptions().for_grid(AUTO_MAX_NODES) == PlanOptions(curve="smooth", legs="optimal")
    assert PlanOptions().for_grid(AUTO_MAX_NODES, squares=False) == \
        PlanOptions(curve="smooth", legs="manhattan")  # shapes: the exact optimum is not theirs
    assert PlanOptions().for_grid(AUTO_MAX_NODES + 1) == PlanOptions(**PAPER_PIPELINE)
    chosen = PlanOptions(curve="bspline", legs="manhattan")
    assert chosen.for_grid(10) is chosen  # only auto is resolved
    assert PlanOptions(legs="optimal").legs == "optimal"
    for bad in ("euclidean", "", None, 1):
        with pytest.raises(InputError, match="legs"):
            PlanOptions(legs=bad)
    with pytest.raises(InputError, match="legs"):
        plan(Grid.from_occupancy(np.zeros((3, 3), bool)), (0.0, 0.0), (2.0, 2.0), legs="x")


def test_legs_from_is_the_last_metric():
    grid, start, goal = wall_grid()
    default = plan(grid, start, goal)
    assert list(default.metrics)[-5:] == ["legs_from", "start_node", "goal_node",
                                          "heading_met", "corners"]  # fields are appended
    assert default.metrics["legs_from"] == "optimal"  # auto, on a small grid
    assert default.to_json()["metrics"]["legs_from"] == "optimal"
    assert plan(grid, start, goal, legs="manhattan").metrics["legs_from"] == "manhattan"


# ------------------------------------------------------------------------------ geometry


def test_pinch_closed_joins_diagonal_pairs_only():
    occ = np.zeros((3, 3), bool)
    occ[0, 0] = occ[1, 1] = True  # a pinch at corner (1, 1)
    out = pinch_closed(occ)
    assert out.shape == (6, 6)
    assert out.sum() == 2 * 4 + 1  # one quarter-square added
    assert np.array_equal(out[::2, ::2], occ)
    assert out[1, 2]  # the quarter of square (1, 0) at the corner
    free = np.zeros((3, 3), bool)
    assert not pinch_closed(free).any()
    two = np.zeros((2, 2), bool)
    two[0, 1] = two[1, 0] = True
    assert pinch_closed(two).sum() == 9


def test_snap_candidates_prefer_the_outer_side_of_the_turn():
    fault = np.zeros((4, 4), bool)
    fault[1, 1] = True  # square (1, 1) spans cell coordinates [1, 2] x [1, 2]
    # a taut path turning left around its top-right corner (2, 2): outer side up-right
    prev, corner, nxt = np.array([3.0, 0.0]), np.array([2.0, 2.0]), np.array([0.0, 3.0])
    best = snap_candidates(fault, prev, corner, nxt)
    assert best[0] == (2, 2)
    assert (1, 1) not in best  # a fault
    assert set(best) == {(1, 2), (2, 1), (2, 2)}


def test_exact_reference_is_cached_by_grid_content():
    clear_cache()
    grid, _start, _goal = wall_grid()
    ref = exact_reference(grid)
    assert isinstance(ref, ExactReference)
    same = Grid.from_occupancy(np.asarray(grid.occupied).copy())
    assert exact_reference(same) is ref
    other = Grid.from_occupancy(np.zeros((14, 20), bool))
    assert exact_reference(other) is not ref
    side = int(np.sqrt(EXACT_LEGS_MAX_NODES)) + 1
    assert exact_reference(Grid(side, side)) is None


def test_optimal_legs_chain_and_each_has_a_monotone_path_in_its_corridor():
    grid, start, goal = wall_grid()
    s, g = grid.node_of(start), grid.node_of(goal)
    legs = optimal_legs(grid, s, g)
    assert legs is not None and len(legs) >= 2
    assert legs[0][0] == s and legs[-1][1] == g
    for (_a, b, _g), (c, _d, _h) in zip(legs[:-1], legs[1:], strict=True):
        assert b == c
    for a, b, leg_grid in legs:
        assert leg_grid.fault.shape == grid.fault.shape
        assert not (grid.fault & ~leg_grid.fault).any()  # only faults added
        assert monotone_path_exists(leg_grid, a, b)


# ------------------------------------------------------------------------------ small maps


@pytest.mark.parametrize("curve", ["smooth", "bezier"])
def test_wall_with_far_gap_optimal_is_clearly_shorter(curve):
    grid, start, goal = wall_grid()
    manhattan = plan(grid, start, goal, curve=curve, legs="manhattan")
    optimal = plan(grid, start, goal, curve=curve, legs="optimal")
    assert manhattan.status == optimal.status == "ok"
    assert optimal.metrics["legs_from"] == "optimal"
    assert optimal.metrics["collision_free"]
    exact = ExactReference(grid.occupied, grid.cell, grid.origin).path(start, goal).length
    assert optimal.metrics["curve_length"] <= 0.92 * manhattan.metrics["curve_length"]
    assert optimal.metrics["curve_length"] <= 1.15 * exact
    np.testing.assert_array_equal(optimal.curve[0], start)
    np.testing.assert_array_equal(optimal.curve[-1], goal)
    assert_point_collision_free(grid, optimal)


def test_free_grid_optimal_is_one_straight_leg():
    grid = Grid.from_occupancy(np.zeros((6, 9), bool))
    start, goal = grid.node_xy([(0, 0), (8, 5)])
    result = plan(grid, start, goal, curve="smooth", legs="optimal")
    assert result.status == "ok" and result.metrics["legs"] == 1
    assert result.metrics["legs_from"] == "optimal"
    assert result.metrics["curve_length"] == pytest.approx(np.hypot(8.0, 5.0))


def test_unreachable_goal_falls_back_and_fails_cleanly():
    occ = np.zeros((5, 5), bool)
    occ[:, 2] = True
    grid = Grid.from_occupancy(occ)
    start, goal = grid.node_xy([(0, 0), (4, 4)])
    result = plan(grid, start, goal, legs="optimal")
    assert result.status == "no_path"
    assert result.metrics["legs_from"] == "manhattan"


def test_large_grid_plans_manhattan_legs():
    side = int(np.sqrt(EXACT_LEGS_MAX_NODES)) + 1
    grid = Grid(side, side)
    start, goal = grid.node_xy([(0, 0), (3, 2)])
    result = plan(grid, start, goal, legs="optimal")
    assert result.status == "ok"
    assert result.metrics["legs_from"] == "manhattan"


# ------------------------------------------------------------------------------ MovingAI


def _queries(per_map: int):
    for name, scen in MOVINGAI:
        omap = load_movingai_map(MAPS / f"{name}.map")
        entries = load_movingai_scen(MAPS / f"{scen}.scen", omap)
        grid = grid_from_occupancy_map(omap)
        ref = ExactReference(grid.occupied, grid.cell, grid.origin)
        step = max(1, len(entries) // per_map)
        for entry in entries[step // 2::step][:per_map]:
            start, goal = grid.node_xy([entry.start])[0], grid.node_xy([entry.goal])[0]
            yield name, grid, start, goal, ref.path(start, goal).length


@needs_maps
def test_movingai_optimal_legs_follow_the_optimum():
    ratios: dict[str, list[float]] = {"manhattan": [], "optimal": []}
    for name, grid, start, goal, exact in _queries(6):
        for legs, ratio in ratios.items():
            result = plan(grid, start, goal, curve="smooth", legs=legs)
            assert result.status == "ok", (name, legs)
            np.testing.assert_array_equal(result.curve[0], start)
            np.testing.assert_array_equal(result.curve[-1], goal)
            np.testing.assert_array_equal(result.pieces[0].start, start)
            np.testing.assert_array_equal(result.pieces[-1].end, goal)
            if legs == "optimal":
                assert result.metrics["legs_from"] == "optimal", name
                assert_point_collision_free(grid, result)
            ratio.append(result.metrics["curve_length"] / exact)
    assert len(ratios["optimal"]) == 36
    assert min(ratios["optimal"]) >= 1.0 - 1e-9
    assert np.median(ratios["optimal"]) <= np.median(ratios["manhattan"])
    assert max(ratios["optimal"]) <= 1.3  # the issue saw 1.568 (smooth, Manhattan legs)


def test_robot_with_clearance_plans_on_the_grown_faults():
    grid, start, goal = wall_grid()
    robot = Robot(radius=0.3, margin=0.0)
    result = plan(grid, start, goal, curve="smooth", legs="optimal", robot=robot)
    assert result.status == "ok"
    assert result.metrics["legs_from"] == "optimal"
    assert result.metrics["collision_free"]
    pts = np.vstack([p.evaluate(np.linspace(0.0, 1.0, 400)) for p in result.pieces])
    tree = shapely.STRtree(blocked_squares(grid))
    _idx, dist = tree.query_nearest(shapely.points(pts), return_distance=True,
                                    all_matches=False)
    assert float(dist.min()) >= 0.3 - 1e-9
    manhattan = plan(grid, start, goal, curve="smooth", robot=robot)
    assert result.metrics["curve_length"] <= manhattan.metrics["curve_length"]


def test_cli_plan_legs_flag(tmp_path, capsys):
    import json

    from prfplan.cli.main import main

    rows = ["." * 20 for _ in range(14)]
    rows = [r[:10] + "@" + r[11:] if 2 <= 13 - k <= 9 else r for k, r in enumerate(rows)]
    path = tmp_path / "wall.map"
    path.write_text("type octile\nheight 14\nwidth 20\nmap\n" + "\n".join(rows) + "\n")
    out = tmp_path / "p.json"
    argv = ["plan", str(path), "--start", "8,9", "--goal", "19,2", "--json", str(out)]
    assert main([*argv, "--legs", "optimal", "--curve", "smooth"]) == 0
    optimal = json.loads(out.read_text())["metrics"]
    assert main([*argv, "--paper"]) == 0
    manhattan = json.loads(out.read_text())["metrics"]
    assert main(argv) == 0
    default = json.loads(out.read_text())["metrics"]
    capsys.readouterr()
    assert optimal["legs_from"] == "optimal" and manhattan["legs_from"] == "manhattan"
    assert manhattan["curve"] == "bezier" and optimal["curve"] == "smooth"
    assert default == {**optimal, **{k: default[k] for k in default if "seconds" in k}}
    assert main([*argv, "--paper", "--curve", "smooth"]) == 2  # one line, no traceback
    assert "--paper" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main([*argv, "--legs", "euclid"])
    capsys.readouterr()


@needs_maps
def test_corners_are_reported_with_unbounded_curvature():
    """room-32-32-4 (9, 22) -> (25, 2), multinomial moves: a corner piece shrinks onto the
    node where two legs meet at a right angle.  The plan says so: ``corners`` counts the
    tangent jump and ``max_curvature`` is unbounded (it reported the pieces' 1.41 before)."""
    grid = grid_from_occupancy_map(load_movingai_map(MAPS / "room-32-32-4.map"))
    result = plan(grid, tuple(grid.node_xy((9, 22))), tuple(grid.node_xy((25, 2))),
                  robot=Robot(radius=0.0, margin=0.0), moves="multinomial", **PAPER_PIPELINE)
    assert result.ok and result.metrics["corners"] >= 1
    assert result.metrics["max_curvature"] == float("inf")
    assert to_jsonable(result.to_json())["metrics"]["max_curvature"] is None  # JSON: null


def test_exact_route_is_used_only_on_the_prf_routes_side_of_each_obstacle():
    from prfplan.planner.optimal import obstacle_points
    from prfplan.planner.relax import same_way_round, taut_route
    from prfplan.planner.world import world_from_grid

    grid, start, goal = wall_grid()
    points = obstacle_points(grid)
    assert points.shape == (1, 2)  # the one wall
    assert grid.occupied[int(points[0, 1]), int(points[0, 0])]
    world = world_from_grid(grid, [tuple(start), tuple(goal)])
    exact = exact_reference(grid).path(start, goal).points  # over the wall's top end
    below = np.array([start, [8.0, 1.0], [11.0, 1.0], goal])  # round its bottom end
    above = np.array([start, [9.0, 10.0], [11.0, 10.0], goal])
    assert not same_way_round(world, below, exact)
    assert same_way_round(world, above, exact)
    assert taut_route(world, below) is None
    route = taut_route(world, above)
    assert route is not None and np.array_equal(route[0], start)
    assert np.array_equal(route[-1], goal)
    # a robot with clearance never gets the exact route
    robot_world = world_from_grid(grid, [tuple(start), tuple(goal)],
                                  Robot(radius=0.3, margin=0.0))
    assert taut_route(robot_world, above) is None
