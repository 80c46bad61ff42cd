"""The differential-drive robot model (kinematics, wheel limits, exact arc steps).

It sits below both :mod:`prfplan.trajectory` (velocity profiles) and :mod:`prfplan.sim`
(closed-loop simulation), so neither has to import the other to know the robot.
"""

from prfplan.robot.model import (
    DEFAULT_ROBOT,
    DiffDrive,
    Pose,
    arc_step,
    as_drive,
    positive_finite,
    step,
    unicycle_step,
    wrap_angle,
)

__all__ = [
    "DEFAULT_ROBOT",
    "DiffDrive",
    "Pose",
    "arc_step",
    "as_drive",
    "positive_finite",
    "step",
    "unicycle_step",
    "wrap_angle",
]
