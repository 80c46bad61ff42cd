"""Simulation of the differential-drive robot: model, tracking controllers, closed loop."""

from prfplan.robot import DEFAULT_ROBOT, DiffDrive, Pose, step, unicycle_step  # noqa: I001
from prfplan.sim.controller import (
    CONTROLLERS,
    Controller,
    Reference,
    TrackLog,
    cross_track_error,
    make_controller,
    track,
)
from prfplan.sim.world import HIT_MAP, HIT_NONE, DynamicWorld, WorldEvent
from prfplan.sim.camera import Camera, Knowledge, Observation, observe
from prfplan.sim.simulate import SimEvent, SimResult, simulate

__all__ = [
    "CONTROLLERS",
    "HIT_MAP",
    "HIT_NONE",
    "Camera",
    "DynamicWorld",
    "Knowledge",
    "Observation",
    "SimEvent",
    "SimResult",
    "WorldEvent",
    "observe",
    "simulate",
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
