"""BC-PRF planning end to end: source -> grid & faults -> candidates -> verified curve.

``plan(source, start, goal, **options)`` never raises for a plan that merely fails: the
returned :class:`Plan` carries a ``status`` (``ok``, ``no_path``, ``invalid_start``,
``invalid_goal``).  Bad arguments raise :class:`prfplan.errors.InputError`.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from prfplan.curve.bcprf import CurveFit, fit_curve, join_samples, piece_metrics
from prfplan.curve.bezier import BezierCurve
from prfplan.errors import InputError, require
from prfplan.grid.frames import Frame, frame_for
from prfplan.grid.inflate import grid_from_occupancy_map
from prfplan.grid.lattice import Grid
from prfplan.io import to_jsonable
from prfplan.objectives import get_objective
from prfplan.world.maps import is_map_path

STATUS_OK = "ok"
STATUS_NO_PATH = "no_path"
STATUS_INVALID_START = "invalid_start"
STATUS_INVALID_GOAL = "invalid_goal"


@dataclass(frozen=True)
class Candidate:
    """One lattice path in the canonical frame: moves (0 Up / 1 Right), vertices, 0-based rank."""

    moves: np.ndarray
    vertices: int
    rank: int | None  # None until computed (DP candidates compute it for the chosen path)
    engine: tuple[int, ...]


@dataclass(frozen=True)
class Leg:
    """One monotone leg of a route: its direction pair, chosen engine, nodes and curve pieces."""

    start: tuple[float, float]
    goal: tuple[float, float]
    pair: str
    engine: tuple[int, ...]
    vertices: int
    nodes: np.ndarray = field(repr=False)  # (K, 2) world xy of the path's nodes
    pieces: tuple[BezierCurve, ...] = field(repr=False, default=())


@dataclass(frozen=True)
class Plan:
    """A planning result.  ``nodes`` (K, 2) and ``curve`` (S, 2) are world xy in metres."""

    status: str
    engine: tuple[int, ...] | None
    nodes: np.ndarray = field(repr=False)
    curve: np.ndarray = field(repr=False)
    legs: tuple[Leg, ...] = ()
    metrics: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == STATUS_OK

    @property
    def pieces(self) -> tuple[BezierCurve, ...]:
        return tuple(p for leg in self.legs for p in leg.pieces)

    def to_json(self) -> dict:
        """The ``prfplan plan --json`` document."""
        return {
            "status": self.status,
            "engine": list(self.engine) if self.engine is not None else None,
            "nodes": np.asarray(self.nodes, float).tolist(),
            "curve": np.asarray(self.curve, float).tolist(),
            "metrics": to_jsonable(self.metrics),
        }


# ---------------------------------------------------------------------------- options
#: Grids with at most this many monotone paths are enumerated (the paper's method);
#: larger ones are searched by dynamic programming (same answers, never all paths).
ENUMERATION_THRESHOLD = 200_000
#: Exact big-integer feasible-path counts are computed up to this many lattice nodes by
#: default (above it the plan reports ``feasible_paths_log10`` only).
EXACT_COUNT_MAX_NODES = 250_000

METHODS = ("auto", "enumerate", "dp")
CURVE_TYPES = ("bezier", "bspline")
MOVE_SETS = ("binomial", "multinomial")
#: A rejected curve longer than twice this many edges is cut straight into pieces of about
#: this many edges before halving (see :func:`prfplan.curve.bcprf.fit_curve`).
CHUNK_EDGES = 32


@dataclass(frozen=True)
class PlanOptions:
    """Planner options (keyword arguments of :func:`plan`).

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
    * ``curve``: ``bezier`` (BC-PRF, the paper) or ``bspline`` (uniform cubic B-spline
      over the same nodes; where a span would collide, the leg falls back to BC-PRF).
    * ``objective``: a name in :data:`prfplan.objectives.OBJECTIVES` (default ``vertices``,
      the paper's criterion).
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
    curve: str = "bezier"
    moves: str = "binomial"

    def __post_init__(self):
        require(self.method in METHODS, "method", f"one of {list(METHODS)}", self.method)
        require(self.max_candidates is None
                or (isinstance(self.max_candidates, int) and self.max_candidates >= 1),
                "max_candidates", "an integer >= 1 or None", self.max_candidates)
        for name in ("tolerance", "sample_spacing"):
            value = getattr(self, name)
            require(value is None or (np.isfinite(value) and value > 0), name,
                    "a number > 0 (m) or None", value)
        require(self.count_paths in (True, False, "auto"), "count_paths",
                "True, False or 'auto'", self.count_paths)
        get_objective(self.objective)
        require(self.curve in CURVE_TYPES, "curve", f"one of {sorted(CURVE_TYPES)}", self.curve)
        require(self.moves in MOVE_SETS, "moves", f"one of {list(MOVE_SETS)}", self.moves)


# ---------------------------------------------------------------------------- search
@dataclass(frozen=True)
class SearchResult:
    """Candidates of one lattice, best first, plus how they were found."""

    method: str
    candidates: Iterator[Candidate]
    feasible_paths: int | None
    feasible_paths_log10: float | None
    seconds: float


def _search(lattice, options: PlanOptions) -> SearchResult:
    from prfplan.engine import (
        check_enumeration_limit,
        engine_to_moves,
        moves_to_engine,
        path_count,
    )

    t0 = time.perf_counter()
    method = options.method
    if method == "auto":
        small = path_count(lattice.m, lattice.n) <= ENUMERATION_THRESHOLD
        method = "enumerate" if small else "dp"
    if method == "enumerate":
        from prfplan.ranking import sorted_paths

        limit = options.max_paths if options.max_paths is not None else ENUMERATION_THRESHOLD
        check_enumeration_limit(lattice.m, lattice.n, limit)
        vector = sorted_paths(lattice, max_paths=limit)
        count = len(vector)

        def generate() -> Iterator[Candidate]:  # moves built only for the paths tried
            for k in range(count):
                engine = vector.engine(k)
                yield Candidate(engine_to_moves(engine, lattice.m), int(vector.vertices[k]),
                                int(vector.ranks[k]), engine)

        seconds = time.perf_counter() - t0
        log10 = float(np.log10(count)) if count else None
        return SearchResult("enumerate", generate(), count, log10, seconds)

    from prfplan.engine import dp

    iterator = dp.iter_sorted_paths(lattice)
    first = next(iterator, None)
    seconds = time.perf_counter() - t0
    nodes = (lattice.m + 1) * (lattice.n + 1)
    exact = options.count_paths is True or (
        options.count_paths == "auto" and nodes <= EXACT_COUNT_MAX_NODES
    )
    count = dp.feasible_path_count(lattice) if exact else None
    log10 = None
    if first is not None and (exact or options.count_paths is True):
        log10 = dp.log10_feasible_path_count(lattice)

    def generate_dp() -> Iterator[Candidate]:
        if first is None:
            return
        for entry in _chain(first, iterator):
            yield Candidate(entry.moves, int(entry.vertices), None, moves_to_engine(entry.moves))

    return SearchResult("dp", generate_dp(), count, log10, seconds)


def _chain(first, rest):
    yield first
    yield from rest


# ---------------------------------------------------------------------------- world
@dataclass(frozen=True, eq=False)
class PlanningWorld:
    """What one planning call works on: the grid with its faults, an independent
    geometric checker, the required clearance (m) and the route (points visited)."""

    grid: Grid
    clearance: object  # a checker with .check(points, required, deviation) and .distance(points)
    required: float
    route: tuple[tuple[float, float], ...]
    name: str = ""
    robot: object = None  # prfplan.world.scenario.Robot (a point robot when None)
    occupancy_only: bool = False  # the geometry is exactly grid.occupied's blocked squares

    def checker(self, points: np.ndarray, deviation: float) -> tuple[bool, float]:
        return self.clearance.verdict(points, self.required, deviation)

    def collides_at(self, points: np.ndarray) -> bool:
        return self.clearance.collides_at(points, self.required)


def _fault_squares_grid(grid: Grid) -> Grid:
    """The grid whose occupied cells are its fault nodes (geometry of a bare fault grid)."""
    return Grid(grid.m, grid.n, grid.cell, grid.origin, grid.fault, grid.blocked_right,
                grid.blocked_up, grid.fault, 0.0)


def world_from_grid(grid: Grid, route, robot=None, name: str = "") -> PlanningWorld:
    """A grid source: occupied cells (or, without them, fault nodes) are the geometry.

    ``robot`` (a :class:`~prfplan.world.scenario.Robot`) grows the occupied cells by its
    radius + margin when the grid was not grown already (``grid.clearance == 0``).
    """
    from prfplan.curve.collision import Clearance

    if grid.occupied is None:
        bare = _fault_squares_grid(grid)
        return PlanningWorld(bare, Clearance([bare]), 0.0, route, name, robot, True)
    required = grid.clearance
    if robot is not None and robot.clearance > 0 and grid.clearance == 0:
        grid = _grown(grid, robot.clearance)
        required = robot.clearance
    return PlanningWorld(grid, _occupancy_checker(grid), required, route, name, robot, True)


def _grown(grid: Grid, clearance: float) -> Grid:
    """``grid`` with its occupied squares grown by ``clearance`` (m) into fault nodes."""
    from prfplan.grid.inflate import inflate

    fault = grid.fault | inflate(grid.occupied, grid.cell, clearance)
    return Grid(grid.m, grid.n, grid.cell, grid.origin, fault, grid.blocked_right,
                grid.blocked_up, grid.occupied, clearance)


def _occupancy_checker(grid: Grid):
    from prfplan.curve.collision import Clearance

    try:
        from prfplan.curve.occupancy import OccupancyClearance
    except ImportError:  # pragma: no cover - the fast checker ships with prfplan
        return Clearance([grid])
    return OccupancyClearance(grid)


def world_from_scenario(scenario) -> PlanningWorld:
    """A scenario source: OB-PRF of its known obstacles at t = 0 (hidden ones are unknown)."""
    from prfplan.curve.collision import Clearance
    from prfplan.grid.obprf import grid_from_scenario

    known = scenario.obstacles_at(0.0, include_hidden=False)
    if scenario.map is not None:
        return world_from_map_scenario(scenario, known)
    grid = grid_from_scenario(scenario)
    return PlanningWorld(grid, Clearance(known), scenario.robot.clearance, scenario.route,
                         scenario.name, scenario.robot, False)


def world_from_map_scenario(scenario, known) -> PlanningWorld:
    """A scenario on an occupancy map: the map's blocked cells grown by the robot's
    radius + margin, plus the scenario's known obstacles (OB-PRF) on the same grid."""
    from prfplan.curve.collision import Clearance
    from prfplan.grid.obprf import grid_from_obstacles
    from prfplan.world.maps import load_map

    omap = scenario.occupancy if scenario.occupancy is not None else load_map(scenario.map)
    clearance = scenario.robot.clearance
    grid = grid_from_occupancy_map(omap)
    grid = _grown(grid, clearance) if clearance > 0 else grid
    checker = _occupancy_checker(grid)
    if known:
        grid = grid_from_obstacles(grid, known, clearance)
        checker = _CombinedChecker((checker, Clearance(known)))
    return PlanningWorld(grid, checker, clearance, scenario.route, scenario.name,
                         scenario.robot, not known)


class _CombinedChecker:
    """Several checkers as one: a point is as clear as its clearance to the nearest of all."""

    def __init__(self, checkers):
        self.checkers = tuple(checkers)

    def check(self, points, required=0.0, deviation=0.0):
        reports = [c.check(points, required, deviation) for c in self.checkers]
        return min(reports, key=lambda r: (r.ok, r.min_clearance))

    def verdict(self, points, required, deviation):
        verdicts = [c.verdict(points, required, deviation) for c in self.checkers]
        return min(verdicts, key=lambda v: (v[0], v[1]))

    def collides_at(self, points, required):
        return any(c.collides_at(points, required) for c in self.checkers)

    def segment_distances(self, points):
        results = [c.segment_distances(points) for c in self.checkers]
        return np.minimum.reduce([np.asarray(r[0]) for r in results]), None

    def meets_interior(self, points):
        return np.logical_or.reduce([np.asarray(c.meets_interior(points))
                                     for c in self.checkers])

    def distance(self, points):
        return np.minimum.reduce([np.asarray(c.distance(points)) for c in self.checkers])


def _as_point(value, name: str) -> tuple[float, float]:
    p = np.asarray(value, dtype=float).reshape(-1)
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise InputError(f"{name}: expected two finite numbers [x, y] (m), found {value!r}")
    return float(p[0]), float(p[1])


def resolve_world(source, start=None, goal=None, robot=None) -> PlanningWorld:
    """Turn a scenario / Grid / map or scenario path plus start, goal into a PlanningWorld.

    A map file (ROS map_server YAML, MovingAI ``.map``, image) plans for ``robot`` (a point
    robot when None) between ``start`` and ``goal`` (world points on cell centres, m).
    """
    from prfplan.world.scenario import Scenario, load_scenario

    if isinstance(source, (str, Path)):
        path = Path(source)
        if is_map_path(path):
            from prfplan.world.maps import load_map

            source = grid_from_occupancy_map(load_map(path))
        else:
            source = load_scenario(path)
    if isinstance(source, Scenario):
        world = world_from_scenario(source)
        if start is not None or goal is not None:
            if start is None or goal is None:
                raise InputError("start/goal: expected both or neither, found only one")
            world = replace(world, route=(_as_point(start, "start"), _as_point(goal, "goal")))
        return world
    if isinstance(source, Grid):
        if start is None or goal is None:
            raise InputError("start/goal: expected two points [x, y] (m) for a Grid or map "
                             f"source, found start={start!r}, goal={goal!r}")
        route = (_as_point(start, "start"), _as_point(goal, "goal"))
        return world_from_grid(source, route, robot)
    raise InputError(
        "source: expected a Scenario, a Grid, or a scenario or map file path, "
        f"found {type(source).__name__}"
    )


# ---------------------------------------------------------------------------- legs
@dataclass(frozen=True, eq=False)
class PairResult:
    """How one pair of consecutive route points was planned (one or several legs)."""

    status: str
    legs: tuple[Leg, ...] = ()
    fits: tuple[CurveFit, ...] = ()
    searches: tuple[SearchResult, ...] = ()
    candidates: tuple[Candidate, ...] = ()
    tried: int = 0
    extra_seconds: float = 0.0  # searches that found nothing (the direct box of a route)


def _control_points(world: PlanningWorld, frame: Frame, moves: np.ndarray) -> np.ndarray:
    if moves.size and int(moves.max()) == 2:  # a diagonal: multinomial moves
        from prfplan.engine.multinomial import multinomial_moves_to_nodes as to_nodes
    else:
        from prfplan.engine import moves_to_nodes as to_nodes

    return world.grid.node_xy(frame.to_grid(to_nodes(moves)))


def _with_rank(candidate: Candidate) -> Candidate:
    if candidate.rank is not None:
        return candidate
    from prfplan.engine import rank_of_moves

    return replace(candidate, rank=rank_of_moves(candidate.moves))


def _leg_search(world: PlanningWorld, frame: Frame, options: PlanOptions) -> SearchResult:
    objective = get_objective(options.objective)
    lattice = frame.lattice(world.grid)
    if objective.restrict is not None:
        lattice = objective.restrict(world, frame, lattice)
    if options.moves == "multinomial":
        return _multinomial_search(world, frame, lattice, options)
    return _search(lattice, options)


def local_blocked_diagonals(world: PlanningWorld, frame: Frame, lattice) -> np.ndarray:
    """``(n, m)`` bool: local diagonal ``(a, b) -> (a+1, b+1)`` of ``frame`` blocked -- an
    end node is a fault, or the segment comes closer than the required clearance to the
    geometry (for a point robot: enters an obstacle's interior), by the world's checker."""
    m, n = frame.m, frame.n
    if m == 0 or n == 0:
        return np.zeros((n, m), bool)
    bb, aa = np.mgrid[0:n, 0:m]
    low = np.column_stack((aa.ravel(), bb.ravel()))
    p = world.grid.node_xy(frame.to_grid(low))
    q = world.grid.node_xy(frame.to_grid(low + 1))
    points = np.empty((2 * len(p), 2))
    points[0::2], points[1::2] = p, q
    distance = np.asarray(world.clearance.segment_distances(points)[0])[0::2]
    blocked = distance < world.required
    if world.required == 0:
        blocked |= np.asarray(world.clearance.meets_interior(points))[0::2]
    blocked = blocked.reshape(n, m)
    return blocked | lattice.fault[:-1, :-1] | lattice.fault[1:, 1:]


def _multinomial_search(world, frame, lattice, options) -> SearchResult:
    """The single best Up/Right/Diagonal path (exact DP; no sorted vector)."""
    from prfplan.engine.multinomial import best_multinomial_path, feasible_multinomial_count

    t0 = time.perf_counter()
    diagonals = local_blocked_diagonals(world, frame, lattice)
    best = best_multinomial_path(lattice, diagonals, with_rank=True)
    seconds = time.perf_counter() - t0
    nodes = (lattice.m + 1) * (lattice.n + 1)
    exact = options.count_paths is True or (
        options.count_paths == "auto" and nodes <= EXACT_COUNT_MAX_NODES)
    count = feasible_multinomial_count(lattice, diagonals) if exact else None
    chosen = [] if best is None else [Candidate(best.moves, best.vertices, best.rank, ())]
    log10 = float(np.log10(count)) if count else None
    return SearchResult("dp-multinomial", iter(chosen), count, log10, seconds)


def _fit(world, control, options, tolerance, spacing, split: bool) -> CurveFit:
    """The curve over ``control``: a B-spline when asked and certified, else BC-PRF."""
    if options.curve == "bspline":
        from prfplan.curve.bspline import fit_bspline

        fit = fit_bspline(control, world.checker, tolerance, spacing, world.collides_at)
        if fit.ok or not split:
            return fit
    return fit_curve(control, world.checker, tolerance, split=split and options.split,
                     max_spacing=spacing, chunk_edges=CHUNK_EDGES if split else None,
                     reject=world.collides_at)


def _choose(world, frame, search, options, tolerance, spacing):
    """First certified candidate (or best-scored one), else the best candidate split."""
    objective = get_objective(options.objective)
    first: Candidate | None = None
    certified: list[tuple[Candidate, CurveFit]] = []
    tried = 0
    candidates = search.candidates
    if objective.propose is not None and options.moves == "binomial":  # engines are binomial
        proposed = objective.propose(world, frame, frame.lattice(world.grid))
        if proposed is not None:
            from prfplan.engine import moves_to_engine
            from prfplan.ranking import vertex_count

            first_choice = Candidate(np.asarray(proposed, np.uint8), vertex_count(proposed),
                                     None, moves_to_engine(proposed))
            candidates = itertools.chain([first_choice], candidates)
    for candidate in candidates:
        tried += 1
        fit = _fit(world, _control_points(world, frame, candidate.moves), options, tolerance,
                   spacing, split=False)
        first = first or candidate
        if fit.ok:
            certified.append((candidate, fit))
            if objective.score is None:
                break
        if tried >= _max_candidates(options, search):
            break
    if first is None:
        return None, None, tried
    if certified:
        if objective.score is None:
            return (*certified[0], tried)
        scores = [objective.score(fit.pieces, world) for _c, fit in certified]
        return (*certified[int(np.argmin(scores))], tried)  # argmin keeps the earliest tie
    fit = _fit(world, _control_points(world, frame, first.moves), options, tolerance, spacing,
               split=True)
    return first, fit, tried


def _max_candidates(options: PlanOptions, search: SearchResult) -> int:
    if options.max_candidates is not None:
        return options.max_candidates
    return 8 if search.method == "enumerate" else 2


def plan_pair(world: PlanningWorld, start_node, goal_node, options: PlanOptions,
              tolerance: float, spacing: float) -> PairResult:
    """Plan between two grid nodes: one monotone leg (OB-PRF -> V-PRF -> BC-PRF) or, when
    no monotone path exists, several legs along a route, joined with G1 continuity."""
    grid = world.grid
    frame = frame_for(start_node, goal_node)
    start_xy = tuple(grid.node_xy([start_node])[0])
    goal_xy = tuple(grid.node_xy([goal_node])[0])
    if grid.fault[start_node[1], start_node[0]]:
        return PairResult(STATUS_INVALID_START)
    if grid.fault[goal_node[1], goal_node[0]]:
        return PairResult(STATUS_INVALID_GOAL)
    if start_node == goal_node:
        leg = Leg(start_xy, goal_xy, frame.pair, (), 0, np.array([start_xy]), ())
        return PairResult(STATUS_OK, (leg,))
    search = _leg_search(world, frame, options)
    candidate, fit, tried = _choose(world, frame, search, options, tolerance, spacing)
    if candidate is not None:
        if not fit.ok:
            return PairResult(STATUS_NO_PATH, (), (fit,), (search,), (candidate,), tried)
        candidate = _with_rank(candidate)
        nodes = _control_points(world, frame, candidate.moves)
        leg = Leg(start_xy, goal_xy, frame.pair, candidate.engine, candidate.vertices, nodes,
                  fit.pieces)
        return PairResult(STATUS_OK, (leg,), (fit,), (search,), (candidate,), tried)
    if not options.route:
        return PairResult(STATUS_NO_PATH, (), (), (search,), (), tried)
    return _plan_route(world, start_node, goal_node, options, tolerance, spacing, search,
                       tried)


def _world_move(frame: Frame, move: int) -> tuple[str, int]:
    """A local move (0 Up / 1 Right / 2 Diagonal) as ``(axis, sign)`` in the grid."""
    if move == 2:
        return ("xy", frame.sx * 2 + frame.sy)
    return ("y", frame.sy) if move == 0 else ("x", frame.sx)


def _junction_friendly(candidates, frame: Frame, following: Frame | None, arrive,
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
    for candidate in itertools.islice(candidates, limit):
        first = first or candidate
        axis, sign = _world_move(frame, int(candidate.moves[0]))
        if arrive is not None and axis == arrive[0] and sign == -arrive[1]:
            continue
        usable = usable or candidate
        if _world_move(frame, int(candidate.moves[-1]))[0] not in flips:
            return candidate
    return usable or first


def _plan_route(world, start_node, goal_node, options, tolerance, spacing, direct,
                tried) -> PairResult:
    """Several monotone legs along a shortest route (``prfplan.grid.route``)."""
    from prfplan.grid.route import plan_legs

    grid = world.grid
    t_route = time.perf_counter()
    pairs = plan_legs(grid, start_node, goal_node)
    routing = time.perf_counter() - t_route
    if pairs is None:
        return PairResult(STATUS_NO_PATH, (), (), (direct,), (), tried)
    searches, chosen, frames, controls = [], [], [], []
    all_frames = [frame_for(a, b) for a, b in pairs]
    arrive = None  # (axis, sign) of the move that ends the previous leg
    for k, frame in enumerate(all_frames):
        search = _leg_search(world, frame, options)
        following = all_frames[k + 1] if k + 1 < len(all_frames) else None
        candidate = _junction_friendly(search.candidates, frame, following, arrive,
                                       _max_candidates(options, search))
        if candidate is None:  # pragma: no cover - plan_legs guarantees a monotone path
            return PairResult(STATUS_NO_PATH, (), (), tuple(searches), (), tried)
        arrive = _world_move(frame, int(candidate.moves[-1]))
        searches.append(search)
        chosen.append(_with_rank(candidate))
        frames.append(frame)
        controls.append(_control_points(world, frame, candidate.moves))
    # Pieces join at the midpoint of each later leg's first edge: both neighbours are
    # tangent to that edge there, so the whole curve is G1 (SPEC section 1, BC-PRF).
    joins = [0.5 * (c[0] + c[1]) for c in controls[1:]]
    legs, fits = [], []
    for k, control in enumerate(controls):
        points = control if k == 0 else np.vstack((joins[k - 1], control[1:]))
        if k + 1 < len(controls):
            points = np.vstack((points, controls[k + 1][0], joins[k]))
        fit = _fit(world, points, options, tolerance, spacing, split=True)
        if not fit.ok:
            return PairResult(STATUS_NO_PATH, (), (fit,), tuple(searches), tuple(chosen), tried)
        fits.append(fit)
        a, b = pairs[k]
        legs.append(Leg(tuple(grid.node_xy([a])[0]), tuple(grid.node_xy([b])[0]),
                        frames[k].pair, chosen[k].engine, chosen[k].vertices, control,
                        fit.pieces))
    return PairResult(STATUS_OK, tuple(legs), tuple(fits), tuple(searches), tuple(chosen),
                      tried + len(pairs), direct.seconds + routing)


# ---------------------------------------------------------------------------- metrics
def plan(source, start=None, goal=None, **options) -> Plan:
    """Plan with PRF: ``source`` is a :class:`~prfplan.world.scenario.Scenario`, a scenario
    YAML path or a :class:`~prfplan.grid.Grid`; ``start``/``goal`` are world points (m)
    on grid nodes (required for a Grid, optional overrides for a scenario).

    Options are the fields of :class:`PlanOptions`.  Returns a :class:`Plan` whose
    ``status`` is ``ok`` or a failure word; ``metrics`` has the same keys as the JSON.
    """
    t_begin = time.perf_counter()
    allowed = set(PlanOptions.__dataclass_fields__) | {"robot"}
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise InputError(f"plan: unknown option {unknown[0]!r}; expected one of {sorted(allowed)}")
    robot = options.pop("robot", None)
    opts = PlanOptions(**options)
    world = resolve_world(source, start, goal, robot)
    grid = world.grid
    tolerance = opts.tolerance if opts.tolerance is not None else min(grid.cell / 20.0, 0.01)
    spacing = opts.sample_spacing if opts.sample_spacing is not None else grid.cell / 4.0
    names = ["start"] + [f"waypoint {k}" for k in range(1, len(world.route) - 1)] + ["goal"]
    nodes_of_route = [grid.node_of(p, name) for p, name in zip(world.route, names, strict=True)]

    legs: list[Leg] = []
    results: list[PairResult] = []
    status = STATUS_OK
    for k, (a, b) in enumerate(zip(nodes_of_route[:-1], nodes_of_route[1:], strict=True)):
        result = plan_pair(world, a, b, opts, tolerance, spacing)
        if result.status == STATUS_INVALID_START and k > 0:
            result = replace(result, status=STATUS_INVALID_GOAL)
        results.append(result)
        if result.status != STATUS_OK:
            status = result.status
            break
        legs.extend(result.legs)

    pieces = [p for leg in legs for p in leg.pieces]
    fits = [f for r in results for f in r.fits]
    if status == STATUS_OK and pieces:
        curve = join_samples([pts for f in fits for pts in f.samples])
    elif status == STATUS_OK:
        curve = np.array([world.route[0]], float)
    else:
        curve = np.empty((0, 2))
    nodes = _join_nodes(legs) if status == STATUS_OK else np.empty((0, 2))
    searches = [s for r in results for s in r.searches]
    chosen = [c for r in results for c in r.candidates]
    ok = status == STATUS_OK
    shape = [piece_metrics(p) for p in pieces] if ok else []
    methods = sorted({s.method for s in searches})
    metrics = {
        "name": world.name,
        "method": methods[0] if len(methods) == 1 else methods,
        "legs": len(legs),
        "direction_pair": legs[0].pair if len(legs) == 1 else [leg.pair for leg in legs],
        "engines": [list(leg.engine) for leg in legs],
        "index": chosen[0].rank + 1 if len(chosen) == 1 and ok else None,
        "vertices": int(sum(leg.vertices for leg in legs)) if ok else None,
        "diagonals": int(sum(int(np.count_nonzero(c.moves == 2)) for c in chosen)),
        "moves": ["".join(map(str, c.moves.tolist())) for c in chosen]
        if opts.moves == "multinomial" else None,
        "feasible_paths": _sum_or_none([s.feasible_paths for s in searches]) if ok else 0,
        "feasible_paths_log10": searches[0].feasible_paths_log10 if len(searches) == 1 else None,
        "candidates_tried": int(sum(r.tried for r in results)),
        "pieces": len(pieces),
        "polyline_pieces": int(sum(len(f.polyline_pieces) for f in fits)),
        "curve": _one_or_list([f.kind for f in fits]),
        "curve_length": float(sum(length for length, _k in shape)) if ok else None,
        "max_curvature": float(max((k for _l, k in shape), default=0.0)) if ok else None,
        "min_clearance": float(min((f.min_clearance for f in fits), default=float("inf"))),
        "required_clearance": world.required,
        "collision_free": bool(ok and all(f.ok for f in fits)),
        "search_seconds": float(sum(s.seconds for s in searches)
                                + sum(r.extra_seconds for r in results)),
    }
    metrics["plan_seconds"] = time.perf_counter() - t_begin
    engine = legs[0].engine if len(legs) == 1 and status == STATUS_OK else None
    if engine == () and len(legs[0].nodes) > 1:  # diagonal moves have no PRF engine
        engine = None
    return Plan(status, engine, nodes, curve, tuple(legs), metrics)


def _one_or_list(values):
    unique = sorted(set(values))
    if not unique:
        return None
    return unique[0] if len(unique) == 1 else list(values)


def _sum_or_none(values):
    if not values or any(v is None for v in values):
        return None
    return int(sum(values))


def _join_nodes(legs) -> np.ndarray:
    chunks = []
    for k, leg in enumerate(legs):
        chunks.append(leg.nodes if k == 0 else leg.nodes[1:])
    return np.vstack(chunks) if chunks else np.empty((0, 2))
