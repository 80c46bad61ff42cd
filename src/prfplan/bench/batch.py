"""``prfplan bench batch``: batch throughput (queries per second) on 1 and 2 workers.

The same query set (the first ``per_file`` rows of every MovingAI ``.scen`` file of the
maps folder) is planned by :func:`prfplan.batch.run_batch` on a ``LocalCluster`` of 1
worker and on one of 2 workers (:data:`prfplan.batch.runner.LOCAL_CLUSTER_CONFIG`, as
``prfplan batch --workers N`` runs), each run into a fresh results store.  Both clusters
stay up; the runs take turns, 1 then 2 workers in even repeats and 2 then 1 in odd ones, so
that a change of the machine's load hits both counts alike, and the reported ratio is the
median of the per-repeat ratios.  A run's time is from the first task submitted to the
last part written (what :attr:`prfplan.batch.BatchRun.seconds` measures for a user's run):
the Dask scheduling, the transfer of the queries, the planning and the Parquet writing are
in it; the cluster start, the workers' warm-up (kernels and maps loaded) and one untimed
run per cluster (the first plans of a process load further kernels) are not, and are
reported apart (``startup_seconds``).

Where the cores went during each run is measured, not guessed: the measured workers'
CPU seconds, this process's (the client, the schedulers and the nannies of a local
cluster all live here), the other cluster's idle workers', and from ``/proc/stat`` (Linux)
the machine's busy time not ours (other processes), the time the hypervisor took (steal)
and the idle time, each as cores (seconds per second of the run).
"""

from __future__ import annotations

import contextlib
import os
import resource
import statistics
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from prfplan.errors import InputError

__all__ = ["format_batch_bench", "run_batch_bench"]

DEFAULT_MAPS = Path("..") / "shared" / "maps" / "movingai"
#: the per-run shares of the cores, in the order they are printed
SHARES = (("workers", "workers"), ("driver", "this process (client, schedulers, nannies)"),
          ("idle_cluster", "the other cluster's idle workers"),
          ("other_processes", "other processes"), ("steal", "host steal"), ("idle", "idle"))


