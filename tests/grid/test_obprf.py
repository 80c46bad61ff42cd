"""OB-PRF: fault nodes and blocked edges from obstacle geometry (exact, non-square grids)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from prfplan.errors import InputError
from prfplan.grid.lattice import Grid
from prfplan.grid.obprf import grid_from_obstacles, grid_from_scenario
from prfplan.world.obstacles import Circle, Polygon, Rectangle
from prfplan.world.scenario import GridSpec, Robot, Scenario

# 5 x 3 segments, origin (-2, 1.5), cell 0.5: node x = -2 .. 0.5, y = 1.5 .. 3.0
SPEC = GridSpec((-2.0, 1.5), (2.5, 1.5), 0.5)


def faults(grid: Grid) -> set[tuple[int, int]]:
    j, i = np.nonzero(grid.fault)
    return set(zip(i.tolist(), j.tolist(), strict=True))


def test_shapes_and_conventions():
    g = grid_from_obstacles(SPEC, [], 0.2)
    assert (g.m, g.n, g.cell, g.origin, g.clearance) == (5, 3, 0.5, (-2.0, 1.5), 0.2)
    assert g.fault.shape == (4, 6) and g.blocked_right.shape == (4, 5)
    assert g.blocked_up.shape == (3, 6)
    assert not g.fault.any()


def test_circle_faults_hand_computed_and_growing_clearance():
    c = Circle((-1.0, 2.5), 0.3)  # exactly on node (i=2, j=2)
    assert faults(grid_from_obstacles(SPEC, [c], 0.0)) == {(2, 2)}
    # 4-neighbours are 0.5 from the centre: distance 0.2 to the disk; diagonals 0.407
    assert faults(grid_from_obstacles(SPEC, [c], 0.15)) == {(2, 2)}
    assert faults(grid_from_obstacles(SPEC, [c], 0.25)) == {(2, 2), (1, 2), (3, 2), (2, 1),
                                                            (2, 3)}
    assert len(faults(grid_from_obstacles(SPEC, [c], 0.45))) == 9
    # grown clearance comes from a Robot too (radius + margin)
    g = grid_from_obstacles(SPEC, [c], Robot(radius=0.15, margin=0.1))
    assert g.clearance == pytest.approx(0.25) and len(faults(g)) == 5


def test_blocked_edge_between_two_free_nodes():
    thin = Rectangle((0.1, 1.6), (0.3, 2.9))  # between columns x = 0 (i=4) and x = 0.5 (i=5)
    g = grid_from_obstacles(SPEC, [thin], 0.0)
    assert faults(g) == set()
    assert set(zip(*np.nonzero(g.blocked_right)[::-1], strict=True)) == {(4, 1), (4, 2)}
    assert not g.blocked_up.any()
    g = grid_from_obstacles(SPEC, [thin], 0.05)  # nodes 0.1 away stay free
    assert faults(g) == set()
    assert set(zip(*np.nonzero(g.blocked_right)[::-1], strict=True)) == {(4, 1), (4, 2)}
    g = grid_from_obstacles(SPEC, [thin], 0.15)  # column x = 0 within 0.15 (corners 0.141)
    assert faults(g) == {(4, 0), (4, 1), (4, 2), (4, 3)}
    assert g.blocked_right[:, 4].all() and g.blocked_right[:, 3].all()
    assert g.blocked_up[:, 4].all() and not g.blocked_up[:, 5].any()


def test_polygon_touching_an_edge_blocks_only_with_clearance():
    # triangle whose top vertex touches the edge (0,0)-(1,0) at y = 1.5 from below
    tri = Polygon([[-1.8, 1.2], [-1.6, 1.2], [-1.7, 1.5]])
    g0 = grid_from_obstacles(SPEC, [tri], 0.0)
    assert not g0.blocked_right.any() and not g0.fault.any()
    g1 = grid_from_obstacles(SPEC, [tri], 0.01)
    assert g1.blocked_right[0, 0] and g1.blocked_right.sum() == 1 and not g1.fault.any()


def test_hidden_and_timed_obstacles_and_scenario():
    c = Circle((-1.0, 2.5), 0.3, hidden=True)
    r = Rectangle((-2.2, 1.3), (-1.8, 1.7), appear_at=5.0, vanish_at=20.0)
    assert faults(grid_from_obstacles(SPEC, [c, r], 0.0)) == set()
    assert faults(grid_from_obstacles(SPEC, [c, r], 0.0, include_hidden=True)) == {(2, 2)}
    assert faults(grid_from_obstacles(SPEC, [c, r], 0.0, at_time=5.0)) == {(0, 0)}
    assert faults(grid_from_obstacles(SPEC, [c, r], 0.0, at_time=20.0)) == set()
    assert faults(grid_from_obstacles(SPEC, [c, r], 0.0, at_time=None,
                                      include_hidden=True)) == {(0, 0), (2, 2)}
    s = Scenario("s", SPEC, start=(-2, 1.5), goal=(0.5, 3.0), robot=Robot(radius=0.2, margin=0.05),
                 obstacles=(c.__class__((-1.0, 2.5), 0.3),))
    assert len(faults(grid_from_scenario(s))) == 5


def test_spec_tuple_and_grid_merging():
    c = Circle((-1.0, 2.5), 0.3)
    a = grid_from_obstacles((5, 3, 0.5, (-2.0, 1.5)), [c], 0.0)
    assert faults(a) == {(2, 2)}
    base = Grid(5, 3, 0.5, (-2.0, 1.5)).with_faults([(0, 0)])
    b = grid_from_obstacles(base, [c], 0.0)
    assert faults(b) == {(0, 0), (2, 2)}
    with pytest.raises(InputError):
        grid_from_obstacles("nope", [c], 0.0)
    with pytest.raises(InputError):
        grid_from_obstacles(SPEC, [c], -1.0)
    with pytest.raises(InputError):
        grid_from_obstacles(SPEC, ["circle"], 0.0)


# ------------------------------------------------------------------ brute force (hypothesis)
def _brute(grid: Grid, obstacles, c: float):
    """Per node / edge: (distance, meets interior, ambiguous) with shapely.

    Circles use shapely's point-to-segment distance from the centre minus the radius (never
    a polygonised disk).  ``ambiguous`` marks ties within 1e-9 that rounding may decide
    either way.
    """
    j, i = np.mgrid[0:grid.n + 1, 0:grid.m + 1]
    xy = np.stack((grid.origin[0] + i * grid.cell, grid.origin[1] + j * grid.cell), axis=-1)
    pts = shapely.points(xy)
    right = shapely.linestrings(np.stack((xy[:, :-1], xy[:, 1:]), axis=-2))
    up = shapely.linestrings(np.stack((xy[:-1], xy[1:]), axis=-2))
    out = []
    for geoms in (pts, right, up):
        dist = np.full(geoms.shape, np.inf)
        inner = np.zeros(geoms.shape, bool)
        tie = np.zeros(geoms.shape, bool)
        for ob in obstacles:
            if isinstance(ob, Circle):
                d = shapely.distance(shapely.Point(ob.center), geoms) - ob.radius
                inner |= d < 0
                tie |= np.abs(d) < 1e-9
                d = np.maximum(d, 0)
            else:
                geom = shapely.Polygon(ob.points) if isinstance(ob, Polygon) else \
                    shapely.box(*ob.min, *ob.max)
                d = shapely.distance(geoms, geom)
                inner |= shapely.relate_pattern(geoms, geom, "T********")
            dist = np.minimum(dist, d)
        if c > 0:
            tie = np.abs(dist - c) < 1e-9
        out.append((dist, inner, tie))
    return out


@st.composite
def obstacle(draw):
    kind = draw(st.sampled_from(["circle", "rectangle", "polygon"]))
    x = draw(st.floats(-3, 3, allow_subnormal=False))
    y = draw(st.floats(0, 4, allow_subnormal=False))
    if kind == "circle":
        return Circle((x, y), draw(st.floats(0.02, 1.0)))
    if kind == "rectangle":
        return Rectangle((x, y), (x + draw(st.floats(0.02, 1.5)), y + draw(st.floats(0.02, 1.5))))
    k = draw(st.integers(3, 7))
    r = draw(st.floats(0.05, 1.0))
    ang = np.sort(np.asarray(draw(st.lists(st.integers(0, 627), min_size=k, max_size=k,
                                           unique=True)))) / 100.0
    pts = np.column_stack((x + r * np.cos(ang), y + r * np.sin(ang)))
    geom = shapely.Polygon(pts)
    if not geom.is_valid or geom.area < 1e-6:
        pts = np.array([[x, y], [x + r, y], [x, y + r]])
    return Polygon(pts)


@settings(max_examples=120, deadline=None)
@given(m=st.integers(1, 9), n=st.integers(1, 7), cell=st.sampled_from([0.25, 0.3, 0.5, 0.7]),
       ox=st.floats(-3, 1, allow_subnormal=False), oy=st.floats(-1, 2, allow_subnormal=False),
       obstacles=st.lists(obstacle(), min_size=1, max_size=4),
       c=st.one_of(st.just(0.0), st.floats(0.0, 0.8)))
def test_faults_and_blocked_edges_match_brute_force(m, n, cell, ox, oy, obstacles, c):
    g = grid_from_obstacles((m, n, cell, (ox, oy)), obstacles, c)
    with np.errstate(all="ignore"):
        brute = _brute(g, obstacles, c)
    for mask, (dist, inner, tie) in zip((g.fault, g.blocked_right, g.blocked_up), brute,
                                        strict=True):
        want = dist < c if c > 0 else inner
        sure = ~tie
        # free => distance >= clearance; fault/blocked => distance < clearance
        np.testing.assert_array_equal(mask[sure], want[sure])


def test_200x200_with_50_obstacles_matches_brute_force_on_a_sample(mixed_obstacles):
    rng = np.random.default_rng(1)
    obs = mixed_obstacles(rng)
    g = grid_from_obstacles((200, 200, 0.05, (0, 0)), obs, 0.2)  # speed: see the benchmarks
    assert g.fault.any()
    pick = rng.integers(0, 201, (400, 2))
    pts = pick * 0.05
    dist = np.min([ob.distance(pts) for ob in obs], axis=0)
    np.testing.assert_array_equal(g.fault[pick[:, 1], pick[:, 0]], dist < 0.2)
