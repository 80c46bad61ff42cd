"""MCAP files of ROS 2 (cdr) messages, written with the ``mcap`` and
``mcap-ros2-support`` packages (imported lazily): ``/plan`` (``nav_msgs/msg/Path``),
``/odom`` (``nav_msgs/msg/Odometry``), ``/obstacles``
(``visualization_msgs/msg/MarkerArray``) and ``/events`` (``std_msgs/msg/String``).

Log times are the messages' times in nanoseconds (sim time starts at 0)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, BinaryIO

import numpy as np

from prfplan.errors import InputError
from prfplan.export.formats import nav_path_message, stamp
from prfplan.export.geometry import yaw_quaternion
from prfplan.export.timing import Trajectory
from prfplan.io import atomic_writer

__all__ = ["MSGDEFS", "ObstacleOutline", "RosLog", "write_mcap"]

_SEP = "=" * 80 + "\n"

_TIME = "int32 sec\nuint32 nanosec\n"
_HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
_POINT = "float64 x\nfloat64 y\nfloat64 z\n"
_QUAT = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
_POSE = "Point position\nQuaternion orientation\n"
_POSE_STAMPED = "std_msgs/Header header\nPose pose\n"
_VECTOR3 = "float64 x\nfloat64 y\nfloat64 z\n"
_TWIST = "Vector3 linear\nVector3 angular\n"
_POSE_COV = "Pose pose\nfloat64[36] covariance\n"
_TWIST_COV = "Twist twist\nfloat64[36] covariance\n"
_COLOR = "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n"
_DURATION = "int32 sec\nuint32 nanosec\n"
# visualization_msgs/Marker as in ROS 2 Humble
_MARKER = (
    "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\n"
    "int32 LINE_LIST=5\nint32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\n"
    "int32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\nint32 TRIANGLE_LIST=11\n"
    "int32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n"
    "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n"
    "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n"
    "builtin_interfaces/Duration lifetime\nbool frame_locked\n"
    "geometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring text\n"
    "string mesh_resource\nbool mesh_use_embedded_materials\n"
)


def _dep(name: str, text: str) -> str:
    return f"{_SEP}MSG: {name}\n{text}"


_DEPS = {
    "std_msgs/Header": _HEADER,
    "builtin_interfaces/Time": _TIME,
    "geometry_msgs/PoseStamped": _POSE_STAMPED,
    "geometry_msgs/Pose": _POSE,
    "geometry_msgs/Point": _POINT,
    "geometry_msgs/Quaternion": _QUAT,
    "geometry_msgs/PoseWithCovariance": _POSE_COV,
    "geometry_msgs/TwistWithCovariance": _TWIST_COV,
    "geometry_msgs/Twist": _TWIST,
    "geometry_msgs/Vector3": _VECTOR3,
    "std_msgs/ColorRGBA": _COLOR,
    "builtin_interfaces/Duration": _DURATION,
    "visualization_msgs/Marker": _MARKER,
}


def _msgdef(main: str, deps: Sequence[str]) -> str:
    return main + "".join(_dep(name, _DEPS[name]) for name in deps)


#: the ROS 2 concatenated message definitions (main type first, then ``MSG:`` blocks)
MSGDEFS: dict[str, str] = {
    "nav_msgs/msg/Path": _msgdef(
        "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n",
        ["std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/PoseStamped",
         "geometry_msgs/Pose", "geometry_msgs/Point", "geometry_msgs/Quaternion"]),
    "nav_msgs/msg/Odometry": _msgdef(
        "std_msgs/Header header\nstring child_frame_id\n"
        "geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
        ["std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/PoseWithCovariance",
         "geometry_msgs/Pose", "geometry_msgs/Point", "geometry_msgs/Quaternion",
         "geometry_msgs/TwistWithCovariance", "geometry_msgs/Twist", "geometry_msgs/Vector3"]),
    "visualization_msgs/msg/MarkerArray": _msgdef(
        "visualization_msgs/Marker[] markers\n",
        ["visualization_msgs/Marker", "std_msgs/Header", "builtin_interfaces/Time",
         "geometry_msgs/Pose", "geometry_msgs/Point", "geometry_msgs/Quaternion",
         "geometry_msgs/Vector3", "std_msgs/ColorRGBA", "builtin_interfaces/Duration"]),
    "std_msgs/msg/String": "string data\n",
}


@dataclass(frozen=True, eq=False)
class ObstacleOutline:
    """An obstacle for ``/obstacles``: its closed ``outline`` (N, 2) m, the times it
    exists (``appear_at <= t < vanish_at``, ``None``: always) and whether it is
    ``hidden`` (unknown to the planner; drawn orange, the others grey)."""

    outline: np.ndarray
    appear_at: float | None = None
    vanish_at: float | None = None
    hidden: bool = False

    def active_at(self, t: float) -> bool:
        if self.appear_at is not None and t < self.appear_at:
            return False
        return not (self.vanish_at is not None and t >= self.vanish_at)


@dataclass(frozen=True, eq=False)
class RosLog:
    """What goes into the MCAP: ``plans`` ``(t, points (S, 2), yaw (S,))`` for ``/plan``,
    ``odometry`` (one ``/odom`` per sample) or ``None``, ``obstacles`` for
    ``/obstacles`` (a MarkerArray at 0 and whenever one appears or vanishes),
    ``events`` ``(t, json_text)`` for ``/events``; every header in ``frame_id``, the
    robot's frame ``child_frame_id``."""

    plans: Sequence[tuple[float, np.ndarray, np.ndarray]] = ()
    odometry: Trajectory | None = None
    obstacles: Sequence[ObstacleOutline] = ()
    events: Sequence[tuple[float, str]] = ()
    frame_id: str = "map"
    child_frame_id: str = "base_link"


