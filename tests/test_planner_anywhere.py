"""Start and goal anywhere in free space, with headings (SPEC section 6 "Points anywhere").

Independent checks: exact ends compared bit for bit, shapely distances to the blocked
squares / obstacles, tangents from the returned samples and pieces.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prfplan.errors import InputError
from prfplan.grid import Grid
from prfplan.planner import plan
from prfplan.planner.defaults import PAPER_PIPELINE
from prfplan.world.obstacles import Circle, Rectangle
from prfplan.world.scenario import GridSpec, Robot, Scenario

ORIGINS = [(0.0, 0.0), (-1.975, -0.975)]


def squares(occ: np.ndarray, cell: float, origin) -> shapely.Geometry:
    """The blocked cells as one shapely geometry: the square of side ``cell`` centred on
    each blocked node."""
    ys, xs = np.nonzero(occ)
    boxes = [shapely.box(origin[0] + (x - 0.5) * cell, origin[1] + (y - 0.5) * cell,
                         origin[0] + (x + 0.5) * cell, origin[1] + (y + 0.5) * cell)
             for x, y in zip(xs, ys, strict=True)]
    return shapely.union_all(boxes) if boxes else shapely.GeometryCollection()


def dense(result) -> np.ndarray:
    return np.vstack([p.evaluate(np.linspace(0.0, 1.0, 400)) for p in result.pieces])


def clear_of(points: np.ndarray, blocked: shapely.Geometry, clearance: float) -> bool:
    """Independent check: the polyline stays ``clearance`` (m) from ``blocked`` (for
    ``clearance == 0``: no point of it more than 1e-9 m inside; running along an edge or
    touching a corner is allowed, and an exact overlay of a line along an edge with the
    squares is at the mercy of the last bit of its samples)."""
    if blocked.is_empty:
        return True
    line = shapely.LineString(points)
    if clearance == 0.0:
        samples = shapely.points(np.asarray(points, float))
        inside = samples[shapely.contains(blocked, samples)]  # the boundary excluded
        return not np.any(shapely.distance(inside, blocked.boundary) > 1e-9)
    return shapely.distance(line, blocked) >= clearance - 1e-7


def angle_error(d: np.ndarray, heading: float) -> float:
    return abs(float(np.angle(np.exp(1j * (np.arctan2(d[1], d[0]) - heading)))))


def tangents_g1(pieces, tol: float = 1e-7) -> bool:
    """Every join of consecutive pieces has one tangent direction (G1)."""
    for a, b in zip(pieces[:-1], pieces[1:], strict=True):
        out = np.diff(a.control, axis=0)
        inn = np.diff(b.control, axis=0)
        out = out[np.hypot(*out.T) > 0][-1]
        inn = inn[np.hypot(*inn.T) > 0][0]
        cross = out[0] * inn[1] - out[1] * inn[0]
        if abs(cross) > tol * np.hypot(*out) * np.hypot(*inn) or out @ inn <= 0:
            return False
    return True


@st.composite
def worlds(draw):
    h = draw(st.integers(4, 7))
    w = draw(st.integers(4, 8))
    occ = np.array(draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w)),
                   bool).reshape(h, w)
    occ &= np.array(draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w)),
                    bool).reshape(h, w)  # about a quarter blocked
    cell = draw(st.sampled_from([0.5, 1.0]))
    origin = draw(st.sampled_from(ORIGINS))
    clearance = draw(st.sampled_from([0.0, 0.1]))
    fx = st.floats(0.0, 1.0, allow_nan=False)
    start = [origin[0] + draw(fx) * (w - 1) * cell, origin[1] + draw(fx) * (h - 1) * cell]
    goal = [origin[0] + draw(fx) * (w - 1) * cell, origin[1] + draw(fx) * (h - 1) * cell]
    return occ, cell, origin, clearance, tuple(start), tuple(goal)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(worlds())
def test_off_node_points_begin_and_end_the_curve_exactly(case):
    occ, cell, origin, clearance, start, goal = case
    grid = Grid.from_occupancy(occ, cell=cell, origin=origin)
    robot = Robot(radius=clearance, margin=0.0) if clearance else None
    result = plan(grid, start, goal, robot=robot)
    blocked = squares(occ, cell, origin)
    start_blocked = shapely.distance(shapely.Point(start), blocked) < clearance - 1e-9 \
        if clearance else blocked.contains(shapely.Point(start))
    if start_blocked:
        assert result.status == "invalid_start"
    if result.status != "ok":
        return
    if not result.pieces:  # start and goal on one node (within 1e-9 m): one point
        assert result.metrics["start_node"] == result.metrics["goal_node"]
        assert len(result.curve) == 1
        return
    assert result.curve[0].tolist() == list(start)  # exactly, bit for bit
    assert result.curve[-1].tolist() == list(goal)
    # the pieces too (a point within 1e-9 m of a node is that node: pieces meet the node)
    assert result.pieces[0].control[0].tolist() == pytest.approx(list(start), abs=1e-9)
    assert result.pieces[-1].control[-1].tolist() == pytest.approx(list(goal), abs=1e-9)
    assert result.metrics["collision_free"]
    assert clear_of(dense(result), blocked, clearance)
    assert clear_of(result.curve, blocked, clearance) or clearance == 0.0
    sx, sy = result.metrics["start_node"]
    gx, gy = result.metrics["goal_node"]
    assert result.nodes[0].tolist() == pytest.approx([sx, sy])
    assert result.nodes[-1].tolist() == pytest.approx([gx, gy])
    assert result.metrics["heading_met"] is None
    # the node is a free node of the grid near the point
    i, j = round((sx - origin[0]) / cell), round((sy - origin[1]) / cell)
    assert not grid.fault[j, i] or clearance > 0
    assert np.hypot(sx - start[0], sy - start[1]) <= 3 * np.sqrt(2) * cell
    # the first piece is the straight connector, certified like the rest
    first = result.pieces[0]
    if first.degree == 1:
        assert clear_of(first.control, blocked, clearance)
    if result.metrics["polyline_pieces"] == 0:
        assert tangents_g1(result.pieces)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(worlds(), st.floats(-np.pi, np.pi), st.floats(-4.0, 4.0))
def test_headings_are_the_tangents_at_the_ends(case, start_heading, goal_heading):
    occ, cell, origin, clearance, start, goal = case
    grid = Grid.from_occupancy(occ, cell=cell, origin=origin)
    robot = Robot(radius=clearance, margin=0.0) if clearance else None
    result = plan(grid, start, goal, robot=robot, start_heading=start_heading,
                  goal_heading=goal_heading)
    if result.status != "ok":
        return
    if not result.pieces:  # start == goal on one node: a single point, no tangent
        assert result.metrics["start_node"] == result.metrics["goal_node"]
        assert result.metrics["heading_met"] is False
        return
    blocked = squares(occ, cell, origin)
    assert result.curve[0].tolist() == list(start)
    assert result.curve[-1].tolist() == list(goal)
    assert clear_of(dense(result), blocked, clearance)
    met = result.metrics["heading_met"]
    assert isinstance(met, bool)
    if met:
        assert angle_error(result.curve[1] - result.curve[0], start_heading) < 1e-6
        assert angle_error(result.curve[-1] - result.curve[-2], goal_heading) < 1e-6
        head, tail = result.pieces[0].control, result.pieces[-1].control
        assert angle_error(head[1] - head[0], start_heading) < 1e-6
        assert angle_error(tail[-1] - tail[-2], goal_heading) < 1e-6
    if result.metrics["polyline_pieces"] == 0 and met:
        assert tangents_g1(result.pieces)


@pytest.mark.parametrize("origin", ORIGINS)
def test_headings_are_met_on_a_free_grid(origin):
    grid = Grid.from_occupancy(np.zeros((6, 7), bool), cell=0.5, origin=origin)
    start = (origin[0] + 0.61, origin[1] + 0.33)
    goal = (origin[0] + 2.27, origin[1] + 2.09)
    for start_heading, goal_heading in [(0.0, 0.0), (np.pi, -np.pi / 2), (2.0, -2.5),
                                        (-1.0, 1.0)]:
        result = plan(grid, start, goal, start_heading=start_heading,
                      goal_heading=goal_heading)
        assert result.ok and result.metrics["heading_met"] is True
        assert angle_error(result.curve[1] - result.curve[0], start_heading) < 1e-6
        assert angle_error(result.curve[-1] - result.curve[-2], goal_heading) < 1e-6
        assert result.curve[0].tolist() == list(start)
        assert result.curve[-1].tolist() == list(goal)
        assert result.metrics["polyline_pieces"] == 0 and tangents_g1(result.pieces)


def test_a_heading_that_cannot_be_met_is_reported():
    # the start sits in a dead end open to the east only; heading west hits the wall
    occ = np.zeros((5, 6), bool)
    occ[1, 0:3] = True
    occ[3, 0:3] = True
    occ[2, 0] = True
    grid = Grid.from_occupancy(occ, cell=1.0)
    start = (0.52, 2.0)  # a heading control point west of it is inside the square at (0, 2)
    result = plan(grid, start, (5.0, 4.0), start_heading=np.pi)
    assert result.ok and result.metrics["heading_met"] is False
    assert result.curve[0].tolist() == list(start)
    assert clear_of(dense(result), squares(occ, 1.0, (0.0, 0.0)), 0.0)
    east = plan(grid, start, (5.0, 4.0), start_heading=0.0)
    assert east.ok and east.metrics["heading_met"] is True


def test_node_inputs_plan_exactly_as_before():
    occ = np.zeros((5, 6), bool)
    occ[2, 2:4] = True
    grid = Grid.from_occupancy(occ, cell=0.5, origin=(-1.975, -0.975))
    start, goal = (-1.975, -0.975), (-1.975 + 5 * 0.5, -0.975 + 4 * 0.5)
    result = plan(grid, start, goal, **PAPER_PIPELINE)
    assert result.ok
    assert result.metrics["start_node"] == pytest.approx(start)
    assert result.metrics["goal_node"] == pytest.approx(goal)
    assert result.metrics["heading_met"] is None
    assert len(result.pieces) == sum(len(leg.pieces) for leg in result.legs)
    assert all(p.degree > 1 or len(result.pieces) == 1 for p in result.pieces[:1])
    np.testing.assert_array_equal(result.curve[0], grid.node_xy([(0, 0)])[0])


def test_points_in_obstacles_and_outside_the_grid():
    occ = np.zeros((5, 6), bool)
    occ[2, 2] = True  # the square [0.75, 1.25] x [0.75, 1.25] for cell 0.5
    grid = Grid.from_occupancy(occ, cell=0.5)
    assert plan(grid, (1.1, 0.9), (2.5, 2.0)).status == "invalid_start"
    assert plan(grid, (0.1, 0.1), (0.8, 1.2)).status == "invalid_goal"
    # free for a point robot, inside the square grown by a 0.2 m robot
    assert plan(grid, (0.6, 1.0), (2.5, 2.0)).status == "ok"
    assert plan(grid, (0.6, 1.0), (2.5, 2.0),
                robot=Robot(radius=0.2, margin=0.0)).status == "invalid_start"
    assert plan(grid, (0.1, 0.1), (0.6, 1.0)).metrics["start_node"] is not None
    for start, goal, name in [((-0.01, 0.0), (1.0, 1.5), "start"),
                              ((0.0, 0.0), (2.6, 1.0), "goal")]:
        with pytest.raises(InputError, match=f"{name}: expected a point inside the grid"):
            plan(grid, start, goal)


def test_scenario_with_obstacles_points_anywhere_and_headings():
    grid = GridSpec.from_segments(8, 6, 0.5, (-1.975, -0.975))
    obstacles = (Circle((0.2, 0.6), 0.35), Rectangle((1.0, -0.4), (1.4, 0.6)))
    robot = Robot(radius=0.1, margin=0.02)
    scenario = Scenario("anywhere", grid, start=(-1.7, -0.8), goal=(1.87, 1.9), robot=robot,
                        obstacles=obstacles, start_heading=0.5, goal_heading=1.2)
    for curve in ("bezier", "bspline", "smooth"):
        result = plan(scenario, curve=curve)
        assert result.ok, curve
        assert result.curve[0].tolist() == [-1.7, -0.8]
        assert result.curve[-1].tolist() == [1.87, 1.9]
        line = shapely.LineString(dense(result))
        d = min(shapely.distance(line, shapely.Point(0.2, 0.6)) - 0.35,
                shapely.distance(line, shapely.box(1.0, -0.4, 1.4, 0.6)))
        assert d >= robot.clearance - 1e-7, curve
        assert result.metrics["heading_met"] is True, curve
        assert angle_error(result.curve[1] - result.curve[0], 0.5) < 1e-6
        assert angle_error(result.curve[-1] - result.curve[-2], 1.2) < 1e-6
    # plan() overrides: other points, headings dropped unless given
    moved = plan(scenario, (-1.6, 1.5), (1.9, -0.9))
    assert moved.ok and moved.metrics["heading_met"] is None
    assert moved.curve[0].tolist() == [-1.6, 1.5]


def test_smooth_curve_starts_and_ends_at_off_node_points():
    occ = np.zeros((6, 8), bool)
    occ[2:4, 3:5] = True
    grid = Grid.from_occupancy(occ, cell=0.5, origin=(-1.975, -0.975))
    start, goal = (-1.83, -0.71), (1.41, 1.37)
    result = plan(grid, start, goal, curve="smooth")
    assert result.ok and result.metrics["curve"] == "smooth"
    assert result.curve[0].tolist() == list(start)
    assert result.curve[-1].tolist() == list(goal)
    assert clear_of(dense(result), squares(occ, 0.5, (-1.975, -0.975)), 0.0)


def test_start_and_goal_near_the_same_node():
    grid = Grid.from_occupancy(np.zeros((4, 4), bool), cell=1.0)
    start, goal = (1.1, 0.9), (0.8, 1.2)
    result = plan(grid, start, goal)
    assert result.ok
    assert result.curve[0].tolist() == list(start)
    assert result.curve[-1].tolist() == list(goal)
    assert result.metrics["start_node"] == result.metrics["goal_node"] == (1.0, 1.0)


# ------------------------------------------------------------------ the command line
@pytest.mark.parametrize("text,expected", [
    ("-1.5,-0.5", (-1.5, -0.5)), ("-1.5,-0.5,-1.57", (-1.5, -0.5, -1.57)),
    ("2,3,0", (2.0, 3.0, 0.0)), ("-.5,1e-3,3.1", (-0.5, 1e-3, 3.1)),
])
def test_cli_poses_need_no_equals_sign(text, expected):
    from prfplan.cli.main import build_parser

    args = build_parser().parse_args(["plan", "map.yaml", "--start", text, "--goal", text])
    assert args.start == expected and args.goal == expected


@pytest.mark.parametrize("text", ["1", "1,2,3,4", "a,b", "1,nan", "1,2,inf"])
def test_cli_bad_poses_are_one_line_errors(text, capsys):
    from prfplan.cli.main import main

    with pytest.raises(SystemExit) as stop:
        main(["plan", "map.yaml", "--start", text, "--goal", "1,1"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "X,Y or X,Y,YAW" in err


def _ros_map(tmp_path, occ: np.ndarray, origin) -> str:
    """A ROS map_server map (P5 PGM + YAML) of ``occ[y, x]`` (row 0 lowest), 0.05 m cells."""
    h, w = occ.shape
    pixels = np.where(occ[::-1], 0, 254).astype(np.uint8)  # image rows run top down
    (tmp_path / "m.pgm").write_bytes(b"P5\n%d %d\n255\n" % (w, h) + pixels.tobytes())
    (tmp_path / "m.yaml").write_text(
        f"image: m.pgm\nresolution: 0.05\norigin: [{origin[0]}, {origin[1]}, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return str(tmp_path / "m.yaml")


def test_cli_plans_off_node_points_with_headings_on_a_negative_origin_map(tmp_path, capsys):
    import json

    from prfplan.cli.main import main

    occ = np.zeros((30, 40), bool)
    occ[10:20, 15:22] = True
    path = _ros_map(tmp_path, occ, (-1.0, -0.5))
    out = tmp_path / "plan.json"
    code = main(["plan", path, "--start", "-0.913,-0.41,0.4", "--goal", "0.871,0.883,-2.9",
                 "--radius", "0.04", "--json", str(out)])
    capsys.readouterr()
    assert code == 0
    doc = json.loads(out.read_text())
    curve = np.array(doc["curve"])
    assert curve[0].tolist() == [-0.913, -0.41] and curve[-1].tolist() == [0.871, 0.883]
    assert doc["metrics"]["heading_met"] is True
    assert angle_error(curve[1] - curve[0], 0.4) < 1e-6
    assert angle_error(curve[-1] - curve[-2], -2.9) < 1e-6
    # cell centres of the map: node (i, j) at origin + 0.025 + 0.05 (i, j)
    sx, sy = doc["metrics"]["start_node"]
    assert ((sx + 1.0 - 0.025) / 0.05) == pytest.approx(round((sx + 1.0 - 0.025) / 0.05))
    assert ((sy + 0.5 - 0.025) / 0.05) == pytest.approx(round((sy + 0.5 - 0.025) / 0.05))
    blocked = squares(occ, 0.05, (-1.0 + 0.025, -0.5 + 0.025))
    assert shapely.distance(shapely.LineString(curve), blocked) >= 0.04 - 0.05 / 20 - 1e-9


def test_an_off_node_start_uses_the_node_with_the_shortest_detour():
    # The start sits just right of node (0, 0)'s cell centre, between nodes 0 and 1 on the
    # way to a goal far to the right: the curve must not begin by going back to node 0.
    grid = Grid.from_occupancy(np.zeros((3, 8), bool))
    result = plan(grid, (0.4, 1.0), (7.0, 1.0))
    assert result.status == "ok"
    assert tuple(result.metrics["start_node"]) == (1.0, 1.0)
    assert np.all(np.diff(result.curve[:, 0]) >= -1e-12)  # never heads away from the goal


# ------------------------------------------------------------------ the node fast path
@settings(max_examples=300, deadline=None)
@given(st.floats(-3.0, 12.0), st.floats(-3.0, 9.0), st.sampled_from([0.5, 1.0, 0.1]),
       st.integers(0, 3))
def test_node_fast_path_agrees_with_node_of(x, y, cell, snap):
    """``_node_at`` (Python floats) names the node ``Grid.node_of`` does, and answers
    ``None`` exactly where the general path would not take a node (off the lattice or
    outside the grid)."""
    from prfplan.grid.lattice import NODE_TOLERANCE
    from prfplan.planner.anywhere import _node_at
    from prfplan.planner.world import world_from_grid

    grid = Grid.from_occupancy(np.zeros((8, 10), bool), cell=cell, origin=(-0.5, 0.25))
    if snap:  # a point on (or a hair off) a node, so the on-node branch is exercised
        i, j = round((x + 0.5) / cell), round((y - 0.25) / cell)
        x = -0.5 + i * cell + (snap - 2) * 0.4 * NODE_TOLERANCE
        y = 0.25 + j * cell
    world = world_from_grid(grid, ((0.0, 0.0), (1.0, 1.0)))
    fast = _node_at(world, (x, y))
    try:
        slow = grid.node_of((x, y))
    except InputError:
        slow = None
    assert fast == slow
    assert _node_at(world, [x, y]) is None  # only tuples of floats take the fast path


def test_node_fast_path_refuses_what_the_general_path_checks():
    """Non-finite, integer and numpy inputs are left to the general path (which raises or
    converts as before)."""
    from prfplan.planner.anywhere import _node_at
    from prfplan.planner.world import world_from_grid

    world = world_from_grid(Grid.from_occupancy(np.zeros((4, 4), bool)), ((0.0, 0.0), (1.0, 1.0)))
    for point in ((float("nan"), 1.0), (1.0, float("inf")), (1, 1), (np.float64(1.0), 1.0),
                  (1.0, 1.0, 1.0)):
        assert _node_at(world, point) is None
    assert _node_at(world, (1.0, 2.0)) == (1, 2)
