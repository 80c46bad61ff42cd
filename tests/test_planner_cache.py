"""Per-grid caches and the compiled fast paths never change a result."""

from __future__ import annotations

import dataclasses
import threading

import numpy as np
import pytest

from prfplan import jit
from prfplan.curve import bcprf
from prfplan.curve.bezier import BezierCurve
from prfplan.curve.occupancy import OccupancyChecker
from prfplan.grid import Grid
from prfplan.grid import route as grid_route
from prfplan.grid.cache import GRID_CACHE, GridCache, grid_fingerprint
from prfplan.planner import plan
from prfplan.world.scenario import Robot

TIMINGS = {"plan_seconds", "search_seconds"}


def _occupancy(size: int, density: float, seed: int) -> np.ndarray:
    occ = np.random.default_rng(seed).random((size, size)) < density
    occ[0, 0] = occ[-1, -1] = False
    return occ


def _assert_same_plan(a, b) -> None:
    assert a.status == b.status
    assert a.engine == b.engine
    assert a.curve.shape == b.curve.shape and np.array_equal(a.curve, b.curve)
    assert np.array_equal(a.nodes, b.nodes)
    assert len(a.legs) == len(b.legs)
    for la, lb in zip(a.legs, b.legs, strict=True):
        assert len(la.pieces) == len(lb.pieces)
        for pa, pb in zip(la.pieces, lb.pieces, strict=True):
            assert np.array_equal(pa.control, pb.control)
    ma = {k: v for k, v in dataclasses.asdict(a.metrics).items() if k not in TIMINGS}
    mb = {k: v for k, v in dataclasses.asdict(b.metrics).items() if k not in TIMINGS}
    assert ma == mb


@pytest.mark.parametrize("robot", [None, Robot(radius=0.3)])
def test_a_cached_second_call_gives_the_identical_plan(robot):
    grid = Grid.from_occupancy(_occupancy(40, 0.25, 1))
    start, goal = (0.0, 0.0), (39.0, 39.0)
    GRID_CACHE.clear()
    first = plan(grid, start, goal, robot=robot)
    misses = GRID_CACHE.misses
    second = plan(grid, start, goal, robot=robot)
    assert GRID_CACHE.misses == misses and GRID_CACHE.hits >= 1  # served from the cache
    assert first.ok
    _assert_same_plan(first, second)
    # an equal grid built separately shares the entry (content, not identity)
    twin = Grid.from_occupancy(_occupancy(40, 0.25, 1))
    third = plan(twin, start, goal, robot=robot)
    assert GRID_CACHE.misses == misses
    _assert_same_plan(first, third)


def test_a_changed_grid_of_the_same_shape_is_not_served_from_the_cache():
    occ = np.zeros((12, 12), bool)
    grid = Grid.from_occupancy(occ)
    GRID_CACHE.clear()
    free = plan(grid, (0.0, 0.0), (11.0, 11.0))
    changed = occ.copy()
    changed[3:9, 3:9] = True  # the straight diagonal of the free grid is blocked now
    other = Grid.from_occupancy(changed)
    assert grid_fingerprint(other) != grid_fingerprint(grid)
    misses = GRID_CACHE.misses
    blocked = plan(other, (0.0, 0.0), (11.0, 11.0))
    assert GRID_CACHE.misses == misses + 1
    GRID_CACHE.clear()
    _assert_same_plan(blocked, plan(other, (0.0, 0.0), (11.0, 11.0)))
    assert not np.array_equal(free.curve, blocked.curve)
    assert blocked.metrics.collision_free and blocked.metrics.min_clearance >= 0.0


def test_grid_cache_is_a_bounded_lru_and_counts():
    cache = GridCache(max_entries=2)
    grids = [Grid.from_occupancy(_occupancy(6, 0.2, seed)) for seed in range(3)]
    builds = []
    for g in grids:
        cache.get(g, "k", lambda g=g: builds.append(g) or len(builds))
    assert len(cache) == 2 and cache.misses == 3
    assert cache.get(grids[2], "k", lambda: -1) == 3 and cache.hits == 1
    assert cache.get(grids[0], "k", lambda: -1) == -1  # the oldest was dropped
    assert cache.get(grids[0], "other key", lambda: "x") == "x"


