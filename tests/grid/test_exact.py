"""Exact point-robot shortest paths (prfplan.grid.exact) against an independent brute force."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from shapely.geometry import LineString, Point, box

from prfplan.errors import InputError
from prfplan.grid.exact import ExactReference, exact_shortest_path, remembered_queries

_MOVINGAI = Path(__file__).resolve().parents[2] / ".." / "shared" / "maps" / "movingai"
MAPS = _MOVINGAI if _MOVINGAI.is_dir() else None


# ----------------------------------------------------------------------------- the oracle
def _geometry(occ, cell, origin):
    h, w = occ.shape
    ox, oy = origin
    half = cell / 2
    boxes = [
        box(ox + i * cell - half, oy + j * cell - half, ox + i * cell + half, oy + j * cell + half)
        for j, i in zip(*np.nonzero(occ), strict=True)
    ]
    world = box(ox - half, oy - half, ox + (w - 0.5) * cell, oy + (h - 0.5) * cell)
    # Everything outside the map rectangle is blocked: a frame of four boxes around it.
    x0, y0, x1, y1 = world.bounds
    frame = [box(x0 - cell, y0 - cell, x1 + cell, y0), box(x0 - cell, y1, x1 + cell, y1 + cell),
             box(x0 - cell, y0, x0, y1), box(x1, y0, x1 + cell, y1)]
    union = shapely.union_all(boxes + frame)
    return boxes, union, world


def _visible(p, q, union, world):
    seg = LineString([p, q]) if tuple(p) != tuple(q) else Point(p)
    if not world.covers(seg):
        return False
    return union is None or not seg.relate_pattern(union, "T********")


def brute_force_length(occ, start, goal, cell=1.0, origin=(0.0, 0.0)):
    """Dijkstra over the full visibility graph of all blocked-square corners + start, goal."""
    if tuple(start) == tuple(goal):
        return 0.0
    boxes, union, world = _geometry(occ, cell, origin)
    corners = {c for b in boxes for c in list(b.exterior.coords)[:4]}
    nodes = [tuple(start), tuple(goal), *sorted(corners)]
    n = len(nodes)
    rows, cols, vals = [], [], []
    for a in range(n):
        for b in range(a + 1, n):
            if _visible(nodes[a], nodes[b], union, world):
                d = math.dist(nodes[a], nodes[b])
                rows += [a, b]
                cols += [b, a]
                vals += [max(d, 1e-300)] * 2
    graph = csr_matrix((vals, (rows, cols)), shape=(n, n))
    return float(dijkstra(graph, indices=0)[1])


def check_polyline(result, occ, start, goal, cell=1.0, origin=(0.0, 0.0)):
    pts = result.points
    if not math.isfinite(result.length):
        assert pts.shape == (0, 2)
        return
    _, union, world = _geometry(occ, cell, origin)
    assert pts.dtype == np.float64 and pts.ndim == 2 and pts.shape[1] == 2
    np.testing.assert_allclose(pts[0], start, atol=1e-12)
    np.testing.assert_allclose(pts[-1], goal, atol=1e-12)
    for p, q in zip(pts[:-1], pts[1:], strict=True):
        assert _visible(tuple(p), tuple(q), union, world)
    length = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
    assert length == pytest.approx(result.length, abs=1e-9)


# --------------------------------------------------------------------------- hand cases
def test_free_map_is_straight_line():
    occ = np.zeros((6, 9), bool)
    r = exact_shortest_path(occ, (0, 0), (8, 5))
    assert r.length == pytest.approx(math.hypot(8, 5), abs=1e-12)
    assert r.points.shape == (2, 2)


def test_single_block_between():
    occ = np.zeros((5, 5), bool)
    occ[2, 2] = True
    r = exact_shortest_path(occ, (2, 0), (2, 4))
    assert r.length == pytest.approx(2 * math.hypot(0.5, 1.5) + 1, abs=1e-12)
    check_polyline(r, occ, (2, 0), (2, 4))


def test_wall_with_gap():
    occ = np.zeros((5, 7), bool)
    occ[2, :] = True
    occ[2, 2] = False  # gap at column 2
    r = exact_shortest_path(occ, (1, 0), (1, 4))
    assert r.length == pytest.approx(2 * math.hypot(0.5, 1.5) + 1, abs=1e-12)
    assert {(1.5, 1.5), (1.5, 2.5)} <= {tuple(p) for p in r.points}
    check_polyline(r, occ, (1, 0), (1, 4))


def test_map_border_beneath_blocked_cells_is_no_corridor():
    """Outside the map counts as blocked: the border edge of a blocked border cell is shared
    with the outside, so a wall touching both borders separates the map."""
    occ = np.zeros((5, 7), bool)
    occ[2, :] = True  # a full wall, touching both borders
    r = exact_shortest_path(occ, (1, 0), (1, 4))
    assert r.length == math.inf and r.points.shape == (0, 2)
    assert brute_force_length(occ, (1, 0), (1, 4)) == math.inf


def test_map_border_beside_free_cells_is_walkable():
    occ = np.zeros((3, 3), bool)
    occ[1, 1] = True
    start, goal = (-0.5, 0.0), (-0.5, 2.0)  # on the left border, beside free cells
    r = exact_shortest_path(occ, start, goal)
    assert r.length == pytest.approx(2.0, abs=1e-12)
    assert brute_force_length(occ, start, goal) == pytest.approx(2.0, abs=1e-12)
    check_polyline(r, occ, start, goal)


def test_diagonal_touching_blocks_pass_through_corner():
    occ = np.zeros((2, 2), bool)
    occ[0, 1] = occ[1, 0] = True
    r = exact_shortest_path(occ, (0, 0), (1, 1))
    assert r.length == pytest.approx(math.sqrt(2), abs=1e-12)


def test_edge_adjacent_blocks_are_a_wall():
    occ = np.zeros((4, 3), bool)
    occ[1, 1] = occ[2, 1] = True  # the straight line y = 1.5 runs along their shared edge
    r = exact_shortest_path(occ, (0, 1.5), (2, 1.5))
    assert r.length == pytest.approx(2 * math.hypot(0.5, 1) + 1, abs=1e-12)
    check_polyline(r, occ, (0, 1.5), (2, 1.5))


def test_unreachable():
    occ = np.zeros((5, 5), bool)
    occ[1:4, 1:4] = True
    occ[2, 2] = False  # a free cell walled in by edge-adjacent blocks
    r = exact_shortest_path(occ, (0, 0), (2, 2))
    assert r.length == math.inf and not r.found
    assert r.points.shape == (0, 2)


def test_cell_and_origin_scale():
    occ = np.zeros((5, 5), bool)
    occ[2, 2] = True
    r = exact_shortest_path(occ, (10.2, 3.0), (10.2, 3.8), cell=0.2, origin=(9.8, 3.0))
    assert r.length == pytest.approx(0.2 * (2 * math.hypot(0.5, 1.5) + 1), abs=1e-12)
    check_polyline(r, occ, (10.2, 3.0), (10.2, 3.8), cell=0.2, origin=(9.8, 3.0))


# ------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"start": (9, 0)}, "start"),
        ({"goal": (2, 2)}, "goal"),
        ({"goal": (np.nan, 0)}, "goal"),
        ({"start": (1, 2, 3)}, "start"),
        ({"cell": 0.0}, "cell"),
        ({"cell": -1}, "cell"),
        ({"origin": (0, math.inf)}, "origin"),
        ({"occupied": np.zeros(4, bool)}, "occupied"),
        ({"radius": -0.5}, "radius"),
        ({"radius": math.inf}, "radius"),
    ],
)
def test_bad_input(kwargs, word):
    occ = np.zeros((5, 5), bool)
    occ[2, 2] = True
    args = {"occupied": occ, "start": (0, 0), "goal": (4, 4)} | kwargs
    with pytest.raises(InputError, match=word) as info:
        exact_shortest_path(**args)
    assert "\n" not in str(info.value)


# ----------------------------------------------------------------------- property tests
@st.composite
def small_maps(draw):
    h = draw(st.integers(1, 8))
    w = draw(st.integers(1, 8))
    density = draw(st.sampled_from([0.1, 0.3, 0.5]))
    seed = draw(st.integers(0, 2**32 - 1))
    occ = np.random.default_rng(seed).random((h, w)) < density
    free = np.argwhere(~occ)
    if len(free) == 0:
        occ[0, 0] = False
        free = np.argwhere(~occ)
    s = free[draw(st.integers(0, len(free) - 1))]
    g = free[draw(st.integers(0, len(free) - 1))]
    jitter = draw(st.sampled_from([0.0, 0.5]))  # cell centres or cell corners
    start = (float(s[1]) - jitter, float(s[0]) - jitter)
    goal = (float(g[1]) + jitter, float(g[0]) + jitter)
    return occ, start, goal


@settings(max_examples=150, deadline=None)
@given(small_maps())
def test_matches_brute_force(case):
    occ, start, goal = case
    try:
        r = exact_shortest_path(occ, start, goal)
    except InputError:  # a jittered corner may sit in a wall between blocked cells
        return
    expect = brute_force_length(occ, start, goal)
    if math.isinf(expect):
        assert math.isinf(r.length)
    else:
        assert r.length == pytest.approx(expect, abs=1e-9)
    check_polyline(r, occ, start, goal)


# ------------------------------------------------------------------------------- MovingAI
SCENS = [
    "Berlin_1_256-even-10",
    "den312d-even-10",
    "maze-32-32-2-even-10",
    "random-32-32-20-random-1",
    "room-32-32-4-even-10",
    "warehouse-10-20-10-2-1-even-10",
]


@pytest.mark.parametrize("name", SCENS)
def test_movingai_bounds(name):
    scen = MAPS / f"{name}.scen" if MAPS is not None else None
    if scen is None or not scen.is_file():
        pytest.skip("shared MovingAI maps not available")
    from prfplan.world.maps import load_movingai_map, load_movingai_scen

    entries = load_movingai_scen(scen)
    m = load_movingai_map(MAPS / entries[0].map_name)
    ref = ExactReference(m.blocked, m.resolution, m.origin)
    step = max(1, len(entries) // 25)
    for k, e in enumerate(entries[::step]):
        s, g = m.cell_xy([e.start])[0], m.cell_xy([e.goal])[0]
        r = ref.path(s, g)
        # the octile path (no corner cutting) is a valid point path: an upper bound
        assert r.length <= e.optimal_length + 1e-6
        # octile / 1.0824 is NOT a lower bound with obstacles (any-angle paths slip through
        # diagonal corners the octile path must walk around); the straight line is.
        assert r.length >= math.dist(s, g) - 1e-9
        if k < 3:
            check_polyline(r, m.blocked, s, g, m.resolution, m.origin)


def test_repeated_queries_are_remembered_only_within_a_block():
    occ = np.zeros((6, 8), bool)
    occ[1:5, 3] = True
    ref = ExactReference(occ)
    outside = ref.path((0.0, 2.0), (7.0, 2.0))
    assert ref.path((0.0, 2.0), (7.0, 2.0)) is not outside  # no memo outside a block
    with remembered_queries():
        first = ref.path((0.0, 2.0), (7.0, 2.0))
        assert ref.path((0.0, 2.0), (7.0, 2.0)) is first
        assert not first.points.flags.writeable  # shared answers cannot be changed
        other = ref.path((0.0, 2.0), (7.0, 3.0))
        assert other is not first and other.length != first.length
        twin = ExactReference(occ)  # another reference: its own answers
        assert twin.path((0.0, 2.0), (7.0, 2.0)) is not first
    assert ref.path((0.0, 2.0), (7.0, 2.0)) is not first  # forgotten after the block
    assert first.length == outside.length and np.array_equal(first.points, outside.points)
