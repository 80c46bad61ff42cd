"""Stage 8: matplotlib figures of the paper (Agg-safe, pyplot-free, return ``Figure``s).

Figures: :func:`bernstein_figure` (Fig. 1), :func:`grid_figure` (Figs. 6-9),
:func:`obprf_figure` (Fig. 11), :func:`vprf_pages_figure` / :func:`vprf_bar_figure`
(Fig. 13 a/c), :func:`plan_figure` (Fig. 14, ``prfplan plan --plot``); write them
with :func:`save_figure` (atomic).  Simulations: :func:`simulation_figure` (summary) and
:func:`write_animation` (GIF / MP4), see :mod:`prfplan.plotting.sim`.
"""

from prfplan.plotting.figures import (
    bernstein_basis,
    bernstein_figure,
    grid_figure,
    obprf_figure,
    occupancy_extent,
    plan_figure,
    vprf_bar_figure,
    vprf_pages_figure,
)
from prfplan.plotting.planview import plan_view, short_count, short_engine
from prfplan.plotting.save import save_figure
from prfplan.plotting.sim import (
    ANIMATION_WRITERS,
    MAX_FRAMES,
    animation_frame_times,
    simulation_figure,
    write_animation,
)

__all__ = [
    "ANIMATION_WRITERS",
    "MAX_FRAMES",
    "animation_frame_times",
    "bernstein_basis",
    "bernstein_figure",
    "grid_figure",
    "obprf_figure",
    "occupancy_extent",
    "plan_figure",
    "plan_view",
    "short_count",
    "short_engine",
    "save_figure",
    "simulation_figure",
    "vprf_bar_figure",
    "vprf_pages_figure",
    "write_animation",
]
