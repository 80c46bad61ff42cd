"""BC-PRF planner end to end: statuses, curves, direction pairs, candidates and splitting."""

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


def scenario(obstacles=(), size=(4, 3), start=(0, 0), goal=None, cell=1.0, origin=(0.0, 0.0),
             robot=None):
    m, n = size
    goal = goal if goal is not None else (origin[0] + m * cell, origin[1] + n * cell)
    return Scenario(name="t", grid=GridSpec.from_segments(m, n, cell, origin), start=start,
                    goal=goal, robot=robot or Robot(), obstacles=tuple(obstacles))


def true_distance(points: np.ndarray, obstacles) -> float:
    """Independent check: exact shapely distance of a dense polyline to every obstacle."""
    line = shapely.LineString(points) if len(points) > 1 else shapely.Point(points[0])
    best = np.inf
    for ob in obstacles:
        if isinstance(ob, Circle):
            d = shapely.distance(line, shapely.Point(ob.center)) - ob.radius
        else:
            d = shapely.distance(line, ob.geometry)
        best = min(best, d)
    return best


def dense_curve(result) -> np.ndarray:
    pts = [p.evaluate(np.linspace(0, 1, 4000)) for p in result.pieces]
    return np.vstack(pts)


def test_free_grid_picks_the_max_vertex_staircase():
    result = plan(scenario(), **PAPER_PIPELINE)
    assert result.status == "ok"
    assert result.engine == (2, 2, 2)
    assert result.metrics["vertices"] == 6
    assert result.metrics["feasible_paths"] == 35
    assert result.metrics["index"] == 21
    np.testing.assert_allclose(result.curve[0], [0, 0])
    np.testing.assert_allclose(result.curve[-1], [4, 3])
    assert result.nodes.shape == (8, 2)


def test_curve_samples_at_most_a_quarter_cell_apart():
    result = plan(scenario(cell=0.5, size=(6, 4)))
    gaps = np.hypot(*np.diff(result.curve, axis=0).T)
    assert gaps.max() <= 0.5 / 4 + 1e-9


def test_start_inside_obstacle_is_invalid_start_and_goal_is_invalid_goal():
    assert plan(scenario([Circle((0.0, 0.0), 0.3)])).status == "invalid_start"
    assert plan(scenario([Circle((4.0, 3.0), 0.3)])).status == "invalid_goal"


def test_wall_across_the_box_without_gap_is_no_path():
    wall = Rectangle((1.6, -1.0), (2.4, 4.0))
    result = plan(scenario([wall]))
    assert result.status == "no_path"
    assert result.curve.shape == (0, 2)


def test_start_equals_goal_is_a_zero_length_plan():
    result = plan(scenario(goal=(0.0, 0.0)))
    assert result.status == "ok"
    assert result.curve.shape == (1, 2)
    assert result.metrics["curve_length"] == 0.0


def test_straight_row_plan_is_straight():
    result = plan(scenario(goal=(4.0, 0.0)))
    assert result.status == "ok"
    assert np.allclose(result.curve[:, 1], 0.0)
    assert result.metrics["curve_length"] == pytest.approx(4.0)


@pytest.mark.parametrize("start,goal,pair", [
    ((4.0, 0.0), (0.0, 3.0), "up/left"),
    ((0.0, 3.0), (4.0, 0.0), "down/right"),
    ((4.0, 3.0), (0.0, 0.0), "down/left"),
])
def test_other_direction_pairs(start, goal, pair):
    result = plan(scenario(start=start, goal=goal))
    assert result.status == "ok"
    assert result.metrics["direction_pair"] == pair
    np.testing.assert_allclose(result.curve[0], start)
    np.testing.assert_allclose(result.curve[-1], goal)
    # the mirrored staircase has the same vertex count as in the Up/Right frame
    assert result.metrics["vertices"] == 6


def test_non_square_grid_with_offset_origin():
    origin = (-2.0, 1.5)
    ob = Circle((-1.0, 2.5), 0.2)
    result = plan(scenario([ob], size=(5, 3), cell=0.5, origin=origin, start=origin))
    assert result.status == "ok"
    np.testing.assert_allclose(result.curve[0], origin)
    np.testing.assert_allclose(result.curve[-1], (origin[0] + 2.5, origin[1] + 1.5))
    assert true_distance(dense_curve(result), [ob]) >= Robot().clearance - 1e-9


def test_collision_forces_splitting_and_the_split_curve_is_clear():
    # A narrow channel: only the lattice path hugging the obstacles is feasible and a
    # single Bezier curve over it cuts the corners through them.
    obstacles = [Rectangle((0.3, 0.3), (3.7, 2.7))]
    result = plan(scenario(obstacles, robot=Robot(radius=0.05, margin=0.0)))
    assert result.status == "ok"
    assert result.metrics["pieces"] > 1
    assert true_distance(dense_curve(result), obstacles) >= 0.05 - 1e-9


