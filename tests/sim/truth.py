"""An independent contact check of simulated traces against the TRUE motion of every
obstacle (and robot), computed here from the scenario file's text -- not from the
simulator's or the library's motion code.

``true_offset`` re-implements SPEC section 7: velocity -> ``v * t``; waypoints -> the point
``speed * t`` along the polyline (closed with ``loop``, else clamped at its end) minus the
first waypoint.  Shapes are shapely geometry at that offset; a circle's distance is taken
analytically (centre distance minus radius).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import shapely
import yaml

TOLERANCE = 1e-9


def true_offset(motion: dict | None, t: float) -> tuple[float, float]:
    if not motion:
        return (0.0, 0.0)
    if "velocity" in motion:
        vx, vy = motion["velocity"]
        return (vx * t, vy * t)
    pts = [tuple(map(float, p)) for p in motion["waypoints"]]
    if motion.get("loop"):
        pts = pts + [pts[0]]
    s = float(motion["speed"]) * max(t, 0.0)
    lengths = [math.dist(a, b) for a, b in zip(pts, pts[1:], strict=False)]
    total = sum(lengths)
    s = s % total if motion.get("loop") else min(s, total)
    for (a, b), length in zip(zip(pts, pts[1:], strict=False), lengths, strict=True):
        if s <= length:
            f = s / length
            return (a[0] + f * (b[0] - a[0]) - pts[0][0], a[1] + f * (b[1] - a[1]) - pts[0][1])
        s -= length
    return (pts[-1][0] - pts[0][0], pts[-1][1] - pts[0][1])


def _distance(ob: dict, dx: float, dy: float, x: float, y: float) -> float:
    if ob["type"] == "circle":
        cx, cy = ob["center"]
        return max(math.hypot(x - cx - dx, y - cy - dy) - ob["radius"], 0.0)
    if ob["type"] == "rectangle":
        geom = shapely.box(ob["min"][0] + dx, ob["min"][1] + dy, ob["max"][0] + dx,
                           ob["max"][1] + dy)
    else:
        geom = shapely.Polygon([(px + dx, py + dy) for px, py in ob["points"]])
    return float(shapely.distance(shapely.Point(x, y), geom))


def raw_scenario(path: str | Path) -> dict:
    return yaml.safe_load(Path(path).read_text())


def appear_times(raw_obstacles: list[dict], events: list[dict]) -> list[float]:
    """Each obstacle's actual appearance time: as written, or its ``appeared`` event when
    the simulator deferred it (the event says so with ``scheduled``)."""
    out = [float(o.get("appear_at", -math.inf) or -math.inf) for o in raw_obstacles]
    for e in events:
        if e["kind"] == "appeared" and "scheduled" in e:
            out[e["obstacle"]] = e["t"]
    return out


def min_gap(raw: dict, trajectory: dict, events: list[dict], radius: float) -> float:
    """Smallest gap (m) over the trace rows between the robot's circle and every obstacle
    that exists at the row's time, moved to where it truly is then."""
    obs = raw.get("obstacles") or []
    appear = appear_times(obs, events)
    best = math.inf
    for t, x, y in zip(trajectory["t"], trajectory["x"], trajectory["y"], strict=True):
        for k, ob in enumerate(obs):
            vanish = ob.get("vanish_at")
            if t < appear[k] or (vanish is not None and t >= vanish):
                continue
            dx, dy = true_offset(ob.get("motion"), t)
            best = min(best, _distance(ob, dx, dy, x, y) - radius)
    return best


def robots_min_gap(trajectories: dict[str, dict], radii: dict[str, float]) -> float:
    """Smallest gap (m) between any two robots' circles at equal trace times (a robot
    that has stopped logging stays where it ended)."""
    names = sorted(trajectories)
    best = math.inf
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            ta, tb = np.asarray(trajectories[a]["t"]), np.asarray(trajectories[b]["t"])
            ts = np.union1d(ta, tb)
            pa = [np.interp(ts, ta, trajectories[a][k]) for k in ("x", "y")]
            pb = [np.interp(ts, tb, trajectories[b][k]) for k in ("x", "y")]
            d = np.hypot(pa[0] - pb[0], pa[1] - pb[1]) - radii[a] - radii[b]
            best = min(best, float(d.min()))
    return best
