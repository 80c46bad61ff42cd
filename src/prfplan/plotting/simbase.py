"""What the simulation figure and the animation share: reading a run, drawing its map.

The readers accept the duck-typed ``SimResult`` documented in :mod:`prfplan.plotting.sim`
(any object with the same attributes) and raise :class:`~prfplan.errors.InputError` on
malformed data.  :class:`SimWorld` is what the plots need of ``result.scenario``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from numbers import Integral, Real

import numpy as np

from prfplan.errors import InputError
from prfplan.plotting import style as st
from prfplan.plotting.figures import draw_occupancy, occupancy_extent

C_TRACE = "#e4572e"
C_CAMERA = "#f2c14e"
C_DETECT = "#d62728"
C_REPLAN = "#ff7f0e"
C_ROBOT = "#2a9d8f"
C_FLASH = "#e67e22"
SPEED_CMAP = "viridis"
#: seconds an appearing obstacle is outlined / a vanished one is ghosted in the animation
FLASH_SECONDS = 0.6
#: above this many trajectory segments the speed-coloured trace is decimated
MAX_TRACE_SEGMENTS = 20_000


def read_trajectory(result) -> dict:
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


def read_events(result) -> list[tuple[float, str, dict]]:
    out = []
    for e in getattr(result, "events", ()) or ():
        if isinstance(e, Mapping):
            data = {k: v for k, v in e.items() if k not in ("t", "kind")}
            data.update(e.get("data", {}) or {})
            out.append((float(e["t"]), str(e["kind"]), data))
        else:
            out.append((float(e.t), str(e.kind), dict(getattr(e, "data", {}) or {})))
    return out


def read_plans(result) -> list[tuple[float, np.ndarray]]:
    out = []
    for k, (t, curve) in enumerate(getattr(result, "plans", ()) or ()):
        out.append((float(t), st.as_points(curve, f"result.plans[{k}]")))
    out.sort(key=lambda p: p[0])
    return out


def read_detections(result) -> np.ndarray:
    """``(D, 4)`` rows ``(t, index, x, y)``."""
    det = [tuple(float(v) for v in d) for d in (getattr(result, "detections", ()) or ())]
    if not det:
        return np.zeros((0, 4))
    arr = np.asarray(det, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise InputError(f"result.detections: expected (t, index, x, y) tuples, found shape "
                         f"{arr.shape}")
    return arr


def known_since(obstacles, detections: np.ndarray, events) -> dict[int, float]:
    """Obstacle index -> time it became known (-inf: known from the start)."""
    known: dict[int, float] = {}
    for i, ob in enumerate(obstacles):
        if not getattr(ob, "hidden", False) and is_active(ob, 0.0):
            known[i] = -math.inf
    seen = [(t, int(i)) for t, i, _, _ in detections]
    for t, kind, data in events:
        idx = data.get("obstacle", data.get("index"))
        if kind == "detected" and isinstance(idx, Integral):
            seen.append((t, int(idx)))
    for t, i in seen:
        known[i] = min(known.get(i, math.inf), t)
    return known


def is_active(ob, t: float) -> bool:
    f = getattr(ob, "active_at", None)
    if callable(f):
        return bool(f(t))
    a, v = getattr(ob, "appear_at", None), getattr(ob, "vanish_at", None)
    return (a is None or t >= a) and (v is None or t < v)


def motion_offset(ob, t: float) -> tuple[float, float] | None:
    """Shift (m) of a moving obstacle at time ``t`` (its ``offset_at``), None if it does
    not move."""
    if getattr(ob, "motion", None) is None:
        return None
    f = getattr(ob, "offset_at", None)
    return None if not callable(f) else tuple(float(v) for v in f(t))  # type: ignore[return-value]


def split_fleet(result) -> tuple[object, list[tuple[str, object]]]:
    """``(primary, others)``: a fleet result's first robot and ``(name, result)`` of the
    rest; ``(result, [])`` for one robot."""
    robots = getattr(result, "robots", None)
    if not isinstance(robots, Mapping) or not robots:
        return result, []
    items = list(robots.items())
    return items[0][1], items[1:]


#: colours of the second, third, ... robot of a fleet
FLEET_COLOURS = ("#6a4c93", "#1982c4", "#8ac926", "#ff595e", "#ffca3a")


def is_timed(ob) -> bool:
    return getattr(ob, "appear_at", None) is not None or getattr(ob, "vanish_at", None) \
        is not None


class SimWorld:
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


def draw_context(ax, world: SimWorld, lattice_nodes: bool = True) -> None:
    """Occupancy map and grid lattice (static, always known)."""
    occ = world.occupancy
    if occ is not None:
        draw_occupancy(ax, np.asarray(occ.blocked), occ.resolution, occ.origin)
    if world.origin is not None:
        small = (world.m + 1) * (world.n + 1) <= 400
        st.draw_lattice(ax, world.m, world.n, world.cell, world.origin,
                        nodes=lattice_nodes and small and occ is None)


def draw_route(ax, world: SimWorld) -> None:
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


def finish_axes(ax, limits) -> None:
    ax.set_xlim(limits[0], limits[1])
    ax.set_ylim(limits[2], limits[3])
    ax.set_aspect("equal", adjustable="box")
    ax.tick_params(labelsize=st.FONT_SMALL)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)


def interp_pose(tr: dict, t: float) -> tuple[float, float, float]:
    if len(tr["t"]) == 0:
        return (math.nan, math.nan, 0.0)
    x = float(np.interp(t, tr["t"], tr["x"]))
    y = float(np.interp(t, tr["t"], tr["y"]))
    th = float(np.interp(t, tr["t"], tr["theta_u"]))
    return (x, y, th)


def collision_points(events, tr: dict) -> np.ndarray:
    """``(C, 3)`` rows ``(t, x, y)`` of collision events (event x/y, else the pose)."""
    rows = []
    for t, kind, data in events:
        if kind != "collision":
            continue
        x, y = data.get("x"), data.get("y")
        if not (isinstance(x, Real) and isinstance(y, Real)):
            x, y, _ = interp_pose(tr, t)
        if math.isfinite(x) and math.isfinite(y):
            rows.append((t, float(x), float(y)))
    return np.asarray(rows, dtype=np.float64).reshape(-1, 3)


def format_value(v, unit: str = "", digits: int = 3) -> str:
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


def metrics_text(result) -> str:
    """The metrics box: one column of the run's figures, or for a fleet (``robots``) the
    fleet's status, time and robot gap, then a column per robot (status, distance,
    replans, min clearance, cross-track max -- each robot's own)."""
    robots = getattr(result, "robots", None)
    if isinstance(robots, Mapping) and robots:
        return _fleet_metrics_text(result, robots)
    m = getattr(result, "metrics", None) or {}
    rows = [("status", str(getattr(result, "status", "-"))),
            ("time", format_value(m.get("time"), " s", 4)),
            ("distance", format_value(m.get("distance"), " m", 4)),
            ("replans", format_value(m.get("replans"))),
            ("min clearance", format_value(m.get("min_clearance"), " m")),
            ("cross-track max", format_value(m.get("cross_track_max"), " m"))]
    if m.get("collisions"):
        rows.append(("collisions", format_value(m.get("collisions"))))
    w = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{w}}  {v}" for k, v in rows)


