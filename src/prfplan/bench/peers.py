"""Baseline planners ("peers") behind one small registry, for :mod:`prfplan.bench.suite`.

Every peer answers the same question on an occupancy grid ``occupied[y, x]`` (True where
blocked, row 0 = lowest row, ``docs/ARCHITECTURE.md``): a path from cell ``start = (i, j)``
to cell ``goal = (i, j)`` (``i`` = column = x, ``j`` = row = y), returned as ``(K, 2)``
float points ``(x, y)`` in **cell units** (cell ``(i, j)`` is at ``(i, j)``), or ``None``
when the peer found no path.

Two ways to call a peer:

* ``PEERS[name](occupied, start, goal)`` -- one-shot (setup + query), for convenience.
* ``solver = PEERS[name].prepare(occupied, diagonal=...)`` then ``solver(start, goal)`` --
  what the suite times: ``prepare`` does the work a user does **once per map** (building
  the peer's grid object / weight array, JIT warm-up), ``solver.prepare_query(start, goal)``
  (optional) the per-query work that is not the search itself (prfplan-dp: slicing the
  lattice of the start/goal box), and ``solver(start, goal)`` the timed query.

Peers whose package is missing are still listed with ``available = False`` and a
``reason``; nothing here raises on import.  Peers:

========================  =================================================================
``prfplan``               ``prfplan.plan()`` end to end with its defaults (``auto``: smooth
                          curves on optimal legs up to 300,000 nodes, the paper's pipeline
                          above); ``solver.last_plan`` keeps the :class:`~prfplan.Plan`.
``prfplan-paper``         the paper's pipeline (OB-PRF -> DP -> BC-PRF verified curve,
                          ``curve="bezier", legs="manhattan"``).
``prfplan-smooth``        ``curve="smooth"`` on the paper's Manhattan legs (G2 blends).
``prfplan-optimal``       ``curve="smooth"`` with ``legs="optimal"`` (legs cut along the
                          exact Euclidean optimum).
``prfplan-dp``            the raw DP :func:`prfplan.engine.dp.best_path` on the lattice of
                          the start/goal box (monotone paths only, no curve).
``pyastar2d``             A* in C++ (pyastar2d's ``astar_path``, the whole public call),
                          4- or 8-connected (8: corner cutting allowed by pyastar2d,
                          diagonal cost = cell weight).
``pathfinding``           A* in pure Python (``pathfinding``), 4-connected or 8-connected
                          without corner cutting (``DiagonalMovement.only_when_no_obstacle``).
``pmp-astar``             python-motion-planning A* (8-connected, no corner cutting unless
                          ``diagonal=False``: 4-connected).
``pmp-theta``             python-motion-planning Theta* (any-angle, line-of-sight checks).
``astar-los``             octile-optimal 8-connected A* + greedy exact line-of-sight
                          shortcut, implemented here (:mod:`prfplan.bench.baselines`, numba).
``ompl-rrtstar``          OMPL 2 RRT* in the continuous plane, a fixed time budget
                          (anytime: its time is the budget), validity = cell lookup.
========================  =================================================================
"""

from __future__ import annotations

import importlib
import importlib.metadata
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from prfplan.errors import InputError
from prfplan.grid.frames import Frame, frame_for
from prfplan.grid.lattice import Grid, Lattice

__all__ = ["Peer", "PEERS", "available_peers", "peer_versions"]

Points = np.ndarray  # (K, 2) float (x, y) in cell units


def _version(dist: str) -> str | None:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return None


def _importable(module: str) -> tuple[bool, str | None]:
    try:
        importlib.import_module(module)
    except Exception as exc:  # noqa: BLE001 - any import failure means "not available"
        return False, f"{module} not importable: {type(exc).__name__}: {exc}"
    return True, None


