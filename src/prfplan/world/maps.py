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

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from prfplan.errors import ConfigError, LimitError

__all__ = [
    "MAX_CELLS",
    "MAP_LOADERS",
    "MapSizeError",
    "OccupancyMap",
    "ScenEntry",
    "load_image_map",
    "load_map",
    "load_movingai_map",
    "load_movingai_scen",
    "load_ros_map",
]

MAX_CELLS = 50_000_000  # default limit on width * height of any loaded map
YAW_TOLERANCE = 1e-9  # rad: |yaw| above this is a rotated map (rejected)

ROS_MODES = ("trinary", "scale", "raw")
MOVINGAI_FREE = ".G"
MOVINGAI_BLOCKED = "@OTSW"  # per issue 3: "@ O T S W blocked, . G free"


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
        object.__setattr__(self, "unknown_is_blocked", bool(self.unknown_is_blocked))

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


@dataclass(frozen=True)
class ScenEntry:
    """One MovingAI scenario row, converted to our node convention.

    ``start`` / ``goal`` are nodes ``(i, j)`` with ``j`` counted **up** from the bottom row:
    ``(i, j) = (x, height - 1 - y)`` for the file's ``(x, y)`` (y down from the top row).
    ``line`` is the 1-based line number in the ``.scen`` file.
    """

    bucket: int
    map_name: str
    width: int
    height: int
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal_length: float
    line: int = 0

    @property
    def start_movingai(self) -> tuple[int, int]:
        """``start`` in MovingAI coordinates ``(x, y)``, y down from the top row."""
        return (self.start[0], self.height - 1 - self.start[1])

    @property
    def goal_movingai(self) -> tuple[int, int]:
        """``goal`` in MovingAI coordinates ``(x, y)``, y down from the top row."""
        return (self.goal[0], self.height - 1 - self.goal[1])


# ---------------------------------------------------------------------------------- helpers
def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def _check_size(file: str, key: str, width: int, height: int, max_cells: int) -> None:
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
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise ConfigError(file, key, "an existing file", f"no such file {str(path)!r}") from None
    except OSError as exc:
        raise ConfigError(file, key, "a readable file", _one_line(exc)) from None


def _read_text(path: Path) -> str:
    data = _read_bytes(str(path), None, path)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return data.decode("latin-1")


# --------------------------------------------------------------------------------- images
_PGM_TOKEN = re.compile(rb"(?:\s|#[^\n\r]*)*([^\s#]+)")


def _parse_pgm(path: Path, data: bytes, max_cells: int) -> tuple[np.ndarray, int]:
    """Decode a PGM (``P5`` binary 8/16-bit or ``P2`` ASCII) -> ``(array [H, W] top row
    first, maxval)``.  The header is validated (and the size limit checked) first."""
    file = str(path)
    magic = data[:2]
    if magic not in (b"P5", b"P2"):
        raise ConfigError(
            file, "magic number", "a PGM header 'P5' (binary) or 'P2' (ASCII)", repr(magic)
        )
    pos = 2
    header = []
    for name in ("width", "height", "maxval"):
        m = _PGM_TOKEN.match(data, pos)
        if m is None:
            raise ConfigError(
                file, f"PGM header {name}", "an integer", "end of file (truncated header)"
            )
        token = m.group(1)
        if not token.isdigit():
            raise ConfigError(file, f"PGM header {name}", "an integer", repr(token[:20]))
        header.append(int(token))
        pos = m.end()
    width, height, maxval = header
    if not 1 <= maxval <= 65535:
        raise ConfigError(file, "PGM header maxval", "an integer in 1..65535", maxval)
    _check_size(file, "PGM header width x height", width, height, max_cells)
    count = width * height
    if magic == b"P5":
        if pos >= len(data) or data[pos : pos + 1] not in b" \t\r\n":
            raise ConfigError(
                file,
                "PGM header",
                "one whitespace byte before the pixels",
                "end of file" if pos >= len(data) else repr(data[pos : pos + 1]),
            )
        pos += 1
        dtype = np.dtype(np.uint8) if maxval < 256 else np.dtype(">u2")
        need = count * dtype.itemsize
        have = len(data) - pos
        if have < need:
            raise ConfigError(
                file,
                "PGM pixels",
                f"{need} bytes for {width} x {height} pixels",
                f"{have} bytes (truncated file)",
            )
        pixels = np.frombuffer(data, dtype=dtype, count=count, offset=pos)
    else:
        body = re.sub(rb"#[^\n\r]*", b" ", data[pos:])
        tokens = body.split()
        if len(tokens) < count:
            raise ConfigError(
                file,
                "PGM pixels",
                f"{count} values for {width} x {height} pixels",
                f"{len(tokens)} values (truncated file)",
            )
        try:
            pixels = np.array([int(t) for t in tokens[:count]], dtype=np.int64)
        except ValueError:
            raise ConfigError(
                file, "PGM pixels", "decimal integers", "a non-integer value"
            ) from None
    if int(pixels.max()) > maxval:
        raise ConfigError(file, "PGM pixels", f"values <= maxval {maxval}", int(pixels.max()))
    return pixels.reshape(height, width), maxval


