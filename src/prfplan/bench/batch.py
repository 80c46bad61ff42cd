"""``prfplan bench batch``: batch throughput (queries per second) on 1 and 2 workers.

The same query set (the first ``per_file`` rows of every MovingAI ``.scen`` file of the
maps folder) is planned by :func:`prfplan.batch.run_batch` on a ``LocalCluster`` of 1
worker and on one of 2 workers, taking turns, each run into a fresh results store.  A
run's time is from the first task submitted to the last part written: the cluster start,
the workers' warm-up (kernels loaded, maps loaded) and one untimed run per cluster (the
first plans of a process load further kernels) are not in it, the Dask
scheduling, transfer of the queries and results and the Parquet writing are.  The ratio
``qps(2) / qps(1)`` is the speed-up (target >= 1.7 on 2 free cores); the figure is only
as good as the cores are free.
"""

from __future__ import annotations

import contextlib
import os
import resource
import statistics
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from prfplan.errors import InputError

__all__ = ["format_batch_bench", "run_batch_bench"]

DEFAULT_MAPS = Path("..") / "shared" / "maps" / "movingai"


def _scen_files(maps_dir: str | os.PathLike | None) -> list[Path]:
    folder = Path(maps_dir) if maps_dir is not None else DEFAULT_MAPS
    movingai = folder / "movingai"
    if movingai.is_dir():
        folder = movingai
    files = sorted(folder.glob("*.scen")) if folder.is_dir() else []
    if not files:
        raise InputError(f"--maps: expected a folder with MovingAI .scen files (and their "
                         f"maps), found none in {folder}")
    return files


def _cpu_seconds() -> float:
    """CPU seconds (user + system) this worker process has used so far."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def _timed_run(queries: Sequence[Any], out: Path, settings: Any, client: Any) -> dict[str, Any]:
    from prfplan.batch import run_batch

    before = client.run(_cpu_seconds)
    run = run_batch(queries, str(out), settings, client=client)
    after = client.run(_cpu_seconds)
    if run.failed or run.planned != len(queries):
        raise RuntimeError(f"bench batch: a run on {run.workers} worker(s) lost queries")
    cpu = sum(after[w] - before[w] for w in after if w in before)
    return {"queries_per_second": run.queries_per_second, "seconds": run.seconds,
            "worker_cpu_seconds": cpu, "cores_used": cpu / run.seconds if run.seconds else 0.0}


def _interleaved_runs(queries: Sequence[Any], workers: Sequence[int], repeats: int,
                      settings: Any) -> dict[int, list[dict[str, Any]]]:
    """``repeats`` runs per worker count, the counts taking turns (1, 2, 1, 2, ...) on
    clusters that all stay up, so that a change of the machine's load hits them alike."""
    from prfplan.batch.runner import dask_client

    runs: dict[int, list[dict[str, Any]]] = {n: [] for n in workers}
    with contextlib.ExitStack() as stack:
        tmp = Path(stack.enter_context(tempfile.TemporaryDirectory()))
        clients = {n: stack.enter_context(dask_client(n)) for n in workers}
        for n in workers:  # untimed: the first plans of a process load more kernels
            _timed_run(queries, tmp / f"w{n}-warm.parquet", settings, clients[n])
        for k in range(repeats):
            for n in workers:
                runs[n].append(_timed_run(queries, tmp / f"w{n}-run{k}.parquet", settings,
                                          clients[n]))
    return runs


def run_batch_bench(maps_dir: str | os.PathLike | None = None, per_file: int = 50,
                    workers: Sequence[int] = (1, 2), repeats: int = 3,
                    log: Callable[[str], None] = print) -> dict[str, Any]:
    """Queries per second for each worker count (median of ``repeats`` runs) and the
    ratio of the largest count to the first; ``cpus`` / ``load_average_*`` say how free
    the machine was, and per count ``cores_used`` (the workers' CPU seconds during a run
    over its wall time) how many cores the workers actually got: on 2 free cores, 1 and 2.
    """
    from prfplan.batch import PlanSettings, read_queries

    files = _scen_files(maps_dir)
    queries = read_queries(files, limit=per_file)
    figures: dict[str, Any] = {
        "queries": len(queries), "files": [f.name for f in files], "repeats": repeats,
        "cpus": os.cpu_count(), "load_average_before": list(os.getloadavg()), "workers": {},
    }
    log(f"bench batch: {len(queries)} queries, {repeats} run(s) each on "
        f"{' and '.join(map(str, workers))} worker(s), taking turns ...")
    runs = _interleaved_runs(queries, workers, repeats, PlanSettings())
    for n in workers:
        rates = [r["queries_per_second"] for r in runs[n]]
        figures["workers"][str(n)] = {
            "queries_per_second": statistics.median(rates),
            "cores_used": statistics.median(r["cores_used"] for r in runs[n]),
            "queries_per_cpu_second": statistics.median(
                len(queries) / r["worker_cpu_seconds"] for r in runs[n]),
            "runs": runs[n]}
    base = figures["workers"][str(workers[0])]["queries_per_second"]
    top = figures["workers"][str(workers[-1])]["queries_per_second"]
    figures["ratio"] = top / base if base > 0 else None
    figures["load_average_after"] = list(os.getloadavg())
    return figures


def format_batch_bench(figures: dict[str, Any]) -> str:
    lines = [f"batch throughput: {figures['queries']} queries from "
             f"{len(figures['files'])} .scen files, median of {figures['repeats']} run(s)"]
    for n, f in figures["workers"].items():
        extra = (f"   (the workers got {f['cores_used']:.2f} cores; "
                 f"{f['queries_per_cpu_second']:.1f} queries per CPU second)"
                 if "cores_used" in f else "")
        lines.append(f"  {n} worker(s): {f['queries_per_second']:8.1f} queries/s{extra}")
    ratio = figures.get("ratio")
    counts = list(figures["workers"])
    shown = "-" if ratio is None else f"{ratio:.2f}x"
    lines.append(f"  ratio {counts[-1]} / {counts[0]} workers: {shown} "
                 "(target >= 1.7x on 2 free cores)")
    lines.append(f"  cpus {figures['cpus']}, load average before "
                 f"{figures['load_average_before'][0]:.2f}, after "
                 f"{figures['load_average_after'][0]:.2f} (a busy machine depresses the ratio)")
    return "\n".join(lines)