@dataclass
class Peer:
    """One baseline planner.

    ``prepare(occupied, diagonal=..., **kw) -> solver``; ``solver(start, goal) -> points|None``.
    ``max_cells`` / ``max_queries`` are the suite's default limits for slow peers (pure
    Python or anytime): cases larger than ``max_cells`` are recorded as ``skipped`` and at
    most ``max_queries`` queries per map are run.  ``anytime``: the peer runs for a fixed
    budget (timing = budget; one repeat).
    """

    name: str
    algorithm: str
    package: str  # distribution name on PyPI
    module: str  # module that must import
    prepare_fn: Callable = field(repr=False)
    language: str = "python"
    diagonal_default: bool = False
    #: the solver returns a prfplan curve (``solver.last_plan``): records carry the curve's
    #: length and quality, not a polyline's
    curve: bool = False
    max_cells: int | None = None
    max_queries: int | None = None
    anytime: bool = False
    _available: bool | None = field(default=None, repr=False)
    _reason: str | None = field(default=None, repr=False)

    @property
    def available(self) -> bool:
        if self._available is None:
            self._available, self._reason = _importable(self.module)
        return self._available

    @property
    def reason(self) -> str | None:
        """Why the peer is unavailable (``None`` when it is available)."""
        _ = self.available
        return self._reason

    @property
    def version(self) -> str | None:
        return _version(self.package)

    def prepare(self, occupied, *, diagonal: bool | None = None, **options):
        """The once-per-map setup; returns ``solver(start, goal) -> points or None``."""
        if not self.available:
            raise RuntimeError(f"peer {self.name!r} is not available: {self.reason}")
        occ = np.ascontiguousarray(np.asarray(occupied, dtype=bool))
        if occ.ndim != 2:
            raise InputError(f"occupied: expected a 2-D array [y, x], found shape {occ.shape}")
        diag = self.diagonal_default if diagonal is None else bool(diagonal)
        return self.prepare_fn(occ, diag, **options)

    def __call__(self, occupied, start, goal, *, diagonal: bool | None = None, **options):
        solver = self.prepare(occupied, diagonal=diagonal, **options)
        hook = getattr(solver, "prepare_query", None)
        if hook is not None:
            hook(start, goal)
        return solver(start, goal)


def _cells(start, goal) -> tuple[tuple[int, int], tuple[int, int]]:
    s = (int(start[0]), int(start[1]))
    g = (int(goal[0]), int(goal[1]))
    return s, g


# ------------------------------------------------------------------------------ prfplan
class _PrfplanSolver:
    """``prfplan.plan()`` on a Grid; returns the plan's nodes in cell units."""

    def __init__(self, occ: np.ndarray, diagonal: bool, grid=None, plan_options=None):
        from prfplan.grid.lattice import Grid

        self.grid = grid if grid is not None else Grid.from_occupancy(occ)
        self.options = dict(plan_options or {})
        self.last_plan = None
        self._origin = np.asarray(self.grid.origin, float)
        self._cell = float(self.grid.cell)

    def world(self, node) -> tuple[float, float]:
        xy = self.grid.node_xy([node])[0]
        return float(xy[0]), float(xy[1])

    def to_cells(self, xy) -> np.ndarray:
        return (np.asarray(xy, float).reshape(-1, 2) - self._origin) / self._cell

    def __call__(self, start, goal):
        from prfplan.planner import plan

        s, g = _cells(start, goal)
        result = plan(self.grid, self.world(s), self.world(g), **self.options)
        self.last_plan = result
        if not result.ok:
            return None
        return self.to_cells(result.nodes)


def _prepare_prfplan(occ, diagonal, grid=None, plan_options=None):
    solver = _PrfplanSolver(occ, diagonal, grid, plan_options)
    _warm_prfplan()
    return solver


def _prepare_prfplan_paper(occ, diagonal, grid=None, plan_options=None):
    return _prepare_prfplan(occ, diagonal, grid, {**(plan_options or {}), "curve": "bezier",
                                                  "legs": "manhattan"})


def _prepare_prfplan_optimal(occ, diagonal, grid=None, plan_options=None):
    return _prepare_prfplan_smooth(occ, diagonal, grid, {**(plan_options or {}),
                                                        "legs": "optimal"})


def _prepare_prfplan_smooth(occ, diagonal, grid=None, plan_options=None):
    options = {"legs": "manhattan", **(plan_options or {}), "curve": "smooth"}
    solver = _PrfplanSolver(occ, diagonal, grid, options)
    _warm_prfplan()  # the smooth curve's kernels too
    return solver


def _prepare_astar_los(occ, diagonal, **options):
    from prfplan.bench.baselines import prepare_astar_los

    return prepare_astar_los(occ, diagonal, **options)


_WARM = {"prfplan": False}


def _warm_prfplan() -> None:
    """Set numba up and load the planner's kernels once
    (:func:`prfplan.planner.warmup.warm_planner`): that is the process's start-up
    (``prfplan bench core`` times it apart), not a query cost."""
    if _WARM["prfplan"]:
        return
    from prfplan.planner.warmup import warm_planner

    warm_planner()
    _WARM["prfplan"] = True


class _DPSolver:
    """The raw DP best path of the start/goal box (monotone only)."""

    def __init__(self, occ: np.ndarray, grid=None):
        self.grid = grid if grid is not None else Grid.from_occupancy(occ)
        self._key: tuple[tuple[int, int], tuple[int, int]] | None = None
        self._lattice: Lattice | None = None
        self._frame: Frame | None = None
        self.last_vertices = None

    def prepare_query(self, start, goal) -> None:
        s, g = _cells(start, goal)
        if self._key != (s, g):
            self._frame = frame_for(s, g)
            self._lattice = self._frame.lattice(self.grid)
            self._key = (s, g)

    def __call__(self, start, goal):
        from prfplan.engine import dp

        self.prepare_query(start, goal)
        best = dp.best_path(self._lattice)
        if best is None:
            self.last_vertices = None
            return None
        self.last_vertices = int(best.vertices)
        return self._frame.to_grid(dp.path_nodes(best.moves)).astype(float)


