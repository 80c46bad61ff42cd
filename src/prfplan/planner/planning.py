"""BC-PRF planning end to end: :func:`plan` (source -> world -> legs -> verified curve)."""

from __future__ import annotations

import functools
import time
from dataclasses import fields, replace
from typing import Any, NoReturn

import numpy as np

from prfplan.curve.bcprf import CurveFit, corner_count, join_samples, piece_metrics
from prfplan.errors import InputError
from prfplan.grid.exact import remembered_queries
from prfplan.planner.anywhere import Endpoint, end_tangents_met, join_ends, locate
from prfplan.planner.legs import plan_pair
from prfplan.planner.options import PlanOptions
from prfplan.planner.relax import SmoothFit, join_fits, smooth_pair
from prfplan.planner.result import Leg, PairResult, Plan, PlanMetrics, PlanStatus
from prfplan.planner.world import PlanningWorld, Point, Source, resolve_world
from prfplan.world.scenario import Robot

_OPTION_NAMES = sorted({f.name for f in fields(PlanOptions)}
                       | {"robot", "start_heading", "goal_heading"})


def plan(source: Source, start: Point | None = None, goal: Point | None = None, *,
         robot: Robot | None = None,
         method: str = "auto",
         max_candidates: int | None = None,
         max_paths: int | None = None,
         tolerance: float | None = None,
         sample_spacing: float | None = None,
         split: bool = True,
         count_paths: bool | str = "auto",
         objective: str = "vertices",
         route: bool = True,
         curve: str = "auto",
         moves: str = "binomial",
         min_turn_radius: float | None = None,
         legs: str = "auto",
         start_heading: float | None = None,
         goal_heading: float | None = None,
         **unknown: NoReturn) -> Plan:
    """Plan with PRF.  Never raises for a plan that merely fails: the returned
    :class:`~prfplan.planner.result.Plan` has a ``status`` (:class:`PlanStatus`: ``ok``,
    ``no_path``, ``invalid_start``, ``invalid_goal``) and ``metrics``
    (:class:`PlanMetrics`, the keys of the JSON document).

    * ``source``: a :class:`~prfplan.world.scenario.Scenario`, a scenario YAML path, a map
      file path (ROS map_server YAML, MovingAI ``.map``, image) or a
      :class:`~prfplan.grid.Grid`.
    * ``start`` / ``goal``: world points ``(x, y)`` (m) anywhere inside the grid; required
      for a Grid or map, optional overrides (both or neither) for a scenario.  A point off
      the lattice is joined by a certified straight segment to a near free node
      (``metrics.start_node`` / ``metrics.goal_node``) and the curve begins / ends exactly
      at it, G1 (see :mod:`prfplan.planner.anywhere`); a point in an obstacle grown by the
      robot's clearance is ``invalid_start`` / ``invalid_goal``.
    * ``start_heading`` / ``goal_heading`` (rad, None: free): the curve's tangent asked at
      its ends (a scenario's own headings when None); ``metrics.heading_met`` says whether
      both were matched collision-free (the plan is made anyway).
    * ``robot``: a :class:`~prfplan.world.scenario.Robot` for a Grid or map source: its
      radius + margin grows the occupied cells (point robot when None).
    * ``method``: ``auto`` (enumerate grids of at most 200 000 monotone paths, DP
      otherwise), ``enumerate`` (the paper's sorted vector) or ``dp``.
    * ``max_candidates``: how many paths of the sorted vector to try as one unsplit curve
      before splitting the best one (``None``: 8 on enumerated grids, 2 on DP grids).
    * ``max_paths``: enumeration limit for ``method="enumerate"`` (default 200 000).
    * ``tolerance`` (m): chord-error bound of curve certification (the clearance given
      away); default ``min(cell / 20, 0.01 m)``.
    * ``sample_spacing`` (m): spacing of the returned curve points; default ``cell / 4``.
    * ``split``: split colliding curves at edge midpoints (True) or report ``no_path``.
    * ``count_paths``: ``"auto"`` (exact count up to 250 000 lattice nodes), True or False.
    * ``objective``: ``vertices`` (the paper's criterion), ``clearance``, ``length``,
      ``time`` or ``genetic`` (:data:`prfplan.planner.objectives.OBJECTIVES`).
    * ``route``: when no monotone path exists, plan several monotone legs along a route.
    * ``curve`` and ``legs`` default to ``auto``: on grids of at most
      :data:`~prfplan.planner.defaults.AUTO_MAX_NODES` nodes, ``smooth`` curves, on
      ``optimal`` legs where the grid's squares are the whole geometry (maps: the
      shortest smooth paths) and on ``manhattan`` legs among geometric obstacles; the
      paper's pipeline (``curve="bezier", legs="manhattan"``,
      :data:`~prfplan.planner.defaults.PAPER_PIPELINE`) above that size;
      ``metrics.curve`` and ``metrics.legs_from`` say what was used.
    * ``curve``: ``bezier`` (BC-PRF), ``bspline`` (uniform cubic B-spline, falling back
      to BC-PRF where a span would collide) or ``smooth`` (the PRF nodes shortcut and
      tightened towards the taut path, then G2 spiral blends, see
      :mod:`prfplan.planner.relax`; ``plan.nodes`` and the legs stay the PRF result; an
      uncertified smooth curve falls back to BC-PRF: ``metrics.curve == "bezier"``,
      ``turn_radius_met`` False).
    * ``min_turn_radius`` (m): turn radius asked of the ``smooth`` blends (``None``: one
      cell); ``metrics.turn_radius_met`` says whether every blend honours it.
    * ``moves``: ``binomial`` (Up/Right) or ``multinomial`` (Up/Right/Diagonal).
    * ``legs``: how each pair of route points is cut into monotone legs: ``manhattan``
      (the paper: one leg when a monotone path exists, else legs along a 4-connected
      shortest route) or ``optimal`` (legs between the snapped vertices of the exact
      Euclidean shortest path among the fault squares, each searched in a corridor around
      its segment and merged while a monotone path remains, see
      :mod:`prfplan.planner.optimal`; the exact reference is cached per grid content).
      ``optimal`` is used on grids of at most
      :data:`~prfplan.planner.defaults.EXACT_LEGS_MAX_NODES` nodes; above it, or when
      it fails, the pair gets the ``manhattan`` legs: ``metrics.legs_from`` says which.

    Bad arguments (an unknown option, a wrong value, a start off the grid) raise
    :class:`prfplan.errors.InputError`.

    For a Grid or map source, what depends on the grid alone (the grid grown by the robot's
    clearance and its collision checker) is built once per grid content and robot
    clearance and reused by later calls (:data:`prfplan.grid.cache.GRID_CACHE`, a small
    thread-safe LRU; ``GRID_CACHE.clear()`` empties it); a cached call returns the same
    plan as a fresh one.
    """
    t_begin = time.perf_counter()
    if unknown:
        raise InputError(f"plan: unknown option {sorted(unknown)[0]!r}; expected one of "
                         f"{_OPTION_NAMES}")
    values = (method, max_candidates, max_paths, tolerance, sample_spacing, split,
              count_paths, objective, route, curve, moves, min_turn_radius, legs)
    try:
        options = _options(*values)
    except TypeError:  # an unhashable value: validated (and refused) uncached
        options = PlanOptions(*values)
    world = resolve_world(source, start, goal, robot, start_heading, goal_heading)
    return plan_world(world, options, t_begin)


