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
