"""The compiled helpers of the optimal legs and of the enumerated search against the plain
formulas they replace (planner/corridor.py, planner/feasible.py)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from prfplan import jit
from prfplan.engine import engine_to_moves, moves_to_engine, rank_of_moves
from prfplan.grid.lattice import Grid, Lattice
from prfplan.grid.route import monotone_path_exists
from prfplan.planner.corridor import (
    corridor_faults,
    corridor_legs,
    corridor_reach,
    hop_widths,
    merge_hops,
    segment_array,
    snap_hops,
    snap_walk,
)
from prfplan.planner.feasible import feasible_vector, unrank_moves
from prfplan.planner.optimal import WIDTHS, snap_candidates
from prfplan.planner.options import PlanOptions
from prfplan.planner.search import dp_search
from prfplan.ranking import sorted_paths


@pytest.fixture(autouse=True)
def compiled(monkeypatch):
    """The compiled kernels (not their Python bodies) for every size."""
    monkeypatch.setattr(jit, "_compiled_in_use", True)


def numpy_corridor(shape, segments, width) -> np.ndarray:
    """The corridor formula as numpy computed it before: per segment, on its padded box."""
    h, w = shape
    allowed = np.zeros(shape, bool)
    pad = int(math.ceil(width))
    for p, q in segments:
        p_, q_ = np.asarray(p, float), np.asarray(q, float)
        i0, i1 = max(0, min(p[0], q[0]) - pad), min(w - 1, max(p[0], q[0]) + pad)
        j0, j1 = max(0, min(p[1], q[1]) - pad), min(h - 1, max(p[1], q[1]) + pad)
        jj, ii = np.mgrid[j0:j1 + 1, i0:i1 + 1]
        d = q_ - p_
        span = float(d @ d)
        t = np.zeros(ii.shape) if span == 0 else np.clip(
            ((ii - p_[0]) * d[0] + (jj - p_[1]) * d[1]) / span, 0.0, 1.0)
        allowed[j0:j1 + 1, i0:i1 + 1] |= np.hypot(ii - p_[0] - t * d[0],
                                                  jj - p_[1] - t * d[1]) <= width
    return allowed


def random_segments(rng, shape, count):
    h, w = shape
    nodes = [(int(rng.integers(w)), int(rng.integers(h))) for _ in range(count + 1)]
    return list(zip(nodes[:-1], nodes[1:], strict=True))


def random_grid(rng, h, w, density) -> Grid:
    return Grid(w - 1, h - 1, fault=rng.random((h, w)) < density,
                blocked_right=rng.random((h, w - 1)) < 0.05,
                blocked_up=rng.random((h - 1, w)) < 0.05)


def test_corridor_faults_are_the_faults_or_outside_the_corridor():
    rng = np.random.default_rng(4)
    kept = 0
    for _ in range(300):
        shape = (int(rng.integers(1, 40)), int(rng.integers(1, 40)))
        fault = rng.random(shape) < rng.uniform(0.0, 0.5)
        segments = random_segments(rng, shape, int(rng.integers(1, 4)))
        width = float(rng.choice([2.0, 4.0, 8.0, 0.0, 1.5, rng.uniform(0, 6)]))
        out = corridor_faults(fault, segment_array(segments), width)
        expected = fault | ~numpy_corridor(shape, segments, width)
        np.testing.assert_array_equal(out, expected)
        kept += int((~out).sum())
    assert kept > 1000  # corridors with free nodes inside were exercised


def test_corridor_boundary_nodes_at_exactly_the_width_are_inside():
    allowed = ~corridor_faults(np.zeros((7, 13), bool), segment_array([((2, 2), (8, 2))]), 2.0)
    assert allowed[0, 2:9].all() and allowed[4, 2:9].all()  # exactly 2 from the side
    assert allowed[2, 0] and allowed[2, 10]  # exactly 2 beyond either end
    assert not allowed[4, 9] and not allowed[3, 0] and not allowed[2, 11] and not allowed[5, 5]
    assert allowed.sum() == 7 * 5 + 2 * 4  # the rectangle and two rounded caps of 4 nodes


def test_corridor_reach_is_monotone_path_exists_on_the_corridor_grid():
    rng = np.random.default_rng(5)
    answers = set()
    for _ in range(500):
        h, w = int(rng.integers(2, 30)), int(rng.integers(2, 30))
        grid = random_grid(rng, h, w, rng.uniform(0.0, 0.35))
        segments = random_segments(rng, (h, w), int(rng.integers(1, 4)))
        width = float(rng.choice([2.0, 4.0, 8.0]))
        start, goal = segments[0][0], segments[-1][1]
        fault = grid.fault | ~numpy_corridor((h, w), segments, width)
        corridor = Grid(grid.m, grid.n, fault=fault, blocked_right=grid.blocked_right,
                        blocked_up=grid.blocked_up)
        expected = monotone_path_exists(corridor, start, goal)
        found = corridor_reach(grid.fault, grid.blocked_right, grid.blocked_up, *start, *goal,
                               segment_array(segments), width)
        assert found == expected, (segments, width)
        answers.add(expected)
    assert answers == {True, False}


def python_snapped(grid: Grid, cells: np.ndarray, start, goal):
    """The vertex snapping as Python did it (snap_candidates + monotone_path_exists)."""
    nodes = [start]
    for k in range(1, len(cells) - 1):
        free = snap_candidates(grid.fault, cells[k - 1], cells[k], cells[k + 1])
        if not free:
            return None
        node = next((n for n in free if monotone_path_exists(grid, nodes[-1], n)), free[0])
        if node != nodes[-1]:
            nodes.append(node)
    if nodes[-1] == goal and len(nodes) > 1:
        nodes.pop()
    nodes.append(goal)
    return nodes


def random_route(rng, size: int, density: float):
    """A random grid (sides 2..size-1, fault density up to ``density``), two distinct free
    nodes and the cells (.0 / .5 coordinates) of a route between them through up to five
    random points; None when the grid has fewer than two free nodes."""
    h, w = int(rng.integers(2, size)), int(rng.integers(2, size))
    grid = random_grid(rng, h, w, rng.uniform(0.0, density))
    free = np.argwhere(~grid.fault)
    if len(free) < 2:
        return None
    (sj, si), (gj, gi) = free[rng.choice(len(free), 2, replace=False)]
    inner = rng.integers(0, 2 * max(h, w), (int(rng.integers(0, 6)), 2)) / 2.0
    cells = np.vstack(([si + 0.5, sj + 0.5], inner % [w + 0.5, h + 0.5], [gi + 0.5, gj + 0.5]))
    return grid, (int(si), int(sj)), (int(gi), int(gj)), cells


def test_snap_walk_is_the_python_snapping():
    rng = np.random.default_rng(11)
    lengths = set()
    for _ in range(400):
        drawn = random_route(rng, 25, 0.5)
        if drawn is None:
            continue
        grid, start, goal, cells = drawn
        expected = python_snapped(grid, cells, start, goal)
        found = snap_walk(grid.fault, grid.blocked_right, grid.blocked_up, cells, *start, *goal)
        if expected is None:
            assert len(found) == 0
        else:
            assert [tuple(n) for n in found.tolist()] == expected
            lengths.add(len(expected))
    assert len(lengths) >= 4


def random_lattice(rng, m, n, density) -> Lattice:
    return Lattice(m, n, rng.random((n + 1, m + 1)) < density,
                   rng.random((n + 1, m)) < density / 2, rng.random((n, m + 1)) < density / 2)


def assert_same_vector(lattice: Lattice) -> None:
    expected = sorted_paths(lattice)
    found = feasible_vector(lattice)
    assert len(found) == len(expected)
    np.testing.assert_array_equal(found.ranks, np.asarray(expected.ranks, np.int64))
    np.testing.assert_array_equal(found.vertices, np.asarray(expected.vertices))
    for k in range(min(len(found), 12)):
        moves, engine = found.path(k)
        assert engine == expected.engine(k)
        np.testing.assert_array_equal(found.moves(k), moves)
        reference = engine_to_moves(expected.engine(k), lattice.m)
        assert moves.dtype == reference.dtype
        np.testing.assert_array_equal(moves, reference)
        assert moves_to_engine(moves) == expected.engine(k)


def test_feasible_vector_is_the_sorted_paths_vector():
    rng = np.random.default_rng(7)
    for _ in range(300):
        m, n = int(rng.integers(0, 11)), int(rng.integers(0, 11))
        assert_same_vector(random_lattice(rng, m, n, rng.uniform(0.0, 0.4)))
    assert_same_vector(Lattice.free(7, 6))
    assert_same_vector(Lattice.free(30, 2))  # long straight tails
    assert_same_vector(Lattice.with_faults(4, 3, [(0, 0)]))  # start blocked: empty
    assert len(feasible_vector(Lattice.with_faults(4, 3, [(4, 3)]))) == 0
    assert len(feasible_vector(Lattice.free(0, 0))) == 1


def test_unrank_moves_inverts_rank_of_moves():
    rng = np.random.default_rng(2)
    for _ in range(200):
        m, n = int(rng.integers(0, 15)), int(rng.integers(0, 15))
        rank = int(rng.integers(math.comb(m + n, n)))
        moves, engine = unrank_moves(rank, m, n)
        assert engine == moves_to_engine(moves)
        assert int(np.count_nonzero(moves == 0)) == n
        assert rank_of_moves(moves) == rank


def test_dp_candidates_carry_the_engine_of_their_moves():
    rng = np.random.default_rng(4)
    lattices = [Lattice.free(5, 0), Lattice.free(0, 4), Lattice.free(0, 0), Lattice.free(6, 5)]
    lattices += [random_lattice(rng, 8, 7, 0.05) for _ in range(10)]
    seen = 0
    for lattice in lattices:
        for candidate in itertools.islice(dp_search(lattice, PlanOptions()).candidates, 4):
            assert candidate.engine == moves_to_engine(candidate.moves)
            seen += 1
    assert seen >= 20


def test_the_walks_python_body_calls_no_compiled_kernel():
    """Small lattices run the walk's Python body before numba is set up (prfplan.jit); a
    compiled kernel called from it would set numba up all the same (about half a second)."""
    from numba.core.registry import CPUDispatcher

    from prfplan.planner.feasible import _walk

    body = _walk.py_func
    assert [name for name in body.__code__.co_names
            if isinstance(body.__globals__.get(name), CPUDispatcher)] == []
    ranks, verts = body(*(np.asarray(a) for a in (Lattice.free(4, 3).fault,
                                                  Lattice.free(4, 3).blocked_right,
                                                  Lattice.free(4, 3).blocked_up)))
    np.testing.assert_array_equal(ranks, np.arange(35))


def corridor_holds(grid: Grid, segments, width: float, a, b) -> bool:
    """monotone_path_exists on ``grid`` with the nodes outside the corridor made faults."""
    fault = grid.fault | ~numpy_corridor(grid.fault.shape, segments, width)
    return monotone_path_exists(Grid(grid.m, grid.n, fault=fault,
                                     blocked_right=grid.blocked_right,
                                     blocked_up=grid.blocked_up), a, b)


def test_snap_hops_and_corridor_legs_are_their_parts():
    """The two calls of optimal_legs: snap_walk of the world points' cells then
    hop_widths; merge_hops then each corridor group's corridor_faults."""
    rng = np.random.default_rng(21)
    corridors = 0
    for _ in range(300):
        drawn = random_route(rng, 30, 0.4)
        if drawn is None:
            continue
        grid, (si, sj), (gi, gj), cells = drawn
        cell, origin = float(rng.choice([1.0, 0.05, 0.3])), rng.uniform(-5, 5, 2)
        points = origin + (cells - 0.5) * cell
        segments, widths, all_found = snap_hops(
            grid.fault, grid.blocked_right, grid.blocked_up, points, float(origin[0]),
            float(origin[1]), cell, int(si), int(sj), int(gi), int(gj), WIDTHS)
        nodes = snap_walk(grid.fault, grid.blocked_right, grid.blocked_up,
                          (points - origin) / cell + 0.5, int(si), int(sj), int(gi), int(gj))
        if len(nodes) == 0:
            assert segments.shape == (0, 4)
            continue
        np.testing.assert_array_equal(segments, np.hstack((nodes[:-1], nodes[1:])))
        expected = hop_widths(grid.fault, grid.blocked_right, grid.blocked_up, nodes, WIDTHS)
        assert widths.tolist() == expected.tolist()
        assert all_found == bool((expected >= 0).all())
        groups, faults = corridor_legs(grid.fault, grid.blocked_right, grid.blocked_up,
                                       segments, widths)
        merged = merge_hops(grid.fault, grid.blocked_right, grid.blocked_up, segments, widths)
        assert groups.tolist() == merged.tolist()
        for g, (first, last, width) in enumerate(groups.tolist()):
            if width >= 0:
                np.testing.assert_array_equal(faults[g], corridor_faults(
                    grid.fault, segments[int(first):int(last) + 1], width))
                corridors += 1
    assert corridors > 100


