"""Shared style and low-level drawing helpers for :mod:`prfplan.plotting`.

Everything here works on an explicit :class:`~matplotlib.axes.Axes` of a
:class:`~matplotlib.figure.Figure` built without pyplot, and passes font sizes and
colours explicitly (no ``rc_context``: global rcParams are not thread-safe).

Artists that tests and callers may want to find carry a ``gid``:
``grid_lines``, ``grid_nodes``, ``obstacle``, ``inflated``, ``faults``,
``blocked_edges``, ``start``, ``goal`` (and, in :mod:`.figures`, ``path``,
``path_arrows``, ``feasible_path``, ``control_polygon``, ``curve``, ``curve_piece``,
``split_points``, ``occupancy``, ``metrics``, ``vprf_bars``, ``infeasible_marks``,
``best_bar``).
"""

from __future__ import annotations

from collections.abc import Iterable
from numbers import Real
from typing import Any, cast

import numpy as np
import shapely
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, PathPatch
from matplotlib.path import Path
from shapely.geometry import LinearRing, LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from prfplan.errors import InputError

# ----------------------------------------------------------------------------- style
DPI = 130
FONT = 10
FONT_SMALL = 8.5
FONT_TITLE = 12

C_GRID = "#cfd5dc"
C_NODE = "#8e99a4"
C_OBST = "#56616b"
C_OBST_EDGE = "#2f363c"
C_HIDDEN = "#a7b0b8"
C_INFLATED = "#e67e22"
C_PATH = "#1f6fb5"
C_CURVE = "#173f8a"
C_CURVE_ALT = "#4fa3e0"
C_CONTROL = "#6d6d6d"
C_FAULT = "#d62728"
C_BLOCKED = "#d62728"
C_START = "#2ca02c"
C_GOAL = "#8e44ad"
C_SPLIT = "#ff7f0e"
C_BEST = "#e6a700"
C_BAR = "#4c8fcf"
C_INFEASIBLE = "#b9bec4"

# above this many grid lines per axis the lattice itself is not drawn
MAX_GRID_LINES = 120
# above this many nodes the node dots are not drawn
MAX_NODE_DOTS = 2500


