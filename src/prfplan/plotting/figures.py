"""The paper's figures (Figs. 1, 6-9, 11, 13, 14) as pyplot-free matplotlib Figures.

Every function takes plain data (numpy arrays, shapely geometries, objects with a
``.geometry`` shapely attribute, or circles with ``center``/``radius``) in metres in
the world frame (x right, y up; node ``(i, j)`` at ``origin + (i*cell, j*cell)``) and
returns a :class:`matplotlib.figure.Figure` with an Agg canvas attached.  Nothing here
touches pyplot's global state, so figures may be built from any thread; write them
with :func:`prfplan.plotting.save_figure`.
"""

from __future__ import annotations

from collections.abc import Mapping
from numbers import Integral, Real
from typing import Any, cast

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.colors import ListedColormap, to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle
from matplotlib.ticker import MaxNLocator
from scipy.special import comb

from prfplan.curve.bezier import bernstein_basis as curve_bernstein_basis
from prfplan.errors import InputError
from prfplan.plotting import style as st

__all__ = [
    "bernstein_basis",
    "bernstein_figure",
    "grid_figure",
    "obprf_figure",
    "vprf_bar_figure",
    "vprf_pages_figure",
    "plan_figure",
    "draw_occupancy",
    "occupancy_extent",
]

# above this many segments a path's move arrows are subsampled
_MAX_ARROWS = 120
# above this many control points their markers are not drawn
_MAX_CONTROL_MARKERS = 80


# ------------------------------------------------------------------------ Fig. 1
def bernstein_basis(N: int, t) -> np.ndarray:
    """Bernstein basis ``B_{k,N}(t)`` for k = 0..N as a ``(N+1, len(t))`` array.

    ``B_{k,N}(t)`` is the binomial probability ``P[Binomial(N, t) = k]``
    (``scipy.stats.binom.pmf``), which is stable for any N.
    """
    if not isinstance(N, Integral) or N < 0:
        raise InputError(f"N: expected an integer >= 0, found {N!r}")
    return curve_bernstein_basis(int(N), np.asarray(t, dtype=np.float64)).T


def _bernstein_label(k: int, N: int) -> str:
    c = int(comb(N, k, exact=True))
    parts = [] if c == 1 else [str(c)]
    if k:
        parts.append("t" if k == 1 else f"t^{{{k}}}")
    if N - k:
        parts.append("(1-t)" if N - k == 1 else f"(1-t)^{{{N - k}}}")
    return rf"$B_{{{k},{N}}}(t) = {' '.join(parts) or '1'}$"


def bernstein_figure(N: int = 3, samples: int = 200) -> Figure:
    """Fig. 1: the Bernstein polynomials ``B_{k,N}(t)``, k = 0..N, on ``0 <= t <= 1``."""
    if not isinstance(samples, Integral) or samples < 2:
        raise InputError(f"samples: expected an integer >= 2, found {samples!r}")
    t = np.linspace(0.0, 1.0, int(samples))
    B = bernstein_basis(N, t)
    fig = st.new_figure(6.4, 4.4)
    ax = fig.add_subplot()
    colours = _qualitative(N + 1)
    for k in range(N + 1):
        label = _bernstein_label(k, N) if N <= 10 else f"k = {k}"
        (ln,) = ax.plot(t, B[k], lw=2.2, color=colours[k], label=label)
        ln.set_gid("bernstein")
    ax.set_xlim(0.0, 1.0)
    ax.set_ylim(0.0, 1.04)
    ax.set_xlabel("t", fontsize=st.FONT)
    ax.set_ylabel(r"$B_{k,N}(t)$", fontsize=st.FONT)
    name = {1: "Linear", 2: "Quadratic", 3: "Cubic", 4: "Quartic", 5: "Quintic"}.get(
        N, f"Degree-{N}")
    ax.set_title(f"{name} Bernstein polynomials (N = {N})", fontsize=st.FONT_TITLE)
    ax.grid(True, color=st.C_GRID, lw=0.6)
    ax.tick_params(labelsize=st.FONT_SMALL)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    if N <= 16:
        ax.legend(fontsize=st.FONT_SMALL if N > 3 else st.FONT, frameon=False,
                  loc="upper center", ncol=2 if N < 8 else 3)
    return fig


