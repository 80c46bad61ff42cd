import itertools
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from prfplan.engine import (
    engine_of_rank,
    moves_of_rank,
    moves_to_engine,
    moves_to_str,
    path_count,
    rank_of_engine,
    rank_of_moves,
)
from prfplan.errors import InputError


def _lex_paths(m, n):
    out = []
    for ups in itertools.combinations(range(m + n), n):
        out.append("".join("0" if k in ups else "1" for k in range(m + n)))
    return sorted(out)


def test_table_ii_ranks():
    expected = ["00111", "01011", "01101", "01110", "10011",
                "10101", "10110", "11001", "11010", "11100"]
    for rank, moves in enumerate(expected):
        assert moves_to_str(moves_of_rank(rank, 3, 2)) == moves
        assert rank_of_moves(moves) == rank
        assert rank_of_engine(moves_to_engine(moves), 3) == rank


def test_paper_engine_ranks_4x3():
    assert rank_of_engine([1, 1, 1], 4) == 0
    assert engine_of_rank(34, 4, 3) == (5, 1, 1)
    assert engine_of_rank(rank_of_engine([1, 3, 2], 4), 4, 3) == (1, 3, 2)
    assert moves_to_str(moves_of_rank(rank_of_engine([2, 2, 2], 4), 4, 3)) == "1010101"


@given(st.integers(0, 6), st.integers(0, 6))
def test_rank_matches_brute_force_lex_order(m, n):
    for rank, s in enumerate(_lex_paths(m, n)):
        assert rank_of_moves(s) == rank
        assert moves_to_str(moves_of_rank(rank, m, n)) == s
        assert engine_of_rank(rank, m, n) == moves_to_engine(s)


@given(st.data(), st.integers(0, 60), st.integers(0, 60))
def test_round_trip_big_grids(data, m, n):
    total = path_count(m, n)
    rank = data.draw(st.integers(0, total - 1))
    moves = moves_of_rank(rank, m, n)
    assert moves.dtype == np.uint8 and moves.shape == (m + n,) and int(moves.sum()) == m
    assert rank_of_moves(moves) == rank
    engine = engine_of_rank(rank, m, n)
    assert len(engine) == n
    assert rank_of_engine(engine, m) == rank


def test_extremes_of_60x60():
    total = math.comb(120, 60)
    assert moves_to_str(moves_of_rank(0, 60, 60)) == "0" * 60 + "1" * 60
    assert moves_to_str(moves_of_rank(total - 1, 60, 60)) == "1" * 60 + "0" * 60
    assert rank_of_engine([61] + [1] * 59, 60) == total - 1


def test_out_of_range_rank():
    with pytest.raises(InputError, match=r"rank: expected an integer in \[0, 35\) for the 4x3 "
                                         r"grid .*found 35"):
        moves_of_rank(35, 4, 3)
    with pytest.raises(InputError, match=r"found -1"):
        engine_of_rank(-1, 4, 3)
    with pytest.raises(InputError, match=r"found 1.0"):
        engine_of_rank(1.0, 4, 3)
    with pytest.raises(InputError, match=r"^n: expected an integer >= 0"):
        moves_of_rank(0, 4, -3)
