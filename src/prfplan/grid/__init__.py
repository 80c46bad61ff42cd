"""Stage 2: the grid, its fault nodes and blocked edges, and direction-pair frames."""

from prfplan.grid.frames import Frame, frame_for
from prfplan.grid.lattice import Grid, Lattice

__all__ = ["Grid", "Lattice", "Frame", "frame_for"]