def _load_image(path: Path, max_cells: int) -> tuple[np.ndarray, np.ndarray | None, int]:
    """``(colour [H, W, C] top row first, alpha [H, W] or None, maxval)`` of an image file.

    PGM is parsed here (header checked before allocation); anything else goes through Pillow
    (``Image.open`` reads only the header, so the size is checked before decoding)."""
    file = str(path)
    if not path.is_file():
        raise ConfigError(file, None, "an existing image file", "no such file")
    with open(path, "rb") as fh:
        head = fh.read(2)
    if path.suffix.lower() == ".pgm" or head in (b"P2", b"P5"):
        pixels, maxval = _parse_pgm(path, _read_bytes(file, None, path), max_cells)
        return pixels[:, :, None], None, maxval

    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            width, height = im.size
            _check_size(file, "image width x height", width, height, max_cells)
            im.load()
            mode = im.mode
            if mode == "P" or mode == "PA":
                im = im.convert("RGBA" if ("transparency" in im.info or mode == "PA") else "RGB")
            elif mode in ("1", "CMYK", "YCbCr", "LAB", "HSV"):
                im = im.convert("RGB" if mode != "1" else "L")
            mode = im.mode
            arr = np.asarray(im)
    except ConfigError:
        raise
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError) as exc:
        raise ConfigError(
            file, "image", "an image Pillow can decode (PNG, PGM, JPEG, ...)", _one_line(exc)
        ) from None
    if mode in ("I;16", "I;16B", "I;16L", "I"):
        return arr.astype(np.int64)[:, :, None], None, 65535
    if mode == "F":
        return np.clip(arr, 0.0, 255.0)[:, :, None], None, 255
    if arr.ndim == 2:
        return arr[:, :, None], None, 255
    if mode in ("LA", "RGBA"):
        return arr[:, :, :-1], arr[:, :, -1], 255
    return arr, None, 255


def _shade(
    colour: np.ndarray, alpha: np.ndarray | None, maxval: int, with_alpha: bool
) -> np.ndarray:
    """map_server's channel average on the 0..255 scale, float64 [H, W]."""
    if colour.shape[2] == 1 and (alpha is None or not with_alpha):
        v = colour[:, :, 0].astype(np.float64)
    else:
        total = colour.sum(axis=2, dtype=np.float64)
        n = colour.shape[2]
        if alpha is not None and with_alpha:
            total += alpha
            n += 1
        v = total / n
    if maxval != 255:
        v *= 255.0 / maxval
    return v


# ------------------------------------------------------------------------------ ROS maps
def _number(file: str, key: str, value, expected: str = "a number") -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(file, key, expected, value)
    return float(value)


