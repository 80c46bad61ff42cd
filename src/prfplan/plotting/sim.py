"""Plots of a simulation run: a summary figure and a headless GIF / MP4 animation.

Both functions take a ``SimResult`` of :mod:`prfplan.sim.simulate` (docs/SIMULATION.md)
and only read its duck-typed fields, so any object with the same attributes works:

* ``status`` (``reached`` | ``collision`` | ``timeout`` | ``no_path``);
* ``trajectory``: mapping of equal-length arrays ``t, x, y, theta, v`` (``omega`` unused);
* ``events``: ``SimEvent(t, kind, data)`` items (or mappings ``{"t", "kind", ...}``);
* ``plans``: ``(t, curve (S, 2))`` pairs, the first plan and every replan;
* ``detections``: ``(t, obstacle index, x, y)``;
* ``metrics``: mapping (``time``, ``distance``, ``replans``, ``min_clearance``,
  ``cross_track_max``, ...);
* ``scenario``: a :class:`~prfplan.world.scenario.Scenario` (``grid``, ``obstacles`` with
  ``hidden`` / ``appear_at`` / ``vanish_at`` / ``active_at``, ``robot`` with ``radius``,
  ``margin``, ``camera.fov_deg``, ``camera.range``, ``occupancy`` (``blocked``,
  ``origin`` = centre of cell (0, 0), ``resolution``) or None, ``route``).

Knowledge shown in plots follows the simulator's rule: an obstacle is *known* from t = 0 if
it is not hidden and active at t = 0, otherwise from its first detection.

:func:`simulation_figure` returns a pyplot-free :class:`~matplotlib.figure.Figure` (write it
with :func:`prfplan.plotting.save_figure`).  :func:`write_animation` renders frames with ONE
figure whose artists are updated in place and writes them with the writer registered for
the file suffix in :data:`ANIMATION_WRITERS` (``.gif``: Pillow, ``.mp4``: imageio-ffmpeg),
atomically (temporary file in the target directory, then :func:`os.replace`).

Artist gids (for tests and callers): ``obstacle``, ``obstacle_hidden``, ``obstacle_timed``,
``occupancy``, ``plan_curve``, ``trace``, ``trace_speed``, ``detections``, ``replans``,
``collisions``, ``waypoints``, ``start``, ``goal``, ``robot``, ``robot_heading``,
``robot_clearance``, ``metrics``, ``speed_colorbar``; in the animation also ``camera``,
``current_plan``, ``old_plans``, ``clock``.
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
from collections.abc import Callable, Mapping
from numbers import Integral, Real
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import ListedColormap, Normalize, to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Wedge
from matplotlib.patches import Polygon as PolygonPatch

from prfplan.errors import InputError
from prfplan.plotting import style as st
from prfplan.plotting.figures import occupancy_extent

__all__ = [
    "ANIMATION_WRITERS",
    "MAX_FRAMES",
    "animation_frame_times",
    "simulation_figure",
    "write_animation",
]

#: hard cap on the number of animation frames; a longer run is sampled at ``MAX_FRAMES``
#: evenly spaced instants (playback at ``fps`` then runs faster than ``speedup``)
MAX_FRAMES = 600

C_TRACE = "#e4572e"
C_CAMERA = "#f2c14e"
C_DETECT = "#d62728"
C_REPLAN = "#ff7f0e"
C_ROBOT = "#2a9d8f"
C_FLASH = "#e67e22"
SPEED_CMAP = "viridis"
# seconds an appearing obstacle is outlined / a vanished one is ghosted in the animation
_FLASH = 0.6
# above this many trajectory segments the speed-coloured trace is decimated
_MAX_TRACE_SEGMENTS = 20_000


# ============================================================================ the result
def _traj(result) -> dict:
    tr = getattr(result, "trajectory", None)
    if tr is None:
        raise InputError(f"result: expected a SimResult with a `trajectory`, found "
                         f"{type(result).__name__}")
    out = {}
    for key in ("t", "x", "y", "theta", "v"):
        try:
            val = tr[key] if isinstance(tr, Mapping) else getattr(tr, key)
        except (KeyError, AttributeError):
            raise InputError(f"result.trajectory: expected arrays t, x, y, theta, v; "
                             f"{key!r} is missing") from None
        out[key] = np.asarray(val, dtype=np.float64).reshape(-1)
    n = len(out["t"])
    bad = [k for k, v in out.items() if len(v) != n]
    if bad:
        raise InputError(f"result.trajectory: expected equal-length arrays, found "
                         f"{ {k: len(v) for k, v in out.items()} }")
    if n > 1 and np.any(np.diff(out["t"]) < 0):
        raise InputError("result.trajectory.t: expected non-decreasing times")
    out["theta_u"] = np.unwrap(out["theta"]) if n else out["theta"]
    return out


def _events(result) -> list[tuple[float, str, dict]]:
    out = []
    for e in getattr(result, "events", ()) or ():
        if isinstance(e, Mapping):
            data = {k: v for k, v in e.items() if k not in ("t", "kind")}
            data.update(e.get("data", {}) or {})
            out.append((float(e["t"]), str(e["kind"]), data))
        else:
            out.append((float(e.t), str(e.kind), dict(getattr(e, "data", {}) or {})))
    return out


def _plans(result) -> list[tuple[float, np.ndarray]]:
    out = []
    for k, (t, curve) in enumerate(getattr(result, "plans", ()) or ()):
        out.append((float(t), st.as_points(curve, f"result.plans[{k}]")))
    out.sort(key=lambda p: p[0])
    return out


def _detections(result) -> np.ndarray:
    """``(D, 4)`` rows ``(t, index, x, y)``."""
    det = [tuple(float(v) for v in d) for d in (getattr(result, "detections", ()) or ())]
    if not det:
        return np.zeros((0, 4))
    arr = np.asarray(det, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise InputError(f"result.detections: expected (t, index, x, y) tuples, found shape "
                         f"{arr.shape}")
    return arr


def _known_since(obstacles, detections: np.ndarray, events) -> dict[int, float]:
    """Obstacle index -> time it became known (-inf: known from the start)."""
    known: dict[int, float] = {}
    for i, ob in enumerate(obstacles):
        if not getattr(ob, "hidden", False) and _active(ob, 0.0):
            known[i] = -math.inf
    seen = [(t, int(i)) for t, i, _, _ in detections]
    for t, kind, data in events:
        idx = data.get("obstacle", data.get("index"))
        if kind == "detected" and isinstance(idx, Integral):
            seen.append((t, int(idx)))
    for t, i in seen:
        known[i] = min(known.get(i, math.inf), t)
    return known


def _active(ob, t: float) -> bool:
    f = getattr(ob, "active_at", None)
    if callable(f):
        return bool(f(t))
    a, v = getattr(ob, "appear_at", None), getattr(ob, "vanish_at", None)
    return (a is None or t >= a) and (v is None or t < v)


def _is_timed(ob) -> bool:
    return getattr(ob, "appear_at", None) is not None or getattr(ob, "vanish_at", None) \
        is not None


class _World:
    """What the plots need from ``result.scenario`` (with defaults for missing bits)."""

    def __init__(self, result):
        sc = getattr(result, "scenario", None)
        self.scenario = sc
        self.name = getattr(sc, "name", None)
        self.obstacles = list(getattr(sc, "obstacles", ()) or ())
        robot = getattr(sc, "robot", None)
        self.radius = float(getattr(robot, "radius", 0.0) or 0.0)
        self.margin = float(getattr(robot, "margin", 0.0) or 0.0)
        cam = getattr(robot, "camera", None)
        self.fov_deg = float(getattr(cam, "fov_deg", 0.0) or 0.0) if cam is not None else 0.0
        self.cam_range = float(getattr(cam, "range", 0.0) or 0.0) if cam is not None else 0.0
        self.occupancy = getattr(sc, "occupancy", None)
        grid = getattr(sc, "grid", None)
        if grid is not None:
            self.origin = tuple(float(v) for v in grid.origin)
            self.cell = float(grid.cell)
            self.m, self.n = int(grid.m), int(grid.n)
        else:
            self.origin, self.cell, self.m, self.n = None, 1.0, 0, 0
        route = getattr(sc, "route", None)
        if route is None:
            s, g = getattr(sc, "start", None), getattr(sc, "goal", None)
            route = (s, g) if s is not None and g is not None else ()
        self.route = [tuple(float(v) for v in p) for p in route]

    def bounds(self, extra: list[np.ndarray]) -> tuple[float, float, float, float]:
        """Map limits: the grid box, occupancy map, and ``extra`` points, padded."""
        xs, ys = [], []
        if self.origin is not None:
            ox, oy = self.origin
            xs += [ox, ox + self.m * self.cell]
            ys += [oy, oy + self.n * self.cell]
        if self.occupancy is not None:
            l, r, b, t = occupancy_extent(np.shape(self.occupancy.blocked),
                                          self.occupancy.resolution, self.occupancy.origin)
            xs += [l, r]
            ys += [b, t]
        for p in extra:
            if len(p):
                xs += [float(p[:, 0].min()) - self.radius, float(p[:, 0].max()) + self.radius]
                ys += [float(p[:, 1].min()) - self.radius, float(p[:, 1].max()) + self.radius]
        for p in self.route:
            xs.append(p[0])
            ys.append(p[1])
        if not xs:
            xs, ys = [0.0, 1.0], [0.0, 1.0]
        x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
        span = max(x1 - x0, y1 - y0, 1e-6)
        pad = max(0.45 * self.cell if self.origin is not None else 0.0, 0.04 * span,
                  self.radius)
        return (x0 - pad, x1 + pad, y0 - pad, y1 + pad)


def _draw_context(ax, world: _World, lattice_nodes: bool = True) -> None:
    """Occupancy map and grid lattice (static, always known)."""
    occ = world.occupancy
    if occ is not None:
        blocked = np.asarray(occ.blocked)
        cmap = ListedColormap([(1.0, 1.0, 1.0, 0.0), to_rgba(st.C_OBST)])
        im = ax.imshow(blocked.astype(np.uint8), cmap=cmap, vmin=0, vmax=1, origin="lower",
                       extent=occupancy_extent(blocked.shape, occ.resolution, occ.origin),
                       interpolation="nearest", zorder=1)
        im.set_gid("occupancy")
    if world.origin is not None:
        small = (world.m + 1) * (world.n + 1) <= 400
        st.draw_lattice(ax, world.m, world.n, world.cell, world.origin,
                        nodes=lattice_nodes and small and occ is None)


def _draw_route(ax, world: _World) -> None:
    if len(world.route) >= 2:
        st.draw_start_goal(ax, world.route[0], world.route[-1])
        mids = []
        for p in world.route[1:-1]:
            if p not in mids and p != world.route[0] and p != world.route[-1]:
                mids.append(p)
        if mids:
            w = np.asarray(mids)
            (wl,) = ax.plot(w[:, 0], w[:, 1], "D", ms=8, color=st.C_GOAL, mfc="white",
                            mew=1.8, ls="none", zorder=8)
            wl.set_gid("waypoints")
            for k, (x, y) in enumerate(mids, 1):
                ax.annotate(f"W{k}", (x, y), xytext=(6, 6), textcoords="offset points",
                            fontsize=st.FONT_SMALL, color=st.C_GOAL, fontweight="bold",
                            zorder=9)


def _finish_axes(ax, limits) -> None:
    ax.set_xlim(limits[0], limits[1])
    ax.set_ylim(limits[2], limits[3])
    ax.set_aspect("equal", adjustable="box")
    ax.tick_params(labelsize=st.FONT_SMALL)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)


def _interp_pose(tr: dict, t: float) -> tuple[float, float, float]:
    if len(tr["t"]) == 0:
        return (math.nan, math.nan, 0.0)
    x = float(np.interp(t, tr["t"], tr["x"]))
    y = float(np.interp(t, tr["t"], tr["y"]))
    th = float(np.interp(t, tr["t"], tr["theta_u"]))
    return (x, y, th)


def _collision_points(events, tr: dict) -> np.ndarray:
    """``(C, 3)`` rows ``(t, x, y)`` of collision events (event x/y, else the pose)."""
    rows = []
    for t, kind, data in events:
        if kind != "collision":
            continue
        x, y = data.get("x"), data.get("y")
        if not (isinstance(x, Real) and isinstance(y, Real)):
            x, y, _ = _interp_pose(tr, t)
        if math.isfinite(x) and math.isfinite(y):
            rows.append((t, float(x), float(y)))
    return np.asarray(rows, dtype=np.float64).reshape(-1, 3)


def _fmt(v, unit: str = "", digits: int = 3) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, Integral):
        return f"{int(v)}{unit}"
    if isinstance(v, Real):
        x = float(v)
        if not math.isfinite(x):
            return f"{x}"
        return f"{x:.{digits}g}{unit}"
    return str(v)


def _metrics_text(result) -> str:
    m = getattr(result, "metrics", None) or {}
    rows = [("status", str(getattr(result, "status", "-"))),
            ("time", _fmt(m.get("time"), " s", 4)),
            ("distance", _fmt(m.get("distance"), " m", 4)),
            ("replans", _fmt(m.get("replans"))),
            ("min clearance", _fmt(m.get("min_clearance"), " m")),
            ("cross-track max", _fmt(m.get("cross_track_max"), " m"))]
    if m.get("collisions"):
        rows.append(("collisions", _fmt(m.get("collisions"))))
    w = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{w}}  {v}" for k, v in rows)


_STATUS_COLOUR = {"reached": "#2ca02c", "collision": "#d62728", "timeout": "#e67e22",
                  "no_path": "#8e44ad"}


# ============================================================================ summary
def _summary_layout(width_m: float, height_m: float):
    ratio = height_m / width_m if width_m > 0 and height_m > 0 else 1.0
    ratio = float(np.clip(ratio, 1 / 3, 3.0))
    aw = 5.6 if ratio <= 1.0 else max(5.6 / ratio, 2.8)
    ah = max(aw * ratio, 3.6)  # the side column needs some height
    aw = ah / ratio if aw * ratio < ah else aw
    left, bottom, top, right = 0.8, 0.62, 0.5, 0.15
    gap_cb, cb_w, gap_side, side_w = 0.15, 0.14, 0.75, 2.35
    fw = left + aw + gap_cb + cb_w + gap_side + side_w + right
    fh = bottom + ah + top
    fig = Figure(figsize=(fw, fh), dpi=st.DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((left / fw, bottom / fh, aw / fw, ah / fh))
    cax = fig.add_axes(((left + aw + gap_cb) / fw, bottom / fh, cb_w / fw, ah / fh))
    side = fig.add_axes(((left + aw + gap_cb + cb_w + gap_side) / fw, bottom / fh,
                         side_w / fw, ah / fh))
    side.set_axis_off()
    return fig, ax, cax, side


def _interval(ob) -> str:
    a, v = getattr(ob, "appear_at", None), getattr(ob, "vanish_at", None)
    return f"[{'-inf' if a is None else f'{a:g}'}, {'inf' if v is None else f'{v:g}'}) s"


def _label_at(ax, ob, text: str, colour: str) -> None:
    b = getattr(ob, "bounds", None)
    if b is None:
        return
    x0, y0, x1, y1 = b
    t = ax.text(0.5 * (x0 + x1), y1, text, ha="center", va="bottom", fontsize=st.FONT_SMALL - 1,
                color=colour, zorder=9, clip_on=True,
                bbox=dict(boxstyle="round,pad=0.15", facecolor="white", edgecolor="none",
                          alpha=0.75))
    t.set_gid("obstacle_label")


def simulation_figure(result, title: str | None = None) -> Figure:
    """Summary of a simulation run: map, planned curves, driven trace, detections, metrics.

    Obstacles known from the start are filled; hidden ones are hatched (labelled with the
    time they were seen, if they were); timed ones are drawn dashed and translucent,
    labelled with their ``[appear_at, vanish_at)`` interval.  The first planned curve is
    solid, every replan dashed and labelled with its time; the driven trace is coloured by
    speed (colour bar), with detection points (x), replan points (*), collisions (red X),
    start / goal / waypoints and the robot footprint and heading at the end.  A box beside
    the map lists status, time, distance, replans, min clearance and cross-track max.
    """
    tr = _traj(result)
    plans = _plans(result)
    det = _detections(result)
    events = _events(result)
    world = _World(result)
    xy = np.column_stack([tr["x"], tr["y"]])
    limits = world.bounds([xy] + [c for _, c in plans])
    fig, ax, cax, side = _summary_layout(limits[1] - limits[0], limits[3] - limits[2])
    _draw_context(ax, world)
    known = _known_since(world.obstacles, det, events)
    handles: list = []
    kinds = set()

    # obstacles
    for i, ob in enumerate(world.obstacles):
        hidden = bool(getattr(ob, "hidden", False))
        timed = _is_timed(ob)
        seen = known.get(i)
        arts = st.draw_obstacles(ax, [ob])
        for a in arts:
            if hidden and (seen is None or seen > -math.inf):
                a.set_facecolor(st.C_HIDDEN if seen is None else st.C_OBST)
                a.set_hatch("///")
                a.set_linestyle(":")
                a.set_alpha(0.8)
                a.set_gid("obstacle_hidden")
                kinds.add("hidden")
            if timed:
                a.set_linestyle("--")
                a.set_linewidth(1.4)
                a.set_alpha(0.45)
                if not hidden:
                    a.set_gid("obstacle_timed")
                kinds.add("timed")
            if not hidden and not timed:
                kinds.add("obstacle")
        notes = []
        if timed:
            notes.append(_interval(ob))
        if hidden:
            notes.append("never seen" if seen is None else f"seen {seen:.3g} s")
        if notes:
            _label_at(ax, ob, ", ".join(notes), st.C_OBST_EDGE)
    if world.occupancy is not None:
        kinds.add("obstacle")
    if "obstacle" in kinds:
        handles.append(Patch(facecolor=st.C_OBST, edgecolor=st.C_OBST_EDGE, label="obstacle"))
    if "hidden" in kinds:
        handles.append(Patch(facecolor=st.C_HIDDEN, edgecolor=st.C_OBST_EDGE, hatch="///",
                             ls=":", label="hidden (until seen)"))
    if "timed" in kinds:
        handles.append(Patch(facecolor=to_rgba(st.C_OBST, 0.45), edgecolor=st.C_OBST_EDGE,
                             ls="--", label="timed [appear, vanish)"))

    # planned curves
    alt = ["#4fa3e0", "#9467bd", "#e377c2", "#17becf", "#8c564b", "#bcbd22"]
    replan_times = [t for t, kind, _ in events if kind == "replan"]
    for k, (t, c) in enumerate(plans):
        first = k == 0
        colour = st.C_CURVE if first else alt[(k - 1) % len(alt)]
        # later plans are replans (an obstacle blocked the way) or the next mission leg
        is_replan = any(abs(t - rt) <= 1e-6 for rt in replan_times)
        label = f"replan at {t:.3g} s" if is_replan else f"plan at {t:.3g} s"
        # thin, above the (thicker) driven trace so both stay visible
        (ln,) = ax.plot(c[:, 0], c[:, 1], ls="-" if first else (0, (4, 2.5)), color=colour,
                        lw=1.3, alpha=0.95, zorder=5.5, label=label,
                        solid_capstyle="round", dash_capstyle="round")
        ln.set_gid("plan_curve")
        if len(plans) <= 8 or first:
            handles.append(ln)

    # driven trace coloured by speed
    v = tr["v"]
    vmin = min(0.0, float(v.min())) if len(v) else 0.0
    vmax = max(float(v.max()) if len(v) else 0.0, vmin + 1e-9)
    norm = Normalize(vmin, vmax)
    cmap = colormaps[SPEED_CMAP]
    if len(xy):
        (under,) = ax.plot(tr["x"], tr["y"], "-", color="#1b1b1b", lw=5.4, alpha=0.45,
                           zorder=5, solid_capstyle="round", solid_joinstyle="round",
                           label="driven (colour = speed)")
        under.set_gid("trace")
        handles.append(under)
    if len(xy) >= 2:
        step = max(1, int(math.ceil((len(xy) - 1) / _MAX_TRACE_SEGMENTS)))
        idx = np.arange(0, len(xy), step)
        if idx[-1] != len(xy) - 1:
            idx = np.append(idx, len(xy) - 1)
        p = xy[idx]
        segs = np.stack([p[:-1], p[1:]], axis=1)
        speed = 0.5 * (v[idx][:-1] + v[idx][1:])
        lc = LineCollection(segs, cmap=cmap, norm=norm, linewidths=4.0, zorder=5.1,
                            capstyle="round", joinstyle="round")
        lc.set_array(speed)
        lc.set_gid("trace_speed")
        ax.add_collection(lc)
    sm = fig.colorbar(ScalarMappable(norm, cmap), cax=cax)
    sm.set_label("speed [m/s]", fontsize=st.FONT_SMALL)
    sm.ax.tick_params(labelsize=st.FONT_SMALL)
    cax.set_gid("speed_colorbar")

    # detections, replans, collisions
    if len(det):
        for t, _, dx, dy in det:
            rx, ry, _ = _interp_pose(tr, t)
            if math.isfinite(rx):
                ax.plot([rx, dx], [ry, dy], ":", color=C_DETECT, lw=0.9, alpha=0.7, zorder=6)
        (dm,) = ax.plot(det[:, 2], det[:, 3], "x", color=C_DETECT, ms=8, mew=2.2, ls="none",
                        zorder=7.5, label=f"detection ({len(det)})")
        dm.set_gid("detections")
        handles.append(dm)
    rep_t = replan_times
    if rep_t and len(xy):
        rp = np.array([_interp_pose(tr, t)[:2] for t in rep_t])
        (rm,) = ax.plot(rp[:, 0], rp[:, 1], "*", color=C_REPLAN, mec="#7a3d00", mew=0.8,
                        ms=14, ls="none", zorder=7.6, label=f"replan ({len(rp)})")
        rm.set_gid("replans")
        handles.append(rm)
    cp = _collision_points(events, tr)
    if len(cp):
        (cm,) = ax.plot(cp[:, 1], cp[:, 2], "X", color="#d62728", mec="white", ms=13,
                        ls="none", zorder=9.5, label="collision")
        cm.set_gid("collisions")
        handles.append(cm)

    # route and the robot at the end
    _draw_route(ax, world)
    if len(xy):
        x, y, th = tr["x"][-1], tr["y"][-1], tr["theta"][-1]
        r = max(world.radius, 0.02 * max(limits[1] - limits[0], limits[3] - limits[2]))
        body = Circle((x, y), r, facecolor=to_rgba(C_ROBOT, 0.35), edgecolor=C_ROBOT, lw=1.6,
                      zorder=8.5, label="robot at end")
        body.set_gid("robot")
        ax.add_patch(body)
        handles.append(body)
        if world.margin > 0 and world.radius > 0:
            cl = Circle((x, y), world.radius + world.margin, facecolor="none",
                        edgecolor=C_ROBOT, lw=0.9, ls="--", zorder=8.4)
            cl.set_gid("robot_clearance")
            ax.add_patch(cl)
        (hd,) = ax.plot([x, x + 1.5 * r * math.cos(th)], [y, y + 1.5 * r * math.sin(th)],
                        "-", color="#0d4d45", lw=2.0, zorder=8.6, solid_capstyle="round")
        hd.set_gid("robot_heading")
    handles += [Line2D([], [], marker="o", color=st.C_START, ls="none", ms=8, label="start"),
                Line2D([], [], marker="s", color=st.C_GOAL, ls="none", ms=8, label="goal")]

    _finish_axes(ax, limits)
    ax.set_xlabel("x [m]", fontsize=st.FONT)
    ax.set_ylabel("y [m]", fontsize=st.FONT)
    status = str(getattr(result, "status", "?"))
    if title is None:
        title = f"Simulation{f' - {world.name}' if world.name else ''}: {status}"
    ax.set_title(title, fontsize=st.FONT_TITLE)
    side.legend(handles=handles, fontsize=st.FONT_SMALL, frameon=False, loc="upper left",
                borderaxespad=0.0)
    box = side.text(0.0, 0.0, _metrics_text(result), transform=side.transAxes, ha="left",
                    va="bottom", fontsize=st.FONT_SMALL, family="monospace",
                    bbox=dict(boxstyle="round,pad=0.5", facecolor="#f6f7f9",
                              edgecolor=_STATUS_COLOUR.get(status, "#c4cad1"), lw=1.4))
    box.set_gid("metrics")
    return fig


# ============================================================================ animation
def animation_frame_times(duration: float, fps: float = 20, speedup: float = 1.0,
                          max_frames: int = MAX_FRAMES) -> np.ndarray:
    """Simulation times (s, from 0) of the animation frames.

    One frame every ``speedup / fps`` simulated seconds, from 0 up to and including
    ``duration`` (the last frame is clamped to ``duration``), i.e.
    ``ceil(duration * fps / speedup) + 1`` frames; more than ``max_frames`` become
    ``max_frames`` evenly spaced instants over ``[0, duration]``.
    """
    fps, speedup = _positive(fps, "fps"), _positive(speedup, "speedup")
    if not isinstance(max_frames, Integral) or isinstance(max_frames, bool) or max_frames < 1:
        raise InputError(f"max_frames: expected an integer >= 1, found {max_frames!r}")
    duration = float(duration)
    if not math.isfinite(duration) or duration <= 0:
        return np.zeros(1)
    step = speedup / fps
    n = int(math.ceil(duration / step - 1e-9)) + 1
    if n > max_frames:
        return np.linspace(0.0, duration, int(max_frames)) if max_frames > 1 else np.zeros(1)
    return np.minimum(np.arange(n) * step, duration)


def _positive(v, name: str) -> float:
    if isinstance(v, bool) or not isinstance(v, Real) or not math.isfinite(float(v)) or v <= 0:
        raise InputError(f"{name}: expected a finite number > 0, found {v!r}")
    return float(v)


# ---------------------------------------------------------------------------- writers
class _PillowGif:
    """GIF via Pillow: frames quantised to ONE palette (no flicker, small deltas)."""

    needs_palette = True

    def __init__(self, fps: float):
        self.duration = max(10, int(round(1000.0 / fps)))  # ms; GIF stores centiseconds
        self.frames: list = []
        self.palette = None

    def set_palette(self, samples: list[np.ndarray]) -> None:
        from PIL import Image

        mosaic = Image.fromarray(np.concatenate(samples, axis=0))
        self.palette = mosaic.quantize(colors=256, method=Image.Quantize.MEDIANCUT)

    def append(self, rgb: np.ndarray) -> None:
        from PIL import Image

        im = Image.fromarray(rgb)
        if self.palette is None:
            self.set_palette([rgb])
        self.frames.append(im.quantize(palette=self.palette, dither=Image.Dither.NONE))

    def finish(self, fh) -> None:
        first, rest = self.frames[0], self.frames[1:]
        first.save(fh, format="GIF", save_all=True, append_images=rest,
                   duration=self.duration, loop=0, optimize=False, disposal=1)

    def abort(self) -> None:
        self.frames.clear()


class _FfmpegMp4:
    """H.264 MP4 (yuv420p) via imageio-ffmpeg's bundled ffmpeg, streamed frame by frame."""

    needs_palette = False

    def __init__(self, fps: float):
        self.fps = fps
        self.gen = None

    def open(self, path: str, size: tuple[int, int]) -> None:
        try:
            import imageio_ffmpeg

            imageio_ffmpeg.get_ffmpeg_exe()
        except (ImportError, RuntimeError) as exc:
            raise InputError(f"{path}: writing .mp4 needs the imageio-ffmpeg package and its "
                             f"ffmpeg binary (pip install imageio-ffmpeg); found: {exc}") from None
        self.gen = imageio_ffmpeg.write_frames(
            path, size, fps=self.fps, codec="libx264", pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p", quality=8, macro_block_size=16, ffmpeg_log_level="error",
            output_params=["-f", "mp4", "-movflags", "+faststart"])
        self.gen.send(None)

    def append(self, rgb: np.ndarray) -> None:
        self.gen.send(np.ascontiguousarray(rgb))

    def finish(self, fh) -> None:
        self.gen.close()
        self.gen = None

    def abort(self) -> None:
        if self.gen is not None:
            try:
                self.gen.close()
            except Exception:  # noqa: BLE001 - the original error matters, not this one
                pass
            self.gen = None