def _ns(t: float) -> int:
    if not t >= 0.0:
        raise InputError(f"time: expected a time >= 0 s for an MCAP log time, found {t}")
    return int(round(float(t) * 1e9))


def _odometry(log: RosLog, k: int) -> dict[str, Any]:
    tr = log.odometry
    assert tr is not None
    q = yaw_quaternion(float(tr.yaw[k]))
    return {
        "header": {"stamp": stamp(float(tr.t[k])), "frame_id": log.frame_id},
        "child_frame_id": log.child_frame_id,
        "pose": {"pose": {"position": {"x": float(tr.x[k]), "y": float(tr.y[k]), "z": 0.0},
                          "orientation": {"x": 0.0, "y": 0.0, "z": float(q[2]),
                                          "w": float(q[3])}},
                 "covariance": [0.0] * 36},
        "twist": {"twist": {"linear": {"x": float(tr.v[k]), "y": 0.0, "z": 0.0},
                            "angular": {"x": 0.0, "y": 0.0, "z": float(tr.omega[k])}},
                  "covariance": [0.0] * 36},
    }


def _marker(log: RosLog, index: int, ob: ObstacleOutline, t: float) -> dict[str, Any]:
    active = ob.active_at(t)
    color = {"r": 1.0, "g": 0.55, "b": 0.0, "a": 1.0} if ob.hidden else \
        {"r": 0.4, "g": 0.4, "b": 0.4, "a": 1.0}
    points = [{"x": float(x), "y": float(y), "z": 0.0}
              for x, y in np.asarray(ob.outline, float).tolist()] if active else []
    return {
        "header": {"stamp": stamp(t), "frame_id": log.frame_id},
        "ns": "obstacles", "id": index, "type": 4, "action": 0 if active else 2,
        "pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0},
                 "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
        "scale": {"x": 0.03, "y": 0.0, "z": 0.0}, "color": color,
        "lifetime": {"sec": 0, "nanosec": 0}, "frame_locked": False,
        "points": points, "colors": [], "text": "", "mesh_resource": "",
        "mesh_use_embedded_materials": False,
    }


def _obstacle_times(obstacles: Sequence[ObstacleOutline]) -> list[float]:
    times = {0.0}
    for ob in obstacles:
        times.update(t for t in (ob.appear_at, ob.vanish_at) if t is not None and t >= 0)
    return sorted(times)


def _write(handle: BinaryIO, log: RosLog) -> None:
    from mcap_ros2.writer import Writer

    writer = Writer(handle)
    schemas = {name: writer.register_msgdef(name, text) for name, text in MSGDEFS.items()}
    for t, points, yaw in log.plans:
        message = nav_path_message(points, yaw, log.frame_id, t)
        writer.write_message("/plan", schemas["nav_msgs/msg/Path"], message, log_time=_ns(t),
                             publish_time=_ns(t))
    if log.odometry is not None:
        for k in range(len(log.odometry)):
            t = float(log.odometry.t[k])
            writer.write_message("/odom", schemas["nav_msgs/msg/Odometry"], _odometry(log, k),
                                 log_time=_ns(t), publish_time=_ns(t), sequence=k)
    if log.obstacles or log.odometry is not None:  # a simulation: /obstacles from t = 0
        for t in _obstacle_times(log.obstacles) if log.obstacles else [0.0]:
            markers = [_marker(log, i, ob, t) for i, ob in enumerate(log.obstacles)]
            writer.write_message("/obstacles", schemas["visualization_msgs/msg/MarkerArray"],
                                 {"markers": markers}, log_time=_ns(t), publish_time=_ns(t))
    for t, text in log.events:
        writer.write_message("/events", schemas["std_msgs/msg/String"], {"data": text},
                             log_time=_ns(t), publish_time=_ns(t))
    writer.finish()


def write_mcap(path: str | os.PathLike, log: RosLog) -> None:
    """Write ``log`` to the MCAP file ``path`` (whole or nothing, zstd chunks)."""
    try:
        import mcap_ros2.writer  # noqa: F401
    except ImportError as exc:  # pragma: no cover - declared dependency
        raise InputError("--mcap: expected the mcap and mcap-ros2-support packages, found "
                         f"them missing ({exc})") from None
    with atomic_writer(path) as handle:
        _write(handle, log)
