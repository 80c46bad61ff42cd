"""The documentation cannot rot: the site's pages, the API names it renders, its Python
examples, the tutorial notebook's inputs, the version and the changelog are checked here.

`make test` also builds the site (`mkdocs build --strict`) and executes the notebook
(`pytest --nbmake docs/tutorial.ipynb`); these tests are the quick part of that contract.
"""

from __future__ import annotations

import importlib
import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import prfplan
from prfplan.grid.exact import ExactReference
from prfplan.world.maps import load_movingai_scen

sys.path.insert(0, str(Path(__file__).resolve().parent))
from oracles import octile_length  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
EXAMPLES = ROOT / "src" / "prfplan" / "examples"


def _pyproject() -> dict:
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def _mkdocs_config() -> dict:
    return yaml.safe_load((ROOT / "mkdocs.yml").read_text())


def _nav_files(nav) -> list[str]:
    files: list[str] = []
    for entry in nav:
        for value in entry.values():
            files.extend(_nav_files(value) if isinstance(value, list) else [value])
    return files


def test_every_page_is_in_the_nav_and_every_nav_entry_exists():
    config = _mkdocs_config()
    nav = _nav_files(config["nav"])
    pages = sorted(p.name for p in DOCS.glob("*.md"))
    assert sorted(nav) == pages
    for required in ("getting-started.md", "coordinates.md", "scenarios.md", "SIMULATION.md",
                     "exports.md", "benchmarks.md", "ARCHITECTURE.md", "api.md"):
        assert required in nav


def test_site_builds_offline():
    config = _mkdocs_config()
    assert config["strict"] is True
    assert config["theme"]["font"] is False  # the theme would fetch Google Fonts
    plugins = [p if isinstance(p, str) else next(iter(p)) for p in config["plugins"]]
    assert set(plugins) <= {"search", "mkdocstrings"}  # neither fetches anything at build time
    assert config["hooks"] == ["docs/hooks/sphinx_roles.py"]  # local code only


def test_api_reference_names_resolve():
    names = re.findall(r"^::: ([\w.]+)$", (DOCS / "api.md").read_text(), flags=re.M)
    assert len(names) >= 20
    for name in names:
        module, _, attr = name.rpartition(".")
        assert hasattr(importlib.import_module(module), attr), name
    for public in ("plan", "Plan", "PlanStatus", "PlanMetrics", "Grid", "Robot",
                   "load_scenario", "load_map", "OccupancyMap", "simulate", "InputError",
                   "ConfigError", "LimitError", "PrfError"):
        assert any(n.endswith("." + public) for n in names), public


def _python_blocks(page: Path) -> list[str]:
    # ```python blocks are run; ```py blocks are illustrations (files that are not shipped)
    return re.findall(r"^```python\n(.*?)^```", page.read_text(), flags=re.S | re.M)


@pytest.mark.parametrize("page", ["index.md", "getting-started.md", "coordinates.md",
                                  "SIMULATION.md"])
def test_python_examples_of_a_page_run(page, tmp_path, monkeypatch):
    blocks = _python_blocks(DOCS / page)
    assert blocks, page
    (tmp_path / "examples").symlink_to(EXAMPLES)
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, f"{page} example", "exec"), namespace)  # noqa: S102


def test_version_and_changelog_agree():
    version = _pyproject()["project"]["version"]
    assert version == "0.2.0"
    headings = re.findall(r"^## (\d+\.\d+\.\d+)", (ROOT / "CHANGELOG.md").read_text(),
                          flags=re.M)
    assert headings[:2] == ["0.2.0", "0.1.0"]


def test_docs_extra_and_notebook_runner_are_declared():
    extras = _pyproject()["project"]["optional-dependencies"]
    names = {e: {re.split(r"[<>=;\[ ]", d)[0] for d in deps} for e, deps in extras.items()}
    assert {"mkdocs-material", "mkdocstrings-python"} <= names["docs"]
    assert names["docs"] <= names["test"]  # make test builds the site
    assert {"nbmake", "ipykernel"} <= names["test"]


def test_notebook_is_committed_without_outputs_and_uses_shipped_files():
    nb = json.loads((DOCS / "tutorial.ipynb").read_text())
    assert nb["nbformat"] == 4
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert code and all(not c["outputs"] and c["execution_count"] is None for c in code)
    source = "".join("".join(c["source"]) for c in code)
    for name in re.findall(r'EXAMPLES / "([^"]+)"', source):
        assert (EXAMPLES / name).is_file(), name
    for needed in ("plan_view", 'curve="smooth"', "simulate(", "load_movingai_scen"):
        assert needed in source, needed


def _movingai_rows(path: Path) -> list[str]:
    lines = path.read_text().splitlines()
    assert lines[:4] == ["type octile", "height 30", "width 40", "map"]
    return lines[4:]


def test_warehouse_map_is_the_drawing_flipped():
    rows = _movingai_rows(EXAMPLES / "warehouse.map")
    assert len(rows) == 30 and all(len(r) == 40 for r in rows)
    drawn = np.array([[c != "." for c in r] for r in rows])  # top row first
    occupancy = prfplan.load_map(EXAMPLES / "warehouse.map")
    assert occupancy.shape == (30, 40) and occupancy.resolution == 1.0
    assert (occupancy.occupied == drawn[::-1]).all()


def test_warehouse_scen_rows_are_octile_optima_in_the_y_down_frame():
    occupancy = prfplan.load_map(EXAMPLES / "warehouse.map")
    drawn = np.array([[c != "." for c in r]
                      for r in _movingai_rows(EXAMPLES / "warehouse.map")])
    exact = ExactReference(occupancy.blocked)
    queries = load_movingai_scen(EXAMPLES / "warehouse.scen", occupancy)
    assert len(queries) == 3
    for q in queries:
        (sx, sy), (gx, gy) = q.start_movingai, q.goal_movingai
        assert not drawn[sy, sx] and not drawn[gy, gx]  # free in the file's own (y-down) frame
        assert q.start == (sx, 29 - sy) and q.goal == (gx, 29 - gy)
        octile = octile_length(drawn, q.start_movingai, q.goal_movingai)
        assert math.isclose(octile, q.optimal_length, abs_tol=1e-6)
        assert exact.path(q.start, q.goal).length <= q.optimal_length + 1e-9
