"""Simulation of the differential-drive robot: tracking controllers, camera, closed loop.

Modules, bottom up (each imports only those before it): :mod:`~prfplan.sim.world` (the
true dynamic world), :mod:`~prfplan.sim.camera` (camera and knowledge),
:mod:`~prfplan.sim.result` (run status, events, results), :mod:`~prfplan.sim.controller`
(references, controllers, open track loop), :mod:`~prfplan.sim.replan` (planning on the
known world from a pose), :mod:`~prfplan.sim.simulate` (the closed loop),
:mod:`~prfplan.sim.fleet` (several robots; its :func:`simulate` is the package's, for one
robot or a fleet) and
:mod:`~prfplan.sim.bug2` (the Bug2 baseline).  The robot model lives in
:mod:`prfplan.robot` (re-exported here).
"""

from prfplan.robot import DEFAULT_ROBOT, DiffDrive, Pose, step, unicycle_step
from prfplan.sim.camera import Camera, Knowledge, Observation, observe
from prfplan.sim.controller import (
    CONTROLLERS,
    Controller,
    Reference,
    TrackLog,
    cross_track_error,
    make_controller,
    track,
)
from prfplan.sim.fleet import FleetResult, simulate, simulate_fleet
from prfplan.sim.result import RunStatus, SimEvent, SimResult
from prfplan.sim.world import HIT_MAP, HIT_NONE, DynamicWorld, WorldEvent

__all__ = [
    "CONTROLLERS",
    "DEFAULT_ROBOT",
    "HIT_MAP",
    "HIT_NONE",
    "Camera",
    "Controller",
    "DiffDrive",
    "DynamicWorld",
    "FleetResult",
    "Knowledge",
    "Observation",
    "Pose",
    "Reference",
    "RunStatus",
    "SimEvent",
    "SimResult",
    "TrackLog",
    "WorldEvent",
    "cross_track_error",
    "make_controller",
    "observe",
    "simulate",
    "simulate_fleet",
    "step",
    "track",
    "unicycle_step",
]