def test_split_pieces_are_g1_continuous():
    obstacles = [Rectangle((0.3, 0.3), (3.7, 2.7))]
    result = plan(scenario(obstacles, robot=Robot(radius=0.05, margin=0.0)))
    pieces = result.pieces
    for a, b in zip(pieces[:-1], pieces[1:], strict=True):
        np.testing.assert_allclose(a.end, b.start, atol=1e-12)
        ta = a.velocity(np.array([1.0]))[0]
        tb = b.velocity(np.array([0.0]))[0]
        cross = ta[0] * tb[1] - ta[1] * tb[0]
        assert abs(cross) <= 1e-9 * np.hypot(*ta) * np.hypot(*tb)
        assert ta @ tb > 0


def test_dp_and_enumeration_give_the_same_plan():
    obstacles = [Circle((2.0, 1.9), 0.35), Rectangle((0.75, 0.6), (1.3, 1.25))]
    a = plan(scenario(obstacles), method="enumerate")
    b = plan(scenario(obstacles), method="dp")
    assert a.metrics["method"] == "enumerate" and b.metrics["method"] == "dp"
    assert a.engine == b.engine
    assert a.metrics["feasible_paths"] == b.metrics["feasible_paths"]
    np.testing.assert_allclose(a.curve, b.curve)


def test_grid_source_plans_with_occupancy():
    occ = np.zeros((4, 6), bool)
    occ[1:3, 2] = True
    grid = Grid.from_occupancy(occ, cell=0.5, origin=(1.0, -1.0))
    result = plan(grid, (1.0, -1.0), (3.5, 0.5))
    assert result.status == "ok"
    np.testing.assert_allclose(result.curve[-1], (3.5, 0.5))
    squares = [Rectangle((1.0 + 2 * 0.5 - 0.25, -1.0 + j * 0.5 - 0.25),
                         (1.0 + 2 * 0.5 + 0.25, -1.0 + j * 0.5 + 0.25)) for j in (1, 2)]
    assert true_distance(dense_curve(result), squares) >= 0.0


def test_bad_arguments_raise_input_error():
    with pytest.raises(InputError, match="unknown option 'bogus'"):
        plan(scenario(), bogus=1)
    with pytest.raises(InputError, match="method"):
        plan(scenario(), method="astar")
    with pytest.raises(InputError, match="start: expected a point inside the grid"):
        plan(Grid.from_occupancy(np.zeros((3, 3), bool)), (-0.5, 0.0), (2.0, 2.0))
    with pytest.raises(InputError, match="start_heading"):
        plan(Grid.from_occupancy(np.zeros((3, 3), bool)), (0.5, 0.0), (2.0, 2.0),
             start_heading=float("nan"))
    with pytest.raises(InputError, match="inside the grid"):
        plan(Grid.from_occupancy(np.zeros((3, 3), bool)), (0.0, 0.0), (3.0, 2.0))
    with pytest.raises(InputError, match="source"):
        plan(42)


def test_json_document_has_the_spec_keys():
    doc = plan(scenario()).to_json()
    assert set(doc) == {"status", "engine", "nodes", "curve", "metrics"}
    for key in ("vertices", "feasible_paths", "curve_length", "max_curvature", "min_clearance",
                "pieces", "plan_seconds", "search_seconds"):
        assert key in doc["metrics"]


obstacle_strategy = st.one_of(
    st.builds(lambda x, y, r: Circle((x, y), r),
              st.floats(0.3, 5.7), st.floats(0.3, 3.7), st.floats(0.05, 0.45)),
    st.builds(lambda x, y, w, h: Rectangle((x, y), (x + w, y + h)),
              st.floats(0.2, 5.0), st.floats(0.2, 3.0), st.floats(0.05, 0.8),
              st.floats(0.05, 0.8)),
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(obstacle_strategy, max_size=5), st.sampled_from([0.0, 0.1, 0.2]),
       st.sampled_from([((0.0, 0.0), (6.0, 4.0)), ((6.0, 0.0), (0.0, 4.0)),
                        ((0.0, 4.0), (6.0, 0.0)), ((6.0, 4.0), (1.0, 1.0))]))
def test_every_returned_curve_is_clear_and_joins_start_to_goal(obstacles, clearance, route):
    start, goal = route
    sc = scenario(obstacles, size=(6, 4), start=start, goal=goal,
                  robot=Robot(radius=clearance, margin=0.0))
    result = plan(sc)
    if result.status != "ok":
        assert result.status in {"no_path", "invalid_start", "invalid_goal"}
        return
    np.testing.assert_allclose(result.curve[0], start, atol=1e-12)
    np.testing.assert_allclose(result.curve[-1], goal, atol=1e-12)
    if obstacles:
        assert true_distance(dense_curve(result), obstacles) >= clearance - 1e-9
    assert result.metrics["collision_free"]