def test_hop_widths_and_merging_are_the_python_loops():
    rng = np.random.default_rng(8)
    widths_seen, merges = set(), 0
    for _ in range(250):
        h, w = int(rng.integers(3, 45)), int(rng.integers(3, 45))
        grid = random_grid(rng, h, w, rng.uniform(0.0, 0.3))
        chain = random_segments(rng, (h, w), int(rng.integers(1, 6)))
        nodes = np.array([chain[0][0]] + [q for _p, q in chain], np.int64)
        found = hop_widths(grid.fault, grid.blocked_right, grid.blocked_up, nodes, WIDTHS)
        expected = [next((width for width in WIDTHS.tolist()
                          if corridor_holds(grid, [(p, q)], width, p, q)), -1.0)
                    for p, q in chain]
        assert found.tolist() == expected
        widths_seen.update(expected)
        widths = np.array([x if rng.random() < 0.85 else -1.0 for x in expected])
        groups = merge_hops(grid.fault, grid.blocked_right, grid.blocked_up,
                            segment_array(chain), widths)
        legs = [[0, 0, widths[0]]]  # the greedy loop of optimal_legs, in Python
        for k in range(1, len(chain)):
            first, _last, width = legs[-1]
            wider = max(width, widths[k])
            if width >= 0 and widths[k] >= 0 and corridor_holds(
                    grid, chain[first:k + 1], wider, chain[first][0], chain[k][1]):
                legs[-1] = [first, k, wider]
                merges += 1
            else:
                legs.append([k, k, widths[k]])
        assert groups.tolist() == [[float(a), float(b), float(c)] for a, b, c in legs]
    assert widths_seen == {-1.0, *WIDTHS.tolist()} and merges > 50
