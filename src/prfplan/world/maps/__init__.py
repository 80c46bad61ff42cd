"""Real map formats: ROS map_server (YAML + PGM/PNG), MovingAI ``.map``/``.scen``, images.

Every loader returns an :class:`OccupancyMap`; :func:`prfplan.grid.grid_from_occupancy_map`
turns it into a :class:`prfplan.grid.Grid` (obstacles grown by a clearance).

Conventions (the ones of ``docs/ARCHITECTURE.md``):

* Arrays are indexed ``[row = y, col = x]``; **row 0 is the lowest row** (y up).  Image files
  and MovingAI maps store their *top* row first; loaders flip them (``array[::-1]``).
* Cell ``(x, y)`` of a map is node ``(i = x, j = y)`` of the grid; its **centre** is the node,
  at ``origin + (i * resolution, j * resolution)``, and the blocked cell is the square of side
  ``resolution`` centred there.  ``OccupancyMap.origin`` is therefore the world position of the
  **centre** of cell ``(0, 0)`` (the lower-left cell).
* ROS map_server's ``origin: [x, y, yaw]`` is the lower-left **corner** of the lower-left pixel
  (the corner of the map extent).  We convert it once, on load::

      OccupancyMap.origin = (ros_x + resolution / 2, ros_y + resolution / 2)

  and :attr:`OccupancyMap.corner` gives the ROS value back.  A world point ``(px, py)`` lies in
  ROS cell ``(floor((px - ros_x) / res), floor((py - ros_y) / res))`` — the same cell whose
  centre is our node.  Maps with ``yaw != 0`` are rejected (a rotated map would break the
  axis-aligned grid).
* MovingAI maps have no metric frame: resolution 1, origin ``(0, 0)`` (cell (0, 0)'s centre).
  MovingAI ``.scen`` coordinates ``(x, y)`` count ``y`` **down from the top row**; a scenario's
  cell is our node ``(i, j) = (x, H - 1 - y)``.

Pixel classes follow map_server (ROS 1 ``image_loader.cpp`` / ROS 2 ``nav2_map_server``
``map_io.cpp``): the shade of a pixel is the **mean of its colour channels** (R, G, B — in
``trinary`` mode the alpha channel is averaged in too, as map_server does; a grey image has one
channel), ``p = (255 - v) / 255`` (``negate: 0``) or ``p = v / 255`` (``negate: 1``), with ``v``
the shade on 0..255 (16-bit images are scaled by their maximum value).  ``p > occupied_thresh``
is occupied, ``p < free_thresh`` is free, anything else is unknown (``trinary``, the default).
``scale`` keeps intermediate values as free-ish probabilities 1..99 in :attr:`values` (not
occupied, not unknown) and makes non-opaque pixels unknown; ``raw`` takes the shade ``v`` itself
as the occupancy value 0..100 (values above 100 are unknown, ``negate`` ignored, as in ROS 2);
a raw cell is occupied when ``v / 100 > occupied_thresh``.  Keys other than the map_server keys
are ignored, as map_server does.

Errors are :class:`prfplan.errors.ConfigError` with the one-line message
``FILE: KEY: expected X, found Y``; maps larger than ``max_cells`` raise :class:`MapSizeError`
(a ``ConfigError`` and a ``LimitError``), checked from the header before any pixel is allocated.
"""

from prfplan.world.maps.detect import MAP_LOADERS, MAP_SUFFIXES, is_map_path, load_map
from prfplan.world.maps.image import load_image_map
from prfplan.world.maps.movingai import (
    MOVINGAI_BLOCKED,
    MOVINGAI_FREE,
    ScenEntry,
    load_movingai_map,
    load_movingai_scen,
)
from prfplan.world.maps.occupancy import MAX_CELLS, MapSizeError, OccupancyMap
from prfplan.world.maps.ros import ROS_MODES, YAW_TOLERANCE, load_ros_map

__all__ = [
    "MAX_CELLS",
    "MAP_LOADERS",
    "MAP_SUFFIXES",
    "MOVINGAI_BLOCKED",
    "MOVINGAI_FREE",
    "ROS_MODES",
    "YAW_TOLERANCE",
    "MapSizeError",
    "OccupancyMap",
    "ScenEntry",
    "is_map_path",
    "load_image_map",
    "load_map",
    "load_movingai_map",
    "load_movingai_scen",
    "load_ros_map",
]
