"""Benchmark of the DP planner (:mod:`prfplan.engine.dp`) against a numpy baseline.

``bench_dp()`` builds a seeded random lattice (faults with the given density, start and
goal kept free, a monotone path guaranteed), times the compiled ``best_path`` (median
after JIT warm-up), the exact path count, the log10 count and the first entries of the
lazy sorted vector, and in the same run a pure-numpy anti-diagonal sweep of the same DP
(and an object-array big-int count) so the speed-up is measured, not claimed.  Returns a
dict of figures; prints nothing.
"""

from __future__ import annotations

import itertools
import time

import numpy as np

from prfplan.bench.timing import time_runs
from prfplan.engine import dp
from prfplan.grid.lattice import Lattice

__all__ = ["bench_dp", "random_lattice", "numpy_max_turn_table", "numpy_best_path",
           "numpy_path_count"]


def random_lattice(size: int = 1000, density: float = 0.2, seed: int = 0,
                   m: int | None = None, n: int | None = None) -> Lattice:
    """``m x n`` (default ``size x size``) lattice with i.i.d. fault nodes of probability
    ``density`` (seeded), start and goal free, and at least one feasible monotone path:
    if the random faults leave none, the nodes of one random monotone path are cleared."""
    m = size if m is None else m
    n = size if n is None else n
    rng = np.random.default_rng(seed)
    fault = rng.random((n + 1, m + 1)) < density
    fault[0, 0] = fault[n, m] = False
    lat = Lattice(m, n, fault, np.zeros((n + 1, m), bool), np.zeros((n, m + 1), bool))
    if dp.max_vertices(lat) is None:
        moves = rng.permutation(np.r_[np.zeros(n, np.uint8), np.ones(m, np.uint8)])
        nodes = dp.path_nodes(moves)
        fault[nodes[:, 1], nodes[:, 0]] = False
        lat = Lattice(m, n, fault, lat.blocked_right, lat.blocked_up)
    return lat


# --------------------------------------------------------------------------- numpy baseline


def numpy_max_turn_table(lattice: Lattice) -> np.ndarray:
    """The table of :func:`prfplan.engine.dp.max_vertices_table` by a vectorised numpy sweep
    over anti-diagonals ``i + j = s`` (each depends only on ``s + 1``); no numba."""
    m, n = lattice.m, lattice.n
    T0 = np.full((n + 2, m + 1), -1, np.int32)  # extra row j = n+1
    T1 = np.full((n + 1, m + 2), -1, np.int32)  # extra column i = m+1
    bu = np.ones((n + 1, m + 1), bool)
    bu[:n] = lattice.blocked_up
    br = np.ones((n + 1, m + 1), bool)
    br[:, :m] = lattice.blocked_right
    fault = lattice.fault
    for s in range(m + n, -1, -1):
        i = np.arange(max(0, s - n), min(m, s) + 1)
        j = s - i
        if s == m + n:
            T0[n, m] = T1[n, m] = -1 if fault[n, m] else 0
            continue
        up = np.where(bu[j, i], -1, T0[j + 1, i])
        right = np.where(br[j, i], -1, T1[j, i + 1])
        r1 = right + (right >= 0)
        u1 = up + (up >= 0)
        fl = fault[j, i]
        T0[j, i] = np.where(fl, -1, np.maximum(up, r1))
        T1[j, i] = np.where(fl, -1, np.maximum(right, u1))
    return np.stack([T0[: n + 1], T1[:, : m + 1]], axis=-1)


def numpy_best_path(lattice: Lattice) -> tuple[np.ndarray, int] | None:
    """Baseline ``best_path``: numpy table plus a Python greedy walk (Up first)."""
    m, n = lattice.m, lattice.n
    T = numpy_max_turn_table(lattice)
    if lattice.fault[0, 0]:
        return None
    opts = []
    if n > 0 and not lattice.blocked_up[0, 0]:
        opts.append(int(T[1, 0, 0]))
    if m > 0 and not lattice.blocked_right[0, 0]:
        opts.append(int(T[0, 1, 1]))
    if m + n == 0:
        return np.empty(0, np.uint8), 0
    best = max(opts, default=-1)
    if best < 0:
        return None
    moves = np.empty(m + n, np.uint8)
    i = j = 0
    d = -1
    cur = best
    for t in range(m + n):
        if j < n and not lattice.blocked_up[j, i]:
            v = int(T[j + 1, i, 0])
            add = int(d == 1)
            if v >= 0 and v + add == cur:
                moves[t], j, cur, d = 0, j + 1, v, 0
                continue
        v = int(T[j, i + 1, 1])
        moves[t], i, cur, d = 1, i + 1, v, 1
    return moves, best


