"""The paper's N-order Bezier matrix (section II.C/II.D) with exact integers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from prfplan.curve import (
    MATRIX_FORM_HARD_LIMIT,
    MATRIX_FORM_MAX_DEGREE,
    BezierCurve,
    bezier_matrix,
    bezier_matrix_paper,
    binomial_vector,
    evaluate_matrix_form,
    matrix_properties,
)
from prfplan.errors import InputError, LimitError

ALL_PROPERTIES = {
    "square",
    "lower_triangular",
    "row_sums",
    "column_sums",
    "minor_diagonal_mirror",
    "reflexive",
    "first_column_abs_sum",
}


def test_m2_matches_paper():
    expected = [[1, 0, 0], [-2, 2, 0], [1, -2, 1]]
    assert bezier_matrix_paper(2) == expected
    assert bezier_matrix(2) == expected


def test_m5_last_row_and_columns_match_section_IID():
    M = bezier_matrix_paper(5)
    assert M[5] == [-1, 5, -10, 10, -5, 1]
    col = [[M[i][k] for i in range(6)] for k in range(6)]
    # the expansions written out in II.D
    assert col[0] == [1, -5, 10, -10, 5, -1]  # (1-t)^5
    assert col[1] == [0, 5, -20, 30, -20, 5]  # 5 t (1-t)^4
    assert col[2] == [0, 0, 10, -30, 30, -10]  # 10 t^2 (1-t)^3
    assert col[3] == [0, 0, 0, 10, -20, 10]  # 10 t^3 (1-t)^2
    assert col[4] == [0, 0, 0, 0, 5, -5]  # 5 t^4 (1-t)
    assert col[5] == [0, 0, 0, 0, 0, 1]  # t^5
    assert sum(abs(M[i][0]) for i in range(6)) == 32


def test_binomial_vector_is_signed_pascal_row_with_reflexivity():
    assert binomial_vector(0) == [1]
    assert binomial_vector(5) == [1, -5, 10, -10, 5, -1]
    assert binomial_vector(4) == [1, -4, 6, -4, 1]
    for n in range(80):
        v = binomial_vector(n)
        assert v == [(-1) ** j * math.comb(n, j) for j in range(n + 1)]
        sign = 1 if n % 2 == 0 else -1  # eq. (5) even, eq. (6) odd
        assert all(v[n - j] == sign * v[j] for j in range(n + 1))


def test_paper_construction_equals_closed_form_and_properties_hold_0_to_60():
    for N in range(61):
        Mp = bezier_matrix_paper(N)
        Mc = bezier_matrix(N)
        assert Mp == Mc, N
        assert all(isinstance(v, int) for row in Mp for v in row)
        props = matrix_properties(Mp)
        assert set(props) == ALL_PROPERTIES
        assert all(props.values()), (N, props)
    # exact beyond float range of exactness: an entry of M_60 exceeds 2^53
    assert max(abs(v) for row in bezier_matrix(60) for v in row) > 2**53


def test_matrix_is_power_basis_of_bernstein_exactly():
    # column k are the coefficients of C(N,k) t^k (1-t)^(N-k): check at rational t
    from fractions import Fraction

    N = 9
    M = bezier_matrix(N)
    for t in (Fraction(1, 3), Fraction(7, 11), Fraction(0), Fraction(1)):
        for k in range(N + 1):
            power = sum(M[i][k] * t**i for i in range(N + 1))
            assert power == math.comb(N, k) * t**k * (1 - t) ** (N - k)


def test_matrix_properties_detects_violations():
    M = bezier_matrix(6)
    bad = [row[:] for row in M]
    bad[0][3] = 1  # above the diagonal, first row now sums to 2
    p = matrix_properties(bad)
    assert not p["lower_triangular"] and not p["row_sums"]
    bad = [row[:] for row in M]
    bad[3][1] += 1  # breaks row/column sums, reflexivity of column 1
    p = matrix_properties(bad)
    assert not p["row_sums"] and not p["column_sums"] and not p["reflexive"]
    assert p["lower_triangular"] and p["first_column_abs_sum"]
    bad = [row[:] for row in M]
    bad[6][0], bad[5][0] = bad[5][0], bad[6][0]
    p = matrix_properties(bad)
    assert not p["minor_diagonal_mirror"] and p["first_column_abs_sum"]


def test_matrix_properties_accepts_numpy_object_and_int_arrays():
    M = bezier_matrix(40)
    assert all(matrix_properties(np.array(M, dtype=object)).values())
    assert all(matrix_properties(np.array(bezier_matrix(10), dtype=np.int64)).values())


@pytest.mark.parametrize(
    "bad", [[], [[1, 0]], [[1.0]], [[1, 0], [0]], np.zeros(3, dtype=int), [[True]]]
)
def test_matrix_properties_rejects_bad_input(bad):
    with pytest.raises(InputError):
        matrix_properties(bad)


@pytest.mark.parametrize("N", [-1, 1.5, "3", True, None])
def test_bad_order_raises(N):
    with pytest.raises(InputError):
        bezier_matrix(N)
    with pytest.raises(InputError):
        bezier_matrix_paper(N)


def test_matrix_form_equals_stable_at_small_degree():
    rng = np.random.default_rng(3)
    t = np.concatenate(([0.0, 1.0], rng.uniform(0, 1, 200)))
    for N in range(0, 13):
        P = rng.uniform(0, 10, (N + 1, 2))
        np.testing.assert_allclose(
            evaluate_matrix_form(P, t), BezierCurve(P).evaluate(t), rtol=0, atol=1e-10
        )
    P = rng.uniform(0, 10, (4, 2))
    assert np.array_equal(evaluate_matrix_form(P, 0.0)[0], P[0])  # (1, 2) for a scalar


def test_matrix_form_loses_accuracy_and_is_refused_above_limit():
    rng = np.random.default_rng(0)
    P = rng.uniform(0, 10, (MATRIX_FORM_MAX_DEGREE + 2, 2))
    with pytest.raises(InputError, match="allow_inaccurate"):
        evaluate_matrix_form(P, [0.5])
    P40 = rng.uniform(0, 10, (41, 2))
    t = np.linspace(0, 1, 101)
    err = np.abs(evaluate_matrix_form(P40, t, allow_inaccurate=True) - BezierCurve(P40)(t)).max()
    assert err > 1e-3  # broken, as SPEC measured (655 at N=40)
    with pytest.raises(LimitError):
        big = np.zeros((MATRIX_FORM_HARD_LIMIT + 2, 2))
        evaluate_matrix_form(big, [0.5], allow_inaccurate=True)


@pytest.mark.parametrize(
    ("P", "t"),
    [
        (np.zeros((3, 3)), 0.5),
        (np.zeros((0, 2)), 0.5),
        ([[0, 0], [np.nan, 1]], 0.5),
        (np.zeros((3, 2)), 1.5),
        (np.zeros((3, 2)), [-0.1]),
        (np.zeros((3, 2)), [[0.5]]),
        (np.zeros((3, 2)), np.nan),
    ],
)
def test_matrix_form_input_validation(P, t):
    with pytest.raises(InputError):
        evaluate_matrix_form(P, t)
