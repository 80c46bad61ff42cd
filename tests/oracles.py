"""Independent test oracles (no prfplan code): import with ``sys.path`` as the tests do."""

from __future__ import annotations

import heapq
import math

import numpy as np


def octile_length(blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> float:
    """MovingAI's optimum: Dijkstra over ``blocked[y, x]``, 8-connected, diagonal sqrt 2,
    no corner cutting (a diagonal step needs both side cells free); ``start``/``goal``
    are ``(x, y)`` in the array's own frame; ``inf`` when unreachable."""
    h, w = blocked.shape

    def free(x: int, y: int) -> bool:
        return 0 <= x < w and 0 <= y < h and not blocked[y, x]

    best = {start: 0.0}
    queue = [(0.0, start)]
    while queue:
        d, (x, y) = heapq.heappop(queue)
        if (x, y) == goal:
            return d
        if d > best[(x, y)]:
            continue
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                if (dx, dy) == (0, 0) or not free(x + dx, y + dy):
                    continue
                if dx and dy and not (free(x + dx, y) and free(x, y + dy)):
                    continue
                nd = d + (math.sqrt(2.0) if dx and dy else 1.0)
                if nd < best.get((x + dx, y + dy), math.inf):
                    best[(x + dx, y + dy)] = nd
                    heapq.heappush(queue, (nd, (x + dx, y + dy)))
    return math.inf
