"""Candidate paths of one leg, best first: enumeration + V-PRF sort, DP, or multinomial DP."""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from prfplan.engine import (
    check_enumeration_limit,
    dp,
    engine_to_moves,
)
from prfplan.engine.codes import engine_of_valid_moves
from prfplan.engine.count import path_count_at_most
from prfplan.engine.multinomial import best_multinomial_path, feasible_multinomial_count
from prfplan.engine.rank import rank_of_valid_moves
from prfplan.grid.diagonal import blocked_frame_diagonals
from prfplan.grid.frames import Frame
from prfplan.grid.lattice import Lattice
from prfplan.planner.defaults import ENUMERATION_THRESHOLD, EXACT_COUNT_MAX_NODES
from prfplan.planner.feasible import MAX_RANKED_PATHS, feasible_vector, unrank_valid_moves
from prfplan.planner.objectives import get_objective
from prfplan.planner.options import PlanOptions
from prfplan.planner.world import PlanningWorld
from prfplan.ranking import sorted_paths

#: Sorted-vector entries converted to Python ints together (few legs try more).
_CHUNK = 8
#: :func:`enumerated_search` of a lattice of more paths than this (feasible or not) walks
#: the sorted vector lazily by DP (:func:`_lazy_enumerated_search`) instead of building it.
WALKED_PATHS = 4096


@dataclass(frozen=True)
class Candidate:
    """One lattice path in the canonical frame: moves (0 Up / 1 Right), vertices, 0-based rank."""

    moves: np.ndarray
    vertices: int
    rank: int | None  # None until computed (DP candidates compute it for the chosen path)
    engine: tuple[int, ...]


@dataclass(frozen=True)
class SearchResult:
    """Candidates of one lattice, best first, plus how they were found.

    ``method``: ``enumerate``, ``dp`` or ``dp-multinomial``; ``feasible_paths``: the exact
    count (``None`` when not counted); ``seconds``: time of the search itself (s).
    """

    method: str
    candidates: Iterator[Candidate]
    feasible_paths: int | None
    feasible_paths_log10: float | None
    seconds: float


def with_rank(candidate: Candidate) -> Candidate:
    """``candidate`` with its 0-based PRF rank computed (DP candidates come without)."""
    if candidate.rank is not None:
        return candidate
    return Candidate(candidate.moves, candidate.vertices, rank_of_valid_moves(candidate.moves),
                     candidate.engine)


def _exact_count_wanted(lattice: Lattice, options: PlanOptions) -> bool:
    nodes = (lattice.m + 1) * (lattice.n + 1)
    return options.count_paths is True or (
        options.count_paths == "auto" and nodes <= EXACT_COUNT_MAX_NODES)


def enumerated_search(lattice: Lattice, options: PlanOptions) -> SearchResult:
    """The paper's method: every feasible path, sorted by V-PRF (vertices, then index).

    The feasible paths are walked depth-first in PRF order (:mod:`prfplan.planner.
    feasible`, the vector of :func:`prfplan.ranking.sorted_paths` without scanning the
    infeasible paths); a candidate's moves are rebuilt from its rank when it is tried.
    A lattice of more than :data:`WALKED_PATHS` paths takes the same vector lazily
    (:func:`_lazy_enumerated_search`)."""
    t0 = time.perf_counter()
    limit = options.max_paths if options.max_paths is not None else ENUMERATION_THRESHOLD
    total = check_enumeration_limit(lattice.m, lattice.n, limit)  # C(m + n, n)
    if total > MAX_RANKED_PATHS:  # pragma: no cover - 2**62 paths
        return _scanned_search(lattice, limit, t0)
    if total > WALKED_PATHS:
        return _lazy_enumerated_search(lattice, t0)
    vector = feasible_vector(lattice)
    count = len(vector)

    def generate() -> Iterator[Candidate]:  # moves built only for the paths tried
        m, n = vector.m, vector.n
        head = vector.head_moves.shape[0]  # unranked by feasible_vector already
        ranks = vector.ranks[:head].tolist()
        vertices = vector.vertices[:head].tolist()
        engines = vector.head_engines.tolist()
        for k in range(head):
            yield Candidate(vector.head_moves[k], vertices[k], ranks[k], tuple(engines[k]))
        for first in range(head, count, _CHUNK):  # Python ints of a few entries at a time
            ranks = vector.ranks[first:first + _CHUNK].tolist()
            vertices = vector.vertices[first:first + _CHUNK].tolist()
            for rank, vertex_count in zip(ranks, vertices, strict=True):
                moves, engine = unrank_valid_moves(rank, m, n)
                yield Candidate(moves, vertex_count, rank, engine)

    seconds = time.perf_counter() - t0
    log10 = math.log10(count) if count else None  # an exact int, beyond float64 too
    return SearchResult("enumerate", generate(), count, log10, seconds)


