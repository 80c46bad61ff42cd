"""One pair of route points: the first certified candidate of the sorted vector (or the
best-scored one), else the best candidate split; a route of legs when no monotone path
exists."""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np

from prfplan.curve.bcprf import CurveFit
from prfplan.engine import moves_to_engine
from prfplan.grid.frames import Frame, frame_for
from prfplan.grid.lattice import Grid
from prfplan.planner.curves import control_points, end_points, fit_control
from prfplan.planner.objectives import get_objective
from prfplan.planner.optimal import optimal_legs
from prfplan.planner.options import PlanOptions
from prfplan.planner.result import Leg, PairResult, PlanStatus
from prfplan.planner.route import Node, plan_leg_list, plan_route
from prfplan.planner.search import Candidate, SearchResult, leg_search, with_rank
from prfplan.planner.world import PlanningWorld
from prfplan.ranking import vertex_count


@dataclass(frozen=True)
class Choice:
    """The candidate chosen for a leg and its fit (both ``None`` when the search found no
    path), and how many candidates were fitted."""

    candidate: Candidate | None
    fit: CurveFit | None
    tried: int
    control: np.ndarray | None = None  # world xy (K, 2) of the candidate's nodes


def _candidates(world: PlanningWorld, frame: Frame, search: SearchResult,
                options: PlanOptions) -> Iterator[Candidate]:
    """The search's candidates, after the objective's proposal (if any)."""
    objective = get_objective(options.objective)
    if objective.propose is None or options.moves != "binomial":  # engines are binomial
        return search.candidates
    proposed = objective.propose(world, frame, frame.lattice(world.grid))
    if proposed is None:
        return search.candidates
    first = Candidate(np.asarray(proposed, np.uint8), vertex_count(proposed), None,
                      moves_to_engine(proposed))
    return itertools.chain([first], search.candidates)


def choose(world: PlanningWorld, frame: Frame, search: SearchResult, options: PlanOptions,
           tolerance: float, spacing: float) -> Choice:
    """First certified candidate (or best-scored one), else the best candidate split.

    At most ``options.candidate_limit(search.method)`` candidates are fitted unsplit.
    """
    score = get_objective(options.objective).score
    limit = options.candidate_limit(search.method)
    first: tuple[Candidate, np.ndarray] | None = None
    certified: list[tuple[Candidate, CurveFit, np.ndarray]] = []
    tried = 0
    for candidate in _candidates(world, frame, search, options):
        tried += 1
        control = control_points(world, frame, candidate.moves)
        fit = fit_control(world, control, options, tolerance, spacing, split=False)
        first = first or (candidate, control)
        if fit.ok:
            certified.append((candidate, fit, control))
            if score is None:
                break
        if tried >= limit:
            break
    if first is None:
        return Choice(None, None, tried)
    if certified:
        best = 0
        if score is not None:
            scores = [score(fit.pieces, world) for _c, fit, _p in certified]
            best = int(np.argmin(scores))  # argmin keeps the first tie
        candidate, fit, control = certified[best]
        return Choice(candidate, fit, tried, control)
    candidate, control = first
    fit = fit_control(world, control, options, tolerance, spacing, split=True)
    return Choice(candidate, fit, tried, control)


def plan_pair(world: PlanningWorld, start_node: Node, goal_node: Node, options: PlanOptions,
              tolerance: float, spacing: float) -> PairResult:
    """Plan between two grid nodes: one monotone leg (OB-PRF -> V-PRF -> BC-PRF) or, when
    no monotone path exists, several legs along a route, joined with G1 continuity.

    With ``options.legs == "optimal"`` the legs follow the exact Euclidean optimum
    (:mod:`prfplan.planner.optimal`) when it can be used, else the above."""
    fault = world.grid.fault
    if fault[start_node[1], start_node[0]]:
        return PairResult(PlanStatus.INVALID_START)
    if fault[goal_node[1], goal_node[0]]:
        return PairResult(PlanStatus.INVALID_GOAL)
    if start_node == goal_node:
        start_xy = world.node_point(start_node)
        leg = Leg(start_xy, start_xy, frame_for(start_node, goal_node).pair, (), 0,
                  np.array([start_xy]), ())
        return PairResult(PlanStatus.OK, (leg,))
    if options.legs == "optimal":
        result = _plan_optimal(world, start_node, goal_node, options, tolerance, spacing)
        if result is not None:
            return result
    return _plan_direct(world, start_node, goal_node, options, tolerance, spacing,
                        options.route)


def _plan_optimal(world: PlanningWorld, start_node: Node, goal_node: Node,
                  options: PlanOptions, tolerance: float, spacing: float) -> PairResult | None:
    """The pair planned along the exact optimum, ``None`` when that is not possible."""
    t0 = time.perf_counter()
    cut = optimal_legs(world.grid, start_node, goal_node)
    seconds = time.perf_counter() - t0
    if cut is None:
        return None
    worlds = [_with_grid(world, grid) for _a, _b, grid in cut]
    if len(cut) == 1:  # one monotone leg in its corridor: the sorted vector's best curve
        result = _plan_direct(worlds[0], start_node, goal_node, options, tolerance, spacing,
                              False)
        if result.status != PlanStatus.OK:
            return None
        return replace(result, extra_seconds=result.extra_seconds + seconds,
                       legs_from="optimal")
    result = plan_leg_list(world, [(a, b) for a, b, _g in cut], options, tolerance,
                           spacing, 0, seconds, worlds, "optimal")
    return result if result.status == PlanStatus.OK else None


def _with_grid(world: PlanningWorld, grid: Grid) -> PlanningWorld:
    """``dataclasses.replace(world, grid=grid)`` (``world`` itself for its own grid): a
    field copy, as ``PlanningWorld`` checks and derives nothing from its fields."""
    if grid is world.grid:
        return world
    copy = object.__new__(PlanningWorld)
    copy.__dict__.update(world.__dict__)
    copy.__dict__["grid"] = grid
    return copy


def _plan_direct(world: PlanningWorld, start_node: Node, goal_node: Node, options: PlanOptions,
                 tolerance: float, spacing: float, route: bool) -> PairResult:
    """One monotone leg in the pair's box of ``world.grid``; when the box has no monotone
    path, the Manhattan route legs (``route`` True) or ``no_path``."""
    frame = frame_for(start_node, goal_node)
    search = leg_search(world, frame, options)
    choice = choose(world, frame, search, options, tolerance, spacing)
    candidate, fit, tried = choice.candidate, choice.fit, choice.tried
    if candidate is None or fit is None:
        if not route:
            return PairResult(PlanStatus.NO_PATH, (), (), (search,), (), tried)
        return plan_route(world, start_node, goal_node, options, tolerance, spacing, search,
                          tried)
    if not fit.ok:
        return PairResult(PlanStatus.NO_PATH, (), (fit,), (search,), (candidate,), tried)
    candidate = with_rank(candidate)
    nodes = choice.control if choice.control is not None else control_points(
        world, frame, candidate.moves)
    leg = Leg(*end_points(nodes), frame.pair, candidate.engine, candidate.vertices, nodes,
              fit.pieces)
    return PairResult(PlanStatus.OK, (leg,), (fit,), (search,), (candidate,), tried)
