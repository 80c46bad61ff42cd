from math import comb

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prfplan.engine import engine_to_moves, feasible_mask
from prfplan.engine.codes import check_engine, moves_to_engine
from prfplan.engine.dp import best_path, max_vertices
from prfplan.errors import InputError
from prfplan.grid import Lattice
from prfplan.planner.genetic import (
    STATUS_NO_PATH,
    STATUS_NOT_FOUND,
    STATUS_OK,
    GeneticOptions,
    _crossover,
    _mutate,
    _Problem,
    bezier_length_fitness,
    evolve,
    vertex_fitness,
)
from prfplan.ranking import sorted_paths, vertex_count


def random_lattice(rng, m, n, p_fault=0.2, p_block=0.0, keep_ends=True):
    fault = rng.random((n + 1, m + 1)) < p_fault
    if keep_ends:
        fault[0, 0] = fault[n, m] = False
    return Lattice(m, n, fault, rng.random((n + 1, m)) < p_block, rng.random((n, m + 1)) < p_block)


class Recorder:
    """Fitness wrapper recording every evaluated move array."""

    def __init__(self, inner):
        self.inner = inner
        self.seen = []

    def __call__(self, moves):
        assert not moves.flags.writeable
        self.seen.append(np.array(moves))
        return self.inner(moves)


def all_feasible_moves(lattice):
    return sorted_paths(lattice).moves()


# --------------------------------------------------------------------------- options


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("population", 1), ("population", 2.0), ("generations", -1), ("mutation_rate", 1.5),
        ("mutation_rate", "x"), ("crossover_rate", -0.1), ("elite", 40), ("elite", -1),
        ("tournament", 0), ("tournament", 41), ("seed", -3), ("seed", 1.5), ("patience", 0),
        ("infeasible", "ignore"),
    ],
)
def test_options_validation_names_field(field, value):
    with pytest.raises(InputError, match=field):
        GeneticOptions(**{field: value})


def test_options_frozen_and_defaults():
    o = GeneticOptions()
    assert o.population == 40 and o.infeasible == "repair" and o.seed == 0
    with pytest.raises(AttributeError):
        o.population = 3  # type: ignore[misc]


def test_bad_arguments():
    lat = Lattice.free(3, 2)
    with pytest.raises(InputError, match="lattice"):
        evolve("grid", vertex_fitness)
    with pytest.raises(InputError, match="fitness"):
        evolve(lat, 3)
    with pytest.raises(InputError, match="options"):
        evolve(lat, vertex_fitness, options={"population": 3})
    with pytest.raises(InputError, match="initial"):
        evolve(lat, vertex_fitness, initial=[(1, 1, 1)])
    with pytest.raises(InputError, match="engine"):
        evolve(lat, vertex_fitness, initial=[(4, 2)])
    with pytest.raises(InputError, match="nan"):
        evolve(lat, lambda mv: float("nan"))
    with pytest.raises(InputError, match="cell"):
        bezier_length_fitness(cell=0)


# --------------------------------------------------------------------------- determinism


def test_deterministic_with_seed():
    rng = np.random.default_rng(7)
    lat = random_lattice(rng, 12, 9, 0.2, 0.05)
    fit = bezier_length_fitness(cell=0.5, origin=(1.0, -2.0))
    opts = GeneticOptions(seed=123, generations=30)
    a, b = evolve(lat, fit, opts), evolve(lat, fit, opts)
    assert a.status == b.status == STATUS_OK
    assert a.best_engine == b.best_engine
    assert np.array_equal(a.best_moves, b.best_moves)
    assert a.history == b.history
    assert a.evaluations == b.evaluations and a.generations == b.generations
    # history: best so far, non-increasing, one entry per generation plus the initial one
    assert len(a.history) == a.generations + 1
    assert all(x >= y for x, y in zip(a.history, a.history[1:], strict=False))
    assert a.history[-1] == a.best_fitness == fit(a.best_moves)
    assert a.best_engine == moves_to_engine(a.best_moves)
    assert not a.best_moves.flags.writeable


# --------------------------------------------------------------------------- validity


