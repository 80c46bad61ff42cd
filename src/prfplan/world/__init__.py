"""Stage 1: the world -- obstacle shapes and scenario files."""

from prfplan.world.maps import (
    MAP_LOADERS,
    OccupancyMap,
    ScenEntry,
    load_image_map,
    load_map,
    load_movingai_map,
    load_movingai_scen,
    load_ros_map,
)
from prfplan.world.obstacles import (
    OBSTACLE_TYPES,
    Circle,
    Motion,
    Obstacle,
    Polygon,
    Rectangle,
    select_obstacles,
)
from prfplan.world.scenario import (
    Camera,
    GridSpec,
    Mission,
    Robot,
    Scenario,
    load_scenario,
    scenario_from_dict,
)

__all__ = [
    "MAP_LOADERS",
    "OccupancyMap",
    "ScenEntry",
    "load_image_map",
    "load_map",
    "load_movingai_map",
    "load_movingai_scen",
    "load_ros_map",
    "OBSTACLE_TYPES",
    "Camera",
    "Circle",
    "GridSpec",
    "Mission",
    "Obstacle",
    "Polygon",
    "Rectangle",
    "Robot",
    "Scenario",
    "load_scenario",
    "scenario_from_dict",
    "Motion",
    "select_obstacles",
]
