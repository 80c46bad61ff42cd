"""What runs inside a Dask worker: plan one chunk of queries on one map.

Maps are never shipped with the tasks: a task carries map *paths*, and each worker process
loads a map the first time it needs it and keeps it in :data:`_MAPS` (keyed by path,
modification time and size, so an edited file is reloaded), at most :data:`MAP_CACHE_SIZE`
maps at a time.  A query that raises inside the planner becomes a row with status
``error`` and its one-line message; nothing a query does stops the chunk.

A worker that sees the run's results store (same path, same ``_batch.id``: one machine or
a shared file system) writes the chunk's part itself and returns only a count; otherwise
(or if the write fails) it returns the rows and the driver writes them.  Either way the
part is whole and named by its queries (:func:`prfplan.batch.store.part_name`).

Test hooks (for the tests only, documented in ``docs/BATCH.md``; unset, they do nothing):
when the environment variable :data:`KILL_ONCE_ENV` names a file that does not exist yet,
the first chunk to start creates it (atomically, ``O_EXCL``) and kills its own worker
process, so that a test sees Dask replace the worker and retry the chunk;
:data:`DELAY_ENV` (seconds) makes every chunk sleep that long first, so that a test can
interrupt a run half way.
"""

from __future__ import annotations

import math
import os
import socket
import time
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from prfplan.batch.queries import Query
from prfplan.batch.store import ResultStore

__all__ = ["DELAY_ENV", "KILL_ONCE_ENV", "ChunkResult", "PlanSettings", "StoreRef",
           "plan_chunk", "prepare_worker"]

#: test hook: a marker file path; see the module docstring
KILL_ONCE_ENV = "PRFPLAN_BATCH_TEST_KILL_ONCE"
#: test hook: seconds every chunk sleeps before planning; see the module docstring
DELAY_ENV = "PRFPLAN_BATCH_TEST_CHUNK_DELAY"
#: maps kept per worker process
MAP_CACHE_SIZE = 8


@dataclass(frozen=True)
class PlanSettings:
    """How every query of a run is planned.

    ``radius``: robot radius + margin (m) for rows without their own (``None``: a point
    robot); ``objective`` / ``curve`` / ``legs`` / ``method``: the :func:`prfplan.plan`
    options of the same names; ``exact_max_cells``: compute the exact Euclidean optimum
    (:class:`prfplan.grid.exact.ExactReference`; for a robot radius > 0 the disc's,
    :mod:`prfplan.grid.exact_disc`) on maps of at most this many cells (0: never).
    """

    radius: float | None = None
    objective: str = "vertices"
    curve: str = "auto"
    legs: str = "auto"
    method: str = "auto"
    exact_max_cells: int = 0


@dataclass(frozen=True)
class StoreRef:
    """Where a chunk's part goes: the results directory ``path`` (absolute) and its
    identity (``_batch.id``)."""

    path: str
    identity: str


@dataclass(frozen=True)
class ChunkResult:
    """What a chunk gives back: ``stored`` rows written by the worker itself (then ``rows``
    is empty), or the ``rows`` for the driver to write (one dict per query, the columns of
    :data:`prfplan.batch.store.COLUMNS`; ``stored`` 0); the maps this call loaded (0 when
    cached) and the worker that planned it (``host:pid``)."""

    rows: list[dict[str, Any]] = field(repr=False)
    map_loads: int
    worker: str
    stored: int = 0


@dataclass
class _LoadedMap:
    grid: Any
    occupied: np.ndarray
    exact: Any = None


_MAPS: OrderedDict[tuple[str, int, int], _LoadedMap] = OrderedDict()
_WARM = {"done": False}


def _worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def _map_key(path: str) -> tuple[str, int, int]:
    st = os.stat(path)
    return (path, st.st_mtime_ns, st.st_size)


def _loaded(path: str) -> tuple[_LoadedMap, int]:
    """The map at ``path`` from this process's cache, and 1 if it had to be loaded now."""
    from prfplan.grid.inflate import grid_from_occupancy_map
    from prfplan.world.maps import load_map

    key = _map_key(path)
    if key in _MAPS:
        _MAPS.move_to_end(key)
        return _MAPS[key], 0
    grid = grid_from_occupancy_map(load_map(path))
    entry = _LoadedMap(grid=grid, occupied=np.asarray(grid.occupied, bool))
    for old in [k for k in _MAPS if k[0] == path]:
        del _MAPS[old]  # an older version of the same file
    _MAPS[key] = entry
    while len(_MAPS) > MAP_CACHE_SIZE:
        _MAPS.popitem(last=False)
    return entry, 1


