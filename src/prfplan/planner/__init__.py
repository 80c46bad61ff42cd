"""BC-PRF planning end to end: source -> grid & faults -> candidates -> verified curve.

``plan(source, start, goal, **options)`` never raises for a plan that merely fails: the
returned :class:`Plan` carries a ``status`` (:class:`PlanStatus`: ``ok``, ``no_path``,
``invalid_start``, ``invalid_goal``).  Bad arguments raise :class:`prfplan.errors.InputError`.

Modules, in import order: :mod:`~prfplan.planner.objectives` (the objective registry),
:mod:`~prfplan.planner.defaults` (constants, default values),
:mod:`~prfplan.planner.options` (:class:`PlanOptions`, defaults),
:mod:`~prfplan.planner.world` (:class:`PlanningWorld`, source resolution),
:mod:`~prfplan.planner.search` (candidates of one leg), :mod:`~prfplan.planner.result`
(:class:`Plan`, :class:`Leg`, :class:`PlanStatus`, :class:`PlanMetrics`),
:mod:`~prfplan.planner.anywhere` (start / goal off the lattice, headings),
:mod:`~prfplan.planner.curves` (control points, curve fit), :mod:`~prfplan.planner.route`
(multi-leg routes, junction choice), :mod:`~prfplan.planner.legs` (one pair of route
points), :mod:`~prfplan.planner.planning` (:func:`plan`) and
:mod:`~prfplan.planner.genetic` (the GA over PRF engines used by the ``genetic`` objective).
"""

from prfplan.planner.defaults import (
    AUTO_MAX_NODES,
    CHUNK_EDGES,
    CURVE_TYPES,
    DP_CANDIDATES,
    ENUMERATED_CANDIDATES,
    ENUMERATION_THRESHOLD,
    EXACT_COUNT_MAX_NODES,
    METHODS,
    MOVE_SETS,
    PAPER_PIPELINE,
    default_spacing,
    default_tolerance,
)
from prfplan.planner.options import PlanOptions
from prfplan.planner.planning import plan, plan_world
from prfplan.planner.result import Leg, Plan, PlanMetrics, PlanStatus
from prfplan.planner.search import Candidate, SearchResult
from prfplan.planner.world import (
    PlanningWorld,
    is_map_path,
    resolve_world,
    world_from_grid,
    world_from_map_scenario,
    world_from_scenario,
)

__all__ = [
    "AUTO_MAX_NODES",
    "CHUNK_EDGES",
    "CURVE_TYPES",
    "DP_CANDIDATES",
    "ENUMERATED_CANDIDATES",
    "ENUMERATION_THRESHOLD",
    "EXACT_COUNT_MAX_NODES",
    "METHODS",
    "MOVE_SETS",
    "PAPER_PIPELINE",
    "Candidate",
    "Leg",
    "Plan",
    "PlanMetrics",
    "PlanOptions",
    "PlanStatus",
    "PlanningWorld",
    "SearchResult",
    "default_spacing",
    "default_tolerance",
    "is_map_path",
    "plan",
    "plan_world",
    "resolve_world",
    "world_from_grid",
    "world_from_map_scenario",
    "world_from_scenario",
]
