"""Benchmark suite: prfplan against its peers on random grids and real maps, in one run.

``run_suite(cases=..., repeats=..., out_dir=..., progress=...) -> dict`` runs every
available planner of :mod:`prfplan.bench.peers` on every case and writes, atomically,
``results.json`` (meta, cases, records, summary), ``results.csv`` (one row per record)
and ``results.png`` (plot) into ``out_dir``.

Cases (:class:`Case`, built by :func:`random_case`, :func:`movingai_cases`,
:func:`ros_cases`, :func:`default_cases`):

* ``random`` -- a seeded ``size x size`` occupancy grid with i.i.d. blocked cells of
  probability ``density``; start cell ``(0, 0)`` and goal cell ``(size-1, size-1)`` are
  free.  ``monotone=True`` guarantees a monotone (Up/Right) path: when the random cells
  leave none, the cells of one seeded random monotone path are cleared
  (:func:`prfplan.bench.dp.random_lattice`).
* ``movingai`` -- a MovingAI ``.map`` with its ``.scen`` rows (an evenly spaced sample of at
  most ``scen_sample`` rows), coordinates converted by
  :func:`prfplan.world.maps.load_movingai_scen` (``(i, j) = (x, H - 1 - y)``); the row's
  ``optimal_length`` is the reference.
* ``ros`` -- a ROS map_server map (unknown = blocked); ``pairs`` seeded start/goal cells in
  the largest 4-connected free component; reference = our own octile Dijkstra.

Every query of every planner gives one **record** (keys: :data:`RECORD_KEYS`).  Lengths,
clearances and curvatures are in **cells** (metres / resolution) so that maps of any
resolution compare.  ``optimal_length`` is the scenario's octile optimum (8-connected,
diagonal sqrt 2, no corner cutting); ``reference_length`` the same recomputed here by
Dijkstra (a check of the coordinate conversion); ``length_ratio`` = the planner's length
(prfplan: its Bezier **curve** length; others: their polyline) / ``optimal_length``.

Exact reference (``exact_length``, ``length_ratio_exact``, the headline ratio): the exact
Euclidean shortest path of a point robot among the blocked squares
(:class:`prfplan.grid.exact.ExactReference`, one per map, the map ringed with blocked cells so
that no path runs along the map border beneath blocked border cells), once per connected
query; ``length_ratio_exact`` = length / ``exact_length``.  On grids above
``EXACT_MAX_CELLS`` (300k) cells it is skipped: ``exact_length`` is ``None`` and
``exact_note`` says why.

Curve quality (prfplan curve planners ``prfplan`` and ``prfplan-smooth`` -- the same planner
with ``curve="smooth"`` -- only; ``None`` for the others): ``corners`` = joints of the curve
sampled at most ``1/32`` cell apart where the tangent turns by more than 10 degrees between
consecutive samples (0 for a G1 curve whose curvature stays below ~5.6 / cell),
``max_curvature_cells`` = max curvature x cell (the plan's metrics), and
``shorter_than_astar_los`` = the curve is shorter than the ``astar-los`` path of the same
query (octile A* + exact line-of-sight shortcut, :mod:`prfplan.bench.baselines`; computed
here when astar-los is not among the planners).

The summary (``summary``: per case and planner; ``overall``: per planner over every case)
has median / p90 / worst of length / exact (``exact_ratio_*``), the octile ratios
(``length_ratio_median`` / ``_max``), the share of queries shorter than astar-los, median and
p90 of max curvature x cell, total corners and the median per-query time ratio against
pyastar2d (``time_vs_pyastar2d_median``; whole query = timed query + per-query setup)
and the summed time over the same queries divided by pyastar2d's
(``time_vs_pyastar2d_summed``, the small-map speed target), and the same of each query's
first run (``time_vs_pyastar2d_first_summed``: a plan leaves per-map state behind, such as
the exact reference's neighbour lists, that helps a repeated query; each record keeps
``time_first_s`` beside ``time_median_s`` and ``time_min_s``).
:func:`format_summary` renders both as one text table (``prfplan bench suite`` prints it).

Independent collision re-check (``collision_free``, ``recheck_min_distance``): every
returned path -- prfplan's curve pieces sampled at most ``1/32`` cell apart, the peers'
polylines as returned -- is checked with :class:`prfplan.curve.collision.GeometryChecker`
against the blocked squares (side 1 cell, centred on their nodes) near the path: a path is
collision-free iff no segment meets a square's interior (point robot,
``docs/ARCHITECTURE.md``) and it stays inside the map.  For prfplan the dense polyline is
checked, not the planner's own certificate; the chord error of the samples is below
``kappa_max / 2048`` cells.

Timing: ``time_median_s`` is the median over up to ``repeats`` runs of the query alone
(adaptive: repeats stop once a query has used ``time_cap`` seconds, at least one run);
per-map setup (``setup_s``: building the peer's grid objects, JIT warm-up done before) and
per-query preparation (``query_setup_s``: prfplan-dp's lattice slice) are recorded apart.
"""

from __future__ import annotations

import json
import math
import os
import platform
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from prfplan.bench.peers import PEERS, peer_versions
from prfplan.bench.suite.cases import (
    DEFAULT_DENSITIES,
    DEFAULT_SIZES,
    Case,
    _sample_rows,
    default_cases,
    find_maps_dir,
    movingai_cases,
    quick_cases,
    random_case,
    random_occupancy,
    ros_cases,
)
from prfplan.bench.suite.geometry import recheck
from prfplan.bench.suite.report import (
    SUMMARY_KEYS,
    _atomic_write,
    _csv_bytes,
    _overall,
    _plot_bytes,
    _summarize,
    format_summary,
)
from prfplan.bench.suite.run import RECORD_KEYS, _Progress, _run_case
from prfplan.errors import InputError
from prfplan.io import to_jsonable

