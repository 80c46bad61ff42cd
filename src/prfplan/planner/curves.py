"""From a chosen lattice path to a certified curve: control points and the curve fit."""

from __future__ import annotations

import numpy as np
from numba import njit

from prfplan.curve.bcprf import CurveFit, fit_curve
from prfplan.curve.bspline import fit_bspline
from prfplan.curve.fused import fit_curve_occupancy
from prfplan.curve.occupancy import OccupancyChecker
from prfplan.grid.frames import Frame
from prfplan.jit import kernel_for
from prfplan.planner.defaults import CHUNK_EDGES
from prfplan.planner.options import PlanOptions
from prfplan.planner.world import PlanningWorld


@njit(cache=True, nogil=True)
def _control_kernel(moves, i0, j0, sx, sy, cell, ox, oy):  # pragma: no cover - compiled
    """World xy ``(K + 1, 2)`` of the nodes of local ``moves`` (0 Up, 1 Right, 2
    Diagonal) from grid node ``(i0, j0)`` in a frame with signs ``sx``, ``sy``: the
    running grid coordinates (float64 sums of the steps, exact: small integers), each
    placed as ``Grid.node_xy`` places it, ``coordinate * cell + origin``."""
    out = np.empty((moves.shape[0] + 1, 2))
    x = float(i0)
    y = float(j0)
    dx = float(sx)
    dy = float(sy)
    out[0, 0] = x * cell + ox
    out[0, 1] = y * cell + oy
    for k in range(moves.shape[0]):
        move = moves[k]
        if move != 0:  # Right or Diagonal
            x += dx
        if move != 1:  # Up or Diagonal
            y += dy
        out[k + 1, 0] = x * cell + ox
        out[k + 1, 1] = y * cell + oy
    return out


def control_points(world: PlanningWorld, frame: Frame, moves: np.ndarray) -> np.ndarray:
    """World xy (K, 2) of the nodes of local ``moves`` (0 Up, 1 Right, 2 Diagonal).

    ``moves`` come from a search (valid, unchecked here): the grid nodes are the running
    sums of the moves' grid steps from ``frame.start`` (what ``prfplan.engine.
    moves_to_nodes`` / ``multinomial_moves_to_nodes`` and ``Frame.to_grid`` give), here
    summed in float64 (exact: small integers), then placed as ``Grid.node_xy`` places
    them: ``origin + node * cell``, the same floats; in one compiled call
    (:func:`_control_kernel`)."""
    moves = np.asarray(moves)
    grid = world.grid
    (i0, j0), (i1, j1) = frame.start, frame.goal
    ox, oy = grid.origin
    return kernel_for(_control_kernel, moves.shape[0])(
        moves, i0, j0, 1 if i1 >= i0 else -1, 1 if j1 >= j0 else -1, float(grid.cell),
        float(ox), float(oy))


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
