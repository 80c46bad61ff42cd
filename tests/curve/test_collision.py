"""Certified polyline collision checker: exact segment distances, deviation, occupancy."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from prfplan.curve.collision import (
    CombinedChecker,
    GeometryChecker,
    check_polyline,
    obstacles_from_occupancy,
)
from prfplan.errors import InputError
from prfplan.grid.lattice import Grid
from prfplan.world.obstacles import Circle, Polygon, Rectangle


def test_segment_through_circle_between_far_samples():
    circle = Circle((5.0, 0.1), 0.5)
    pts = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 5.0]])
    # the samples themselves are far away ...
    assert circle.distance(pts).min() > 4
    r = check_polyline(pts, [circle], 0.0)
    assert not r.ok and r.first_violation_index == 0
    assert r.min_distance == 0.0 and r.worst_obstacle == 0
    np.testing.assert_allclose(r.worst_point, [5.0, 0.0])


def test_deviation_is_subtracted():
    circle = Circle((5.0, 1.0), 0.5)  # segment y = 0 passes 0.5 from the disk
    pts = [[0.0, 0.0], [10.0, 0.0]]
    r = check_polyline(pts, [circle], 0.3, deviation=0.1)
    assert r.ok and r.min_distance == pytest.approx(0.5)
    assert r.min_clearance == pytest.approx(0.4)
    r = check_polyline(pts, [circle], 0.3, deviation=0.25)
    assert not r.ok and r.min_clearance == pytest.approx(0.25)
    assert r.first_violation_index == 0
    # per-segment deviation bounds
    r = GeometryChecker([circle]).check([[0, 0], [10, 0], [10, 5]], 0.3, deviation=[0.1, 0.3])
    assert r.ok
    r = GeometryChecker([circle]).check([[0, 0], [10, 0], [10, 5]], 0.3, deviation=[0.3, 0.0])
    assert not r.ok and r.first_violation_index == 0


def test_required_zero_interior_rule():
    box = Rectangle((0.0, 0.0), (2.0, 1.0))
    tri = Polygon([[3, 0], [4, 0], [3, 1]])
    along = [[-1.0, 1.0], [3.0, 1.0]]  # touches the top of the box
    assert check_polyline(along, [box], 0.0).ok
    assert not check_polyline(along, [box], 1e-6).ok
    assert not check_polyline([[-1, 0.5], [3, 0.5]], [box], 0.0).ok
    # along the triangle's hypotenuse: on the boundary only
    assert check_polyline([[4, 0], [3, 1]], [tri], 0.0).ok
    assert not check_polyline([[3.2, 0.2], [3.3, 0.2]], [tri], 0.0).ok  # fully inside
    assert not check_polyline([[3.2, 0.2]], [tri], 0.0).ok  # one point inside


def test_first_violation_index_order_and_no_obstacles():
    circles = [Circle((5, 5), 0.5), Circle((1.5, 0.2), 0.3)]
    pts = [[0, 0], [1, 0], [2, 0], [3, 0], [5, 4.8]]
    r = check_polyline(pts, circles, 0.1)
    assert r.first_violation_index == 1
    assert r.violations.tolist() == [False, True, False, True]
    assert r.distances.shape == (4,)
    r = check_polyline(pts, [], 0.5)
    assert r.ok and r.min_distance == np.inf and np.isnan(r.worst_point).all()
    with pytest.raises(InputError):
        check_polyline(pts, circles, -1)
    with pytest.raises(InputError):
        check_polyline(pts, circles, 0.1, deviation=[0.1])
    with pytest.raises(InputError):
        check_polyline(np.zeros((0, 2)), circles, 0.1)


def test_occupancy_cells_are_squares_centred_on_nodes():
    occ = np.zeros((4, 6), bool)  # rows = y
    occ[1, 2:5] = True  # a horizontal run
    occ[2, 2:5] = True  # repeated in the next row -> merged
    occ[3, 0] = True
    grid = Grid.from_occupancy(occ, cell=0.5, origin=(-2.0, 1.5))
    boxes = obstacles_from_occupancy(grid)
    assert len(boxes) == 2
    assert {(b.min, b.max) for b in boxes} == {((-1.25, 1.75), (0.25, 2.75)),
                                               ((-2.25, 2.75), (-1.75, 3.25))}
    assert obstacles_from_occupancy(Grid(3, 3)) == ()
    # a path along row y = 1.5 (j=0) is 0.25 below the blocked squares
    r = GeometryChecker([grid]).check([[-2, 1.5], [0.5, 1.5]], 0.2)
    assert r.ok and r.min_distance == pytest.approx(0.25)
    assert not GeometryChecker([grid]).check([[-2, 1.5], [0.5, 1.5]], 0.3).ok
    assert not check_polyline([[-2, 2.0], [0.5, 2.0]], [grid], 0.0).ok


def test_hidden_and_time_filters():
    c = Circle((5, 0), 0.5, hidden=True)
    d = Circle((8, 0), 0.5, appear_at=10.0)
    assert not GeometryChecker([c, d]).check([[0, 0], [10, 0]]).ok
    assert GeometryChecker([c, d], include_hidden=False, at_time=0.0).check([[0, 0], [10, 0]]).ok
    assert len(GeometryChecker([c, d], at_time=11.0)) == 2


coord = st.floats(-4, 4, allow_nan=False, allow_subnormal=False)


@st.composite
def scene(draw):
    obs = []
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from("crp"))
        x, y = draw(coord), draw(coord)
        if kind == "c":
            obs.append(Circle((x, y), draw(st.floats(0.05, 1.0))))
        elif kind == "r":
            w, h = draw(st.floats(0.05, 1)), draw(st.floats(0.05, 1))
            obs.append(Rectangle((x, y), (x + w, y + h)))
        else:
            s = draw(st.floats(0.1, 1.0))
            obs.append(Polygon([[x, y], [x + s, y + 0.3 * s], [x + 0.2 * s, y + s]]))
    pts = np.array(draw(st.lists(st.tuples(coord, coord), min_size=2, max_size=6)))
    return obs, pts


@settings(max_examples=80, deadline=None)
@given(scene())
def test_agrees_with_dense_sampling(data):
    obs, pts = data
    r = check_polyline(pts, obs, 0.0)
    # dense samples along every segment, distances per obstacle (point formulas)
    t = np.linspace(0, 1, 2001)[:, None]
    samples = np.concatenate([a + t * (b - a) for a, b in zip(pts[:-1], pts[1:], strict=True)])
    spacing = max(np.linalg.norm(b - a) for a, b in zip(pts[:-1], pts[1:], strict=True)) / 2000
    brute = min(ob.distance(samples).min() for ob in obs)
    assert r.min_distance <= brute + 1e-12
    assert r.min_distance >= brute - spacing - 1e-12
    # the worst point lies on the polyline, at the reported distance
    assert min(ob.distance(r.worst_point[None])[0] for ob in obs) == pytest.approx(
        r.min_distance, abs=1e-9)
    # required = clearance just below / above the minimum
    if r.min_distance > 1e-6:
        assert check_polyline(pts, obs, r.min_distance * (1 - 1e-9)).ok
        assert not check_polyline(pts, obs, r.min_distance * (1 + 1e-9) + 1e-12).ok


def test_5000_points_50_obstacles_match_shapely(mixed_obstacles):
    rng = np.random.default_rng(2)
    obs = mixed_obstacles(rng)
    s = np.linspace(0, 10, 5000)
    pts = np.column_stack((s, 5 + 3 * np.sin(s)))
    r = check_polyline(pts, obs, 0.2, 0.01)  # speed: see the benchmarks, not asserted here
    assert r.distances.shape == (4999,)
    line = shapely.LineString(pts)
    brute = min(shapely.distance(line, shapely.Point(o.center)) - o.radius
                if isinstance(o, Circle) else shapely.distance(line, o.geometry) for o in obs)
    assert r.min_distance == pytest.approx(max(brute, 0.0), abs=1e-9)


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 6), st.floats(-1, 6)), min_size=2, max_size=12),
       st.sampled_from([0.0, 0.05, 0.3]), st.sampled_from([0.0, 0.01]))
def test_verdict_agrees_with_check(points, required, deviation):
    obstacles = [Circle((1.0, 1.0), 0.5), Rectangle((2.5, 0.5), (3.5, 2.0)),
                 Polygon([(4.0, 3.0), (5.5, 3.2), (4.6, 4.8)])]
    checker = GeometryChecker(obstacles)
    pts = np.array(points, float)
    report = checker.check(pts, required, deviation)
    ok, clearance = checker.verdict(pts, required, deviation)
    assert ok == report.ok
    assert clearance == pytest.approx(report.min_clearance, abs=1e-9)


def test_combined_checker_reports_every_checkers_violations():
    # Segment 0 passes the circle of the first checker, segment 3 the square of the second.
    first = GeometryChecker([Circle((1.0, 0.1), 0.3)])
    second = GeometryChecker([Rectangle((2.9, -0.2), (3.1, 0.2))])
    points = np.array([[0.0, 0.0], [2.0, 0.0], [2.5, 1.0], [2.0, 0.0], [4.0, 0.0]])
    combined = CombinedChecker([first, second]).check(points, 0.05)
    one, two = first.check(points, 0.05), second.check(points, 0.05)
    assert not combined.ok
    assert combined.violations.tolist() == (one.violations | two.violations).tolist()
    assert combined.violations.tolist() == [True, False, False, True]
    assert combined.first_violation_index == 0
    assert np.allclose(combined.distances, np.minimum(one.distances, two.distances))
    assert combined.min_clearance == min(one.min_clearance, two.min_clearance)
