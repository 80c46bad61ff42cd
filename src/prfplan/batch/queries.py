"""Batch queries: MovingAI ``.scen`` rows and CSV rows as :class:`Query` values.

A query names its map by path (every worker loads the map itself, once), its source file
and its 0-based row there: ``(source, index)`` is its identity, which the results store
uses to skip queries already planned.  Start and goal are world points (m, x right, y up):
a ``.scen`` row's y-down cells are converted as :func:`prfplan.world.maps.load_movingai_scen`
does (cell ``(x, y)`` -> node ``(x, H - 1 - y)``, a MovingAI cell is 1 m, cell ``(0, 0)``'s
centre at the origin).  Readers live in :data:`QUERY_READERS`, keyed by file suffix.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from prfplan.errors import ConfigError, InputError
from prfplan.world.maps import (
    OccupancyMap,
    is_map_path,
    load_movingai_map,
    load_movingai_scen,
)

__all__ = ["CSV_COLUMNS", "QUERY_READERS", "Query", "read_queries"]

#: the CSV header: required columns, then the optional ones
CSV_COLUMNS = ("map", "sx", "sy", "gx", "gy")
CSV_OPTIONAL = ("radius",)


@dataclass(frozen=True)
class Query:
    """One start/goal query on one map.

    ``map``: absolute path of the map file; ``source``: absolute path of the ``.scen`` /
    ``.csv`` file; ``index``: 0-based row in ``source`` (``(source, index)`` identifies the
    query); ``start`` / ``goal``: world ``(x, y)`` (m); ``radius``: robot radius (m) of this
    row (CSV ``radius`` column) or ``None`` for the run's default; ``optimal``: the ``.scen``
    optimal length (m; 8-connected, no corner cutting) or ``None``.
    """

    map: str
    source: str
    index: int
    start: tuple[float, float]
    goal: tuple[float, float]
    radius: float | None = None
    optimal: float | None = None

    @property
    def key(self) -> tuple[str, int]:
        return (self.source, self.index)


def _find_map(name: str, beside: Path, maps_dir: Path | None) -> Path | None:
    """``name`` (as written in a query file) under ``maps_dir`` first, then beside the
    query file; the bare file name is tried after the name as written."""
    folders = ([maps_dir] if maps_dir is not None else []) + [beside]
    for folder in folders:
        for candidate in (folder / name, folder / Path(name).name):
            if candidate.is_file():
                return candidate.resolve()
    return None


def _missing_map(file: str, key: str, name: str, beside: Path, maps_dir: Path | None):
    where = f"{beside}" + (f" or --maps {maps_dir}" if maps_dir is not None else "")
    return ConfigError(file, key, f"a map file in {where}", name)


def read_scen(path: Path, maps_dir: Path | None = None) -> list[Query]:
    """The rows of a MovingAI ``.scen`` file (each row's map found by name in ``maps_dir``
    or beside the file, checked against the row's width and height)."""
    file = str(path)
    rows = load_movingai_scen(path)
    maps: dict[str, tuple[Path, OccupancyMap]] = {}
    queries = []
    for index, row in enumerate(rows):
        if row.map_name not in maps:
            found = _find_map(row.map_name, path.parent, maps_dir)
            if found is None:
                raise _missing_map(file, f"line {row.line}: map", row.map_name, path.parent,
                                   maps_dir)
            maps[row.map_name] = (found, load_movingai_map(found))
        map_path, grid_map = maps[row.map_name]
        if (row.width, row.height) != (grid_map.width, grid_map.height):
            raise ConfigError(file, f"line {row.line}: width x height",
                              f"the map's {grid_map.width} x {grid_map.height}",
                              f"{row.width} x {row.height}")
        (sx, sy), (gx, gy) = grid_map.cell_xy([row.start, row.goal])
        queries.append(Query(map=str(map_path), source=str(path.resolve()), index=index,
                             start=(float(sx), float(sy)), goal=(float(gx), float(gy)),
                             optimal=float(row.optimal_length) * float(grid_map.resolution)))
    return queries


def _csv_number(file: str, line: int, column: str, text: str, low: float | None = None
                ) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or (low is not None and value < low):
        expected = "a finite number" + (f" >= {low:g}" if low is not None else "") + " (m)"
        raise ConfigError(file, f"line {line}: {column}", expected, repr(text))
    return value


def _csv_header(file: str, header: list[str] | None) -> list[str]:
    names = [h.strip() for h in header or []]
    required = list(CSV_COLUMNS)
    if names[:len(required)] != required or not set(names[len(required):]) <= set(CSV_OPTIONAL) \
            or len(set(names)) != len(names):
        raise ConfigError(file, "line 1", "the header map,sx,sy,gx,gy[,radius]",
                          ",".join(names) if names else "an empty file")
    return names


def read_csv(path: Path, maps_dir: Path | None = None) -> list[Query]:
    """The rows of a CSV ``map,sx,sy,gx,gy[,radius]`` (world metres; ``map`` a map file,
    any format ``load_map`` reads, relative to ``maps_dir`` or to the CSV's folder; an
    empty ``radius`` means the run's default)."""
    file = str(path)
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            table = list(csv.reader(handle))
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(file, "file", "a readable UTF-8 CSV file", str(exc)) from None
    names = _csv_header(file, table[0] if table else None)
    found_maps: dict[str, Path] = {}
    queries: list[Query] = []
    for line, fields in enumerate(table[1:], start=2):
        if not any(f.strip() for f in fields):
            continue
        if len(fields) != len(names):
            raise ConfigError(file, f"line {line}", f"{len(names)} fields", f"{len(fields)}")
        row = dict(zip(names, (f.strip() for f in fields), strict=True))
        name = row["map"]
        if name not in found_maps:
            found = _find_map(name, path.parent, maps_dir)
            if found is None or not is_map_path(found):
                raise _missing_map(file, f"line {line}: map", name, path.parent, maps_dir)
            found_maps[name] = found
        sx, sy, gx, gy = (_csv_number(file, line, c, row[c]) for c in ("sx", "sy", "gx", "gy"))
        radius = row.get("radius") or None
        queries.append(Query(map=str(found_maps[name]), source=str(path.resolve()),
                             index=len(queries), start=(sx, sy), goal=(gx, gy),
                             radius=None if radius is None else _csv_number(
                                 file, line, "radius", radius, low=0.0)))
    return queries


#: query file suffix -> reader ``(path, maps_dir) -> [Query]``
QUERY_READERS: dict[str, Callable[[Path, Path | None], list[Query]]] = {
    ".scen": read_scen,
    ".csv": read_csv,
}


def read_queries(paths: Iterable[str | os.PathLike], maps_dir: str | os.PathLike | None = None,
                 limit: int | None = None) -> list[Query]:
    """Every query of the files ``paths`` (``.scen`` or ``.csv``), in file order, the first
    ``limit`` of each file when given; a file given twice is read once."""
    folder = None if maps_dir is None else Path(maps_dir)
    if folder is not None and not folder.is_dir():
        raise InputError(f"--maps: expected an existing directory, found {maps_dir}")
    queries: list[Query] = []
    seen: set[Path] = set()
    for given in paths:
        path = Path(given)
        reader = QUERY_READERS.get(path.suffix.lower())
        if reader is None:
            raise InputError(f"{path}: expected a query file ending in "
                             f"{' or '.join(sorted(QUERY_READERS))}, found "
                             f"{path.suffix or 'no suffix'!r}")
        if not path.is_file():
            raise InputError(f"{path}: expected an existing query file, found none")
        if path.resolve() in seen:
            continue
        seen.add(path.resolve())
        rows = reader(path, folder)
        queries.extend(rows if limit is None else rows[:limit])
    return queries


def group_by_map(queries: Sequence[Query], chunk_size: int,
                 workers: int | None = None) -> list[tuple[Query, ...]]:
    """``queries`` cut into chunks of at most ``chunk_size``, each on a single map (maps in
    order of first appearance, queries in their order).

    With ``workers``, the chunks shrink towards the end (guided self-scheduling): a chunk
    holds at most ``ceil(remaining / (2 * workers))`` queries, ``remaining`` counting the
    queries of this chunk and of every later one, so the last chunks are small and the
    workers finish within a small chunk of each other instead of one planning a whole
    chunk while the others idle."""
    if chunk_size < 1:
        raise InputError(f"--chunk-size: expected an integer >= 1, found {chunk_size}")
    if workers is not None and workers < 1:
        raise InputError(f"--workers: expected an integer >= 1, found {workers}")
    by_map: dict[str, list[Query]] = {}
    for q in queries:
        by_map.setdefault(q.map, []).append(q)
    chunks: list[tuple[Query, ...]] = []
    remaining = len(queries)
    for rows in by_map.values():
        k = 0
        while k < len(rows):
            size = chunk_size if workers is None else \
                max(1, min(chunk_size, math.ceil(remaining / (2 * workers))))
            chunks.append(tuple(rows[k:k + size]))
            k += len(chunks[-1])
            remaining -= len(chunks[-1])
    return chunks