def load_ros_map(
    yaml_path, unknown_is_blocked: bool = True, *, max_cells: int = MAX_CELLS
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
    text = _read_text(ypath)
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(file, None, "valid YAML", _one_line(exc)) from None
    if not isinstance(doc, dict):
        raise ConfigError(file, None, "a mapping of map_server keys", type(doc).__name__)
    for key in ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"):
        if key not in doc:
            raise ConfigError(file, key, "the key to be present (map_server)", "missing")

    image = doc["image"]
    if not isinstance(image, str) or not image:
        raise ConfigError(file, "image", "an image file name", image)
    resolution = _number(file, "resolution", doc["resolution"], "a finite number > 0 (m/px)")
    if not (math.isfinite(resolution) and resolution > 0):
        raise ConfigError(file, "resolution", "a finite number > 0 (m/px)", doc["resolution"])
    origin = doc["origin"]
    if not isinstance(origin, (list, tuple)) or len(origin) not in (2, 3):
        raise ConfigError(file, "origin", "a list [x, y, yaw] of finite numbers", origin)
    ox, oy, *rest = (
        _number(file, "origin", v, "a list [x, y, yaw] of finite numbers") for v in origin
    )
    yaw = rest[0] if rest else 0.0
    if not all(math.isfinite(v) for v in (ox, oy, yaw)):
        raise ConfigError(file, "origin", "a list [x, y, yaw] of finite numbers", origin)
    if abs(yaw) > YAW_TOLERANCE:
        raise ConfigError(file, "origin", "yaw 0 (rotated maps are not supported)", yaw)
    negate = doc["negate"]
    if not isinstance(negate, (bool, int, float)) or negate not in (0, 1):
        raise ConfigError(file, "negate", "0 or 1", doc["negate"])
    negate = int(negate)
    occ_th = _number(file, "occupied_thresh", doc["occupied_thresh"], "a number in [0, 1]")
    free_th = _number(file, "free_thresh", doc["free_thresh"], "a number in [0, 1]")
    for key, value in (("occupied_thresh", occ_th), ("free_thresh", free_th)):
        if not 0.0 <= value <= 1.0:  # also rejects NaN
            raise ConfigError(file, key, "a number in [0, 1]", doc[key])
    if not free_th < occ_th:
        raise ConfigError(file, "free_thresh", f"a value < occupied_thresh {occ_th}", free_th)
    mode = doc.get("mode", "trinary")
    if mode not in ROS_MODES:
        raise ConfigError(file, "mode", "one of trinary, scale, raw", mode)

    ipath = Path(os.path.expanduser(image))
    if not ipath.is_absolute():
        ipath = ypath.parent / ipath
    if not ipath.is_file():
        raise ConfigError(
            file, "image", "an existing image file (relative to the YAML)", str(ipath)
        )
    colour, alpha, maxval = _load_image(ipath, max_cells)
    v = _shade(colour, alpha, maxval, with_alpha=(mode == "trinary"))

    if mode == "raw":
        raw = np.rint(v)  # ROS 2: the shade itself, negate ignored
        unknown = raw > 100
        values = np.where(unknown, -1, raw).astype(np.int8)
        occupied = ~unknown & (raw / 100.0 > occ_th)
    else:
        p = v / 255.0 if negate else (255.0 - v) / 255.0
        occupied = p > occ_th
        free = p < free_th
        unknown = ~(occupied | free)
        values = np.where(occupied, 100, np.where(free, 0, -1)).astype(np.int8)
        if mode == "scale":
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
            unknown = transparent
    flip = slice(None, None, -1)
    h = resolution / 2
    return OccupancyMap(
        occupied=occupied[flip],
        resolution=resolution,
        origin=(ox + h, oy + h),
        unknown=unknown[flip],
        source=file,
        kind="ros",
        unknown_is_blocked=unknown_is_blocked,
        values=values[flip],
    )


# ------------------------------------------------------------------------------- MovingAI
def load_movingai_map(path, *, max_cells: int = MAX_CELLS) -> OccupancyMap:
    """Load a MovingAI ``.map``: ``type octile`` / ``height H`` / ``width W`` / ``map`` then
    ``H`` rows of ``W`` characters, ``.``/``G`` free, ``@ O T S W`` blocked.  The file's first
    row is the top; it becomes row ``H - 1``.  Resolution 1, origin ``(0, 0)``."""
    p = Path(path)
    file = str(p)
    lines = _read_text(p).splitlines()
    header: dict[str, str] = {}
    n = 0
    while n < len(lines) and "map" not in header:
        line = lines[n].strip()
        n += 1
        if not line:
            continue
        parts = line.split()
        key = parts[0].lower()
        if key == "map" and len(parts) == 1:
            header["map"] = ""
        elif key in ("type", "height", "width") and len(parts) == 2 and key not in header:
            header[key] = parts[1]
        else:
            raise ConfigError(
                file,
                f"line {n}",
                "a header line 'type octile', 'height H', 'width W' or 'map'",
                line,
            )
    for key in ("type", "height", "width", "map"):
        if key not in header:
            raise ConfigError(file, key, f"a '{key}' header line before the rows", "missing")
    if header["type"] != "octile":
        raise ConfigError(file, "type", "'octile'", header["type"])
    dims = {}
    for key in ("height", "width"):
        if not header[key].isdigit():
            raise ConfigError(file, key, "a positive integer", header[key])
        dims[key] = int(header[key])
    height, width = dims["height"], dims["width"]
    _check_size(file, "height x width", width, height, max_cells)
    rows = lines[n:]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) != height:
        raise ConfigError(file, "rows", f"{height} map rows (height)", f"{len(rows)} rows")
    allowed = MOVINGAI_FREE + MOVINGAI_BLOCKED
    occupied = np.zeros((height, width), bool)
    table = np.zeros(256, np.int8)  # 0 unknown char, 1 free, 2 blocked
    table[[ord(c) for c in MOVINGAI_FREE]] = 1
    table[[ord(c) for c in MOVINGAI_BLOCKED]] = 2
    for r, row in enumerate(rows):
        row = row.rstrip("\r")
        if len(row) != width:
            raise ConfigError(
                file, f"line {n + r + 1}", f"{width} characters (width)", f"{len(row)} characters"
            )
        codes = np.frombuffer(row.encode("latin-1", "replace"), np.uint8)
        kinds = table[codes]
        if not kinds.all():
            col = int(np.argmin(kinds))
            raise ConfigError(
                file,
                f"line {n + r + 1} column {col + 1}",
                f"one of {' '.join(allowed)}",
                repr(row[col]),
            )
        occupied[height - 1 - r] = kinds == 2
    return OccupancyMap(
        occupied=occupied,
        resolution=1.0,
        origin=(0.0, 0.0),
        unknown=np.zeros_like(occupied),
        source=file,
        kind="movingai",
    )


