"""Which loader reads a file: dispatch on the extension (:func:`load_map`) and map detection
(:func:`is_map_path`, used to tell maps from scenario YAML files)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from prfplan.errors import ConfigError
from prfplan.world.maps.image import load_image_map
from prfplan.world.maps.movingai import load_movingai_map
from prfplan.world.maps.occupancy import OccupancyMap
from prfplan.world.maps.ros import load_ros_map
from prfplan.world.safeload import has_top_level_keys

MAP_LOADERS: dict[str, Callable[..., OccupancyMap]] = {
    ".yaml": load_ros_map,
    ".yml": load_ros_map,
    ".map": load_movingai_map,
    ".png": load_image_map,
    ".pgm": load_image_map,
    ".jpg": load_image_map,
    ".jpeg": load_image_map,
}


def load_map(path, **options) -> OccupancyMap:
    """Load any supported map, dispatching on the file extension through :data:`MAP_LOADERS`
    (``.yaml``/``.yml`` ROS map_server, ``.map`` MovingAI, ``.png``/``.pgm``/``.jpg`` image).
    ``options`` go to the loader."""
    p = Path(path)
    loader = MAP_LOADERS.get(p.suffix.lower())
    if loader is None:
        raise ConfigError(
            str(p),
            None,
            "a map file ending in " + ", ".join(sorted(MAP_LOADERS)),
            repr(p.suffix) if p.suffix else "no extension",
        )
    return loader(p, **options)


MAP_SUFFIXES = (".map", ".png", ".pgm", ".jpg", ".jpeg")


def is_map_path(path) -> bool:
    """True for a map file (MovingAI ``.map``, an image, or a ROS map_server YAML)."""
    path = Path(path)
    suffix = path.suffix.lower()
    return suffix in MAP_SUFFIXES or (suffix in (".yaml", ".yml") and _is_ros_map_yaml(path))


def _is_ros_map_yaml(path: Path) -> bool:
    # from the parse events only (safe loader limits; a problem is left for the scenario
    # loader to report precisely)
    return has_top_level_keys(path, ("image", "resolution"))
