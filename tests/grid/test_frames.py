"""Direction-pair frames: reflection into the Up/Right frame and back, as views."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from prfplan.grid import Grid, frame_for
from prfplan.grid.lattice import Lattice


def brute_lattice(grid: Grid, start, goal):
    """Reference: build the local arrays node by node and edge by edge."""
    (i0, j0), (i1, j1) = start, goal
    sx = 1 if i1 >= i0 else -1
    sy = 1 if j1 >= j0 else -1
    m, n = abs(i1 - i0), abs(j1 - j0)
    fault = np.zeros((n + 1, m + 1), bool)
    right = np.zeros((n + 1, m), bool)
    up = np.zeros((n, m + 1), bool)
    for b in range(n + 1):
        for a in range(m + 1):
            i, j = i0 + sx * a, j0 + sy * b
            fault[b, a] = grid.fault[j, i]
            if a < m:
                right[b, a] = grid.blocked_right[j, min(i, i + sx)]
            if b < n:
                up[b, a] = grid.blocked_up[min(j, j + sy), i]
    return fault, right, up


@settings(max_examples=120, deadline=None)
@given(st.integers(1, 7), st.integers(1, 6), st.data())
def test_lattice_matches_brute_force_in_every_direction(m, n, data):
    rng = np.random.default_rng(data.draw(st.integers(0, 2**31)))
    grid = Grid(m, n, 0.5, (-1.0, 2.0), rng.random((n + 1, m + 1)) < 0.3,
                rng.random((n + 1, m)) < 0.3, rng.random((n, m + 1)) < 0.3)
    start = (data.draw(st.integers(0, m)), data.draw(st.integers(0, n)))
    goal = (data.draw(st.integers(0, m)), data.draw(st.integers(0, n)))
    frame = frame_for(start, goal)
    lattice = frame.lattice(grid)
    fault, right, up = brute_lattice(grid, start, goal)
    np.testing.assert_array_equal(lattice.fault, fault)
    np.testing.assert_array_equal(lattice.blocked_right, right)
    np.testing.assert_array_equal(lattice.blocked_up, up)
    np.testing.assert_array_equal(frame.local_field(grid.fault), fault)
    local = np.array([[0, 0], [frame.m, frame.n]])
    np.testing.assert_array_equal(frame.to_grid(local), [start, goal])
    np.testing.assert_array_equal(frame.to_local(frame.to_grid(local)), local)


def test_pair_names():
    assert frame_for((0, 0), (3, 2)).pair == "up/right"
    assert frame_for((3, 0), (0, 2)).pair == "up/left"
    assert frame_for((0, 2), (3, 0)).pair == "down/right"
    assert frame_for((3, 2), (0, 0)).pair == "down/left"


def test_lattice_of_a_frozen_grid_is_the_validated_lattice():
    """Frame.lattice of a Grid's frozen arrays: read-only, C-contiguous arrays equal to the
    validated constructor's of copies, in every direction."""
    rng = np.random.default_rng(3)
    grid = Grid(9, 7, fault=rng.random((8, 10)) < 0.3,
                blocked_right=rng.random((8, 9)) < 0.2, blocked_up=rng.random((7, 10)) < 0.2)
    for start, goal in (((1, 2), (8, 6)), ((8, 6), (1, 2)), ((0, 7), (9, 0)), ((9, 0), (0, 7)),
                        ((4, 4), (4, 0)), ((4, 4), (0, 4)), ((3, 3), (3, 3))):
        frame = frame_for(start, goal)
        got = frame.lattice(grid)
        want = Lattice(frame.m, frame.n, got.fault.copy(), got.blocked_right.copy(),
                       got.blocked_up.copy())
        assert (got.m, got.n) == (want.m, want.n)
        for name in ("fault", "blocked_right", "blocked_up"):
            a, b = getattr(got, name), getattr(want, name)
            assert a.dtype == np.bool_ and a.shape == b.shape and np.array_equal(a, b)
            assert a.flags.c_contiguous and not a.flags.writeable
        assert np.array_equal(got.fault, frame.local_field(grid.fault))