def _prepare_dp(occ, diagonal, grid=None, **_):
    _warm_prfplan()
    return _DPSolver(occ, grid)


# ------------------------------------------------------------------------------ pyastar2d
class _PyAstarSolver:
    """pyastar2d's public ``astar_path`` call, as a user makes it: the timed query includes
    its checks and its copy of the weights (the peer's whole call, like ``plan()``)."""

    def __init__(self, occ: np.ndarray, diagonal: bool):
        import pyastar2d

        self._astar_path = pyastar2d.astar_path
        self.weights = np.where(occ, np.inf, 1.0).astype(np.float32)  # [row, col]
        self.diagonal = diagonal

    def __call__(self, start, goal):
        (si, sj), (gi, gj) = _cells(start, goal)
        path = self._astar_path(self.weights, (sj, si), (gj, gi), allow_diagonal=self.diagonal)
        if path is None:
            return None
        path = np.asarray(path)  # rows of (row, col)
        return path[:, ::-1].astype(float)


def _prepare_pyastar(occ, diagonal, **_):
    return _PyAstarSolver(occ, diagonal)


# ------------------------------------------------------------------------------ pathfinding
class _PathfindingSolver:
    def __init__(self, occ: np.ndarray, diagonal: bool):
        from pathfinding.core.diagonal_movement import DiagonalMovement
        from pathfinding.core.grid import Grid as PFGrid
        from pathfinding.finder.a_star import AStarFinder

        self.grid = PFGrid(matrix=(~occ).astype(np.int8).tolist())  # matrix[y][x], 1 = walkable
        move = DiagonalMovement.only_when_no_obstacle if diagonal else DiagonalMovement.never
        self.finder = AStarFinder(diagonal_movement=move)

    def __call__(self, start, goal):
        (si, sj), (gi, gj) = _cells(start, goal)
        self.grid.cleanup()  # required between searches on one grid: part of a query
        path, _runs = self.finder.find_path(self.grid.node(si, sj), self.grid.node(gi, gj),
                                            self.grid)
        if not path:
            return None
        return np.array([(n.x, n.y) for n in path], float)


def _prepare_pathfinding(occ, diagonal, **_):
    return _PathfindingSolver(occ, diagonal)


# ------------------------------------------------------------ python-motion-planning
class _PMPSolver:
    def __init__(self, occ: np.ndarray, diagonal: bool, algorithm: str):
        import python_motion_planning as pmp

        h, w = occ.shape
        types = np.where(occ.T, pmp.TYPES.OBSTACLE, pmp.TYPES.FREE).astype(np.int8)  # [x, y]
        self.map = pmp.Grid(bounds=[[0, w], [0, h]], resolution=1.0, type_map=types)
        cls = pmp.AStar if algorithm == "astar" else pmp.ThetaStar
        # The planner constructor computes the map's ESDF (once per map): setup.
        self.planner = cls(map_=self.map, start=(0, 0), goal=(0, 0), diagonal=diagonal)

    def __call__(self, start, goal):
        s, g = _cells(start, goal)
        self.planner.start, self.planner.goal = s, g
        path, info = self.planner.plan()
        if not info.get("success") or not path:
            return None
        return np.asarray(path, float).reshape(-1, 2)


_PMP_WARM: set[str] = set()


def _prepare_pmp(algorithm: str):
    def prepare(occ, diagonal, **_):
        if algorithm not in _PMP_WARM:  # numba kernels of the package: compile once
            _PMPSolver(np.zeros((8, 8), bool), diagonal, algorithm)((0, 0), (7, 7))
            _PMP_WARM.add(algorithm)
        return _PMPSolver(occ, diagonal, algorithm)

    return prepare


