"""Whole-plan benchmark: an occupancy array in, a verified curve out.

Measures :func:`prfplan.plan` on a seeded random occupancy grid with a monotone path
(inflation by the robot's radius + margin, DP search, BC-PRF curve, certification), the
median of repeats after one warm-up, and the peak of traced memory (tracemalloc follows
numpy's allocations) during one call.  Returns figures; prints nothing.
"""

from __future__ import annotations

import tracemalloc

import numpy as np

import prfplan
from prfplan.bench.dp import random_lattice
from prfplan.bench.timing import time_runs
from prfplan.world import Circle, Obstacle, Rectangle
from prfplan.world.scenario import GridSpec, Robot, Scenario


def _occupancy(size: int, density: float, seed: int) -> np.ndarray:
    return random_lattice(size, density, seed).fault.copy()


def bench_whole_plan(size: int = 1000, density: float = 0.2, seed: int = 0, repeats: int = 7,
                     cell: float = 0.05, clearance: float = 0.0) -> dict:
    """Time ``plan(Grid.from_occupancy(occ), start, goal)`` on a ``size`` x ``size`` grid."""
    occupied = _occupancy(size, density, seed)
    grid = prfplan.Grid.from_occupancy(occupied, cell=cell)
    robot = prfplan.Robot(radius=clearance, margin=0.0) if clearance > 0 else None
    start, goal = (0.0, 0.0), (grid.m * cell, grid.n * cell)
    prfplan.plan(grid, start, goal, robot=robot)  # warm-up (JIT caches)
    timing = time_runs(lambda: prfplan.plan(grid, start, goal, robot=robot), repeats)
    result = timing.result
    tracemalloc.start()
    prfplan.plan(grid, start, goal, robot=robot)
    _current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    m = result.metrics
    return {
        "size": size,
        "density": density,
        "clearance_m": clearance,
        "status": result.status,
        "median_ms": timing.median_s * 1e3,
        "min_ms": timing.min_s * 1e3,
        "search_ms": m["search_seconds"] * 1e3,
        "pieces": m["pieces"],
        "collision_free": m["collision_free"],
        "peak_traced_mb": peak / 2**20,
    }


__all__ = ["bench_whole_plan"]


def bench_geometry_plan(size: int = 1000, obstacles: int = 50, seed: int = 0,
                        repeats: int = 5, cell: float = 0.05) -> dict:
    """Time ``plan(scenario)`` with ``obstacles`` seeded circles and rectangles given as
    geometry on a ``size`` x ``size`` node grid (OB-PRF, DP, BC-PRF, certification)."""

    rng = np.random.default_rng(seed)
    extent = (size - 1) * cell
    shapes: list[Obstacle] = []
    for k in range(obstacles):
        x, y = rng.uniform(0.05 * extent, 0.95 * extent, 2)
        if k % 2:
            shapes.append(Circle((x, y), rng.uniform(0.3, 1.2)))
        else:
            shapes.append(Rectangle((x, y), (x + rng.uniform(0.5, 2.0),
                                             y + rng.uniform(0.5, 2.0))))
    scenario = Scenario("bench-geometry", GridSpec.from_segments(size - 1, size - 1, cell),
                        (0.0, 0.0), (extent, extent), Robot(), tuple(shapes))
    prfplan.plan(scenario)  # warm-up
    timing = time_runs(lambda: prfplan.plan(scenario), repeats)
    result = timing.result
    return {"size": size, "obstacles": obstacles, "status": result.status,
            "median_ms": timing.median_s * 1e3, "pieces": result.metrics["pieces"],
            "collision_free": result.metrics["collision_free"]}
