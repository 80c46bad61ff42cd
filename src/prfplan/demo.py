"""``prfplan demo``: the paper's figures regenerated from the library, plus a summary.

Every figure is computed, not drawn by hand: Fig. 1 (cubic Bernstein polynomials),
Figs. 6-9 (the [4x3] grid, the first path X1/Y1, engines [1 3 2] and [2 2 2]), Fig. 11
(OB-PRF on the two-obstacle case), Fig. 13 (V-PRF pages and bar), Fig. 14 (BC-PRF), and
the simulation cases of Figs. 15-20 plus a hidden-obstacle case and a store/production
mission: each driven by the simulated robot (summary PNG + GIF) and compared with Bug2.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from prfplan.errors import InputError

EXAMPLES = resources.files("prfplan") / "examples"

#: (example, what it shows) -- the paper's simulation results, section V.
SIMULATION_CASES = (
    ("fig15_open_space", "Fig. 15: open space"),
    ("fig16_building", "Fig. 16: a building with two obstacles, many passages"),
    ("fig17_dense_passage", "Fig. 17: dense obstacles, one passage wide enough"),
    ("fig18_cluster", "Fig. 18: obstacles too close to pass, treated as a cluster"),
    ("fig19_cluster_wall", "Fig. 19: a cluster forming a wall"),
    ("fig20_circles", "Fig. 20: circular obstacles (no polygon vertices)"),
    ("hidden_obstacle", "an obstacle unknown to the map, found by the camera"),
    ("mission_store", "store <-> production cell, twice, with hidden and timed obstacles"),
)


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


def run_demo(out: Path, log: Callable[[str], None] = print, animations: bool = True) -> dict:
    """Write the demo figures into ``out`` (created if missing); return the summary.

    ``animations=False`` skips the GIFs (the summary pictures are always written)."""
    from prfplan.engine import engine_to_moves, moves_to_str, node_vectors, path_count
    from prfplan.grid import Lattice, frame_for
    from prfplan.grid.obprf import grid_from_scenario
    from prfplan.planner import PAPER_PIPELINE, plan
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
    assert start is not None and goal is not None  # the example has a start and a goal
    frame = frame_for(start, goal)
    lattice = frame.lattice(grid)
    vector = sorted_paths(lattice)
    from prfplan.engine import moves_to_nodes

    feasible = [grid.node_xy(frame.to_grid(moves_to_nodes(mv))) for mv in vector.moves()]
    fault = grid.fault
    faults = (grid.node_xy(np.argwhere(fault)[:, ::-1])
              if fault is not None and fault.any() else None)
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
    result = plan(scenario, curve=PAPER_PIPELINE["curve"], legs=PAPER_PIPELINE["legs"])
    save(plan_view(result, scenario), "fig14_bcprf.png", "Fig. 14 BC-PRF curve")

    simulations = run_simulation_cases(out, save, log, animations)
    curves = compare_curve_types(log)

    summary = {
        "simulations": simulations,
        "future_work": curves,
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
    engine_text = " ".join(str(v) for v in (result.engine or ()))
    log(f"Case 1: {len(vector)} of {path_count(m, n)} paths feasible; best engine [{engine_text}] "
        f"with {result.metrics['vertices']} vertices, curve {result.metrics['curve_length']:.3f} m")
    return summary


def _quiet(done: int, total: int) -> None:
    """A progress callback that shows nothing."""


def run_simulation_cases(out: Path, save, log, animations: bool) -> list[dict]:
    """Drive every simulation case with PRF and with Bug2; write pictures; log a table."""
    from prfplan.plotting import simulation_figure, write_animation
    from prfplan.sim import simulate
    from prfplan.sim.bug2 import simulate_bug2
    from prfplan.world.scenario import load_scenario

    rows: list[dict[str, Any]] = []
    for name, what in SIMULATION_CASES:
        scenario = load_scenario(example_path(name))
        prf = simulate(scenario)
        bug = simulate_bug2(scenario)
        save(simulation_figure(prf, title=f"{what} ({prf.status})"), f"sim_{name}.png",
             f"{what}: PRF")
        if animations:
            path = out / f"sim_{name}.gif"
            existed = path.exists()
            write_animation(prf, path, fps=10, speedup=2.0, progress=_quiet)
            log(f"  {path}{'  (replaced)' if existed else ''}  - {what}: animation")
        rows.append({
            "case": name, "what": what,
            "prf": {k: prf.metrics.get(k) for k in ("time", "distance", "replans",
                                                     "min_clearance", "collisions")}
            | {"status": prf.status},
            "bug2": {k: bug.metrics.get(k) for k in ("time", "distance", "min_clearance",
                                                      "collisions")} | {"status": bug.status},
        })
    log("")
    log("PRF vs Bug2 on the paper's cases (time s / length m / status):")
    log(f"  {'case':<22} {'PRF':>26}   {'Bug2':>26}")
    for row in rows:
        p, b = row["prf"], row["bug2"]
        log(f"  {row['case']:<22} {p['time']:>7.2f} {p['distance']:>7.2f} {p['status']:>10}"
            f"   {b['time']:>7.2f} {b['distance']:>7.2f} {b['status']:>10}")
    return rows


#: The paper's future work, compared with BC-PRF: (label, plan options).
#: (label, curve type, move set) compared by :func:`compare_curve_types`.
VARIANTS: tuple[tuple[str, str, str], ...] = (
    ("BC-PRF", "bezier", "binomial"),
    ("B-spline", "bspline", "binomial"),
    ("diagonal moves", "bezier", "multinomial"),
)


def compare_curve_types(log) -> list[dict]:
    """The paper's future work against BC-PRF on Figs. 15-20: a cubic B-spline over the same
    nodes, and multinomial (diagonal) moves -- length, max |curvature|, traversal time."""
    from prfplan.planner import PAPER_PIPELINE, plan
    from prfplan.robot.model import DiffDrive
    from prfplan.trajectory.profile import traversal_time
    from prfplan.world.scenario import load_scenario

    rows = []
    for name, _what in SIMULATION_CASES[:6]:
        scenario = load_scenario(example_path(name))
        drive = DiffDrive.from_robot(scenario.robot)
        row: dict[str, Any] = {"case": name}
        for label, curve, moves in VARIANTS:
            result = plan(scenario, curve=curve, moves=moves, legs=PAPER_PIPELINE["legs"])
            m = result.metrics
            row[label] = {"status": result.status, "curve": m["curve"],
                          "length": m["curve_length"], "max_curvature": m["max_curvature"],
                          "pieces": m["pieces"], "time": traversal_time(result.curve, drive)}
        rows.append(row)
    log("")
    log("The paper's future work vs BC-PRF (length m / max curvature 1/m / traversal time s):")
    log(f"  {'case':<22}" + "".join(f"{label:>24}" for label, _c, _m in VARIANTS))
    for row in rows:
        cells = "".join(f"   {row[label]['length']:6.2f} {row[label]['max_curvature']:6.2f} "
                        f"{row[label]['time']:6.2f}" for label, _c, _m in VARIANTS)
        log(f"  {row['case']:<22}{cells}")
    return rows


__all__ = ["SIMULATION_CASES", "compare_curve_types", "example_path", "run_demo",
           "run_simulation_cases"]
