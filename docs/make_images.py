"""Regenerate the documentation's pictures of the tutorial map with the package itself.

Run from the repository root: ``python docs/make_images.py`` (writes ``docs/images/``).
"""

from pathlib import Path

import prfplan
from prfplan.plotting import plan_view, save_figure
from prfplan.world.maps import load_movingai_scen

ROOT = Path(__file__).resolve().parents[1]
MAP = ROOT / "examples" / "warehouse.map"
OUT = ROOT / "docs" / "images"


def main() -> None:
    occupancy = prfplan.load_map(MAP)
    grid = prfplan.Grid.from_occupancy(occupancy.blocked, cell=occupancy.resolution,
                                       origin=occupancy.origin)
    query = load_movingai_scen(ROOT / "examples" / "warehouse.scen", occupancy)[0]
    for curve in ("bezier", "smooth"):
        result = prfplan.plan(MAP, start=query.start, goal=query.goal, curve=curve,
                              legs="manhattan")  # the pictures compare curves on PRF legs
        save_figure(plan_view(result, grid), OUT / f"warehouse_{curve}.png", dpi=80)


if __name__ == "__main__":
    main()
