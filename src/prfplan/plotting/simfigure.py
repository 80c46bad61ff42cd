"""The summary figure of a simulation run (:func:`simulation_figure`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize, to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch
from matplotlib.patches import Polygon as PolygonPatch

from prfplan.plotting import style as st
from prfplan.plotting.simbase import (
    C_DETECT,
    C_LIDAR,
    C_REPLAN,
    C_ROBOT,
    FLEET_COLOURS,
    MAX_TRACE_SEGMENTS,
    SPEED_CMAP,
    STATUS_COLOUR,
    LidarView,
    SimWorld,
    collision_points,
    draw_context,
    draw_route,
    finish_axes,
    interp_pose,
    is_timed,
    known_since,
    metrics_text,
    motion_offset,
    read_detections,
    read_events,
    read_plans,
    read_trajectory,
    split_fleet,
)

__all__ = ["simulation_figure"]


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


def simulation_figure(result: Any, title: str | None = None) -> Figure:
    """Summary of a simulation run: map, planned curves, driven trace, detections, metrics.

    Obstacles known from the start are filled; hidden ones are hatched (labelled with the
    time they were seen, if they were); timed ones are drawn dashed and translucent,
    labelled with their ``[appear_at, vanish_at)`` interval.  The first planned curve is
    solid, every replan dashed and labelled with its time; the driven trace is coloured by
    speed (colour bar), with detection points (x), replan points (*), collisions (red X),
    start / goal / waypoints and the robot footprint and heading at the end.  A box beside
    the map lists status, time, distance, replans, min clearance and cross-track max.
    """
    whole = result
    result, others = split_fleet(result)
    tr = read_trajectory(result)
    plans = read_plans(result)
    det = read_detections(result)
    events = read_events(result)
    world = SimWorld(result)
    xy = np.column_stack([tr["x"], tr["y"]])
    other_tr = [(name, read_trajectory(r), SimWorld(r)) for name, r in others]
    extra = [np.column_stack([o["x"], o["y"]]) for _, o, _ in other_tr]
    limits = world.bounds([xy] + extra + [c for _, c in plans])
    fig, ax, cax, side = _summary_layout(limits[1] - limits[0], limits[3] - limits[2])
    draw_context(ax, world)
    known = known_since(world.obstacles, det, events)
    replan_times = [t for t, kind, _ in events if kind == "replan"]
    handles: list[Any] = []
    handles += _draw_obstacles(ax, world, known, events)
    t_end = max([float(tr["t"][-1]) if len(tr["t"]) else 0.0]
                + [float(o["t"][-1]) for _, o, _ in other_tr if len(o["t"])])
    handles += _draw_motions(ax, world, t_end)
    handles += _draw_plans(ax, plans, replan_times)
    handles += _draw_trace(ax, fig, cax, tr, xy)
    who = f" {_primary_name(whole)}" if others else ""
    handles += _draw_markers(ax, tr, det, replan_times, collision_points(events, tr), who)
    draw_route(ax, world)
    handles += _draw_lidar_at_end(ax, result, tr)
    handles += _draw_robot_at_end(ax, world, tr, limits, who)
    handles += _draw_other_robots(ax, other_tr, [r for _, r in others])
    handles += [Line2D([], [], marker="o", color=st.C_START, ls="none", ms=8, label="start"),
                Line2D([], [], marker="s", color=st.C_GOAL, ls="none", ms=8, label="goal")]

    finish_axes(ax, limits)
    ax.set_xlabel("x [m]", fontsize=st.FONT)
    ax.set_ylabel("y [m]", fontsize=st.FONT)
    status = str(getattr(whole, "status", "?"))
    name = getattr(getattr(whole, "scenario", None), "name", None) or world.name
    if title is None:
        title = f"Simulation{f' - {name}' if name else ''}: {status}"
    ax.set_title(title, fontsize=st.FONT_TITLE)
    side.legend(handles=handles, fontsize=st.FONT_SMALL, frameon=False, loc="upper left",
                borderaxespad=0.0)
    box = side.text(0.0, 0.0, metrics_text(whole), transform=side.transAxes, ha="left",
                    va="bottom", fontsize=st.FONT_SMALL, family="monospace",
                    bbox=dict(boxstyle="round,pad=0.5", facecolor="#f6f7f9",
                              edgecolor=STATUS_COLOUR.get(status, "#c4cad1"), lw=1.4))
    box.set_gid("metrics")
    return fig


def _draw_motions(ax: Axes, world: SimWorld, t_end: float) -> list[Any]:
    """Each moving obstacle's course over the run (dotted, its centre) and its shape where
    it was at the end (outlined)."""
    ts = np.linspace(0.0, max(t_end, 1e-9), 200)
    drawn = False
    for ob in world.obstacles:
        if motion_offset(ob, 0.0) is None:
            continue
        x0, y0, x1, y1 = ob.bounds
        cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        path = np.array([motion_offset(ob, float(t)) for t in ts]) + (cx, cy)
        (line,) = ax.plot(path[:, 0], path[:, 1], ":", color=st.C_OBST_EDGE, lw=1.3,
                          zorder=2.5)
        line.set_gid("obstacle_course")
        end = ob.at(t_end)
        for a in st.draw_obstacles(ax, [end]):
            if hasattr(a, "set_facecolor"):
                a.set_facecolor("none")
                a.set_linestyle("-.")
                a.set_gid("obstacle_at_end")
        drawn = True
    if not drawn:
        return []
    return [Line2D([], [], ls=":", color=st.C_OBST_EDGE, label="moving: course"),
            Patch(facecolor="none", edgecolor=st.C_OBST_EDGE, ls="-.", label="moving: at end")]


def _draw_other_robots(ax: Axes, others: list[tuple[str, dict, SimWorld]],
                       results: Sequence[Any] = ()) -> list[Any]:
    """The other robots of a fleet: their traces, start / goal, replan points (stars in
    their colour, counted in their legend entry) and body at the end."""
    handles: list[Any] = []
    for k, (name, tr, w) in enumerate(others):
        colour = FLEET_COLOURS[k % len(FLEET_COLOURS)]
        if len(tr["t"]) == 0:
            continue
        (line,) = ax.plot(tr["x"], tr["y"], "-", color=colour, lw=2.0, zorder=5)
        line.set_gid(f"trace_{name}")
        if len(w.route) >= 2:
            (s,) = ax.plot(*w.route[0], "o", color=colour, ms=8, zorder=8)
            (g,) = ax.plot(*w.route[-1], "s", color=colour, ms=8, mfc="white", mew=2,
                           zorder=8)
            s.set_gid(f"start_{name}")
            g.set_gid(f"goal_{name}")
        body = Circle((float(tr["x"][-1]), float(tr["y"][-1])), max(w.radius, 0.02),
                      facecolor=to_rgba(colour, 0.5), edgecolor=colour, zorder=8.5)
        body.set_gid(f"robot_{name}")
        ax.add_patch(body)
        label = f"robot {name}"
        if k < len(results):
            times = [t for t, kind, _ in read_events(results[k]) if kind == "replan"]
            if times:
                rp = np.array([interp_pose(tr, t)[:2] for t in times])
                (rm,) = ax.plot(rp[:, 0], rp[:, 1], "*", color=colour, mec="white", mew=0.8,
                                ms=13, ls="none", zorder=7.6)
                rm.set_gid(f"replans_{name}")
            label += f" ({len(times)} replan{'' if len(times) == 1 else 's'})"
        handles.append(Line2D([], [], color=colour, lw=2, marker="*", ms=9, label=label))
    return handles


def _style_obstacle(arts: list[Any], hidden: bool, timed: bool, seen: float | None,
                    kinds: set[str]) -> None:
    """Hidden: hatched (filled once seen); timed: dashed and translucent."""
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


def _world_times(events) -> dict[int, list[str]]:
    """Per obstacle, notes of what happened when: ``appeared 9.99 s (deferred from 5 s)``,
    ``vanished 6 s``."""
    notes: dict[int, list[str]] = {}
    for t, kind, data in events:
        k = data.get("obstacle")
        if not isinstance(k, int) or kind not in ("appeared", "vanished"):
            continue
        text = f"{kind} {t:.3g} s"
        if kind == "appeared" and "scheduled" in data:
            text += f" (deferred from {float(data['scheduled']):.3g} s)"
        notes.setdefault(k, []).append(text)
    return notes


def _draw_obstacles(ax: Axes, world: SimWorld, known: dict[int, float],
                    events: list | None = None) -> list[Any]:
    """The obstacles (styled by what the robot knew when), what happened to them when
    (appeared / vanished / deferred, from ``events``) and their legend handles."""
    kinds: set[str] = set()
    happened = _world_times(events or [])
    for i, ob in enumerate(world.obstacles):
        hidden = bool(getattr(ob, "hidden", False))
        timed = is_timed(ob)
        seen = known.get(i)
        _style_obstacle(st.draw_obstacles(ax, [ob]), hidden, timed, seen, kinds)
        notes = []
        if timed:
            notes.append(_interval(ob))
        if hidden:
            notes.append("never seen" if seen is None else f"seen {seen:.3g} s")
        notes += happened.get(i, [])
        if notes:
            _label_at(ax, ob, ", ".join(notes), st.C_OBST_EDGE)
    if world.occupancy is not None:
        kinds.add("obstacle")
    handles: list[Any] = []
    if "obstacle" in kinds:
        handles.append(Patch(facecolor=st.C_OBST, edgecolor=st.C_OBST_EDGE, label="obstacle"))
    if "hidden" in kinds:
        handles.append(Patch(facecolor=st.C_HIDDEN, edgecolor=st.C_OBST_EDGE, hatch="///",
                             ls=":", label="hidden (until seen)"))
    if "timed" in kinds:
        handles.append(Patch(facecolor=to_rgba(st.C_OBST, 0.45), edgecolor=st.C_OBST_EDGE,
                             ls="--", label="timed [appear, vanish)"))
    return handles


_PLAN_COLOURS = ["#4fa3e0", "#9467bd", "#e377c2", "#17becf", "#8c564b", "#bcbd22"]


def _draw_plans(ax: Axes, plans: list[tuple[float, np.ndarray]],
                replan_times: list[float]) -> list[Any]:
    """The planned curves: the first solid, later ones dashed and labelled."""
    handles: list[Any] = []
    alt = _PLAN_COLOURS
    for k, (t, c) in enumerate(plans):
        first = k == 0
        colour = st.C_CURVE if first else alt[(k - 1) % len(alt)]
        # later plans are replans (an obstacle blocked the way) or the next mission leg
        # (the first plan never is, even when a replan follows at the same instant)
        is_replan = not first and any(abs(t - rt) <= 1e-6 for rt in replan_times)
        label = f"replan at {t:.3g} s" if is_replan else f"plan at {t:.3g} s"
        # thin, above the (thicker) driven trace so both stay visible
        (ln,) = ax.plot(c[:, 0], c[:, 1], ls="-" if first else (0, (4, 2.5)), color=colour,
                        lw=1.3, alpha=0.95, zorder=5.5, label=label,
                        solid_capstyle="round", dash_capstyle="round")
        ln.set_gid("plan_curve")
        if len(plans) <= 8 or first:
            handles.append(ln)
    return handles


def _draw_trace(ax: Axes, fig: Figure, cax: Axes, tr: dict[str, np.ndarray],
                xy: np.ndarray) -> list[Any]:
    """The driven trace coloured by speed, and the colour bar."""
    handles: list[Any] = []
    # speed = |forward velocity| (m/s): the colour range starts at 0, never below it, even
    # when the controller backs up for a moment (v < 0)
    v = np.abs(np.asarray(tr["v"], dtype=float))
    norm = Normalize(0.0, max(float(v.max()) if len(v) else 0.0, 1e-9))
    cmap = colormaps[SPEED_CMAP]
    if len(xy):
        (under,) = ax.plot(tr["x"], tr["y"], "-", color="#1b1b1b", lw=5.4, alpha=0.45,
                           zorder=5, solid_capstyle="round", solid_joinstyle="round",
                           label="driven (colour = speed)")
        under.set_gid("trace")
        handles.append(under)
    if len(xy) >= 2:
        step = max(1, int(math.ceil((len(xy) - 1) / MAX_TRACE_SEGMENTS)))
        idx = np.arange(0, len(xy), step)
        if idx[-1] != len(xy) - 1:
            idx = np.append(idx, len(xy) - 1)
        p = xy[idx]
        segs: Any = np.stack([p[:-1], p[1:]], axis=1)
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
    return handles


def _primary_name(result: Any) -> str:
    """The name of a fleet's first robot (whose plans and markers the picture shows)."""
    return str(next(iter(result.robots)))


