"""The outcome of a simulation run (PRF closed loop or the Bug2 baseline).

:class:`RunStatus` says how the run ended, :class:`SimEvent` is one logged event and
:class:`SimResult` the whole run; ``SimResult.to_json()`` is the ``prfplan simulate --json``
document (SPEC section 3).  This module sits at the bottom of :mod:`prfplan.sim` after the
world and the camera: both simulators build these.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np

from prfplan.io import to_jsonable

__all__ = ["RunStatus", "SimEvent", "SimResult"]


class RunStatus(str, Enum):
    """How a run ended.  A ``str``: each member equals its plain name (``"reached"``), and
    ``str()`` / f-strings / JSON give that name."""

    REACHED = "reached"
    COLLISION = "collision"
    TIMEOUT = "timeout"
    NO_PATH = "no_path"

    def __str__(self) -> str:
        return str(self.value)


@dataclass(frozen=True)
class SimEvent:
    """Something that happened at time ``t`` (s): ``kind`` (e.g. ``detected``, ``replan``,
    ``collision``; see the simulators' event kinds) and its ``data`` (JSON-able: obstacle
    index, position, reason, ...)."""

    t: float
    kind: str
    data: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {"t": float(self.t), "kind": self.kind, **to_jsonable(self.data)}


@dataclass(frozen=True, eq=False)
class SimResult:
    """The outcome of a simulation (see :func:`prfplan.sim.simulate`).

    ``status``: a :class:`RunStatus` (a plain status string is converted).
    ``trajectory``: dict of equal-length float arrays ``t, x, y, theta, v, omega, wl, wr``
    (one row per control step: the state at ``t`` and the command applied from ``t``).
    ``events``: :class:`SimEvent` in time order.  ``plans``: ``(t, path (S, 2))`` for each
    path the robot set out on (the first at ``t = 0``).  ``detections``: ``(t, obstacle,
    x, y)`` with the nearest point of the obstacle the camera saw first.  ``metrics``:
    the run's numbers (keys documented by each simulator).
    """

    status: RunStatus
    trajectory: dict[str, np.ndarray] = field(repr=False)
    events: tuple[SimEvent, ...] = ()
    plans: tuple[tuple[float, np.ndarray], ...] = field(default=(), repr=False)
    detections: tuple[tuple[float, int, float, float], ...] = ()
    metrics: dict[str, Any] = field(default_factory=dict)
    scenario: Any = field(default=None, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "status", RunStatus(self.status))

    @property
    def reached(self) -> bool:
        return self.status == RunStatus.REACHED

    def events_of(self, kind: str) -> list[SimEvent]:
        """The events of one kind, in time order."""
        return [e for e in self.events if e.kind == kind]

    @property
    def xy(self) -> np.ndarray:
        """``(T, 2)`` driven positions."""
        return np.column_stack([self.trajectory["x"], self.trajectory["y"]])

    def to_json(self) -> dict[str, Any]:
        """The ``prfplan simulate --json`` document (SPEC section 3)."""
        return {
            "status": self.status.value,
            "trajectory": {k: np.asarray(self.trajectory[k], float).tolist()
                           for k in ("t", "x", "y", "theta", "v", "omega")},
            "events": [e.to_json() for e in self.events],
            "metrics": to_jsonable(self.metrics),
        }

    # ------------------------------------------------------------------ exports (SPEC 6)
    def timed_samples(self) -> Any:
        """The driven trajectory as :class:`prfplan.export.Trajectory` (``t`` s, ``x``,
        ``y`` m, ``yaw`` = ``theta`` rad, ``v`` m/s, ``omega`` rad/s)."""
        from prfplan.export import Trajectory

        return Trajectory.from_columns(self.trajectory)

    def to_csv(self, path: Any) -> None:
        """Write the driven trajectory as ``t,x,y,yaw,v,omega`` CSV (whole or nothing)."""
        from prfplan.export import trajectory_csv
        from prfplan.io import atomic_write_text

        atomic_write_text(path, trajectory_csv(self.timed_samples()))

    def to_nav_path(self, path: Any, frame_id: str = "map") -> None:
        """Write the driven path as ROS 2 ``nav_msgs/msg/Path`` YAML: one pose per
        trajectory sample (pure-yaw quaternion of ``theta``) stamped with its sim time."""
        from prfplan.export import nav_path_yaml
        from prfplan.io import atomic_write_text

        tr = self.timed_samples()
        points = np.column_stack([tr.x, tr.y])
        atomic_write_text(path, nav_path_yaml(points, tr.yaw, frame_id, 0.0, tr.t))

    def to_mcap(self, path: Any, frame_id: str = "map") -> None:
        """Write the run as an MCAP file of ROS 2 messages: ``/plan`` (each path set out
        on, at its time; yaw from the path's chords), ``/odom`` (one per trajectory
        sample, log time = sim time), ``/obstacles`` (the scenario's obstacles as
        LINE_STRIP markers, at 0 and whenever one appears or vanishes) and ``/events``
        (each event as JSON text at its time)."""
        import json

        from prfplan.export import ObstacleOutline, RosLog, path_table, write_mcap

        plans = []
        for t, points in self.plans:
            table = path_table(points)
            plans.append((float(t), table.points, table.yaw))
        obstacles = []
        for ob in getattr(self.scenario, "obstacles", ()) or ():
            outline = np.asarray(ob.geometry.exterior.coords, float)[:, :2]
            obstacles.append(ObstacleOutline(outline, ob.appear_at, ob.vanish_at,
                                             bool(ob.hidden)))
        events = [(max(0.0, float(e.t)), json.dumps(e.to_json())) for e in self.events]
        write_mcap(path, RosLog(plans=plans, odometry=self.timed_samples(),
                                obstacles=obstacles, events=events, frame_id=frame_id))
