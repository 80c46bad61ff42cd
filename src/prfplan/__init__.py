"""prfplan: mobile-robot path planning with the Probability Recursive Function (PRF).

Quick start::

    import prfplan
    result = prfplan.plan("examples/two_obstacles.yaml")
    result.status, result.engine, result.curve

See ``docs/ARCHITECTURE.md`` for the conventions and the stage packages.  The names below
are imported on first use, so ``import prfplan`` (and the command line) start fast; type
checkers see them through the ``TYPE_CHECKING`` imports.
"""

from __future__ import annotations

import importlib
import importlib.metadata
from typing import TYPE_CHECKING, Any

from prfplan.errors import ConfigError, InputError, LimitError, PrfError

if TYPE_CHECKING:
    from prfplan.grid.frames import Frame
    from prfplan.grid.lattice import Grid, Lattice
    from prfplan.planner import Leg, Plan, PlanMetrics, PlanOptions, PlanStatus, plan
    from prfplan.world.maps import load_map
    from prfplan.world.obstacles import Circle, Polygon, Rectangle
    from prfplan.world.scenario import Robot, Scenario, load_scenario

_LAZY = {
    "plan": "prfplan.planner",
    "Plan": "prfplan.planner",
    "Leg": "prfplan.planner",
    "PlanOptions": "prfplan.planner",
    "PlanStatus": "prfplan.planner",
    "PlanMetrics": "prfplan.planner",
    "Grid": "prfplan.grid.lattice",
    "Lattice": "prfplan.grid.lattice",
    "Frame": "prfplan.grid.frames",
    "Scenario": "prfplan.world.scenario",
    "Robot": "prfplan.world.scenario",
    "load_scenario": "prfplan.world.scenario",
    "Circle": "prfplan.world.obstacles",
    "Rectangle": "prfplan.world.obstacles",
    "Polygon": "prfplan.world.obstacles",
    "load_map": "prfplan.world.maps",
}

__all__ = [
    "PrfError",
    "InputError",
    "ConfigError",
    "LimitError",
    "plan",
    "Plan",
    "Leg",
    "PlanOptions",
    "PlanStatus",
    "PlanMetrics",
    "Grid",
    "Lattice",
    "Frame",
    "Scenario",
    "Robot",
    "load_scenario",
    "Circle",
    "Rectangle",
    "Polygon",
    "load_map",
]


def _version() -> str:
    try:
        return importlib.metadata.version("prfplan")
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover - not installed
        return "0+unknown"


__version__ = _version()


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'prfplan' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
