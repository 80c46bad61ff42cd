"""Compile (or load from numba's cache) the kernels the test suite uses, in one process.

``make test`` runs this beside the linters and the docs build (the two cores are busy
either way), so that a fresh clone's first-run compilation overlaps them instead of
running inside the tests.  It checks nothing; the tests do.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    import prfplan
    from prfplan import jit
    from prfplan.bench.suite.cases import random_case
    from prfplan.curve.smooth import smooth_route
    from prfplan.engine.warmup import warm_up
    from prfplan.grid.exact import ExactReference
    from prfplan.sim import simulate_fleet
    from prfplan.world.scenario import load_scenario

    warm_up()  # the engine kernels
    jit.use_compiled()  # small inputs too: the tests mix both
    examples = ROOT / "examples"
    warehouse = examples / "warehouse.map"
    for options in ({}, {"curve": "bezier", "legs": "manhattan"},
                    {"moves": "multinomial"}, {"curve": "bspline"}):
        prfplan.plan(warehouse, start=(2.0, 27.0), goal=(37.0, 2.0), **options)
    prfplan.plan(warehouse, start=(2.0, 27.0), goal=(37.0, 2.0),
                 robot=prfplan.Robot(radius=0.3, margin=0.0))
    grid = prfplan.Grid.from_occupancy(random_case(200, 0.2).occupied)
    prfplan.plan(grid, (0.0, 0.0), (199.0, 199.0))  # the fused certification, DP
    occ = np.zeros((6, 8), bool)
    occ[1:5, 3] = True
    ExactReference(occ).path((0.0, 2.0), (7.0, 2.0), radius=0.3)  # the disc reference
    from prfplan.planner.corridor import corridor_reach, segment_array
    free = prfplan.Grid.from_occupancy(occ)  # one corridor test (the plans use the batched ones)
    corridor_reach(free.fault, free.blocked_right, free.blocked_up, 0, 0, 7, 5,
                   segment_array([((0, 0), (7, 5))]), 2.0)
    simulate_fleet(load_scenario(examples / "dyn_swap_ends.yaml"), t_max=2.0)
    smooth_route([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]], lambda piece: (True, 1.0),
                 min_turn_radius=0.1, slack=3.0)  # a slack beyond the radius: numeric push


if __name__ == "__main__":
    main()
