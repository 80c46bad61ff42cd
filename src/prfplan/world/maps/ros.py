"""ROS map_server maps: a YAML file (``image``, ``resolution``, ``origin``, ``negate``,
thresholds, ``mode``) plus a PGM/PNG image, with map_server's pixel semantics."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prfplan.errors import ConfigError
from prfplan.world.maps.image import _load_image, _shade
from prfplan.world.maps.occupancy import OccupancyMap
from prfplan.world.safeload import load_yaml

YAW_TOLERANCE = 1e-9  # rad: |yaw| above this is a rotated map (rejected)

ROS_MODES = ("trinary", "scale", "raw")


def _number(file: str, key: str, value: object, expected: str = "a number") -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(file, key, expected, value)
    return float(value)


@dataclass(frozen=True)
class RosMapHeader:
    """The validated map_server keys of a ROS map YAML (``origin`` = the lower-left corner)."""

    image: str
    resolution: float  # m/px
    origin: tuple[float, float]  # m, ROS corner convention
    negate: int
    occupied_thresh: float
    free_thresh: float
    mode: str


REQUIRED_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")


def _read_ros_yaml(ypath: Path) -> dict:
    file = str(ypath)
    doc = load_yaml(ypath, file=file)  # regular file, size, depth and alias limits
    if not isinstance(doc, dict):
        raise ConfigError(file, None, "a mapping of map_server keys", type(doc).__name__)
    for key in REQUIRED_KEYS:
        if key not in doc:
            raise ConfigError(file, key, "the key to be present (map_server)", "missing")
    return doc


def _ros_origin(file: str, origin: object) -> tuple[float, float]:
    expected = "a list [x, y, yaw] of finite numbers"
    if not isinstance(origin, (list, tuple)) or len(origin) not in (2, 3):
        raise ConfigError(file, "origin", expected, origin)
    ox, oy, *rest = (_number(file, "origin", v, expected) for v in origin)
    yaw = rest[0] if rest else 0.0
    if not all(math.isfinite(v) for v in (ox, oy, yaw)):
        raise ConfigError(file, "origin", expected, origin)
    if abs(yaw) > YAW_TOLERANCE:
        raise ConfigError(file, "origin", "yaw 0 (rotated maps are not supported)", yaw)
    return ox, oy


def _ros_thresholds(file: str, doc: dict) -> tuple[float, float]:
    occ_th = _number(file, "occupied_thresh", doc["occupied_thresh"], "a number in [0, 1]")
    free_th = _number(file, "free_thresh", doc["free_thresh"], "a number in [0, 1]")
    for key, value in (("occupied_thresh", occ_th), ("free_thresh", free_th)):
        if not 0.0 <= value <= 1.0:  # also rejects NaN
            raise ConfigError(file, key, "a number in [0, 1]", doc[key])
    if not free_th < occ_th:
        raise ConfigError(file, "free_thresh", f"a value < occupied_thresh {occ_th}", free_th)
    return occ_th, free_th


def parse_ros_header(file: str, doc: dict) -> RosMapHeader:
    """Validate the map_server keys of ``doc`` (read from ``file``)."""
    image = doc["image"]
    if not isinstance(image, str) or not image:
        raise ConfigError(file, "image", "an image file name", image)
    resolution = _number(file, "resolution", doc["resolution"], "a finite number > 0 (m/px)")
    if not (math.isfinite(resolution) and resolution > 0):
        raise ConfigError(file, "resolution", "a finite number > 0 (m/px)", doc["resolution"])
    origin = _ros_origin(file, doc["origin"])
    negate = doc["negate"]
    if not isinstance(negate, (bool, int, float)) or negate not in (0, 1):
        raise ConfigError(file, "negate", "0 or 1", doc["negate"])
    occ_th, free_th = _ros_thresholds(file, doc)
    mode = doc.get("mode", "trinary")
    if mode not in ROS_MODES:
        raise ConfigError(file, "mode", "one of trinary, scale, raw", mode)
    return RosMapHeader(image, resolution, origin, int(negate), occ_th, free_th, mode)


def _image_path(ypath: Path, image: str) -> Path:
    ipath = Path(os.path.expanduser(image))
    if not ipath.is_absolute():
        ipath = ypath.parent / ipath
    if not ipath.is_file():
        raise ConfigError(
            str(ypath), "image", "an existing image file (relative to the YAML)", str(ipath)
        )
    return ipath


Cells = tuple[np.ndarray, np.ndarray, np.ndarray]  # occupied, unknown, values [H, W] top first


def _classify_raw(v: np.ndarray, occ_th: float) -> Cells:
    raw = np.rint(v)  # ROS 2: the shade itself, negate ignored
    unknown = raw > 100
    values = np.where(unknown, -1, raw).astype(np.int8)
    occupied = ~unknown & (raw / 100.0 > occ_th)
    return occupied, unknown, values


def _classify(v: np.ndarray, alpha: np.ndarray | None, header: RosMapHeader) -> Cells:
    """map_server's pixel classes of shades ``v`` (0..255) in ``header.mode``."""
    occ_th, free_th = header.occupied_thresh, header.free_thresh
    if header.mode == "raw":
        return _classify_raw(v, occ_th)
    p = v / 255.0 if header.negate else (255.0 - v) / 255.0
    occupied = p > occ_th
    free = p < free_th
    unknown = ~(occupied | free)
    values = np.where(occupied, 100, np.where(free, 0, -1)).astype(np.int8)
    if header.mode != "scale":
        return occupied, unknown, values
    mid = unknown.copy()
    if alpha is not None:
        opaque = alpha >= 255
        mid &= opaque
        transparent = ~opaque
        occupied &= opaque
        values[transparent] = -1
    else:
        transparent = np.zeros_like(mid)
    scaled = np.rint((p - free_th) / (occ_th - free_th) * 100.0)
    values = np.where(mid, np.clip(scaled, 0, 100), values).astype(np.int8)
    return occupied, transparent, values


def load_ros_map(
    yaml_path: str | os.PathLike,
    unknown_is_blocked: bool = True,
    *,
    max_cells: int | None = None,
) -> OccupancyMap:
    """Load a ROS map_server map (YAML + PGM/PNG image) with map_server's semantics.

    Required keys: ``image`` (relative to the YAML's folder), ``resolution`` (m/px),
    ``origin [x, y, yaw]`` (lower-left corner of the lower-left pixel; ``yaw`` must be 0),
    ``negate`` (0/1), ``occupied_thresh``, ``free_thresh`` (``0 <= free < occupied <= 1``);
    optional ``mode`` (``trinary`` default, ``scale``, ``raw``).  ``unknown_is_blocked``
    decides whether unknown cells are blocked for planning.  Returns an
    :class:`OccupancyMap` with ``origin`` = YAML origin + resolution / 2 (cell centre).
    """
    ypath = Path(yaml_path)
    file = str(ypath)
    header = parse_ros_header(file, _read_ros_yaml(ypath))
    colour, alpha, maxval = _load_image(_image_path(ypath, header.image), max_cells)
    v = _shade(colour, alpha, maxval, with_alpha=(header.mode == "trinary"))
    occupied, unknown, values = _classify(v, alpha, header)
    flip = slice(None, None, -1)
    h = header.resolution / 2
    ox, oy = header.origin
    return OccupancyMap(
        occupied=occupied[flip],
        resolution=header.resolution,
        origin=(ox + h, oy + h),
        unknown=unknown[flip],
        source=file,
        kind="ros",
        unknown_is_blocked=unknown_is_blocked,
        values=values[flip],
    )
