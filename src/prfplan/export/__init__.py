"""Robot-ready exports of paths and runs (SPEC section 6), on plain arrays.

:func:`path_table` (yaw, arc length, curvature of sample points, from the Bezier
pieces' derivatives), :func:`timed_samples` (the wheel-limited minimum-time profile at
a fixed period), CSV and ``nav_msgs/msg/Path`` YAML texts, and :func:`write_mcap`
(ROS 2 messages).  :class:`prfplan.planner.Plan` and :class:`prfplan.sim.SimResult`
call these from their ``to_csv`` / ``to_nav_path`` / ``to_mcap`` methods.
"""

from prfplan.export.formats import (
    PATH_CSV_KEYS,
    csv_text,
    nav_path_message,
    nav_path_yaml,
    path_csv,
    stamp,
    trajectory_csv,
)
from prfplan.export.geometry import PathTable, path_table, yaw_quaternion
from prfplan.export.rosbag import MSGDEFS, ObstacleOutline, RosLog, write_mcap
from prfplan.export.timing import TRAJECTORY_KEYS, Trajectory, timed_samples

__all__ = [
    "MSGDEFS",
    "PATH_CSV_KEYS",
    "TRAJECTORY_KEYS",
    "ObstacleOutline",
    "PathTable",
    "RosLog",
    "Trajectory",
    "csv_text",
    "nav_path_message",
    "nav_path_yaml",
    "path_csv",
    "path_table",
    "stamp",
    "timed_samples",
    "trajectory_csv",
    "write_mcap",
    "yaw_quaternion",
]