def _qualitative(k: int) -> list:
    base = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b",
            "#e377c2", "#7f7f7f", "#bcbd22"]
    if k <= len(base):
        return base[:k]
    cmap = colormaps["turbo"]
    return [cmap(v) for v in np.linspace(0.05, 0.95, k)]


# ------------------------------------------------------------------------ Figs. 6-9
def _draw_path(ax, pts: np.ndarray, colour: str = st.C_PATH, label: str | None = "path",
               lw: float = 3.2, arrows: bool = True):
    (line,) = ax.plot(pts[:, 0], pts[:, 1], "-", color=colour, lw=lw, zorder=5,
                      solid_capstyle="round", solid_joinstyle="round", label=label)
    line.set_gid("path")
    if arrows and len(pts) >= 2:
        d = np.diff(pts, axis=0)
        keep = np.flatnonzero(np.hypot(d[:, 0], d[:, 1]) > 0)
        if len(keep) > _MAX_ARROWS:
            keep = keep[np.linspace(0, len(keep) - 1, _MAX_ARROWS).round().astype(int)]
        if len(keep):
            mid = 0.5 * (pts[keep] + pts[keep + 1])
            u = d[keep] / np.hypot(d[keep, 0], d[keep, 1])[:, None]  # same size everywhere
            q = ax.quiver(mid[:, 0], mid[:, 1], u[:, 0], u[:, 1], angles="xy", pivot="mid",
                          color="#0b3558", zorder=6, width=0.0045, headwidth=4.0,
                          headlength=4.0, headaxislength=3.6, scale_units="inches",
                          scale=1.0 / 0.24)
            q.set_gid("path_arrows")
    return line


def grid_figure(m: int, n: int, cell: float = 1.0, origin=(0.0, 0.0), path_nodes=None,
                title: str | None = None, faults=None, label: str | None = None,
                start=None, goal=None) -> Figure:
    """Figs. 6-9: an ``m x n`` grid map, S and G, an optional path and fault nodes.

    ``path_nodes`` is ``(K, 2)`` world xy drawn as a thick polyline with an arrow on
    every move; ``faults`` is ``(F, 2)`` world xy drawn as red X; ``label`` names the
    path in the legend (e.g. ``"engine [1 3 2]"``).  S/G default to the path's ends,
    else the lower-left/upper-right nodes.
    """
    m, n, cell, origin = st.check_grid(m, n, cell, origin)
    ox, oy = origin
    pad = st.map_pad(m, n, cell, 0.45)
    fig, ax, side = st.map_figure(m * cell + 2 * pad, n * cell + 2 * pad, axes_w=4.6,
                                  side_w=1.75, left=1.0)
    st.draw_lattice(ax, m, n, cell, origin)
    handles = []
    pts = None
    if path_nodes is not None:
        pts = st.as_points(path_nodes, "path_nodes")
        if len(pts):
            line = _draw_path(ax, pts, label=label or "path")
            handles.append(line)
    fl = st.draw_faults(ax, faults, cell) if faults is not None else None
    if fl is not None:
        handles.append(fl)
    if start is None:
        start = pts[0] if pts is not None and len(pts) else (ox, oy)
    if goal is None:
        goal = pts[-1] if pts is not None and len(pts) else (ox + m * cell, oy + n * cell)
    st.draw_start_goal(ax, start, goal)
    st.set_map_limits(ax, m, n, cell, origin, pad_cells=0.45)
    ax.set_xlabel(f"x [m]  —  m = {m}: x-axis segments, mm = m+1 = {m + 1}: x-axis nodes",
                  fontsize=st.FONT)
    ax.set_ylabel(f"y [m]  —  n = {n}: y-axis segments\nnn = n+1 = {n + 1}: y-axis nodes",
                  fontsize=st.FONT)
    ax.set_title(title if title is not None else f"[{m}x{n}] grid map",
                 fontsize=st.FONT_TITLE)
    handles += [Line2D([], [], marker="o", color=st.C_START, ls="none", ms=8,
                       label="S: starting point"),
                Line2D([], [], marker="s", color=st.C_GOAL, ls="none", ms=8,
                       label="G: goal point")]
    side.legend(handles=handles, fontsize=st.FONT_SMALL, frameon=False, loc="upper left",
                borderaxespad=0.0)
    return fig


