"""Summary rows per (case, planner) and the CSV / PNG outputs."""

from __future__ import annotations

import csv
import io
import math
import statistics
from pathlib import Path

import numpy as np

from prfplan.bench.suite.run import RECORD_KEYS
from prfplan.io import atomic_write_bytes

SUMMARY_KEYS = (
    "case", "kind", "planner", "queries", "solved", "success_rate", "connected",
    "solved_where_connected", "time_median_s", "time_p90_s", "length_ratio_median",
    "length_ratio_max", "collision_free_rate", "speedup_vs_pyastar2d",
    "exact_ratio_median", "exact_ratio_p90", "exact_ratio_worst", "exact_queries",
    "shorter_than_astar_los_share", "max_curvature_cells_median", "max_curvature_cells_p90",
    "corners_total", "time_vs_pyastar2d_median", "time_vs_pyastar2d_summed",
    "time_vs_pyastar2d_first_summed",
)

def _median(values):
    vals = [v for v in values if v is not None]
    return statistics.median(vals) if vals else None


def _p90(values):
    vals = sorted(v for v in values if v is not None)
    return vals[min(len(vals) - 1, int(0.9 * len(vals)))] if vals else None


def _query_time(r: dict, key: str = "time_median_s") -> float | None:
    """Whole-query time: the timed query (``key``: the median of its runs, or
    ``time_first_s``, its first run) plus its per-query preparation."""
    if r.get(key) is None:
        return None
    return r[key] + (r.get("query_setup_s") or 0.0)


def _quality(solved: list[dict], astar: dict) -> dict:
    """The exact-optimum, curve-quality and time-vs-pyastar2d columns of one group
    (``astar``: (case, query) -> pyastar2d whole-query time)."""
    exact = [r["length_ratio_exact"] for r in solved if r.get("length_ratio_exact") is not None]
    shorter = [r["shorter_than_astar_los"] for r in solved
               if r.get("shorter_than_astar_los") is not None]
    kappa = [r["max_curvature_cells"] for r in solved if r.get("max_curvature_cells") is not None]
    corners = [r["corners"] for r in solved if r.get("corners") is not None]
    rel = []
    both = [0.0, 0.0]  # summed whole-query times of this planner / pyastar2d, same queries
    first = [0.0, 0.0]  # the same, of each query's first run
    for r in solved:
        key = (r["case"], r["query"])
        t, ta = _query_time(r), astar.get(key, (None, None))[0]
        if t is not None and ta:
            rel.append(t / ta)
            both[0] += t
            both[1] += ta
        t1, ta1 = _query_time(r, "time_first_s"), astar.get(key, (None, None))[1]
        if t1 is not None and ta1:
            first[0] += t1
            first[1] += ta1
    return {
        "exact_ratio_median": _median(exact), "exact_ratio_p90": _p90(exact),
        "exact_ratio_worst": max(exact) if exact else None, "exact_queries": len(exact),
        "shorter_than_astar_los_share": sum(shorter) / len(shorter) if shorter else None,
        "max_curvature_cells_median": _median(kappa), "max_curvature_cells_p90": _p90(kappa),
        "corners_total": sum(corners) if corners else None,
        "time_vs_pyastar2d_median": _median(rel),
        "time_vs_pyastar2d_summed": both[0] / both[1] if rel else None,
        "time_vs_pyastar2d_first_summed": first[0] / first[1] if first[1] else None,
    }


def _astar_times(records: list[dict]) -> dict:
    """(case, query) -> pyastar2d's whole-query times (median, first run)."""
    return {(r["case"], r["query"]): (_query_time(r), _query_time(r, "time_first_s"))
            for r in records if r["planner"] == "pyastar2d" and r["success"]}


def _overall(records: list[dict]) -> list[dict]:
    """One row per planner over every case: solved, the quality columns, median time."""
    astar = _astar_times(records)
    out = []
    for planner in dict.fromkeys(r["planner"] for r in records):
        rs = [r for r in records if r["planner"] == planner]
        ran = [r for r in rs if r["status"] not in ("skipped", "error")]
        solved = [r for r in ran if r["success"]]
        octile = [r["length_ratio"] for r in solved if r["length_ratio"] is not None]
        out.append({"case": "all", "kind": "all", "planner": planner, "queries": len(ran),
                    "solved": len(solved),
                    "time_median_s": _median(_query_time(r) for r in ran),
                    "length_ratio_median": _median(octile),
                    "length_ratio_max": max(octile) if octile else None,
                    **_quality(solved, astar)})
    return out


