"""curve="smooth": relaxed PRF control polygon + G2 spiral blends, checked independently."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely

from prfplan.curve.bcprf import join_samples
from prfplan.curve.bezier import trusted_curve
from prfplan.errors import InputError
from prfplan.grid.inflate import grid_from_occupancy_map
from prfplan.planner import plan
from prfplan.planner.options import PlanOptions
from prfplan.planner.relax import _Samples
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

SMALL = [
    ["........",
     "..@@@...",
     "....@...",
     ".@..@.@.",
     ".@....@.",
     "...@@...",
     "........"],
    ["..........",
     ".@@@@@@@..",
     "........@.",
     "..@@@@..@.",
     "..@..@..@.",
     "..@.....@.",
     "..@@@@@@@.",
     ".........."],
]


def small_grid(rows: list[str], tmp_path: Path):
    text = f"type octile\nheight {len(rows)}\nwidth {len(rows[0])}\nmap\n" + "\n".join(rows)
    path = tmp_path / "small.map"
    path.write_text(text + "\n")
    return grid_from_occupancy_map(load_movingai_map(path))


def blocked_squares(grid):
    """Independent geometry: one shapely box per blocked cell (side ``cell``)."""
    j, i = np.nonzero(np.asarray(grid.occupied))
    centres = grid.node_xy(np.column_stack((i, j)))
    h = 0.5 * grid.cell
    return shapely.box(centres[:, 0] - h, centres[:, 1] - h, centres[:, 0] + h,
                       centres[:, 1] + h)


def dense(result, per_piece: int = 400) -> np.ndarray:
    return np.vstack([p.evaluate(np.linspace(0.0, 1.0, per_piece)) for p in result.pieces])


def assert_collision_free(grid, result, radius: float = 0.0) -> None:
    boxes = blocked_squares(grid)
    pts = dense(result)
    if radius == 0.0:
        union = shapely.union_all(boxes)
        inside = shapely.contains_xy(union, pts[:, 0], pts[:, 1])
        assert not inside.any(), pts[inside][:3]
    else:
        tree = shapely.STRtree(boxes)
        points = shapely.points(pts)
        _idx, dist = tree.query_nearest(points, return_distance=True, all_matches=False)
        assert float(dist.min()) >= radius - 1e-9


def assert_g1(result, tol: float = 1e-6) -> None:
    for p, q in zip(result.pieces[:-1], result.pieces[1:], strict=True):
        np.testing.assert_allclose(p.end, q.start, atol=1e-12)
        u, v = p.derivative().evaluate(1.0)[0], q.derivative().evaluate(0.0)[0]
        u, v = u / np.hypot(*u), v / np.hypot(*v)
        assert np.hypot(*(u - v)) <= tol


def dense_curvature(result) -> float:
    ks = [np.abs(p.curvature(np.linspace(0.0, 1.0, 2001))) for p in result.pieces
          if p.degree > 1]
    return float(max((k.max() for k in ks), default=0.0))


def assert_smooth_plan(grid, result, start, goal, radius: float = 0.0) -> None:
    assert result.status == "ok"
    m = result.metrics
    assert m["curve"] == "smooth"
    assert m["collision_free"]
    assert isinstance(m["turn_radius_met"], bool)
    assert np.array_equal(result.curve[0], np.asarray(start, float))
    assert np.array_equal(result.curve[-1], np.asarray(goal, float))
    np.testing.assert_array_equal(result.pieces[0].start, start)
    np.testing.assert_array_equal(result.pieces[-1].end, goal)
    gaps = np.hypot(*np.diff(result.curve, axis=0).T)
    assert gaps.max() <= 0.25 * grid.cell * (1 + 1e-9)
    assert_collision_free(grid, result, radius)
    assert_g1(result)
    assert m["corners"] == 0
    assert m["max_curvature"] >= dense_curvature(result)
    assert m["pieces"] == len(result.pieces)
    assert m["curve_length"] == pytest.approx(
        sum(p.arc_length() for p in result.pieces), rel=1e-6)


# ------------------------------------------------------------------------------ options


def test_smooth_is_a_curve_option():
    assert PlanOptions(curve="smooth").curve == "smooth"
    assert PlanOptions(curve="smooth", min_turn_radius=2.5).turn_radius_for(1.0) == 2.5
    assert PlanOptions(curve="smooth").turn_radius_for(0.05) == 0.05
    for bad in (0.0, -1.0, float("nan"), "1", True):
        with pytest.raises(InputError):
            PlanOptions(curve="smooth", min_turn_radius=bad)
    with pytest.raises(InputError):
        PlanOptions(curve="smoothest")


def test_other_curves_report_no_turn_radius(tmp_path):
    grid = small_grid(SMALL[0], tmp_path)
    start, goal = grid.node_xy([(0, 0)])[0], grid.node_xy([(7, 6)])[0]
    for curve in ("bezier", "bspline"):
        result = plan(grid, start, goal, curve=curve)
        assert result.metrics["turn_radius_met"] is None
        assert result.to_json()["metrics"]["turn_radius_met"] is None
        assert list(result.metrics)[-6:-4] == ["turn_radius_met", "legs_from"]


# ------------------------------------------------------------------------------ small grids


@pytest.mark.parametrize("rows", SMALL)
def test_small_grids_point_robot(rows, tmp_path):
    grid = small_grid(rows, tmp_path)
    corners = [((0, 0), (grid.m, grid.n)), ((0, grid.n), (grid.m, 0)),
               ((grid.m, 0), (0, grid.n))]
    for a, b in corners:
        start, goal = grid.node_xy([a])[0], grid.node_xy([b])[0]
        result = plan(grid, start, goal, curve="smooth")
        assert_smooth_plan(grid, result, start, goal)
        bezier = plan(grid, start, goal)
        # the PRF backbone is unchanged
        np.testing.assert_array_equal(result.nodes, bezier.nodes)
        assert result.engine == bezier.engine
        assert result.metrics["curve_length"] >= np.hypot(*(goal - start)) - 1e-9
        assert result.to_json()["metrics"]["curve"] == "smooth"


def test_small_grid_with_robot_radius(tmp_path):
    grid = small_grid(SMALL[1], tmp_path)
    robot = Robot(radius=0.3 * grid.cell, margin=0.0)
    start, goal = grid.node_xy([(0, 0)])[0], grid.node_xy([(grid.m, grid.n)])[0]
    result = plan(grid, start, goal, curve="smooth", robot=robot)
    assert_smooth_plan(grid, result, start, goal, radius=0.3 * grid.cell)
    assert result.metrics["required_clearance"] == pytest.approx(0.3 * grid.cell)


def test_free_grid_is_one_straight_piece(tmp_path):
    grid = small_grid(["......"] * 5, tmp_path)
    start, goal = grid.node_xy([(0, 0)])[0], grid.node_xy([(5, 4)])[0]
    result = plan(grid, start, goal, curve="smooth")
    assert_smooth_plan(grid, result, start, goal)
    assert len(result.pieces) == 1 and result.pieces[0].degree == 1
    assert result.metrics["max_curvature"] == 0.0
    assert result.metrics["turn_radius_met"] is True
    assert result.metrics["curve_length"] == pytest.approx(np.hypot(5.0, 4.0))


def test_larger_turn_radius_is_met_or_reported(tmp_path):
    grid = small_grid(SMALL[0], tmp_path)
    start, goal = grid.node_xy([(0, 0)])[0], grid.node_xy([(7, 6)])[0]
    result = plan(grid, start, goal, curve="smooth", min_turn_radius=3.0)
    assert result.status == "ok"
    if result.metrics["curve"] == "smooth":
        assert_smooth_plan(grid, result, start, goal)
        if result.metrics["turn_radius_met"]:
            assert result.metrics["max_curvature"] <= 1.0 / 3.0 * (1 + 1e-6)
    else:  # fell back to BC-PRF
        assert result.metrics["turn_radius_met"] is False


# ------------------------------------------------------------------------------ MovingAI


def _queries(per_map: int):
    for name, scen in MOVINGAI:
        omap = load_movingai_map(MAPS / f"{name}.map")
        entries = load_movingai_scen(MAPS / f"{scen}.scen", omap)
        grid = grid_from_occupancy_map(omap)
        step = max(1, len(entries) // per_map)
        for entry in entries[step // 2::step][:per_map]:
            yield name, grid, grid.node_xy([entry.start])[0], grid.node_xy([entry.goal])[0]


@needs_maps
def test_movingai_smooth_is_certified_and_mostly_shorter():
    shorter = total = 0
    for name, grid, start, goal in _queries(5):
        smooth = plan(grid, start, goal, curve="smooth")
        bezier = plan(grid, start, goal)
        assert bezier.status == "ok"
        assert smooth.status == "ok", name
        if smooth.metrics["curve"] == "smooth":
            assert_smooth_plan(grid, smooth, start, goal)
        else:
            assert smooth.metrics["turn_radius_met"] is False
        total += 1
        shorter += smooth.metrics["curve_length"] <= bezier.metrics["curve_length"]
    assert total == 30
    assert shorter >= 0.8 * total, (shorter, total)


@needs_maps
@pytest.mark.parametrize("legs", ["manhattan", "optimal"])
def test_movingai_smooth_with_robot_radius(legs):
    """Robot radius 0.3 cell: every smooth curve keeps its clearance (shapely boxes)."""
    robot_radius = 0.3
    done = 0
    for _name, grid, start, goal in _queries(1):
        robot = Robot(radius=robot_radius * grid.cell, margin=0.0)
        result = plan(grid, start, goal, curve="smooth", robot=robot, legs=legs)
        if result.status != "ok":  # the grown map may close the query
            continue
        if result.metrics["curve"] == "smooth":
            assert_smooth_plan(grid, result, start, goal, radius=robot_radius * grid.cell)
            done += 1
    assert done >= 3


# ------------------------------------------------------------------------------ pinches


def _exact_length(grid, start, goal) -> float:
    from prfplan.grid.exact import ExactReference

    ref = ExactReference(np.asarray(grid.occupied, bool), grid.cell, grid.origin)
    return ref.path(start, goal).length


def _passes_exactly(result, point) -> bool:
    """Does a straight piece of the curve end exactly at ``point``, the next one start
    there, both straight?"""
    pieces = result.pieces
    return any(np.array_equal(p.end, point) and p.degree == 1 and q.degree == 1
               for p, q in zip(pieces[:-1], pieces[1:], strict=True))


# column 4 blocked below row 4, column 5 from row 4 up to row 6: the two walls touch at
# one corner only, (4.5, 3.5); the lattice (and the pinch-closed optimum) go round the top
PINCH = ["..........",
         ".....@....",
         ".....@....",
         ".....@....",
         "....@.....",
         "....@.....",
         "....@.....",
         "....@....."]


@pytest.mark.parametrize("legs", ["optimal", "manhattan"])
def test_point_robot_passes_a_diagonal_pinch_straight(legs, tmp_path):
    grid = small_grid(PINCH, tmp_path)
    pinch = grid.node_xy([(4, 3)])[0] + 0.5 * grid.cell
    assert grid.occupied[3, 4] and grid.occupied[4, 5]
    assert not grid.occupied[3, 5] and not grid.occupied[4, 4]
    start, goal = grid.node_xy([(1, 1)])[0], grid.node_xy([(8, 5)])[0]
    result = plan(grid, start, goal, curve="smooth", legs=legs)
    assert_smooth_plan(grid, result, start, goal)
    assert _passes_exactly(result, pinch)
    exact = _exact_length(grid, start, goal)
    assert result.metrics["curve_length"] <= 1.05 * exact
    assert result.metrics["max_curvature"] * grid.cell <= 2.0


def test_robot_with_radius_never_uses_a_pinch(tmp_path):
    grid = small_grid(PINCH, tmp_path)
    robot = Robot(radius=0.3 * grid.cell, margin=0.0)
    start, goal = grid.node_xy([(1, 1)])[0], grid.node_xy([(8, 5)])[0]
    result = plan(grid, start, goal, curve="smooth", legs="optimal", robot=robot)
    assert result.status == "ok"
    if result.metrics["curve"] == "smooth":
        assert_smooth_plan(grid, result, start, goal, radius=0.3 * grid.cell)
    # round the top: much longer than through the pinch
    assert result.metrics["curve_length"] > 1.3 * _exact_length(grid, start, goal)


def test_pinch_corners_are_exactly_the_corners_that_are_pinches(tmp_path):
    """pinch_corners (which lets smooth_pair skip the through-the-pinch attempt) against
    the corner test pinch_gates applies along a path (_pinch_sign), at every lattice
    corner in and around random grids and PINCH (with and without its pinch)."""
    from prfplan.grid.lattice import Grid
    from prfplan.planner.relax import _pinch_sign, pinch_corners

    rng = np.random.default_rng(8)
    closed = [row[:4] + "@" + row[5:] if k == 3 else row for k, row in enumerate(PINCH)]
    grids = [small_grid(PINCH, tmp_path), small_grid(closed, tmp_path)]
    grids += [Grid.from_occupancy(rng.random((h, w)) < p)
              for h, w, p in ((5, 7, 0.3), (6, 6, 0.5), (9, 4, 0.2), (8, 8, 0.05))
              for _ in range(6)]
    seen = set()
    for grid in grids:
        occ = np.asarray(grid.fault, bool)
        h, w = occ.shape
        expected = {(a, b) for a in range(-1, w + 2) for b in range(-1, h + 2)
                    if _pinch_sign(occ, a, b) is not None}
        corners = (pinch_corners(grid) - np.asarray(grid.origin)) / grid.cell + 0.5
        assert {(int(round(x)), int(round(y))) for x, y in corners} == expected
        assert (len(pinch_corners(grid)) > 0) == bool(expected)
        seen.add(bool(expected))
    assert len(pinch_corners(grids[0])) > 0 and len(pinch_corners(grids[1])) == 0
    assert seen == {True, False}
    pinch = grids[0].node_xy([(4, 3)])[0] + 0.5 * grids[0].cell  # where the curve passes
    assert np.array_equal(pinch_corners(grids[0]), pinch[None])


def test_pinch_bound_never_skips_a_shorter_way_through_a_pinch(tmp_path):
    """smooth_pair tries the through-the-pinch curve only where a path through a pinch
    can be shorter than the pinch-closed one; where it skips, the attempt gives None."""
    from prfplan.planner.relax import _pinch_may_shorten, _through_pinches, taut_route
    from prfplan.planner.world import world_from_grid

    grid = small_grid(PINCH, tmp_path)
    world = world_from_grid(grid, ())
    options = PlanOptions()
    tol, spacing = options.tolerance_for(grid.cell), options.spacing_for(grid.cell)
    radius = options.turn_radius_for(grid.cell)
    tried = skipped = 0
    free = [(i, j) for j in range(8) for i in range(10) if not grid.occupied[j, i]]
    for a, b in [(free[k], free[-1 - 3 * k]) for k in range(0, len(free) // 3, 2)]:
        nodes = grid.node_xy([a, b])
        taut = taut_route(world, nodes)
        if taut is None:
            continue
        gated = _through_pinches(world, nodes, taut, tol, spacing, radius, 0.02 * grid.cell)
        if _pinch_may_shorten(world, nodes, taut):
            tried += 1
        else:
            skipped += 1
            assert gated is None
    assert tried and skipped


@needs_maps
def test_movingai_pinch_case_is_near_optimal():
    """random-32-32-20 (24, 5) -> (12, 12): the optimum leaves the goal through the pinch
    at (12.5, 11.5); the curve passes it straight (was 1.20x the optimum going round)."""
    omap = load_movingai_map(MAPS / "random-32-32-20.map")
    grid = grid_from_occupancy_map(omap)
    start, goal = grid.node_xy([(24, 5)])[0], grid.node_xy([(12, 12)])[0]
    result = plan(grid, start, goal, curve="smooth", legs="optimal")
    assert_smooth_plan(grid, result, start, goal)
    assert _passes_exactly(result, np.array([12.5, 11.5]) * grid.cell)
    assert result.metrics["curve_length"] <= 1.05 * _exact_length(grid, start, goal)


@needs_maps
def test_movingai_maze_curves_are_near_optimal():
    """maze-32-32-2: 1-2 cell corridors, the curves were up to 1.09x the optimum."""
    omap = load_movingai_map(MAPS / "maze-32-32-2.map")
    grid = grid_from_occupancy_map(omap)
    for a, b in [((16, 14), (8, 12)), ((28, 2), (20, 6)), ((1, 29), (13, 15))]:
        start, goal = grid.node_xy([a])[0], grid.node_xy([b])[0]
        result = plan(grid, start, goal, curve="smooth", legs="optimal")
        assert_smooth_plan(grid, result, start, goal)
        assert result.metrics["curve_length"] <= 1.04 * _exact_length(grid, start, goal), (a, b)


@needs_maps
def test_batch_certification_gives_the_same_smooth_plans(monkeypatch):
    """The round-by-round compiled certification of an occupancy checker's pieces gives
    the plans the per-piece path gives, bit for bit (point robot and robot radius)."""
    import prfplan.planner.relax as relax
    from prfplan import jit

    jit.use_compiled()  # the batch runs once numba is set up
    calls = []
    batch = relax.certify_rows_occupancy

    def counted(controls, *args):
        calls.append(len(controls))
        return batch(controls, *args)

    cases = [(q, robot) for q in _queries(1) for robot in (None, Robot(radius=0.3))]
    plans = []
    for use_batch in (True, False):
        with monkeypatch.context() as m:
            m.setattr(relax, "certify_rows_occupancy", counted)
            if not use_batch:  # no checker is exactly an OccupancyChecker then
                m.setattr(relax, "OccupancyChecker", type("Other", (), {}))
            plans.append([plan(grid, start, goal, curve="smooth", robot=robot)
                          for (_, grid, start, goal), robot in cases])
        if use_batch:
            assert calls and sum(calls) > len(calls)  # the batch ran, several pieces a call
            calls.clear()
    assert not calls
    for a, b in zip(*plans, strict=True):
        timeless = [{k: v for k, v in p.metrics.items() if not k.endswith("_seconds")}
                    for p in (a, b)]
        assert a.status == b.status and timeless[0] == timeless[1]
        assert np.array_equal(np.asarray(a.curve), np.asarray(b.curve))


def test_samples_join_a_batch_at_once_or_piece_by_piece():
    """relax._Samples.joined: the last batch's rows with each join point dropped, or the
    per-piece samples by control points, both join_samples of the pieces' samples."""
    rng = np.random.default_rng(3)
    controls = [rng.random((k, 2)) for k in (2, 4, 4, 2)]
    points = rng.random((17, 2))
    cuts = [0, 3, 8, 12, 17]
    chunks = [points[a:b] for a, b in zip(cuts[:-1], cuts[1:], strict=True)]
    want = join_samples(chunks)
    pieces = tuple(trusted_curve(c, copy=False) for c in controls)
    fast = _Samples()
    fast.batches.append((controls, points, cuts))
    got = fast.joined(pieces)
    assert got is not None and np.array_equal(got, want) and not np.shares_memory(got, points)
    copies = tuple(trusted_curve(c) for c in controls)  # the same numbers, other arrays
    slow = _Samples()
    slow.batches.append((controls, points, cuts))
    got = slow.joined(copies)
    assert got is not None and np.array_equal(got, want)
    assert _Samples().joined(pieces) is None