def load_movingai_scen(path, map=None) -> list[ScenEntry]:
    """Load a MovingAI ``.scen`` file (``version 1``; rows of 9 tab-separated fields
    ``bucket map width height start_x start_y goal_x goal_y optimal_length``).

    Coordinates are converted to nodes ``(i, j) = (x, height - 1 - y)`` (MovingAI's y runs
    down from the top row).  ``map`` (an :class:`OccupancyMap` or a path to a ``.map``), when
    given, must have each row's width and height; coordinates must lie inside the map.
    """
    p = Path(path)
    file = str(p)
    if map is not None and not isinstance(map, OccupancyMap):
        map = load_movingai_map(map)
    lines = _read_text(p).splitlines()
    first = next((k for k, line in enumerate(lines) if line.strip()), None)
    if first is None:
        raise ConfigError(file, "version", "a 'version 1' header line", "an empty file")
    head = lines[first].split()
    if len(head) != 2 or head[0].lower() != "version" or head[1] not in ("1", "1.0"):
        raise ConfigError(file, "line 1", "a 'version 1' header line", lines[first].strip())
    entries: list[ScenEntry] = []
    for k in range(first + 1, len(lines)):
        line = lines[k].rstrip("\r\n")
        if not line.strip():
            continue
        lineno = k + 1
        fields = line.split("\t")
        if len(fields) != 9:
            fields = line.split()  # some tools write spaces; map names have none
        if len(fields) != 9:
            raise ConfigError(
                file,
                f"line {lineno}",
                "9 tab-separated fields",
                f"{len(line.split(chr(9)))} fields",
            )
        try:
            bucket, width, height, sx, sy, gx, gy = (int(fields[i]) for i in (0, 2, 3, 4, 5, 6, 7))
            optimal = float(fields[8])
        except ValueError:
            raise ConfigError(
                file,
                f"line {lineno}",
                "integers bucket width height sx sy gx gy and a number length",
                line.strip(),
            ) from None
        if not math.isfinite(optimal) or optimal < 0:
            raise ConfigError(
                file, f"line {lineno}: optimal_length", "a finite number >= 0", fields[8]
            )
        if width < 1 or height < 1:
            raise ConfigError(
                file, f"line {lineno}: width x height", "positive integers", f"{width} x {height}"
            )
        if map is not None and (width, height) != (map.width, map.height):
            raise ConfigError(
                file,
                f"line {lineno}: width x height",
                f"the map's {map.width} x {map.height}",
                f"{width} x {height}",
            )
        for name, x, y in (("start", sx, sy), ("goal", gx, gy)):
            if not (0 <= x < width and 0 <= y < height):
                raise ConfigError(
                    file,
                    f"line {lineno}: {name}",
                    f"0 <= x < {width} and 0 <= y < {height}",
                    f"({x}, {y})",
                )
        entries.append(
            ScenEntry(
                bucket=bucket,
                map_name=fields[1],
                width=width,
                height=height,
                start=(sx, height - 1 - sy),
                goal=(gx, height - 1 - gy),
                optimal_length=optimal,
                line=lineno,
            )
        )
    return entries


