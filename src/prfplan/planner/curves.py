"""From a chosen lattice path to a certified curve: control points and the curve fit."""

from __future__ import annotations

import numpy as np

from prfplan.curve.bcprf import CurveFit, fit_curve
from prfplan.curve.bspline import fit_bspline
from prfplan.curve.fused import fit_curve_occupancy
from prfplan.curve.occupancy import OccupancyChecker
from prfplan.grid.frames import Frame
from prfplan.planner.defaults import CHUNK_EDGES
from prfplan.planner.options import PlanOptions
from prfplan.planner.world import PlanningWorld


def _step_table(sx: int, sy: int) -> np.ndarray:
    """Grid steps ``(3, 2)`` float64 of the local moves 0 Up, 1 Right, 2 Diagonal in a frame
    with signs ``sx``, ``sy`` (read-only, one per sign pair)."""
    table = np.array([[0, sy], [sx, 0], [sx, sy]], np.float64)
    table.setflags(write=False)
    return table


_STEPS = {(sx, sy): _step_table(sx, sy) for sx in (1, -1) for sy in (1, -1)}


def control_points(world: PlanningWorld, frame: Frame, moves: np.ndarray) -> np.ndarray:
    """World xy (K, 2) of the nodes of local ``moves`` (0 Up, 1 Right, 2 Diagonal).

    ``moves`` come from a search (valid, unchecked here): the grid nodes are the running
    sums of the moves' grid steps from ``frame.start`` (what ``prfplan.engine.
    moves_to_nodes`` / ``multinomial_moves_to_nodes`` and ``Frame.to_grid`` give), here
    summed in float64 (exact: small integers), then placed as ``Grid.node_xy`` places
    them: ``origin + node * cell``, the same floats."""
    moves = np.asarray(moves)
    nodes = np.empty((moves.size + 1, 2))
    nodes[0] = frame.start
    np.take(_STEPS[frame.sx, frame.sy], moves, axis=0, out=nodes[1:])
    np.cumsum(nodes, axis=0, out=nodes)
    grid = world.grid
    nodes *= grid.cell
    nodes += grid.origin
    return nodes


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
        # a smooth plan reads the pieces' shapes only when its smooth curve fails, and
        # then piece_metrics gives the same numbers: not computed here
        return fit_curve_occupancy(control, world.checker, world.required, tolerance,
                                   split=split and options.split, max_spacing=spacing,
                                   chunk_edges=CHUNK_EDGES if split else None,
                                   shapes=options.curve != "smooth")
    return fit_curve(control, world.verdict, tolerance, split=split and options.split,
                     max_spacing=spacing, chunk_edges=CHUNK_EDGES if split else None,
                     reject=world.collides_at)


def end_points(control: np.ndarray) -> tuple[tuple[float, float], tuple[float, float]]:
    """World xy (m) of the first and last rows of ``control``: a leg's start and goal
    nodes (the same floats as ``PlanningWorld.node_point`` of them)."""
    (x0, y0), (x1, y1) = control[0].tolist(), control[-1].tolist()
    return (x0, y0), (x1, y1)
