"""Draw ``small_lab.pgm`` + ``small_lab.yaml``: a ROS map_server map made for prfplan's examples.

120 x 80 pixels at 0.05 m (6 m x 4 m); the YAML origin ``[-2.0, -1.5, 0.0]`` is the world
position (m) of the lower-left corner, so the map covers x in [-2, 4] m, y in [-1.5, 2.5] m.
Walls (black, 0) round the border, an inner wall with a doorway, and three boxes; the rest is
free (white, 254).  Run ``python make_small_lab.py [DIR]`` to write the files again.

The same layout is also written as a MovingAI map, ``small_lab.map`` (30 x 20 cells: each
4 x 4 pixel block, blocked when any of its pixels is), with ``small_lab.scen``: a few queries
(cells ``x, y`` with y counted DOWN from the top row, as MovingAI does) and their optimal
8-connected lengths (diagonal sqrt(2), no corner cutting), computed here by Dijkstra.
"""

from __future__ import annotations

import heapq
import math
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


BLOCK = 4  # pixels per MovingAI cell
#: MovingAI queries (start x, y, goal x, y), y down from the top row
QUERIES = ((3, 16, 26, 3), (2, 2, 27, 17), (12, 8, 25, 7), (5, 12, 20, 15))


def movingai_blocked(image: np.ndarray) -> np.ndarray:
    """Blocked cells ``[y down, x]`` of the MovingAI version of ``image`` (top row first)."""
    h, w = image.shape[0] // BLOCK, image.shape[1] // BLOCK
    return (image.reshape(h, BLOCK, w, BLOCK) == OCCUPIED).any(axis=(1, 3))


def octile_length(blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> float:
    """Shortest 8-connected path length (cells) from ``start`` to ``goal`` (x, y), diagonal
    moves only when both side cells are free (MovingAI's rule)."""
    h, w = blocked.shape
    for x, y in (start, goal):
        if blocked[y, x]:
            raise ValueError(f"cell {(x, y)} is blocked")
    best = {start: 0.0}
    heap = [(0.0, start)]
    while heap:
        d, (x, y) = heapq.heappop(heap)
        if (x, y) == goal:
            return d
        if d > best[(x, y)]:
            continue
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                nx, ny = x + dx, y + dy
                if (dx, dy) == (0, 0) or not (0 <= nx < w and 0 <= ny < h) or blocked[ny, nx]:
                    continue
                if dx and dy and (blocked[y, nx] or blocked[ny, x]):
                    continue
                nd = d + (math.sqrt(2.0) if dx and dy else 1.0)
                if nd < best.get((nx, ny), math.inf):
                    best[(nx, ny)] = nd
                    heapq.heappush(heap, (nd, (nx, ny)))
    raise ValueError(f"no path from {start} to {goal}")


def movingai_text(blocked: np.ndarray) -> tuple[str, str]:
    """The ``.map`` and ``.scen`` file texts."""
    h, w = blocked.shape
    rows = ["".join("@" if b else "." for b in row) for row in blocked]
    map_text = f"type octile\nheight {h}\nwidth {w}\nmap\n" + "\n".join(rows) + "\n"
    scen = ["version 1"]
    for sx, sy, gx, gy in QUERIES:
        length = octile_length(blocked, (sx, sy), (gx, gy))
        scen.append(f"0\tsmall_lab.map\t{w}\t{h}\t{sx}\t{sy}\t{gx}\t{gy}\t{length:.8f}")
    return map_text, "\n".join(scen) + "\n"


def main(out_dir: Path) -> None:
    image = draw()
    Image.fromarray(image, mode="L").save(out_dir / "small_lab.pgm")
    (out_dir / "small_lab.yaml").write_text(YAML)
    map_text, scen_text = movingai_text(movingai_blocked(image))
    (out_dir / "small_lab.map").write_text(map_text)
    (out_dir / "small_lab.scen").write_text(scen_text)


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent)