def _fleet_metrics_text(result, robots: Mapping) -> str:
    m = getattr(result, "metrics", None) or {}
    head = [("fleet", str(getattr(result, "status", "-"))),
            ("time", format_value(m.get("time"), " s", 4)),
            ("robot gap", format_value(m.get("robot_clearance"), " m"))]
    cols = [(str(name), getattr(r, "metrics", None) or {}, str(getattr(r, "status", "-")))
            for name, r in robots.items()]
    rows = [("", [name for name, _, _ in cols]),
            ("status", [status for _, _, status in cols]),
            ("distance m", [format_value(rm.get("distance"), "", 3) for _, rm, _ in cols]),
            ("replans", [format_value(rm.get("replans")) for _, rm, _ in cols]),
            ("min clear. m", [format_value(rm.get("min_clearance")) for _, rm, _ in cols]),
            ("x-track max m", [format_value(rm.get("cross_track_max")) for _, rm, _ in cols])]
    w = max(len(k) for k, _ in head + rows)
    cw = max(len(v) for _, vs in rows for v in vs)
    lines = [f"{k:<{w}}  {v}" for k, v in head]
    lines += [f"{k:<{w}}" + "".join(f"  {v:>{cw}}" for v in vs) for k, vs in rows]
    return "\n".join(lines)


STATUS_COLOUR = {"reached": "#2ca02c", "collision": "#d62728", "timeout": "#e67e22",
                  "no_path": "#8e44ad"}


def positive_number(v, name: str) -> float:
    if isinstance(v, bool) or not isinstance(v, Real) or not math.isfinite(float(v)) or v <= 0:
        raise InputError(f"{name}: expected a finite number > 0, found {v!r}")
    return float(v)



C_LIDAR = "#7b2cbf"


class LidarView:
    """The robot's lidar scan for the pictures: the beams of ``result.scenario``'s
    ``robot.lidar`` cast in the true world (:class:`prfplan.sim.world.DynamicWorld`) from
    a pose at a time -- the ideal scan (no noise or dropout; other robots of a fleet are
    not in it).  ``available`` is False without a lidar (or a scenario)."""

    def __init__(self, result) -> None:
        sc = getattr(result, "scenario", None)
        cfg = getattr(getattr(sc, "robot", None), "lidar", None)
        self.available = False
        if cfg is None or not hasattr(sc, "obstacles"):
            return
        from prfplan.sim.sensors import LidarSensor
        from prfplan.sim.world import DynamicWorld

        try:
            self.world = DynamicWorld.from_scenario(sc)
            self.sensor = LidarSensor.from_config(cfg, np.random.default_rng(0))
        except (InputError, AttributeError, TypeError, ValueError):
            return
        self.available = True
        self.full_circle = float(cfg.fov_deg) >= 360.0

    def scan(self, x: float, y: float, th: float, t: float) -> tuple[np.ndarray, np.ndarray]:
        """``(ends (K, 2), hit (K,) bool)``: each beam's end point (its first hit, or its
        range) from pose ``(x, y, th)`` at time ``t`` (s)."""
        angles = th + self.sensor.offsets
        ranges, hits = self.world.raycast((x, y), angles, self.sensor.range, t)
        ends = np.column_stack([x + ranges * np.cos(angles), y + ranges * np.sin(angles)])
        return ends, hits != -1
