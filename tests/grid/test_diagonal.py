"""Blocked diagonals: the checker-driven frame version agrees with the geometric one."""

from __future__ import annotations

import numpy as np
import pytest

from prfplan.curve import GeometryChecker
from prfplan.grid import frame_for, grid_from_obstacles
from prfplan.grid.diagonal import blocked_diagonals, blocked_frame_diagonals
from prfplan.world.obstacles import Circle, Rectangle

OBSTACLES = [Circle((2.2, 1.6), 0.45), Rectangle((4.1, 0.4), (4.8, 1.1)), Circle((1.0, 3.0), 0.3)]


@pytest.mark.parametrize("clearance", [0.0, 0.15])
def test_frame_diagonals_match_the_geometric_diagonals(clearance):
    grid = grid_from_obstacles((6, 4, 1.0, (0.0, 0.0)), OBSTACLES, clearance)
    checker = GeometryChecker(OBSTACLES)
    frame = frame_for((0, 0), (6, 4))  # up/right: local diagonals are grid diagonals
    got = blocked_frame_diagonals(grid, frame, frame.lattice(grid),
                                  lambda pts: checker.segment_distances(pts)[0], clearance,
                                  checker.meets_interior)
    want = blocked_diagonals(grid, OBSTACLES, clearance)
    np.testing.assert_array_equal(got, want)
    assert got.any() and not got.all()
