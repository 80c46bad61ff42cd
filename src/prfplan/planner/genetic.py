"""A genetic algorithm whose chromosomes are PRF engines (the paper's future work, SPEC).

Khalil & Kazem (2009) list "utilize Genetic Algorithm in creating the path by using PRF"
as future work.  Here a chromosome *is* the paper's path code: an engine
``[i_n ... i_1]`` of the ``m`` x ``n`` lattice (``i_k - 1`` Right moves precede the
``k``-th Up, ``sum(i_k - 1) <= m``; see ``docs/ARCHITECTURE.md``).  Internally the
population is kept as moves ``(P, m + n)`` uint8 (``0`` = Up, ``1`` = Right), and the
crossover works on the equivalent *Up-position* code ``u_k`` (0-based index of the
``k``-th Up, ``u = cumsum(engine) - 1``), written as ``r_k = u_k - k`` = the number of
Rights before the ``k``-th Up.  An ``n``-vector ``r`` is a valid engine exactly when it is
non-decreasing with values in ``[0, m]``.

Operators (all vectorised over the population, all keep every chromosome a valid engine):

* **selection** -- tournaments of ``tournament`` individuals drawn with replacement; the
  lowest fitness wins.  The ``elite`` best individuals are copied unchanged.
* **crossover** (probability ``crossover_rate`` per child) -- one-point crossover of the
  two parents' ``r`` vectors at a cut ``c`` in ``1 .. n-1``: ``r = r1[:c] ++ r2[c:]``.
  The only possible defect is a descent at the cut (``r1[c-1] > r2[c]``); it is repaired
  to the nearest valid combination on one side, chosen at random per child to avoid a
  directional bias: either a forward running maximum (the tail's first Ups are delayed
  to ``r1[c-1]`` Rights) or a backward running minimum (the head's last Ups are brought
  forward to ``r2[c]``).  Both parents' genes are kept wherever they are compatible.
* **mutation** (probability ``mutation_rate`` per child) -- one Up moves by +-1, i.e. one
  adjacent ``Up, Right`` pair is swapped, chosen uniformly among the child's direction
  changes (``r_k -> r_k +- 1``); every such swap is valid by construction.
* **infeasible offspring** (a fault node or a blocked edge of the lattice, detected by
  :class:`~prfplan.engine.enumerate.FeasibilityChecker`) are **repaired** by default
  (``infeasible="repair"``): the child's move string is walked from the start and each
  move that would leave the set of nodes from which the goal is still reachable
  (from the dynamic-programming table :func:`~prfplan.engine.dp.max_vertices_table`) is
  postponed -- the next move of the other kind is pulled forward instead, which is again
  a sequence of adjacent U/R swaps.  The result is a feasible path with the child's
  ``m`` Rights and ``n`` Ups that agrees with the child up to the first conflict, and is
  the child itself when the child is feasible.  So with repair every evaluated chromosome
  is feasible and the fitness function is never called on an infeasible path.  With
  ``infeasible="penalise"`` infeasible children get fitness ``inf`` without being
  evaluated and simply lose their tournaments (they still breed only if nothing better
  is drawn).

Fitness values are **minimised**; ``inf`` marks an unusable path.  ``fitness`` must be
deterministic: :func:`evolve` memoises it per chromosome, so ``evaluations`` counts the
distinct paths actually evaluated.  A fitness object with a ``batch(moves2d) -> (R,)``
attribute is evaluated one batch per generation (as :func:`vertex_fitness` is).

Ready-made fitness functions:

* :func:`vertex_fitness` -- ``-vertices``: the paper's V-PRF criterion, whose exact optimum
  :func:`prfplan.engine.dp.max_vertices` gives (used to check the GA);
* :func:`bezier_length_fitness` -- the arc length of the single Bezier curve whose control
  points are the path's nodes.  It does not decompose over edges (every control point
  moves the whole curve), so the DP cannot optimise it exactly; the GA can.

The random source is one ``numpy.random.Generator`` seeded with ``options.seed``: the
same lattice, fitness and options give the same result.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numba
import numpy as np

from prfplan.curve.bezier import BezierCurve
from prfplan.engine.codes import MOVES_DTYPE, as_moves, check_engine, moves_to_nodes
from prfplan.engine.dp import max_vertices_table
from prfplan.engine.enumerate import FeasibilityChecker, check_lattice
from prfplan.errors import InputError, require
from prfplan.grid.lattice import Lattice
from prfplan.ranking.vertices import vertex_counts_unchecked

__all__ = [
    "INFEASIBLE_POLICIES",
    "STATUS_OK",
    "STATUS_NO_PATH",
    "STATUS_NOT_FOUND",
    "GeneticOptions",
    "GeneticResult",
    "evolve",
    "vertex_fitness",
    "bezier_length_fitness",
]

INFEASIBLE_POLICIES = ("repair", "penalise")

STATUS_OK = "ok"
"""A chromosome with a finite fitness was found."""
STATUS_NO_PATH = "no_path"
"""The lattice has no feasible path (start/goal fault or cut off); fitness never called."""
STATUS_NOT_FOUND = "not_found"
"""Feasible paths exist but every evaluated chromosome had fitness ``inf``."""

Fitness = Callable[[np.ndarray], float]


def _is_int(v) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))


def _is_real(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(
        v, (bool, np.bool_)
    )


# --------------------------------------------------------------------------- options


@dataclass(frozen=True)
class GeneticOptions:
    """Parameters of :func:`evolve` (validated on creation; errors name the field).

    ``population`` individuals (>= 2) evolve for at most ``generations`` generations
    (>= 0; 0 evaluates the initial population only).  Each child is produced by
    crossover with probability ``crossover_rate`` and mutated (one Up moved by +-1) with
    probability ``mutation_rate``; the ``elite`` (0 .. population-1) best survive
    unchanged; parents are chosen by tournaments of ``tournament`` (1 .. population)
    individuals.  ``seed`` (int >= 0, or None for fresh OS entropy) seeds the
    generator.  The run stops early after ``patience`` consecutive generations without
    improvement of the best fitness (None: never).  ``infeasible`` is ``"repair"``
    (default) or ``"penalise"`` (see the module docstring).
    """

    population: int = 40
    generations: int = 100
    mutation_rate: float = 0.4
    crossover_rate: float = 0.9
    elite: int = 2
    tournament: int = 3
    seed: int | None = 0
    patience: int | None = 25
    infeasible: str = "repair"

    def __post_init__(self):
        p = self.population
        require(_is_int(p) and p >= 2, "population", "an integer >= 2", p)
        g = self.generations
        require(_is_int(g) and g >= 0, "generations", "an integer >= 0", g)
        for name in ("mutation_rate", "crossover_rate"):
            v = getattr(self, name)
            require(_is_real(v) and 0.0 <= float(v) <= 1.0, name, "a probability in [0, 1]", v)
            object.__setattr__(self, name, float(v))
        e = self.elite
        require(_is_int(e) and 0 <= e < p, "elite", f"an integer in [0, population-1={p - 1}]",
                e)
        t = self.tournament
        require(_is_int(t) and 1 <= t <= p, "tournament",
                f"an integer in [1, population={p}]", t)
        s = self.seed
        require(s is None or (_is_int(s) and s >= 0), "seed", "None or an integer >= 0", s)
        pa = self.patience
        require(pa is None or (_is_int(pa) and pa >= 1), "patience", "None or an integer >= 1",
                pa)
        require(self.infeasible in INFEASIBLE_POLICIES, "infeasible",
                f"one of {list(INFEASIBLE_POLICIES)}", self.infeasible)
        for name in ("population", "generations", "elite", "tournament"):
            object.__setattr__(self, name, int(getattr(self, name)))
        if s is not None:
            object.__setattr__(self, "seed", int(s))
        if pa is not None:
            object.__setattr__(self, "patience", int(pa))


# --------------------------------------------------------------------------- result


@dataclass(frozen=True, eq=False)
class GeneticResult:
    """Outcome of :func:`evolve`.

    ``status``: :data:`STATUS_OK`, :data:`STATUS_NO_PATH` or :data:`STATUS_NOT_FOUND`.
    ``best_engine`` (tuple ``[i_n ... i_1]``) and ``best_moves`` (read-only ``(m+n,)``
    uint8) are ``None`` unless the status is ``ok``; ``best_fitness`` is ``inf`` then.
    ``history[g]`` is the best fitness found up to generation ``g`` (``history[0]``: the
    initial population), so ``len(history) == generations + 1`` (empty for ``no_path``).
    ``evaluations`` counts fitness calls (distinct chromosomes); ``generations`` the
    generations run; ``stopped_early`` whether ``patience`` ended the run.
    """

    status: str
    best_engine: tuple[int, ...] | None
    best_moves: np.ndarray | None
    best_fitness: float
    history: tuple[float, ...]
    evaluations: int
    generations: int
    stopped_early: bool = False

    @property
    def ok(self) -> bool:
        return self.status == STATUS_OK

    @property
    def best_nodes(self) -> np.ndarray | None:
        """Local nodes ``(m+n+1, 2)`` of ``(a, b)`` visited by the best path."""
        return None if self.best_moves is None else moves_to_nodes(self.best_moves)


# --------------------------------------------------------------------------- kernels


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _repair_kernel(moves, ok_up, ok_right):  # pragma: no cover - compiled
    """Make every row of ``moves`` feasible in place (rows must start at a good node).

    ``ok_up[j, i]`` / ``ok_right[j, i]``: the move from node ``(i, j)`` is open and lands
    on a node from which the goal is reachable.  A blocked move is postponed: the next
    move of the other kind is rotated to the current position.
    """
    rows, length = moves.shape
    for r in range(rows):
        a = 0
        b = 0
        for t in range(length):
            mv = moves[r, t]
            good = ok_up[b, a] if mv == 0 else ok_right[b, a]
            if not good:
                q = t + 1
                while q < length - 1 and moves[r, q] == mv:  # the other move is open: one remains
                    q += 1
                for s in range(q, t, -1):
                    moves[r, s] = moves[r, s - 1]
                mv = 1 - mv
                moves[r, t] = mv
            if mv == 0:
                b += 1
            else:
                a += 1


# --------------------------------------------------------------------------- helpers


class _Problem:
    """Per-lattice precomputation: feasibility checker and repair tables."""

    def __init__(self, lattice: Lattice):
        m, n = lattice.m, lattice.n
        self.m, self.n, self.length = m, n, m + n
        self.check = FeasibilityChecker(lattice)
        reach = max_vertices_table(lattice)[:, :, 0] >= 0  # goal reachable from (i, j)
        self.solvable = bool(reach[0, 0])
        self.ok_up = np.zeros((n + 1, m + 1), np.bool_)
        self.ok_up[:n, :] = ~lattice.blocked_up & reach[1:, :]
        self.ok_right = np.zeros((n + 1, m + 1), np.bool_)
        self.ok_right[:, :m] = ~lattice.blocked_right & reach[:, 1:]

    def repair(self, moves: np.ndarray) -> np.ndarray:
        """Feasible version of every row (in place on a contiguous copy; returns it)."""
        out = np.ascontiguousarray(moves, dtype=MOVES_DTYPE).copy()
        if out.shape[0]:
            _repair_kernel(out, self.ok_up, self.ok_right)
        return out

    # code conversions, (R, L) moves <-> (R, n) Rights-before-each-Up
    def rights_before_ups(self, moves: np.ndarray) -> np.ndarray:
        rows = moves.shape[0]
        ups = np.nonzero(moves == 0)[1].reshape(rows, self.n)
        return ups - np.arange(self.n)

    def moves_of(self, r: np.ndarray) -> np.ndarray:
        rows = r.shape[0]
        moves = np.ones((rows, self.length), MOVES_DTYPE)
        moves[np.arange(rows)[:, None], r + np.arange(self.n)] = 0
        return moves


def _engine(moves: np.ndarray) -> tuple[int, ...]:
    ups = np.flatnonzero(moves == 0)
    return tuple(int(v) for v in np.diff(ups, prepend=-1))


class _Evaluator:
    """Memoised fitness, one entry per distinct chromosome."""

    def __init__(self, fitness):
        if not callable(fitness):
            raise InputError(f"fitness: expected a callable moves -> float, found {fitness!r}")
        self.fitness = fitness
        self.batch = getattr(fitness, "batch", None)
        self.cache: dict[bytes, float] = {}
        self.evaluations = 0

    def _value(self, v) -> float:
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise InputError(f"fitness: expected a float (inf for unusable paths), found "
                             f"{v!r}") from None
        if math.isnan(f):
            raise InputError("fitness: expected a float (inf for unusable paths), found nan")
        return f

    def __call__(self, moves: np.ndarray, usable: np.ndarray) -> np.ndarray:
        out = np.full(moves.shape[0], np.inf)
        keys = [row.tobytes() for row in moves]
        todo: dict[bytes, int] = {}
        for r, key in enumerate(keys):
            if usable[r] and key not in self.cache and key not in todo:
                todo[key] = r
        if todo:
            rows = list(todo.values())
            values: Sequence[object] | np.ndarray
            if self.batch is not None:
                values = np.asarray(self.batch(moves[rows]), dtype=float).reshape(-1)
                if values.shape[0] != len(rows):
                    raise InputError(f"fitness.batch: expected {len(rows)} values, found "
                                     f"{values.shape[0]}")
            else:
                values = [self.fitness(_read_only(moves[r])) for r in rows]
            for key, v in zip(todo, values, strict=True):
                self.cache[key] = self._value(v)
            self.evaluations += len(rows)
        for r, key in enumerate(keys):
            if usable[r]:
                out[r] = self.cache[key]
        return out


def _read_only(row: np.ndarray) -> np.ndarray:
    out = row.copy()
    out.setflags(write=False)
    return out


def _initial_moves(problem: _Problem, initial, name: str = "initial") -> np.ndarray:
    if initial is None:
        return np.zeros((0, problem.length), MOVES_DTYPE)
    if isinstance(initial, (str, bytes)) or not isinstance(initial, Iterable):
        raise InputError(f"{name}: expected an iterable of engines, found {initial!r}")
    rows = []
    for k, engine in enumerate(initial):
        e = check_engine(engine, problem.m)
        if len(e) != problem.n:
            raise InputError(f"{name}: expected engines of length n = {problem.n}, found "
                             f"{len(e)} at position {k}")
        moves = np.ones(problem.length, MOVES_DTYPE)
        if problem.n:
            moves[np.cumsum(e) - 1] = 0
        rows.append(moves)
    if not rows:
        return np.zeros((0, problem.length), MOVES_DTYPE)
    return np.stack(rows)


def _random_moves(problem: _Problem, rng: np.random.Generator, count: int) -> np.ndarray:
    """``count`` uniformly random paths (Up positions = a random ``n``-subset)."""
    keys = rng.random((count, problem.length))
    ups = np.sort(np.argsort(keys, axis=1)[:, : problem.n], axis=1)
    moves = np.ones((count, problem.length), MOVES_DTYPE)
    moves[np.arange(count)[:, None], ups] = 0
    return moves


def _crossover(problem: _Problem, rng, r1: np.ndarray, r2: np.ndarray,
               rate: float) -> np.ndarray:
    """One-point crossover of Rights-before-Up codes, repaired to non-decreasing."""
    child = r1.copy()
    rows, n = r1.shape
    if n < 2 or rows == 0:
        return child
    do = rng.random(rows) < rate
    cut = rng.integers(1, n, size=rows)
    forward = rng.random(rows) < 0.5
    take2 = do[:, None] & (np.arange(n)[None, :] >= cut[:, None])
    child = np.where(take2, r2, r1)
    fwd = np.maximum.accumulate(child, axis=1)
    bwd = np.minimum.accumulate(child[:, ::-1], axis=1)[:, ::-1]
    return np.where(forward[:, None], fwd, bwd)


def _mutate(rng, moves: np.ndarray, rate: float) -> np.ndarray:
    """With probability ``rate`` per row, swap one adjacent differing (U, R) pair."""
    rows, length = moves.shape
    if length < 2 or rows == 0:
        return moves
    do = rng.random(rows) < rate
    keys = rng.random((rows, length - 1))
    diff = moves[:, 1:] != moves[:, :-1]
    keys = np.where(diff, keys, -1.0)
    t = np.argmax(keys, axis=1)
    sel = np.flatnonzero(do & diff.any(axis=1))
    if sel.size:
        ts = t[sel]
        a = moves[sel, ts].copy()
        moves[sel, ts] = moves[sel, ts + 1]
        moves[sel, ts + 1] = a
    return moves


def _diversify(rng, kept: np.ndarray, children: np.ndarray, rounds: int = 3) -> np.ndarray:
    """Give children that duplicate an elite or an earlier child one more mutation.

    Clones add no information (fitness is memoised) and drive premature convergence;
    up to ``rounds`` extra swaps are tried per clone (a clone may remain).
    """
    for _ in range(rounds):
        both = np.concatenate((kept, children))
        _, first = np.unique(both, axis=0, return_index=True)
        dup = np.ones(both.shape[0], np.bool_)
        dup[first] = False
        dup = dup[kept.shape[0]:]
        if not dup.any():
            break
        children[dup] = _mutate(rng, children[dup], 1.0)
    return children


# --------------------------------------------------------------------------- evolve


def evolve(lattice: Lattice, fitness: Fitness, options: GeneticOptions | None = None,
           initial=None) -> GeneticResult:
    """Minimise ``fitness`` over the feasible paths of ``lattice`` with a genetic algorithm.

    ``fitness(moves)`` receives a read-only ``(m + n,)`` uint8 move array (0 = Up,
    1 = Right) and returns a float to **minimise** (``inf`` for an unusable path); it
    must be deterministic (values are memoised per chromosome).  ``initial``: optional
    engines ``[i_n ... i_1]`` seeding the population (validated; infeasible ones are
    repaired or penalised like offspring); the rest is drawn uniformly at random.

    Returns a :class:`GeneticResult`; a lattice without a feasible path gives status
    :data:`STATUS_NO_PATH` and ``best_engine is None`` (misuse raises
    :class:`~prfplan.errors.InputError`).
    """
    lattice = check_lattice(lattice)
    options = GeneticOptions() if options is None else options
    if not isinstance(options, GeneticOptions):
        raise InputError(f"options: expected a GeneticOptions, found {type(options).__name__}")
    evaluate = _Evaluator(fitness)
    problem = _Problem(lattice)
    seeds = _initial_moves(problem, initial)
    if not problem.solvable:
        return GeneticResult(STATUS_NO_PATH, None, None, math.inf, (), 0, 0)
    rng = np.random.default_rng(options.seed)
    repair = options.infeasible == "repair"

    def settle(moves: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ok = problem.check(moves)
        if repair and not ok.all():
            bad = ~ok
            moves[bad] = problem.repair(moves[bad])
            ok = np.ones(moves.shape[0], np.bool_)
        return moves, evaluate(moves, ok)

    P = options.population
    pop = np.concatenate((seeds[:P], _random_moves(problem, rng, max(0, P - len(seeds)))))
    pop, fit = settle(pop)

    best_i = int(np.argmin(fit))
    best_f, best_moves = float(fit[best_i]), pop[best_i].copy()
    history = [best_f]
    stale = 0
    gens = 0
    stopped = False
    single = problem.m == 0 or problem.n == 0  # one path only: nothing to evolve
    n_child = P - options.elite
    while not single and gens < options.generations:
        if options.patience is not None and stale >= options.patience:
            stopped = True
            break
        gens += 1
        order = np.argsort(fit, kind="stable")
        elite = order[: options.elite]
        contest = rng.integers(0, P, size=(n_child, 2, options.tournament))
        parents = np.take_along_axis(contest, np.argmin(fit[contest], axis=2)[..., None],
                                     axis=2)[..., 0]
        r = problem.rights_before_ups(pop)
        child_r = _crossover(problem, rng, r[parents[:, 0]], r[parents[:, 1]],
                             options.crossover_rate)
        children = _mutate(rng, problem.moves_of(child_r), options.mutation_rate)
        children = _diversify(rng, pop[elite], children)
        children, child_fit = settle(children)
        pop = np.concatenate((pop[elite], children))
        fit = np.concatenate((fit[elite], child_fit))
        i = int(np.argmin(fit))
        if fit[i] < best_f:
            best_f, best_moves = float(fit[i]), pop[i].copy()
            stale = 0
        else:
            stale += 1
        history.append(best_f)

    if not math.isfinite(best_f):
        return GeneticResult(STATUS_NOT_FOUND, None, None, math.inf, tuple(history),
                             evaluate.evaluations, gens, stopped)
    best_moves.setflags(write=False)
    return GeneticResult(STATUS_OK, _engine(best_moves), best_moves, best_f, tuple(history),
                         evaluate.evaluations, gens, stopped)


# --------------------------------------------------------------------------- fitness


class _VertexFitness:
    """``-vertices(moves)`` (direction changes), with a vectorised ``batch``."""

    def __call__(self, moves) -> float:
        a = as_moves(moves)
        return -float(np.count_nonzero(a[1:] != a[:-1]))

    def batch(self, moves2d: np.ndarray) -> np.ndarray:
        return -vertex_counts_unchecked(np.ascontiguousarray(moves2d, MOVES_DTYPE)).astype(
            float)

    def __repr__(self) -> str:
        return "vertex_fitness"


vertex_fitness = _VertexFitness()
"""Fitness ``-vertices``: minimising it maximises the paper's vertex count (V-PRF).

