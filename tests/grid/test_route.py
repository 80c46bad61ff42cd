"""Anywhere: routes, monotone splitting and leg planning (non-square grids, blocked edges)."""

from __future__ import annotations

import time
from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prfplan.engine.dp import best_path
from prfplan.errors import InputError
from prfplan.grid.frames import frame_for
from prfplan.grid.lattice import Grid
from prfplan.grid.route import (
    DETOUR_LIMIT,
    _legs_length,
    _merge,
    find_route,
    min_monotone_legs,
    monotone_path_exists,
    plan_legs,
    split_monotone,
)

# --------------------------------------------------------------------------- helpers


def neighbours(grid: Grid, i: int, j: int):
    """Open 4-neighbours of a free node, straight from the conventions (oracle)."""
    out = []
    if i + 1 <= grid.m and not grid.blocked_right[j, i]:
        out.append((i + 1, j))
    if i - 1 >= 0 and not grid.blocked_right[j, i - 1]:
        out.append((i - 1, j))
    if j + 1 <= grid.n and not grid.blocked_up[j, i]:
        out.append((i, j + 1))
    if j - 1 >= 0 and not grid.blocked_up[j - 1, i]:
        out.append((i, j - 1))
    return [(a, b) for a, b in out if not grid.fault[b, a]]


def bfs_distance(grid: Grid, start, goal) -> int | None:
    """Plain-Python BFS: number of steps of a shortest route, None if disconnected."""
    if grid.fault[start[1], start[0]] or grid.fault[goal[1], goal[0]]:
        return None
    dist = {start: 0}
    q = deque([start])
    while q:
        u = q.popleft()
        if u == goal:
            return dist[u]
        for w in neighbours(grid, *u):
            if w not in dist:
                dist[w] = dist[u] + 1
                q.append(w)
    return None


def assert_valid_route(grid: Grid, route: np.ndarray, start, goal):
    assert route.ndim == 2 and route.shape[1] == 2
    assert tuple(route[0]) == tuple(start) and tuple(route[-1]) == tuple(goal)
    for (i, j), (a, b) in zip(route[:-1].tolist(), route[1:].tolist(), strict=True):
        assert (a, b) in neighbours(grid, i, j), f"step ({i},{j})->({a},{b}) not open"
    assert not grid.fault[route[:, 1], route[:, 0]].any()


def assert_valid_legs(grid: Grid, legs, start, goal):
    assert legs, "at least one leg"
    assert tuple(legs[0][0]) == tuple(start) and tuple(legs[-1][1]) == tuple(goal)
    for (_a, b), (c, _d) in zip(legs[:-1], legs[1:], strict=True):
        assert tuple(b) == tuple(c), "legs must chain"
    for a, b in legs:
        fr = frame_for(a, b)
        bp = best_path(fr.lattice(grid))
        assert bp is not None, f"leg {a}->{b} has no feasible monotone path"
        nodes = fr.to_grid(bp.nodes)
        assert not grid.fault[nodes[:, 1], nodes[:, 0]].any()


PAIRS = ((1, 1), (-1, 1), (1, -1), (-1, -1))


def min_legs_oracle(grid: Grid, start, goal) -> int | None:
    """Exact fewest monotone legs by 0-1 BFS over states (node, direction pair), pure Python.

    Moving one step along the current pair's x or y sign costs 0, switching the pair at a
    node costs 1 (a new leg); the first leg costs 1.  ``start == goal`` counts as one leg.
    """
    if grid.fault[start[1], start[0]] or grid.fault[goal[1], goal[0]]:
        return None
    if start == goal:
        return 1
    best: dict = {}
    q: deque = deque()
    for d in range(4):
        best[(start, d)] = 1
        q.append((start, d))
    while q:
        u, d = q.popleft()
        c = best[(u, d)]
        sx, sy = PAIRS[d]
        for w in neighbours(grid, *u):
            if (w[0] - u[0], w[1] - u[1]) in ((sx, 0), (0, sy)) and best.get((w, d), c + 1) > c:
                best[(w, d)] = c
                q.appendleft((w, d))
        for e in range(4):
            if best.get((u, e), c + 2) > c + 1:
                best[(u, e)] = c + 1
                q.append((u, e))
    found = [best[(goal, d)] for d in range(4) if (goal, d) in best]
    return min(found) if found else None