def _draw_markers(ax: Axes, tr: dict[str, np.ndarray], det: np.ndarray,
                  replan_times: list[float], cp: np.ndarray, who: str = "") -> list[Any]:
    """Detections (with sight lines), replan points and collisions (``who``: the robot's
    name in a fleet's legend)."""
    handles: list[Any] = []
    if len(det):
        for t, _, dx, dy in det:
            rx, ry, _ = interp_pose(tr, t)
            if math.isfinite(rx):
                ax.plot([rx, dx], [ry, dy], ":", color=C_DETECT, lw=0.9, alpha=0.7, zorder=6)
        (dm,) = ax.plot(det[:, 2], det[:, 3], "x", color=C_DETECT, ms=8, mew=2.2, ls="none",
                        zorder=7.5, label=f"detection{who} ({len(det)})")
        dm.set_gid("detections")
        handles.append(dm)
    if replan_times and len(tr["x"]):
        rp = np.array([interp_pose(tr, t)[:2] for t in replan_times])
        (rm,) = ax.plot(rp[:, 0], rp[:, 1], "*", color=C_REPLAN, mec="#7a3d00", mew=0.8,
                        ms=14, ls="none", zorder=7.6, label=f"replan{who} ({len(rp)})")
        rm.set_gid("replans")
        handles.append(rm)
    if len(cp):
        (cm,) = ax.plot(cp[:, 1], cp[:, 2], "X", color="#d62728", mec="white", ms=13,
                        ls="none", zorder=9.5, label="collision")
        cm.set_gid("collisions")
        handles.append(cm)
    return handles


