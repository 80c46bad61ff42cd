"""A tour of the prfplan Python API (run: python examples/api_tour.py [OUT_DIR]).

Every step prints what it computed; pictures go to OUT_DIR (default: api-tour-output/).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import prfplan
from prfplan.engine import dp, engine_to_moves, moves_to_str, path_count, rank_of_engine
from prfplan.plotting import save_figure
from prfplan.ranking import sorted_paths, vprf_pages

HERE = Path(__file__).resolve().parent


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)

    # 1. The PRF engine of the paper's [4x3] grid.
    print("paths in 4x3:", path_count(4, 3))
    moves = engine_to_moves((1, 3, 2), m=4)
    print("engine [1 3 2] -> moves", moves_to_str(moves),
          "index", rank_of_engine((1, 3, 2), 4) + 1)

    # 2. OB-PRF and V-PRF on a lattice with a fault node (i, j) = (1, 1).
    lattice = prfplan.Lattice.with_faults(4, 3, [(1, 1)])
    vector = sorted_paths(lattice)
    print("feasible:", len(vector), "best engine:", vector.engine(0),
          "vertices:", int(vector.vertices[0]))
    print("V(:,:,1) =", vprf_pages(lattice)[0])

    # 3. BC-PRF on a scenario file.
    result = prfplan.plan(HERE / "two_obstacles.yaml")
    print("plan:", result.status, result.engine, f"{result.metrics['curve_length']:.3f} m")

    # 4. An occupancy array [y, x] (row 0 = lowest), 0.1 m cells, origin (-1, 2).
    occupied = np.zeros((40, 60), bool)
    occupied[15, :45] = True  # a wall with a gap on the right: two monotone legs
    grid = prfplan.Grid.from_occupancy(occupied, cell=0.1, origin=(-1.0, 2.0))
    robot = prfplan.Robot(radius=0.15, margin=0.05)
    result = prfplan.plan(grid, start=(-1.0, 2.0), goal=(-1.0, 5.9), robot=robot)
    print("grid plan:", result.status, "legs", result.metrics["legs"],
          "min clearance", round(result.metrics["min_clearance"], 3))

    from prfplan.plotting import plan_view

    save_figure(plan_view(result, grid), out / "grid_plan.png")

    # 5. Scale: dynamic programming on a 1000 x 1000 lattice, never enumerating.
    rng = np.random.default_rng(0)
    fault = rng.random((1000, 1000)) < 0.2
    fault[0, 0] = fault[-1, -1] = False
    big = prfplan.Lattice(999, 999, fault, np.zeros((1000, 999), bool),
                          np.zeros((999, 1000), bool))
    best = dp.best_path(big)
    print("1000x1000:", "no monotone path" if best is None else f"{best.vertices} vertices",
          f"log10(feasible paths) = {dp.log10_feasible_path_count(big):.1f}")
    print("pictures in", out)


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("api-tour-output"))