def test_junction_friendly_choice_avoids_u_turns():
    from prfplan.grid import frame_for
    from prfplan.planner.route import junction_friendly
    from prfplan.planner.search import Candidate

    def cand(moves):
        return Candidate(np.array(moves, np.uint8), 0, 0, ())

    leg = frame_for((0, 0), (2, 2))  # up/right
    nxt = frame_for((2, 2), (0, 4))  # up/left: x flips at the junction
    ends_right, ends_up = cand([0, 1, 0, 1]), cand([1, 0, 1, 0])
    # ending along x (which the next leg reverses) would turn a U at the junction
    assert junction_friendly(iter([ends_right, ends_up]), leg, nxt, None, 8) is ends_up
    assert junction_friendly(iter([ends_right]), leg, nxt, None, 8) is ends_right
    # the next leg must not start straight back along the move that ended this one
    starts_left, starts_up = cand([1, 0]), cand([0, 1])  # in the up/left frame: 1 = left
    arrive = ("x", +1)
    assert junction_friendly(iter([starts_left, starts_up]), nxt, None, arrive, 8) is starts_up


@pytest.mark.parametrize("route", [((0.0, 0.0), (6.0, 4.0)), ((6.0, 0.0), (0.0, 4.0)),
                                   ((0.0, 4.0), (6.0, 0.0)), ((6.0, 4.0), (0.0, 0.0))])
def test_multinomial_moves_in_every_direction_pair(route):
    start, goal = route
    obstacles = [Circle((3.0, 2.0), 0.45), Rectangle((1.4, 0.6), (2.1, 1.3))]
    sc = scenario(obstacles, size=(6, 4), start=start, goal=goal,
                  robot=Robot(radius=0.1, margin=0.0))
    binomial = plan(sc)
    diagonal = plan(sc, moves="multinomial")
    assert diagonal.status == "ok" and diagonal.metrics["method"] == "dp-multinomial"
    assert diagonal.metrics["diagonals"] > 0
    np.testing.assert_allclose(diagonal.curve[0], start)
    np.testing.assert_allclose(diagonal.curve[-1], goal)
    assert true_distance(dense_curve(diagonal), obstacles) >= 0.1 - 1e-9
    # diagonal moves give a shorter lattice path (more diagonals first) than Up/Right
    def polyline(nodes):
        return float(np.hypot(*np.diff(nodes, axis=0).T).sum())
    assert polyline(diagonal.nodes) < polyline(binomial.nodes)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(obstacle_strategy, max_size=4), st.sampled_from([0.0, 0.15]))
def test_every_multinomial_curve_is_clear(obstacles, clearance):
    sc = scenario(obstacles, size=(6, 4), robot=Robot(radius=clearance, margin=0.0))
    result = plan(sc, moves="multinomial")
    if result.status != "ok":
        return
    assert result.metrics["collision_free"]
    if obstacles:
        assert true_distance(dense_curve(result), obstacles) >= clearance - 1e-9
        # the lattice path itself is clear too: its straight edges, diagonals included
        assert true_distance(result.nodes, obstacles) >= clearance - 1e-9


# ------------------------------------------------------------------ pinned defaults
#: six circles on an 8 x 6 grid whose first sorted candidates all collide as one curve
CROWDED = [Circle((3.95, 3.37), 0.287), Circle((4.64, 3.89), 0.404), Circle((2.20, 3.73), 0.215),
           Circle((0.95, 0.78), 0.229), Circle((5.97, 2.35), 0.323), Circle((3.66, 1.54), 0.211)]


def crowded():
    return scenario(CROWDED, size=(8, 6), robot=Robot(radius=0.1, margin=0.0))


def test_default_candidate_counts_are_8_enumerated_and_2_dp():
    sc = crowded()
    enumerated = plan(sc)
    assert enumerated.status == "ok" and enumerated.metrics["method"] == "enumerate"
    assert enumerated.metrics["legs"] == 1 and enumerated.metrics["feasible_paths"] > 20
    # the limit, not the supply of candidates, stops the search
    assert plan(sc, max_candidates=9).metrics["candidates_tried"] == 9
    assert enumerated.metrics["candidates_tried"] == 8
    dp = plan(sc, method="dp")
    assert dp.status == "ok" and dp.metrics["legs"] == 1
    assert plan(sc, method="dp", max_candidates=3).metrics["candidates_tried"] == 3
    assert dp.metrics["candidates_tried"] == 2