def _summarize(records: list[dict]) -> list[dict]:
    astar = _astar_times(records)
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in records:
        groups.setdefault((r["case"], r["planner"]), []).append(r)
    astar_times = {c: _median(x["time_median_s"] for x in rs)
                   for (c, p), rs in groups.items() if p == "pyastar2d"}
    out = []
    for (case, planner), rs in groups.items():
        ran = [r for r in rs if r["status"] not in ("skipped", "error")]
        solved = [r for r in ran if r["success"]]
        conn = [r for r in ran if r["connected"]]
        times = sorted(r["time_median_s"] for r in ran if r["time_median_s"] is not None)
        ratios = [r["length_ratio"] for r in solved if r["length_ratio"] is not None]
        free = [r["collision_free"] for r in solved if r["collision_free"] is not None]
        t_med = statistics.median(times) if times else None
        speed = None
        if (planner in ("prfplan-dp", "prfplan", "prfplan-paper") and rs[0]["kind"] == "random"
                and astar_times.get(case) and t_med):
            speed = astar_times[case] / t_med
        out.append({
            "case": case, "kind": rs[0]["kind"], "planner": planner, "queries": len(ran),
            "solved": len(solved),
            "success_rate": len(solved) / len(ran) if ran else None,
            "connected": len(conn),
            "solved_where_connected": (sum(r["success"] for r in conn) / len(conn)
                                       if conn else None),
            "time_median_s": t_med,
            "time_p90_s": times[min(len(times) - 1, int(0.9 * len(times)))] if times else None,
            "length_ratio_median": statistics.median(ratios) if ratios else None,
            "length_ratio_max": max(ratios) if ratios else None,
            "collision_free_rate": sum(free) / len(free) if free else None,
            "speedup_vs_pyastar2d": speed,
            "status": (None if ran else rs[0]["status"]),
            **_quality(solved, astar),
        })
    return out


def _fmt(v, spec: str = ".3f", scale: float = 1.0) -> str:
    if v is None:
        return "-"
    if isinstance(v, (int, np.integer)) and not isinstance(v, bool) and spec == "d":
        return str(v)
    return format(v * scale, spec)


_TABLE = (  # header, key, format, scale
    ("len/exact med", "exact_ratio_median", ".3f", 1.0),
    ("p90", "exact_ratio_p90", ".3f", 1.0),
    ("worst", "exact_ratio_worst", ".3f", 1.0),
    ("len/octile med", "length_ratio_median", ".3f", 1.0),
    ("octile max", "length_ratio_max", ".3f", 1.0),
    ("<astar-los %", "shorter_than_astar_los_share", ".0f", 100.0),
    ("corners", "corners_total", "d", 1.0),
    ("k*cell med", "max_curvature_cells_median", ".3f", 1.0),
    ("k*cell p90", "max_curvature_cells_p90", ".3f", 1.0),
    ("time med ms", "time_median_s", ".2f", 1e3),
    ("t/pyastar2d", "time_vs_pyastar2d_median", ".1f", 1.0),
    ("sum t/pyastar2d", "time_vs_pyastar2d_summed", ".1f", 1.0),
    ("sum 1st/pyastar2d", "time_vs_pyastar2d_first_summed", ".1f", 1.0),
)


def format_summary(summary: list[dict], overall: list[dict], hide=()) -> str:
    """The summary as one text table: a row per (case, planner), then per planner over all
    cases (``all``).  Length ratios against the exact Euclidean optimum (headline) and the
    octile optimum; ``<astar-los %``: share of solved queries shorter than astar-los;
    ``k*cell``: max curvature x cell; ``t/pyastar2d``: median per-query time ratio;
    ``sum t/pyastar2d``: summed time over the same queries, divided (the small-map target);
    ``sum 1st/pyastar2d``: the same of each query's first run (state a plan leaves behind
    for its map, such as the exact reference's neighbour lists, helps the repeats only).
    Planners in ``hide`` (e.g. the missing peers) get no rows."""
    head = ["case", "planner", "solved"] + [t[0] for t in _TABLE]
    rows = []
    for s in [*summary, *overall]:
        if s["planner"] in hide:
            continue
        solved = f"{s.get('solved', 0)}/{s.get('queries', 0)}"
        if not s.get("queries"):
            solved = str(s.get("status") or "skipped")
        rows.append([str(s["case"]), str(s["planner"]), solved]
                    + [_fmt(s.get(k), f, sc) for _, k, f, sc in _TABLE])
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h)
              for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join(lines)


