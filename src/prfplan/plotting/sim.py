"""Plots of a simulation run: a summary figure and a headless GIF / MP4 animation.

The jobs live in their own modules: :mod:`prfplan.plotting.simbase` (reading the result,
drawing the map), :mod:`prfplan.plotting.simfigure` (the summary figure),
:mod:`prfplan.plotting.animation` (frames and :func:`write_animation`) and
:mod:`prfplan.plotting.writers` (GIF / MP4 writers); this module gathers their public names.

Both functions take a ``SimResult`` of :mod:`prfplan.sim.simulate` (docs/SIMULATION.md)
and only read its duck-typed fields, so any object with the same attributes works:

* ``status`` (``reached`` | ``collision`` | ``timeout`` | ``no_path``);
* ``trajectory``: mapping of equal-length arrays ``t, x, y, theta, v`` (``omega`` unused);
* ``events``: ``SimEvent(t, kind, data)`` items (or mappings ``{"t", "kind", ...}``);
* ``plans``: ``(t, curve (S, 2))`` pairs, the first plan and every replan;
* ``detections``: ``(t, obstacle index, x, y)``;
* ``metrics``: mapping (``time``, ``distance``, ``replans``, ``min_clearance``,
  ``cross_track_max``, ...);
* ``scenario``: a :class:`~prfplan.world.scenario.Scenario` (``grid``, ``obstacles`` with
  ``hidden`` / ``appear_at`` / ``vanish_at`` / ``active_at``, ``robot`` with ``radius``,
  ``margin``, ``camera.fov_deg``, ``camera.range``, ``occupancy`` (``blocked``,
  ``origin`` = centre of cell (0, 0), ``resolution``) or None, ``route``).

Knowledge shown in plots follows the simulator's rule: an obstacle is *known* from t = 0 if
it is not hidden and active at t = 0, otherwise from its first detection.

:func:`simulation_figure` returns a pyplot-free :class:`~matplotlib.figure.Figure` (write it
with :func:`prfplan.plotting.save_figure`).  :func:`write_animation` renders frames with ONE
figure whose artists are updated in place and writes them with the writer registered for
the file suffix in :data:`ANIMATION_WRITERS` (``.gif``: Pillow, ``.mp4``: imageio-ffmpeg),
atomically (temporary file in the target directory, then :func:`os.replace`).

Artist gids (for tests and callers): ``obstacle``, ``obstacle_hidden``, ``obstacle_timed``,
``occupancy``, ``plan_curve``, ``trace``, ``trace_speed``, ``detections``, ``replans``,
``collisions``, ``waypoints``, ``start``, ``goal``, ``robot``, ``robot_heading``,
``robot_clearance``, ``metrics``, ``speed_colorbar``; in the animation also ``camera``,
``current_plan``, ``old_plans``, ``clock``.
"""

from prfplan.plotting.animation import MAX_FRAMES, animation_frame_times, write_animation
from prfplan.plotting.simfigure import simulation_figure
from prfplan.plotting.writers import ANIMATION_WRITERS

__all__ = [
    "ANIMATION_WRITERS",
    "MAX_FRAMES",
    "animation_frame_times",
    "simulation_figure",
    "write_animation",
]
