"""prfplan: mobile-robot path planning with the Probability Recursive Function (PRF).

Quick start::

    import prfplan
    result = prfplan.plan("examples/two_obstacles.yaml")
    result.status, result.engine, result.curve

See ``docs/ARCHITECTURE.md`` for the conventions and the stage packages.  The names below
are imported on first use, so ``import prfplan`` (and the command line) start fast.
"""

from __future__ import annotations

import importlib

from prfplan.errors import ConfigError, InputError, LimitError, PrfError

_LAZY = {
    "plan": "prfplan.planner",
    "Plan": "prfplan.planner",
    "Leg": "prfplan.planner",
    "PlanOptions": "prfplan.planner",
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

__all__ = ["PrfError", "InputError", "ConfigError", "LimitError", *_LAZY]

__version__ = "0.1.0"


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'prfplan' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
