import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from prfplan.engine import path_count
from prfplan.errors import InputError


def test_paper_counts():
    assert path_count(4, 3) == 35  # Fig. 6
    assert path_count(3, 2) == 10  # Table II
    assert path_count(0, 0) == 1
    assert path_count(5, 0) == 1
    assert path_count(0, 5) == 1
    assert path_count(20, 20) == 137846528820
    assert path_count(np.int64(4), np.int32(3)) == 35


def test_count_is_exact_for_huge_grids():
    assert path_count(60, 60) == math.comb(120, 60)
    assert path_count(60, 60) > 2**63


@given(st.integers(0, 200), st.integers(0, 200))
def test_count_symmetric_and_pascal(m, n):
    assert path_count(m, n) == path_count(n, m)
    if m and n:
        assert path_count(m, n) == path_count(m - 1, n) + path_count(m, n - 1)


@pytest.mark.parametrize(
    "args, name",
    [((-1, 3), "m"), ((3, -2), "n"), ((2.0, 3), "m"), ((3, "4"), "n"), ((True, 3), "m")],
)
def test_bad_arguments_name_the_argument(args, name):
    with pytest.raises(InputError, match=rf"^{name}: expected an integer >= 0"):
        path_count(*args)


def test_path_count_at_most_is_the_exact_comparison():
    from prfplan.engine.count import path_count_at_most

    for m in range(0, 30):
        for n in range(0, 30):
            total = path_count(m, n)
            for limit in (0, 1, total - 1, total, total + 1, 200_000):
                assert path_count_at_most(m, n, limit) == (total <= limit)
    assert not path_count_at_most(999, 999, 200_000)
    assert path_count_at_most(999, 0, 1) and path_count_at_most(0, 999, 1)
    with pytest.raises(InputError):
        path_count_at_most(-1, 3, 10)