def _draw_lidar_at_end(ax: Axes, result: Any, tr: dict[str, np.ndarray]) -> list[Any]:
    """The lidar's scan from the last pose (if the robot has one): the area it sees free
    (translucent) and its hit points."""
    lidar = LidarView(result)
    if not lidar.available or not len(tr["x"]):
        return []
    x, y, th, t = (float(tr[k][-1]) for k in ("x", "y", "theta", "t"))
    ends, hit = lidar.scan(x, y, th, t)
    outline = ends if lidar.full_circle else np.vstack([[x, y], ends])
    seen = PolygonPatch(outline, closed=True, facecolor=to_rgba(C_LIDAR, 0.08),
                        edgecolor=to_rgba(C_LIDAR, 0.35), lw=0.6, zorder=1.6)
    seen.set_gid("lidar_seen")
    ax.add_patch(seen)
    (pts,) = ax.plot(ends[hit, 0], ends[hit, 1], ".", color=C_LIDAR, ms=3.0, ls="none",
                     zorder=7.4, label="lidar hits (at end)")
    pts.set_gid("lidar_hits")
    return [pts]


def _draw_robot_at_end(ax: Axes, world: SimWorld, tr: dict[str, np.ndarray],
                       limits: tuple[float, float, float, float], who: str = "") -> list[Any]:
    """The robot's footprint, clearance circle and heading at the end of the trace."""
    if not len(tr["x"]):
        return []
    x, y, th = tr["x"][-1], tr["y"][-1], tr["theta"][-1]
    r = max(world.radius, 0.02 * max(limits[1] - limits[0], limits[3] - limits[2]))
    body = Circle((x, y), r, facecolor=to_rgba(C_ROBOT, 0.35), edgecolor=C_ROBOT, lw=1.6,
                  zorder=8.5, label=f"robot{who} at end")
    body.set_gid("robot")
    ax.add_patch(body)
    if world.margin > 0 and world.radius > 0:
        cl = Circle((x, y), world.radius + world.margin, facecolor="none",
                    edgecolor=C_ROBOT, lw=0.9, ls="--", zorder=8.4)
        cl.set_gid("robot_clearance")
        ax.add_patch(cl)
    (hd,) = ax.plot([x, x + 1.5 * r * math.cos(th)], [y, y + 1.5 * r * math.sin(th)],
                    "-", color="#0d4d45", lw=2.0, zorder=8.6, solid_capstyle="round")
    hd.set_gid("robot_heading")
    return [body]
