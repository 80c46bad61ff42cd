"""DynamicWorld: active sets and events in time, exact distances, raycasts vs shapely."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from prfplan.grid.lattice import Grid
from prfplan.sim.world import HIT_MAP, HIT_NONE, DynamicWorld, WorldEvent
from prfplan.world.obstacles import Circle, Polygon, Rectangle


def test_active_sets_follow_appear_and_vanish():
    obs = [Circle((0, 0), 1.0), Rectangle((2, 2), (3, 3), appear_at=5.0),
           Circle((5, 5), 0.5, vanish_at=10.0), Polygon([(0, 5), (1, 5), (0, 6)], appear_at=2,
                                                        vanish_at=4, hidden=True)]
    w = DynamicWorld(obs)
    assert w.active(0.0) == (0, 2)
    assert w.active(2.0) == (0, 2, 3)  # appear_at <= t
    assert w.active(4.0) == (0, 2)  # t < vanish_at
    assert w.active(5.0) == (0, 1, 2)
    assert w.active(10.0) == (0, 1)
    assert w.is_dynamic and not DynamicWorld(obs[:1]).is_dynamic


def test_events_between_is_half_open_and_ordered():
    obs = [Circle((0, 0), 1.0, appear_at=1.0, vanish_at=3.0), Circle((4, 0), 1.0, appear_at=3.0)]
    w = DynamicWorld(obs)
    assert w.events_between(0.0, 1.0) == [WorldEvent(1.0, "appeared", 0)]
    assert w.events_between(1.0, 2.9) == []
    assert w.events_between(1.0, 3.0) == [WorldEvent(3.0, "appeared", 1),
                                          WorldEvent(3.0, "vanished", 0)]
    assert [e.t for e in w.events_between(-1, 100)] == [1.0, 3.0, 3.0]


def test_distance_exact_against_shapely_and_timing():
    obs = [Rectangle((1, 1), (2, 3)), Polygon([(4, 0), (6, 1), (5, 3)]),
           Circle((0, 5), 0.5, appear_at=1.0)]
    w = DynamicWorld(obs)
    rng = np.random.default_rng(1)
    pts = rng.uniform(-1, 7, (300, 2))
    d0 = w.distance(pts, 0.0)
    ref0 = np.minimum(shapely.distance(shapely.points(pts), obs[0].geometry),
                      shapely.distance(shapely.points(pts), obs[1].geometry))
    np.testing.assert_allclose(d0, ref0, atol=1e-12)
    d1, which = w.distance(pts, 2.0, which=True)
    circ = np.maximum(np.hypot(pts[:, 0], pts[:, 1] - 5) - 0.5, 0)
    np.testing.assert_allclose(d1, np.minimum(ref0, circ), atol=1e-12)
    assert set(np.unique(which)) <= {0, 1, 2}
    assert np.all(np.isinf(DynamicWorld([]).distance(pts, 0.0)))


def test_occupancy_squares_are_obstacles():
    occ = np.zeros((4, 5), bool)
    occ[2, 3] = True  # square centred on node (3, 2): [2.5, 3.5] x [1.5, 2.5]
    grid = Grid.from_occupancy(occ, cell=1.0)
    w = DynamicWorld([Circle((0, 0), 0.2)], grid)
    assert w.distance([[3.0, 0.5]], 0.0)[0] == pytest.approx(1.0)
    r, hit = w.raycast((0.0, 2.0), [0.0, math.pi], 10.0, 0.0)
    assert r[0] == pytest.approx(2.5) and hit[0] == HIT_MAP
    assert r[1] == 10.0 and hit[1] == HIT_NONE


def test_raycast_origin_inside_hits_at_zero():
    w = DynamicWorld([Circle((0, 0), 1.0), Rectangle((5, 5), (6, 6)),
                      Polygon([(10, 0), (12, 0), (11, 2)])])
    for o, k in (((0.1, 0.2), 0), ((5.5, 5.2), 1), ((11, 0.5), 2)):
        r, hit = w.raycast(o, np.linspace(0, 6, 7), 3.0, 0.0)
        assert np.all(r == 0.0) and np.all(hit == k)


def test_raycast_respects_time():
    w = DynamicWorld([Circle((3, 0), 0.5, appear_at=2.0), Circle((6, 0), 0.5, vanish_at=1.0)])
    assert w.raycast((0, 0), [0.0], 10, 0.0)[0][0] == pytest.approx(5.5)
    assert w.raycast((0, 0), [0.0], 10, 1.0)[1][0] == HIT_NONE
    assert w.raycast((0, 0), [0.0], 10, 2.0)[0][0] == pytest.approx(2.5)


coord = st.floats(-5, 5, allow_nan=False, allow_infinity=False).map(lambda v: round(v, 6))


@st.composite
def polygonal_world(draw):
    shapes = []
    for _ in range(draw(st.integers(1, 5))):
        if draw(st.booleans()):
            x, y = draw(coord), draw(coord)
            w, h = draw(st.floats(0.1, 3)), draw(st.floats(0.1, 3))
            shapes.append(Rectangle((x, y), (x + w, y + h)))
        else:
            x, y = draw(coord), draw(coord)
            r = draw(st.floats(0.3, 2.0))
            a = np.sort(draw(st.lists(st.floats(0, 2 * math.pi), min_size=3, max_size=6,
                                      unique=True)))
            pts = [(x + r * math.cos(t), y + r * math.sin(t)) for t in a]
            g = shapely.Polygon(pts)
            if not g.is_valid or g.area < 1e-3:
                continue
            shapes.append(Polygon(pts))
    return shapes


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(polygonal_world(), coord, coord, st.floats(0.5, 12))
def test_raycast_matches_shapely_brute_force(shapes, ox, oy, max_range):
    # an origin on (within 1e-9 m of) a boundary is a float tie shapely and the raycast
    # may break differently (e.g. 2e-16 m from a vertex): not what this test compares
    assume(all(s.geometry.exterior.distance(shapely.Point(ox, oy)) > 1e-9 for s in shapes))
    w = DynamicWorld(shapes)
    # an irrational offset keeps rays off exact vertex grazes (float ties of 1e-17 m)
    angles = np.linspace(-math.pi, math.pi, 37) + 0.0123456789
    ranges, hits = w.raycast((ox, oy), angles, max_range, 0.0)
    o = shapely.Point(ox, oy)
    for a, r, h in zip(angles, ranges, hits, strict=True):
        end = (ox + max_range * math.cos(a), oy + max_range * math.sin(a))
        ray = shapely.LineString([(ox, oy), end])
        best, which = max_range, HIT_NONE
        for k, s in enumerate(shapes):
            inter = ray.intersection(s.geometry)
            if inter.is_empty:
                continue
            d = o.distance(inter)
            if d < best - 1e-12 or which == HIT_NONE:
                best, which = d, k
        if which == HIT_NONE:
            assert h == HIT_NONE and r == max_range
        else:
            assert r == pytest.approx(best, abs=1e-9)
            assert h >= 0
            # the reported obstacle really is at the hit point
            p = shapely.Point(ox + r * math.cos(a), oy + r * math.sin(a))
            assert shapes[h].geometry.distance(p) < 1e-9


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(coord, coord, st.floats(0.1, 2)), min_size=1, max_size=5), coord,
       coord)
def test_raycast_circles_exact(circles, ox, oy):
    shapes = [Circle((x, y), r) for x, y, r in circles]
    w = DynamicWorld(shapes)
    angles = np.linspace(0, 2 * math.pi, 24, endpoint=False)
    R = 8.0
    ranges, hits = w.raycast((ox, oy), angles, R, 0.0)
    o = np.array([ox, oy])
    for a, r, h in zip(angles, ranges, hits, strict=True):
        d = np.array([math.cos(a), math.sin(a)])
        # nothing before the hit: the open segment [o, o + r d) stays outside every disk
        for c in shapes:
            cen = np.asarray(c.center)
            tt = np.clip((cen - o) @ d, 0.0, r)
            assert np.hypot(*(o + tt * d - cen)) >= c.radius - 1e-9 or r == 0.0
        if h == HIT_NONE:
            assert r == R
        else:
            p = o + r * d
            c = shapes[h]
            inside = np.hypot(*(o - np.asarray(c.center))) <= c.radius
            assert inside and r == 0.0 or abs(np.hypot(*(p - c.center)) - c.radius) < 1e-9


def test_raycast_all_reports_seen_through_inactive():
    w = DynamicWorld([Circle((2, 0), 0.3, vanish_at=1.0), Circle((5, 0), 0.3, vanish_at=1.0),
                      Circle((4, 0), 0.3)])
    _, hits, seen = w.raycast_all((0, 0), [0.0], 10.0, 2.0)
    assert hits[0] == 2 and seen.tolist() == [0]  # 1 lies behind the active obstacle 2