def numpy_path_count(lattice: Lattice) -> int:
    """Baseline exact count: anti-diagonal sweep over numpy object arrays of Python ints."""
    m, n = lattice.m, lattice.n
    if lattice.fault[0, 0] or lattice.fault[n, m]:
        return 0
    into_up = np.ones((n + 1, m + 1), bool)  # edge (i, j-1) -> (i, j) blocked
    into_up[1:] = lattice.blocked_up
    into_right = np.ones((n + 1, m + 1), bool)  # edge (i-1, j) -> (i, j) blocked
    into_right[:, 1:] = lattice.blocked_right
    prev = np.zeros(m + 2, object)  # prev[i + 1] = count of node (i, s-1-i)
    prev[1] = 1
    for s in range(1, m + n + 1):
        i = np.arange(max(0, s - n), min(m, s) + 1)
        j = s - i
        from_below = np.where(into_up[j, i], 0, prev[i + 1])
        from_left = np.where(into_right[j, i], 0, prev[i])
        cur = np.zeros(m + 2, object)
        cur[i + 1] = np.where(lattice.fault[j, i], 0, from_below + from_left)
        prev = cur
    return int(prev[m + 1])


# --------------------------------------------------------------------------- the benchmark


def bench_dp(size: int = 1000, density: float = 0.2, seed: int = 0, repeats: int = 21,
             baseline_repeats: int = 3, sorted_entries: int = 100,
             baseline_count: bool = True) -> dict:
    """Time the DP planner on a seeded ``size x size`` lattice; returns a dict of figures.

    Keys: ``size, density, seed, fault_fraction, vertices, jit_warmup_s,
    best_path_ms_median, best_path_ms_min, numpy_best_path_ms_median, best_path_speedup``
    (numpy / compiled), ``count_s, count_decimal_digits, log10_count, log10_count_ms,
    numpy_count_s, count_speedup`` (``None`` without ``baseline_count``),
    ``sorted_entries, sorted_ms, sorted_us_per_entry``, and ``agree`` (compiled and
    baseline give the same path, vertex count and path count).
    """
    lat = random_lattice(size, density, seed)
    t0 = time.perf_counter()
    best = dp.best_path(lat)  # JIT compile (or load from the cache) + first run
    dp.feasible_path_count(Lattice.free(1, 1))
    dp.log10_feasible_path_count(Lattice.free(1, 1))
    list(itertools.islice(dp.iter_sorted_paths(Lattice.free(2, 2)), 3))
    warm = time.perf_counter() - t0

    best_timing = time_runs(lambda: dp.best_path(lat), repeats)
    bp_med, bp_min = best_timing.median_s, best_timing.min_s
    np_med = time_runs(lambda: numpy_best_path(lat), baseline_repeats).median_s
    base = numpy_best_path(lat)

    t0 = time.perf_counter()
    count = dp.feasible_path_count(lat)
    count_s = time.perf_counter() - t0
    log_med = time_runs(lambda: dp.log10_feasible_path_count(lat), max(3, repeats // 4)).median_s
    log10 = dp.log10_feasible_path_count(lat)

    numpy_count_s = None
    count_agree = True
    if baseline_count:
        t0 = time.perf_counter()
        ref = numpy_path_count(lat)
        numpy_count_s = time.perf_counter() - t0
        count_agree = ref == count

    t0 = time.perf_counter()
    entries = list(itertools.islice(dp.iter_sorted_paths(lat), sorted_entries))
    sorted_s = time.perf_counter() - t0

    agree = (
        base is not None
        and best is not None
        and base[1] == best.vertices
        and np.array_equal(base[0], best.moves)
        and count_agree
        and bool(entries)
        and np.array_equal(entries[0].moves, best.moves)
    )
    return {
        "size": size,
        "density": density,
        "seed": seed,
        "fault_fraction": float(lat.fault.mean()),
        "vertices": None if best is None else best.vertices,
        "jit_warmup_s": warm,
        "best_path_ms_median": bp_med * 1e3,
        "best_path_ms_min": bp_min * 1e3,
        "numpy_best_path_ms_median": np_med * 1e3,
        "best_path_speedup": np_med / bp_med,
        "count_s": count_s,
        "count_decimal_digits": len(str(count)) if count else 0,
        "log10_count": log10,
        "log10_count_ms": log_med * 1e3,
        "numpy_count_s": numpy_count_s,
        "count_speedup": None if numpy_count_s is None else numpy_count_s / count_s,
        "sorted_entries": len(entries),
        "sorted_ms": sorted_s * 1e3,
        "sorted_us_per_entry": sorted_s * 1e6 / max(1, len(entries)),
        "agree": bool(agree),
    }