def test_grid_cache_shared_by_threads_builds_equal_values():
    cache = GridCache(max_entries=4)
    grid = Grid.from_occupancy(_occupancy(30, 0.3, 4))
    results: list[object] = []

    def work():
        checker = cache.get(grid, "checker", lambda: OccupancyChecker(grid))
        results.append(checker.collides_at(np.array([[3.0, 4.0], [10.5, 10.5]]), 0.0))

    threads = [threading.Thread(target=work) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 6 and len(set(results)) == 1
    assert cache.hits + cache.misses == 6


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compiled_bfs_equals_scipys(seed):
    occ = _occupancy(45, 0.35, seed)
    grid = Grid.from_occupancy(occ)
    free = np.argwhere(~grid.fault)
    for row in (free[0], free[len(free) // 2], free[-1]):
        s = (int(row[1]), int(row[0]))
        order, pred = grid_route._bfs(grid, s)
        ref_order, ref_pred = grid_route._bfs_scipy(grid, s)
        assert np.array_equal(order, ref_order) and np.array_equal(pred, ref_pred)


def test_collides_at_equals_the_full_query():
    rng = np.random.default_rng(7)
    mismatches = 0
    for trial in range(60):
        h, w = rng.integers(3, 25, 2)
        occ = rng.random((h, w)) < rng.choice([0.1, 0.4])
        checker = OccupancyChecker(occ, cell=float(rng.choice([1.0, 0.05])),
                                   origin=tuple(rng.normal(size=2)),
                                   outside_blocked=trial % 3 == 0)
        for k in range(8):
            pts = checker.origin + (rng.random((10, 2)) * [w + 2, h + 2] - 1.5) * checker.cell
            if k % 2:  # on cell edges and corners
                pts = checker.origin + (np.round(rng.random((10, 2)) * [w, h] * 2) / 2
                                        - 0.5) * checker.cell
            for required in (0.0, 0.2 * checker.cell, 1.7 * checker.cell):
                mismatches += checker.collides_at(pts, required) != \
                    checker._collides_at_reference(pts, required)
    assert mismatches == 0


def _reference_piece_metrics(piece: BezierCurve) -> tuple[float, float]:
    n = piece.degree
    panels = max(4, (n + 1) // 2)
    edges = np.linspace(0.0, 1.0, panels + 1)
    nodes = (edges[:-1, None] + (1.0 / panels) * bcprf._GL_X[None, :]).reshape(-1)
    weights = np.tile(bcprf._GL_W / panels, panels)
    d1 = n * np.diff(piece.control, axis=0)
    d2 = (n - 1) * np.diff(d1, axis=0)
    return bcprf.speed_curvature(d1, d2, nodes, weights)


def test_compiled_sampling_and_metrics_equal_the_numpy_bodies():
    jit.use_compiled()
    rng = np.random.default_rng(11)
    for trial in range(200):
        k = int(rng.integers(2, 120))
        steps = rng.integers(0, 2, k - 1)
        pts = np.zeros((k, 2))
        pts[1:, 0], pts[1:, 1] = np.cumsum(steps), np.cumsum(1 - steps)
        pts = pts * rng.choice([1.0, 0.05]) + rng.normal(size=2)
        if trial % 2:
            pts = rng.normal(size=(k, 2))
        for tolerance, spacing in ((0.01, np.inf), (0.0025, 0.0125)):
            assert bcprf.certification_samples(pts, tolerance, spacing) == \
                bcprf._certification_samples_numpy(pts, tolerance, spacing)
        if k >= 3:
            piece = BezierCurve(pts)
            assert bcprf.piece_metrics(piece) == _reference_piece_metrics(piece)
        n = int(rng.integers(1, 5000))
        assert np.array_equal(bcprf._unit_parameters(n), np.linspace(0.0, 1.0, n))


def test_probe_points_are_the_coarse_points_bit_for_bit():
    jit.use_compiled()
    rng = np.random.default_rng(5)
    steps = rng.integers(0, 2, 400)
    pts = np.zeros((401, 2))
    pts[1:, 0], pts[1:, 1] = np.cumsum(steps), np.cumsum(1 - steps)
    curve = BezierCurve(pts)
    ts = bcprf._unit_parameters(32 + curve.degree)
    probe = bcprf._probe(curve, ts)
    assert probe is not None
    assert np.array_equal(probe, curve.evaluate_unchecked(ts)[:: bcprf.PROBE_STRIDE])
