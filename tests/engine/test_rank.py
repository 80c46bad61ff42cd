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


def _python_rank(moves) -> int:
    """The rank by its definition: for every Right at t, the strings agreeing before t
    with an Up at t (math.comb, no shared code with the engine)."""
    moves = [int(v) for v in moves]
    rank, ups_left = 0, moves.count(0)
    for t, v in enumerate(moves):
        if v == 0:
            ups_left -= 1
        elif ups_left:
            rank += math.comb(len(moves) - t - 1, ups_left - 1)
    return rank


def test_compiled_rank_limbs_equal_python_integers():
    from prfplan.engine._rank_kernel import rank_limbs

    rng = np.random.default_rng(8)
    cases = [np.zeros(0, np.uint8), np.zeros(300, np.uint8), np.ones(300, np.uint8),
             np.array([1] * 150 + [0] * 150, np.uint8), np.array([0, 1] * 1000, np.uint8),
             np.array([1, 0] * 1000, np.uint8)]
    for length in [1, 2, 3, 7, 31, 32, 33, 64, 65, 97, 500, 2001, 5000]:
        for p in (0.02, 0.3, 0.5, 0.9):
            cases.append((rng.random(length) < p).astype(np.uint8))
    for moves in cases:
        limbs = rank_limbs(moves)
        assert limbs.dtype == np.uint64 and limbs.size >= 1 and int(limbs.max()) < 2**32
        want = _python_rank(moves)
        assert int.from_bytes(limbs.astype("<u4").tobytes(), "little") == want
        assert rank_of_moves(moves) == want  # whichever path this process takes


def test_long_ranks_use_the_compiled_path_once_numba_is_in_use(monkeypatch):
    from prfplan import jit
    from prfplan.engine import rank as rank_module

    moves = (np.random.default_rng(3).random(1500) < 0.5).astype(np.uint8)
    calls = []
    real = rank_module.rank_limbs
    monkeypatch.setattr(rank_module, "rank_limbs", lambda a: calls.append(1) or real(a))
    monkeypatch.setattr(jit, "_compiled_in_use", False)
    cold = rank_of_moves(moves)
    assert calls == []
    monkeypatch.setattr(jit, "_compiled_in_use", True)
    assert rank_of_moves(moves) == cold == _python_rank(moves)
    assert calls == [1]


def test_ups_of_valid_rank_is_the_per_position_binomial_unranking():
    """The running binomials give the Up positions the textbook unranking does (a
    ``comb`` per position), for every rank of small grids and sampled ranks of big ones."""
    from math import comb

    from prfplan.engine.rank import ups_of_valid_rank

    def textbook(rank, m, n):
        ups, z, pos = [], n, 0
        while z:
            count = comb(m + n - pos - 1, z - 1)
            if rank < count:
                ups.append(pos)
                z -= 1
            else:
                rank -= count
            pos += 1
        return ups

    for m, n in ((0, 0), (3, 0), (0, 4), (4, 3), (6, 6)):
        for rank in range(comb(m + n, n)):
            assert ups_of_valid_rank(rank, m, n) == textbook(rank, m, n)
    total = comb(1999, 1000)
    for rank in (0, 1, total // 3, total - 1):
        assert ups_of_valid_rank(rank, 999, 1000) == textbook(rank, 999, 1000)
