"""Stage 2: the grid, its fault nodes and blocked edges, and direction-pair frames."""

from prfplan.grid.frames import Frame, frame_for
from prfplan.grid.inflate import grid_from_occupancy_map, inflate, square_distance
from prfplan.grid.lattice import Grid, Lattice
from prfplan.grid.obprf import grid_from_obstacles, grid_from_scenario

__all__ = [
    "Grid",
    "Lattice",
    "Frame",
    "frame_for",
    "grid_from_obstacles",
    "grid_from_scenario",
    "inflate",
    "square_distance",
    "grid_from_occupancy_map",
]