# ------------------------------------------------------------------------ Fig. 11
def obprf_figure(m: int, n: int, cell: float = 1.0, origin=(0.0, 0.0), obstacles=(),
                 inflated=None, feasible_paths=(), faults=None,
                 blocked_edges=None) -> Figure:
    """Fig. 11: (a) the obstacle environment, (b) all feasible paths overlaid.

    (a) obstacles filled, grown outline dashed (``inflated``: shapes, or a clearance
    in metres), fault nodes as red X and blocked edges in translucent red; (b) every
    path of ``feasible_paths`` (list of ``(K, 2)`` arrays) as one thin, semi-
    transparent line of its own colour over the faded obstacles.
    """
    m, n, cell, origin = st.check_grid(m, n, cell, origin)
    ox, oy = origin
    paths = [st.as_points(p, f"feasible_paths[{i}]") for i, p in enumerate(feasible_paths)]
    w, h = st.map_figsize(m * cell, n * cell, axes_w=4.2)
    fig = st.new_figure(2 * w, h + 0.4)
    ax_a, ax_b = fig.subplots(1, 2)
    s, g = (ox, oy), (ox + m * cell, oy + n * cell)

    # (a) the environment
    st.draw_lattice(ax_a, m, n, cell, origin)
    obs = st.draw_obstacles(ax_a, obstacles)
    inf = st.draw_inflated(ax_a, obstacles, inflated)
    be = st.draw_blocked_edges(ax_a, blocked_edges)
    fl = st.draw_faults(ax_a, faults, cell) if faults is not None else None
    st.draw_start_goal(ax_a, s, g)
    st.set_map_limits(ax_a, m, n, cell, origin, pad_cells=0.45)
    ax_a.set_title("(a) The obstacle environment", fontsize=st.FONT_TITLE)

    # (b) all feasible paths
    st.draw_lattice(ax_b, m, n, cell, origin, nodes=True)
    for art in st.draw_obstacles(ax_b, obstacles):
        art.set_alpha(0.35)
    colours = _path_colours(len(paths))
    lw = 2.0 if len(paths) <= 12 else (1.4 if len(paths) <= 60 else 0.9)
    alpha = 0.75 if len(paths) <= 12 else (0.5 if len(paths) <= 60 else 0.3)
    for i, p in enumerate(paths):
        (ln,) = ax_b.plot(p[:, 0], p[:, 1], "-", color=colours[i], lw=lw, alpha=alpha,
                          zorder=4, solid_capstyle="round", solid_joinstyle="round")
        ln.set_gid("feasible_path")
    if fl is not None:
        st.draw_faults(ax_b, faults, cell)
    st.draw_start_goal(ax_b, s, g)
    st.set_map_limits(ax_b, m, n, cell, origin, pad_cells=0.45)
    ax_b.set_title(f"(b) All feasible paths ({len(paths)})", fontsize=st.FONT_TITLE)
    for ax in (ax_a, ax_b):
        ax.set_xlabel("x [m]", fontsize=st.FONT)
    ax_a.set_ylabel("y [m]", fontsize=st.FONT)
    handles = st.legend_handles(obstacles=bool(obs), inflated=bool(inf),
                                faults=fl is not None, blocked=be is not None)
    if handles:
        fig.legend(handles=handles, loc="outside lower center", ncol=len(handles),
                   fontsize=st.FONT_SMALL, frameon=False)
    return fig


def _path_colours(k: int) -> list:
    if k <= 10:
        return _qualitative(max(k, 1))[:k]
    cmap = colormaps["viridis"]
    return [cmap(v) for v in np.linspace(0.0, 0.92, k)]


# ------------------------------------------------------------------------ Fig. 13
def _best_bar(v: np.ndarray, f: np.ndarray, best_index: int | None) -> int | None:
    """The 1-based best path: given (checked), or the first feasible one with the most
    vertices; ``None`` when nothing is feasible."""
    P = len(v)
    if best_index is None and f.any():
        fv = np.where(f, v, -np.inf)
        best_index = int(np.argmax(fv)) + 1  # argmax takes the first: ties by index
    if best_index is not None and not 1 <= int(best_index) <= P:
        raise InputError(f"best_index: expected a 1-based index in 1..{P}, "
                         f"found {best_index!r}")
    return best_index


