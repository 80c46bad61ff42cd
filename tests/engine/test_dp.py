"""DP over (node, last move) against brute force over every move string (itertools)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prfplan.bench.dp import (
    bench_dp,
    numpy_best_path,
    numpy_max_turn_table,
    numpy_path_count,
    random_lattice,
)
from prfplan.engine import dp
from prfplan.errors import InputError
from prfplan.grid.lattice import Lattice

# --------------------------------------------------------------------------- reference


def all_strings(m: int, n: int) -> list[tuple[int, ...]]:
    """Every move string (n Ups = 0, m Rights = 1) in lexicographic order: list index = rank."""
    return [p for p in itertools.product((0, 1), repeat=m + n) if sum(p) == m]


def feasible(lat: Lattice, moves) -> bool:
    i = j = 0
    if lat.fault[0, 0]:
        return False
    for mv in moves:
        if mv == 0:
            if lat.blocked_up[j, i]:
                return False
            j += 1
        else:
            if lat.blocked_right[j, i]:
                return False
            i += 1
        if lat.fault[j, i]:
            return False
    return True


def turns(moves) -> int:
    return sum(1 for a, b in zip(moves[:-1], moves[1:], strict=True) if a != b)


def engine_ref(moves) -> tuple[int, ...]:
    """i_k - 1 Rights precede the k-th Up, counted from the previous Up."""
    out, rights = [], 0
    for mv in moves:
        if mv == 1:
            rights += 1
        else:
            out.append(rights + 1)
            rights = 0
    return tuple(out)


def brute(lat: Lattice) -> list[tuple[tuple[int, ...], int, int]]:
    """Feasible (moves, vertices, rank) in PRF order."""
    return [(p, turns(p), r) for r, p in enumerate(all_strings(lat.m, lat.n)) if feasible(lat, p)]


def brute_sorted(lat: Lattice):
    return sorted(brute(lat), key=lambda e: (-e[1], e[2]))


@st.composite
def lattices(draw, max_side: int = 6):
    m = draw(st.integers(0, max_side))
    n = draw(st.integers(0, max_side))
    pf = draw(st.sampled_from([0.0, 0.05, 0.15, 0.3]))
    pe = draw(st.sampled_from([0.0, 0.1, 0.25]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    fault = rng.random((n + 1, m + 1)) < pf
    if draw(st.booleans()):  # mostly keep start and goal usable
        fault[0, 0] = fault[n, m] = False
    br = rng.random((n + 1, m)) < pe
    bu = rng.random((n, m + 1)) < pe
    return Lattice(m, n, fault, br, bu)


PROPS = settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# --------------------------------------------------------------------------- properties


@PROPS
@given(lattices())
def test_best_path_matches_brute_force(lat):
    ref = brute(lat)
    got = dp.best_path(lat, with_rank=True)
    if not ref:
        assert got is None
        assert dp.max_vertices(lat) is None
        return
    best = min(ref, key=lambda e: (-e[1], e[2]))
    assert got is not None
    assert got.moves.dtype == np.uint8
    assert tuple(got.moves.tolist()) == best[0]
    assert got.vertices == best[1] == dp.max_vertices(lat)
    assert got.rank == best[2]
    assert got.index == best[2] + 1
    assert got.engine == engine_ref(best[0])
    nodes = got.nodes
    assert nodes[0].tolist() == [0, 0] and nodes[-1].tolist() == [lat.m, lat.n]


@PROPS
@given(lattices())
def test_min_vertices_path_matches_brute_force(lat):
    ref = brute(lat)
    got = dp.min_vertices_path(lat, with_rank=True)
    if not ref:
        assert got is None
        return
    best = min(ref, key=lambda e: (e[1], e[2]))
    assert tuple(got.moves.tolist()) == best[0]
    assert got.vertices == best[1]
    assert got.rank == best[2]


@PROPS
@given(lattices())
def test_counts_match_brute_force(lat):
    k = len(brute(lat))
    assert dp.feasible_path_count(lat) == k
    lg = dp.log10_feasible_path_count(lat)
    if k == 0:
        assert lg == -math.inf
    else:
        assert lg == pytest.approx(math.log10(k), abs=1e-9)


@PROPS
@given(lattices())
def test_sorted_vector_is_exactly_brute_force(lat):
    ref = brute_sorted(lat)
    got = list(dp.iter_sorted_paths(lat))
    assert [(tuple(e.moves.tolist()), e.vertices, e.rank) for e in got] == ref
    assert [e.engine for e in got] == [engine_ref(p) for p, _, _ in ref]
    assert len({e.rank for e in got}) == len(got)  # no duplicates
    if got:
        assert np.array_equal(got[0].moves, dp.best_path(lat).moves)


@settings(max_examples=60, deadline=None)
@given(lattices(max_side=6))
def test_tables_and_numpy_baseline_agree(lat):
    T = dp.max_vertices_table(lat)
    assert T.shape == (lat.n + 1, lat.m + 1, 2)
    assert not T.flags.writeable
    assert np.array_equal(T, numpy_max_turn_table(lat))
    assert numpy_path_count(lat) == dp.feasible_path_count(lat)
    base = numpy_best_path(lat)
    got = dp.best_path(lat)
    if got is None:
        assert base is None
    else:
        assert np.array_equal(base[0], got.moves) and base[1] == got.vertices
    # the table's value at the goal is 0, at faults -1
    if not lat.fault[lat.n, lat.m]:
        assert (T[lat.n, lat.m] == 0).all()
    assert (T[lat.fault] == -1).all()
    Tmin = dp.min_vertices_table(lat)
    assert ((Tmin >= 0) == (T >= 0)).all()
    assert (Tmin <= T).all()


# --------------------------------------------------------------------------- paper data


def test_table_ii_sorted_vector_3x2():
    got = list(dp.iter_sorted_paths(Lattice.free(3, 2)))
    assert [e.index for e in got] == [6, 2, 3, 7, 9, 4, 5, 8, 1, 10]
    assert [e.vertices for e in got] == [4, 3, 3, 3, 3, 2, 2, 2, 1, 1]
    assert got[0].engine == (2, 2)
    assert "".join(map(str, got[0].moves.tolist())) == "10101"


def test_4x3_engines_and_max_vertices():
    lat = Lattice.free(4, 3)
    entries = list(dp.iter_sorted_paths(lat))
    assert len(entries) == 35 == dp.feasible_path_count(lat)
    assert entries[0].vertices == 6  # V(:,:,2) holds the only 6
    assert entries[0].engine == (2, 2, 2)
    assert dp.engine_of([0, 1, 1, 0, 1, 0, 1]) == (1, 3, 2)
    assert dp.engine_of([1, 0, 1, 0, 1, 0, 1]) == (2, 2, 2)


def test_prf_rank_against_math_comb_on_long_strings():
    rng = np.random.default_rng(3)
    for _ in range(20):
        L = int(rng.integers(1, 300))
        moves = (rng.random(L) < rng.random()).astype(np.uint8)
        ref, ups = 0, int((moves == 0).sum())
        for t, mv in enumerate(moves.tolist()):
            if mv == 1:
                ref += math.comb(L - t - 1, ups - 1) if ups > 0 else 0
            else:
                ups -= 1
        assert dp.prf_rank(moves) == ref
    # last string of C(20, 10) has rank C(20, 10) - 1
    assert dp.prf_rank([1] * 10 + [0] * 10) == math.comb(20, 10) - 1
    assert dp.prf_rank([]) == 0
    with pytest.raises(InputError):
        dp.prf_rank([0, 2])


# --------------------------------------------------------------------------- degenerate


def test_zero_by_zero():
    lat = Lattice.free(0, 0)
    bp = dp.best_path(lat, with_rank=True)
    assert bp.moves.size == 0 and bp.vertices == 0 and bp.rank == 0
    assert dp.feasible_path_count(lat) == 1
    assert dp.log10_feasible_path_count(lat) == 0.0
    (e,) = list(dp.iter_sorted_paths(lat))
    assert e.rank == 0 and e.engine == () and e.vertices == 0
    faulty = Lattice.with_faults(0, 0, [(0, 0)])
    assert dp.best_path(faulty) is None
    assert dp.feasible_path_count(faulty) == 0
    assert list(dp.iter_sorted_paths(faulty)) == []


@pytest.mark.parametrize("m,n", [(0, 5), (7, 0)])
def test_single_line(m, n):
    lat = Lattice.free(m, n)
    bp = dp.best_path(lat)
    assert bp.vertices == 0
    assert bp.moves.tolist() == ([1] * m if n == 0 else [0] * n)
    assert dp.feasible_path_count(lat) == 1
    mid = (m // 2, n // 2)
    cut = Lattice.with_faults(m, n, [mid])
    assert dp.best_path(cut) is None and dp.feasible_path_count(cut) == 0


def test_start_or_goal_fault():
    for node in [(0, 0), (5, 4)]:
        lat = Lattice.with_faults(5, 4, [node])
        assert dp.best_path(lat) is None
        assert dp.min_vertices_path(lat) is None
        assert dp.feasible_path_count(lat) == 0
        assert dp.log10_feasible_path_count(lat) == -math.inf
        assert list(dp.iter_sorted_paths(lat)) == []


def test_walls_leave_no_path():
    m, n = 9, 7
    diag = Lattice.with_faults(m, n, [(i, 6 - i) for i in range(7)])  # anti-diagonal i+j=6
    edges = Lattice(m, n, np.zeros((n + 1, m + 1), bool), np.zeros((n + 1, m), bool),
                    np.ones((n, m + 1), bool))  # no Up edge anywhere
    for lat in (diag, edges):
        assert dp.best_path(lat) is None
        assert dp.feasible_path_count(lat) == 0
        assert list(dp.iter_sorted_paths(lat)) == []


def test_rejects_non_lattice():
    with pytest.raises(InputError):
        dp.best_path(np.zeros((3, 3)))


# --------------------------------------------------------------------------- free lattices


@pytest.mark.parametrize("m,n", [(1, 1), (3, 2), (10, 7), (40, 33), (64, 64), (300, 300)])
def test_free_counts_equal_binomials(m, n):
    lat = Lattice.free(m, n)
    assert dp.feasible_path_count(lat) == math.comb(m + n, n)
    assert dp.log10_feasible_path_count(lat) == pytest.approx(
        math.log10(math.comb(m + n, n)), rel=1e-12, abs=1e-12)


def test_free_1000_count_is_c_2000_1000():
    lat = Lattice.free(1000, 1000)
    assert dp.feasible_path_count(lat) == math.comb(2000, 1000)
    lg = (math.lgamma(6001) - 2 * math.lgamma(3001)) / math.log(10)
    assert dp.log10_feasible_path_count(Lattice.free(3000, 3000)) == pytest.approx(lg, rel=1e-10)


@pytest.mark.parametrize("m,n", [(5, 5), (8, 3), (3, 8), (200, 150)])
def test_free_best_path_is_a_zigzag(m, n):
    bp = dp.best_path(Lattice.free(m, n))
    k = min(m, n)
    assert bp.vertices == (2 * k - 1 if m == n else 2 * k)
    # lexicographically smallest zigzag: Up first when that keeps the maximum
    if m == n:
        assert bp.moves[:2].tolist() == [0, 1]
    assert dp.min_vertices_path(Lattice.free(m, n)).vertices == (1 if m and n else 0)


def test_counts_under_faults_match_inclusion_exclusion():
    # one fault at (a, b): C(m+n, n) - C(a+b, b) * C(m-a+n-b, n-b)
    m, n, a, b = 120, 90, 50, 40
    lat = Lattice.with_faults(m, n, [(a, b)])
    ref = math.comb(m + n, n) - math.comb(a + b, b) * math.comb(m - a + n - b, n - b)
    assert dp.feasible_path_count(lat) == ref
    assert dp.log10_feasible_path_count(lat) == pytest.approx(math.log10(ref), rel=1e-12)


# --------------------------------------------------------------------------- large, lazy


def test_sorted_vector_is_lazy_and_ordered_on_a_large_lattice():
    lat = random_lattice(400, 0.2, seed=5)
    bp = dp.best_path(lat, with_rank=True)
    it = dp.iter_sorted_paths(lat)
    first = list(itertools.islice(it, 300))  # C(800, 400) ~ 1e239 paths: must be lazy
    assert len(first) == 300
    assert np.array_equal(first[0].moves, bp.moves) and first[0].rank == bp.rank
    keys = [(-e.vertices, e.rank) for e in first]
    assert keys == sorted(keys) and len(set(keys)) == len(keys)
    fault = lat.fault
    for e in first[::37]:
        assert e.vertices == turns(e.moves.tolist())
        nodes = e.nodes
        assert not fault[nodes[:, 1], nodes[:, 0]].any()
        assert e.engine == engine_ref(e.moves.tolist())


def test_sorted_vector_prefix_on_medium_lattice_matches_brute_force():
    # 7 x 6 with faults: 1716 strings, checked in full (beyond the hypothesis sizes)
    lat = random_lattice(m=7, n=6, density=0.1, seed=11)
    ref = brute_sorted(lat)
    got = [(tuple(e.moves.tolist()), e.vertices, e.rank) for e in dp.iter_sorted_paths(lat)]
    assert got == ref


def test_bench_dp_smoke():
    r = bench_dp(size=60, density=0.2, seed=1, repeats=3, baseline_repeats=1,
                 sorted_entries=10)
    assert r["agree"] is True
    assert r["sorted_entries"] == 10
    assert r["best_path_ms_median"] > 0 and r["numpy_best_path_ms_median"] > 0
    assert r["count_decimal_digits"] > 0


def test_long_thin_lattice_uses_wide_table():
    lat = Lattice.free(40000, 1)  # 40001 moves > int16 range: int32 table
    T = dp.max_vertices_table(lat)
    assert T.dtype == np.int32
    bp = dp.best_path(lat, with_rank=True)
    # n = 1: the rank of a string is the position of its Up; R U R...R is the first 2-turn one
    assert bp.vertices == 2 and bp.moves[:2].tolist() == [1, 0] and bp.rank == 1
    assert dp.feasible_path_count(lat) == 40001
    first = list(itertools.islice(dp.iter_sorted_paths(lat), 3))
    assert [e.rank for e in first] == [1, 2, 3] and all(e.vertices == 2 for e in first)


def test_max_table_on_bigger_random_lattices_equals_the_numpy_baseline():
    """The compiled sweep (one maximum for both arrival moves) against the plain numpy
    recurrence, with random faults and blocked edges, beyond the strategies' sizes."""
    rng = np.random.default_rng(12)
    for m, n, density in [(0, 40, 0.2), (40, 0, 0.2), (1, 1, 0.0), (57, 33, 0.0),
                          (64, 64, 0.2), (90, 31, 0.35), (33, 120, 0.5),
                          (33000, 3, 0.05)]:  # the last one: an int32 table
        fault = rng.random((n + 1, m + 1)) < density
        lat = Lattice(m, n, fault, rng.random((n + 1, m)) < density / 2,
                      rng.random((n, m + 1)) < density / 2)
        assert np.array_equal(dp.max_vertices_table(lat), numpy_max_turn_table(lat))