#: file suffix -> writer class (``needs_palette``, ``append(rgb)``, ``finish``, ``abort``)
ANIMATION_WRITERS: dict[str, type] = {".gif": _PillowGif, ".mp4": _FfmpegMp4}


# ---------------------------------------------------------------------------- progress
class _Progress:
    def __init__(self, progress, total: int):
        self.callable = progress if callable(progress) else None
        self.total = total
        self.rich = None
        if progress is None and sys.stderr is not None and sys.stderr.isatty():
            try:
                from rich.console import Console
                from rich.progress import (
                    BarColumn,
                    MofNCompleteColumn,
                    Progress,
                    TextColumn,
                    TimeRemainingColumn,
                )
            except ImportError:  # pragma: no cover - rich is a dependency
                return
            self.rich = Progress(TextColumn("animation"), BarColumn(), MofNCompleteColumn(),
                                 TimeRemainingColumn(), console=Console(file=sys.stderr),
                                 transient=True)
            self.rich.start()
            self.task = self.rich.add_task("animation", total=total)

    def __call__(self, done: int) -> None:
        if self.callable is not None:
            self.callable(done, self.total)
        elif self.rich is not None:
            self.rich.update(self.task, completed=done)

    def close(self) -> None:
        if self.rich is not None:
            self.rich.stop()
            self.rich = None


