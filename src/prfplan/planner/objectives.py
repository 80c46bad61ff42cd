"""Objectives: which feasible path the planner returns, through one registry.

Every objective starts from the paper's sorted optimum-paths vector (most vertices first,
ties by PRF index) and either *restricts* the lattice before the search or *re-ranks* the
first candidates of the vector by a score computed on their certified Bezier curves.

========= ================================================================ ==================
name      optimises                                                        ties broken by
========= ================================================================ ==================
vertices  most vertices (turns): the paper's V-PRF criterion (default)      PRF index, ascending
clearance largest minimum node clearance (m) along the path (bottleneck     vertices, then
          DP over a distance field), then the vertex criterion on the       PRF index
          nodes that keep it
length    shortest certified single Bezier curve among the first            sorted-vector
          ``max_candidates`` paths of the vector                           position
time      minimum traversal time (s) of the certified single curve under    sorted-vector
          the robot's wheel speed / acceleration limits                     position
genetic   shortest certified single Bezier curve over the WHOLE feasible   then the sorted
          set, searched by a genetic algorithm over PRF engines (the        vector as usual
          paper's future work); the GA's best is tried first
========= ================================================================ ==================
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import islice

import numpy as np

from prfplan.curve.bcprf import certify_piece, sample_pieces
from prfplan.curve.bezier import BezierCurve
from prfplan.engine import dp, moves_to_nodes
from prfplan.engine.bottleneck import max_bottleneck
from prfplan.errors import InputError
from prfplan.grid.frames import Frame
from prfplan.grid.inflate import square_distance
from prfplan.grid.lattice import Lattice
from prfplan.planner.defaults import default_tolerance
from prfplan.planner.genetic import GeneticOptions, evolve
from prfplan.planner.world import PlanningWorld
from prfplan.robot.model import as_drive
from prfplan.trajectory.profile import traversal_time

#: restrict(world, frame, lattice) -> lattice
Restriction = Callable[[PlanningWorld, Frame, Lattice], Lattice]
#: score(curve pieces, world) -> float, lower is better
Score = Callable[[Sequence[BezierCurve], PlanningWorld], float]
#: propose(world, frame, lattice) -> moves (0 Up / 1 Right) or None
Proposal = Callable[[PlanningWorld, Frame, Lattice], "np.ndarray | None"]


@dataclass(frozen=True)
class Objective:
    """A planning objective.

    ``restrict(world, frame, lattice) -> lattice`` may remove nodes before the search;
    ``score(curve_pieces, world) -> float`` (lower is better), when given, re-ranks the
    certified single-curve candidates among the first ``candidates`` of the vector;
    ``propose(world, frame, lattice) -> moves | None`` offers one path to try before the
    sorted vector.
    """

    name: str
    summary: str
    restrict: Restriction | None = None
    score: Score | None = None
    propose: Proposal | None = None


def node_clearance(world: PlanningWorld) -> np.ndarray:
    """Exact clearance (m) of every grid node to the nearest known obstacle, ``[j, i]``."""
    grid = world.grid
    if world.occupancy_only:
        return square_distance(grid.occupied, grid.cell)
    jj, ii = np.mgrid[0 : grid.n + 1, 0 : grid.m + 1]
    points = grid.node_xy(np.column_stack((ii.ravel(), jj.ravel())))
    clearance = world.checker.clearance(points)
    return np.asarray(clearance, float).reshape(grid.n + 1, grid.m + 1)


def _restrict_to_bottleneck(world: PlanningWorld, frame: Frame, lattice: Lattice) -> Lattice:
    field = frame.local_field(node_clearance(world))
    best = max_bottleneck(lattice, field)
    if not np.isfinite(best):
        return lattice
    keep = field >= best
    return Lattice(lattice.m, lattice.n, lattice.fault | ~keep, lattice.blocked_right,
                   lattice.blocked_up)


def _curve_length(pieces: Sequence[BezierCurve], world: PlanningWorld) -> float:
    return float(sum(p.arc_length() for p in pieces))


def _traversal_time(pieces: Sequence[BezierCurve], world: PlanningWorld) -> float:
    points = sample_pieces(pieces, world.grid.cell / 8.0)
    return float(traversal_time(points, as_drive(world.robot)))  # None: the default robot


def _genetic_proposal(world: PlanningWorld, frame: Frame,
                      lattice: Lattice) -> np.ndarray | None:
    """The GA's shortest certified single Bezier curve over the leg's lattice (or None)."""
    tolerance = default_tolerance(world.grid.cell)

    def fitness(moves: np.ndarray) -> float:
        control = world.grid.node_xy(frame.to_grid(moves_to_nodes(moves)))
        curve = BezierCurve(control)
        ok, _clearance, _points = certify_piece(curve, world.verdict, tolerance,
                                                reject=world.collides_at)
        return curve.arc_length(rtol=1e-9) if ok else math.inf

    # seeded with the head of the sorted vector, so the GA never does worse than the
    # `length` objective over those candidates
    seeds = [entry.engine for entry in islice(dp.iter_sorted_paths(lattice), 8)]
    if not seeds:
        return None
    result = evolve(lattice, fitness, GeneticOptions(population=30, generations=40,
                                                     patience=10, seed=0), initial=seeds)
    return result.best_moves if result.ok else None


OBJECTIVES: dict[str, Objective] = {
    "vertices": Objective("vertices", "most vertices, ties by PRF index (the paper)"),
    "clearance": Objective("clearance", "largest minimum clearance, then most vertices",
                           restrict=_restrict_to_bottleneck),
    "length": Objective("length", "shortest certified single curve among the candidates",
                        score=_curve_length),
    "time": Objective("time", "minimum traversal time among the candidates",
                      score=_traversal_time),
    "genetic": Objective("genetic", "shortest certified single curve found by a genetic "
                         "algorithm over engines", propose=_genetic_proposal),
}


def get_objective(name: str) -> Objective:
    """The registered objective called ``name`` (InputError listing the known ones)."""
    try:
        return OBJECTIVES[name]
    except (KeyError, TypeError):
        raise InputError(f"objective: expected one of {sorted(OBJECTIVES)}, found {name!r}") \
            from None