__all__ = [
    "DEFAULT_DENSITIES",
    "DEFAULT_SIZES",
    "Case",
    "RECORD_KEYS",
    "SUMMARY_KEYS",
    "default_cases",
    "find_maps_dir",
    "format_summary",
    "movingai_cases",
    "quick_cases",
    "random_case",
    "random_occupancy",
    "recheck",
    "ros_cases",
    "run_suite",
]


def run_suite(cases: Iterable[Case] | None = None, repeats: int = 5, out_dir="bench-results",
              progress: Callable[[int, int, str], None] | None = None, *,
              planners: Iterable[str] | None = None, time_cap: float = 1.0,
              max_queries: int | None = None, ompl_budget: float = 0.5,
              peer_limits: bool = True, show_progress: bool = True, plot: bool = True,
              quick: bool = False, maps_dir=None, radius: float = 0.0) -> dict:
    """Run the benchmark; write ``results.json``, ``results.csv``, ``results.png`` into
    ``out_dir`` (atomically) and return the JSON document as a dict.

    ``cases``: :class:`Case` objects (default :func:`default_cases`, or
    :func:`quick_cases` with ``quick=True``).  ``repeats``: runs per query (median; adaptive,
    see ``time_cap`` s).  ``progress(done, total, label)``: called after every query; when
    ``None`` a rich progress bar is shown (``show_progress=False``: nothing).
    ``planners``: peer names (default: every available peer; missing ones are recorded as
    skipped).  ``max_queries``: per case and planner.  ``ompl_budget`` (s): RRT* time.
    ``peer_limits``: apply the slow peers' ``max_cells`` / ``max_queries``.
    ``radius`` (cells, >= 0): a disc robot of that radius for the prfplan curve planners
    (the point planners are skipped), compared with the disc's exact optimum
    (:class:`prfplan.grid.exact_disc.DiscReference`) and re-checked at
    that clearance.
    """
    radius = float(radius)
    if not (math.isfinite(radius) and radius >= 0):
        raise InputError(f"radius: expected a finite number >= 0 (cells), found {radius!r}")
    t_start = time.time()
    if cases is None:
        cases = quick_cases(maps_dir) if quick else default_cases(maps_dir=maps_dir)
    cases = list(cases)
    wanted = list(PEERS) if planners is None else list(planners)
    unknown = [p for p in wanted if p not in PEERS]
    if unknown:
        raise InputError(f"planners: unknown {unknown}; expected names from {list(PEERS)}")
    runnable = [p for p in wanted if PEERS[p].available]
    missing = {p: PEERS[p].reason for p in wanted if not PEERS[p].available}

    def n_queries(case: Case, name: str) -> int:
        k = len(case.queries)
        if max_queries is not None:
            k = min(k, max_queries)
        peer = PEERS[name]
        if peer_limits and peer.max_cells is not None and case.cells > peer.max_cells:
            return 1
        if peer_limits and peer.max_queries is not None:
            k = min(k, peer.max_queries)
        return len(_sample_rows(len(case.queries), k))

    total = sum(n_queries(c, p) for c in cases for p in runnable)
    prog = _Progress(progress, total, enabled=show_progress)
    records: list[dict] = []
    try:
        for case in cases:
            records += _run_case(case, runnable, repeats, time_cap, max_queries, ompl_budget,
                                 prog, peer_limits, radius)
            for name, why in missing.items():
                rec = dict.fromkeys(RECORD_KEYS)
                h, w = case.occupied.shape
                rec.update({"case": case.name, "kind": case.kind, "width": w, "height": h,
                            "planner": name, "algorithm": PEERS[name].algorithm,
                            "status": "skipped", "success": False,
                            "error": f"not installed: {why}"})
                records.append(rec)
    finally:
        prog.close()
    summary = _summarize(records)
    overall = _overall(records)
    doc = {
        "meta": {
            "suite": "prfplan.bench.suite",
            "started": time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(t_start)),
            "seconds": time.time() - t_start,
            "python": platform.python_version(),
            "platform": platform.platform(),
            "cpu_count": os.cpu_count(),
            "numpy": np.__version__,
            "versions": peer_versions(),
            "missing": missing,
            "repeats": repeats, "time_cap_s": time_cap, "ompl_budget_s": ompl_budget,
            "max_queries": max_queries, "peer_limits": peer_limits,
            "robot_radius_cells": radius,
            "units": "lengths, clearances in cells; curvature in 1/cell; times in s",
        },
        "cases": [c.describe() for c in cases],
        "record_keys": list(RECORD_KEYS),
        "summary_keys": list(SUMMARY_KEYS),
        "records": records,
        "summary": summary,
        "overall": overall,
    }
    doc = to_jsonable(doc)
    out = Path(out_dir)
    _atomic_write(out / "results.json", json.dumps(doc, indent=1).encode())
    _atomic_write(out / "results.csv", _csv_bytes(doc["records"]))
    if plot:
        _atomic_write(out / "results.png", _plot_bytes(doc["records"], doc["summary"]))
    doc["files"] = {k: str(out / f"results.{k}") for k in (("json", "csv", "png") if plot
                                                            else ("json", "csv"))}
    return doc