def route_legs(grid: Grid, start, goal):
    """The route-based legs alone (shortest route, monotone split, greedy merge)."""
    pieces = split_monotone(find_route(grid, start, goal))
    return _merge(grid, [pieces[0][0]] + [b for _a, b in pieces])


def wall_grid(m=14, n=10, wall_j=5, gap_i=13):
    """A horizontal wall of fault nodes across row ``wall_j`` with one gap at ``gap_i``."""
    fault = np.zeros((n + 1, m + 1), bool)
    fault[wall_j, :] = True
    fault[wall_j, gap_i] = False
    return Grid(m, n, fault=fault)


# --------------------------------------------------------------------------- behaviour


def test_free_grid_is_one_leg_in_every_direction_pair():
    g = Grid(7, 4)
    for s, t in [((0, 0), (7, 4)), ((7, 0), (0, 4)), ((7, 4), (0, 0)), ((2, 4), (5, 0))]:
        assert monotone_path_exists(g, s, t)
        assert plan_legs(g, s, t) == [(s, t)]
        r = find_route(g, s, t)
        assert len(r) == abs(t[0] - s[0]) + abs(t[1] - s[1]) + 1
        assert split_monotone(r) == [(s, t)]


def test_wall_with_gap_forces_two_legs():
    g = wall_grid()
    s, t = (2, 0), (5, 10)  # the gap (13, 5) lies outside the box i in [2, 5]
    assert not monotone_path_exists(g, s, t)
    assert best_path(frame_for(s, t).lattice(g)) is None
    route = find_route(g, s, t)
    assert_valid_route(g, route, s, t)
    assert len(route) - 1 == bfs_distance(g, s, t) == 11 + 10 + 8
    legs = plan_legs(g, s, t)
    assert_valid_legs(g, legs, s, t)
    assert len(legs) == 2
    assert frame_for(*legs[0]).pair == "up/right" and frame_for(*legs[1]).pair == "up/left"
    # the joint is on the far side of the box, past the gap column
    assert legs[0][1][0] == 13


def test_u_shape_must_go_back():
    # a cup opening downwards around the start: bar j=5 over i=2..8, sides i=2, 8 for j>=1
    m, n = 10, 10
    fault = np.zeros((n + 1, m + 1), bool)
    fault[5, 2:9] = True
    fault[1:6, 2] = True
    fault[1:6, 8] = True
    g = Grid(m, n, fault=fault)
    s, t = (5, 2), (5, 9)
    assert not monotone_path_exists(g, s, t)
    legs = plan_legs(g, s, t)
    assert_valid_legs(g, legs, s, t)
    assert len(legs) == 2
    assert frame_for(*legs[0]).sy == -1  # first leg goes down, away from the goal
    assert legs[0][1][1] == 0


def test_spiral_needs_several_legs():
    # two staggered walls: right gap on row 3, left gap on row 7 (an S-shaped corridor)
    m, n = 12, 10
    fault = np.zeros((n + 1, m + 1), bool)
    fault[3, :12] = True
    fault[7, 1:] = True
    g = Grid(m, n, fault=fault)
    s, t = (6, 0), (6, 10)
    legs = plan_legs(g, s, t)
    assert_valid_legs(g, legs, s, t)
    assert len(legs) == 3
    assert len(split_monotone(find_route(g, s, t))) >= len(legs)


def test_blocked_edges_are_respected():
    # no fault nodes at all: a wall of blocked up-edges between rows 4 and 5, gap at i=0
    m, n = 9, 8
    bu = np.zeros((n, m + 1), bool)
    bu[4, 1:] = True
    g = Grid(m, n, blocked_up=bu)
    s, t = (6, 1), (7, 7)
    assert not monotone_path_exists(g, s, t)
    route = find_route(g, s, t)
    assert_valid_route(g, route, s, t)
    assert len(route) - 1 == bfs_distance(g, s, t)
    assert (0, 4) in map(tuple, route.tolist()) and (0, 5) in map(tuple, route.tolist())
    legs = plan_legs(g, s, t)
    assert_valid_legs(g, legs, s, t)
    assert len(legs) == 2
    # blocked right-edges too: a vertical wall of blocked edges between cols 3 and 4
    br = np.zeros((n + 1, m), bool)
    br[:8, 3] = True
    g2 = Grid(m, n, blocked_right=br)
    s2, t2 = (1, 0), (6, 0)
    assert not monotone_path_exists(g2, s2, t2)
    legs2 = plan_legs(g2, s2, t2)
    assert_valid_legs(g2, legs2, s2, t2)
    assert len(legs2) == 2 and legs2[0][1][1] == 8


