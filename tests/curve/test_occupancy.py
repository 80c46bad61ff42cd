"""OccupancyChecker: exact polyline clearance against an occupancy grid's blocked squares."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prfplan.curve.collision import CollisionReport, CombinedChecker, GeometryChecker
from prfplan.curve.occupancy import DEFAULT_HORIZON_CELLS, OccupancyChecker
from prfplan.errors import InputError
from prfplan.grid.lattice import Grid
from prfplan.world import Circle, Rectangle


def _union(occ, cell, origin):
    """The blocked region as one shapely geometry (reference for exact distances)."""
    boxes = [shapely.box(origin[0] + (i - 0.5) * cell, origin[1] + (j - 0.5) * cell,
                         origin[0] + (i + 0.5) * cell, origin[1] + (j + 0.5) * cell)
             for j, i in zip(*np.nonzero(occ), strict=True)]
    return shapely.union_all(boxes)


def _random_case(rng):
    rows, cols = (int(v) for v in rng.integers(1, 10, 2))
    occ = rng.random((rows, cols)) < rng.uniform(0.05, 0.6)
    cell = float(rng.uniform(0.15, 2.5))
    origin = rng.uniform(-20, 20, 2)
    return Grid.from_occupancy(occ, cell=cell, origin=origin)


def _random_polyline(rng, grid, s):
    lo = np.asarray(grid.origin) - 2.5 * grid.cell
    hi = np.asarray(grid.origin) + (np.array([grid.m, grid.n]) + 2.5) * grid.cell
    if rng.random() < 0.5:  # long, arbitrary segments
        return rng.uniform(lo, hi, (s, 2))
    start = rng.uniform(lo, hi)  # short steps of a fraction of a cell
    steps = rng.normal(0, 0.3 * grid.cell, (s - 1, 2))
    return np.vstack([start, start + np.cumsum(steps, axis=0)])


# --------------------------------------------------------------------- agreement


def test_agrees_with_geometric_clearance_on_random_maps():
    rng = np.random.default_rng(20240605)
    compared = 0
    for _ in range(150):
        grid = _random_case(rng)
        if not grid.occupied.any():
            continue
        horizon = float(rng.uniform(0.5, 4.0)) * grid.cell
        occ = OccupancyChecker(grid, horizon=horizon)
        ref = GeometryChecker([grid])
        pts = _random_polyline(rng, grid, int(rng.integers(1, 25)))
        for req in (0.0, 0.2 * grid.cell, 1.1 * grid.cell):
            for dev in (0.0, 0.05 * grid.cell):
                mine, theirs = occ.check(pts, req, dev), ref.check(pts, req, dev)
                h = max(horizon, req + dev + grid.cell)
                assert mine.ok == theirs.ok
                np.testing.assert_array_equal(mine.violations, theirs.violations)
                assert mine.first_violation_index == theirs.first_violation_index
                near = theirs.distances < h
                np.testing.assert_allclose(mine.distances[near], theirs.distances[near],
                                           rtol=0, atol=1e-9)
                assert np.all(mine.distances[~near] == h)  # clamped exactly
                if theirs.min_distance < h:
                    assert abs(mine.min_distance - theirs.min_distance) <= 1e-9
                    assert abs(mine.min_clearance - theirs.min_clearance) <= 1e-9
                compared += 1
        # point distances too
        d_ref = ref.distance(pts)
        d = occ.distance(pts)
        near = d_ref < horizon
        np.testing.assert_allclose(d[near], d_ref[near], rtol=0, atol=1e-9)
        assert np.all(d[~near] == horizon)
    assert compared > 500


def test_array_input_equals_grid_input_and_report_type():
    rng = np.random.default_rng(3)
    occ = rng.random((7, 12)) < 0.3
    grid = Grid.from_occupancy(occ, cell=0.4, origin=(1.5, -2.0))
    a = OccupancyChecker(grid)
    b = OccupancyChecker(occ, cell=0.4, origin=(1.5, -2.0))
    pts = rng.uniform([1, -3], [7, 1], (40, 2))
    ra, rb = a.check(pts, 0.1), b.check(pts, 0.1)
    assert isinstance(ra, CollisionReport)
    np.testing.assert_array_equal(ra.distances, rb.distances)
    assert a.horizon == pytest.approx(DEFAULT_HORIZON_CELLS * 0.4)
    assert a.shape == (7, 12) and a.blocked_count == int(occ.sum())
    occ[:] = False  # the checker keeps its own copy
    assert np.array_equal(b.check(pts, 0.1).distances, rb.distances)


def test_worst_point_and_obstacle_are_consistent():
    rng = np.random.default_rng(11)
    for _ in range(40):
        grid = _random_case(rng)
        if not grid.occupied.any():
            continue
        occ = OccupancyChecker(grid, horizon=100 * grid.cell)
        pts = _random_polyline(rng, grid, 8)
        r = occ.check(pts, 0.1 * grid.cell)
        assert r.worst_obstacle is not None
        i, j = occ.cell_of(r.worst_obstacle)
        assert grid.occupied[j, i]
        square = shapely.box(grid.origin[0] + (i - 0.5) * grid.cell,
                             grid.origin[1] + (j - 0.5) * grid.cell,
                             grid.origin[0] + (i + 0.5) * grid.cell,
                             grid.origin[1] + (j + 0.5) * grid.cell)
        assert shapely.distance(shapely.points(r.worst_point), square) == pytest.approx(
            r.min_distance, abs=1e-9)
        # the worst point lies on the worst segment
        k = int(np.argmin(r.distances))
        a, b = pts[min(k, len(pts) - 1)], pts[min(k + 1, len(pts) - 1)]
        seg = shapely.linestrings([a, b]) if not np.array_equal(a, b) else shapely.points(a)
        assert shapely.distance(shapely.points(r.worst_point), seg) <= 1e-9


# --------------------------------------------------------------------- touching / interior


@pytest.mark.parametrize("cell, origin", [(1.0, (0.0, 0.0)), (0.5, (0.25, -0.75)),
                                          (2.0, (-3.0, 6.0))])
def test_squeezing_through_diagonal_corner_is_ok_crossing_is_not(cell, origin):
    occ = np.zeros((3, 4), bool)
    occ[0, 0] = occ[1, 1] = True  # squares touch at the corner (0.5, 0.5) cells
    grid = Grid.from_occupancy(occ, cell=cell, origin=origin)
    oc = OccupancyChecker(grid)
    ox, oy = origin

    def w(u, v):  # cell units -> world
        return [ox + u * cell, oy + v * cell]

    through = [w(0.0, 1.0), w(1.0, 0.0)]  # through the common corner, between the squares
    r = oc.check(through, 0.0)
    assert r.ok and r.min_distance == 0.0 and r.first_violation_index is None
    assert GeometryChecker([grid]).check(through, 0.0).ok  # the geometric checker agrees
    np.testing.assert_allclose(r.worst_point, w(0.5, 0.5), atol=1e-12)
    assert not oc.check(through, 1e-9).ok  # any clearance at all is violated
    assert not oc.check(through, 0.0, deviation=1e-9).ok
    # ending exactly on the corner, or running along an edge, only touches
    assert oc.check([w(0.0, 1.0), w(0.5, 0.5)], 0.0).ok
    assert oc.check([w(0.5, 0.5)], 0.0).ok
    assert oc.check([w(-1.0, 0.5), w(0.5, 0.5), w(0.5, 1.5)], 0.0).ok
    # crossing a square is not
    r = oc.check([w(-1.0, 0.0), w(0.2, 0.3)], 0.0)
    assert not r.ok and r.first_violation_index == 0
    r = oc.check([w(0.0, 1.0), w(0.5, 1.0), w(1.0, 1.2)], 0.0)
    assert not r.ok and r.first_violation_index == 1
    assert not oc.check([w(1.0, 1.0)], 0.0).ok  # a point inside a square


def test_seams_between_adjacent_blocked_cells_are_interior():
    # an L-shaped block: cells (0,0), (1,0) and (0,1)
    occ = np.zeros((3, 3), bool)
    occ[0, 0] = occ[0, 1] = occ[1, 0] = True
    oc = OccupancyChecker(occ, cell=1.0)
    assert not oc.check([[-0.3, 0.5], [0.3, 0.5]], 0.0).ok  # seam (0,0)|(0,1), horizontal
    assert not oc.check([[0.5, -0.3], [0.5, 0.3]], 0.0).ok  # seam (0,0)|(1,0), vertical
    assert not oc.check([[0.5, -0.5], [0.5, 0.5]], 0.0).ok  # the whole seam, end to end
    assert not oc.check([[0.0, 0.5]], 0.0).ok  # a point on a seam
    # the outer boundary, and the re-entrant corner (0.5, 0.5), are only touched
    assert oc.check([[0.5, 1.5], [0.5, 0.5], [1.5, 0.5]], 0.0).ok
    assert oc.check([[-0.5, -1.0], [-0.5, 2.0]], 0.0).ok
    assert oc.check([[0.5, 0.5]], 0.0).ok
    # a vertex with all four cells blocked is interior
    full = np.ones((2, 2), bool)
    oc = OccupancyChecker(full, cell=1.0)
    assert not oc.check([[0.5, 0.5]], 0.0).ok
    assert oc.check([[1.5, 0.5]], 0.0).ok and oc.check([[1.5, 1.5]], 0.0).ok


def test_meets_interior_matches_shapely_union_on_grid_aligned_segments():
    rng = np.random.default_rng(5)
    for _ in range(60):
        occ = rng.random((5, 6)) < 0.5
        if not occ.any():
            continue
        oc = OccupancyChecker(occ, cell=1.0)
        union = _union(occ, 1.0, (0.0, 0.0))
        # end points on the half-cell lattice: edges, seams and corners hit exactly
        pts = rng.integers(-2, 13, (12, 2)) / 2.0
        a, b = pts[:-1], pts[1:]
        geoms = np.array([shapely.linestrings([p, q]) if not np.array_equal(p, q)
                          else shapely.points(p) for p, q in zip(a, b, strict=True)])
        expected = shapely.relate_pattern(geoms, union, "T********")
        np.testing.assert_array_equal(oc.meets_interior(pts), expected)
        dist, _ = oc.segment_distances(pts, horizon=100.0)
        np.testing.assert_allclose(dist, shapely.distance(geoms, union), atol=1e-12)


# --------------------------------------------------------------------- deviation / horizon


def test_deviation_is_subtracted():
    occ = np.zeros((5, 11), bool)
    occ[2, 5] = True  # square [4.5, 5.5] x [1.5, 2.5]
    oc = OccupancyChecker(occ, cell=1.0)
    pts = [[0.0, 1.0], [10.0, 1.0]]  # 0.5 below the square
    r = oc.check(pts, 0.3, deviation=0.1)
    assert r.ok and r.min_distance == pytest.approx(0.5)
    assert r.min_clearance == pytest.approx(0.4) and r.deviation == pytest.approx(0.1)
    r = oc.check(pts, 0.3, deviation=0.25)
    assert not r.ok and r.min_clearance == pytest.approx(0.25) and r.first_violation_index == 0
    r = oc.check([[0, 1], [10, 1], [10, 4]], 0.3, deviation=[0.1, 0.3])
    assert r.ok
    r = oc.check([[0, 1], [10, 1], [5, 1]], 0.3, deviation=[0.1, 0.3])
    assert not r.ok and r.first_violation_index == 1
    with pytest.raises(InputError, match="deviation"):
        oc.check(pts, 0.3, deviation=[0.1, 0.2])
    with pytest.raises(InputError, match="deviation"):
        oc.check(pts, 0.3, deviation=-1.0)
    with pytest.raises(InputError, match="required"):
        oc.check(pts, -0.1)


def test_horizon_clamps_distances_but_never_the_verdict():
    occ = np.zeros((1, 30), bool)
    occ[0, 0] = True
    oc = OccupancyChecker(occ, cell=1.0, horizon=2.0)
    far = [[20.0, 0.0], [21.0, 0.0]]  # 19.5 from the square
    assert oc.segment_distances(far)[0][0] == 2.0
    assert oc.distance([[20.0, 0.0]])[0] == 2.0
    assert oc.distance([[20.0, 0.0]], horizon=50.0)[0] == pytest.approx(19.5)
    assert oc.distance([[1.0, 0.0]])[0] == pytest.approx(0.5)
    r = oc.check(far, required=0.5)
    assert r.ok and r.min_distance == 2.0 and r.worst_obstacle is None
    assert np.all(np.isnan(r.worst_point))
    # a requirement beyond the horizon extends it: the verdict stays exact
    r = oc.check(far, required=10.0, deviation=1.0)  # horizon 10 + 1 + cell = 12
    assert r.ok and r.min_distance == 12.0 and r.min_clearance == 11.0
    r = oc.check(far, required=19.0, deviation=1.0)  # horizon 21 > 19.5: exact
    assert not r.ok and r.min_distance == pytest.approx(19.5) and r.worst_obstacle == 0
    np.testing.assert_allclose(r.worst_point, [20.0, 0.0])
    assert oc.check(far, required=18.0, deviation=1.0).ok


def test_empty_map_is_like_clearance_without_obstacles():
    oc = OccupancyChecker(np.zeros((4, 5), bool))
    r = oc.check([[0, 0], [3, 3]], 1.0)
    assert r.ok and r.min_distance == np.inf and r.min_clearance == np.inf
    assert r.worst_obstacle is None and np.all(np.isnan(r.worst_point))
    assert np.all(oc.distance([[1, 1], [2, 2]]) == np.inf)
    # a grid without raw occupancy has no geometry (its faults are already grown)
    grid = Grid(3, 3, fault=np.ones((4, 4), bool))
    assert OccupancyChecker(grid).empty and len(GeometryChecker([grid])) == 0


# --------------------------------------------------------------------- outside the map


def test_outside_is_free_by_default():
    occ = np.zeros((4, 4), bool)
    occ[0, 3] = True  # square [2.5, 3.5] x [-0.5, 0.5], at the map's rim
    oc = OccupancyChecker(occ, cell=1.0, horizon=10.0)
    assert oc.check([[100.0, 100.0], [200.0, -50.0]], 0.0).ok
    assert oc.distance([[4.0, 0.0]])[0] == pytest.approx(0.5)  # outside, near the rim
    r = oc.check([[4.0, -2.0], [4.0, 2.0]], 0.4)
    assert r.ok and r.min_distance == pytest.approx(0.5)
    np.testing.assert_allclose(r.worst_point[0], 4.0)
    assert not oc.check([[4.0, 0.0], [3.0, 0.2]], 0.0).ok  # enters the square from outside
    assert oc.check([[-5.0, -5.0], [-5.0, 5.0]], 0.0).ok


def test_outside_blocked_option():
    occ = np.zeros((4, 5), bool)  # map rectangle [-0.5, 4.5] x [-0.5, 3.5]
    occ[3, 2] = True  # a blocked cell on the top rim
    oc = OccupancyChecker(occ, cell=1.0, outside_blocked=True)
    assert not oc.empty
    r = oc.check([[2.0, 1.0], [6.0, 1.0]], 0.0)  # leaves the map
    assert not r.ok and r.min_distance == 0.0 and r.first_violation_index == 0
    r = oc.check([[0.3, 1.0], [0.8, 1.2]], 0.2)  # inside: distance to the rim
    assert r.ok and r.min_distance == pytest.approx(0.8) and r.worst_obstacle is None
    np.testing.assert_allclose(r.worst_point, [0.3, 1.0])
    assert not oc.check([[0.3, 1.0], [0.8, 1.2]], 0.81).ok
    assert oc.distance([[4.0, 1.0]])[0] == pytest.approx(0.5)
    assert oc.distance([[2.0, 1.6]])[0] == pytest.approx(0.9)  # the rim cell is nearer
    # running along the rim next to free cells only touches; next to a blocked one it
    # is a seam (interior of the blocked region)
    assert oc.check([[-0.5, 0.0], [-0.5, 3.0]], 0.0).ok
    assert oc.check([[0.0, 3.5], [1.5, 3.5]], 0.0).ok
    assert not oc.check([[1.8, 3.5], [2.2, 3.5]], 0.0).ok
    assert not oc.check([[2.0, 3.5]], 0.0).ok
    assert oc.check([[1.5, 3.5]], 0.0).ok  # corner of the blocked rim cell, free neighbour
    # the default treats the same map's outside as free
    free = OccupancyChecker(occ, cell=1.0)
    assert free.check([[2.0, 1.0], [6.0, 1.0]], 0.0).ok
    assert free.check([[1.8, 3.5], [2.2, 3.5]], 0.0).ok


# --------------------------------------------------------------------- inputs


def test_bad_inputs_raise():
    occ = np.zeros((3, 3), bool)
    grid = Grid.from_occupancy(occ, cell=0.5)
    with pytest.raises(InputError, match="cell"):
        OccupancyChecker(grid, cell=0.25)
    with pytest.raises(InputError, match="origin"):
        OccupancyChecker(grid, origin=(1.0, 0.0))
    OccupancyChecker(grid, cell=0.5, origin=(0.0, 0.0))  # consistent is fine
    with pytest.raises(InputError, match="cell"):
        OccupancyChecker(occ, cell=0.0)
    with pytest.raises(InputError, match="origin"):
        OccupancyChecker(occ, origin=(0.0, np.nan))
    with pytest.raises(InputError, match="horizon"):
        OccupancyChecker(occ, horizon=0.0)
    with pytest.raises(InputError, match="horizon"):
        OccupancyChecker(occ, horizon=np.inf)
    with pytest.raises(InputError, match="grid_or_occupied"):
        OccupancyChecker(np.zeros(5, bool))
    oc = OccupancyChecker(occ)
    with pytest.raises(InputError, match="points"):
        oc.check(np.zeros((0, 2)))
    with pytest.raises(InputError, match="points"):
        oc.check([[0.0, np.inf]])
    with pytest.raises(InputError, match="points"):
        oc.check(np.zeros((3, 3)))
    with pytest.raises(InputError, match="horizon"):
        oc.distance([[0.0, 0.0]], horizon=-1.0)


# --------------------------------------------------------------------- properties


@st.composite
def _cases(draw):
    rows = draw(st.integers(1, 6))
    cols = draw(st.integers(1, 6))
    occ = np.array(draw(st.lists(st.booleans(), min_size=rows * cols, max_size=rows * cols)),
                   bool).reshape(rows, cols)
    cell = draw(st.sampled_from([0.25, 0.5, 1.0, 0.3, 1.7]))
    origin = draw(st.one_of(st.sampled_from([(0.0, 0.0), (0.25, -1.5), (-3.0, 2.0)]),
                            st.tuples(st.floats(-10, 10), st.floats(-10, 10))))
    # coordinates in cell units: on a quarter-cell lattice (edges, seams and corners hit
    # exactly) or arbitrary floats
    lattice = st.integers(-6, 4 * max(rows, cols) + 6).map(lambda v: v / 4.0)
    coord = st.one_of(lattice, st.floats(-2.0, max(rows, cols) + 2.0))
    pts = draw(st.lists(st.tuples(coord, coord), min_size=1, max_size=6))
    uv = np.array(pts, float)
    world = np.asarray(origin, float) + uv * cell
    exact = (cell in (0.25, 0.5, 1.0) and tuple(origin) in ((0.0, 0.0), (0.25, -1.5),
                                                             (-3.0, 2.0))
             and bool(np.all(uv * 4 == np.round(uv * 4))))
    return occ, cell, origin, world, exact


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_cases(), st.sampled_from([0.0, 0.1, 0.6]), st.sampled_from([0.0, 0.05]))
def test_property_distances_match_shapely_union(case, req_cells, dev_cells):
    occ, cell, origin, pts, exact = case
    oc = OccupancyChecker(occ, cell=cell, origin=origin, horizon=3 * cell)
    r = oc.check(pts, req_cells * cell, dev_cells * cell)
    if not occ.any():
        assert r.ok and np.all(r.distances == np.inf)
        return
    union = _union(occ, cell, origin)
    a, b = (pts, pts) if len(pts) == 1 else (pts[:-1], pts[1:])
    # a segment whose squared length underflows is its point to far below atol; GEOS
    # would divide by that zero (hypothesis draws such ends, e.g. 0 and 3e-235)
    geoms = np.array([shapely.linestrings([p, q]) if float(np.sum((q - p) ** 2)) > 0
                      else shapely.points(p) for p, q in zip(a, b, strict=True)])
    true = shapely.distance(geoms, union)
    h = max(3 * cell, (req_cells + dev_cells + 1) * cell)
    np.testing.assert_allclose(r.distances, np.minimum(true, h), rtol=0, atol=1e-9)
    assert np.all(r.distances <= h)
    req = req_cells * cell
    cert = true - dev_cells * cell
    expected = cert < req
    clear = np.abs(cert - req) > 1e-9  # away from the floating-point knife edge
    if req == 0:
        expected |= shapely.relate_pattern(geoms, union, "T********")
        if exact:  # exact arithmetic: must match even on edges, seams and corners
            clear[:] = True
        else:  # touching within rounding: either verdict is defensible
            clear &= true > 1e-9
    np.testing.assert_array_equal(r.violations[clear], expected[clear])
    assert r.ok == (not r.violations.any())


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_cases(), st.sampled_from([0.0, 0.1, 0.6]))
def test_property_segment_violations_are_the_reports(case, req_cells):
    """The report-free per-segment verdict (the relaxation's inner loop) is the full
    check's ``violations``, for the occupancy, geometry and combined checkers."""
    occ, cell, origin, pts, _exact = case
    oc = OccupancyChecker(occ, cell=cell, origin=origin, horizon=3 * cell)
    rects = [Rectangle((origin[0] + (i - 0.5) * cell, origin[1] + (j - 0.5) * cell),
                       (origin[0] + (i + 0.5) * cell, origin[1] + (j + 0.5) * cell))
             for j, i in zip(*np.nonzero(occ), strict=True)][:3]
    gc = GeometryChecker(rects + [Circle(tuple(pts[0] + cell), 0.4 * cell)])
    req = req_cells * cell
    for checker in (oc, gc, CombinedChecker([oc, gc])):
        np.testing.assert_array_equal(checker.segment_violations(pts, req),
                                      checker.check(pts, req).violations)


@settings(max_examples=60, deadline=None)
@given(_cases(), st.floats(0.05, 3.0))
def test_property_distance_is_a_lower_bound_and_monotone_in_horizon(case, h_cells):
    occ, cell, origin, pts, _ = case
    small = OccupancyChecker(occ, cell=cell, origin=origin, horizon=h_cells * cell)
    big = OccupancyChecker(occ, cell=cell, origin=origin, horizon=50 * cell)
    ds, db = small.distance(pts), big.distance(pts)
    if not occ.any():
        assert np.all(ds == np.inf) and np.all(db == np.inf)
        return
    assert np.all(ds <= db + 1e-12)
    np.testing.assert_allclose(ds, np.minimum(db, h_cells * cell), rtol=0, atol=1e-12)


# --------------------------------------------------------------------- large map


def test_large_map_window_is_exact():
    rng = np.random.default_rng(0)
    occ = rng.random((1000, 1000)) < 0.2
    cell = 0.05
    OccupancyChecker(occ[:5, :5], cell=cell).check([[0, 0], [0.1, 0.1]])  # JIT / cache
    grid = Grid.from_occupancy(occ, cell=cell, origin=(-10.0, 5.0))
    oc = OccupancyChecker(grid, horizon=5 * cell)
    steps = rng.uniform(0.01, 0.05, (10_000, 1)) * cell
    ang = np.cumsum(rng.normal(0, 0.05, 10_000))
    pts = np.vstack([[15.0, 30.0], [15.0, 30.0] + np.cumsum(
        steps * np.stack([np.cos(ang), np.sin(ang)], axis=1), axis=0)])
    oc.check(pts, 0.0)
    r = oc.check(pts, 0.0, 0.001 * cell)
    assert len(r.distances) == 10_000  # speed is measured by the benchmark, not asserted
    # spot-check exactness on a window against the geometric checker
    sub = pts[:400]
    lo = np.floor((sub.min(axis=0) - (-10.0, 5.0)) / cell).astype(int) - 8
    hi = np.ceil((sub.max(axis=0) - (-10.0, 5.0)) / cell).astype(int) + 8
    win = occ[lo[1]:hi[1] + 1, lo[0]:hi[0] + 1]
    ref = GeometryChecker([Grid.from_occupancy(win, cell=cell,
                                         origin=(-10.0 + lo[0] * cell, 5.0 + lo[1] * cell))])
    mine = oc.check(sub, 0.0)
    theirs = ref.check(sub, 0.0)
    np.testing.assert_allclose(mine.distances, np.minimum(theirs.distances, oc.horizon),
                               atol=1e-9)
    np.testing.assert_array_equal(mine.violations, theirs.violations)


# --------------------------------------------------------------------- worst point


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_cases(), st.sampled_from([0.0, 0.1, 0.6, 2.5]), st.sampled_from([0.5, 1.0, 3.0]),
       st.booleans())
