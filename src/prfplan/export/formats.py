"""Text exports: CSV tables and the ROS 2 ``nav_msgs/msg/Path`` YAML of
``ros2 topic echo`` (SPEC section 6)."""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import yaml

from prfplan.export.geometry import PathTable, yaw_quaternion
from prfplan.export.timing import TRAJECTORY_KEYS, Trajectory

__all__ = ["PATH_CSV_KEYS", "csv_text", "nav_path_message", "nav_path_yaml", "path_csv",
           "stamp", "trajectory_csv"]

#: the CSV columns of a path (metres, radians, metres, 1/m)
PATH_CSV_KEYS = ("x", "y", "yaw", "s", "curvature")


def _number(value: float) -> str:
    """A float rounded to 1e-9 in its shortest form (``-0.525``, not
    ``-0.5249999999999999``)."""
    r = round(float(value), 9)
    return repr(r + 0.0)  # + 0.0: no "-0.0"


def csv_text(header: Sequence[str], columns: Sequence[np.ndarray]) -> str:
    """CSV text: the ``header`` line, then one row per sample of the equal-length
    ``columns`` (numbers rounded to 1e-9)."""
    out = io.StringIO()
    out.write(",".join(header) + "\n")
    for row in zip(*(np.asarray(c, float).tolist() for c in columns), strict=True):
        out.write(",".join(_number(v) for v in row) + "\n")
    return out.getvalue()


def path_csv(table: PathTable) -> str:
    """``x,y,yaw,s,curvature`` CSV of a path table."""
    return csv_text(PATH_CSV_KEYS, [table.points[:, 0], table.points[:, 1], table.yaw,
                                    table.s, table.curvature])


def trajectory_csv(trajectory: Trajectory) -> str:
    """``t,x,y,yaw,v,omega`` CSV of timed samples."""
    return csv_text(TRAJECTORY_KEYS, list(trajectory.columns().values()))


def stamp(t: float) -> dict[str, int]:
    """A ``builtin_interfaces/Time`` ``{sec, nanosec}`` of ``t`` seconds (>= 0)."""
    ns = int(round(float(t) * 1e9))
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _header(frame_id: str, t: float) -> dict[str, Any]:
    return {"stamp": stamp(t), "frame_id": frame_id}


def _pose(x: float, y: float, q: np.ndarray) -> dict[str, Any]:
    return {"position": {"x": float(x), "y": float(y), "z": 0.0},
            "orientation": {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]),
                            "w": float(q[3])}}


def nav_path_message(points: np.ndarray, yaw: np.ndarray, frame_id: str = "map",
                     t: float = 0.0, times: np.ndarray | None = None) -> dict[str, Any]:
    """A ``nav_msgs/msg/Path`` as nested dicts: poses at ``points`` (S, 2) m facing
    ``yaw`` (S,) rad, every header in ``frame_id``; the path stamped ``t`` (s), each
    pose ``t`` too or its time in ``times`` (S,) s (a driven path)."""
    quats = yaw_quaternion(yaw)
    pts = np.asarray(points, float).tolist()
    stamps = [t] * len(pts) if times is None else np.asarray(times, float).tolist()
    poses = [{"header": _header(frame_id, ti), "pose": _pose(x, y, q)}
             for (x, y), q, ti in zip(pts, quats, stamps, strict=True)]
    return {"header": _header(frame_id, t), "poses": poses}


def _rounded(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    if isinstance(value, float) and math.isfinite(value):
        return round(value, 9) + 0.0
    return value


def nav_path_yaml(points: np.ndarray, yaw: np.ndarray, frame_id: str = "map",
                  t: float = 0.0, times: np.ndarray | None = None) -> str:
    """The YAML of :func:`nav_path_message`, block style in ROS field order as
    ``ros2 topic echo`` prints it (numbers rounded to 1e-9)."""
    message = _rounded(nav_path_message(points, yaw, frame_id, t, times))
    return yaml.safe_dump(message, sort_keys=False, default_flow_style=False)