def test_disconnected_gives_none():
    g = wall_grid(gap_i=13)
    g = g.with_faults([(13, 5)])  # close the gap
    assert find_route(g, (2, 0), (5, 10)) is None
    assert plan_legs(g, (2, 0), (5, 10)) is None
    # a fault start or goal has no route either
    g2 = Grid(4, 3).with_faults([(0, 0)])
    assert find_route(g2, (0, 0), (4, 3)) is None and plan_legs(g2, (0, 0), (4, 3)) is None
    assert plan_legs(g2, (4, 3), (0, 0)) is None
    # blocked edges alone can disconnect
    bu = np.zeros((3, 5), bool)
    bu[1, :] = True
    g3 = Grid(4, 3, blocked_up=bu)
    assert find_route(g3, (0, 0), (4, 3)) is None and plan_legs(g3, (0, 0), (4, 3)) is None


def test_non_square_grid_long_detour():
    # 40 x 6 box; wall at i=20 over j=0..5, gap only at the top j=6
    m, n = 40, 6
    fault = np.zeros((n + 1, m + 1), bool)
    fault[:6, 20] = True
    g = Grid(m, n, fault=fault, cell=0.25, origin=(-3.0, 2.0))
    s, t = (5, 0), (35, 0)
    assert not monotone_path_exists(g, s, t)
    legs = plan_legs(g, s, t)
    assert_valid_legs(g, legs, s, t)
    assert len(legs) == 2 and legs[0][1][1] == 6
    # and the reverse direction
    legs_r = plan_legs(g, t, s)
    assert_valid_legs(g, legs_r, t, s)
    assert len(legs_r) == 2


def test_same_node_and_single_row():
    g = Grid(5, 0)
    assert plan_legs(g, (2, 0), (2, 0)) == [((2, 0), (2, 0))]
    assert find_route(g, (2, 0), (2, 0)).tolist() == [[2, 0]]
    assert split_monotone(np.array([[2, 0]])) == [((2, 0), (2, 0))]
    assert plan_legs(g, (5, 0), (0, 0)) == [((5, 0), (0, 0))]
    assert plan_legs(g.with_faults([(3, 0)]), (5, 0), (0, 0)) is None


def test_shortest_route_on_the_wrong_side_gets_the_minimum():
    # S . #      Two equally short routes (7 steps) pass the fault (1, 1): the BFS route
    # # . #      goes left of it (down to (0, 0), then right: 3 legs); the right side is
    # . . .      down/right to column 2, then down/left (2 legs).
    # . # .
    # . G .
    g = Grid(2, 4).with_faults([(1, 1), (0, 3), (2, 3), (2, 4)])
    s, t = (0, 4), (1, 0)
    assert not monotone_path_exists(g, s, t)
    assert len(route_legs(g, s, t)) == 3  # the greedy route split alone is suboptimal
    assert min_legs_oracle(g, s, t) == 2
    for legs in (plan_legs(g, s, t), min_monotone_legs(g, s, t)):
        assert_valid_legs(g, legs, s, t)
        assert len(legs) == 2
        assert legs[0][1] in {(2, 2), (2, 1), (2, 0)}  # right of the fault (1, 1)


