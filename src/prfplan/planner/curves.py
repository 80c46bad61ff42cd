"""From a chosen lattice path to a certified curve: control points and the curve fit."""

from __future__ import annotations

import numpy as np

from prfplan.curve.bcprf import CurveFit, fit_curve
from prfplan.curve.bspline import fit_bspline
from prfplan.curve.fused import fit_curve_occupancy
from prfplan.curve.occupancy import OccupancyChecker
from prfplan.engine import moves_to_nodes
from prfplan.engine.multinomial import multinomial_moves_to_nodes
from prfplan.grid.frames import Frame
from prfplan.planner.defaults import CHUNK_EDGES
from prfplan.planner.options import PlanOptions
from prfplan.planner.world import PlanningWorld


def control_points(world: PlanningWorld, frame: Frame, moves: np.ndarray) -> np.ndarray:
    """World xy (K, 2) of the nodes of local ``moves`` (0 Up, 1 Right, 2 Diagonal)."""
    if moves.size and int(moves.max()) == 2:  # a diagonal: multinomial moves
        nodes = multinomial_moves_to_nodes(moves)
    else:
        nodes = moves_to_nodes(moves)
    return world.grid.node_xy(frame.to_grid(nodes))


def fit_control(world: PlanningWorld, control: np.ndarray, options: PlanOptions,
                tolerance: float, spacing: float, split: bool) -> CurveFit:
    """The curve over ``control``: a B-spline when asked and certified, else BC-PRF.

    ``tolerance`` (m): chord bound of certification; ``spacing`` (m): sample spacing;
    ``split``: split a colliding curve (when ``options.split`` allows it too).
    """
    if options.curve == "bspline":
        fit = fit_bspline(control, world.verdict, tolerance, spacing, world.collides_at)
        if fit.ok or not split:
            return fit
    if type(world.checker) is OccupancyChecker:  # the same fit, certified in one call
        return fit_curve_occupancy(control, world.checker, world.required, tolerance,
                                   split=split and options.split, max_spacing=spacing,
                                   chunk_edges=CHUNK_EDGES if split else None)
    return fit_curve(control, world.verdict, tolerance, split=split and options.split,
                     max_spacing=spacing, chunk_edges=CHUNK_EDGES if split else None,
                     reject=world.collides_at)
