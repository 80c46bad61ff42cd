import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prfplan.engine import (
    engine_to_moves,
    engines_from_moves,
    moves_from_engines,
    moves_to_engine,
    moves_to_nodes,
    moves_to_str,
    node_vectors,
    parse_moves,
    up_positions,
)
from prfplan.errors import InputError

TABLE_II = [  # (moves, engine) of the 3x2 grid, paper's Table II
    ("00111", (1, 1)),
    ("01011", (1, 2)),
    ("01101", (1, 3)),
    ("01110", (1, 4)),
    ("10011", (2, 1)),
    ("10101", (2, 2)),
    ("10110", (2, 3)),
    ("11001", (3, 1)),
    ("11010", (3, 2)),
    ("11100", (4, 1)),
]


def test_paper_engines_4x3():
    assert moves_to_str(engine_to_moves([1, 3, 2], 4)) == "0110101"  # Fig. 8
    assert moves_to_str(engine_to_moves([2, 2, 2], 4)) == "1010101"  # Fig. 9
    assert moves_to_engine("0110101") == (1, 3, 2)
    assert moves_to_engine(parse_moves("1010101")) == (2, 2, 2)


@pytest.mark.parametrize("moves, engine", TABLE_II)
def test_table_ii_engines(moves, engine):
    assert moves_to_engine(moves) == engine
    assert moves_to_str(engine_to_moves(engine, 3)) == moves


def test_fig7_node_vectors():
    X, Y = node_vectors(engine_to_moves([1, 1, 1], 4))
    assert X.tolist() == [0, 0, 0, 0, 1, 2, 3, 4]
    assert Y.tolist() == [0, 1, 2, 3, 3, 3, 3, 3]
    assert X.dtype == np.int64 and len(X) == 4 + 3 + 1


def test_nodes_of_fig8_path():
    nodes = moves_to_nodes("0110101")
    assert nodes.shape == (8, 2) and nodes.dtype == np.int64
    assert nodes.tolist() == [[0, 0], [0, 1], [1, 1], [2, 1], [2, 2], [3, 2], [3, 3], [4, 3]]


def test_dtypes_and_edge_cases():
    mv = engine_to_moves([1, 3, 2], 4)
    assert mv.dtype == np.uint8 and mv.shape == (7,)
    assert engine_to_moves([], 3).tolist() == [1, 1, 1]
    assert engine_to_moves([], 0).shape == (0,)
    assert moves_to_engine("111") == ()
    assert moves_to_engine("000") == (1, 1, 1)
    assert moves_to_nodes("").tolist() == [[0, 0]]
    assert parse_moves(" 01 10\n1 ").tolist() == [0, 1, 1, 0, 1]
    assert up_positions("0110101").tolist() == [0, 3, 5]


def _paths(m, n):
    for ups in itertools.combinations(range(m + n), n):
        mv = [1] * (m + n)
        for u in ups:
            mv[u] = 0
        yield mv


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 6), st.integers(0, 6))
def test_round_trips_all_paths(m, n):
    paths = list(_paths(m, n))
    rows = np.array(paths, dtype=np.uint8).reshape(len(paths), m + n)
    engines = engines_from_moves(rows)
    assert engines.shape == (rows.shape[0], n)
    assert np.array_equal(moves_from_engines(engines, m), rows)
    for row, eng in zip(rows, engines, strict=True):
        e = moves_to_engine(row)
        assert e == tuple(eng.tolist())
        assert all(v >= 1 for v in e) and sum(v - 1 for v in e) <= m
        assert np.array_equal(engine_to_moves(e, m), row)
        assert parse_moves(moves_to_str(row)).tolist() == row.tolist()
        nodes = moves_to_nodes(row)
        assert nodes[0].tolist() == [0, 0] and nodes[-1].tolist() == [m, n]
        steps = np.diff(nodes, axis=0)
        assert np.all(steps.sum(axis=1) == 1) and np.all(steps >= 0)
        assert np.array_equal(steps[:, 0], row)  # Right moves advance local x


def test_bad_engines_say_what_was_expected():
    with pytest.raises(InputError, match=r"sum\(i_k - 1\) <= m = 4, found 5"):
        engine_to_moves([3, 3, 2], 4)
    with pytest.raises(InputError, match=r"every value >= 1, found 0 at position 1"):
        engine_to_moves([1, 0, 2], 4)
    with pytest.raises(InputError, match=r"expected integers, found 1.5"):
        engine_to_moves([1, 1.5], 4)
    with pytest.raises(InputError, match=r"engine: expected a sequence"):
        engine_to_moves(3, 4)
    with pytest.raises(InputError, match=r"^m: expected an integer >= 0"):
        engine_to_moves([1], -1)


def test_bad_moves():
    with pytest.raises(InputError, match=r"found '2' at position 3"):
        parse_moves("0112")
    with pytest.raises(InputError, match=r"only 0 \(Up\) and 1 \(Right\), found 2 at position 1"):
        moves_to_engine([0, 2, 1])
    with pytest.raises(InputError, match=r"1-D"):
        moves_to_engine([[0, 1]])
    with pytest.raises(InputError, match=r"same|Right moves in every row"):
        engines_from_moves([[0, 1], [1, 1]])
    with pytest.raises(InputError, match=r"sum\(i_k - 1\) <= m = 1"):
        moves_from_engines([[1, 3]], 1)
    with pytest.raises(InputError, match=r"2-D"):
        moves_from_engines([1, 2], 3)


def test_engine_of_valid_moves_matches_the_array_form():
    """The byte search gives the gaps of the numpy form, for short and long paths, no Ups,
    only Ups, other integer dtypes and strided views."""
    from prfplan.engine.codes import engine_of_valid_moves

    def reference(moves):
        ups = np.flatnonzero(np.asarray(moves) == 0)
        return tuple(int(g) for g in np.diff(ups, prepend=-1))

    rng = np.random.default_rng(7)
    cases = [np.zeros(0, np.uint8), np.ones(5, np.uint8), np.zeros(4, np.uint8)]
    cases += [rng.integers(0, 2, size, dtype=np.uint8) for size in (1, 2, 9, 40, 300)]
    for moves in cases:
        for form in (moves, moves.astype(np.int64), moves[::-1], moves[::2]):
            got = engine_of_valid_moves(form)
            assert got == reference(form)
            assert all(type(g) is int for g in got)
    assert engine_of_valid_moves(np.array([1, 0, 0, 1, 0], np.uint8)) == (2, 1, 2)


def test_compiled_engine_of_long_moves_is_the_byte_search():
    """From ``COMPILED_ENGINE_MOVES`` moves on the engine comes from one compiled call:
    the same Python ints as the byte search (the kernel's Python body)."""
    from prfplan import jit
    from prfplan.engine.codes import (
        COMPILED_ENGINE_MOVES,
        _engine_kernel,
        engine_of_valid_moves,
    )

    jit.use_compiled()
    rng = np.random.default_rng(8)
    for length in (COMPILED_ENGINE_MOVES, COMPILED_ENGINE_MOVES + 1, 200, 999):
        for density in (0.0, 0.3, 0.5, 1.0):
            moves = (rng.random(length) >= density).astype(np.uint8)
            got = engine_of_valid_moves(moves)
            want = tuple(np.diff(np.concatenate(([-1], np.flatnonzero(moves == 0)))).tolist())
            assert got == want and all(type(v) is int for v in got)
            assert got == tuple(_engine_kernel.py_func(moves).tolist())