The exact optimum is :func:`prfplan.engine.dp.max_vertices` (negated), so this fitness
checks the GA against the DP.  Feasibility is the GA's job (repair / penalty), not this
function's."""


def bezier_length_fitness(node_xy: Callable[[np.ndarray], np.ndarray] | None = None, *,
                          cell: float = 1.0, origin=(0.0, 0.0),
                          rtol: float = 1e-12) -> Fitness:
    """Fitness: arc length (m) of the single Bezier curve over the path's nodes.

    The control points are the world positions of the ``m + n + 1`` nodes of the path:
    ``node_xy(nodes)`` maps local nodes ``(K, 2)`` int64 of ``(a, b)`` to ``(K, 2)`` float
    ``(x, y)`` (e.g. a grid's ``node_xy`` composed with the planning frame); without it
    node ``(a, b)`` is at ``origin + cell * (a, b)``.  ``rtol`` is passed to
    :meth:`prfplan.curve.bezier.BezierCurve.arc_length`.  The length depends on every
    control point, so it does not decompose over edges: the DP cannot minimise it, the GA
    (or enumeration on small grids) can.
    """
    if node_xy is None:
        c = float(cell) if _is_real(cell) else math.nan
        require(math.isfinite(c) and c > 0, "cell", "a finite number > 0 (m)", cell)
        o = np.asarray(origin, dtype=float).reshape(-1)
        require(o.shape == (2,) and bool(np.all(np.isfinite(o))), "origin",
                "two finite numbers (m)", origin)

        def node_xy(nodes):
            return o + c * nodes
    elif not callable(node_xy):
        raise InputError(f"node_xy: expected a callable nodes (K, 2) -> points (K, 2), found "
                         f"{node_xy!r}")
    require(_is_real(rtol) and rtol > 0, "rtol", "a positive tolerance", rtol)

    def fitness(moves) -> float:
        xy = np.asarray(node_xy(moves_to_nodes(moves)), dtype=float)
        return BezierCurve(xy).arc_length(rtol=float(rtol))

    fitness.__name__ = fitness.__qualname__ = "bezier_length_fitness"
    return fitness
