"""The shipped examples run and every example scenario loads and plans."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import prfplan

EXAMPLES = Path(__file__).resolve().parents[1] / "src" / "prfplan" / "examples"


def test_api_tour_runs(tmp_path):
    proc = subprocess.run([sys.executable, str(EXAMPLES / "api_tour.py"), str(tmp_path)],
                          capture_output=True, text=True, timeout=300,
                          env={"MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"})
    assert proc.returncode == 0, proc.stderr
    assert "plan: ok" in proc.stdout and "grid plan: ok legs 2" in proc.stdout
    assert (tmp_path / "grid_plan.png").stat().st_size > 10_000


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.yaml")), ids=lambda p: p.stem)
def test_example_scenarios_plan(path):
    scenario = prfplan.load_scenario(path)
    result = prfplan.plan(scenario)
    assert result.status == "ok", (path.name, result.status)
    assert result.metrics["collision_free"]


def test_readme_python_blocks_run(monkeypatch):
    import re

    root = EXAMPLES.parents[2]
    readme = (root / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", readme, flags=re.S)
    assert blocks, "README has no python example"
    monkeypatch.chdir(root)
    for code in blocks:
        namespace: dict = {}
        exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102 - our own docs
        assert namespace["result"].status == "ok"
