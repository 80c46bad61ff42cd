"""Multi-leg planning: when no monotone path joins two nodes, plan monotone legs along a
shortest route (:mod:`prfplan.grid.route`) and join their curves with G1 continuity."""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterable, Sequence

import numpy as np

from prfplan.curve.bcprf import CurveFit
from prfplan.grid.frames import Frame, frame_for
from prfplan.grid.route import plan_legs
from prfplan.planner.curves import control_points, end_points, fit_control
from prfplan.planner.options import PlanOptions
from prfplan.planner.result import Leg, PairResult, PlanStatus
from prfplan.planner.search import Candidate, SearchResult, leg_search, with_rank
from prfplan.planner.world import PlanningWorld

Node = tuple[int, int]
#: a grid move as ``(axis, sign)``: axis ``"x"``, ``"y"`` or ``"xy"`` (a diagonal)
Move = tuple[str, int]


def world_move(frame: Frame, move: int) -> Move:
    """A local move (0 Up / 1 Right / 2 Diagonal) as ``(axis, sign)`` in the grid."""
    if move == 2:
        return ("xy", frame.sx * 2 + frame.sy)
    return ("y", frame.sy) if move == 0 else ("x", frame.sx)


def junction_friendly(candidates: Iterable[Candidate], frame: Frame,
                      following: Frame | None, arrive: Move | None,
                      limit: int) -> Candidate | None:
    """The leg's path among the first ``limit`` of its sorted vector that turns no U at its
    junctions: it must not start straight back along the move that ended the previous leg,
    and should end along an axis the next leg keeps (a reversal inside the joining curve
    piece would be a cusp).  Falls back to the best path that meets the first rule, then to
    the best path."""
    flips = set()
    if following is not None:
        if following.sx != frame.sx:
            flips.add("x")
        if following.sy != frame.sy:
            flips.add("y")
    first = usable = None
    moves_of = (world_move(frame, 0), world_move(frame, 1), world_move(frame, 2))
    back = None if arrive is None else (arrive[0], -arrive[1])  # straight back
    for candidate in itertools.islice(candidates, limit):
        first = first or candidate
        moves = candidate.moves
        if moves_of[int(moves[0])] == back:
            continue
        usable = usable or candidate
        if moves_of[int(moves[-1])][0] not in flips:
            return candidate
    return usable or first


def _joined_controls(controls: list[np.ndarray]) -> list[np.ndarray]:
    """Each leg's control polygon, cut at the midpoints of the later legs' first edges.

    Both neighbours are tangent to that edge there, so the whole curve is G1 (SPEC
    section 1, BC-PRF)."""
    joins = [0.5 * (c[0:1] + c[1:2]) for c in controls[1:]]  # (1, 2) rows
    out = []
    for k, control in enumerate(controls):
        parts = [control] if k == 0 else [joins[k - 1], control[1:]]
        if k + 1 < len(controls):
            parts += [controls[k + 1][0:1], joins[k]]
        out.append(np.concatenate(parts) if len(parts) > 1 else control)
    return out


def plan_route(world: PlanningWorld, start_node: Node, goal_node: Node,
               options: PlanOptions, tolerance: float, spacing: float,
               direct: SearchResult, tried: int) -> PairResult:
    """Several monotone legs along a shortest route (``prfplan.grid.route``).

    ``direct`` is the (empty) search of the direct box; ``tried`` its candidates tried.
    """
    t_route = time.perf_counter()
    pairs = plan_legs(world.grid, start_node, goal_node)
    routing = time.perf_counter() - t_route
    if pairs is None:
        return PairResult(PlanStatus.NO_PATH, (), (), (direct,), (), tried)
    return plan_leg_list(world, pairs, options, tolerance, spacing, tried,
                         direct.seconds + routing)


def plan_leg_list(world: PlanningWorld, pairs: Sequence[tuple[Node, Node]],
                  options: PlanOptions, tolerance: float, spacing: float, tried: int = 0,
                  seconds: float = 0.0, leg_worlds: Sequence[PlanningWorld] | None = None,
                  legs_from: str = "manhattan") -> PairResult:
    """Plan the chained monotone legs ``pairs`` and join their curves with G1 continuity.

    Each leg's path is searched in ``leg_worlds[k]`` (default ``world``; e.g. ``world``
    with the nodes outside a corridor made faults) and its curve certified in ``world``;
    with several legs the searches count no ``feasible_paths_log10`` (the plan reports
    none for several searches).
    ``tried`` / ``seconds``: candidates tried and search seconds spent before (added to
    the result); ``legs_from`` is recorded in the result.
    """
    searches: list[SearchResult] = []
    chosen: list[Candidate] = []
    controls: list[np.ndarray] = []
    frames = [frame_for(a, b) for a, b in pairs]
    single = len(frames) == 1  # a plan of several searches reports no log10 count
    arrive: Move | None = None  # the move that ends the previous leg
    for k, frame in enumerate(frames):
        search = leg_search(world if leg_worlds is None else leg_worlds[k], frame, options,
                            log10=single)
        following = frames[k + 1] if k + 1 < len(frames) else None
        candidate = junction_friendly(search.candidates, frame, following, arrive,
                                      options.candidate_limit(search.method))
        if candidate is None:  # pragma: no cover - every leg has a monotone path
            return PairResult(PlanStatus.NO_PATH, (), (), tuple(searches), (), tried)
        arrive = world_move(frame, int(candidate.moves[-1]))
        searches.append(search)
        chosen.append(with_rank(candidate))
        controls.append(control_points(world, frame, candidate.moves))
    legs: list[Leg] = []
    fits: list[CurveFit] = []
    for k, points in enumerate(_joined_controls(controls)):
        fit = fit_control(world, points, options, tolerance, spacing, split=True)
        if not fit.ok:
            return PairResult(PlanStatus.NO_PATH, (), (fit,), tuple(searches), tuple(chosen),
                              tried)
        fits.append(fit)
        legs.append(Leg(*end_points(controls[k]), frames[k].pair, chosen[k].engine,
                        chosen[k].vertices, controls[k], fit.pieces))
    return PairResult(PlanStatus.OK, tuple(legs), tuple(fits), tuple(searches), tuple(chosen),
                      tried + len(pairs), seconds, legs_from)