@st.composite
def lattices(draw):
    m = draw(st.integers(0, 7))
    n = draw(st.integers(0, 7))
    seed = draw(st.integers(0, 2**32 - 1))
    p_fault = draw(st.sampled_from([0.0, 0.1, 0.25, 0.4]))
    p_block = draw(st.sampled_from([0.0, 0.1, 0.3]))
    return random_lattice(np.random.default_rng(seed), m, n, p_fault, p_block,
                          keep_ends=draw(st.booleans()))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(lattices(), st.sampled_from(["repair", "penalise"]), st.integers(0, 1000))
def test_every_evaluated_chromosome_is_a_valid_feasible_engine(lat, policy, seed):
    rec = Recorder(vertex_fitness)
    opts = GeneticOptions(population=12, generations=8, seed=seed, infeasible=policy,
                          mutation_rate=0.6, elite=1)
    res = evolve(lat, rec, opts)
    opt = max_vertices(lat)
    if opt is None:
        assert res.status == STATUS_NO_PATH and res.best_engine is None
        assert rec.seen == [] and res.evaluations == 0
        return
    assert res.evaluations == len(rec.seen)
    keys = {mv.tobytes() for mv in rec.seen}
    assert len(keys) == len(rec.seen)  # memoised: each chromosome evaluated once
    seen = np.array(rec.seen).reshape(len(rec.seen), lat.m + lat.n)
    for mv in seen:
        engine = moves_to_engine(mv)
        assert check_engine(engine, lat.m) == engine and len(engine) == lat.n
        assert np.array_equal(engine_to_moves(engine, lat.m), mv)
    assert feasible_mask(lat, seen).all()
    if policy == "repair":
        assert res.status == STATUS_OK
    if res.status == STATUS_OK:
        assert feasible_mask(lat, res.best_moves[None])[0]
        assert -res.best_fitness == vertex_count(res.best_moves) <= opt


@settings(max_examples=40, deadline=None)
@given(lattices(), st.integers(0, 2**32 - 1))
def test_operators_keep_valid_engines_and_repair_is_feasible(lat, seed):
    prob = _Problem(lat)
    rng = np.random.default_rng(seed)
    m, n = lat.m, lat.n
    L = m + n
    pop = np.ones((30, L), np.uint8)
    for row in pop:
        row[rng.choice(L, size=n, replace=False)] = 0
    r = prob.rights_before_ups(pop)
    assert np.array_equal(prob.moves_of(r), pop)
    child = _crossover(prob, rng, r, r[::-1].copy(), 1.0)
    assert child.shape == r.shape
    if n:
        assert child.min() >= 0 and child.max() <= m
        assert (np.diff(child, axis=1) >= 0).all()
        # each gene lies between the two parents' genes at that Up (repair clamps only)
        lo, hi = np.minimum(r, r[::-1]), np.maximum(r, r[::-1])
        assert ((child >= lo) & (child <= hi)).all()
    assert np.array_equal(_crossover(prob, rng, r, r[::-1].copy(), 0.0), r)
    mutated = _mutate(rng, pop.copy(), 1.0)
    assert (mutated.sum(axis=1) == m).all()
    changed = (mutated != pop).sum(axis=1)
    assert set(changed.tolist()) <= ({0, 2} if L >= 2 else {0})
    if prob.solvable:
        fixed = prob.repair(pop)
        assert (fixed.sum(axis=1) == m).all()
        assert feasible_mask(lat, fixed).all()
        ok = feasible_mask(lat, pop)
        assert np.array_equal(fixed[ok], pop[ok])  # feasible children are untouched


# --------------------------------------------------------------------------- quality


def test_vertex_fitness_reaches_dp_optimum_on_small_lattices():
    rng = np.random.default_rng(2024)
    hits = total = 0
    evaluations = []
    while total < 20:
        m, n = (int(v) for v in rng.integers(2, 7, size=2))
        lat = random_lattice(rng, m, n, 0.2, 0.05)
        opt = max_vertices(lat)
        if opt is None:
            continue
        total += 1
        res = evolve(lat, vertex_fitness, GeneticOptions(seed=total, population=30,
                                                         generations=60))
        assert res.status == STATUS_OK
        assert feasible_mask(lat, res.best_moves[None])[0]  # never an infeasible best
        assert -res.best_fitness == vertex_count(res.best_moves) <= opt
        hits += -res.best_fitness == opt
        evaluations.append(res.evaluations)
        assert res.evaluations <= comb(m + n, n)
    assert hits >= 18, f"optimum reached on {hits}/20 lattices"


