"""planner.search: the enumerated candidates are the sorted vector's entries, in order."""

from __future__ import annotations

import numpy as np

from prfplan.engine import moves_of_rank, moves_to_engine
from prfplan.grid.lattice import Lattice
from prfplan.planner.feasible import feasible_vector
from prfplan.planner.options import PlanOptions
from prfplan.planner.search import enumerated_search


def test_enumerated_candidates_are_the_vector_entries_across_chunks():
    rng = np.random.default_rng(11)
    fault = rng.random((6, 8)) < 0.15
    fault[0, 0] = fault[-1, -1] = False
    lattice = Lattice(7, 5, fault, np.zeros((6, 7), bool), np.zeros((5, 8), bool))
    vector = feasible_vector(lattice)
    assert len(vector) > 20  # several chunks of Python ints
    search = enumerated_search(lattice, PlanOptions())
    candidates = list(search.candidates)
    assert search.feasible_paths == len(vector) == len(candidates)
    for k, candidate in enumerate(candidates):
        rank = int(vector.ranks[k])
        assert candidate.rank == rank and type(candidate.rank) is int
        assert candidate.vertices == int(vector.vertices[k])
        assert type(candidate.vertices) is int
        assert np.array_equal(candidate.moves, moves_of_rank(rank, 7, 5))
        assert candidate.engine == moves_to_engine(candidate.moves)


def test_dp_search_without_log10_is_the_same_search():
    """A plan of several legs asks its searches for no log10 count: only that is left out."""
    from prfplan.planner.search import dp_search

    rng = np.random.default_rng(5)
    fault = rng.random((12, 14)) < 0.1
    fault[0, 0] = fault[-1, -1] = False
    lattice = Lattice(13, 11, fault, np.zeros((12, 13), bool), np.zeros((11, 14), bool))
    full, bare = dp_search(lattice, PlanOptions()), dp_search(lattice, PlanOptions(), False)
    assert full.feasible_paths_log10 is not None and bare.feasible_paths_log10 is None
    assert (bare.method, bare.feasible_paths) == (full.method, full.feasible_paths)
    for a, b in zip(full.candidates, bare.candidates, strict=True):
        assert np.array_equal(a.moves, b.moves) and (a.vertices, a.engine) == (b.vertices, b.engine)


def test_lazy_enumerated_search_gives_the_vector_entries():
    """A lattice of more than ``WALKED_PATHS`` paths is walked lazily by DP: the same
    candidates (moves, vertices, rank, engine, Python ints), in order, and the same count
    and log10 as the walked vector."""
    from prfplan.planner.search import WALKED_PATHS, _lazy_enumerated_search

    rng = np.random.default_rng(23)
    tried = 0
    for m, n, density in ((14, 7, 0.1), (30, 3, 0.05), (9, 9, 0.3), (60, 2, 0.0),
                          (12, 8, 0.45), (20, 5, 0.2)):
        fault = rng.random((n + 1, m + 1)) < density
        fault[0, 0] = fault[-1, -1] = False
        lattice = Lattice(m, n, fault, rng.random((n + 1, m)) < density / 3,
                          rng.random((n, m + 1)) < density / 3)
        vector = feasible_vector(lattice)
        search = enumerated_search(lattice, PlanOptions())
        assert search.method == "enumerate"
        lazy = _lazy_enumerated_search(lattice, 0.0)
        assert lazy.feasible_paths == len(vector) == search.feasible_paths
        assert lazy.feasible_paths_log10 == search.feasible_paths_log10
        tried += len(vector) > WALKED_PATHS // 8
        head = min(len(vector), 60)
        candidates = [c for _, c in zip(range(head), lazy.candidates, strict=False)]
        assert len(candidates) == head
        for k, candidate in enumerate(candidates):
            rank = int(vector.ranks[k])
            assert candidate.rank == rank and type(candidate.rank) is int
            assert candidate.vertices == int(vector.vertices[k])
            assert type(candidate.vertices) is int
            assert np.array_equal(candidate.moves, vector.moves(k))
            assert candidate.engine == vector.path(k)[1]
    assert tried >= 2
