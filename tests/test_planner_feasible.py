"""planner.feasible: unranking a candidate's moves and engine."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from prfplan.engine import moves_of_rank, moves_to_engine
from prfplan.planner.feasible import unrank_moves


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
        with pytest.raises(ValueError, match="rank"):
            unrank_moves(rank, 3, 2)