def test_min_monotone_legs_basics():
    g = wall_grid()
    s, t = (2, 0), (5, 10)
    legs = min_monotone_legs(g, s, t)
    assert_valid_legs(g, legs, s, t)
    assert len(legs) == 2 and legs[0][1][0] == 13  # through the gap column
    assert min_monotone_legs(Grid(3, 2), (1, 1), (1, 1)) == [((1, 1), (1, 1))]
    assert min_monotone_legs(Grid(3, 2), (0, 2), (3, 0)) == [((0, 2), (3, 0))]
    assert min_monotone_legs(g.with_faults([(13, 5)]), s, t) is None
    assert min_monotone_legs(g, (13, 5), (13, 5)) == [((13, 5), (13, 5))]
    assert min_monotone_legs(g, (0, 5), t) is None  # fault start
    # S-shaped corridor: 3 legs, same as the route split there
    fault = np.zeros((11, 13), bool)
    fault[3, :12] = True
    fault[7, 1:] = True
    g2 = Grid(12, 10, fault=fault)
    legs2 = min_monotone_legs(g2, (6, 0), (6, 10))
    assert_valid_legs(g2, legs2, (6, 0), (6, 10))
    assert len(legs2) == 3 == min_legs_oracle(g2, (6, 0), (6, 10))
    with pytest.raises(InputError):
        min_monotone_legs(g, (0, 0), (15, 0))


def test_split_monotone_cuts_at_sign_flips_only():
    route = np.array([[0, 0], [1, 0], [1, 1], [2, 1], [2, 0], [1, 0], [1, -1]]) + [0, 1]
    pieces = split_monotone(route)
    # steps R U R | D L D: the j-sign flips at (2, 2); the new piece starts with no signs,
    # so D L D is one down/left piece
    assert pieces == [((0, 1), (2, 2)), ((2, 2), (1, 0))]
    # a flip in i after a run of pure-j steps also cuts
    assert split_monotone(np.array([[0, 0], [1, 0], [1, 1], [0, 1]])) == [
        ((0, 0), (1, 1)),
        ((1, 1), (0, 1)),
    ]


def test_bad_arguments_raise_input_error():
    g = Grid(3, 2)
    with pytest.raises(InputError):
        plan_legs(g, (0, 0), (4, 0))
    with pytest.raises(InputError):
        find_route(g, (0.5, 0), (1, 1))
    with pytest.raises(InputError):
        monotone_path_exists("grid", (0, 0), (1, 1))
    with pytest.raises(InputError):
        split_monotone(np.zeros((3, 3), int))
    with pytest.raises(ValueError):
        plan_legs(g, (0, -1), (1, 1))


# --------------------------------------------------------------------------- properties


@st.composite
def small_problem(draw, max_m=7, max_n=6, p_faults=(0.0, 0.15, 0.3, 0.45),
                  p_edges=(0.0, 0.1, 0.3)):
    """A random grid (faults and blocked edges) with a start and a goal node."""
    m = draw(st.integers(0, max_m))
    n = draw(st.integers(0, max_n))
    seed = draw(st.integers(0, 2**32 - 1))
    p_fault = draw(st.sampled_from(p_faults))
    p_edge = draw(st.sampled_from(p_edges))
    rng = np.random.default_rng(seed)
    fault = rng.random((n + 1, m + 1)) < p_fault
    br = rng.random((n + 1, m)) < p_edge
    bu = rng.random((n, m + 1)) < p_edge
    s = (draw(st.integers(0, m)), draw(st.integers(0, n)))
    t = (draw(st.integers(0, m)), draw(st.integers(0, n)))
    return Grid(m, n, fault=fault, blocked_right=br, blocked_up=bu), s, t


@settings(max_examples=300, deadline=None)
@given(small_problem())
def test_plan_legs_none_iff_disconnected_and_legs_feasible(problem):
    g, s, t = problem
    dist = bfs_distance(g, s, t)
    legs = plan_legs(g, s, t)
    route = find_route(g, s, t)
    assert (legs is None) == (dist is None) == (route is None)
    assert monotone_path_exists(g, s, t) == (best_path(frame_for(s, t).lattice(g)) is not None)
    if dist is None:
        return
    assert_valid_route(g, route, s, t)
    assert len(route) - 1 == dist
    pieces = split_monotone(route)
    for a, b in pieces:
        assert best_path(frame_for(a, b).lattice(g)) is not None
    assert_valid_legs(g, legs, s, t)
    assert len(legs) <= len(pieces)
    assert (len(legs) == 1) == monotone_path_exists(g, s, t)


def small_grid_12():
    """Up to 12 x 12 nodes, faults and blocked edges."""
    return small_problem(max_m=11, max_n=11, p_faults=(0.0, 0.15, 0.25, 0.3, 0.4),
                         p_edges=(0.0, 0.1, 0.25))


