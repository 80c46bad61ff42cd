"""Run queries on Dask distributed and store one row per query (:mod:`prfplan.batch.store`).

The driver reads the queries, drops those already stored, cuts the rest into chunks of one
map each and submits one task per chunk (``retries``: a task that raises is run again).
A worker process that dies is replaced by its nanny and the scheduler hands its unfinished
chunks to another worker (up to ``distributed.scheduler.allowed-failures`` deaths per
chunk).  Each finished chunk is written as one part file at once, so the store only ever
holds whole chunks, and a chunk that never finished is simply planned again next time.
"""

from __future__ import annotations

import contextlib
import logging
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass
from typing import Any

from prfplan.batch.queries import Query, group_by_map
from prfplan.batch.store import ResultStore
from prfplan.batch.worker import MAP_CACHE_SIZE, PlanSettings, plan_chunk, prepare_worker
from prfplan.errors import InputError

__all__ = ["BatchRun", "run_batch"]

#: store settings format (kept in ``_batch.json``)
STORE_FORMAT = 1
#: seconds to reach a ``--scheduler``, then to wait for its first worker
CONNECT_SECONDS = 5
WORKER_WAIT_SECONDS = 60.0


@dataclass(frozen=True)
class BatchRun:
    """What a run did.

    ``total``: queries given; ``skipped``: already stored (resumed); ``planned``: stored by
    this run; ``failed``: one message per chunk that could not be planned even after its
    retries (its queries are not stored: the next run plans them); ``workers``: worker
    processes used; ``map_loads``: maps loaded by the workers (at most one per map and
    worker); ``seconds``: wall time from the first task submitted to the last part
    written (cluster start and worker warm-up excluded).
    """

    total: int
    skipped: int
    planned: int
    failed: tuple[str, ...]
    workers: int
    map_loads: int
    seconds: float

    @property
    def queries_per_second(self) -> float:
        return self.planned / self.seconds if self.seconds > 0 else 0.0


@contextlib.contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: of ``scheduler`` (an address such as
    ``tcp://host:8786``) when given, else of a new ``LocalCluster`` of ``workers``
    single-threaded worker processes (closed on exit)."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=f"{CONNECT_SECONDS}s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"--scheduler: expected a reachable Dask scheduler, found none "
                             f"at {scheduler} ({' '.join(str(exc).split())})") from None
        with client:
            try:
                client.wait_for_workers(1, timeout=WORKER_WAIT_SECONDS)
            except TimeoutError:
                raise InputError(f"--scheduler: expected at least one worker at {scheduler}, "
                                 f"found none after {WORKER_WAIT_SECONDS:g} s (start one with "
                                 f"'dask worker {scheduler}')") from None
            yield client
        return
    if workers is None or workers < 1:
        raise InputError(f"--workers: expected an integer >= 1, found {workers}")
    import dask

    # Chunks are independent and similar: send them to the workers eagerly instead of
    # holding them on the scheduler (its default), so no worker idles for a round trip
    # between two chunks.
    with dask.config.set({"distributed.scheduler.worker-saturation": "inf"}), \
            LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                         dashboard_address=None, silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        yield client


def store_settings(settings: PlanSettings) -> dict[str, Any]:
    return {"format": STORE_FORMAT, **asdict(settings)}


def _prepare(client: Any, maps: Sequence[str]) -> tuple[int, int]:
    """Warm every worker and load the maps there (when they fit in its cache);
    ``(workers, map loads)``."""
    preload = list(maps) if len(maps) <= MAP_CACHE_SIZE else []
    try:
        replies = client.run(prepare_worker, preload)
    except ImportError as exc:
        raise InputError(f"workers: expected prfplan and its [batch] extra installed on "
                         f"every worker, found {type(exc).__name__}: {exc}") from None
    if not replies:
        raise InputError("--scheduler: expected a cluster with at least one worker, found "
                         "none")
    return len(replies), sum(r["map_loads"] for r in replies.values())


def _submit(client: Any, chunks: Sequence[tuple[Query, ...]], settings: PlanSettings,
            retries: int) -> dict[Any, tuple[Query, ...]]:
    return {client.submit(plan_chunk, chunk, settings, retries=retries, pure=False,
                          key=f"prfplan-chunk-{k}-{time.time_ns()}"): chunk
            for k, chunk in enumerate(chunks)}


def run_batch(queries: Sequence[Query], out: str, settings: PlanSettings | None = None, *,
              workers: int | None = 2, scheduler: str | None = None, chunk_size: int = 25,
              retries: int = 2, client: Any = None,
              progress: Callable[[int, int], None] | None = None) -> BatchRun:
    """Plan ``queries`` not yet in the store ``out`` and store them (see the module doc).

    The cluster: ``client`` (a ``distributed.Client`` the caller owns) when given, else
    ``scheduler`` (an address), else a new ``LocalCluster`` of ``workers`` processes.
    ``chunk_size``: queries per task (one map each); ``retries``: re-runs of a task that
    raised; ``progress(done, total)`` is called as chunks finish (queries, resumed ones
    included)."""
    settings = settings or PlanSettings()
    store = ResultStore(out)
    store.open(store_settings(settings))
    keys = [q.key for q in queries]
    if len(set(keys)) != len(keys):
        raise InputError("queries: expected each (source, index) once, found repeats")
    done = store.done_keys()
    todo = [q for q in queries if q.key not in done]
    skipped = len(queries) - len(todo)
    if progress is not None:
        progress(skipped, len(queries))
    if not todo:
        return BatchRun(len(queries), skipped, 0, (), 0, 0, 0.0)
    chunks = group_by_map(todo, chunk_size)
    from distributed import as_completed

    owned = dask_client(workers, scheduler) if client is None else contextlib.nullcontext(client)
    with owned as active:
        n_workers, loads = _prepare(active, sorted({q.map for q in todo}))
        t0 = time.perf_counter()
        futures = _submit(active, chunks, settings, retries)
        planned, failed, finished = 0, [], skipped
        for future in as_completed(futures):
            chunk = futures[future]
            try:
                result = future.result()
            except Exception as exc:  # noqa: BLE001 - a lost chunk is reported, not fatal
                failed.append(_lost(chunk, exc))
            else:
                store.write_part(result.rows)
                planned += len(result.rows)
                loads += result.map_loads
            finished += len(chunk)
            if progress is not None:
                progress(finished, len(queries))
        seconds = time.perf_counter() - t0
    return BatchRun(len(queries), skipped, planned, tuple(failed), n_workers, loads, seconds)


def _lost(chunk: Sequence[Query], exc: BaseException) -> str:
    return (f"{len(chunk)} queries on {chunk[0].map} from row {chunk[0].index} of "
            f"{chunk[0].source}: {type(exc).__name__}: {' '.join(str(exc).split())}")