@functools.lru_cache(maxsize=64, typed=True)
def _options(*values: object) -> PlanOptions:
    """:class:`PlanOptions` of the positional ``values`` (its field order), built and
    validated once per distinct values (a frozen value, safe to share)."""
    return PlanOptions(*values)  # type: ignore[arg-type]


def plan_world(world: PlanningWorld, options: PlanOptions,
               t_begin: float | None = None) -> Plan:
    """Plan along ``world.route`` with ``options`` (``t_begin``: ``perf_counter`` time the
    call began, for ``plan_seconds``)."""
    with remembered_queries():  # the same exact path is asked for by legs and curve
        return _plan_world(world, options, t_begin)


def _plan_world(world: PlanningWorld, options: PlanOptions, t_begin: float | None) -> Plan:
    t_begin = time.perf_counter() if t_begin is None else t_begin
    grid = world.grid
    options = options.for_grid(int(grid.fault.size), world.occupancy_only)
    tolerance, spacing = options.tolerance_for(grid.cell), options.spacing_for(grid.cell)
    inner = [grid.node_of(p, f"waypoint {k}") for k, p in enumerate(world.route[1:-1], 1)]
    start = locate(world, world.route[0], "start", world.start_heading, world.route[1])
    goal = locate(world, world.route[-1], "goal", world.goal_heading, world.route[-2])
    results: list[PairResult] = []
    if start is None or grid.fault[start.node[1], start.node[0]]:
        results.append(PairResult(PlanStatus.INVALID_START))
    elif goal is None:
        results.append(PairResult(PlanStatus.INVALID_GOAL))
    else:
        results = _plan_nodes(world, [start.node, *inner, goal.node], options, tolerance,
                              spacing)
    status = results[-1].status if results else PlanStatus.OK
    ok = status == PlanStatus.OK
    heading_met = None
    if ok and start is not None and goal is not None:
        results, heading_met = join_ends(world, results, start, goal, tolerance, spacing)
        if heading_met:  # by construction; checked on the pieces all the same
            pieces = [p for r in results for leg in r.legs for p in leg.pieces]
            heading_met = end_tangents_met(pieces, start, goal)
    legs = [leg for r in results for leg in r.legs]  # a failed pair adds none
    nodes = _join_nodes(legs) if ok else np.empty((0, 2))
    engine = legs[0].engine if len(legs) == 1 and ok else None
    if engine == () and len(legs[0].nodes) > 1:  # diagonal moves have no PRF engine
        engine = None
    ends = {"start_node": _node_xy(world, start), "goal_node": _node_xy(world, goal),
            "heading_met": heading_met}
    if ok and options.curve == "smooth" and start is not None and goal is not None:
        smooth = _smooth_fit(world, options, results, (start, goal), (tolerance, spacing))
        if smooth is not None:  # the BC-PRF curve and its metrics are not needed
            metrics = _metrics(world, options, status, legs, results, t_begin, ends, smooth)
            return Plan(status, engine, nodes, _exact_ends(smooth.samples, start, goal),
                        tuple(legs), metrics, smooth_pieces=smooth.pieces)
        ends["turn_radius_met"] = False  # the smooth curve fell back to BC-PRF
    curve = _curve(world, results) if ok else np.empty((0, 2))
    if ok and start is not None and goal is not None:
        curve = _exact_ends(curve, start, goal)
    metrics = _metrics(world, options, status, legs, results, t_begin, ends)
    return Plan(status, engine, nodes, curve, tuple(legs), metrics)


