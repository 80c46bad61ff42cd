"""Start-up benchmark: the wall time of a whole ``prfplan plan`` command in a fresh process.

``prfplan plan examples/two_obstacles.yaml --json OUT`` (a subprocess, numba's kernel cache
warm) is timed beside ``python -c "import numpy, shapely, numba, yaml"`` -- the floor any
run of the package pays -- in the same run, and their ratio reported (target <= 2).  The
cold-cache time (a fresh temporary ``NUMBA_CACHE_DIR``, so every kernel compiles) is
measured separately.  Nothing is asserted; prints nothing.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from prfplan.bench.timing import time_runs

TARGET_RATIO = 2.0
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "two_obstacles.yaml"
IMPORTS = "import numpy, shapely, numba, yaml"


def _wall(command: list[str], env: dict[str, str] | None = None) -> float:
    t0 = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True, env=env, timeout=600)
    return time.perf_counter() - t0


def bench_startup(repeats: int = 5, cold: bool = True, scenario: str | os.PathLike | None = None
                  ) -> dict:
    """Median wall times (s) of ``prfplan plan SCENARIO --json OUT`` (warm kernel cache) and
    of the bare imports, their ``ratio`` (target :data:`TARGET_RATIO`), and with ``cold``
    the one cold-cache run (``cold_seconds``, else ``None``)."""
    path = Path(scenario) if scenario is not None else EXAMPLE
    with tempfile.TemporaryDirectory() as tmp:
        out = str(Path(tmp) / "plan.json")
        plan_cmd = [sys.executable, "-m", "prfplan.cli.main", "plan", str(path), "--json", out]
        import_cmd = [sys.executable, "-c", IMPORTS]
        _wall(plan_cmd)  # make sure the cache is warm
        plan_s = time_runs(lambda: _wall(plan_cmd), repeats).median_s
        import_s = time_runs(lambda: _wall(import_cmd), repeats).median_s
        cold_s = None
        if cold:
            env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "numba-cache")}
            cold_s = _wall(plan_cmd, env)
    return {
        "scenario": str(path),
        "repeats": repeats,
        "plan_seconds": plan_s,
        "imports_seconds": import_s,
        "ratio": plan_s / import_s,
        "target_ratio": TARGET_RATIO,
        "cold_seconds": cold_s,
    }