# ---------------------------------------------------------------------------------- images
def load_image_map(
    path,
    resolution: float = 1.0,
    origin=(0.0, 0.0),
    threshold: float = 0.5,
    *,
    negate: bool = False,
    max_cells: int = MAX_CELLS,
) -> OccupancyMap:
    """A plain image as a map: **dark = occupied**.

    A pixel is occupied iff ``(255 - v) / 255 > threshold`` (``v`` = mean of its colour
    channels, alpha ignored; ``negate`` flips dark/light).  No unknown cells.  The top image
    row becomes the highest row.  ``origin`` is the world position of the **centre** of the
    lower-left pixel (our node convention, not ROS's corner).
    """
    p = Path(path)
    file = str(p)
    try:
        threshold = float(threshold)
    except (TypeError, ValueError):
        raise ConfigError(file, "threshold", "a number in [0, 1]", threshold) from None
    if not 0.0 <= threshold <= 1.0:
        raise ConfigError(file, "threshold", "a number in [0, 1]", threshold)
    colour, alpha, maxval = _load_image(p, max_cells)
    v = _shade(colour, alpha, maxval, with_alpha=False)
    darkness = v / 255.0 if negate else (255.0 - v) / 255.0
    occupied = (darkness > threshold)[::-1]
    return OccupancyMap(
        occupied=occupied,
        resolution=resolution,
        origin=origin,
        unknown=np.zeros_like(occupied),
        source=file,
        kind="image",
    )


# ------------------------------------------------------------------------------- dispatch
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
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError, UnicodeDecodeError):
        return False  # let the scenario loader report the problem precisely
    return isinstance(data, dict) and "image" in data and "resolution" in data