# ------------------------------------------------------------------------------ OMPL
class _OMPLSolver:
    """RRT* in the plane ``[-0.5, W - 0.5] x [-0.5, H - 0.5]``; a state is valid iff the
    cell containing it is free.  Motions are checked at ``resolution`` cells (OMPL's
    discrete motion validator), so a motion may clip a blocked corner between checks --
    the suite's independent re-check reports it."""

    def __init__(self, occ: np.ndarray, budget: float = 0.5, resolution: float = 0.2,
                 goal_tolerance: float = 0.5):
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou

        ou.setLogLevel(ou.LOG_NONE)
        h, w = occ.shape
        self.budget = float(budget)
        self.goal_tolerance = float(goal_tolerance)
        self.space = ob.RealVectorStateSpace(2)
        bounds = ob.RealVectorBounds(2)
        bounds.setLow(0, -0.5)
        bounds.setHigh(0, w - 0.5)
        bounds.setLow(1, -0.5)
        bounds.setHigh(1, h - 0.5)
        self.space.setBounds(bounds)
        self.setup = og.SimpleSetup(self.space)
        free = ~occ

        def valid(state) -> bool:
            i, j = int(state[0] + 0.5), int(state[1] + 0.5)
            return 0 <= i < w and 0 <= j < h and bool(free[j, i])

        self._valid = valid  # keep a reference for the C++ side
        self.setup.setStateValidityChecker(valid)
        si = self.setup.getSpaceInformation()
        extent = float(np.hypot(w, h))
        si.setStateValidityCheckingResolution(min(1.0, resolution / extent))
        self.setup.setPlanner(og.RRTstar(si))
        self._start = self.space.allocState()
        self._goal = self.space.allocState()

    def __call__(self, start, goal):
        s, g = _cells(start, goal)
        self.setup.clear()
        self._start[0], self._start[1] = float(s[0]), float(s[1])
        self._goal[0], self._goal[1] = float(g[0]), float(g[1])
        self.setup.setStartAndGoalStates(self._start, self._goal, self.goal_tolerance)
        self.setup.solve(self.budget)
        if not self.setup.haveExactSolutionPath():
            return None
        path = self.setup.getSolutionPath()
        pts = np.array([[path.getState(k)[0], path.getState(k)[1]]
                        for k in range(path.getStateCount())], float)
        if len(pts) and not np.allclose(pts[-1], g):
            pts = np.vstack([pts, [float(g[0]), float(g[1])]])  # inside the goal tolerance
        return pts


def _prepare_ompl(occ, diagonal, budget: float = 0.5, **_):
    return _OMPLSolver(occ, budget=budget)


# ------------------------------------------------------------------------------ registry
def _registry() -> dict[str, Peer]:
    peers = [
        Peer("prfplan", "prfplan.plan() defaults (auto: on maps up to 300k nodes smooth "
             "on optimal legs, else BC-PRF)", "prfplan", "prfplan.planner", _prepare_prfplan,
             language="python+numba", curve=True),
        Peer("prfplan-paper", "BC-PRF, the paper's pipeline (DP + verified Bezier curve)",
             "prfplan", "prfplan.planner", _prepare_prfplan_paper, language="python+numba",
             curve=True),
        Peer("prfplan-smooth", "BC-PRF, smooth curve (curve='smooth')", "prfplan",
             "prfplan.planner", _prepare_prfplan_smooth, language="python+numba",
             curve=True),
        Peer("prfplan-optimal", "BC-PRF legs along the exact optimum, smooth curve",
             "prfplan", "prfplan.planner", _prepare_prfplan_optimal, language="python+numba",
             curve=True),
        Peer("prfplan-dp", "PRF DP best path (monotone)", "prfplan", "prfplan.engine.dp",
             _prepare_dp, language="python+numba"),
        Peer("pyastar2d", "A*", "pyastar2d", "pyastar2d", _prepare_pyastar, language="c++"),
        Peer("astar-los", "A* (octile, 8-conn.) + line-of-sight shortcut", "prfplan",
             "prfplan.bench.baselines", _prepare_astar_los, language="python+numba"),
        Peer("pathfinding", "A*", "pathfinding", "pathfinding.finder.a_star",
             _prepare_pathfinding, max_cells=400_000, max_queries=50),
        Peer("pmp-astar", "A*", "python-motion-planning", "python_motion_planning",
             _prepare_pmp("astar"), diagonal_default=True, max_cells=70_000, max_queries=5),
        Peer("pmp-theta", "Theta*", "python-motion-planning", "python_motion_planning",
             _prepare_pmp("theta"), diagonal_default=True, max_cells=70_000, max_queries=5),
        Peer("ompl-rrtstar", "RRT* (0.5 s budget)", "ompl", "ompl.geometric", _prepare_ompl,
             language="c++", diagonal_default=True, max_queries=5, anytime=True),
    ]
    return {p.name: p for p in peers}


#: name -> :class:`Peer`; call ``PEERS[name](occupied, start, goal)`` or ``.prepare(...)``.
PEERS: dict[str, Peer] = _registry()


def available_peers(names=None) -> list[str]:
    """Names (in registry order) of the peers whose packages import."""
    wanted = list(PEERS) if names is None else list(names)
    return [n for n in wanted if n in PEERS and PEERS[n].available]


def peer_versions() -> dict[str, str | None]:
    """Installed version of each peer's package (``None`` when missing)."""
    return {name: (peer.version if peer.available else None) for name, peer in PEERS.items()}
