"""Headless GIF / MP4 animation of a simulation run (:func:`write_animation`).

:class:`AnimationScene` renders frames with ONE figure whose artists are updated in place
(blitting over a cached background); :func:`write_animation` writes them with the writer
registered for the file suffix in :data:`~prfplan.plotting.writers.ANIMATION_WRITERS`,
atomically (temporary file in the target directory, then :func:`os.replace`).
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Callable
from numbers import Integral
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Wedge
from matplotlib.patches import Polygon as PolygonPatch
from matplotlib.transforms import Affine2D

from prfplan.errors import InputError
from prfplan.plotting import style as st
from prfplan.plotting.simbase import (
    C_CAMERA,
    C_DETECT,
    C_FLASH,
    C_LIDAR,
    C_ROBOT,
    C_TRACE,
    FLASH_SECONDS,
    FLEET_COLOURS,
    LidarView,
    SimWorld,
    collision_points,
    draw_context,
    draw_route,
    finish_axes,
    interp_pose,
    is_active,
    known_since,
    motion_offset,
    positive_number,
    read_detections,
    read_events,
    read_plans,
    read_trajectory,
    split_fleet,
)
from prfplan.plotting.writers import ANIMATION_WRITERS
from prfplan.progress import ProgressBar

__all__ = ["MAX_FRAMES", "AnimationScene", "animation_frame_times", "write_animation"]

#: hard cap on the number of animation frames; a longer run is sampled at ``MAX_FRAMES``
#: evenly spaced instants (playback at ``fps`` then runs faster than ``speedup``)
MAX_FRAMES = 600


def animation_frame_times(duration: float, fps: float = 20, speedup: float = 1.0,
                          max_frames: int = MAX_FRAMES) -> np.ndarray:
    """Simulation times (s, from 0) of the animation frames.

    One frame every ``speedup / fps`` simulated seconds, from 0 up to and including
    ``duration`` (the last frame is clamped to ``duration``), i.e.
    ``ceil(duration * fps / speedup) + 1`` frames; more than ``max_frames`` become
    ``max_frames`` evenly spaced instants over ``[0, duration]``.
    """
    fps, speedup = positive_number(fps, "fps"), positive_number(speedup, "speedup")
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


_KNOWN: dict[str, Any] = dict(facecolor=to_rgba(st.C_OBST, 0.9), edgecolor=st.C_OBST_EDGE,
                              hatch=None, ls="-", lw=1.0)
_UNKNOWN: dict[str, Any] = dict(facecolor=to_rgba(st.C_HIDDEN, 0.55),
                                edgecolor=to_rgba(st.C_OBST_EDGE, 0.8), hatch="///", ls=":",
                                lw=1.0)
_GHOST: dict[str, Any] = dict(facecolor=(1, 1, 1, 0), edgecolor=to_rgba(st.C_OBST_EDGE, 0.7),
                              hatch=None, ls="--", lw=1.0)


class AnimationScene:
    """One figure whose artists are updated in place; ``render(t)`` depends on ``t`` only."""

    def __init__(self, result, dpi: int, title: str | None):
        fleet_status = str(getattr(result, "status", "?"))
        fleet_name = getattr(getattr(result, "scenario", None), "name", None)
        result, others = split_fleet(result)
        self.others = [(name, read_trajectory(r)) for name, r in others]
        self.tr = read_trajectory(result)
        self.plans = read_plans(result)
        self.det = read_detections(result)
        events = read_events(result)
        self.world = w = SimWorld(result)
        self.known = known_since(w.obstacles, self.det, events)
        self.replan_t = np.array(sorted(t for t, k, _ in events if k == "replan"))
        # waypoint counter of missions (legs done / legs)
        self.waypoint_t = np.array(sorted(t for t, k, _ in events if k == "waypoint"))
        self.status = fleet_status
        self.t0 = float(self.tr["t"][0]) if len(self.tr["t"]) else 0.0
        self.t1 = float(self.tr["t"][-1]) if len(self.tr["t"]) else 0.0
        for _, otr in self.others:
            if len(otr["t"]):
                self.t1 = max(self.t1, float(otr["t"][-1]))
        xy = np.column_stack([self.tr["x"], self.tr["y"]])
        extra = [np.column_stack([o["x"], o["y"]]) for _, o in self.others]
        limits = w.bounds([xy] + extra + [c for _, c in self.plans])
        fig, ax, self.size = _even_figure(limits[1] - limits[0], limits[3] - limits[2], dpi)
        self.fig, self.ax = fig, ax
        draw_context(ax, w, lattice_nodes=False)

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
        self.collisions = collision_points(events, self.tr)
        (self.col_marks,) = ax.plot([], [], "X", color="#d62728", mec="white", ms=12,
                                    ls="none", zorder=9.5)
        self.col_marks.set_gid("collisions")
        draw_route(ax, w)

        span = max(limits[1] - limits[0], limits[3] - limits[2])
        self.r = r = w.radius if w.radius > 0 else 0.015 * span
        self.cone = None
        if w.cam_range > 0 and w.fov_deg > 0:
            # under the obstacles (they stay crisp), above the lattice and occupancy map
            self.cone = Wedge((0, 0), w.cam_range, 0, w.fov_deg, facecolor=to_rgba(C_CAMERA,
                              0.3), edgecolor=to_rgba("#b08900", 0.7), lw=0.8, zorder=1.5)
            self.cone.set_gid("camera")
            ax.add_patch(self.cone)
        self._add_lidar(result)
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
        self.other_artists = []
        for k, (name, otr) in enumerate(self.others):
            colour = FLEET_COLOURS[k % len(FLEET_COLOURS)]
            (line,) = ax.plot([], [], "-", color=colour, lw=2.0, zorder=5)
            line.set_gid(f"trace_{name}")
            body = Circle((0, 0), r, facecolor=to_rgba(colour, 0.55), edgecolor=colour,
                          lw=1.4, zorder=8.5)
            body.set_gid(f"robot_{name}")
            ax.add_patch(body)
            self.other_artists.append((otr, line, body))

        finish_axes(ax, limits)
        ax.set_xlabel("x [m]", fontsize=st.FONT_SMALL)
        ax.set_ylabel("y [m]", fontsize=st.FONT_SMALL)
        if title is None:
            name = fleet_name if others and fleet_name else w.name
            title = f"Simulation{f' - {name}' if name else ''}"
        ax.set_title(title, fontsize=st.FONT, loc="left", pad=17)
        self.clock = ax.annotate("", (0.0, 1.0), xycoords="axes fraction", xytext=(0, 4),
                                 textcoords="offset points", ha="left", va="bottom",
                                 fontsize=st.FONT_SMALL, family="monospace",
                                 annotation_clip=False)
        self.clock.set_gid("clock")
        self._legend(fig)
        self._plan_shown: int | None = None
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

    def _add_lidar(self, result) -> None:
        """The lidar scan of each frame (when the robot has one): the area it sees free
        and its hit points."""
        self.lidar = LidarView(result)
        self.lidar_seen = self.lidar_hits = None
        if not self.lidar.available:
            return
        self.lidar_seen = PolygonPatch(np.zeros((3, 2)), closed=True,
                                       facecolor=to_rgba(C_LIDAR, 0.07),
                                       edgecolor=to_rgba(C_LIDAR, 0.3), lw=0.6, zorder=1.6)
        self.lidar_seen.set_gid("lidar_seen")
        self.ax.add_patch(self.lidar_seen)
        (self.lidar_hits,) = self.ax.plot([], [], ".", color=C_LIDAR, ms=2.5, ls="none",
                                          zorder=7.4)
        self.lidar_hits.set_gid("lidar_hits")

    def _legend(self, fig) -> None:
        handles = [Patch(facecolor=st.C_OBST, edgecolor=st.C_OBST_EDGE, label="known"),
                   Patch(**{**_UNKNOWN, "label": "unknown"}),
                   Line2D([], [], color=st.C_CURVE, lw=2, label="plan"),
                   Line2D([], [], color=C_TRACE, lw=2.4, label="driven")]
        if self.cone is not None:
            handles.append(Patch(facecolor=to_rgba(C_CAMERA, 0.4), edgecolor="#b08900",
                                 label="camera"))
        if self.lidar_hits is not None:
            handles.append(Line2D([], [], marker=".", color=C_LIDAR, ls="none",
                                  label="lidar"))
        if len(self.det):
            handles.append(Line2D([], [], marker="x", color=C_DETECT, mew=2, ls="none",
                                  label="detected"))
        for k, (name, _) in enumerate(self.others):
            handles.append(Line2D([], [], color=FLEET_COLOURS[k % len(FLEET_COLOURS)], lw=2,
                                  label=name))
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False,
                   fontsize=st.FONT_SMALL - 0.5, handlelength=1.6, columnspacing=1.0,
                   bbox_to_anchor=(0.5, 0.0))

    def _obstacle_style(self, i: int, ob, t: float):
        if not is_active(ob, t):
            v = getattr(ob, "vanish_at", None)
            if v is not None and v <= t < v + FLASH_SECONDS:
                return ("ghost", False)
            return None
        a = getattr(ob, "appear_at", None)
        flash = a is not None and a <= t < a + FLASH_SECONDS
        known = self.known.get(i, math.inf) <= t
        return ("known" if known else "unknown", flash)

    def _render_obstacles(self, t: float) -> None:
        """Obstacle artists at time ``t``: style by state, moving ones where they are."""
        for i, ob in enumerate(self.world.obstacles):
            state = self._obstacle_style(i, ob, t)
            shift = motion_offset(ob, t)
            if shift is not None:  # a moving obstacle: drawn where it is at t
                move = Affine2D().translate(*shift) + self.ax.transData
                for a in self.obstacle_artists[i]:
                    a.set_transform(move)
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

    def _render_others(self, t: float) -> None:
        """The other robots of a fleet at time ``t``: trace so far and body."""
        for otr, line, body in self.other_artists:
            if len(otr["t"]) == 0:
                continue
            m = int(np.searchsorted(otr["t"], t, side="right"))
            ox, oy, _ = interp_pose(otr, t)
            line.set_data(np.append(otr["x"][:m], ox), np.append(otr["y"][:m], oy))
            body.set_center((ox, oy))

    def render(self, t_rel: float) -> np.ndarray:
        """RGB uint8 ``(H, W, 3)`` of the scene at simulated time ``t0 + t_rel``."""
        t = self.t0 + t_rel
        self._render_obstacles(t)
        k = int(np.searchsorted([p[0] for p in self.plans], t, side="right")) - 1
        if k != self._plan_shown:
            self._plan_shown = k
            if k >= 0:
                self.plan_line.set_data(self.plans[k][1][:, 0], self.plans[k][1][:, 1])
                pieces = [np.vstack([c, [[np.nan, np.nan]]]) for _, c in self.plans[:k]]
                old = np.vstack(pieces) if pieces else np.zeros((0, 2))
                self.old_plans.set_data(old[:, 0], old[:, 1])
            else:
                self.plan_line.set_data([], [])
                self.old_plans.set_data([], [])

        tr = self.tr
        n = int(np.searchsorted(tr["t"], t, side="right"))
        x, y, th = interp_pose(tr, t)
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
        if self.lidar_hits is not None and self.lidar_seen is not None:
            ends, hit = self.lidar.scan(x, y, th, min(t, self.t1))
            self.lidar_seen.set_xy(ends if self.lidar.full_circle else np.vstack([[x, y],
                                                                                 ends]))
            self.lidar_hits.set_data(ends[hit, 0], ends[hit, 1])
        self._render_others(t)
        v = float(np.interp(t, tr["t"], tr["v"])) if len(tr["t"]) else 0.0
        reps = int(np.count_nonzero(self.replan_t <= t))
        end = f"  {self.status}" if t >= self.t1 - 1e-12 else ""
        legs = len(self.world.route) - 1
        lap = f"   waypoint {int(np.count_nonzero(self.waypoint_t <= t))}/{legs}" \
            if legs > 1 else ""
        self.clock.set_text(f"t = {t - self.t0:.{self._digits}f} s   v = {v:4.2f} m/s   "
                            f"replans {reps}{lap}{end}")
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
    fps = positive_number(fps, "fps")
    speedup = positive_number(speedup, "speedup")
    if isinstance(dpi, bool) or not isinstance(dpi, Integral) or not 10 <= dpi <= 1000:
        raise InputError(f"dpi: expected an integer in 10..1000, found {dpi!r}")
    if progress is not None and progress is not False and not callable(progress):
        raise InputError(f"progress: expected a callable(done, total), None or False, "
                         f"found {progress!r}")
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():  # same rule and message as prfplan.io.atomic_writer
        raise InputError(f"{target}: expected an existing directory {directory}, found none")
    scene = AnimationScene(result, int(dpi), title)
    times = animation_frame_times(scene.t1 - scene.t0, fps, speedup, max_frames)
    step = float(times[1] - times[0]) if len(times) > 1 else 1.0
    # clock decimals: enough that consecutive frames never show the same time
    scene._digits = max(1, min(4, int(math.ceil(-math.log10(step / 2.0)))))

    # not prfplan.io.atomic_writer: ffmpeg writes (and seeks in) a file given by path
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f".tmp{suffix}",
                               dir=directory)
    writer = writer_cls(fps)
    total = len(times)
    bar = ProgressBar("animation", total, enabled=progress is None)
    report = progress if callable(progress) else bar.update
    try:
        if writer.needs_palette:
            with os.fdopen(fd, "wb") as fh:
                pick = sorted({0, len(times) // 2, len(times) - 1})
                writer.set_palette([scene.render(times[i]) for i in pick])
                for k, t in enumerate(times, 1):
                    writer.append(scene.render(t))
                    report(k, total)
                writer.finish(fh)
                fh.flush()
                os.fsync(fh.fileno())
        else:
            os.close(fd)
            writer.open(tmp, scene.size)
            for k, t in enumerate(times, 1):
                writer.append(scene.render(t))
                report(k, total)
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
        bar.close()
    return target
