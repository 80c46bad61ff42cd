"""Time parameterisation of planned paths under the wheel limits of a differential drive."""

from prfplan.trajectory.profile import (
    DEFAULT_CORNER_ANGLE,
    PathGeometry,
    Profile,
    bang_bang_state,
    bang_bang_time,
    frozen_array,
    path_geometry,
    sample_profile,
    traversal_time,
    turn_in_place_time,
    velocity_profile,
)

__all__ = [
    "DEFAULT_CORNER_ANGLE",
    "PathGeometry",
    "Profile",
    "bang_bang_state",
    "bang_bang_time",
    "frozen_array",
    "path_geometry",
    "sample_profile",
    "traversal_time",
    "turn_in_place_time",
    "velocity_profile",
]