# ---------------------------------------------------------------------------- the scene
def _even_figure(width_m: float, height_m: float, dpi: int):
    """Figure (pixel size a multiple of 16 each way) with a map axes and a header strip."""
    ratio = height_m / width_m if width_m > 0 and height_m > 0 else 1.0
    ratio = float(np.clip(ratio, 1 / 3, 3.0))
    aw = 5.6 if ratio <= 1.0 else max(5.6 / ratio, 2.6)
    ah = aw * ratio
    left, right, bottom, top = 0.6, 0.2, 0.85, 0.6
    w_px = 16 * int(math.ceil((left + aw + right) * dpi / 16))
    h_px = 16 * int(math.ceil((bottom + ah + top) * dpi / 16))
    fw, fh = (w_px + 0.25) / dpi, (h_px + 0.25) / dpi  # int() of the float size = w_px
    fig = Figure(figsize=(fw, fh), dpi=dpi, facecolor="white")
    FigureCanvasAgg(fig)
    ax = fig.add_axes((left / fw, bottom / fh, aw / fw, ah / fh))
    return fig, ax, (w_px, h_px)


_KNOWN = dict(facecolor=to_rgba(st.C_OBST, 0.9), edgecolor=st.C_OBST_EDGE, hatch=None, ls="-",
              lw=1.0)
