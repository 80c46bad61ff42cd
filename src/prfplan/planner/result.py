"""What :func:`prfplan.planner.plan` returns: :class:`Plan`, its :class:`Leg` s, the
:class:`PlanStatus` and the typed :class:`PlanMetrics` (the JSON ``metrics`` object)."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields
from enum import Enum
from typing import Any

import numpy as np

from prfplan.curve.bcprf import CurveFit
from prfplan.curve.bezier import BezierCurve
from prfplan.io import to_jsonable
from prfplan.planner.search import Candidate, SearchResult


class PlanStatus(str, Enum):
    """How a plan ended.  A ``str``: ``PlanStatus.OK == "ok"`` and ``str()`` is the word."""

    OK = "ok"
    NO_PATH = "no_path"
    INVALID_START = "invalid_start"
    INVALID_GOAL = "invalid_goal"

    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:
        return format(self.value, spec)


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
class PlanMetrics(Mapping[str, Any]):
    """The metrics of one plan, with the JSON keys of ``prfplan plan --json``.

    A read-only mapping too (``metrics["curve_length"]``, ``.get``, ``.items()``), in the
    JSON key order.  Types never change between calls; ``None`` marks "not defined":

    * ``name``: the scenario's name ('' for a grid or map source).
    * ``method``: ``enumerate``, ``dp`` or ``dp-multinomial``; a sorted list when the legs
      of a route were searched by different methods; ``[]`` if nothing was searched.
    * ``legs``: number of monotone legs (0 when planning failed).
    * ``direction_pair``: the leg's pair (``"up/right"`` ...) for one leg, else a list.
    * ``engines``: each leg's PRF engine (``[]`` for a multinomial leg).
    * ``index``: the paper's 1-based PRF index of the one chosen path; ``None`` for a route
      of several legs or a failed plan.
    * ``vertices``: total vertices (turns) of the chosen paths; ``None`` on failure.
    * ``diagonals``: diagonal moves of the chosen paths (0 for binomial moves).
    * ``moves``: the chosen move strings (``"0102..."``) for ``moves="multinomial"``, else
      ``None``.
    * ``feasible_paths``: exact number of feasible monotone paths (summed over legs);
      ``None`` when not counted (too big, or ``count_paths=False``); 0 on failure.
    * ``feasible_paths_log10``: its log10 for a single search, else ``None``.
    * ``candidates_tried``: candidate paths fitted as one curve (plus one per route leg).
    * ``pieces`` / ``polyline_pieces``: curve pieces; pieces that fell back to a polyline.
    * ``curve``: ``bezier`` / ``bspline`` / ``smooth``, a list when legs differ, ``None``
      without fits (``bezier`` when a ``smooth`` curve fell back to BC-PRF).
    * ``curve_length`` (m), ``max_curvature`` (1/m): ``None`` on failure; ``max_curvature``
      is ``inf`` (JSON ``null``) when the curve has a corner.
    * ``min_clearance`` (m): certified gap between the robot's circle (its radius, margin
      not included) and the obstacles along the curve, the same quantity as the
      simulator's ``min_clearance`` (``inf`` without obstacles or fits).
    * ``required_clearance`` (m): the robot's radius + margin planned for.
    * ``collision_free``: the plan is ok and every piece was certified.
    * ``search_seconds``, ``plan_seconds`` (s): time in the path searches and in all.
    * ``turn_radius_met``: for ``curve="smooth"``, every blend of the returned smooth
      curve honours ``min_turn_radius`` (False when it fell back to BC-PRF); ``None`` for
      the other curve types.
    * ``legs_from``: ``optimal`` when every pair was cut into legs along the exact
      Euclidean optimum (``legs="optimal"``), else ``manhattan`` (the default legs, or
      ``legs="optimal"`` on a grid too large for the exact optimum or where it failed).
    * ``start_node`` / ``goal_node``: world xy (m) of the grid nodes the plan was searched
      from / to (the given points themselves when they are nodes; see
      :mod:`prfplan.planner.anywhere`); ``None`` when no node was found (``invalid_start``
      / ``invalid_goal``).
    * ``heading_met``: ``start_heading`` / ``goal_heading`` were both matched by the
      curve's tangent at its ends; ``None`` when no heading was asked.
    * ``corners``: joins of consecutive pieces where the tangent jumps (G1 broken), such as
      a turn in place where a polyline fallback or a corner piece meets the next piece.
    """

    name: str
    method: str | list[str]
    legs: int
    direction_pair: str | list[str]
    engines: list[list[int]]
    index: int | None
    vertices: int | None
    diagonals: int
    moves: list[str] | None
    feasible_paths: int | None
    feasible_paths_log10: float | None
    candidates_tried: int
    pieces: int
    polyline_pieces: int
    curve: str | list[str] | None
    curve_length: float | None
    max_curvature: float | None
    min_clearance: float
    required_clearance: float
    collision_free: bool
    search_seconds: float
    plan_seconds: float
    turn_radius_met: bool | None = None
    legs_from: str = "manhattan"
    start_node: tuple[float, float] | None = None
    goal_node: tuple[float, float] | None = None
    heading_met: bool | None = None
    corners: int = 0

    def __getitem__(self, key: str) -> Any:
        if key not in _METRIC_KEYS:
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self) -> Iterator[str]:
        return iter(_METRIC_KEYS)

    def __len__(self) -> int:
        return len(_METRIC_KEYS)

    def to_dict(self) -> dict[str, Any]:
        """A plain dict of the fields (Python values, ``inf`` kept)."""
        return {key: getattr(self, key) for key in _METRIC_KEYS}

    def to_json(self) -> dict[str, Any]:
        """The JSON ``metrics`` object (``inf`` sanitised by :func:`prfplan.io.to_jsonable`)."""
        return to_jsonable(self.to_dict())


_METRIC_KEYS: tuple[str, ...] = tuple(f.name for f in fields(PlanMetrics))


@dataclass(frozen=True)
class Plan:
    """A planning result.  ``nodes`` (K, 2) and ``curve`` (S, 2) are world xy in metres."""

    status: PlanStatus
    engine: tuple[int, ...] | None
    nodes: np.ndarray = field(repr=False)
    curve: np.ndarray = field(repr=False)
    legs: tuple[Leg, ...]
    metrics: PlanMetrics
    #: the ``smooth`` curve's pieces when it was certified (the legs keep BC-PRF's)
    smooth_pieces: tuple[BezierCurve, ...] | None = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        return self.status == PlanStatus.OK

    @property
    def pieces(self) -> tuple[BezierCurve, ...]:
        """The returned curve's pieces: the smooth curve's, else the legs' (BC-PRF)."""
        if self.smooth_pieces is not None:
            return self.smooth_pieces
        return tuple(p for leg in self.legs for p in leg.pieces)

    def to_json(self) -> dict[str, Any]:
        """The ``prfplan plan --json`` document."""
        return {
            "status": str(self.status),
            "engine": list(self.engine) if self.engine is not None else None,
            "nodes": np.asarray(self.nodes, float).tolist(),
            "curve": np.asarray(self.curve, float).tolist(),
            "metrics": self.metrics.to_json(),
        }

    # ------------------------------------------------------------------ exports (SPEC 6)
    def path_table(self) -> Any:
        """The :class:`prfplan.export.PathTable` of :attr:`curve`: yaw (rad) from the
        pieces' tangents, arc length ``s`` (m) and curvature (1/m) at each sample."""
        from prfplan.export import path_table

        return path_table(self.curve, self.pieces)

    def trajectory(self, robot: object = None, dt: float = 0.05) -> Any:
        """Timed samples (:class:`prfplan.export.Trajectory`: ``t`` s, ``x``, ``y`` m,
        ``yaw`` rad, ``v`` m/s, ``omega`` rad/s) of the curve, every ``dt`` s along the
        minimum-time profile under ``robot``'s wheel limits (a scenario
        :class:`~prfplan.world.scenario.Robot`, a ``DiffDrive``; default robot for
        ``None``), from rest to rest."""
        from prfplan.export import timed_samples

        return timed_samples(self.path_table(), robot, dt)

    def to_csv(self, path: Any, trajectory: Any = None) -> None:
        """Write ``x,y,yaw,s,curvature`` CSV of the curve to ``path`` (whole or nothing);
        with a :meth:`trajectory` given, its ``t,x,y,yaw,v,omega`` instead."""
        from prfplan.export import path_csv, trajectory_csv
        from prfplan.io import atomic_write_text

        text = path_csv(self.path_table()) if trajectory is None else trajectory_csv(trajectory)
        atomic_write_text(path, text)

    def to_nav_path(self, path: Any, frame_id: str = "map") -> None:
        """Write the curve as ROS 2 ``nav_msgs/msg/Path`` YAML (as ``ros2 topic echo``
        prints it) to ``path``: one pose per sample, a pure-yaw unit quaternion
        following the tangent, headers in ``frame_id`` stamped 0."""
        from prfplan.export import nav_path_yaml
        from prfplan.io import atomic_write_text

        table = self.path_table()
        atomic_write_text(path, nav_path_yaml(table.points, table.yaw, frame_id))

    def to_mcap(self, path: Any, frame_id: str = "map", trajectory: Any = None) -> None:
        """Write an MCAP file with the curve on ``/plan`` (``nav_msgs/msg/Path``, log time
        0) and, with a :meth:`trajectory` given, one ``/odom`` per timed sample."""
        from prfplan.export import RosLog, write_mcap

        table = self.path_table()
        write_mcap(path, RosLog(plans=[(0.0, table.points, table.yaw)], odometry=trajectory,
                                frame_id=frame_id))


@dataclass(frozen=True, eq=False)
class PairResult:
    """How one pair of consecutive route points was planned (one or several legs)."""

    status: PlanStatus
    legs: tuple[Leg, ...] = ()
    fits: tuple[CurveFit, ...] = ()
    searches: tuple[SearchResult, ...] = ()
    candidates: tuple[Candidate, ...] = ()
    tried: int = 0
    extra_seconds: float = 0.0  # searches that found nothing (the direct box of a route)
    legs_from: str = "manhattan"  # what cut the pair into legs: "manhattan" or "optimal"