#: other processes + steal (cores, median of a count's runs) above which the report warns
BUSY_CORES = 0.1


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
    """CPU seconds (user + system, all threads) this process has used so far."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def proc_stat_seconds(text: str | None = None) -> dict[str, float] | None:
    """The machine's CPU time so far from ``/proc/stat`` (or ``text``), in seconds summed
    over the CPUs: ``busy`` (user, nice, system, irq, softirq), ``idle`` (idle, iowait)
    and ``steal`` (taken by the hypervisor); ``None`` where there is no ``/proc/stat``."""
    if text is None:
        try:
            with open("/proc/stat", encoding="ascii") as handle:
                text = handle.readline()
        except OSError:
            return None
    fields = text.split()
    if len(fields) < 9 or fields[0] != "cpu":
        return None
    user, nice, system, idle, iowait, irq, softirq, steal = map(int, fields[1:9])
    tick = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
    return {"busy": (user + nice + system + irq + softirq) / tick,
            "idle": (idle + iowait) / tick, "steal": steal / tick}


def _snapshot(client: Any, others: Sequence[Any]) -> dict[str, Any]:
    return {"stat": proc_stat_seconds(), "driver": _cpu_seconds(),
            "workers": client.run(_cpu_seconds),
            "others": [c.run(_cpu_seconds) for c in others], "wall": time.perf_counter()}


def _delta(before: dict[str, float], after: dict[str, float]) -> float:
    return sum(after[w] - before[w] for w in after if w in before)


def _shares(before: dict[str, Any], after: dict[str, Any]) -> dict[str, Any]:
    """Cores (CPU seconds per second between the two snapshots: the run and the few
    milliseconds of its setup and of the snapshots) of each share (:data:`SHARES`)."""
    seconds = after["wall"] - before["wall"]
    workers = _delta(before["workers"], after["workers"])
    driver = after["driver"] - before["driver"]
    idle_cluster = sum(_delta(b, a) for b, a in zip(before["others"], after["others"],
                                                     strict=True))
    shares: dict[str, Any] = {"workers": workers / seconds, "driver": driver / seconds,
                              "idle_cluster": idle_cluster / seconds,
                              "worker_cpu_seconds": workers}
    if before["stat"] is not None and after["stat"] is not None:
        stat = {k: (after["stat"][k] - before["stat"][k]) / seconds for k in after["stat"]}
        ours = (workers + driver + idle_cluster) / seconds
        # clock ticks (10 ms) and rusage disagree by a tick or two: never below 0
        shares.update(other_processes=max(0.0, stat["busy"] - ours), steal=stat["steal"],
                      idle=stat["idle"])
    return shares


def _timed_run(queries: Sequence[Any], out: Path, settings: Any, client: Any,
               others: Sequence[Any] = ()) -> dict[str, Any]:
    from prfplan.batch import run_batch

    before = _snapshot(client, others)
    run = run_batch(queries, str(out), settings, client=client)
    after = _snapshot(client, others)
    if run.failed or run.planned != len(queries):
        raise RuntimeError(f"bench batch: a run on {run.workers} worker(s) lost queries")
    shares = _shares(before, after)
    return {"queries_per_second": run.queries_per_second, "seconds": run.seconds,
            "cores_used": shares["workers"], **shares}


def _interleaved_runs(queries: Sequence[Any], workers: Sequence[int], repeats: int,
                      settings: Any) -> tuple[dict[int, list[dict[str, Any]]], dict[int, float]]:
    """``repeats`` runs per worker count on clusters that all stay up, the counts taking
    turns (1, 2 / 2, 1 / 1, 2 ...); the runs per count and each cluster's untimed start
    (cluster, warm-up, one run) in seconds."""
    from prfplan.batch.runner import dask_client

    runs: dict[int, list[dict[str, Any]]] = {n: [] for n in workers}
    startup: dict[int, float] = {}
    with contextlib.ExitStack() as stack:
        tmp = Path(stack.enter_context(tempfile.TemporaryDirectory()))
        clients = {}
        for n in workers:
            t0 = time.perf_counter()
            clients[n] = stack.enter_context(dask_client(n))
            # untimed: the first plans of a process load more kernels
            _timed_run(queries, tmp / f"w{n}-warm.parquet", settings, clients[n])
            startup[n] = time.perf_counter() - t0
        for k in range(repeats):
            for n in (workers if k % 2 == 0 else list(reversed(workers))):
                others = [c for m, c in clients.items() if m != n]
                runs[n].append(_timed_run(queries, tmp / f"w{n}-run{k}.parquet", settings,
                                          clients[n], others))
    return runs, startup


def _count_figures(runs: Sequence[dict[str, Any]], queries: int) -> dict[str, Any]:
    figures: dict[str, Any] = {
        "queries_per_second": statistics.median(r["queries_per_second"] for r in runs),
        "queries_per_cpu_second": statistics.median(
            queries / r["worker_cpu_seconds"] for r in runs),
        "runs": list(runs)}
    for key, _ in SHARES:
        if all(key in r for r in runs):
            figures[key] = statistics.median(r[key] for r in runs)
    figures["cores_used"] = figures["workers"]
    return figures


def run_batch_bench(maps_dir: str | os.PathLike | None = None, per_file: int = 50,
                    workers: Sequence[int] = (1, 2), repeats: int = 3,
                    log: Callable[[str], None] = print) -> dict[str, Any]:
    """Queries per second for each worker count (median of ``repeats`` runs), the ratio of
    the last count to the first (``ratio``: the median of the per-repeat ratios;
    ``ratio_of_medians`` too), and per count the median cores of each share
    (:data:`SHARES`; on 2 free cores the workers get 1 and 2) with every run's figures;
    ``cpus`` / ``load_average_*`` say how free the machine was."""
    from prfplan.batch import PlanSettings, read_queries

    files = _scen_files(maps_dir)
    queries = read_queries(files, limit=per_file)
    figures: dict[str, Any] = {
        "queries": len(queries), "files": [f.name for f in files], "repeats": repeats,
        "cpus": os.cpu_count(), "load_average_before": list(os.getloadavg()), "workers": {},
    }
    log(f"bench batch: {len(queries)} queries, {repeats} run(s) each on "
        f"{' and '.join(map(str, workers))} worker(s), taking turns ...")
    runs, startup = _interleaved_runs(queries, workers, repeats, PlanSettings())
    for n in workers:
        figures["workers"][str(n)] = {**_count_figures(runs[n], len(queries)),
                                      "startup_seconds": startup[n]}
    first, last = str(workers[0]), str(workers[-1])
    pairs = [top["queries_per_second"] / base["queries_per_second"]
             for base, top in zip(figures["workers"][first]["runs"],
                                  figures["workers"][last]["runs"], strict=True)
             if base["queries_per_second"] > 0]
    figures["ratios"] = pairs
    figures["ratio"] = statistics.median(pairs) if pairs else None
    base = figures["workers"][first]["queries_per_second"]
    figures["ratio_of_medians"] = (figures["workers"][last]["queries_per_second"] / base
                                   if base > 0 else None)
    figures["load_average_after"] = list(os.getloadavg())
    return figures


def _share_lines(figures: dict[str, Any]) -> list[str]:
    counts = list(figures["workers"])
    shown = [(key, label) for key, label in SHARES
             if all(key in figures["workers"][n] for n in counts)]
    if not shown:
        return []
    lines = [f"  where the {figures['cpus']} cores went during the runs (median cores, "
             f"{' / '.join(counts)} worker(s)):"]
    for key, label in shown:
        values = " / ".join(f"{figures['workers'][n][key]:.2f}" for n in counts)
        lines.append(f"    {label:<44} {values}")
    return lines


def format_batch_bench(figures: dict[str, Any]) -> str:
    counts = list(figures["workers"])
    lines = [f"batch throughput: {figures['queries']} queries from "
             f"{len(figures['files'])} .scen files, the same queries for every count; "
             f"{figures['repeats']} repeat(s), the counts taking turns ("
             f"{', '.join(counts)} then {', '.join(reversed(counts))}, ...), medians"]
    for n, f in figures["workers"].items():
        extra = (f"   (the workers got {f['cores_used']:.2f} cores; "
                 f"{f['queries_per_cpu_second']:.1f} queries per CPU second)"
                 if "cores_used" in f else "")
        lines.append(f"  {n} worker(s): {f['queries_per_second']:8.1f} queries/s{extra}")
    ratio = figures.get("ratio")
    shown = "-" if ratio is None else f"{ratio:.2f}x"
    pairs = figures.get("ratios")
    detail = (f" (median of the per-repeat ratios {' '.join(f'{r:.2f}' for r in pairs)}"
              + (f"; ratio of the medians {figures['ratio_of_medians']:.2f}x"
                 if figures.get("ratio_of_medians") else "") + ")") if pairs else ""
    lines.append(f"  ratio {counts[-1]} / {counts[0]} workers: {shown}{detail}; target "
                 ">= 1.7x on 2 free cores")
    lines.extend(_share_lines(figures))
    busy = {n: f.get("other_processes", 0.0) + f.get("steal", 0.0)
            for n, f in figures["workers"].items()}
    if max(busy.values(), default=0.0) > BUSY_CORES:
        lines.append("  NOTE: other processes and host steal took "
                     + " / ".join(f"{busy[n]:.2f}" for n in counts)
                     + " cores during the runs: the ratio measures that load as much as "
                     "the batch runner")
    if all("startup_seconds" in f for f in figures["workers"].values()):
        lines.append("  untimed start (cluster, warm-up, one run): " + " / ".join(
            f"{figures['workers'][n]['startup_seconds']:.1f} s" for n in counts))
    lines.append(f"  cpus {figures['cpus']}, load average before "
                 f"{figures['load_average_before'][0]:.2f}, after "
                 f"{figures['load_average_after'][0]:.2f} (other processes and host steal "
                 "take cores from the workers and depress the ratio)")
    return "\n".join(lines)