def _plan_nodes(world: PlanningWorld, route_nodes: list[tuple[int, int]],
                options: PlanOptions, tolerance: float, spacing: float) -> list[PairResult]:
    """Plan each pair of consecutive route nodes, stopping at the first failure."""
    results: list[PairResult] = []
    for k, (a, b) in enumerate(zip(route_nodes[:-1], route_nodes[1:], strict=True)):
        result = plan_pair(world, a, b, options, tolerance, spacing)
        if result.status == PlanStatus.INVALID_START and k > 0:
            result = replace(result, status=PlanStatus.INVALID_GOAL)
        results.append(result)
        if result.status != PlanStatus.OK:
            break
    return results


def _node_xy(world: PlanningWorld, end: Endpoint | None) -> tuple[float, float] | None:
    """World xy (m) of the node an endpoint uses (None when it has none)."""
    return None if end is None else world.node_point(end.node)


def _smooth_fit(world: PlanningWorld, options: PlanOptions, results: list[PairResult],
                ends: tuple[Endpoint, Endpoint],
                steps: tuple[float, float]) -> SmoothFit | None:
    """The certified smooth curve over the PRF plan's ``results`` (ok), or ``None`` when
    it cannot be used (the plan keeps the BC-PRF curve, ``turn_radius_met`` False).  The
    relaxed polygon starts and ends at the given points; with a heading, the smooth curve
    is kept only if its end tangents match it (else the BC-PRF curve, which places a
    control point along the heading).  ``steps``: the options' ``(tolerance, spacing)``
    (m) on the world's grid."""
    tolerance, spacing = steps
    radius = options.turn_radius_for(world.grid.cell)
    pair_nodes = [_join_nodes(list(r.legs)) for r in results]
    start, goal = ends
    if not start.on_node:
        pair_nodes[0] = np.vstack((start.point, pair_nodes[0]))
    if not goal.on_node:
        pair_nodes[-1] = np.vstack((pair_nodes[-1], goal.point))
    fits = [smooth_pair(world, nodes, tolerance, spacing, radius, r.legs_from == "optimal")
            for nodes, r in zip(pair_nodes, results, strict=True) if len(nodes) > 1]
    fit = join_fits(fits)
    headings = start.heading is not None or goal.heading is not None
    if not fits or not fit.ok or (headings and not end_tangents_met(fit.pieces, start, goal)):
        return None
    return fit


