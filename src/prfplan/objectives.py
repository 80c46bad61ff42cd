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
========= ================================================================ ==================
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from prfplan.errors import InputError


@dataclass(frozen=True)
class Objective:
    """A planning objective.

    ``restrict(world, frame, lattice) -> lattice`` may remove nodes before the search;
    ``score(curve_pieces, world) -> float`` (lower is better), when given, re-ranks the
    certified single-curve candidates among the first ``candidates`` of the vector.
    """

    name: str
    summary: str
    restrict: Callable | None = None
    score: Callable | None = None


def node_clearance(world) -> np.ndarray:
    """Exact distance (m) from every grid node to the nearest known obstacle, ``[j, i]``."""
    grid = world.grid
    if world.occupancy_only:
        from prfplan.grid.inflate import square_distance

        return square_distance(grid.occupied, grid.cell)
    jj, ii = np.mgrid[0 : grid.n + 1, 0 : grid.m + 1]
    points = grid.node_xy(np.column_stack((ii.ravel(), jj.ravel())))
    distance = world.clearance.distance(points)
    return np.asarray(distance, float).reshape(grid.n + 1, grid.m + 1)


def _restrict_to_bottleneck(world, frame, lattice):
    from prfplan.engine.bottleneck import max_bottleneck
    from prfplan.grid.lattice import Lattice

    field = frame.local_field(node_clearance(world))
    best = max_bottleneck(lattice, field)
    if not np.isfinite(best):
        return lattice
    keep = field >= best
    return Lattice(lattice.m, lattice.n, lattice.fault | ~keep, lattice.blocked_right,
                   lattice.blocked_up)


def _curve_length(pieces, world) -> float:
    return float(sum(p.arc_length() for p in pieces))


def _traversal_time(pieces, world) -> float:
    from prfplan.curve.bcprf import sample_pieces
    from prfplan.sim.robot import DiffDrive
    from prfplan.trajectory.profile import traversal_time

    points = sample_pieces(pieces, world.grid.cell / 8.0)
    return float(traversal_time(points, DiffDrive.from_robot(world.robot)))


OBJECTIVES: dict[str, Objective] = {
    "vertices": Objective("vertices", "most vertices, ties by PRF index (the paper)"),
    "clearance": Objective("clearance", "largest minimum clearance, then most vertices",
                           restrict=_restrict_to_bottleneck),
    "length": Objective("length", "shortest certified single curve among the candidates",
                        score=_curve_length),
    "time": Objective("time", "minimum traversal time among the candidates",
                      score=_traversal_time),
}


def get_objective(name: str) -> Objective:
    """The registered objective called ``name`` (InputError listing the known ones)."""
    try:
        return OBJECTIVES[name]
    except (KeyError, TypeError):
        raise InputError(f"objective: expected one of {sorted(OBJECTIVES)}, found {name!r}") \
            from None
