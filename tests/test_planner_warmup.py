"""prfplan.planner.warmup: the warm-up loads what later small-map plans use."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

_SCRIPT = textwrap.dedent("""
    import json, sys
    import numpy as np
    from numba.core.registry import CPUDispatcher
    from prfplan import jit
    from prfplan.grid import Grid
    from prfplan.planner import plan
    from prfplan.planner.warmup import warm_planner

    def loaded():
        return {f"{m}.{k}" for m in list(sys.modules) if m.startswith("prfplan")
                for k, v in vars(sys.modules[m]).items()
                if isinstance(v, CPUDispatcher) and v.overloads}

    warm_planner()
    before = loaded()
    rng = np.random.default_rng(11)
    statuses = []
    for _ in range(3):
        grid = Grid.from_occupancy(rng.random((32, 32)) < 0.2)
        free = np.argwhere(~grid.fault)
        for k in rng.choice(len(free), size=(6, 2), replace=False):
            (j0, i0), (j1, i1) = free[k[0]], free[k[1]]
            statuses.append(str(plan(grid, (float(i0), float(j0)),
                                     (float(i1), float(j1))).status))
    print(json.dumps({"compiled": jit._compiled_in_use, "new": sorted(loaded() - before),
                      "statuses": statuses}))
""")


def test_warm_planner_loads_the_kernels_of_small_map_plans():
    """In a fresh process, after :func:`warm_planner`, default plans on random 32 x 32 maps
    load no further compiled kernel (so a benchmark's first queries pay none)."""
    run = subprocess.run([sys.executable, "-c", _SCRIPT], capture_output=True, text=True,
                         timeout=600, check=True)
    found = json.loads(run.stdout.strip().splitlines()[-1])
    assert found["compiled"] is True
    assert "ok" in found["statuses"]
    assert found["new"] == []
