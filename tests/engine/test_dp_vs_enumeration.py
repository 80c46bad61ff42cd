"""Exact enumeration and the dynamic-programming planner agree wherever both can run."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from prfplan.engine import dp
from prfplan.grid import Lattice
from prfplan.ranking import sorted_paths


@st.composite
def lattices(draw):
    m, n = draw(st.integers(0, 7)), draw(st.integers(0, 6))
    seed = draw(st.integers(0, 2**32 - 1))
    density = draw(st.sampled_from([0.0, 0.1, 0.25]))
    rng = np.random.default_rng(seed)
    return Lattice(m, n, rng.random((n + 1, m + 1)) < density,
                   rng.random((n + 1, m)) < density / 2, rng.random((n, m + 1)) < density / 2)


@settings(max_examples=200, deadline=None)
@given(lattices())
def test_counts_best_path_and_whole_order_agree(lattice):
    vector = sorted_paths(lattice)
    assert dp.feasible_path_count(lattice) == len(vector)
    lazy = list(dp.iter_sorted_paths(lattice))
    assert [e.rank for e in lazy] == vector.ranks.tolist()
    assert [e.vertices for e in lazy] == vector.vertices.tolist()
    assert [e.engine for e in lazy] == [vector.engine(k) for k in range(len(vector))]
    best = dp.best_path(lattice, with_rank=True)
    if len(vector) == 0:
        assert best is None
    else:
        assert best.rank == int(vector.ranks[0]) and best.vertices == int(vector.vertices[0])
