"""The picture of a batch run: per map, the distributions of length / optimum and plan time.

A matplotlib ``Figure`` (no pyplot; matplotlib is imported only here, when a plot is
asked for); write it with :func:`prfplan.plotting.save_figure`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from prfplan.batch.summary import ratios

__all__ = ["distribution_figure"]


def _per_map(table: dict[str, list]) -> list[tuple[str, np.ndarray]]:
    paths = np.array(table["map_path"], dtype=object)
    names = dict(zip(table["map_path"], table["map"], strict=True))
    order = sorted(set(table["map_path"]), key=lambda p: (names[p], p))
    return [(names[p], paths == p) for p in order]


def _values(table: dict[str, list], name: str) -> np.ndarray:
    return np.array([math.nan if v is None else v for v in table[name]], float)


def _boxes(ax: Any, labels: list[str], data: list[np.ndarray], title: str, ylabel: str) -> None:
    shown = [(label, d) for label, d in zip(labels, data, strict=True) if len(d)]
    if not shown:
        ax.text(0.5, 0.5, "no values", ha="center", va="center", transform=ax.transAxes)
    else:
        ax.boxplot([d for _, d in shown], whis=(5, 95), showfliers=True,
                   flierprops={"markersize": 2})
        ax.set_xticks(range(1, len(shown) + 1), [label for label, _ in shown], rotation=30,
                      ha="right", fontsize=8)
    ax.set_title(title, fontsize=10)
    ax.set_ylabel(ylabel)
    ax.grid(True, axis="y", alpha=0.3)


def distribution_figure(table: dict[str, list]) -> Any:
    """Box plots per map (whiskers 5-95 %): curve length / ``.scen`` optimum, curve length /
    exact optimum (when computed) and plan time (ms, log scale); ``table`` as for
    :func:`prfplan.batch.summary.summarize`."""
    from matplotlib.figure import Figure

    ok = np.array(table["status"], dtype=object) == "ok"
    length = np.where(ok, _values(table, "curve_length"), math.nan)
    optimal, exact = _values(table, "optimal"), _values(table, "exact")
    seconds = _values(table, "plan_seconds")
    groups = _per_map(table)
    labels = [name for name, _ in groups]
    panels = [("curve length / .scen optimum", "ratio",
               [ratios(length[rows], optimal[rows]) for _, rows in groups])]
    if np.isfinite(exact).any():
        panels.append(("curve length / exact optimum", "ratio",
                       [ratios(length[rows], exact[rows]) for _, rows in groups]))
    panels.append(("plan time", "ms",
                   [1e3 * s[np.isfinite(s)] for s in (seconds[rows] for _, rows in groups)]))
    fig = Figure(figsize=(4.2 * len(panels), 4.2), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (title, ylabel, data) in zip(axes, panels, strict=True):
        _boxes(ax, labels, data, title, ylabel)
        if ylabel == "ratio":
            ax.axhline(1.0, color="0.5", lw=0.8, ls="--")
    axes[-1].set_yscale("log")
    n_ok, n = int(ok.sum()), len(ok)
    fig.suptitle(f"prfplan batch: {n} queries, {n_ok} ok ({100 * n_ok / max(n, 1):.1f} %)",
                 fontsize=11)
    return fig