def new_figure(width: float, height: float, dpi: int = DPI) -> Figure:
    """A pyplot-free Agg figure with constrained layout."""
    fig = Figure(figsize=(width, height), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def map_figsize(width_m: float, height_m: float, axes_w: float = 4.8, side: float = 0.0,
                top: float = 1.3):
    """Figure size (inches) for a map of the given extent (aspect clamped to [1/3, 3]).

    ``axes_w`` is the map's width in inches (shrunk for tall maps), ``side`` extra
    width for a legend/text column, ``top`` height for title and x label.
    """
    ratio = height_m / width_m if width_m > 0 and height_m > 0 else 1.0
    ratio = float(np.clip(ratio, 1 / 3, 3.0))
    w = axes_w if ratio <= 1.0 else max(axes_w / ratio, 2.4)
    return (w + side + 1.0, w * ratio + top)


def map_figure(width_m: float, height_m: float, axes_w: float = 5.0, side_w: float = 0.0,
               left: float = 0.85, dpi: int = DPI):
    """A figure with one equal-aspect map axes (and a blank side column if ``side_w``).

    Laid out by hand in inches (no layout engine): the axes box already has the map's
    aspect (clamped to [1/3, 3]), so nothing is clipped and no space is wasted.
    Returns ``(fig, ax, side)``; ``side`` is None without a side column.
    """
    ratio = height_m / width_m if width_m > 0 and height_m > 0 else 1.0
    ratio = float(np.clip(ratio, 1 / 3, 3.0))
    aw = axes_w if ratio <= 1.0 else max(axes_w / ratio, 2.6)
    ah = aw * ratio
    bottom, top, gap, right = 0.62, 0.45, 0.3, 0.15
    fw = left + aw + (gap + side_w if side_w else 0.0) + right
    fh = bottom + ah + top
    fig = Figure(figsize=(fw, fh), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((left / fw, bottom / fh, aw / fw, ah / fh))
    side = None
    if side_w:
        side = fig.add_axes(((left + aw + gap) / fw, bottom / fh, side_w / fw, ah / fh))
        side.set_axis_off()
    return fig, ax, side


# ------------------------------------------------------------------------ validation
def as_points(a, name: str, allow_empty: bool = True) -> np.ndarray:
    """Coerce to a float64 ``(N, 2)`` array of ``(x, y)`` rows or raise InputError."""
    arr = np.asarray(a, dtype=np.float64)
    if arr.size == 0 and allow_empty:
        return np.zeros((0, 2))
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InputError(f"{name}: expected an (N, 2) array of (x, y) points, found shape "
                         f"{arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: expected finite coordinates, found NaN or inf")
    return arr


def check_grid(m, n, cell, origin) -> tuple[int, int, float, tuple[float, float]]:
    """Validate grid arguments (``m``/``n`` segments, ``cell`` metres, ``origin`` xy)."""
    try:
        mi, ni = int(m), int(n)
    except (TypeError, ValueError):
        raise InputError(f"m, n: expected non-negative integers, found {m!r}, {n!r}") from None
    if mi != m or ni != n or mi < 0 or ni < 0:
        raise InputError(f"m, n: expected non-negative integers, found {m!r}, {n!r}")
    c = float(cell)
    if not np.isfinite(c) or c <= 0:
        raise InputError(f"cell: expected a positive number of metres, found {cell!r}")
    o = np.asarray(origin, dtype=np.float64).reshape(-1)
    if o.shape != (2,) or not np.all(np.isfinite(o)):
        raise InputError(f"origin: expected (x, y) in metres, found {origin!r}")
    return mi, ni, c, (float(o[0]), float(o[1]))


# ------------------------------------------------------------------------ the lattice
def draw_lattice(ax: Axes, m: int, n: int, cell: float, origin, nodes: bool = True) -> None:
    """Grid lines through every node and (for small grids) the node dots."""
    ox, oy = origin
    x1, y1 = ox + m * cell, oy + n * cell
    if m <= MAX_GRID_LINES and n <= MAX_GRID_LINES:
        xs = ox + cell * np.arange(m + 1)
        ys = oy + cell * np.arange(n + 1)
        segs = [((x, oy), (x, y1)) for x in xs] + [((ox, y), (x1, y)) for y in ys]
        lc = LineCollection(segs, colors=C_GRID, linewidths=0.9, zorder=0.5)
        lc.set_gid("grid_lines")
        ax.add_collection(lc)
        if nodes and (m + 1) * (n + 1) <= MAX_NODE_DOTS:
            gx, gy = np.meshgrid(xs, ys)
            (dots,) = ax.plot(gx.ravel(), gy.ravel(), "o", ms=3.2, color=C_NODE,
                              zorder=0.6, linestyle="none")
            dots.set_gid("grid_nodes")
    else:  # just the frame of the box
        (box,) = ax.plot([ox, x1, x1, ox, ox], [oy, oy, y1, y1, oy], color=C_GRID, lw=1.0,
                         zorder=0.5)
        box.set_gid("grid_lines")


def map_pad(m: int, n: int, cell: float, pad_cells: float) -> float:
    """Margin (m) around the grid box: ``pad_cells`` cells, at least 2.5% of the box."""
    return max(pad_cells * cell, 0.025 * max(m, n) * cell)


def set_map_limits(ax: Axes, m: int, n: int, cell: float, origin, pad_cells: float = 0.6,
                   ticks: bool = True) -> None:
    """Equal aspect, limits padded around the box, node ticks for small grids."""
    ox, oy = origin
    pad = map_pad(m, n, cell, pad_cells)
    ax.set_xlim(ox - pad, ox + m * cell + pad)
    ax.set_ylim(oy - pad, oy + n * cell + pad)
    ax.set_aspect("equal", adjustable="box")
    if ticks and m <= 20:
        ax.set_xticks(ox + cell * np.arange(m + 1))
    if ticks and n <= 20:
        ax.set_yticks(oy + cell * np.arange(n + 1))
    ax.tick_params(labelsize=FONT_SMALL)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)


def draw_start_goal(ax: Axes, start, goal) -> None:
    """S and G markers with bold letters beside them."""
    for xy, letter, colour, marker, gid in ((start, "S", C_START, "o", "start"),
                                            (goal, "G", C_GOAL, "s", "goal")):
        if xy is None:
            continue
        x, y = float(xy[0]), float(xy[1])
        (mk,) = ax.plot([x], [y], marker, ms=10, color=colour, mec="white", mew=1.5,
                        zorder=8, linestyle="none")
        mk.set_gid(gid)
        sgn = -1.0 if letter == "S" else 1.0
        ax.annotate(letter, (x, y), xytext=(sgn * 7, sgn * 7), textcoords="offset points",
                    fontsize=FONT + 3, fontweight="bold", color=colour, zorder=9,
                    ha="right" if sgn < 0 else "left", va="top" if sgn < 0 else "bottom")


def draw_faults(ax: Axes, faults, cell: float):
    """Fault nodes as red X markers (one Line2D, one vertex per fault); None if empty."""
    f = as_points(faults, "faults")
    if len(f) == 0:
        return None
    (line,) = ax.plot(f[:, 0], f[:, 1], "x", color=C_FAULT, ms=11, mew=2.6, zorder=7,
                      linestyle="none", label="fault node")
    line.set_gid("faults")
    return line


def draw_blocked_edges(ax: Axes, blocked_edges):
    """Blocked edges as thick translucent red segments (one LineCollection)."""
    if blocked_edges is None:
        return None
    segs = np.asarray(list(blocked_edges), dtype=np.float64)
    if segs.size == 0:
        return None
    if segs.ndim != 3 or segs.shape[1:] != (2, 2):
        raise InputError("blocked_edges: expected a list of ((x0, y0), (x1, y1)), found "
                         f"shape {segs.shape}")
    lc = LineCollection(cast(Any, segs), colors=C_BLOCKED, linewidths=4.0, alpha=0.35, zorder=1.5,
                        capstyle="butt", label="blocked edge")
    lc.set_gid("blocked_edges")
    ax.add_collection(lc)
    return lc


# ------------------------------------------------------------------------- obstacles
def _is_circle_like(ob) -> bool:
    if isinstance(ob, BaseGeometry):
        return False
    c = getattr(ob, "center", None)
    r = getattr(ob, "radius", None)
    if c is None or not isinstance(r, Real):
        return False
    try:
        return np.asarray(c, dtype=np.float64).reshape(-1).shape == (2,)
    except (TypeError, ValueError):
        return False


def iter_obstacles(obstacles) -> list:
    """A list of obstacle items from one item, an iterable of them, or None."""
    if obstacles is None:
        return []
    if isinstance(obstacles, BaseGeometry) or _is_circle_like(obstacles) or hasattr(
            obstacles, "geometry"):
        return [obstacles]
    if isinstance(obstacles, Iterable):
        return list(obstacles)
    raise InputError(f"obstacles: expected shapely geometries or obstacle objects, found "
                     f"{type(obstacles).__name__}")


def _geometry_of(ob) -> BaseGeometry:
    geom = ob if isinstance(ob, BaseGeometry) else getattr(ob, "geometry", None)
    if callable(geom) and not isinstance(geom, BaseGeometry):
        geom = geom()
    if not isinstance(geom, BaseGeometry):
        raise InputError("obstacles: expected a shapely geometry, an object with a "
                         "`.geometry` shapely attribute, or a circle with `center` and "
                         f"`radius`; found {type(ob).__name__}")
    return geom


def polygon_path(poly: Polygon) -> Path:
    """A matplotlib Path of a shapely polygon, holes included (exterior CCW, holes CW)."""
    poly = orient(poly, 1.0)
    verts, codes = [], []
    for ring in (poly.exterior, *poly.interiors):
        xy = np.asarray(ring.coords, dtype=np.float64)[:, :2]
        if len(xy) < 3:
            continue
        verts.append(xy)
        codes += [Path.MOVETO] + [Path.LINETO] * (len(xy) - 2) + [Path.CLOSEPOLY]
    if not verts:
        return Path(np.zeros((0, 2)))
    return Path(np.concatenate(verts), codes)


def _style(kind: str, hidden: bool) -> dict:
    if kind == "inflated":
        return dict(facecolor=(0.902, 0.494, 0.133, 0.07), edgecolor=C_INFLATED, lw=1.4,
                    ls=(0, (4, 2.5)), zorder=2.5)
    if hidden:
        return dict(facecolor=C_HIDDEN, edgecolor=C_OBST_EDGE, lw=1.0, ls=":", hatch="///",
                    alpha=0.8, zorder=2)
    return dict(facecolor=C_OBST, edgecolor=C_OBST_EDGE, lw=1.0, alpha=0.9, zorder=2)


def _draw_geometry(ax: Axes, geom: BaseGeometry, style: dict, gid: str, out: list) -> None:
    if geom.is_empty:
        return
    if isinstance(geom, Polygon):
        p = PathPatch(polygon_path(geom), **style)
        p.set_gid(gid)
        ax.add_patch(p)
        out.append(p)
    elif isinstance(geom, (LineString, LinearRing)):
        xy = np.asarray(geom.coords)[:, :2]
        (ln,) = ax.plot(xy[:, 0], xy[:, 1], color=style["edgecolor"], lw=2.5,
                        ls=style.get("ls", "-"), zorder=style["zorder"])
        ln.set_gid(gid)
        out.append(ln)
    elif isinstance(geom, Point):
        (pt,) = ax.plot([geom.x], [geom.y], "o", color=style["edgecolor"], ms=5,
                        zorder=style["zorder"])
        pt.set_gid(gid)
        out.append(pt)
    else:  # Multi* and GeometryCollection
        for part in shapely.get_parts(geom):
            _draw_geometry(ax, part, style, gid, out)


def draw_obstacles(ax: Axes, obstacles, kind: str = "solid", grow: float = 0.0) -> list:
    """Draw obstacles; circles (``center``/``radius``) as true Circle patches.

    ``kind`` is ``"solid"`` (filled true shape) or ``"inflated"`` (dashed outline);
    ``grow`` > 0 grows each shape by that clearance (m) before drawing.  Objects with a
    truthy ``hidden`` attribute are drawn hatched.  Returns the artists drawn.
    """
    out: list = []
    gid = "inflated" if kind == "inflated" else "obstacle"
    for ob in iter_obstacles(obstacles):
        style = _style(kind, bool(getattr(ob, "hidden", False)))
        if _is_circle_like(ob):
            cx, cy = np.asarray(ob.center, dtype=np.float64).reshape(2)
            r = float(ob.radius) + grow
            if r <= 0:
                continue
            p = Circle((cx, cy), r, **style)
            p.set_gid(gid)
            ax.add_patch(p)
            out.append(p)
        else:
            geom = _geometry_of(ob)
            if grow > 0:
                geom = geom.buffer(grow, quad_segs=32)
            _draw_geometry(ax, geom, style, gid, out)
    return out


def draw_inflated(ax: Axes, obstacles, inflated) -> list:
    """``inflated`` is None, a clearance in metres (grow ``obstacles``), or shapes."""
    if inflated is None:
        return []
    if isinstance(inflated, Real) and not isinstance(inflated, bool):
        c = float(inflated)
        if not np.isfinite(c) or c < 0:
            raise InputError(f"inflated: expected a clearance >= 0 m, found {inflated!r}")
        return draw_obstacles(ax, obstacles, kind="inflated", grow=c) if c > 0 else []
    return draw_obstacles(ax, inflated, kind="inflated")


def legend_handles(obstacles: bool = False, inflated: bool = False, faults: bool = False,
                   blocked: bool = False) -> list:
    """Proxy artists for the legend entries of map features that are present."""
    h: list[Any] = []
    if obstacles:
        h.append(PathPatch(Path([(0, 0), (1, 0), (1, 1), (0, 0)]), facecolor=C_OBST,
                           edgecolor=C_OBST_EDGE, label="obstacle"))
    if inflated:
        h.append(PathPatch(Path([(0, 0), (1, 0), (1, 1), (0, 0)]), facecolor="none",
                           edgecolor=C_INFLATED, ls="--", label="grown by clearance"))
    if faults:
        h.append(Line2D([], [], marker="x", color=C_FAULT, ms=9, mew=2.4, ls="none",
                        label="fault node"))
    if blocked:
        h.append(Line2D([], [], color=C_BLOCKED, lw=4, alpha=0.35, label="blocked edge"))
    return h