def test_property_worst_point_is_the_reports(case, req_cells, h_cells, outside):
    """The compiled worst point is the full check's, bit for bit (ties, the outside
    region, nothing within the horizon)."""
    occ, cell, origin, pts, _exact = case
    oc = OccupancyChecker(occ, cell=cell, origin=origin, horizon=h_cells * cell,
                          outside_blocked=outside)
    req = req_cells * cell
    np.testing.assert_array_equal(oc.worst_point(pts, req), oc.check(pts, req).worst_point)


def test_worst_point_on_random_maps_and_polylines():
    rng = np.random.default_rng(5)
    for _ in range(300):
        grid = _random_case(rng)
        pts = _random_polyline(rng, grid, int(rng.integers(1, 40)))
        oc = OccupancyChecker(grid, horizon=float(rng.uniform(0.2, 4.0)) * grid.cell,
                              outside_blocked=bool(rng.random() < 0.3))
        req = float(rng.choice([0.0, 0.2, 1.0])) * grid.cell
        np.testing.assert_array_equal(oc.worst_point(pts, req),
                                      oc.check(pts, req).worst_point)


def test_worst_point_validates_like_check():
    oc = OccupancyChecker(np.eye(3, dtype=bool))
    for bad in ([], [[0.0, np.nan]], [[1.0, 2.0, 3.0]]):
        with pytest.raises(InputError):
            oc.worst_point(bad)
    with pytest.raises(InputError):
        oc.worst_point([[0.0, 0.0]], -1.0)
    assert np.all(np.isnan(OccupancyChecker(np.zeros((2, 2), bool)).worst_point([[0, 0]])))


