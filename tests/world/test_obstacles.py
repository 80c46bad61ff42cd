"""Obstacle shapes: validation, exact distances, interiors, timing."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from prfplan.errors import InputError
from prfplan.world.obstacles import Circle, Polygon, Rectangle, select_obstacles


def test_circle_distance_is_exact_not_polygonal():
    c = Circle((1.0, 2.0), 0.5)
    far = [1.0 + 3 / math.sqrt(2), 2 + 3 / math.sqrt(2)]
    pts = np.array([[1.0, 2.0], [1.5, 2.0], [2.0, 2.0], far])
    np.testing.assert_allclose(c.distance(pts), [0.0, 0.0, 0.5, 2.5], atol=1e-15)
    # a point just outside the true disk between two polygon vertices is outside
    ang = math.pi / 128
    p = np.array([[1.0 + 0.5000001 * math.cos(ang), 2.0 + 0.5000001 * math.sin(ang)]])
    assert c.distance(p)[0] == pytest.approx(1e-7, abs=1e-12)
    assert not c.contains(p)[0]
    # the drawing geometry circumscribes the disk (conservative)
    theta = np.linspace(0, 2 * np.pi, 1000)
    rim = np.column_stack((1 + 0.5 * np.cos(theta), 2 + 0.5 * np.sin(theta)))
    assert shapely.covers(c.geometry, shapely.points(rim)).all()


def test_circle_segment_distance_between_far_endpoints():
    c = Circle((5.0, 1.0), 0.5)
    d = c.segment_distance([[0.0, 0.0], [0.0, 0.0]], [[10.0, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(d, [0.5, math.hypot(5, 1) - 0.5])
    assert c.segment_meets_interior([[0.0, 0.8]], [[10.0, 0.8]])[0]
    assert not c.segment_meets_interior([[0.0, 0.5]], [[10.0, 0.5]])[0]  # tangent


def test_rectangle_distance_and_interior():
    r = Rectangle((0.0, 0.0), (2.0, 1.0))
    pts = [[1, 0.5], [1, 1], [3, 0.5], [3, 2], [-1, -1]]
    np.testing.assert_allclose(r.distance(pts), [0, 0, 1, math.sqrt(2), math.sqrt(2)])
    assert r.contains(pts).tolist() == [True, False, False, False, False]
    # along the top edge: touches (distance 0) but does not meet the interior
    a, b = np.array([[-1.0, 1.0], [-1.0, 0.5]]), np.array([[3.0, 1.0], [3.0, 0.5]])
    np.testing.assert_array_equal(r.segment_distance(a, b), [0.0, 0.0])
    assert r.segment_meets_interior(a, b).tolist() == [False, True]
    # oblique segment (shapely path)
    assert r.segment_distance([[3, 0]], [[4, 1]])[0] == pytest.approx(1.0)
    assert r.segment_meets_interior([[-1, -1]], [[3, 2]])[0]


def test_polygon_distance_and_closed_ring():
    tri = Polygon([[0, 0], [2, 0], [0, 2], [0, 0]])
    assert len(tri.points) == 3
    np.testing.assert_allclose(tri.distance([[0.5, 0.5], [2, 2], [-1, 0]]),
                               [0, math.sqrt(2), 1])
    assert tri.contains([[0.5, 0.5], [1, 1], [0, 1]]).tolist() == [True, False, False]


@pytest.mark.parametrize(
    "make, word",
    [
        (lambda: Circle((0, 0), 0), "radius"),
        (lambda: Circle((0, 0), -1), "radius"),
        (lambda: Circle((0, float("nan")), 1), "center"),
        (lambda: Rectangle((1, 0), (1, 2)), "max"),
        (lambda: Rectangle((0, 0), (2, -1)), "max"),
        (lambda: Polygon([[0, 0], [1, 1]]), "points"),
        (lambda: Polygon([[0, 0], [1, 1], [1, 0], [0, 1]]), "points"),  # bow tie
        (lambda: Polygon([[0, 0], [1, 1], [2, 2]]), "points"),  # zero area
        (lambda: Circle((0, 0), 1, appear_at=5, vanish_at=5), "vanish_at"),
        (lambda: Circle((0, 0), 1, hidden="yes"), "hidden"),
    ],
)
def test_validation(make, word):
    with pytest.raises(InputError, match=word):
        make()


def test_active_and_selection():
    a = Circle((0, 0), 1, appear_at=5.0, vanish_at=20.0)
    assert [a.active_at(t) for t in (0, 5, 19.9, 20)] == [False, True, True, False]
    h = Rectangle((0, 0), (1, 1), hidden=True)
    s = Polygon([[0, 0], [1, 0], [0, 1]])
    assert select_obstacles([a, h, s]) == [s]
    assert select_obstacles([a, h, s], at_time=6, include_hidden=True) == [a, h, s]
    assert select_obstacles([a, h, s], at_time=None) == [a, s]
    assert a.to_dict()["appear_at"] == 5.0 and h.to_dict()["hidden"] is True


coord = st.floats(-5, 5, allow_nan=False, allow_subnormal=False)


@settings(max_examples=60, deadline=None)
@given(cx=coord, cy=coord, w=st.floats(0.05, 3), h=st.floats(0.05, 3),
       pts=st.lists(st.tuples(coord, coord, coord, coord), min_size=1, max_size=20))
def test_rectangle_and_polygon_segment_distances_match_shapely(cx, cy, w, h, pts):
    rect = Rectangle((cx, cy), (cx + w, cy + h))
    poly = Polygon([[cx, cy], [cx + w, cy], [cx + 0.5 * w, cy + h]])
    seg = np.array(pts, float)
    a, b = seg[:, :2], seg[:, 2:]
    # make half of them axis-aligned to exercise the analytic path
    b[::2, 1] = a[::2, 1]
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    with np.errstate(all="ignore"):  # GEOS flags products of tiny coordinates
        for ob, geom in ((rect, shapely.box(cx, cy, cx + w, cy + h)), (poly, poly.geometry)):
            np.testing.assert_allclose(ob.segment_distance(a, b), shapely.distance(lines, geom),
                                       atol=1e-12)
            np.testing.assert_allclose(ob.distance(a), shapely.distance(shapely.points(a), geom),
                                       atol=1e-12)
            inside = shapely.contains_xy(geom, a[:, 0], a[:, 1])
            np.testing.assert_array_equal(ob.contains(a), inside)
            want = shapely.relate_pattern(lines, geom, "T********")
            np.testing.assert_array_equal(ob.segment_meets_interior(a, b), want)
