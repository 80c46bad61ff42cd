"""Scenario files (SPEC section 3): load, validate, and represent them as frozen dataclasses.

Every key of the format is understood and every other key is an error.  Errors are one
line, raised as :class:`prfplan.errors.ConfigError`::

    FILE: KEY: expected EXPECTED, found FOUND

where ``KEY`` is the dotted path of the offending key (``obstacles[2].radius``,
``robot.camera.fov_deg``) or ``line L, column C`` for malformed YAML.

A start, goal or waypoint *inside* an obstacle is not a load error (the planner reports
``invalid_start`` / ``invalid_goal``); one that is not on a grid node is.
"""

from prfplan.world.scenario.model import (
    NODE_TOLERANCE,
    Camera,
    FleetRobot,
    GridSpec,
    Lidar,
    Mission,
    Point,
    Robot,
    Scenario,
)
from prfplan.world.scenario.schema import describe, load_scenario, scenario_from_dict

__all__ = [
    "NODE_TOLERANCE",
    "Camera",
    "FleetRobot",
    "GridSpec",
    "Lidar",
    "Mission",
    "Point",
    "Robot",
    "Scenario",
    "describe",
    "load_scenario",
    "scenario_from_dict",
]
