"""The disc robot's exact reference (prfplan.grid.exact_disc) against brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from shapely.geometry import LineString, Point, box

from prfplan.errors import InputError, LimitError
from prfplan.grid import exact_disc
from prfplan.grid.exact import ExactReference
from prfplan.grid.exact_disc import ARC_POINTS, DiscReference

SAMPLES = 24  # points per quarter arc in the brute force


def _blocked(occ: np.ndarray):
    """Blocked squares and the outside (a frame one cell thick), world metres, cell 1 m,
    cell (0, 0) centred on the origin."""
    h, w = occ.shape
    squares = [box(i - 0.5, j - 0.5, i + 0.5, j + 0.5)
               for j, i in zip(*np.nonzero(occ), strict=True)]
    frame = box(-1.5, -1.5, w + 0.5, h + 0.5).difference(box(-0.5, -0.5, w - 0.5, h - 0.5))
    return shapely.union_all(squares + [frame])


def _brute_force(occ: np.ndarray, r: float, start, goal) -> float:
    """Dijkstra over start, goal and SAMPLES + 1 points on each convex corner's quarter arc,
    on a circle of radius r / cos(step / 2) so that the chords between samples keep r;
    edges: every pair whose segment keeps r from the blocked region (shapely).  A feasible
    path, so never shorter than the optimum, and longer by the sampling error only."""
    region = _blocked(occ)
    h, w = occ.shape
    pad = np.pad(occ, 1, constant_values=True)
    step = 0.5 * math.pi / SAMPLES
    rr = r / math.cos(0.5 * step)
    nodes = [np.asarray(start, float), np.asarray(goal, float)]
    for b in range(h + 1):
        for a in range(w + 1):
            cells = (pad[b, a], pad[b, a + 1], pad[b + 1, a], pad[b + 1, a + 1])  # LL LR UL UR
            if sum(cells) != 1:
                continue
            begin = (0.0, 0.5, 1.5, 1.0)[cells.index(True)] * math.pi
            corner = np.array([a - 0.5, b - 0.5])
            for t in begin + step * np.arange(SAMPLES + 1):
                nodes.append(corner + rr * np.array([math.cos(t), math.sin(t)]))
    P = np.array(nodes)
    n = len(P)
    rows, cols = np.triu_indices(n, 1)
    lines = shapely.linestrings(np.stack((P[rows], P[cols]), axis=1))
    shapely.prepare(region)
    keep = shapely.distance(lines, region) >= r - 1e-9
    rows, cols = rows[keep], cols[keep]
    weights = np.hypot(*(P[cols] - P[rows]).T) + 1e-300
    graph = csr_matrix((weights, (rows, cols)), shape=(n, n))
    return float(dijkstra(graph, directed=False, indices=0)[1])


def _free_point(rng: np.random.Generator, region, r: float, w: int, h: int):
    """A random point of the map at least r from the blocked region (or the last tried)."""
    for _ in range(200):
        p = tuple(float(c) for c in rng.uniform((-0.5, -0.5), (w - 0.5, h - 0.5)))
        if Point(p).distance(region) >= r:
            break
    return p


CASES = [  # (seed, radius cells); the larger radii merge the grown squares
    (1, 0.1), (2, 0.3), (3, 0.45), (4, 0.3), (5, 0.2), (6, 0.4),
    (7, 0.55), (8, 0.7), (9, 1.05), (10, 1.6), (12, 2.2),
]
# Radii of exactly half a whole number of cells are avoided: gaps of exactly 2r between
# squares are then common, which the exact reference passes (touching) and the brute force,
# whose sampled arcs lie a little outside r, cannot.


@pytest.mark.parametrize(("seed", "r"), CASES)
def test_disc_reference_equals_brute_force_on_random_maps(seed: int, r: float):
    rng = np.random.default_rng(seed)
    grow = 2 * math.ceil(r - 0.5)  # larger maps for larger discs, to leave room for them
    occ = rng.random((6 + grow, 7 + grow)) < (0.25 if r < 0.5 else 0.15 if r < 1.5 else 0.07)
    free = np.argwhere(~occ)
    ref = DiscReference(occ, 1.0, (0.0, 0.0), r)
    region = _blocked(occ)
    checked = 0
    h, w = occ.shape
    for _ in range(12 if r < 0.5 else 4):  # the brute force is slow on the larger maps
        if r < 0.5:  # cell centres
            (sj, si), (gj, gi) = free[rng.choice(len(free), 2, replace=False)]
            s, g = (float(si), float(sj)), (float(gi), float(gj))
        else:  # free points anywhere: few cell centres keep r >= 1/2 from every square
            s, g = (_free_point(rng, region, r, w, h) for _ in range(2))
        if Point(s).distance(region) < r or Point(g).distance(region) < r:
            continue
        exact = ref.path(s, g)
        brute = _brute_force(occ, r, s, g)
        if not math.isfinite(brute):
            assert not exact.found
            continue
        checked += 1
        assert exact.length <= brute + 1e-9
        assert brute <= exact.length * (1 + 2e-3) + 1e-9
        # the returned polyline starts and ends at the query and keeps the clearance
        assert np.array_equal(exact.points[0], s) and np.array_equal(exact.points[-1], g)
        sagitta = r * (1 - math.cos(0.25 * math.pi / ARC_POINTS))  # chords of the arcs
        assert LineString(exact.points).distance(region) >= r - sagitta - 1e-9
        # never shorter than the point robot's optimum
        assert exact.length >= ExactReference(occ).path(s, g).length - 1e-9
    assert checked >= 3


def test_a_wall_is_passed_around_its_corner_arcs():
    occ = np.zeros((5, 7), bool)
    occ[1:4, 3] = True  # wall x in [2.5, 3.5], y in [0.5, 3.5]; passages 1 cell high
    p = DiscReference(occ, 1.0, (0.0, 0.0), 0.3).path((0.0, 2.0), (6.0, 2.0))
    d = math.hypot(2.5, 1.5)  # start to the corner (2.5, 0.5)
    tangent = math.sqrt(d * d - 0.09)
    arc = 0.3 * (1.5 * math.pi - (math.atan2(1.5, -2.5) + math.acos(0.3 / d)))
    assert p.length == pytest.approx(2 * (tangent + arc) + 1.0, rel=1e-12)


def test_narrow_gap_closes_and_ends_near_walls_are_unreachable():
    occ = np.zeros((3, 5), bool)
    occ[0, 2] = occ[2, 2] = True  # one free cell between: 1 m wide gap
    ref = DiscReference(occ, 1.0, (0.0, 0.0), 0.45)
    assert ref.path((0.0, 1.0), (4.0, 1.0)).found  # 0.9 m disc passes a 1 m gap
    assert not ref.path((0.0, -0.1), (4.0, 1.0)).found  # 0.4 from the border: too close
    diagonal = np.zeros((2, 2), bool)
    diagonal[0, 0] = diagonal[1, 1] = True  # only a zero-width pinch joins the free cells
    assert not DiscReference(diagonal, 1.0, (0.0, 0.0), 0.1).path((1.0, 0.0), (0.0, 1.0)).found


def test_metric_maps_scale_with_cell_and_origin():
    occ = np.zeros((5, 7), bool)
    occ[1:4, 3] = True
    unit = DiscReference(occ, 1.0, (0.0, 0.0), 0.3).path((0.0, 1.5), (6.0, 1.0))
    metric = DiscReference(occ, 0.05, (-2.0, 1.0), 0.015).path((-2.0, 1.075), (-1.7, 1.05))
    assert metric.length == pytest.approx(0.05 * unit.length, rel=1e-12)
    assert np.allclose(metric.points, (-2.0, 1.0) + 0.05 * unit.points, atol=1e-12)


@pytest.mark.parametrize("radius", [0.0, -0.1, math.nan, math.inf, -math.inf])
def test_bad_radii_are_refused(radius: float):
    with pytest.raises(InputError, match="radius"):
        DiscReference(np.zeros((3, 3), bool), 1.0, (0.0, 0.0), radius)


def test_a_map_of_too_many_corners_is_refused_as_a_limit(monkeypatch):
    occ = np.zeros((5, 5), bool)
    occ[1, 1] = occ[3, 3] = True  # 8 convex corners
    monkeypatch.setattr(exact_disc, "MAX_CIRCLES", 7)
    with pytest.raises(LimitError, match="at most 7 convex corners .* found 8"):
        DiscReference(occ, 1.0, (0.0, 0.0), 0.3)
    monkeypatch.setattr(exact_disc, "MAX_CIRCLES", 8)
    assert DiscReference(occ, 1.0, (0.0, 0.0), 0.3).circle_count == 8


def test_a_radius_larger_than_the_map_is_accepted_and_unreachable():
    ref = DiscReference(np.zeros((3, 4), bool), 1.0, (0.0, 0.0), 2.5)
    assert not ref.path((1.0, 1.0), (2.0, 1.0)).found
    # 1.5 cells fit a 3 x 4 map only along its middle line, touching both walls
    assert DiscReference(np.zeros((3, 4), bool), 1.0, (0.0, 0.0), 1.5).path(
        (1.0, 1.0), (2.0, 1.0)).length == pytest.approx(1.0, rel=1e-12)


def test_points_far_outside_the_map_are_unreachable():
    ref = DiscReference(np.zeros((3, 4), bool), 1.0, (0.0, 0.0), 0.2)
    assert not ref.path((-5.0, 1.0), (-5.0, 2.0)).found
    assert not ref.path((1.0, 1.0), (1.0, 9.0)).found


def test_merged_squares_close_a_gap_of_one_cell():
    occ = np.zeros((9, 7), bool)
    occ[2:4, 3] = occ[5:7, 3] = True  # a one-cell gap at y = 4, two-cell passages at the rims
    s, g = (1.0, 4.0), (5.0, 4.0)
    assert DiscReference(occ, 1.0, (0.0, 0.0), 0.45).path(s, g).length == pytest.approx(4.0)
    p = DiscReference(occ, 1.0, (0.0, 0.0), 0.6).path(s, g)  # 1.2 m: around, by a rim
    brute = _brute_force(occ, 0.6, s, g)
    assert p.length <= brute + 1e-9 and brute <= p.length * (1 + 2e-3)
    assert p.length > 8.0
    assert LineString(p.points).distance(_blocked(occ)) >= 0.6 * (1 - 1e-6) - 0.6 * (
        1 - math.cos(0.25 * math.pi / ARC_POINTS))


def test_an_arc_partly_covered_by_another_square_is_not_travelled(monkeypatch):
    import prfplan.grid.exact_disc as exact_disc

    occ = np.zeros((12, 12), bool)
    occ[4, 6] = True  # its upper left corner (5.5, 4.5) has the arc from 90 to 180 degrees,
    occ[7, 3] = True  # whose middle this square covers at r = 1.7 (not its ends)
    s, g = (3.5, 2.0), (9.0, 6.5)
    exact = DiscReference(occ, 1.0, (0.0, 0.0), 1.7).path(s, g)
    brute = _brute_force(occ, 1.7, s, g)
    assert exact.length <= brute + 1e-9 and brute <= exact.length * (1 + 2e-3)
    # with every quarter arc taken as free (as below half a cell) the covered arc is used
    monkeypatch.setattr(exact_disc, "FREE_ARC_CELLS", math.inf)
    cut = DiscReference(occ, 1.0, (0.0, 0.0), 1.7).path(s, g)
    assert cut.length < exact.length - 0.05


@pytest.mark.parametrize("block", [7, 40])  # one row of pairs per block, or several
def test_tangents_built_in_blocks_equal_one_block(monkeypatch, block: int):
    import prfplan.grid.exact_disc as exact_disc

    occ = np.random.default_rng(9).random((9, 11)) < 0.25
    whole = DiscReference(occ, 1.0, (0.0, 0.0), 0.3)
    assert whole.circle_count > 20
    monkeypatch.setattr(exact_disc, "PAIR_BLOCK", block)
    blocked = DiscReference(occ, 1.0, (0.0, 0.0), 0.3)
    for field_name in ("a", "b", "circle_a", "circle_b", "angle_a", "angle_b"):
        assert np.array_equal(getattr(whole._edges, field_name),
                              getattr(blocked._edges, field_name)), field_name
    free = np.argwhere(~occ)
    (sj, si), (gj, gi) = free[0], free[-1]
    assert whole.path((float(si), float(sj)), (float(gi), float(gj))).length == \
        blocked.path((float(si), float(sj)), (float(gi), float(gj))).length