def _highlight_best(ax: Axes, bars: Any, v: np.ndarray, best_index: int) -> None:
    bb = bars[int(best_index) - 1]
    bb.set_facecolor(st.C_BEST)
    bb.set_edgecolor("#8a6400")
    bb.set_linewidth(1.2)
    bb.set_gid("best_bar")
    ax.annotate(f"best: #{int(best_index)}", (int(best_index), v[int(best_index) - 1]),
                xytext=(0, 14), textcoords="offset points", ha="center",
                fontsize=st.FONT_SMALL, color="#8a6400", fontweight="bold",
                arrowprops=dict(arrowstyle="-|>", color="#8a6400", lw=1.0))


def vprf_bar_figure(vertices, feasible=None, best_index: int | None = None,
                    title: str | None = None) -> Figure:
    """Fig. 13(c): the V-PRF bar — vertices of every path against its PRF index.

    ``vertices`` and ``feasible`` are ``(P,)`` in PRF order; the x axis is the 1-based
    PRF index.  Infeasible paths are grey, hatched and marked X; the best path
    (``best_index``, 1-based; default: the first feasible path with the most
    vertices — the head of the sorted optimum-paths vector) is highlighted.
    """
    v = np.asarray(vertices)
    if v.ndim != 1 or not np.issubdtype(v.dtype, np.number):
        raise InputError(f"vertices: expected a (P,) array of ints, found shape {v.shape}")
    P = len(v)
    f = np.ones(P, bool) if feasible is None else np.asarray(feasible, dtype=bool)
    if f.shape != (P,):
        raise InputError(f"feasible: expected shape ({P},), found {f.shape}")
    best_index = _best_bar(v, f, best_index)
    idx = np.arange(1, P + 1)
    fig = st.new_figure(max(6.4, min(14.0, 0.2 * P + 2.0)), 4.0)
    ax = fig.add_subplot()
    colours = [st.C_BAR if ok else st.C_INFEASIBLE for ok in f]
    bars = ax.bar(idx, v, width=0.78 if P <= 200 else 1.0, color=colours,
                  edgecolor=["#2c5f8f" if ok else "#80868c" for ok in f],
                  linewidth=0.6 if P <= 200 else 0.0, zorder=2)
    for b, ok in zip(bars, f, strict=True):
        b.set_gid("vprf_bar")
        if not ok:
            b.set_hatch("///")
    if (~f).any():
        (xm,) = ax.plot(idx[~f], v[~f] + 0.25, "x", color=st.C_FAULT, ms=7, mew=2,
                        ls="none", zorder=3)
        xm.set_gid("infeasible_marks")
    if best_index is not None:
        _highlight_best(ax, bars, v, best_index)
    ax.set_xlim(0.3, P + 0.7)
    top = float(v.max()) if P else 1.0
    ax.set_ylim(0, top + 1.3)
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    if P <= 40:
        ax.set_xticks(idx)
    else:
        ax.xaxis.set_major_locator(MaxNLocator(integer=True, nbins=12))
    ax.tick_params(labelsize=st.FONT_SMALL)
    ax.set_xlabel("PRF path index", fontsize=st.FONT)
    ax.set_ylabel("vertices", fontsize=st.FONT)
    ax.set_title(title if title is not None else
                 f"V-PRF bar: vertices of all paths ({int(f.sum())} of {P} feasible)",
                 fontsize=st.FONT_TITLE)
    ax.grid(True, axis="y", color=st.C_GRID, lw=0.6, zorder=0)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    handles = [Patch(facecolor=st.C_BAR, edgecolor="#2c5f8f", label="feasible")]
    if (~f).any():
        handles.append(Patch(facecolor=st.C_INFEASIBLE, edgecolor="#80868c", hatch="///",
                             label="infeasible (X)"))
    if best_index is not None:
        handles.append(Patch(facecolor=st.C_BEST, edgecolor="#8a6400", label="best path"))
    ax.legend(handles=handles, fontsize=st.FONT_SMALL, frameon=False, loc="upper left",
              bbox_to_anchor=(1.0, 1.0))
    return fig


def _page_rows(page, k: int) -> list[list]:
    if page is None:
        return []
    rows = list(page)
    if rows and all(r is None or isinstance(r, (Integral, Real)) for r in rows):
        rows = [rows]  # a 1-D page is one row
    out = []
    for r, row in enumerate(rows):
        if row is None or isinstance(row, (Integral, Real)):
            raise InputError(f"pages[{k}][{r}]: expected a list of ints or None, "
                             f"found {row!r}")
        vals = []
        for c, x in enumerate(row):
            if x is not None and not isinstance(x, (Integral, Real)):
                raise InputError(f"pages[{k}][{r}][{c}]: expected an int or None, "
                                 f"found {x!r}")
            vals.append(None if x is None else int(cast(Any, x)))
        out.append(vals)
    return out


