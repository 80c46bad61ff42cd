"""Shared test helpers."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import settings

from prfplan.world.obstacles import Circle, Polygon, Rectangle

# No deadline: a property test's run time depends on the machine's load, not on the code
# (one failed on the default 200 ms once).  Under CI the examples are derandomised, so a
# run is reproducible from the commit alone.
settings.register_profile("prfplan", deadline=None)
settings.register_profile("ci", parent=settings.get_profile("prfplan"), derandomize=True,
                          print_blob=True)
settings.load_profile("ci" if os.environ.get("CI") else "prfplan")


def _mixed_obstacles(rng: np.random.Generator, count: int = 50, extent: float = 10.0):
    """``count`` seeded circles, rectangles and hexagon-ish polygons in ``[0, extent]^2``."""
    obs = []
    for k in range(count):
        x, y = rng.uniform(0, extent, 2)
        if k % 3 == 0:
            obs.append(Circle((x, y), rng.uniform(0.1, 0.5)))
        elif k % 3 == 1:
            obs.append(Rectangle((x, y), (x + rng.uniform(0.1, 0.8), y + rng.uniform(0.1, 0.8))))
        else:
            ang = np.sort(rng.uniform(0, 2 * np.pi, 6))
            obs.append(Polygon(np.column_stack((x + 0.4 * np.cos(ang), y + 0.4 * np.sin(ang)))))
    return obs


@pytest.fixture
def mixed_obstacles():
    """Factory: ``mixed_obstacles(rng, count=50, extent=10.0)`` -> list of obstacles."""
    return _mixed_obstacles
