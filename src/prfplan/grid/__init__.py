"""Stage 2: the grid, its fault nodes and blocked edges, and direction-pair frames."""

from prfplan.grid.lattice import Grid, Lattice
from prfplan.grid.frames import Frame, frame_for

__all__ = ["Grid", "Lattice", "Frame", "frame_for"]
