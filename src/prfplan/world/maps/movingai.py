"""MovingAI benchmark files: ``.map`` grids and ``.scen`` scenario lists."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prfplan.errors import ConfigError
from prfplan.world.maps.occupancy import OccupancyMap, _check_size, _read_text

MOVINGAI_FREE = ".G"
MOVINGAI_BLOCKED = "@OTSW"  # per issue 3: "@ O T S W blocked, . G free"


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


def _movingai_header(file: str, lines: list[str]) -> tuple[dict[str, str], int]:
    """The header keys of a ``.map`` and the index of its first map row."""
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
                f"a line of {len(line)} characters (not a MovingAI header)",
            )
    for key in ("type", "height", "width", "map"):
        if key not in header:
            raise ConfigError(file, key, f"a '{key}' header line before the rows", "missing")
    if header["type"] != "octile":
        raise ConfigError(file, "type", "'octile'", header["type"])
    return header, n


def _movingai_dims(file: str, header: dict[str, str], max_cells: int | None) -> tuple[int, int]:
    dims = {}
    for key in ("height", "width"):
        if not header[key].isdigit():
            raise ConfigError(file, key, "a positive integer", header[key])
        dims[key] = int(header[key])
    height, width = dims["height"], dims["width"]
    _check_size(file, "height x width", width, height, max_cells)
    return height, width


def _movingai_rows(file: str, rows: list[str], first: int, width: int) -> np.ndarray:
    """``occupied [H, W]`` (row 0 lowest) of the map rows (file line ``first + 1`` on)."""
    height = len(rows)
    allowed = MOVINGAI_FREE + MOVINGAI_BLOCKED
    occupied = np.zeros((height, width), bool)
    table = np.zeros(256, np.int8)  # 0 unknown char, 1 free, 2 blocked
    table[[ord(c) for c in MOVINGAI_FREE]] = 1
    table[[ord(c) for c in MOVINGAI_BLOCKED]] = 2
    for r, text in enumerate(rows):
        row = text.rstrip("\r")
        lineno = first + r + 1
        if len(row) != width:
            raise ConfigError(
                file, f"line {lineno}", f"{width} characters (width)", f"{len(row)} characters"
            )
        codes = np.frombuffer(row.encode("latin-1", "replace"), np.uint8)
        kinds = table[codes]
        if not kinds.all():
            col = int(np.argmin(kinds))
            raise ConfigError(
                file,
                f"line {lineno} column {col + 1}",
                f"one of {' '.join(allowed)}",
                repr(row[col]),
            )
        occupied[height - 1 - r] = kinds == 2
    return occupied


def load_movingai_map(path: str | os.PathLike, *, max_cells: int | None = None) -> OccupancyMap:
    """Load a MovingAI ``.map``: ``type octile`` / ``height H`` / ``width W`` / ``map`` then
    ``H`` rows of ``W`` characters, ``.``/``G`` free, ``@ O T S W`` blocked.  The file's first
    row is the top; it becomes row ``H - 1``.  Resolution 1, origin ``(0, 0)``."""
    p = Path(path)
    file = str(p)
    lines = _read_text(p).splitlines()
    header, n = _movingai_header(file, lines)
    height, width = _movingai_dims(file, header, max_cells)
    rows = lines[n:]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) != height:
        raise ConfigError(file, "rows", f"{height} map rows (height)", f"{len(rows)} rows")
    occupied = _movingai_rows(file, rows, n, width)
    return OccupancyMap(
        occupied=occupied,
        resolution=1.0,
        origin=(0.0, 0.0),
        unknown=np.zeros_like(occupied),
        source=file,
        kind="movingai",
    )


def _scen_fields(file: str, lineno: int, line: str) -> list[str]:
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
    return fields


def _scen_entry(file: str, lineno: int, line: str, map: OccupancyMap | None) -> ScenEntry:
    """One ``.scen`` row (file line ``lineno``), checked against ``map`` when given."""
    fields = _scen_fields(file, lineno, line)
    try:
        bucket, width, height, sx, sy, gx, gy = (int(fields[i]) for i in (0, 2, 3, 4, 5, 6, 7))
        optimal = float(fields[8])
    except ValueError:
        raise ConfigError(
            file,
            f"line {lineno}",
            "integers bucket width height sx sy gx gy and a number length",
            "other fields",
        ) from None
    if not math.isfinite(optimal) or optimal < 0:
        raise ConfigError(file, f"line {lineno}: optimal_length", "a finite number >= 0",
                          fields[8][:30])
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
    return ScenEntry(
        bucket=bucket,
        map_name=fields[1],
        width=width,
        height=height,
        start=(sx, height - 1 - sy),
        goal=(gx, height - 1 - gy),
        optimal_length=optimal,
        line=lineno,
    )


def load_movingai_scen(
    path: str | os.PathLike, map: OccupancyMap | str | os.PathLike | None = None
) -> list[ScenEntry]:
    """Load a MovingAI ``.scen`` file (``version 1``; rows of 9 tab-separated fields
    ``bucket map width height start_x start_y goal_x goal_y optimal_length``).

    Coordinates are converted to nodes ``(i, j) = (x, height - 1 - y)`` (MovingAI's y runs
    down from the top row).  ``map`` (an :class:`OccupancyMap` or a path to a ``.map``), when
    given, must have each row's width and height; coordinates must lie inside the map.
    """
    p = Path(path)
    file = str(p)
    grid_map = map if map is None or isinstance(map, OccupancyMap) else load_movingai_map(map)
    lines = _read_text(p).splitlines()
    first = next((k for k, line in enumerate(lines) if line.strip()), None)
    if first is None:
        raise ConfigError(file, "version", "a 'version 1' header line", "an empty file")
    head = lines[first].split()
    if len(head) != 2 or head[0].lower() != "version" or head[1] not in ("1", "1.0"):
        raise ConfigError(file, f"line {first + 1}", "a 'version 1' header line",
                          f"a line of {len(lines[first].strip())} characters")
    return [
        _scen_entry(file, k + 1, lines[k].rstrip("\r\n"), grid_map)
        for k in range(first + 1, len(lines))
        if lines[k].strip()
    ]
