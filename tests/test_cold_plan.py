"""A small plan in a fresh process runs no compiled kernel (numba's set-up costs about half
a second, far more than the plan; :mod:`prfplan.jit`).  Maps are another matter: their
default legs follow the exact optimum, a compiled search."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

PROBE = """
import sys
import numba
import prfplan
{plan}
used = sorted(f"{{name}}.{{attr}}" for name, module in list(sys.modules.items())
              if name.startswith("prfplan") and module is not None
              for attr, value in vars(module).items()
              if isinstance(value, numba.core.registry.CPUDispatcher) and value.overloads)
print(result.status, used)
"""


def _compiled_after(plan: str) -> str:
    out = subprocess.run([sys.executable, "-c", PROBE.format(plan=plan)], cwd=ROOT,
                         capture_output=True, text=True, timeout=120, check=True)
    return out.stdout.strip()


def test_a_shape_scenario_plans_without_compiled_kernels():
    # the smooth curve on the paper's legs (what `prfplan plan` gives a scenario of shapes)
    assert _compiled_after(
        "result = prfplan.plan('examples/two_obstacles.yaml')") == "ok []"


def test_the_papers_grid_plans_without_compiled_kernels():
    assert _compiled_after("result = prfplan.plan('examples/free_4x3.yaml')") == "ok []"

