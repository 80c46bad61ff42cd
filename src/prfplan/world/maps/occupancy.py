"""The occupancy map every loader returns, its size limit and the file-reading helpers the
loaders share (conventions: see :mod:`prfplan.world.maps`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from prfplan.errors import ConfigError, ConfigLimitError, LimitError
from prfplan.io import limit, read_regular_file
from prfplan.world.safeload import current

#: default limit on width * height of any loaded map, and on the nodes of a scenario's grid
#: (environment override: ``PRFPLAN_MAX_CELLS``)
MAX_CELLS = 50_000_000
#: bytes: the largest map file read (MovingAI ``.map``/``.scen``, PGM/PNG/JPEG image;
#: environment override ``PRFPLAN_MAX_MAP_BYTES``)
MAX_MAP_BYTES = 256 * 1024 * 1024


def max_cells_now(max_cells: int | None) -> int:
    """``max_cells``, or when None the cell limit in force (``PRFPLAN_MAX_CELLS`` or
    :data:`MAX_CELLS`)."""
    return int(limit("MAX_CELLS", MAX_CELLS)) if max_cells is None else max_cells


class MapSizeError(ConfigError, LimitError):
    """A map whose header claims more cells than the configured ``max_cells``."""


# ---------------------------------------------------------------------------------- the map
def _frozen(array, dtype) -> np.ndarray:
    a = np.array(array, dtype=dtype, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class OccupancyMap:
    """An occupancy map in the world frame (x right, y up, metres).

    ``occupied[y, x]`` / ``unknown[y, x]``: bool, row 0 = lowest row.  ``resolution``: metres
    per cell.  ``origin``: world ``(x, y)`` of the **centre** of cell (0, 0) (for ROS maps:
    the YAML origin + resolution / 2).  ``source``: the file loaded.  ``kind``: ``"ros"``,
    ``"movingai"`` or ``"image"``.  ``unknown_is_blocked``: whether unknown cells count as
    blocked for planning (:attr:`blocked`).  ``values``: optional int8 map_server
    OccupancyGrid values ``[y, x]`` (-1 unknown, 0..100), ROS maps only.
    """

    occupied: np.ndarray = field(repr=False)
    resolution: float
    origin: tuple[float, float]
    unknown: np.ndarray = field(repr=False)
    source: str | None = None
    kind: str = "array"
    unknown_is_blocked: bool = True
    values: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self):
        occ = np.asarray(self.occupied)
        if occ.ndim != 2 or occ.shape[0] < 1 or occ.shape[1] < 1:
            raise ConfigError(
                self.source, "occupied", "a non-empty 2-D array [y, x]", f"shape {occ.shape}"
            )
        object.__setattr__(self, "occupied", _frozen(occ, bool))
        unk = np.zeros(occ.shape, bool) if self.unknown is None else np.asarray(self.unknown)
        if unk.shape != occ.shape:
            raise ConfigError(self.source, "unknown", f"shape {occ.shape}", f"shape {unk.shape}")
        object.__setattr__(self, "unknown", _frozen(unk, bool))
        if self.values is not None:
            val = np.asarray(self.values)
            if val.shape != occ.shape:
                raise ConfigError(self.source, "values", f"shape {occ.shape}", f"shape {val.shape}")
            object.__setattr__(self, "values", _frozen(val, np.int8))
        res = float(self.resolution)
        if not (math.isfinite(res) and res > 0):
            raise ConfigError(
                self.source, "resolution", "a finite number > 0 (m/cell)", self.resolution
            )
        object.__setattr__(self, "resolution", res)
        origin = tuple(float(v) for v in np.asarray(self.origin, dtype=float).reshape(-1))
        if len(origin) != 2 or not all(math.isfinite(v) for v in origin):
            raise ConfigError(self.source, "origin", "two finite numbers (m)", self.origin)
        object.__setattr__(self, "origin", origin)
        self._check_limits()
        object.__setattr__(self, "unknown_is_blocked", bool(self.unknown_is_blocked))

    def _check_limits(self) -> None:
        """Resolution and extent within :data:`~prfplan.world.safeload.MIN_CELL` and
        :data:`~prfplan.world.safeload.MAX_COORDINATE` (so that no two nodes collapse)."""
        min_cell, top = current("MIN_CELL"), current("MAX_COORDINATE")
        if self.resolution < min_cell:
            raise ConfigLimitError(self.source, "resolution", f"at least {min_cell:g} m/cell "
                                   "(PRFPLAN_MIN_CELL)", f"{self.resolution:g}")
        x0, x1, y0, y1 = self.extent
        if not max(abs(x0), abs(x1), abs(y0), abs(y1)) <= top:
            raise ConfigLimitError(self.source, "origin", f"a map within {top:g} m of (0, 0) "
                                   "(PRFPLAN_MAX_COORDINATE)",
                                   f"x {x0:g} .. {x1:g}, y {y0:g} .. {y1:g}")

    # ------------------------------------------------------------------ shape & geometry
    @property
    def shape(self) -> tuple[int, int]:
        """``(height, width)`` in cells = (rows = y, cols = x)."""
        return self.occupied.shape

    @property
    def width(self) -> int:
        return int(self.occupied.shape[1])

    @property
    def height(self) -> int:
        return int(self.occupied.shape[0])

    @property
    def blocked(self) -> np.ndarray:
        """Cells a planner must avoid: occupied, plus unknown if ``unknown_is_blocked``."""
        if self.unknown_is_blocked:
            return self.occupied | self.unknown
        return self.occupied.copy()

    @property
    def free(self) -> np.ndarray:
        """Cells known to be free (neither occupied nor unknown)."""
        return ~(self.occupied | self.unknown)

    @property
    def corner(self) -> tuple[float, float]:
        """World ``(x, y)`` of the lower-left corner of the map (ROS map_server's origin)."""
        h = self.resolution / 2
        return (self.origin[0] - h, self.origin[1] - h)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, ymin, ymax)`` of the area covered by the cells (m)."""
        x0, y0 = self.corner
        return (x0, x0 + self.width * self.resolution, y0, y0 + self.height * self.resolution)

    def cell_xy(self, cells) -> np.ndarray:
        """World centres ``(K, 2)`` of cells ``(i, j)`` (= grid nodes), ``(K, 2)`` (x, y)."""
        ij = np.asarray(cells, dtype=float).reshape(-1, 2)
        return np.asarray(self.origin) + ij * self.resolution

    def cell_of(self, point) -> tuple[int, int]:
        """The cell ``(i, j)`` containing world ``point`` (may be outside the map)."""
        p = np.asarray(point, dtype=float).reshape(2)
        ij = np.floor((p - np.asarray(self.corner)) / self.resolution)
        return int(ij[0]), int(ij[1])

    def fractions(self) -> dict[str, float]:
        """Fractions of cells that are ``occupied``, ``free`` and ``unknown``."""
        total = self.occupied.size
        occ = float(np.count_nonzero(self.occupied)) / total
        unk = float(np.count_nonzero(self.unknown & ~self.occupied)) / total
        return {"occupied": occ, "free": 1.0 - occ - unk, "unknown": unk}


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def _check_size(file: str, key: str, width: int, height: int, max_cells: int | None) -> None:
    max_cells = max_cells_now(max_cells)
    if width < 1 or height < 1:
        raise ConfigError(file, key, "width and height >= 1", f"{width} x {height}")
    if width * height > max_cells:
        raise MapSizeError(
            file,
            key,
            f"at most {max_cells} cells (max_cells)",
            f"{width} x {height} = {width * height} cells",
        )


def _read_bytes(file: str, key: str | None, path: Path) -> bytes:
    """The bytes of the map file ``path``: a regular file of at most :data:`MAX_MAP_BYTES`
    (no device, FIFO or symlink loop; :func:`prfplan.io.read_regular_file`)."""
    return read_regular_file(path, int(limit("MAX_MAP_BYTES", MAX_MAP_BYTES)),
                             file=file if path == Path(file) else str(path), key=key)


def _read_text(path: Path) -> str:
    data = _read_bytes(str(path), None, path)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return data.decode("latin-1")
