"""Set numba up and load (or compile) the kernels a default plan uses, before anything is
timed.

A fresh process runs small problems in the kernels' Python bodies (:mod:`prfplan.jit`)
and loads each compiled kernel from numba's cache on its first use, a few milliseconds
each.  A benchmark or a batch of queries pays that once, at start-up, not in the first
queries it times: :func:`warm_planner` plans a handful of small problems that reach the
kernels of the default pipeline (optimal legs, the smooth curve with its repairs and
pushes, diagonal pinches), of the paper's pipeline and of the DP search.
"""

from __future__ import annotations

import time

import numpy as np

from prfplan.engine.warmup import warm_up
from prfplan.grid.lattice import Grid
from prfplan.planner.planning import plan

__all__ = ["warm_planner"]

#: free cells of the dense warm-up grid: every this many is a route point
_DENSE_STRIDE = 13


def _warm_grids() -> tuple[Grid, Grid]:
    """A 24 x 24 grid with a block, two walls and a diagonal pinch, and a random one with
    a quarter of its cells blocked (seeded: the same every time)."""
    occ = np.zeros((24, 24), bool)
    occ[5:9, 5:9] = True
    occ[14:20, 3] = occ[3, 10:20] = True  # walls: a route of several legs round them
    occ[12, 12] = occ[13, 13] = True  # a diagonal pinch
    dense = np.random.default_rng(3).random((24, 24)) < 0.25
    return Grid.from_occupancy(occ), Grid.from_occupancy(dense)


def warm_planner() -> float:
    """Set numba up and load every kernel of the planner's usual paths (compiling them on a
    cold cache); returns the wall time (s)."""
    t0 = time.perf_counter()
    warm_up()  # numba set up: from now on the compiled kernels are always used
    grid, dense = _warm_grids()
    for start, goal in (((0.0, 0.0), (23.0, 23.0)), ((1.0, 23.0), (23.0, 1.0)),
                        ((0.0, 8.0), (16.0, 1.0)), ((10.0, 10.0), (16.0, 16.0)),
                        ((12.0, 0.0), (14.0, 6.0))):  # the wall fills its box: a route
        plan(grid, start, goal)
        plan(grid, start, goal, curve="bezier", legs="manhattan")
        plan(grid, start, goal, curve="smooth", legs="manhattan")
    plan(grid, (0.0, 0.0), (23.0, 23.0), method="dp")
    free = np.argwhere(~dense.fault)[::_DENSE_STRIDE]  # blends squeezed, repaired, pushed
    for (j0, i0), (j1, i1) in zip(free[:-1], free[1:], strict=True):
        plan(dense, (float(i0), float(j0)), (float(i1), float(j1)))
    return time.perf_counter() - t0