def vprf_pages_figure(pages, title: str | None = None, max_per_row: int = 5) -> Figure:
    """Fig. 13(a): the V-PRF matrix, one small table per page ``V(:,:,k)``.

    ``pages[k-1][r][c]`` is ``V(r+1, c+1, k)`` (ragged lists of ints, ``None`` shown
    as a red "X" for an infeasible path).  Cells are shaded by vertex count.
    """
    all_pages = [_page_rows(p, k) for k, p in enumerate(pages)]
    if not all_pages:
        raise InputError("pages: expected at least one page, found none")
    widths = [max((len(r) for r in p), default=1) or 1 for p in all_pages]
    heights = [len(p) or 1 for p in all_pages]
    vals = [x for p in all_pages for r in p for x in r if x is not None]
    vmin, vmax = (min(vals), max(vals)) if vals else (0, 1)
    ncols = min(len(all_pages), max(1, int(max_per_row)))
    nrows = -(-len(all_pages) // ncols)
    unit = 0.42
    # each column at least as wide as its page titles "V(:,:,k)" (monospace, FONT + 1 pt),
    # so that no title (the last, in the narrowest column, above all) runs off the figure
    title_cells = [max(len(f"V(:,:,{k + 1})") for k in range(j, len(all_pages), ncols))
                   * 0.62 * (st.FONT + 1) / 72 / unit + 0.4 for j in range(ncols)]
    col_w = [max(max(widths[j::ncols]) + 0.6, title_cells[j]) for j in range(ncols)]
    fig_w = max(4.0, unit * sum(col_w) + 0.5 * ncols + 0.4)
    fig_h = sum(unit * max(heights[i * ncols:(i + 1) * ncols]) + 0.85 for i in range(nrows))
    fig = st.new_figure(fig_w, fig_h + (0.45 if title is not None else 0.0))
    gs = fig.add_gridspec(nrows, ncols,
                          height_ratios=[max(heights[i * ncols:(i + 1) * ncols]) + 1.2
                                         for i in range(nrows)],
                          width_ratios=col_w)
    cmap = colormaps["Blues"]
    for k, page in enumerate(all_pages):
        ax = fig.add_subplot(gs[k // ncols, k % ncols])
        wmax = max(widths[k % ncols::ncols])
        hmax = max(heights[(k // ncols) * ncols:(k // ncols + 1) * ncols])
        for r, row in enumerate(page):
            for c, x in enumerate(row):
                face: Any
                if x is None:
                    face, txt, colour = "#f3f3f3", "X", st.C_FAULT
                else:
                    level = 0.12 + 0.55 * ((x - vmin) / (vmax - vmin) if vmax > vmin else 0.5)
                    face, txt = cmap(level), str(x)
                    colour = "white" if level > 0.5 else "#1b2a3a"
                ax.add_patch(Rectangle((c, -r - 1), 1, 1, facecolor=face,
                                       edgecolor="#6b7785", lw=0.8))
                t = ax.text(c + 0.5, -r - 0.5, txt, ha="center", va="center",
                            fontsize=st.FONT, color=colour,
                            fontweight="bold" if x is None else "normal")
                t.set_gid("vprf_cell")
        ax.set_xlim(-0.05, wmax + 0.05)
        ax.set_ylim(-hmax - 0.05, 0.05)
        ax.set_aspect("equal")
        w_k, h_k = widths[k], heights[k]
        ax.set_xticks(np.arange(w_k) + 0.5, [str(i + 1) for i in range(w_k)])
        ax.set_yticks(-np.arange(h_k) - 0.5, [str(i + 1) for i in range(h_k)])
        ax.xaxis.tick_top()
        if k % ncols == 0:
            ax.set_ylabel("row i2", fontsize=st.FONT_SMALL, color="#6b7785")
        ax.tick_params(length=0, labelsize=st.FONT_SMALL, colors="#6b7785")
        for sp in ax.spines.values():
            sp.set_visible(False)
        ax.set_title(f"V(:,:,{k + 1})", fontsize=st.FONT + 1, fontfamily="monospace",
                     pad=14)
    if title is not None:
        fig.suptitle(title, fontsize=st.FONT_TITLE)
    return fig


# ------------------------------------------------------------------------ Fig. 14
def occupancy_extent(shape, cell: float = 1.0, origin=(0.0, 0.0)) -> tuple:
    """imshow extent ``(left, right, bottom, top)`` for an ``occupied[y, x]`` array.

    Cell ``[j, i]`` is the square of side ``cell`` centred on node
    ``origin + (i*cell, j*cell)``.
    """
    rows, cols = int(shape[0]), int(shape[1])
    ox, oy = float(origin[0]), float(origin[1])
    h = 0.5 * float(cell)
    return (ox - h, ox + (cols - 1) * cell + h, oy - h, oy + (rows - 1) * cell + h)


def draw_occupancy(ax: Axes, blocked: np.ndarray, cell: float, origin: Any) -> None:
    """An occupancy array (bool ``[y, x]``, cells centred on nodes) as an image, gid
    ``occupancy``."""
    cmap = ListedColormap([(1.0, 1.0, 1.0, 0.0), to_rgba(st.C_OBST)])
    im = ax.imshow(np.asarray(blocked).astype(np.uint8), cmap=cmap, vmin=0, vmax=1,
                   origin="lower", extent=occupancy_extent(np.shape(blocked), cell, origin),
                   interpolation="nearest", zorder=1)
    im.set_gid("occupancy")


def _format_metric(v) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, Integral):
        return f"{int(v):,}".replace(",", " ")
    if isinstance(v, Real):
        x = float(v)
        if x != 0 and (abs(x) < 1e-3 or abs(x) >= 1e6):
            return f"{x:.3e}"
        return f"{x:.4g}"
    if isinstance(v, (list, tuple)) and len(v) <= 8:
        return "[" + " ".join(_format_metric(x) for x in v) + "]"
    text = str(v)
    return text if len(text) <= 28 else text[:25] + "..."


#: units of the plan metrics shown in the metrics box of :func:`plan_figure`
PLAN_METRIC_UNITS: Mapping[str, str] = {
    "curve_length": "m", "max_curvature": "1/m", "min_clearance": "m",
    "required_clearance": "m", "plan_seconds": "s", "search_seconds": "s",
}


def _metric_line(key: str, value, units: Mapping[str, str]) -> str:
    """``key: value unit`` (the unit only after a number)."""
    text = _format_metric(value)
    unit = units.get(key)
    number = isinstance(value, Real) and not isinstance(value, bool)
    return f"{key}: {text} {unit}" if unit and number else f"{key}: {text}"


def _plan_curve(curve: Any, piece_list: list[np.ndarray]) -> np.ndarray:
    """The curve to draw: ``curve``, else the pieces joined, else nothing."""
    if curve is not None:
        return st.as_points(curve, "curve")
    if piece_list:
        return np.concatenate([piece_list[0]] + [p[1:] for p in piece_list[1:]])
    return np.zeros((0, 2))


def _draw_plan_curves(ax: Axes, ctrl: np.ndarray, crv: np.ndarray,
                      piece_list: list[np.ndarray], curve_label: str = "Bezier curve",
                      joint_label: str = "split points") -> list[Any]:
    """Control polygon, curve, alternate pieces and split points; their legend handles."""
    handles: list[Any] = []
    if len(ctrl):
        markers = len(ctrl) <= _MAX_CONTROL_MARKERS
        (cp,) = ax.plot(ctrl[:, 0], ctrl[:, 1], "--", color=st.C_CONTROL, lw=1.3,
                        marker="o" if markers else None, ms=4.5, mfc="white",
                        mec=st.C_CONTROL, zorder=4, label="control polygon")
        cp.set_gid("control_polygon")
        handles.append(cp)
    if len(crv):
        (cl,) = ax.plot(crv[:, 0], crv[:, 1], "-", color=st.C_CURVE, lw=3.0, zorder=5,
                        solid_capstyle="round", label=curve_label)
        cl.set_gid("curve")
        handles.append(cl)
    if len(piece_list) > 1:
        for i, p in enumerate(piece_list):
            if i % 2:
                (pl,) = ax.plot(p[:, 0], p[:, 1], "-", color=st.C_CURVE_ALT, lw=3.0,
                                zorder=5.1, solid_capstyle="round")
                pl.set_gid("curve_piece")
        joints = np.array([p[-1] for p in piece_list[:-1] if len(p)])
        (sp,) = ax.plot(joints[:, 0], joints[:, 1], "D", color=st.C_SPLIT, mec="white",
                        mew=1.0, ms=7, ls="none", zorder=7,
                        label=f"{joint_label} ({len(joints)})")
        sp.set_gid("split_points")
        handles.append(sp)
    return handles


def plan_figure(m: int, n: int, cell: float = 1.0, origin=(0.0, 0.0), obstacles=(),
                inflated=None, nodes=None, curve=None, pieces=None, title: str | None = None,
                metrics: Mapping | None = None, occupied=None, start=None,
                goal=None, curve_label: str = "Bezier curve",
                joint_label: str = "split points",
                units: Mapping[str, str] = PLAN_METRIC_UNITS) -> Figure:
    """Fig. 14 / ``prfplan plan --plot``: obstacles, control polygon and Bezier curve.

    Obstacles are filled (true shape) with the grown-by-clearance outline dashed
    (``inflated``: shapes, or a clearance in metres); ``nodes`` (K, 2) is the chosen
    path = the control polygon (dashed, markers); ``curve`` (S, 2) the Bezier curve
    (thick); ``pieces`` (list of (S_i, 2)) the split curve, whose joints are marked.
    ``occupied`` (bool ``[y, x]``, cells centred on nodes) is drawn with imshow.
    ``metrics`` is shown in a small text box beside the map, numbers followed by their
    unit from ``units`` (metric name -> unit: m, 1/m, s); ``curve_label`` and
    ``joint_label`` name the curve and its piece joints in the legend.  ``start`` /
    ``goal`` (x, y, m) are where S and G are drawn (default: the ends of the path).
    """
    m, n, cell, origin = st.check_grid(m, n, cell, origin)
    ox, oy = origin
    ctrl = st.as_points(nodes, "nodes") if nodes is not None else np.zeros((0, 2))
    piece_list = [st.as_points(p, f"pieces[{i}]") for i, p in enumerate(pieces or ())]
    crv = _plan_curve(curve, piece_list)
    pad_cells = 0.6
    pad = st.map_pad(m, n, cell, pad_cells)
    fig, ax, side = st.map_figure(m * cell + 2 * pad, n * cell + 2 * pad, axes_w=5.4,
                                  side_w=2.1)
    big = m > st.MAX_GRID_LINES or n > st.MAX_GRID_LINES
    if occupied is not None:
        occ = np.asarray(occupied)
        if occ.ndim != 2:
            raise InputError(f"occupied: expected a 2-D bool array [y, x], found shape "
                             f"{occ.shape}")
        draw_occupancy(ax, occ, cell, origin)
    st.draw_lattice(ax, m, n, cell, origin, nodes=not big and occupied is None)
    obs = st.draw_obstacles(ax, obstacles)
    inf = st.draw_inflated(ax, obstacles, inflated)
    handles = st.legend_handles(obstacles=bool(obs) or occupied is not None,
                                inflated=bool(inf))
    handles += _draw_plan_curves(ax, ctrl, crv, piece_list, curve_label, joint_label)
    if start is None:  # the path's ends; nothing (never a grid corner) without a path
        start = ctrl[0] if len(ctrl) else (crv[0] if len(crv) else None)
    if goal is None:
        goal = ctrl[-1] if len(ctrl) else (crv[-1] if len(crv) else None)
    st.draw_start_goal(ax, start, goal)
    st.set_map_limits(ax, m, n, cell, origin, pad_cells=pad_cells)
    ax.set_xlabel("x [m]", fontsize=st.FONT)
    ax.set_ylabel("y [m]", fontsize=st.FONT)
    ax.set_title(title if title is not None else "Mobile robot path planning utilizing BC-PRF",
                 fontsize=st.FONT_TITLE)
    side.legend(handles=handles, fontsize=st.FONT_SMALL, frameon=False, loc="upper left",
                borderaxespad=0.0)
    if metrics:
        lines = [_metric_line(k, v, units) for k, v in metrics.items()]
        box = side.text(0.0, 0.0, "\n".join(lines), transform=side.transAxes, ha="left",
                      va="bottom", fontsize=st.FONT_SMALL, family="monospace",
                      bbox=dict(boxstyle="round,pad=0.5", facecolor="#f6f7f9",
                                edgecolor="#c4cad1"))
        box.set_gid("metrics")
    return fig