@settings(max_examples=400, deadline=None)
@given(small_grid_12())
def test_plan_legs_uses_the_fewest_legs(problem):
    g, s, t = problem
    exact = min_legs_oracle(g, s, t)
    legs = plan_legs(g, s, t)
    fewest = min_monotone_legs(g, s, t)
    assert (legs is None) == (fewest is None) == (exact is None) == (bfs_distance(g, s, t) is None)
    if exact is None:
        return
    for found in (legs, fewest):
        assert_valid_legs(g, found, s, t)  # chain start -> goal, best_path feasible
        assert all(monotone_path_exists(g, a, b) for a, b in found)
    assert len(fewest) == exact
    if not monotone_path_exists(g, s, t):
        route = route_legs(g, s, t)
        assert len(route) >= exact
        if len(route) == exact:  # the route-based legs are kept when already minimal
            assert legs == route
        elif len(legs) != exact:  # more legs only to avoid a long detour
            assert legs == route
            assert _legs_length(fewest) > DETOUR_LIMIT * _legs_length(route)
    else:
        assert len(legs) == exact == 1


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.sampled_from([(1, 0), (-1, 0), (0, 1), (0, -1)]), min_size=0, max_size=30),
    st.integers(-5, 5),
    st.integers(-5, 5),
)
def test_split_pieces_are_maximal_and_monotone(steps, i0, j0):
    route = np.cumsum(np.array([(i0, j0), *steps], dtype=np.int64).reshape(-1, 2), axis=0)
    pieces = split_monotone(route)
    nodes = [tuple(p) for p in route.tolist()]
    # cut points are route nodes in order, chaining the pieces
    cuts = [pieces[0][0]] + [b for _a, b in pieces]
    assert cuts[0] == nodes[0] and cuts[-1] == nodes[-1]
    pos = 0
    idx = []
    for c in cuts:
        pos = nodes.index(c, pos)
        idx.append(pos)
    for k0, k1 in zip(idx[:-1], idx[1:], strict=True):
        seg = np.diff(route[k0:k1 + 1], axis=0)
        assert not ((seg[:, 0] > 0).any() and (seg[:, 0] < 0).any())
        assert not ((seg[:, 1] > 0).any() and (seg[:, 1] < 0).any())
        # maximal: one more step would flip a sign
        if k1 < len(nodes) - 1:
            ext = np.diff(route[k0:k1 + 2], axis=0)
            assert ((ext[:, 0] > 0).any() and (ext[:, 0] < 0).any()) or (
                (ext[:, 1] > 0).any() and (ext[:, 1] < 0).any()
            )


# --------------------------------------------------------------------------- timing


def test_timing_1000x1000_random():
    """Not asserted: prints find_route / plan_legs times on 1000 x 1000 random grids."""
    rng = np.random.default_rng(7)
    cases = []
    for p, wall in ((0.2, False), (0.2, True), (0.3, False)):
        fault = rng.random((1001, 1001)) < p
        if wall:  # a wall across row 500 with a gap at the far right
            fault[500, :] = True
            fault[499:502, 990:995] = False
        fault[:4, :4] = fault[-4:, -4:] = fault[-4:, 8:13] = False  # open start/goal patches
        cases.append((f"{p:.0%} faults{' + wall' if wall else ''}", Grid(1000, 1000, fault=fault)))
    find_route(cases[0][1], (0, 0), (1000, 1000))  # warm-up (numba cache load)
    for name, g in cases:
        s, t = (0, 0), ((10, 1000) if "wall" in name else (1000, 1000))
        t0 = time.perf_counter()
        route = find_route(g, s, t)
        t1 = time.perf_counter()
        legs = plan_legs(g, s, t)
        t2 = time.perf_counter()
        fewest = min_monotone_legs(g, s, t)
        t3 = time.perf_counter()
        print(  # captured: shown with ``pytest -s`` (passing tests print nothing)
            f"\n1000x1000 {name}: find_route {1e3 * (t1 - t0):.1f} ms "
            f"({None if route is None else len(route)} nodes), plan_legs "
            f"{1e3 * (t2 - t1):.1f} ms ({None if legs is None else len(legs)} legs), "
            f"min_monotone_legs {1e3 * (t3 - t2):.1f} ms"
        )
        assert (route is None) == (legs is None) == (fewest is None)
        if legs is not None:
            assert len(legs) == len(fewest)