_UNKNOWN = dict(facecolor=to_rgba(st.C_HIDDEN, 0.55), edgecolor=to_rgba(st.C_OBST_EDGE, 0.8),
                hatch="///", ls=":", lw=1.0)
_GHOST = dict(facecolor=(1, 1, 1, 0), edgecolor=to_rgba(st.C_OBST_EDGE, 0.7), hatch=None,
              ls="--", lw=1.0)


class _Scene:
    """One figure whose artists are updated in place; ``render(t)`` depends on ``t`` only."""

    def __init__(self, result, dpi: int, title: str | None):
        self.tr = _traj(result)
        self.plans = _plans(result)
        self.det = _detections(result)
        events = _events(result)
        self.world = w = _World(result)
        self.known = _known_since(w.obstacles, self.det, events)
        self.replan_t = np.array(sorted(t for t, k, _ in events if k == "replan"))
        self.status = str(getattr(result, "status", "?"))
        self.t0 = float(self.tr["t"][0]) if len(self.tr["t"]) else 0.0
        self.t1 = float(self.tr["t"][-1]) if len(self.tr["t"]) else 0.0
        xy = np.column_stack([self.tr["x"], self.tr["y"]])
        limits = w.bounds([xy] + [c for _, c in self.plans])
        fig, ax, self.size = _even_figure(limits[1] - limits[0], limits[3] - limits[2], dpi)
        self.fig, self.ax = fig, ax
        _draw_context(ax, w, lattice_nodes=False)

        self.obstacle_artists = []
        for ob in w.obstacles:
            arts = [a for a in st.draw_obstacles(ax, [ob]) if hasattr(a, "set_facecolor")]
            self.obstacle_artists.append(arts)
        self._ob_state: list = ["unset"] * len(w.obstacles)

        (self.old_plans,) = ax.plot([], [], "--", color="#8d99a6", lw=1.2, alpha=0.8,
                                    zorder=3.5)
        self.old_plans.set_gid("old_plans")
        (self.plan_line,) = ax.plot([], [], "-", color=st.C_CURVE, lw=2.0, alpha=0.9,
                                    zorder=4, solid_capstyle="round")
        self.plan_line.set_gid("current_plan")
        (self.trace,) = ax.plot([], [], "-", color=C_TRACE, lw=2.4, zorder=5,
                                solid_capstyle="round", solid_joinstyle="round")
        self.trace.set_gid("trace")
        (self.det_marks,) = ax.plot([], [], "x", color=C_DETECT, ms=8, mew=2.2, ls="none",
                                    zorder=7.5)
        self.det_marks.set_gid("detections")
        self.collisions = _collision_points(events, self.tr)
        (self.col_marks,) = ax.plot([], [], "X", color="#d62728", mec="white", ms=12,
                                    ls="none", zorder=9.5)
        self.col_marks.set_gid("collisions")
        _draw_route(ax, w)

        span = max(limits[1] - limits[0], limits[3] - limits[2])
        self.r = r = w.radius if w.radius > 0 else 0.015 * span
        self.cone = None
        if w.cam_range > 0 and w.fov_deg > 0:
            # under the obstacles (they stay crisp), above the lattice and occupancy map
            self.cone = Wedge((0, 0), w.cam_range, 0, w.fov_deg, facecolor=to_rgba(C_CAMERA,
                              0.3), edgecolor=to_rgba("#b08900", 0.7), lw=0.8, zorder=1.5)
            self.cone.set_gid("camera")
            ax.add_patch(self.cone)
        self.clear = None
        if w.margin > 0 and w.radius > 0:
            self.clear = Circle((0, 0), w.radius + w.margin, facecolor="none",
                                edgecolor=C_ROBOT, lw=0.8, ls="--", zorder=8.4)
            self.clear.set_gid("robot_clearance")
            ax.add_patch(self.clear)
        self.body = Circle((0, 0), r, facecolor=to_rgba(C_ROBOT, 0.55), edgecolor="#0d4d45",
                           lw=1.4, zorder=8.5)
        self.body.set_gid("robot")
        ax.add_patch(self.body)
        # arrow template (robot frame, unit radius): shaft to 1.55 r, head to 1.9 r
        self._arrow = np.array([[0.0, -0.12], [1.45, -0.12], [1.45, -0.38], [1.95, 0.0],
                                [1.45, 0.38], [1.45, 0.12], [0.0, 0.12]]) * r
        self.heading = PolygonPatch(self._arrow, closed=True, facecolor="#0d4d45",
                                    edgecolor="white", lw=0.6, zorder=8.6)
        self.heading.set_gid("robot_heading")
        ax.add_patch(self.heading)

        _finish_axes(ax, limits)
        ax.set_xlabel("x [m]", fontsize=st.FONT_SMALL)
        ax.set_ylabel("y [m]", fontsize=st.FONT_SMALL)
        if title is None:
            title = f"Simulation{f' - {w.name}' if w.name else ''}"
        ax.set_title(title, fontsize=st.FONT, loc="left", pad=17)
        self.clock = ax.annotate("", (0.0, 1.0), xycoords="axes fraction", xytext=(0, 4),
                                 textcoords="offset points", ha="left", va="bottom",
                                 fontsize=st.FONT_SMALL, family="monospace",
                                 annotation_clip=False)
        self.clock.set_gid("clock")
        handles = [Patch(facecolor=st.C_OBST, edgecolor=st.C_OBST_EDGE, label="known"),
                   Patch(**{**_UNKNOWN, "label": "unknown"}),
                   Line2D([], [], color=st.C_CURVE, lw=2, label="plan"),
                   Line2D([], [], color=C_TRACE, lw=2.4, label="driven")]
        if self.cone is not None:
            handles.append(Patch(facecolor=to_rgba(C_CAMERA, 0.4), edgecolor="#b08900",
                                 label="camera"))
        if len(self.det):
            handles.append(Line2D([], [], marker="x", color=C_DETECT, mew=2, ls="none",
                                  label="detected"))
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False,
                   fontsize=st.FONT_SMALL - 0.5, handlelength=1.6, columnspacing=1.0,
                   bbox_to_anchor=(0.5, 0.0))
        self._plan_shown = None
        self._digits = 2
        # blitting: the lattice, occupancy map, axes, title and legend are drawn once
        # into a cached background; every other artist of the map is redrawn per frame
        static = {"grid_lines", "grid_nodes", "occupancy"}
        self.dynamic = sorted(
            (a for a in (*ax.patches, *ax.lines, *ax.texts, *ax.collections)
             if a.get_gid() not in static),
            key=lambda a: a.get_zorder())
        for a in self.dynamic:
            a.set_animated(True)
        fig.canvas.draw()
        self.background = fig.canvas.copy_from_bbox(fig.bbox)

    def _obstacle_style(self, i: int, ob, t: float):
        if not _active(ob, t):
            v = getattr(ob, "vanish_at", None)
            if v is not None and v <= t < v + _FLASH:
                return ("ghost", False)
            return None
        a = getattr(ob, "appear_at", None)
        flash = a is not None and a <= t < a + _FLASH
        known = self.known.get(i, math.inf) <= t
        return ("known" if known else "unknown", flash)

    def render(self, t_rel: float) -> np.ndarray:
        """RGB uint8 ``(H, W, 3)`` of the scene at simulated time ``t0 + t_rel``."""
        t = self.t0 + t_rel
        for i, ob in enumerate(self.world.obstacles):
            state = self._obstacle_style(i, ob, t)
            if state == self._ob_state[i]:
                continue
            self._ob_state[i] = state
            for a in self.obstacle_artists[i]:
                if state is None:
                    a.set_visible(False)
                    continue
                a.set_visible(True)
                style = {"known": _KNOWN, "unknown": _UNKNOWN, "ghost": _GHOST}[state[0]]
                a.set_alpha(None)
                a.set_facecolor(style["facecolor"])
                a.set_edgecolor(C_FLASH if state[1] else style["edgecolor"])
                a.set_hatch(style["hatch"])
                a.set_linestyle(style["ls"])
                a.set_linewidth(2.6 if state[1] else style["lw"])

        k = int(np.searchsorted([p[0] for p in self.plans], t, side="right")) - 1
        if k != self._plan_shown:
            self._plan_shown = k
            if k >= 0:
                self.plan_line.set_data(self.plans[k][1][:, 0], self.plans[k][1][:, 1])
                old = [np.vstack([c, [[np.nan, np.nan]]]) for _, c in self.plans[:k]]
                old = np.vstack(old) if old else np.zeros((0, 2))
                self.old_plans.set_data(old[:, 0], old[:, 1])
            else:
                self.plan_line.set_data([], [])
                self.old_plans.set_data([], [])

        tr = self.tr
        n = int(np.searchsorted(tr["t"], t, side="right"))
        x, y, th = _interp_pose(tr, t)
        if not math.isfinite(x):
            x, y = self.world.route[0] if self.world.route else (0.0, 0.0)
        self.trace.set_data(np.append(tr["x"][:n], x), np.append(tr["y"][:n], y))
        d = self.det[self.det[:, 0] <= t] if len(self.det) else self.det
        self.det_marks.set_data(d[:, 2], d[:, 3])
        hit = self.collisions[self.collisions[:, 0] <= t]
        self.col_marks.set_data(hit[:, 1], hit[:, 2])
        self.body.set_center((x, y))
        if self.clear is not None:
            self.clear.set_center((x, y))
        c, s = math.cos(th), math.sin(th)
        rot = np.array([[c, s], [-s, c]])
        self.heading.set_xy(self._arrow @ rot + (x, y))
        if self.cone is not None:
            self.cone.set_center((x, y))
            half = 0.5 * self.world.fov_deg
            self.cone.set_theta1(math.degrees(th) - half)
            self.cone.set_theta2(math.degrees(th) + half)
        v = float(np.interp(t, tr["t"], tr["v"])) if len(tr["t"]) else 0.0
        reps = int(np.count_nonzero(self.replan_t <= t))
        end = f"  {self.status}" if t >= self.t1 - 1e-12 else ""
        self.clock.set_text(f"t = {t - self.t0:.{self._digits}f} s   v = {v:4.2f} m/s   "
                            f"replans {reps}{end}")
        canvas = self.fig.canvas
        canvas.restore_region(self.background)
        for a in self.dynamic:
            if a.get_visible():
                self.fig.draw_artist(a)
        buf = np.asarray(canvas.buffer_rgba())
        rgb = np.array(buf[..., :3])  # copy: the canvas buffer is reused
        return _fit(rgb, self.size)


