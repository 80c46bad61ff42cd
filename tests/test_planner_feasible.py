"""planner.feasible: unranking a candidate's moves and engine."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from prfplan.engine import moves_of_rank, moves_to_engine
from prfplan.errors import InputError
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


def test_unrank_moves_rejects_a_rank_beyond_the_grid():
    with pytest.raises((InputError, ValueError)):
        unrank_moves(10, 3, 2)  # C(5, 2) = 10 paths: ranks 0..9