def test_bezier_length_global_optimum_on_6x5():
    lat = Lattice.free(6, 5)
    fit = bezier_length_fitness()
    brute = min(fit(mv) for mv in all_feasible_moves(lat))
    assert len(all_feasible_moves(lat)) == comb(11, 5)
    for seed in range(5):
        res = evolve(lat, fit, GeneticOptions(seed=seed))
        assert res.status == STATUS_OK
        assert res.best_fitness <= brute + 1e-9
        assert res.best_fitness == pytest.approx(fit(res.best_moves), abs=0)
        assert res.evaluations < comb(11, 5)  # found without evaluating every path


def test_bezier_length_with_faults_matches_brute_force():
    rng = np.random.default_rng(5)
    lat = random_lattice(rng, 6, 5, 0.2)
    while max_vertices(lat) is None:
        lat = random_lattice(rng, 6, 5, 0.2)
    fit = bezier_length_fitness(cell=0.25, origin=(3.0, 4.0))
    brute = min(fit(mv) for mv in all_feasible_moves(lat))
    res = evolve(lat, fit, GeneticOptions(seed=1))
    assert res.best_fitness <= brute + 1e-9
    assert feasible_mask(lat, res.best_moves[None])[0]
    # here the vertex optimum (what the DP maximises) is not the shortest curve
    assert fit(best_path(lat).moves) > brute + 1e-6


def test_bezier_length_fitness_frames():
    mv = engine_to_moves([1, 3, 2], 4)
    plain = bezier_length_fitness()(mv)
    scaled = bezier_length_fitness(cell=2.0, origin=(-5.0, 7.0))(mv)
    assert scaled == pytest.approx(2.0 * plain, rel=1e-10)
    swapped = bezier_length_fitness(lambda nodes: nodes[:, ::-1] * 1.0)(mv)  # mirror x<->y
    assert swapped == pytest.approx(plain, rel=1e-10)
    straight = bezier_length_fitness()(engine_to_moves([1, 1, 1], 4))
    assert straight > 5.0  # (0,0) -> (4,3) through the corner polygon, longer than chord


# --------------------------------------------------------------------------- statuses


def test_no_feasible_path():
    lat = Lattice.with_faults(4, 3, [(0, 0)])
    res = evolve(lat, vertex_fitness)
    assert res.status == STATUS_NO_PATH and not res.ok
    assert res.best_engine is None and res.best_moves is None and res.best_nodes is None
    assert res.best_fitness == float("inf") and res.evaluations == 0
    wall = Lattice.with_faults(4, 3, [(i, 3 - i) for i in range(4)])
    assert max_vertices(wall) is None
    assert evolve(wall, vertex_fitness).status == STATUS_NO_PATH


def test_no_finite_fitness():
    res = evolve(Lattice.free(3, 3), lambda mv: float("inf"),
                 GeneticOptions(generations=50, patience=5))
    assert res.status == STATUS_NOT_FOUND and res.best_engine is None
    assert res.stopped_early and res.generations == 5 and res.evaluations == comb(6, 3)


def test_single_path_grids():
    for m, n in [(0, 0), (5, 0), (0, 4)]:
        res = evolve(Lattice.free(m, n), vertex_fitness)
        assert res.status == STATUS_OK and res.best_fitness == 0.0
        assert res.generations == 0 and res.evaluations == 1
        assert res.best_engine == (1,) * n


def test_initial_population_and_patience():
    lat = Lattice.free(5, 4)
    best = best_path(lat)
    res = evolve(lat, vertex_fitness, GeneticOptions(patience=3, generations=100),
                 initial=[best.engine])
    assert res.best_fitness == -best.vertices
    assert res.stopped_early and res.generations == 3 and len(res.history) == 4
    assert res.history == (-best.vertices,) * 4
    # an infeasible seed is repaired, not rejected
    lat2 = Lattice.with_faults(3, 2, [(1, 0)])
    rec = Recorder(vertex_fitness)
    evolve(lat2, rec, GeneticOptions(generations=0), initial=[(2, 1)])
    assert feasible_mask(lat2, np.array(rec.seen)).all()


def test_penalise_policy_finds_optimum_on_free_lattice():
    lat = Lattice.free(5, 5)
    res = evolve(lat, vertex_fitness, GeneticOptions(infeasible="penalise", seed=3))
    assert res.status == STATUS_OK and -res.best_fitness == max_vertices(lat)
