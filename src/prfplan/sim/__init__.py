"""Simulation of the differential-drive robot: model, tracking controllers, closed loop."""

from prfplan.sim.robot import DEFAULT_ROBOT, DiffDrive, Pose, step, unicycle_step  # noqa: I001
from prfplan.sim.controller import (
    CONTROLLERS,
    Controller,
    Reference,
    TrackLog,
    cross_track_error,
    make_controller,
    track,
)

__all__ = [
    "CONTROLLERS",
    "DEFAULT_ROBOT",
    "Controller",
    "DiffDrive",
    "Pose",
    "Reference",
    "TrackLog",
    "cross_track_error",
    "make_controller",
    "step",
    "track",
    "unicycle_step",
]
