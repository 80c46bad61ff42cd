"""planner.feasible: unranking a candidate's moves and engine."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from prfplan.engine import moves_of_rank, moves_to_engine
from prfplan.errors import InputError
from prfplan.planner.feasible import descending_order, unrank_moves


def test_unrank_moves_is_moves_of_rank_and_its_engine():
    for m, n in ((0, 0), (3, 0), (0, 4), (1, 1), (3, 2), (4, 4)):
        total = len(list(itertools.combinations(range(m + n), n)))
        for rank in range(total):
            moves, engine = unrank_moves(rank, m, n)
            want = moves_of_rank(rank, m, n)
            assert moves.dtype == want.dtype and np.array_equal(moves, want)
            assert engine == moves_to_engine(want)
            assert len(engine) == n and all(type(g) is int for g in engine)
    rng = np.random.default_rng(5)
    for m, n in ((20, 14), (40, 30), (1, 60)):
        total = math.comb(m + n, n)
        for rank in [0, total - 1, *(int(r) for r in rng.integers(0, min(total, 2**62), 20))]:
            moves, engine = unrank_moves(rank, m, n)
            assert np.array_equal(moves, moves_of_rank(rank, m, n))
            assert engine == moves_to_engine(moves_of_rank(rank, m, n))


def test_unrank_moves_rejects_a_rank_beyond_the_grid():
    for rank in (10, -1):  # C(5, 2) = 10 paths: ranks 0..9
        with pytest.raises(InputError, match="rank"):
            unrank_moves(rank, 3, 2)


def test_descending_order_is_the_stable_sort_of_minus_vertices():
    rng = np.random.default_rng(2)
    cases = [np.zeros(0, np.int32), np.array([3], np.int32), np.full(50, 7, np.int32)]
    cases += [rng.integers(low, low + span, size).astype(np.int32)
              for low, span, size in ((0, 5, 300), (10, 256, 1000), (0, 257, 1000),
                                      (100, 65536, 2000), (0, 70000, 2000))]
    for vertices in cases:
        want = np.argsort(-vertices.astype(np.int64), kind="stable")
        got = descending_order(vertices)
        assert got.dtype == want.dtype and np.array_equal(got, want)


def test_descending_order_beyond_the_counting_span_and_in_python():
    """A span beyond the counting sort's takes the stable merge sort; the kernel's Python
    body (run before numba is set up) gives the same permutation."""
    from prfplan.planner.feasible import _descending_kernel

    rng = np.random.default_rng(9)
    for vertices in (np.array([0, 2_000_000, 5, 2_000_000, 0], np.int32),
                     rng.integers(0, 3_000_000, 500).astype(np.int32),
                     rng.integers(0, 6, 200).astype(np.int32)):
        want = np.argsort(-vertices.astype(np.int64), kind="stable")
        assert np.array_equal(descending_order(vertices), want)
        got = _descending_kernel.py_func(vertices, 1 << 20)
        assert got.dtype == want.dtype and np.array_equal(got, want)


def test_the_vector_head_is_unranked_like_unrank_moves():
    """feasible_vector's head (moves and engines of its first entries, from one compiled
    call, or its Python body) are unrank_moves of their ranks."""
    from prfplan.planner.feasible import HEAD_PATHS, _sorted_head

    rng = np.random.default_rng(3)
    for m, n in ((0, 0), (3, 0), (0, 4), (1, 60), (60, 1), (20, 14), (30, 31)):
        total = math.comb(m + n, n)
        count = int(min(total, 40))
        ranks = np.sort(rng.choice(min(total, 2**62), count, replace=False)).astype(np.int64)
        verts = rng.integers(0, 5, count).astype(np.int32)
        order = descending_order(verts)
        head = min(HEAD_PATHS, count)
        for kernel in (_sorted_head, _sorted_head.py_func):
            out_ranks, out_verts, moves, engines = kernel(ranks, verts, order, m, n, head)
            assert np.array_equal(out_ranks, ranks[order])
            assert np.array_equal(out_verts, verts[order])
            for k in range(head):
                want_moves, want_engine = unrank_moves(int(out_ranks[k]), m, n)
                assert moves[k].dtype == want_moves.dtype
                assert np.array_equal(moves[k], want_moves)
                assert tuple(engines[k].tolist()) == want_engine
