"""Run queries on Dask distributed and store one row per query (:mod:`prfplan.batch.store`).

The driver reads the queries, drops those already stored, cuts the rest into chunks of one
map each, shrinking towards the end when there are several worker threads
(:func:`prfplan.batch.queries.group_by_map`), and submits one task per chunk, all in one
message (``retries``: a task that raises is run again).  A worker process that dies is
replaced by its nanny and the scheduler hands its unfinished chunks to another worker (up
to ``distributed.scheduler.allowed-failures`` deaths per chunk).  Each finished chunk is one
part file, written whole by the worker when it sees the store (else by the driver from
the rows the worker returns), so the store only ever holds whole chunks, and a chunk that
never finished is simply planned again next time.

A local cluster runs with :data:`LOCAL_CLUSTER_CONFIG`: chunks queue on the scheduler and
each worker holds two (the one it plans and the next), and Dask's periodic bookkeeping
that a batch run does not use is switched off or slowed down, so the driver process (the
client, the scheduler and the nannies) and the workers' own event loops take as little of
the cores the workers plan on as possible (``docs/BATCH.md``, Throughput).
"""

from __future__ import annotations

import contextlib
import logging
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from prfplan.batch.queries import Query, group_by_map
from prfplan.batch.store import ResultStore
from prfplan.batch.worker import (
    MAP_CACHE_SIZE,
    PlanSettings,
    StoreRef,
    plan_chunk,
    prepare_worker,
)
from prfplan.errors import InputError

__all__ = ["CHUNK_SIZE", "LOCAL_CLUSTER_CONFIG", "BatchRun", "run_batch"]

#: store settings format (kept in ``_batch.json``)
STORE_FORMAT = 1
#: seconds to reach a ``--scheduler``, then to wait for its first worker
CONNECT_SECONDS = 5
WORKER_WAIT_SECONDS = 60.0

#: queries per task at most (the driver's Dask work is per task: about 5 ms of CPU each,
#: so fewer, larger chunks leave the workers more of the cores; the last chunks of a run
#: are smaller anyway)
CHUNK_SIZE = 50

#: Dask settings of a local cluster (``docs/BATCH.md``, Throughput).  Measured on 2 cores
#: with 2 idle workers: the driver process and the workers used 0.13 cores together with
#: Dask's defaults, 0.02 with these.
LOCAL_CLUSTER_CONFIG: dict[str, Any] = {
    # queue the chunks on the scheduler, 2 per single-threaded worker (planning one, the
    # next in hand): a worker never waits for a round trip between chunks, and the last
    # chunks go to whichever worker is free (with "inf" every chunk is assigned at the
    # start, and a worker could be left with a long chunk while the others idle)
    "distributed.scheduler.worker-saturation": 2.0,
    # nothing to steal: every chunk waits on the scheduler until a worker is free
    "distributed.scheduler.work-stealing": False,
    # the statistical profiler samples each worker's stack every 10 ms (for the dashboard,
    # which a batch run does not start)
    "distributed.worker.profile.enabled": False,
    # event-loop latency probe (default every 20 ms in every process)
    "distributed.admin.tick.interval": "1s",
    # psutil CPU / memory / network samples for the dashboard (default every 0.5 s)
    "distributed.admin.system-monitor.interval": "5s",
    # the nanny's memory check (default every 0.1 s; it still restarts a worker that
    # outgrows its memory limit, within a second)
    "distributed.worker.memory.monitor-interval": "1s",
}


@dataclass(frozen=True)
class BatchRun:
    """What a run did.

    ``total``: queries given; ``skipped``: already stored (resumed); ``planned``: stored by
    this run; ``failed``: one message per chunk that could not be planned even after its
    retries (its queries are not stored: the next run plans them); ``workers``: worker
    processes used; ``map_loads``: maps loaded by the workers (at most one per map and
    worker); ``seconds``: wall time from the first task submitted to the last part
    written; ``startup_seconds``: the wall time before it (reading the store, starting or
    reaching the cluster, warming the workers and loading the maps).
    """

    total: int
    skipped: int
    planned: int
    failed: tuple[str, ...]
    workers: int
    map_loads: int
    seconds: float
    startup_seconds: float = 0.0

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

    with dask.config.set(LOCAL_CLUSTER_CONFIG), \
            LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                         # any free port (None means 8787: a second cluster warned)
                         dashboard_address=":0", silence_logs=logging.ERROR) as cluster, \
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
            store: StoreRef, retries: int) -> dict[Any, tuple[Query, ...]]:
    """One task per chunk, all in one message to the scheduler (in this order: the
    scheduler hands them out first come, first served)."""
    stamp = time.time_ns()
    keys = [f"prfplan-chunk-{stamp}-{k}" for k in range(len(chunks))]
    futures = client.map(plan_chunk, chunks, [settings] * len(chunks),
                         [store] * len(chunks), key=keys, retries=retries, pure=False)
    return dict(zip(futures, chunks, strict=True))