def _warm() -> None:
    """Compile or load the numba kernels once per process, before any query is timed."""
    if _WARM["done"]:
        return
    from prfplan.planner.warmup import warm_planner

    warm_planner()
    _WARM["done"] = True


def prepare_worker(map_paths: Sequence[str] = ()) -> dict[str, Any]:
    """Warm the kernels and load ``map_paths`` into this process's cache (run on every
    worker before timing starts); returns ``{"worker", "map_loads"}``."""
    _warm()
    loads = 0
    for path in map_paths:
        try:
            loads += _loaded(path)[1]
        except Exception:  # noqa: BLE001 - the chunk reports it as the rows' error
            pass
    return {"worker": _worker_name(), "map_loads": loads}


def _test_hooks() -> None:
    delay = os.environ.get(DELAY_ENV)
    if delay:
        time.sleep(float(delay))
    marker = os.environ.get(KILL_ONCE_ENV)
    if not marker:
        return
    try:
        fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return
    os.write(fd, f"{_worker_name()}\n".encode())
    os.close(fd)
    os._exit(70)  # die as a crashed worker does: no cleanup, no reply


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _row(q: Query, radius: float | None, worker: str) -> dict[str, Any]:
    return {
        "map": Path(q.map).name, "index": q.index,
        "sx": q.start[0], "sy": q.start[1], "gx": q.goal[0], "gy": q.goal[1],
        "status": "error", "curve_length": None, "optimal": q.optimal,
        "plan_seconds": None, "legs": None, "error": None, "exact": None,
        "radius": 0.0 if radius is None else float(radius),
        "source": q.source, "map_path": q.map, "worker": worker,
    }


def _exact_length(entry: _LoadedMap, q: Query, radius: float | None,
                  settings: PlanSettings) -> float | None:
    r = float(radius or 0.0)
    if entry.occupied.size > settings.exact_max_cells:
        return None
    if entry.exact is None:
        from prfplan.grid.exact import ExactReference

        grid = entry.grid
        entry.exact = ExactReference(entry.occupied, grid.cell, tuple(grid.origin))
    length = float(entry.exact.path(q.start, q.goal, radius=r).length)
    return length if math.isfinite(length) else None


def _plan_query(entry: _LoadedMap, q: Query, settings: PlanSettings, row: dict) -> None:
    from prfplan.planner import plan
    from prfplan.world.scenario import Robot

    radius = row["radius"]
    robot = Robot(radius=radius, margin=0.0) if radius else None
    t0 = time.perf_counter()
    result = plan(entry.grid, q.start, q.goal, robot=robot, objective=settings.objective,
                  curve=settings.curve, legs=settings.legs, method=settings.method)
    seconds = time.perf_counter() - t0
    metrics = result.metrics
    row["status"] = str(result.status)
    row["plan_seconds"] = float(metrics.get("plan_seconds", seconds))
    if result.ok:
        row["curve_length"] = float(metrics["curve_length"])
        legs = metrics.get("legs")
        row["legs"] = None if legs is None else int(legs)
    try:
        row["exact"] = _exact_length(entry, q, radius, settings)
    except Exception:  # noqa: BLE001 - the reference is optional: no value, not an error
        row["exact"] = None


def _plan_rows(chunk: Sequence[Query], settings: PlanSettings,
               worker: str) -> tuple[list[dict[str, Any]], int]:
    """One row per query of ``chunk`` and the maps loaded for it."""
    rows = [_row(q, settings.radius if q.radius is None else q.radius, worker) for q in chunk]
    if not chunk:
        return rows, 0
    try:
        _warm()
        entry, loads = _loaded(chunk[0].map)
    except Exception as exc:  # noqa: BLE001 - a map that fails is every row's error
        message = _one_line(exc)
        for row in rows:
            row["error"] = message
        return rows, 0
    for q, row in zip(chunk, rows, strict=True):
        try:
            _plan_query(entry, q, settings, row)
        except Exception as exc:  # noqa: BLE001 - a failing query is a row, not the end
            row["status"], row["error"] = "error", _one_line(exc)
    return rows, loads


def plan_chunk(chunk: Sequence[Query], settings: PlanSettings,
               store: StoreRef | None = None) -> ChunkResult:
    """Plan every query of ``chunk`` (one map) with ``settings``; one row per query,
    written here as the chunk's part when this process sees ``store`` (see the module
    doc), else returned."""
    _test_hooks()
    worker = _worker_name()
    rows, loads = _plan_rows(chunk, settings, worker)
    if store is not None and rows:
        target = ResultStore(store.path)
        if target.writable_by_worker(store.identity):
            try:
                target.write_part(rows)
            except OSError:
                pass  # the driver writes it
            else:
                return ChunkResult([], loads, worker, stored=len(rows))
    return ChunkResult(rows, loads, worker)