def _fit(rgb: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Crop / pad (white) to exactly ``size = (W, H)`` pixels."""
    w, h = size
    if rgb.shape[0] == h and rgb.shape[1] == w:
        return rgb
    out = np.full((h, w, 3), 255, np.uint8)
    hh, ww = min(h, rgb.shape[0]), min(w, rgb.shape[1])
    out[:hh, :ww] = rgb[:hh, :ww]
    return out


def write_animation(result, path, fps: float = 20, speedup: float = 1.0, dpi: int = 100,
                    progress: Callable[[int, int], object] | None = None, *,
                    max_frames: int = MAX_FRAMES, title: str | None = None) -> Path:
    """Render the run as an animation and write it to ``path`` (``.gif`` or ``.mp4``).

    Frames are sampled every ``speedup / fps`` simulated seconds (see
    :func:`animation_frame_times`; at most ``max_frames``, default :data:`MAX_FRAMES`,
    beyond which the run plays faster) and played at ``fps``.  Each frame shows the
    obstacles active at that time (known ones filled, unknown/hidden ones hatched, an
    appearing one outlined in orange and a vanished one ghosted for 0.6 s), the current
    planned curve (earlier ones dashed grey), the trace driven so far, detections, the
    robot footprint with its heading arrow and the camera's field-of-view wedge.  The
    writer comes from :data:`ANIMATION_WRITERS` by suffix (unknown suffix:
    :class:`InputError`).  The file is written to a temporary file in the same directory
    and moved into place with :func:`os.replace`; on any error nothing is left behind and
    an existing file is untouched (a missing directory raises :class:`InputError` before
    any rendering, as :func:`prfplan.io.atomic_writer` does).  ``progress(done, total)`` is
    called after each frame; ``None`` shows a rich progress bar when stderr is a terminal,
    ``False`` shows nothing.  ``dpi`` sets pixels per inch (100: about 640 px wide; frame
    sizes are rounded up to multiples of 16 px).  MP4 frames are streamed to ffmpeg; GIF
    frames are kept in memory until the end (one byte per pixel: about 0.35 MB per
    640 px frame, so ~200 MB at the :data:`MAX_FRAMES` cap).  Returns the path written.
    """
    target = Path(os.fspath(path))
    suffix = target.suffix.lower()
    writer_cls = ANIMATION_WRITERS.get(suffix)
    if writer_cls is None:
        raise InputError(f"{target}: expected an animation file ending in "
                         f"{' or '.join(sorted(ANIMATION_WRITERS))}, found suffix "
                         f"{target.suffix or '(none)'!r}")
    fps = _positive(fps, "fps")
    speedup = _positive(speedup, "speedup")
    if isinstance(dpi, bool) or not isinstance(dpi, Integral) or not 10 <= dpi <= 1000:
        raise InputError(f"dpi: expected an integer in 10..1000, found {dpi!r}")
    if progress is not None and progress is not False and not callable(progress):
        raise InputError(f"progress: expected a callable(done, total), None or False, "
                         f"found {progress!r}")
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():  # same rule and message as prfplan.io.atomic_writer
        raise InputError(f"{target}: expected an existing directory {directory}, found none")
    scene = _Scene(result, int(dpi), title)
    times = animation_frame_times(scene.t1 - scene.t0, fps, speedup, max_frames)
    step = float(times[1] - times[0]) if len(times) > 1 else 1.0
    # clock decimals: enough that consecutive frames never show the same time
    scene._digits = max(1, min(4, int(math.ceil(-math.log10(step / 2.0)))))

    # not prfplan.io.atomic_writer: ffmpeg writes (and seeks in) a file given by path
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f".tmp{suffix}",
                               dir=directory)
    writer = writer_cls(fps)
    bar = None
    try:
        if writer.needs_palette:
            with os.fdopen(fd, "wb") as fh:
                pick = sorted({0, len(times) // 2, len(times) - 1})
                writer.set_palette([scene.render(times[i]) for i in pick])
                bar = _Progress(progress, len(times))
                for k, t in enumerate(times, 1):
                    writer.append(scene.render(t))
                    bar(k)
                writer.finish(fh)
                fh.flush()
                os.fsync(fh.fileno())
        else:
            os.close(fd)
            writer.open(tmp, scene.size)
            bar = _Progress(progress, len(times))
            for k, t in enumerate(times, 1):
                writer.append(scene.render(t))
                bar(k)
            writer.finish(None)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, target)
    except BaseException:
        writer.abort()
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    finally:
        if bar is not None:
            bar.close()
    return target