def run_batch(queries: Sequence[Query], out: str, settings: PlanSettings | None = None, *,
              workers: int | None = 2, scheduler: str | None = None, chunk_size: int = CHUNK_SIZE,
              retries: int = 2, client: Any = None,
              progress: Callable[[int, int], None] | None = None) -> BatchRun:
    """Plan ``queries`` not yet in the store ``out`` and store them (see the module doc).

    The cluster: ``client`` (a ``distributed.Client`` the caller owns) when given, else
    ``scheduler`` (an address), else a new ``LocalCluster`` of ``workers`` processes.
    ``chunk_size``: queries per task at most (one map each; the last tasks are smaller);
    ``retries``: re-runs of a task that raised; ``progress(done, total)`` is called as
    chunks finish (queries, resumed ones included)."""
    started = time.perf_counter()
    settings = settings or PlanSettings()
    store = ResultStore(out)
    store.open(store_settings(settings))
    keys = [q.key for q in queries]
    if len(set(keys)) != len(keys):
        raise InputError("queries: expected each (source, index) once, found repeats")
    if chunk_size < 1:
        raise InputError(f"--chunk-size: expected an integer >= 1, found {chunk_size}")
    done = store.done_keys()
    todo = [q for q in queries if q.key not in done]
    skipped = len(queries) - len(todo)
    if progress is not None:
        progress(skipped, len(queries))
    if not todo:
        return BatchRun(len(queries), skipped, 0, (), 0, 0, 0.0)
    ref = StoreRef(str(store.path.resolve()), store.identity())
    owned = dask_client(workers, scheduler) if client is None else contextlib.nullcontext(client)
    with owned as active:
        n_workers, loads = _prepare(active, sorted({q.map for q in todo}))
        threads = sum(active.nthreads().values())
        # one thread in all: nothing to balance, so no smaller chunks at the end
        chunks = group_by_map(todo, chunk_size, threads if threads > 1 else None)
        t0 = time.perf_counter()
        tally = _collect(_submit(active, chunks, settings, ref, retries), store,
                         (skipped, len(queries)), progress)
        seconds = time.perf_counter() - t0
    return BatchRun(len(queries), skipped, tally.planned, tuple(tally.failed), n_workers,
                    loads + tally.map_loads, seconds, t0 - started)


@dataclass
class _Tally:
    planned: int = 0
    map_loads: int = 0
    failed: list[str] = field(default_factory=list)


def _collect(futures: dict[Any, tuple[Query, ...]], store: ResultStore,
             counts: tuple[int, int], progress: Callable[[int, int], None] | None) -> _Tally:
    """Wait for every chunk; write the parts the workers could not; count."""
    from distributed import as_completed

    tally = _Tally()
    finished, total = counts
    # (as_completed(with_results=True) would cost the driver 2 ms less per chunk, but its
    # concurrent gathers tripped an assertion in tornado's stream writes under load and
    # left the run waiting for a result that never came: one result() per chunk here)
    for future in as_completed(futures):
        chunk = futures.pop(future)
        try:
            result = future.result()
        except Exception as exc:  # noqa: BLE001 - a lost chunk is reported, not fatal
            tally.failed.append(_lost(chunk, exc))
        else:
            if not result.stored:
                store.write_part(result.rows)
            tally.planned += result.stored or len(result.rows)
            tally.map_loads += result.map_loads
        future.release()
        finished += len(chunk)
        if progress is not None:
            progress(finished, total)
    return tally


def _lost(chunk: Sequence[Query], exc: BaseException) -> str:
    return (f"{len(chunk)} queries on {chunk[0].map} from row {chunk[0].index} of "
            f"{chunk[0].source}: {type(exc).__name__}: {' '.join(str(exc).split())}")