# ------------------------------------------------------------------------------ output
def _atomic_write(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, data)


def _csv_bytes(records: list[dict]) -> bytes:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(RECORD_KEYS), extrasaction="ignore")
    writer.writeheader()
    for r in records:
        row = {}
        for k in RECORD_KEYS:
            v = r.get(k)
            if isinstance(v, (list, tuple)):
                v = " ".join(str(x) for x in v)
            elif isinstance(v, float):
                v = "" if not math.isfinite(v) else repr(v)
            elif v is None:
                v = ""
            row[k] = v
        writer.writerow(row)
    return buf.getvalue().encode()


def _plot_bytes(records: list[dict], summary: list[dict]) -> bytes:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(16, 5.2), layout="constrained")
    ax1, ax2, ax3 = fig.subplots(1, 3)
    planners = list(dict.fromkeys(r["planner"] for r in records))
    # 1: random monotone grids, time vs size per planner (median over densities' medians)
    rnd = [s for s in summary if s["kind"] == "random" and s["time_median_s"]
           and s["solved"] and not s["case"].endswith("-any")]  # solved runs only
    for p in planners:
        by_size: dict[int, list[float]] = {}
        for s in rnd:
            if s["planner"] == p:
                size = int(s["case"].split("-")[1])
                by_size.setdefault(size, []).append(s["time_median_s"])
        if by_size:
            xs = sorted(by_size)
            ax1.plot(xs, [statistics.median(by_size[x]) * 1e3 for x in xs], "o-", label=p)
    ax1.set_xscale("log")
    ax1.set_yscale("log")
    ax1.set_xlabel("random grid side (cells)")
    ax1.set_ylabel("query time, median (ms)")
    ax1.set_title("Random grids with a monotone path (10-30 %)")
    ax1.grid(True, which="both", alpha=0.3)
    if ax1.get_lines():
        ax1.legend(fontsize=8)
    else:  # no random cases in this run: say so instead of empty log axes
        ax1.cla()
        ax1.set_axis_off()
        ax1.text(0.5, 0.5, "no random-grid cases in this run", ha="center", va="center",
                 transform=ax1.transAxes, fontsize=10, color="0.4")
    # 2: length ratio to the exact Euclidean optimum on maps
    data, names = [], []
    for p in planners:
        vals = [r["length_ratio_exact"] for r in records
                if r["planner"] == p and r["kind"] in ("movingai", "ros") and r["success"]
                and r.get("length_ratio_exact") is not None]
        if vals:
            data.append(vals)
            names.append(f"{p}\n(n={len(vals)})")
    if data:
        ax2.boxplot(data)
        ax2.set_xticks(range(1, len(names) + 1), names, rotation=30, fontsize=7)
        ax2.axhline(1.05, color="r", ls="--", lw=0.8, label="1.05 x exact optimum")
        ax2.legend(fontsize=8)
    ax2.set_ylabel("length / exact optimum")
    ax2.set_title("Path length on map queries (solved ones)")
    ax2.grid(True, alpha=0.3)
    # 3: success rate per map case and planner
    cases = list(dict.fromkeys(s["case"] for s in summary if s["kind"] in ("movingai", "ros")))
    if cases:
        width = 0.8 / max(1, len(planners))
        for k, p in enumerate(planners):
            ys = []
            for c in cases:
                row = next((s for s in summary if s["case"] == c and s["planner"] == p), None)
                ys.append(row["success_rate"] if row and row["success_rate"] is not None
                          else 0.0)
            ax3.bar(np.arange(len(cases)) + k * width, ys, width, label=p)
        ax3.set_xticks(np.arange(len(cases)) + 0.4 - width / 2,
                       [c.replace("movingai-", "").replace("ros-", "ros:") for c in cases],
                       rotation=35, fontsize=7, ha="right")
        ax3.set_ylim(0, 1.05)
        ax3.legend(fontsize=7)
    ax3.set_ylabel("solved fraction")
    ax3.set_title("Success on map queries")
    buf = io.BytesIO()
    FigureCanvasAgg(fig).print_png(buf)
    return buf.getvalue()
