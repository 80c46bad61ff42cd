"""Inflation of occupancy by a clearance, checked against a shapely brute force."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from prfplan.errors import InputError
from prfplan.grid import Grid
from prfplan.grid.inflate import (
    blocked_edges_from_clearance,
    grid_from_occupancy_map,
    inflate,
    square_distance,
)
from prfplan.world.maps import OccupancyMap

METHODS = ("numba", "numpy", "edt")
TIE = 1e-9  # m: brute-force distances this close to the clearance are not asserted


def blocked_boxes(occ, cell, origin):
    ys, xs = np.nonzero(occ)
    cx = origin[0] + xs * cell
    cy = origin[1] + ys * cell
    h = cell / 2
    return shapely.box(cx - h, cy - h, cx + h, cy + h)


def brute_force(occ, cell, clearance, origin=(0.0, 0.0)):
    """(fault [y, x], near-tie mask [y, x]) from shapely distances to the blocked boxes."""
    occ = np.asarray(occ, bool)
    h, w = occ.shape
    boxes = blocked_boxes(occ, cell, origin)
    jj, ii = np.mgrid[0:h, 0:w]
    points = shapely.points(origin[0] + ii.ravel() * cell, origin[1] + jj.ravel() * cell)
    if len(boxes) == 0:
        return np.zeros_like(occ), np.zeros_like(occ)
    union = shapely.union_all(boxes)
    dist = shapely.distance(points, union).reshape(h, w)
    if clearance == 0:
        fault = shapely.contains_properly(union, points).reshape(h, w) | occ
        return fault, np.zeros_like(occ)
    return dist < clearance, np.abs(dist - clearance) <= TIE * max(1.0, clearance)


def check(occ, cell, clearance, origin=(0.0, 0.0)):
    want, tie = brute_force(occ, cell, clearance, origin)
    for method in METHODS:
        got = inflate(occ, cell, clearance, method=method)
        assert got.shape == occ.shape and got.dtype == bool
        bad = (got != want) & ~tie
        assert not bad.any(), (method, np.argwhere(bad).tolist(), clearance, cell)
        # never mark a truly colliding node free (even at near-ties: only on the far side)
        assert not (want & ~got & ~tie).any()
    return want


occupancy = st.tuples(st.integers(1, 9), st.integers(1, 9)).flatmap(
    lambda shape: arrays(bool, shape, elements=st.booleans() | st.just(False))
)


@settings(max_examples=150, deadline=None)
@given(
    occ=occupancy,
    cell=st.floats(0.05, 3.0),
    ratio=st.floats(0.0, 4.0),
    origin=st.tuples(st.floats(-50, 50), st.floats(-50, 50)),
)
def test_inflate_matches_brute_force(occ, cell, ratio, origin):
    check(occ, cell, ratio * cell, origin)


@settings(max_examples=60, deadline=None)
@given(occ=occupancy, cell=st.floats(0.1, 2.0), ratio=st.floats(0.0, 3.0))
def test_axis_edges_between_free_nodes_never_clip(occ, cell, ratio):
    clearance = ratio * cell
    fault = inflate(occ, cell, clearance)
    right, up = blocked_edges_from_clearance(occ, cell, clearance)
    assert right.shape == (occ.shape[0], occ.shape[1] - 1)
    assert up.shape == (occ.shape[0] - 1, occ.shape[1])
    assert not right.any() and not up.any()
    boxes = blocked_boxes(occ, cell, (0.0, 0.0))
    if len(boxes) == 0:
        return
    union = shapely.union_all(boxes)
    h, w = occ.shape
    segs = []
    for j in range(h):
        for i in range(w):
            if i + 1 < w and not (fault[j, i] or fault[j, i + 1]):
                segs.append(((i * cell, j * cell), ((i + 1) * cell, j * cell)))
            if j + 1 < h and not (fault[j, i] or fault[j + 1, i]):
                segs.append(((i * cell, j * cell), (i * cell, (j + 1) * cell)))
    if not segs:
        return
    lines = shapely.linestrings(segs)
    d = shapely.distance(lines, union)
    assert (d >= clearance - TIE * max(1.0, clearance)).all()
    if clearance == 0:
        assert not shapely.crosses(lines, union).any()
    # including the edges at fault nodes: exactly the edges touching a fault node
    r_all, u_all = blocked_edges_from_clearance(occ, cell, clearance, include_fault_endpoints=True)
    assert (r_all == (fault[:, :-1] | fault[:, 1:])).all()
    assert (u_all == (fault[:-1, :] | fault[1:, :])).all()


def test_edges_against_a_weaker_fault_array():
    occ = np.zeros((3, 5), bool)
    occ[1, 2] = True
    weak = np.zeros_like(occ)  # a caller that forgot to inflate
    right, up = blocked_edges_from_clearance(occ, 1.0, 0.7, fault=weak)
    exact = inflate(occ, 1.0, 0.7)
    assert (right == (exact[:, :-1] | exact[:, 1:])).all()
    assert right.any() and up.any()


def test_exact_ties_and_square_versus_centre_distance():
    occ = np.zeros((7, 7), bool)
    occ[3, 3] = True
    # a side neighbour is exactly 0.5 from the square: fault iff clearance > 0.5
    assert not inflate(occ, 1.0, 0.5)[3, 4]
    assert inflate(occ, 1.0, 0.5 + 1e-12)[3, 4]
    # the diagonal neighbour is sqrt(0.5) = 0.7071 from the corner (centre distance 1.414,
    # centre - cell/2 = 0.914 would be wrong)
    assert not inflate(occ, 1.0, 0.707)[4, 4]
    assert inflate(occ, 1.0, 0.7072)[4, 4]
    # node (5, 3+2): offset (2, 2) -> corner distance sqrt(1.5^2 + 1.5^2) = 2.1213
    assert not inflate(occ, 1.0, 2.12)[5, 5] and inflate(occ, 1.0, 2.13)[5, 5]
    # offset (3, 0): 2.5; offset (3, 1): sqrt(2.5^2 + 0.5^2) = 2.5495
    f = inflate(occ, 1.0, 2.52)
    assert f[3, 6] and not f[4, 6]
    d = square_distance(occ, 2.0)
    assert d[3, 3] == 0 and d[3, 4] == 1.0 and d[4, 4] == pytest.approx(np.sqrt(0.5) * 2)
    assert np.isinf(square_distance(np.zeros((2, 2)), 1.0)).all()
    for method in METHODS:
        assert (inflate(occ, 1.0, 0.0, method=method) == occ).all()
        assert (inflate(occ, 1.0, 0.5, method=method) == occ).all()
        assert inflate(occ, 1.0, 100.0, method=method).all()
        assert not inflate(np.zeros((4, 3)), 0.5, 3.0, method=method).any()


def test_methods_agree_on_larger_maps():
    rng = np.random.default_rng(7)
    for density in (0.002, 0.05, 0.3):
        occ = rng.random((83, 121)) < density
        for clearance in (0.0, 0.04, 0.26, 0.5, 1.37, 3.9):
            got = [inflate(occ, 0.2, clearance, method=m) for m in METHODS]
            assert all((g == got[0]).all() for g in got[1:]), (density, clearance)
            d = square_distance(occ, 0.2)
            if clearance > 0:
                near = np.abs(d - clearance) < 1e-9
                assert ((got[0] == (d < clearance)) | near).all()


def test_input_validation():
    with pytest.raises(InputError):
        inflate(np.zeros(3), 1.0, 0.1)
    with pytest.raises(InputError):
        inflate(np.zeros((2, 2)), 0.0, 0.1)
    with pytest.raises(InputError):
        inflate(np.zeros((2, 2)), 1.0, -0.1)
    with pytest.raises(InputError):
        inflate(np.zeros((2, 2)), 1.0, float("nan"))
    with pytest.raises(InputError):
        inflate(np.zeros((2, 2)), 1.0, 0.1, method="fast")


def test_grid_from_occupancy_map_non_square_non_unit():
    occ = np.zeros((4, 6), bool)
    occ[3, 0] = True  # top-left
    unk = np.zeros_like(occ)
    unk[0, 5] = True
    omap = OccupancyMap(occupied=occ, resolution=0.5, origin=(-1.0, 2.0), unknown=unk)
    g = grid_from_occupancy_map(omap, clearance=0.3)
    assert isinstance(g, Grid)
    assert (g.m, g.n, g.cell, g.origin, g.clearance) == (5, 3, 0.5, (-1.0, 2.0), 0.3)
    assert (g.occupied == (occ | unk)).all()
    assert (g.fault == inflate(occ | unk, 0.5, 0.3)).all()
    assert g.fault[3, 1] and g.fault[2, 0] and not g.fault[2, 1]  # 0.25 side, 0.354 diagonal
    assert not g.blocked_right.any() and not g.blocked_up.any()
    assert g.node_of((-1.0, 3.5)) == (0, 3)
    g0 = grid_from_occupancy_map(omap)
    assert (g0.fault == (occ | unk)).all() and g0.clearance == 0.0
    omap2 = OccupancyMap(
        occupied=occ, resolution=0.5, origin=(-1.0, 2.0), unknown=unk, unknown_is_blocked=False
    )
    assert (grid_from_occupancy_map(omap2).fault == occ).all()