def _exact_ends(curve: np.ndarray, start: Endpoint, goal: Endpoint) -> np.ndarray:
    """``curve`` (S, 2) with its ends set to the given points exactly (removing evaluation
    rounding, and the at most ``NODE_TOLERANCE`` between a node input and its node)."""
    if len(curve) < 2:
        return curve
    curve = np.array(curve, float)
    curve[0], curve[-1] = start.point, goal.point
    return curve


def _curve(world: PlanningWorld, results: list[PairResult]) -> np.ndarray:
    fits = [f for r in results for f in r.fits]
    if any(leg.pieces for r in results for leg in r.legs):
        return join_samples([pts for f in fits for pts in f.samples])
    return np.array([world.route[0]], float)


def _metrics(world: PlanningWorld, options: PlanOptions, status: PlanStatus,
             legs: list[Leg], results: list[PairResult], t_begin: float,
             ends: dict[str, Any], smooth: SmoothFit | None = None) -> PlanMetrics:
    """The plan's metrics; its curve's from the ``smooth`` fit when given, else from the
    legs' BC-PRF pieces.  ``ends``: the remaining keyword fields (start / goal node,
    heading_met, turn_radius_met)."""
    ok = status == PlanStatus.OK
    fits = [f for r in results for f in r.fits]
    searches = [s for r in results for s in r.searches]
    chosen = [c for r in results for c in r.candidates]
    methods = sorted({s.method for s in searches})
    multinomial = options.moves == "multinomial"  # binomial moves are Up/Right only
    common = {
        "name": world.name,
        "method": methods[0] if len(methods) == 1 else methods,
        "legs": len(legs),
        "direction_pair": legs[0].pair if len(legs) == 1 else [leg.pair for leg in legs],
        "engines": [list(leg.engine) for leg in legs],
        "index": _one_index(chosen) if ok else None,
        "vertices": int(sum([leg.vertices for leg in legs])) if ok else None,
        "diagonals": int(sum([int(np.count_nonzero(c.moves == 2)) for c in chosen]))
        if multinomial else 0,
        "moves": ["".join(map(str, c.moves.tolist())) for c in chosen] if multinomial else None,
        "feasible_paths": _sum_or_none([s.feasible_paths for s in searches]) if ok else 0,
        "feasible_paths_log10": searches[0].feasible_paths_log10 if len(searches) == 1 else None,
        "candidates_tried": int(sum([r.tried for r in results])),
        "required_clearance": float(world.required),
        "search_seconds": float(sum([s.seconds for s in searches])
                                + sum([r.extra_seconds for r in results])),
        "legs_from": _legs_from(results),
        **ends,
    }
    common.update(_smooth_curve_fields(world, smooth) if smooth is not None
                  else _bezier_curve_fields(world, legs, fits, ok))
    common["plan_seconds"] = time.perf_counter() - t_begin
    return PlanMetrics(**common)