def test_segment_query_is_the_least_square_distance_bit_for_bit():
    """The ring search (with its summed-area skips and the bounding-box gap test that
    spares a square's exact distance) finds exactly the least of the exact
    segment-to-square distances below the horizon, and names a square at it."""
    from prfplan.curve.occupancy import _query, _seg_box

    rng = np.random.default_rng(17)
    for _ in range(150):
        rows, cols = (int(v) for v in rng.integers(1, 14, 2))
        occ = rng.random((rows, cols)) < rng.uniform(0.05, 0.7)
        if not occ.any():
            continue
        cell = float(rng.choice([1.0, 0.05, 0.3, 2.5]))
        origin = rng.choice([0.0, 1e3, -1e5]) + rng.uniform(-3, 3, 2)
        oc = OccupancyChecker(occ, cell=cell, origin=origin)
        h = float(rng.uniform(0.1, 6.0)) * cell
        boxes = [(origin[0] + (i - 0.5) * cell, origin[1] + (j - 0.5) * cell,
                  origin[0] + (i + 0.5) * cell, origin[1] + (j + 0.5) * cell, j * cols + i)
                 for j, i in zip(*np.nonzero(occ), strict=True)]
        for _ in range(20):
            a = origin + cell * rng.uniform(-2, [cols + 1, rows + 1])
            if rng.random() < 0.3:  # on the lattice of half cells: ties and touching
                a = origin + cell * np.round(2 * (a - origin) / cell) / 2
            b = a + cell * rng.normal(0, rng.choice([0.05, 0.5, 3.0]), 2)
            d, ci, _ins = _query(a[0], a[1], b[0], b[1], oc.occupied, oc._sat, origin[0],
                                 origin[1], cell, h, False, False, -1.0)
            exact = {k: _seg_box(a[0], a[1], b[0], b[1], x0, y0, x1, y1)
                     for x0, y0, x1, y1, k in boxes}
            least = min(exact.values())
            if least < h:
                assert d == least and exact[ci] == least
            else:
                assert d == h and ci == -1
