"""Per-map figures of a results store: success rate, length / optimum, plan time.

``length / optimal`` divides the curve length by the ``.scen`` optimum (8-connected, no
corner cutting: an any-angle curve can be shorter, so ratios below 1 are expected);
``length / exact`` by the exact Euclidean optimum when the run computed it (``--exact``).
A zero optimum (start == goal) counts as ratio 1 when the curve is empty too.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

__all__ = ["MapSummary", "format_summary", "ratios", "summarize", "summary_csv"]

ALL_MAPS = "(all)"


@dataclass(frozen=True)
class MapSummary:
    """One map's figures (``map`` :data:`ALL_MAPS` for the whole store); ratios and times
    are ``None`` when no row has them.  ``plan_seconds_median`` in seconds."""

    map: str
    queries: int
    ok: int
    errors: int
    success_rate: float
    optimal_ratio_median: float | None
    optimal_ratio_p90: float | None
    exact_ratio_median: float | None
    exact_ratio_p90: float | None
    plan_seconds_median: float | None


def ratios(length: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """``length / reference`` where both are known (NaN: unknown), 1 for ``0 / 0``,
    dropped where only the reference is 0."""
    length, reference = np.asarray(length, float), np.asarray(reference, float)
    known = np.isfinite(length) & np.isfinite(reference)
    positive = known & (reference > 0)
    both_zero = known & (reference == 0) & (length == 0)
    return np.concatenate([length[positive] / reference[positive],
                           np.ones(int(both_zero.sum()))])


def _quantile(values: np.ndarray, q: float) -> float | None:
    return float(np.quantile(values, q)) if len(values) else None


def _column(table: dict[str, list], name: str) -> np.ndarray:
    return np.array([math.nan if v is None else v for v in table[name]], float)


def _one(name: str, table: dict[str, list], rows: np.ndarray) -> MapSummary:
    status = np.array(table["status"], dtype=object)[rows]
    ok = status == "ok"
    length = _column(table, "curve_length")[rows]
    by_optimal = ratios(np.where(ok, length, math.nan), _column(table, "optimal")[rows])
    by_exact = ratios(np.where(ok, length, math.nan), _column(table, "exact")[rows])
    seconds = _column(table, "plan_seconds")[rows]
    seconds = seconds[np.isfinite(seconds)]
    n = int(rows.sum())
    return MapSummary(
        map=name, queries=n, ok=int(ok.sum()), errors=int((status == "error").sum()),
        success_rate=float(ok.sum() / n) if n else 0.0,
        optimal_ratio_median=_quantile(by_optimal, 0.5),
        optimal_ratio_p90=_quantile(by_optimal, 0.9),
        exact_ratio_median=_quantile(by_exact, 0.5), exact_ratio_p90=_quantile(by_exact, 0.9),
        plan_seconds_median=_quantile(seconds, 0.5))


def summarize(table: dict[str, list]) -> list[MapSummary]:
    """Per map (by ``map_path``, named by ``map``, sorted by name then path), then
    :data:`ALL_MAPS`; ``table`` maps column names to lists (``pyarrow.Table.to_pydict()``)."""
    paths = list(table["map_path"])
    names = dict(zip(paths, table["map"], strict=True))
    order = sorted(set(paths), key=lambda p: (names[p], p))
    where = np.array(paths, dtype=object)
    out = [_one(names[p], table, where == p) for p in order]
    if len(order) != 1:
        out.append(_one(ALL_MAPS, table, np.ones(len(paths), bool)))
    return out


def _fmt(value: Any, digits: int = 3) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def format_summary(rows: Sequence[MapSummary]) -> str:
    """A plain-text table (one line per map)."""
    head = ("map", "queries", "ok", "errors", "success", "len/opt med", "len/opt p90",
            "len/exact med", "len/exact p90", "plan ms med")
    body = [(r.map, str(r.queries), str(r.ok), str(r.errors), f"{100 * r.success_rate:.1f}%",
             _fmt(r.optimal_ratio_median), _fmt(r.optimal_ratio_p90),
             _fmt(r.exact_ratio_median), _fmt(r.exact_ratio_p90),
             _fmt(None if r.plan_seconds_median is None else 1e3 * r.plan_seconds_median, 2))
            for r in rows]
    widths = [max(len(line[k]) for line in [head, *body]) for k in range(len(head))]
    lines = ["  ".join(c.ljust(w) if k == 0 else c.rjust(w)
                       for k, (c, w) in enumerate(zip(line, widths, strict=True)))
             for line in [head, *body]]
    return "\n".join(lines)


def summary_csv(rows: Sequence[MapSummary]) -> str:
    """The summary as CSV text (columns: the :class:`MapSummary` fields; empty = none)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([f.name for f in fields(MapSummary)])
    for r in rows:
        writer.writerow(["" if v is None else v for v in asdict(r).values()])
    return buffer.getvalue()
