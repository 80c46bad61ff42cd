"""Planner options (:class:`PlanOptions`); the defaults live in :mod:`prfplan.planner.defaults`."""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace

import numpy as np

from prfplan.errors import require
from prfplan.planner.defaults import (
    AUTO_MAX_NODES,
    CURVE_TYPES,
    DP_CANDIDATES,
    ENUMERATED_CANDIDATES,
    LEG_SOURCES,
    METHODS,
    MOVE_SETS,
    default_spacing,
    default_tolerance,
)
from prfplan.planner.objectives import get_objective


@dataclass(frozen=True)
class PlanOptions:
    """Planner options (the keyword arguments of :func:`prfplan.planner.plan`).

    * ``method``: ``auto`` (enumerate small grids, DP otherwise), ``enumerate`` or ``dp``.
    * ``max_candidates``: how many paths of the sorted vector to try as one unsplit curve
      before splitting the best one (``None``: 8 on enumerated grids, 2 on DP grids, where
      one high-degree curve rarely clears a dense map and each try costs a full check).
    * ``max_paths``: enumeration limit (``method="enumerate"``).
    * ``tolerance`` (m): chord-error bound used when certifying curves: the curve between
      two checked samples may stray this far from their chord, and that much clearance is
      given away (default ``min(cell / 20, 0.01 m)``).
    * ``sample_spacing`` (m): spacing of the returned curve points (default cell/4).
    * ``split``: split colliding curves at edge midpoints (True) or report failure.
    * ``count_paths``: ``"auto"``, True or False -- compute the exact feasible-path count.
    * ``route``: when no monotone path exists, plan several monotone legs along a route.
    * ``moves``: ``binomial`` (Up/Right, the paper) or ``multinomial`` (Up/Right and a
      diagonal, the paper's future work: shortest polyline first -- most diagonals -- then
      most vertices, then lexicographic; see :mod:`prfplan.engine.multinomial`).
    * ``curve``: ``auto`` (default: ``smooth`` on grids of at most
      :data:`~prfplan.planner.defaults.AUTO_MAX_NODES` nodes, else ``bezier``),
      ``bezier`` (BC-PRF, the paper), ``bspline`` (uniform cubic B-spline
      over the same nodes; where a span would collide, the leg falls back to BC-PRF) or
      ``smooth`` (the PRF nodes shortcut by line of sight and tightened towards the taut
      path, then joined by G2 spiral blends, :mod:`prfplan.planner.relax`; when that
      curve cannot be certified the plan keeps the BC-PRF curve, ``metrics.curve ==
      "bezier"`` and ``turn_radius_met`` False).
    * ``min_turn_radius`` (m): the turn radius asked of the ``smooth`` curve's blends
      (``None``: one grid cell); blends squeezed by short segments may turn tighter,
      reported by ``metrics.turn_radius_met``.  Ignored by the other curve types.
    * ``objective``: a name in :data:`prfplan.planner.objectives.OBJECTIVES` (default
      ``vertices``, the paper's criterion).
    * ``legs``: how a pair of route points is cut into monotone legs.  ``auto``
      (default): ``optimal`` on occupancy-map grids of at most
      :data:`~prfplan.planner.defaults.AUTO_MAX_NODES` nodes, else ``manhattan``.
      ``manhattan`` (the paper): one leg when a monotone path exists, else legs along a
      4-connected
      shortest route (:func:`prfplan.grid.route.plan_legs`).  ``optimal``: legs between
      the vertices of the exact Euclidean shortest path (:mod:`prfplan.planner.optimal`),
      each searched in a corridor around its segment; used on grids of at most
      :data:`~prfplan.planner.defaults.EXACT_LEGS_MAX_NODES` nodes, else (or when it
      fails) the ``manhattan`` legs, reported by ``metrics.legs_from``.

    Wrong values raise :class:`prfplan.errors.InputError`.
    """

    method: str = "auto"
    max_candidates: int | None = None
    max_paths: int | None = None
    tolerance: float | None = None
    sample_spacing: float | None = None
    split: bool = True
    count_paths: bool | str = "auto"
    objective: str = "vertices"
    route: bool = True
    curve: str = "auto"
    moves: str = "binomial"
    min_turn_radius: float | None = None
    legs: str = "auto"

    def __post_init__(self) -> None:
        require(self.method in METHODS, "method", f"one of {list(METHODS)}", self.method)
        require(self.max_candidates is None
                or (isinstance(self.max_candidates, int) and self.max_candidates >= 1),
                "max_candidates", "an integer >= 1 or None", self.max_candidates)
        require(self.max_paths is None
                or (isinstance(self.max_paths, int) and self.max_paths >= 1),
                "max_paths", "an integer >= 1 or None", self.max_paths)
        for name in ("tolerance", "sample_spacing"):
            value = getattr(self, name)
            require(value is None or _positive_number(value), name,
                    "a number > 0 (m) or None", value)
        require(self.count_paths in (True, False, "auto"), "count_paths",
                "True, False or 'auto'", self.count_paths)
        get_objective(self.objective)
        require(self.curve in CURVE_TYPES, "curve", f"one of {sorted(CURVE_TYPES)}", self.curve)
        require(self.min_turn_radius is None or _positive_number(self.min_turn_radius),
                "min_turn_radius", "a number > 0 (m) or None", self.min_turn_radius)
        require(self.moves in MOVE_SETS, "moves", f"one of {list(MOVE_SETS)}", self.moves)
        require(self.legs in LEG_SOURCES, "legs", f"one of {list(LEG_SOURCES)}", self.legs)

    def for_grid(self, nodes: int, squares: bool = True) -> PlanOptions:
        """These options with ``auto`` curve and legs resolved for a grid of ``nodes`` nodes
        (``squares``: its blocked squares are the whole geometry, as on an occupancy map):
        ``smooth`` curves up to :data:`~prfplan.planner.defaults.AUTO_MAX_NODES` nodes, on
        ``optimal`` legs where ``squares`` (the exact optimum among the squares is the
        world's), else on ``manhattan`` legs; the paper's ``bezier`` / ``manhattan``
        above that size."""
        if "auto" not in (self.curve, self.legs):
            return self
        return _resolved(self, nodes <= AUTO_MAX_NODES, bool(squares))

    def tolerance_for(self, cell: float) -> float:
        """The chord tolerance (m) used on a grid of ``cell`` m."""
        return self.tolerance if self.tolerance is not None else default_tolerance(cell)

    def spacing_for(self, cell: float) -> float:
        """The returned curve's sample spacing (m) on a grid of ``cell`` m."""
        return (self.sample_spacing if self.sample_spacing is not None
                else default_spacing(cell))

    def turn_radius_for(self, cell: float) -> float:
        """The ``smooth`` curve's minimum turn radius (m) on a grid of ``cell`` m."""
        return float(self.min_turn_radius) if self.min_turn_radius is not None else cell

    def candidate_limit(self, method: str) -> int:
        """How many candidates a leg searched by ``method`` may try."""
        if self.max_candidates is not None:
            return self.max_candidates
        return ENUMERATED_CANDIDATES if method == "enumerate" else DP_CANDIDATES


@functools.lru_cache(maxsize=64)
def _resolved(options: PlanOptions, small: bool, squares: bool) -> PlanOptions:
    """:meth:`PlanOptions.for_grid` of ``options`` with ``auto`` in it, once per value."""
    curve = ("smooth" if small else "bezier") if options.curve == "auto" else options.curve
    legs = (("optimal" if small and squares else "manhattan") if options.legs == "auto"
            else options.legs)
    return replace(options, curve=curve, legs=legs)


def _positive_number(value: object) -> bool:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        return False
    return bool(np.isfinite(value) and value > 0)