@pytest.mark.parametrize("cell", [1.0, 0.1])  # min(cell / 20, 0.01 m): both branches
def test_default_tolerance_is_a_twentieth_cell_at_most_a_centimetre(cell):
    sc = scenario([Circle((2.1 * cell, 1.4 * cell), 0.3 * cell)], size=(4, 3), cell=cell,
                  robot=Robot(radius=0.1 * cell, margin=0.0))
    tolerance = min(cell / 20, 0.01)
    # coarse output spacing: the tolerance alone sets the certification samples
    default = plan(sc, sample_spacing=cell, **PAPER_PIPELINE)
    explicit = plan(sc, tolerance=tolerance, sample_spacing=cell, **PAPER_PIPELINE)
    assert default.status == explicit.status == "ok"
    np.testing.assert_array_equal(default.curve, explicit.curve)
    assert default.metrics["min_clearance"] == explicit.metrics["min_clearance"]
    for factor in (0.5, 2.0):  # so the equality above pins the default
        other = plan(sc, tolerance=factor * tolerance, sample_spacing=cell, **PAPER_PIPELINE)
        assert other.status == "ok" and len(other.curve) != len(default.curve)


@pytest.mark.parametrize("cell", [1.0, 0.1])
def test_default_sample_spacing_is_a_quarter_cell(cell):
    sc = scenario([Circle((2.1 * cell, 1.4 * cell), 0.3 * cell)], size=(4, 3), cell=cell,
                  robot=Robot(radius=0.1 * cell, margin=0.0))
    # loose tolerance: the spacing alone sets the samples
    default = plan(sc, tolerance=cell)
    explicit = plan(sc, tolerance=cell, sample_spacing=cell / 4)
    assert default.status == explicit.status == "ok"
    np.testing.assert_array_equal(default.curve, explicit.curve)
    for spacing in (cell / 3, cell / 5):
        other = plan(sc, tolerance=cell, sample_spacing=spacing)
        assert other.status == "ok" and len(other.curve) != len(default.curve)
    steps = np.hypot(*np.diff(default.curve, axis=0).T)
    assert steps.max() <= cell / 4 + 1e-12


def test_plan_status_is_a_string_enum_and_metrics_are_typed():
    from prfplan.planner import PlanMetrics, PlanStatus

    result = plan(scenario())
    assert result.status is PlanStatus.OK and result.status == "ok" and str(result.status) == "ok"
    assert f"{result.status}" == "ok" and result.to_json()["status"] == "ok"
    assert isinstance(result.metrics, PlanMetrics)
    assert result.metrics["curve_length"] == result.metrics.curve_length
    assert list(result.metrics) == list(result.to_json()["metrics"])
    failed = plan(scenario([Rectangle((-0.5, -0.5), (0.5, 0.5))]))
    assert failed.status is PlanStatus.INVALID_START
    for name in ("vertices", "curve_length", "max_curvature", "index"):
        assert failed.metrics[name] is None
    with pytest.raises(KeyError):
        result.metrics["bogus"]
    with pytest.raises(InputError, match="tolerance"):
        plan(scenario(), tolerance="fine")


def test_multinomial_count_beyond_int64_has_its_log10():
    """The exact Up/Right/Diagonal count of a free 40 x 40 lattice (the central Delannoy
    number, about 3.8e29) is a Python int beyond int64: its log10 is still reported (numpy's
    log10 raised TypeError on such an int)."""
    from math import comb, log10

    free = Scenario("free", GridSpec.from_segments(40, 40, 0.1), (0.0, 0.0), (4.0, 4.0),
                    Robot(radius=0.01, margin=0.0), ())
    result = plan(free, moves="multinomial", **PAPER_PIPELINE)
    delannoy = sum(comb(40, k) * comb(80 - k, 40) for k in range(41))
    assert result.ok and result.metrics["feasible_paths"] == delannoy
    assert result.metrics["feasible_paths_log10"] == pytest.approx(log10(delannoy))


def test_plan_options_are_built_once_per_distinct_values():
    """``plan()`` validates its options once per distinct values (a shared frozen value);
    an unhashable value is still validated, and refused, by PlanOptions itself."""
    from prfplan.planner.options import PlanOptions
    from prfplan.planner.planning import _options

    defaults = tuple(PlanOptions().__dict__.values())
    assert _options(*defaults) is _options(*defaults) == PlanOptions()
    assert _options(*defaults).for_grid(100) is _options(*defaults).for_grid(100)
    assert _options(*defaults).for_grid(100).curve == "smooth"
    grid = Grid.from_occupancy(np.zeros((4, 4), bool))
    with pytest.raises(InputError, match="method"):
        plan(grid, (0.0, 0.0), (3.0, 3.0), method=["dp"])  # type: ignore[arg-type]
    with pytest.raises(InputError, match="max_candidates"):
        plan(grid, (0.0, 0.0), (3.0, 3.0), max_candidates=0)
    one, true = (defaults[0], 1, *defaults[2:]), (defaults[0], True, *defaults[2:])
    assert type(_options(*one).max_candidates) is int
    assert _options(*true).max_candidates is True
