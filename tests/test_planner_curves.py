"""planner/curves.py: a leg's control points from its local moves."""

from __future__ import annotations

import numpy as np
import pytest

from prfplan.engine import moves_to_nodes
from prfplan.engine.multinomial import multinomial_moves_to_nodes
from prfplan.grid.frames import frame_for
from prfplan.grid.lattice import Grid
from prfplan.planner.curves import control_points, end_points
from prfplan.planner.world import world_from_grid


def _reference(grid: Grid, frame, moves: np.ndarray) -> np.ndarray:
    """Control points the long way: local nodes, grid nodes, world xy."""
    diagonal = moves.size and int(moves.max()) == 2
    nodes = multinomial_moves_to_nodes(moves) if diagonal else moves_to_nodes(moves)
    return grid.node_xy(frame.to_grid(nodes))


@pytest.mark.parametrize("diagonals", [False, True])
def test_control_points_match_the_frame_conversion_bit_for_bit(diagonals):
    rng = np.random.default_rng(7)
    grid = Grid.from_occupancy(np.zeros((31, 41), bool), cell=0.05, origin=(-3.3, 7.1))
    world = world_from_grid(grid, ((-3.3, 7.1), (-3.25, 7.15)))
    pairs = set()
    for _ in range(200):
        start = (int(rng.integers(0, 41)), int(rng.integers(0, 31)))
        goal = (int(rng.integers(0, 41)), int(rng.integers(0, 31)))
        frame = frame_for(start, goal)
        d = int(rng.integers(0, min(frame.m, frame.n) + 1)) if diagonals else 0
        moves = np.array([2] * d + [1] * (frame.m - d) + [0] * (frame.n - d), np.uint8)
        rng.shuffle(moves)
        got = control_points(world, frame, moves)
        want = _reference(grid, frame, moves)
        assert got.dtype == want.dtype and got.shape == want.shape
        assert np.array_equal(got.view(np.uint64), want.view(np.uint64))
        assert end_points(got) == (world.node_point(start), world.node_point(goal))
        pairs.add(frame.pair)
    assert len(pairs) == 4  # every direction pair was met