def _lazy_enumerated_search(lattice: Lattice, t0: float) -> SearchResult:
    """:func:`enumerated_search` of a lattice of many paths: the same candidates (moves,
    vertices, rank, engine) in the same order, from :func:`prfplan.engine.dp.
    iter_sorted_paths` (exactly the sorted vector's order, lazily: most of a big vector
    is never tried), and the vector's length from :func:`prfplan.engine.dp.
    feasible_path_count` (the same exact count)."""
    iterator = dp.iter_sorted_paths(lattice)
    first = next(iterator, None)
    count = dp.feasible_path_count(lattice) if first is not None else 0

    def generate() -> Iterator[Candidate]:
        if first is None:
            return
        for entry in itertools.chain((first,), iterator):
            moves = entry.moves
            yield Candidate(moves, int(entry.vertices), rank_of_valid_moves(moves),
                            engine_of_valid_moves(moves))

    seconds = time.perf_counter() - t0
    log10 = math.log10(count) if count else None  # an exact int, beyond float64 too
    return SearchResult("enumerate", generate(), count, log10, seconds)


def _scanned_search(lattice: Lattice, limit: int | None, t0: float) -> SearchResult:
    """:func:`enumerated_search` by :func:`prfplan.ranking.sorted_paths` (every path
    scanned), for lattices whose ranks do not fit an int64."""
    vector = sorted_paths(lattice, max_paths=limit)
    count = len(vector)

    def generate() -> Iterator[Candidate]:
        for k in range(count):
            engine = vector.engine(k)
            yield Candidate(engine_to_moves(engine, lattice.m), int(vector.vertices[k]),
                            int(vector.ranks[k]), engine)

    seconds = time.perf_counter() - t0
    return SearchResult("enumerate", generate(), count, math.log10(count) if count else None,
                        seconds)


def dp_search(lattice: Lattice, options: PlanOptions, log10: bool = True) -> SearchResult:
    """The same order as :func:`enumerated_search` by dynamic programming (lazily);
    ``log10`` False: no ``feasible_paths_log10`` (a plan of several searches reports
    none), which saves its log-space count."""
    t0 = time.perf_counter()
    iterator = dp.iter_sorted_paths(lattice)
    first = next(iterator, None)
    seconds = time.perf_counter() - t0
    exact = _exact_count_wanted(lattice, options)
    count = dp.feasible_path_count(lattice) if exact else None
    count_log10 = None
    if log10 and first is not None and (exact or options.count_paths is True):
        count_log10 = dp.log10_feasible_path_count(lattice)

    def generate() -> Iterator[Candidate]:
        if first is None:
            return
        yield _dp_candidate(first)
        for entry in iterator:
            yield _dp_candidate(entry)

    return SearchResult("dp", generate(), count, count_log10, seconds)


def _dp_candidate(entry: dp.SortedEntry) -> Candidate:
    return Candidate(entry.moves, int(entry.vertices), None,
                     engine_of_valid_moves(entry.moves))


def search_lattice(lattice: Lattice, options: PlanOptions, log10: bool = True) -> SearchResult:
    """Binomial candidates of ``lattice``: enumerated when small (or asked), else DP
    (``log10``: see :func:`dp_search`)."""
    method = options.method
    if method == "auto":
        small = path_count_at_most(lattice.m, lattice.n, ENUMERATION_THRESHOLD)
        method = "enumerate" if small else "dp"
    if method == "enumerate":
        return enumerated_search(lattice, options)
    return dp_search(lattice, options, log10)


def local_blocked_diagonals(world: PlanningWorld, frame: Frame,
                            lattice: Lattice) -> np.ndarray:
    """``(n, m)`` bool blocked local diagonals of ``frame`` by the world's checker
    (:func:`prfplan.grid.diagonal.blocked_frame_diagonals`)."""
    checker = world.checker
    return blocked_frame_diagonals(world.grid, frame, lattice,
                                   lambda pts: checker.segment_distances(pts)[0],
                                   world.required, checker.meets_interior)


def multinomial_search(world: PlanningWorld, frame: Frame, lattice: Lattice,
                       options: PlanOptions) -> SearchResult:
    """The single best Up/Right/Diagonal path (exact DP; no sorted vector)."""
    t0 = time.perf_counter()
    diagonals = local_blocked_diagonals(world, frame, lattice)
    best = best_multinomial_path(lattice, diagonals, with_rank=True)
    seconds = time.perf_counter() - t0
    exact = _exact_count_wanted(lattice, options)
    count = feasible_multinomial_count(lattice, diagonals) if exact else None
    chosen = [] if best is None else [Candidate(best.moves, best.vertices, best.rank, ())]
    log10 = math.log10(count) if count else None  # an exact int, beyond float64 too
    return SearchResult("dp-multinomial", iter(chosen), count, log10, seconds)


def leg_search(world: PlanningWorld, frame: Frame, options: PlanOptions,
               log10: bool = True) -> SearchResult:
    """The candidates of one monotone leg (``frame``'s box), after the objective's
    restriction of the lattice (``log10``: see :func:`dp_search`)."""
    objective = get_objective(options.objective)
    lattice = frame.lattice(world.grid)
    if objective.restrict is not None:
        lattice = objective.restrict(world, frame, lattice)
    if options.moves == "multinomial":
        return multinomial_search(world, frame, lattice, options)
    return search_lattice(lattice, options, log10)
