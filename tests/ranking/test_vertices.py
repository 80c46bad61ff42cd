import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prfplan.engine import iter_path_chunks
from prfplan.errors import InputError
from prfplan.ranking import max_vertices, vertex_count, vertex_counts

TABLE_II = [  # 3x2 grid, paper's Table II: (index, moves, vertices)
    (1, "00111", 1), (2, "01011", 3), (3, "01101", 3), (4, "01110", 2), (5, "10011", 2),
    (6, "10101", 4), (7, "10110", 3), (8, "11001", 2), (9, "11010", 3), (10, "11100", 1),
]


@pytest.mark.parametrize("index, moves, vertices", TABLE_II)
def test_table_ii_vertices(index, moves, vertices):
    assert vertex_count(moves) == vertices


def test_batch_matches_table_ii():
    (chunk,) = list(iter_path_chunks(3, 2))
    v = vertex_counts(chunk.moves)
    assert v.shape == (10,) and np.issubdtype(v.dtype, np.integer)
    assert v.tolist() == [t[2] for t in TABLE_II]


def test_edge_cases():
    assert vertex_count("") == 0
    assert vertex_count("1111") == 0
    assert vertex_count("0") == 0
    assert vertex_count([0, 1, 0, 1, 0, 1, 0]) == 6
    assert vertex_counts(np.zeros((0, 5), np.uint8)).shape == (0,)
    assert vertex_counts(np.ones((3, 0), np.uint8)).tolist() == [0, 0, 0]


def _turns(s):
    return sum(1 for a, b in zip(s, s[1:], strict=False) if a != b)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 7), st.integers(0, 7))
def test_batch_equals_definition_and_max(m, n):
    rows = []
    for ups in itertools.combinations(range(m + n), n):
        rows.append([0 if k in ups else 1 for k in range(m + n)])
    moves = np.array(rows, dtype=np.uint8).reshape(len(rows), m + n)
    v = vertex_counts(moves)
    assert v.tolist() == [_turns(r) for r in rows]
    assert int(v.max()) == max_vertices(m, n)


def test_bad_input():
    with pytest.raises(InputError, match="2-D"):
        vertex_counts([0, 1, 1])
    with pytest.raises(InputError, match="found 'x' at position 2"):
        vertex_count("01x")
