"""Direction pairs: reflect any start/goal pair into the canonical Up/Right frame and back.

In the canonical frame a path goes from local node (0, 0) to (m, n) with moves
Up (0, +local y) and Right (1, +local x).  The frame's signs ``sx``, ``sy`` (+1 or -1)
say whether local x / y run along or against the grid's i / j.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from prfplan.grid.lattice import Grid, Lattice

PAIR_NAMES = {(1, 1): "up/right", (-1, 1): "up/left", (1, -1): "down/right", (-1, -1): "down/left"}


@dataclass(frozen=True)
class Frame:
    """The sub-box of a grid between ``start`` and ``goal`` nodes, reflected to Up/Right."""

    start: tuple[int, int]
    goal: tuple[int, int]

    @property
    def sx(self) -> int:
        return 1 if self.goal[0] >= self.start[0] else -1

    @property
    def sy(self) -> int:
        return 1 if self.goal[1] >= self.start[1] else -1

    @property
    def m(self) -> int:
        return abs(self.goal[0] - self.start[0])

    @property
    def n(self) -> int:
        return abs(self.goal[1] - self.start[1])

    @property
    def pair(self) -> str:
        """Direction pair name, e.g. ``"up/right"`` or ``"down/left"``."""
        return PAIR_NAMES[(self.sx, self.sy)]

    def to_grid(self, local) -> np.ndarray:
        """Local nodes ``(K, 2)`` (a, b) -> grid nodes ``(K, 2)`` int (i, j)."""
        ab = np.asarray(local, dtype=np.int64).reshape(-1, 2)
        return np.column_stack(
            (self.start[0] + self.sx * ab[:, 0], self.start[1] + self.sy * ab[:, 1])
        )

    def to_local(self, nodes) -> np.ndarray:
        """Grid nodes ``(K, 2)`` (i, j) -> local nodes ``(K, 2)`` int (a, b)."""
        ij = np.asarray(nodes, dtype=np.int64).reshape(-1, 2)
        return np.column_stack(
            ((ij[:, 0] - self.start[0]) * self.sx, (ij[:, 1] - self.start[1]) * self.sy)
        )

    def _axes(self) -> tuple[slice, slice]:
        """Slices of grid columns (local a = 0..m) and rows (local b = 0..n), as views."""
        return _axis(self.start[0], self.goal[0]), _axis(self.start[1], self.goal[1])

    def local_field(self, field: np.ndarray) -> np.ndarray:
        """A node array ``[j, i]`` of the grid -> its sub-box in local ``[b, a]`` order."""
        cols, rows = self._axes()
        return np.asarray(field)[rows, cols]

    def lattice(self, grid: Grid) -> Lattice:
        """The canonical Up/Right lattice of this frame's sub-box of ``grid``."""
        cols, rows = self._axes()
        # Local right edge (a, b)-(a+1, b) is the grid edge between columns a and a+1,
        # stored at the smaller column: the same slice shortened by one at its far end.
        edge_cols = _edge_axis(self.start[0], self.goal[0])
        edge_rows = _edge_axis(self.start[1], self.goal[1])
        return Lattice(self.m, self.n, grid.fault[rows, cols],
                       grid.blocked_right[rows, edge_cols], grid.blocked_up[edge_rows, cols])


def _axis(a: int, b: int) -> slice:
    """Indices a, a +- 1, ..., b as a slice (step -1 when b < a)."""
    if b >= a:
        return slice(a, b + 1)
    return slice(a, b - 1 if b > 0 else None, -1)


def _edge_axis(a: int, b: int) -> slice:
    """Edge indices min(k, k+1) along a..b: a..b-1 forwards, a-1..b backwards."""
    if b >= a:
        return slice(a, b)
    return slice(a - 1, b - 1 if b > 0 else None, -1)


def frame_for(start: tuple[int, int], goal: tuple[int, int]) -> Frame:
    """The frame from grid node ``start`` to grid node ``goal`` (both ``(i, j)``)."""
    return Frame((int(start[0]), int(start[1])), (int(goal[0]), int(goal[1])))
