"""``prfplan demo``: the paper's figures regenerated from the library, plus a summary.

Every figure is computed, not drawn by hand: Fig. 1 (cubic Bernstein polynomials),
Figs. 6-9 (the [4x3] grid, the first path X1/Y1, engines [1 3 2] and [2 2 2]), Fig. 11
(OB-PRF on the two-obstacle case), Fig. 13 (V-PRF pages and bar), Fig. 14 (BC-PRF).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from importlib import resources
from pathlib import Path

import numpy as np

from prfplan.errors import InputError

EXAMPLES = resources.files("prfplan") / "examples"


def example_path(name: str) -> Path:
    """Path of a built-in example scenario (``examples/NAME.yaml``)."""
    path = Path(str(EXAMPLES / f"{name}.yaml"))
    if not path.is_file():
        known = sorted(p.name[:-5] for p in Path(str(EXAMPLES)).glob("*.yaml"))
        raise InputError(f"example: expected one of {known}, found {name!r}")
    return path


def _engine_path(engine, m: int) -> np.ndarray:
    from prfplan.engine import engine_to_moves, moves_to_nodes

    return moves_to_nodes(engine_to_moves(engine, m)).astype(float)


def run_demo(out: Path, log: Callable[[str], None] = print) -> dict:
    """Write the demo figures into ``out`` (created if missing); return the summary."""
    from prfplan.engine import engine_to_moves, moves_to_str, node_vectors, path_count
    from prfplan.grid import Lattice, frame_for
    from prfplan.grid.obprf import grid_from_scenario
    from prfplan.planner import plan
    from prfplan.plotting import (
        bernstein_figure,
        grid_figure,
        obprf_figure,
        plan_view,
        save_figure,
        vprf_bar_figure,
        vprf_pages_figure,
    )
    from prfplan.ranking import scan_paths, sorted_paths, vprf_pages
    from prfplan.world.scenario import load_scenario

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out: expected a directory, found the file {out}")
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, str] = {}

    def save(fig, name: str, what: str) -> None:
        path = out / name
        existed = path.exists()
        save_figure(fig, path)
        written[name] = what
        log(f"  {path}{'  (replaced)' if existed else ''}  - {what}")

    log(f"prfplan demo -> {out}/")
    m, n = 4, 3
    save(bernstein_figure(3), "fig01_bernstein.png", "Fig. 1 cubic Bernstein polynomials")
    save(grid_figure(m, n, title=f"Fig. 6: [{m}x{n}] grid map, C(7,3) = {path_count(m, n)} paths"),
         "fig06_grid.png", "Fig. 6 the [4x3] grid map")
    first = engine_to_moves((1, 1, 1), m)
    x1, y1 = node_vectors(first)
    save(grid_figure(m, n, path_nodes=_engine_path((1, 1, 1), m),
                     title=f"Fig. 7: first path, X1 = {x1.tolist()}, Y1 = {y1.tolist()}",
                     label="engine [1 1 1]"), "fig07_first_path.png", "Fig. 7 the first path")
    for fig_no, engine in ((8, (1, 3, 2)), (9, (2, 2, 2))):
        moves = moves_to_str(engine_to_moves(engine, m))
        text = " ".join(str(v) for v in engine)
        save(grid_figure(m, n, path_nodes=_engine_path(engine, m),
                         title=f"Fig. {fig_no}: PRF engine [{text}] = moves {moves}",
                         label=f"engine [{text}]"),
             f"fig{fig_no:02d}_engine_{''.join(map(str, engine))}.png",
             f"Fig. {fig_no} engine [{text}]")

    # Fig. 11: OB-PRF on the two-obstacle case.
    scenario = load_scenario(example_path("two_obstacles"))
    grid = grid_from_scenario(scenario)
    start, goal = scenario.start_node, scenario.goal_node
    frame = frame_for(start, goal)
    lattice = frame.lattice(grid)
    vector = sorted_paths(lattice)
    from prfplan.engine import moves_to_nodes

    feasible = [grid.node_xy(frame.to_grid(moves_to_nodes(mv))) for mv in vector.moves()]
    faults = grid.node_xy(np.argwhere(grid.fault)[:, ::-1]) if grid.fault.any() else None
    save(obprf_figure(grid.m, grid.n, grid.cell, grid.origin, obstacles=scenario.obstacles,
                      inflated=scenario.clearance, feasible_paths=feasible, faults=faults),
         "fig11_obprf.png", f"Fig. 11 OB-PRF: {len(feasible)} feasible of {path_count(m, n)}")

    # Fig. 13: V-PRF of the free [4x3] grid (pages) and of Case 1 (bar with X's).
    free = Lattice.free(m, n)
    save(vprf_pages_figure(vprf_pages(free), title="Fig. 13(a): V-PRF matrix, free [4x3]"),
         "fig13a_vprf_pages.png", "Fig. 13(a) V-PRF pages V(:,:,k)")
    values = scan_paths(lattice)
    save(vprf_bar_figure(values.vertices, values.feasible,
                         title="Fig. 13(c): vertices per path, Case 1 (X = infeasible)"),
         "fig13c_vprf_bar.png", "Fig. 13(c) V-PRF bar")

    # Fig. 14: BC-PRF, the robot's curve.
    result = plan(scenario)
    save(plan_view(result, scenario), "fig14_bcprf.png", "Fig. 14 BC-PRF curve")

    summary = {
        "grid": [m, n],
        "paths": path_count(m, n),
        "first_path": {"X1": x1.tolist(), "Y1": y1.tolist()},
        "case1": {
            "feasible_paths": len(vector),
            "sorted_top5": vector.to_json()[:5],
            "plan": {"status": result.status,
                     "engine": list(result.engine) if result.engine else None,
                     "metrics": result.to_json()["metrics"]},
        },
        "figures": written,
    }
    from prfplan.io import atomic_write_json

    atomic_write_json(out / "summary.json", summary)
    log(f"  {out / 'summary.json'}  - numbers behind the figures")
    engine = " ".join(str(v) for v in (result.engine or ()))
    log(f"Case 1: {len(vector)} of {path_count(m, n)} paths feasible; best engine [{engine}] "
        f"with {result.metrics['vertices']} vertices, curve {result.metrics['curve_length']:.3f} m")
    return summary


__all__ = ["run_demo", "example_path", "json"]
