"""prfplan: mobile-robot path planning with the Probability Recursive Function (PRF).

Quick start::

    import prfplan
    result = prfplan.plan("examples/two_obstacles.yaml")
    result.status, result.engine, result.curve

See ``docs/ARCHITECTURE.md`` for the conventions and the stage packages.
"""

from prfplan.errors import ConfigError, InputError, LimitError, PrfError
from prfplan.grid import Frame, Grid, Lattice
from prfplan.planner import Leg, Plan, PlanOptions, plan
from prfplan.world import (
    Circle,
    Polygon,
    Rectangle,
    Robot,
    Scenario,
    load_map,
    load_scenario,
)

__all__ = [
    "plan",
    "Plan",
    "Leg",
    "PlanOptions",
    "Grid",
    "Lattice",
    "Frame",
    "PrfError",
    "InputError",
    "ConfigError",
    "LimitError",
    "Scenario",
    "Robot",
    "Circle",
    "Rectangle",
    "Polygon",
    "load_scenario",
    "load_map",
]

__version__ = "0.1.0"
