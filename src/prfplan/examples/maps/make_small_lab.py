"""Draw ``small_lab.pgm`` + ``small_lab.yaml``: a ROS map_server map made for prfplan's examples.

120 x 80 pixels at 0.05 m (6 m x 4 m); the YAML origin ``[-2.0, -1.5, 0.0]`` is the world
position (m) of the lower-left corner, so the map covers x in [-2, 4] m, y in [-1.5, 2.5] m.
Walls (black, 0) round the border, an inner wall with a doorway, and three boxes; the rest is
free (white, 254).  Run ``python make_small_lab.py [DIR]`` to write both files again.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PIL import Image

WIDTH, HEIGHT, RESOLUTION = 120, 80, 0.05  # pixels, pixels, m/pixel
ORIGIN = (-2.0, -1.5, 0.0)  # m, m, rad: the lower-left corner of the lower-left pixel
FREE, OCCUPIED = 254, 0

YAML = f"""image: small_lab.pgm
mode: trinary
resolution: {RESOLUTION}
origin: [{ORIGIN[0]}, {ORIGIN[1]}, {ORIGIN[2]}]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.25
"""


def draw() -> np.ndarray:
    """The image as uint8 rows, top row first (as a PGM stores it)."""
    up = np.full((HEIGHT, WIDTH), FREE, np.uint8)  # [row from the bottom, col]

    def box(x0: float, y0: float, x1: float, y1: float) -> None:
        """Fill the world rectangle [x0, x1] x [y0, y1] (m)."""
        c0, c1 = (round((x - ORIGIN[0]) / RESOLUTION) for x in (x0, x1))
        r0, r1 = (round((y - ORIGIN[1]) / RESOLUTION) for y in (y0, y1))
        up[r0:r1, c0:c1] = OCCUPIED

    up[:2, :] = up[-2:, :] = up[:, :2] = up[:, -2:] = OCCUPIED  # outer walls, 0.1 m thick
    box(1.0, -1.5, 1.15, 1.2)    # inner wall from the bottom, doorway above y = 1.2 m
    box(-0.6, -0.2, 0.2, 0.5)    # a box in the left room
    box(-1.5, 1.2, -0.8, 1.8)    # a shelf in the top-left corner
    box(2.2, -0.4, 3.0, 0.6)     # a box in the right room
    return up[::-1]


def main(out_dir: Path) -> None:
    Image.fromarray(draw(), mode="L").save(out_dir / "small_lab.pgm")
    (out_dir / "small_lab.yaml").write_text(YAML)


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent)