def _smooth_curve_fields(world: PlanningWorld, fit: SmoothFit) -> dict[str, Any]:
    """The curve's metrics of a certified smooth curve."""
    corners = corner_count(fit.pieces)
    return dict(pieces=len(fit.pieces), polyline_pieces=0, curve="smooth",
                curve_length=fit.length, max_curvature=_max_curvature([fit.max_curvature],
                                                                      corners),
                min_clearance=world.gap(fit.min_clearance), collision_free=True,
                turn_radius_met=fit.radius_met, corners=corners)


def _bezier_curve_fields(world: PlanningWorld, legs: list[Leg], fits: list[CurveFit],
                         ok: bool) -> dict[str, Any]:
    """The curve's metrics of the legs' pieces and their fits."""
    pieces = [p for leg in legs for p in leg.pieces]
    shape = _piece_shapes(pieces, fits) if ok else []
    corners = corner_count(pieces) if ok else 0
    return dict(
        pieces=len(pieces),
        polyline_pieces=int(sum(len(f.polyline_pieces) for f in fits)),
        curve=_one_or_list([f.kind for f in fits]),
        curve_length=float(sum(length for length, _k in shape)) if ok else None,
        max_curvature=_max_curvature([k for _l, k in shape], corners) if ok else None,
        min_clearance=world.gap(min((f.min_clearance for f in fits), default=float("inf"))),
        collision_free=bool(ok and all(f.ok for f in fits)),
        corners=corners,
    )


def _piece_shapes(pieces: list, fits: list) -> list[tuple[float, float]]:
    """:func:`piece_metrics` of each piece, read from the fit that computed it already
    (:attr:`CurveFit.shapes`, e.g. the fused certification) else computed here."""
    known = {id(p): shape for f in fits for p, shape in zip(f.pieces, f.shapes, strict=False)}
    return [known[id(p)] if id(p) in known else piece_metrics(p) for p in pieces]


def _max_curvature(piece_maxima: list[float], corners: int) -> float:
    """Max curvature (1/m) of the joined pieces: unbounded (``inf``) at a corner."""
    return float("inf") if corners else float(max(piece_maxima, default=0.0))


def _legs_from(results: list[PairResult]) -> str:
    """``optimal`` when every pair was cut along the exact optimum, else ``manhattan``."""
    optimal = bool(results) and all(r.legs_from == "optimal" for r in results)
    return "optimal" if optimal else "manhattan"


def _one_index(chosen: list) -> int | None:
    """The paper's 1-based index of the one chosen path (None for several legs)."""
    if len(chosen) != 1 or chosen[0].rank is None:
        return None
    return int(chosen[0].rank) + 1


def _one_or_list(values: list[str]) -> str | list[str] | None:
    unique = sorted(set(values))
    if not unique:
        return None
    return unique[0] if len(unique) == 1 else list(values)


def _sum_or_none(values: list[int | None]) -> int | None:
    if not values or None in values:
        return None
    return int(sum(values))  # type: ignore[arg-type]  # no None left


def _join_nodes(legs: list[Leg]) -> np.ndarray:
    """The legs' nodes (K, 2) end to end, each join once (a new array)."""
    if len(legs) == 1:
        return np.array(legs[0].nodes, order="C")  # what vstack of one chunk gives
    chunks = [leg.nodes if k == 0 else leg.nodes[1:] for k, leg in enumerate(legs)]
    return np.vstack(chunks) if chunks else np.empty((0, 2))
