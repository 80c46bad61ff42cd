"""Pictures of planning results: :func:`plan_view` draws a :class:`~prfplan.planner.Plan`
over the scenario, grid or map it was planned on (``prfplan plan --plot``, the demo)."""

from __future__ import annotations

import numpy as np

from prfplan.engine.codes import short_engine
from prfplan.engine.count import short_count
from prfplan.plotting.figures import plan_figure

#: legend names of each curve type's curve and piece joints, and the default title
CURVE_LABELS = {
    "bezier": ("Bezier curve", "split points", "BC-PRF plan"),
    "bspline": ("B-spline", "span joins", "PRF plan (B-spline)"),
    "smooth": ("smooth curve (G2 blends)", "piece joins", "PRF plan (smooth curve)"),
}


def plan_view(plan, source, start=None, goal=None):
    """The picture of ``plan`` over ``source`` (a Scenario, a Grid or a grid-like map).

    S and G are drawn at ``start`` / ``goal`` (world x, y, m: the points asked for) when
    given, else at the plan's route ends, the scenario's start / goal or the curve's ends;
    never at the grid corners, even for a failed plan.
    """

    grid = getattr(source, "grid", source)
    obstacles = source.obstacles_at(0.0, include_hidden=True) \
        if hasattr(source, "obstacles_at") else ()
    occupied = None
    if getattr(source, "occupancy", None) is not None:
        occupied = source.occupancy.blocked
    elif getattr(source, "occupied", None) is not None:
        occupied = source.occupied
    elif getattr(source, "fault", None) is not None and source.fault.any():
        occupied = source.fault
    clearance = plan.metrics.get("required_clearance") or None
    kind = plan.metrics.get("curve")
    curve_label, joint_label, default_title = CURVE_LABELS.get(
        kind if isinstance(kind, str) else "bezier", CURVE_LABELS["bezier"])
    title = plan.metrics.get("name") or default_title
    return plan_figure(
        grid.m, grid.n, grid.cell, grid.origin, obstacles=obstacles, inflated=clearance,
        nodes=plan.nodes if len(plan.nodes) else None,
        curve=plan.curve if len(plan.curve) > 1 else None,
        pieces=[p.evaluate(_unit(p)) for p in plan.pieces] or None,
        title=f"{title}: {plan.status}", metrics=_figure_metrics(plan), occupied=occupied,
        start=_end_point(start, plan, source, "start"),
        goal=_end_point(goal, plan, source, "goal"),
        curve_label=curve_label, joint_label=joint_label,
    )


def _end_point(given, plan, source, which: str):
    """Where to draw S (``which="start"``) or G: the point asked for, the node the plan
    reports (``metrics.start_node`` / ``goal_node``), the plan's first / last leg end, the
    scenario's point, the curve's end; None (not drawn) otherwise."""
    if given is not None:
        return given
    first = which == "start"
    node = plan.metrics.get(f"{which}_node")  # the node used, when the plan reports it
    if node is not None and hasattr(source, "node_xy"):
        x, y = source.node_xy([node])[0]
        return float(x), float(y)
    if plan.legs:
        return getattr(plan.legs[0 if first else -1], which)
    if getattr(source, which, None) is not None:
        return getattr(source, which)
    if len(plan.curve):
        return plan.curve[0 if first else -1]
    return None


def _unit(piece):
    return np.linspace(0.0, 1.0, max(64, 4 * piece.degree + 1))


def _figure_metrics(plan) -> dict:
    m = plan.metrics
    shown = {"engine": short_engine(plan.engine) if plan.engine else None,
             "legs": m.get("legs"), "vertices": m.get("vertices"),
             "feasible_paths": short_count(m.get("feasible_paths"))}
    for key in ("pieces", "curve_length", "max_curvature", "min_clearance", "plan_seconds"):
        shown[key] = m.get(key)
    return shown


