"""``prfplan batch``: plan many queries on Dask, store one row per query (``docs/BATCH.md``),
and ``prfplan bench batch``: queries per second on 1 and 2 workers.

The library (Dask, pyarrow, matplotlib) is imported inside the handlers only.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys

from prfplan.cli.args import (
    EXIT_FAILED,
    EXIT_OK,
    MAX_RADIUS,
    non_negative_int,
    number_in,
    positive_int,
)

#: maps of at most this many cells get the exact optimum with --exact (default)
EXACT_MAX_CELLS = 70_000


def _note(text: str) -> None:
    print(text, file=sys.stderr)


def batch_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("queries", nargs="+", metavar="QUERIES",
                   help="MovingAI .scen files (each next to its map, or in --maps DIR) or "
                   "CSV files with the header map,sx,sy,gx,gy[,radius] (world metres)")
    p.add_argument("--out", required=True, metavar="RESULTS.parquet",
                   help="results directory (a Parquet dataset, one part per chunk); "
                   "re-running with the same --out plans only the queries not yet in it")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=positive_int, default=None, metavar="N",
                       help="worker processes of a local Dask cluster (default: the number "
                       "of CPUs)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="an existing Dask scheduler, e.g. tcp://host:8786 (started with "
                       "'dask scheduler' and 'dask worker ADDRESS')")
    p.add_argument("--maps", default=None, metavar="DIR",
                   help="folder of the maps named in the query files (default: beside them)")
    p.add_argument("--radius", type=number_in(0.0, MAX_RADIUS, "m", low_open=False),
                   default=None, metavar="R",
                   help="robot radius + margin (m) for rows without their own "
                   "(default: a point robot)")
    p.add_argument("--objective", default="vertices", metavar="NAME",
                   help="vertices (paper, default), clearance, length, time or genetic")
    p.add_argument("--curve", default="auto", choices=["auto", "bezier", "bspline", "smooth"],
                   help="the curve of every plan, as in 'prfplan plan' (default auto: smooth "
                   "on grids up to 300,000 nodes, else bezier)")
    p.add_argument("--legs", default="auto", choices=["auto", "manhattan", "optimal"],
                   help="monotone legs along the exact Euclidean optimum (optimal) or a "
                   "4-connected route (manhattan, the paper); default auto: optimal on maps "
                   "up to 300,000 nodes")
    p.add_argument("--method", choices=["auto", "enumerate", "dp"], default="auto",
                   help="candidate search (default auto)")
    p.add_argument("--exact", action="store_true",
                   help="also compute the exact Euclidean optimum (column exact; point robot, "
                   "maps of at most --exact-max-cells cells)")
    p.add_argument("--exact-max-cells", type=non_negative_int, default=EXACT_MAX_CELLS,
                   metavar="C", help=f"with --exact: largest map (cells, default "
                   f"{EXACT_MAX_CELLS:,})")
    p.add_argument("--chunk-size", type=positive_int, default=50, metavar="K",
                   help="queries per task at most, all on one map (default 50; the last "
                   "tasks of a run are smaller, so that the workers finish together)")
    p.add_argument("--limit", type=positive_int, default=None, metavar="L",
                   help="only the first L queries of each file")
    p.add_argument("--retries", type=non_negative_int, default=2, metavar="R",
                   help="re-runs of a task that raised (default 2)")
    p.add_argument("--summary", default=None, metavar="OUT.csv",
                   help="write the per-map summary as CSV")
    p.add_argument("--plot", default=None, metavar="OUT.png",
                   help="write box plots of length / optimum and plan time per map")


def _check_paths(args) -> None:
    from prfplan.errors import InputError
    from prfplan.io import check_output_path

    for flag, path in (("--summary", args.summary), ("--plot", args.plot)):
        if path:  # a new path or a regular file in a writable folder (never a device)
            check_output_path(path, flag)
    from prfplan.planner.objectives import OBJECTIVES

    if args.objective not in OBJECTIVES:  # before any work
        raise InputError(f"--objective: expected one of {', '.join(sorted(OBJECTIVES))}, "
                         f"found {args.objective!r}")


def _settings(args):
    from prfplan.batch import PlanSettings

    return PlanSettings(radius=args.radius, objective=args.objective, curve=args.curve,
                        legs=args.legs, method=args.method,
                        exact_max_cells=args.exact_max_cells if args.exact else 0)


def _report(args, run) -> None:
    from prfplan.batch import ResultStore, format_summary, summarize, summary_csv

    table = ResultStore(args.out).read().to_pydict()
    rows = summarize(table) if table["map"] else []
    if rows:
        print(format_summary(rows))
    if run.planned:
        _note(f"prfplan batch: {run.planned} queries planned on {run.workers} worker(s) in "
              f"{run.seconds:.1f} s ({run.queries_per_second:.1f} queries/s; before that "
              f"{run.startup_seconds:.1f} s to start and warm the cluster), {run.skipped} "
              f"already in {args.out}; {len(table['map'])} rows stored")
    else:
        _note(f"prfplan batch: nothing to plan: {run.skipped} of the {run.total} queries "
              f"already in {args.out}; {len(table['map'])} rows stored")
    if args.summary:
        from prfplan.io import atomic_write_text

        atomic_write_text(args.summary, summary_csv(rows))
        _note(f"wrote {args.summary}")
    if args.plot:
        from prfplan.batch.plot import distribution_figure
        from prfplan.plotting import save_figure

        save_figure(distribution_figure(table), args.plot)
        _note(f"wrote {args.plot}")


def _stop_on_sigterm(signum, frame) -> None:
    raise SystemExit(128 + signum)  # unwinds: the local cluster is closed, no part is half


def run_batch_command(args) -> int:
    from prfplan.batch import read_queries, run_batch
    from prfplan.progress import progress_bar

    _check_paths(args)
    queries = read_queries(args.queries, args.maps, args.limit)
    workers = None if args.scheduler else (args.workers or os.cpu_count() or 1)
    previous = signal.signal(signal.SIGTERM, _stop_on_sigterm)
    try:
        with progress_bar("planning", total=len(queries)) as bar:
            run = run_batch(queries, args.out, _settings(args), workers=workers,
                            scheduler=args.scheduler, chunk_size=args.chunk_size,
                            retries=args.retries, progress=bar.update)
    finally:
        signal.signal(signal.SIGTERM, previous)
    _report(args, run)
    for message in run.failed:
        _note(f"prfplan: batch: not planned (re-run to retry): {message}")
    return EXIT_FAILED if run.failed else EXIT_OK


def run_bench_batch(args) -> int:
    """``prfplan bench batch``: the same queries on 1 and 2 local workers."""
    from prfplan.bench.batch import format_batch_bench, run_batch_bench

    figures = run_batch_bench(maps_dir=args.maps, per_file=25 if args.quick else args.scen_sample,
                              repeats=1 if args.quick else args.repeats, log=_note)
    print(format_batch_bench(figures))
    if args.json:
        from prfplan.io import atomic_write_compact_json

        atomic_write_compact_json(args.json, figures)
        _note(f"wrote {args.json}")
    return EXIT_OK
