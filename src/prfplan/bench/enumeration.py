"""Benchmark: streamed PRF enumeration rate against a naive itertools baseline.

:func:`bench_enumeration` returns figures (it prints nothing).  Rates are paths per second
(best of ``repeats``), measured after a warm-up run so that compilation is not counted:

* ``paths_per_second``: engines + moves streamed in chunks
  (:func:`prfplan.engine.iter_path_chunks`);
* ``full_paths_per_second``: the same plus vertex counts and feasibility against a lattice
  with random fault nodes and blocked edges (what V-PRF needs per path);
* ``naive_paths_per_second``: ``itertools.combinations`` over the Up positions turned into
  a move list and an engine tuple per path, in Python, measured in the same run;
* ``speedup`` = ``paths_per_second / naive_paths_per_second`` (and ``full_speedup``).

Reproduce: ``python -c "from prfplan.bench.enumeration import bench_enumeration as b;
print(b())"``.
"""

from __future__ import annotations

import itertools
from math import comb

import numpy as np

from prfplan.bench.timing import time_runs
from prfplan.engine.count import check_count, check_grid
from prfplan.engine.enumerate import DEFAULT_CHUNK_SIZE, FeasibilityChecker, iter_path_chunks
from prfplan.errors import InputError
from prfplan.grid.lattice import Lattice
from prfplan.ranking.vertices import vertex_counts_unchecked


def _random_lattice(m: int, n: int, density: float, seed: int) -> Lattice:
    rng = np.random.default_rng(seed)
    fault = rng.random((n + 1, m + 1)) < density
    fault[0, 0] = fault[n, m] = False
    blocked_right = rng.random((n + 1, m)) < density / 2
    blocked_up = rng.random((n, m + 1)) < density / 2
    return Lattice(m, n, fault, blocked_right, blocked_up)


def _stream(m: int, n: int, count: int, chunk_size: int) -> int:
    done = 0
    for chunk in iter_path_chunks(m, n, chunk_size=chunk_size, stop=count):
        done += chunk.moves.shape[0] + 0 * chunk.engines.shape[0]
    return done


def _stream_full(lattice: Lattice, count: int, chunk_size: int) -> int:
    feasible_of = FeasibilityChecker(lattice)
    kept = 0
    for chunk in iter_path_chunks(lattice.m, lattice.n, chunk_size=chunk_size, stop=count):
        verts = vertex_counts_unchecked(chunk.moves)
        ok = feasible_of(chunk.moves)
        kept += int(np.count_nonzero(ok)) + 0 * int(verts[-1])
    return kept


def _naive(m: int, n: int, count: int) -> int:
    length = m + n
    done = 0
    for ups in itertools.islice(itertools.combinations(range(length), n), count):
        moves = [1] * length
        prev = -1
        engine = []
        for u in ups:
            moves[u] = 0
            engine.append(u - prev)
            prev = u
        done += 1
    return done


def bench_enumeration(m=16, n=16, repeats=3, paths=20_000_000, chunk_size=DEFAULT_CHUNK_SIZE,
                      naive_paths=200_000, density=0.05, seed=0) -> dict:
    """Measure enumeration rates on the ``m`` x ``n`` grid (first ``paths`` paths).

    Returns a dict with ``m, n, total_paths, paths, chunk_size, repeats, seconds,
    paths_per_second, full_seconds, full_paths_per_second, naive_paths,
    naive_paths_per_second, speedup, full_speedup`` (rates in paths/s, times in s).
    """
    m, n = check_grid(m, n)
    repeats = check_count(repeats, "repeats")
    if repeats < 1:
        raise InputError(f"repeats: expected an integer >= 1, found {repeats}")
    total = comb(m + n, n)
    count = min(check_count(paths, "paths"), total)
    naive_count = min(check_count(naive_paths, "naive_paths"), total)
    if count < 1 or naive_count < 1:
        raise InputError(f"paths, naive_paths: expected >= 1, found {paths}, {naive_paths}")
    lattice = _random_lattice(m, n, float(density), int(seed))

    # warm-up: compile / load the cached kernels
    _stream(m, n, min(count, 1000), chunk_size)
    _stream_full(lattice, min(count, 1000), chunk_size)

    seconds = time_runs(lambda: _stream(m, n, count, chunk_size), repeats).min_s
    full_seconds = time_runs(lambda: _stream_full(lattice, count, chunk_size), repeats).min_s
    naive_seconds = time_runs(lambda: _naive(m, n, naive_count), repeats).min_s
    rate = count / seconds
    full_rate = count / full_seconds
    naive_rate = naive_count / naive_seconds
    return {
        "m": m,
        "n": n,
        "total_paths": total,
        "paths": count,
        "chunk_size": int(chunk_size),
        "repeats": repeats,
        "seconds": seconds,
        "paths_per_second": rate,
        "full_seconds": full_seconds,
        "full_paths_per_second": full_rate,
        "naive_paths": naive_count,
        "naive_paths_per_second": naive_rate,
        "speedup": rate / naive_rate,
        "full_speedup": full_rate / naive_rate,
    }


__all__ = ["bench_enumeration"]
