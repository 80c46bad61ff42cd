"""Bug2 baseline (Lumelsky & Stepanov 1990), sensor based, in the same simulator as PRF.

The paper (Khalil & Kazem 2009) compares PRF with the Bug algorithm; this module drives
the same differential-drive robot (:class:`~prfplan.robot.model.DiffDrive`: wheel speed and
acceleration limits, exact arc step) at the same control rate through the same true world
(:class:`~prfplan.sim.world.DynamicWorld`) with Bug2 instead of a planned curve.

Algorithm (one leg per pair of consecutive route points; ``m-line`` = the segment from the
leg's start to its goal):

* **motion to goal** -- track the m-line (heading feedback on the cross-track error),
  braking to rest at the goal.  A 360 degree ring of ``rays`` range rays
  (``DynamicWorld.raycast`` at fixed world bearings; range = the scenario camera's range,
  at least what the hit look-ahead needs) is cast every step; when a sensed point lies in
  the capsule of half-width ``w = radius + margin + lateral_buffer`` around the next
  ``lookahead`` metres towards the goal, the robot *hits*: the hit point ``H`` (the robot
  position) and its distance to the goal are recorded.  ``lookahead`` covers the braking
  distance at top speed plus ``buffer``.
* **boundary following** -- keep the obstacle on the ``side`` of the robot (``"left"``:
  left hand on the wall, the robot turns right at the hit; ``"right"``: the mirror) at
  ``d_follow = radius + margin + buffer`` from its boundary.  Law (from the ring): with the
  nearest sensed point at range ``d`` and bearing ``phi`` the wanted heading is the
  tangent ``phi -/+ pi/2`` turned towards the obstacle by
  ``clip(k_dist (d - d_follow), +-max_correction)``; ``omega = k_heading * error``,
  ``v = follow_speed * v_max * max(cos(error), 0)^2``, further capped by the free travel
  ahead of the disc of radius ``radius + margin`` (``k_front * free``; a sensed point at
  lateral offset ``l`` is met after ``along - sqrt((radius + margin)^2 - l^2)``).  Concave
  corners work because the nearest point switches to the wall ahead, convex corners
  because it stays on the vertex.
* **clusters** -- obstacles whose gaps the follower does not pass are one obstacle at the
  following offset, and Bug2 follows the boundary of that union: the wall point is the
  nearest sensed point of the obstacle being followed (at the hit: the one that blocks the
  way), and the wall goes on onto another obstacle when a point of that one is nearer,
  lies ahead along the current wall's tangent (within ``[-side_window, pi/2)`` of it) and
  the two are joined (smallest gap between their sensed points ``< 2 d_follow``).  So the
  follower passes the concave junctions of a cluster (a row of boxes with gaps narrower
  than the robot, circles packed together) without stalling, and does not switch to the
  obstacle it just left or to the opposite wall of a passage it fits through.
* **leave** -- when the robot crosses the m-line (cross-track sign change) at a point
  closer to the goal than ``H`` by ``leave_eps`` and the obstacle being followed is clear
  of the capsule towards the goal (longer and wider than the hit capsule: hysteresis), it
  resumes motion to goal; another obstacle ahead then simply gives the next hit point.
  ("The obstacle being followed" is the cluster: every obstacle that was the wall since
  the hit.)  The follower never heads into a short capsule that is not free.
* **failure** -- back within ``loop_radius`` of ``H`` after having been more than
  ``2 loop_radius`` away and having driven ``4 loop_radius`` since the hit: the goal is
  unreachable, status ``no_path`` (event ``no_path`` with ``reason="loop"``).  After
  ``t_max`` s: ``timeout``.  If the obstacle being followed disappears from the sensor
  (vanished, out of range), the robot returns to motion to goal.  The scenario's grid is
  only the planning box: Bug2 senses and drives outside it as well.

Timed obstacles follow the simulator's rule (as for PRF): nothing appears on top of the
robot or closer than it can stop after the next sensing (``radius + margin + 2 v dt +
v^2 / (2 a_max)``); such an appearance waits until the robot is clear of it
(:meth:`DynamicWorld.defer_appearances`).

Every step is checked independently against the true geometry: ``DynamicWorld.distance``
of the robot centre below the robot radius is a ``collision`` (status ``collision``, the
run stops).  The commands pass the drive's output stage like the PRF controllers:
:meth:`DiffDrive.saturate` (wheel speeds) then :meth:`DiffDrive.accel_limit` (wheel
accelerations), so the wheel limits hold at every logged step.

The result is the PRF simulator's :class:`~prfplan.sim.simulate.SimResult`: ``status``
(``reached`` | ``collision`` | ``timeout`` | ``no_path``), ``trajectory`` (``t, x, y,
theta, v, omega, wl, wr``: the state at ``t`` and the command applied from ``t``, every
control step), ``events`` (:class:`~prfplan.sim.simulate.SimEvent`; Bug2 adds the kinds
``hit`` and ``leave``, see :data:`BUG2_EVENT_KINDS`), ``plans`` (``()``: Bug2 plans
nothing), ``detections`` (``(t, obstacle, x, y)``: first ray hit of each obstacle),
``metrics`` and ``scenario``.  Metrics: ``time`` (s), ``distance`` (m driven),
``min_clearance`` (m, smallest gap between the robot circle and the true geometry),
``collisions``, ``detections``, ``plans`` (0), ``waypoints``, ``max_wheel_speed``
(rad/s), ``hits``, ``leaves``, ``straight_distance`` (m, the m-lines' total length),
``wall_seconds``, ``real_time_factor``, ``algorithm`` (``"bug2"``) and ``side``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, fields, replace

import numpy as np

from prfplan.errors import InputError
from prfplan.robot.model import DiffDrive, _scalar_step
from prfplan.sim.simulate import SimEvent, SimResult

__all__ = ["BUG2_DEFAULTS", "BUG2_EVENT_KINDS", "Bug2Params", "simulate_bug2", "with_params"]

_TWO_PI = 2.0 * math.pi
#: event kinds of a Bug2 run
BUG2_EVENT_KINDS = ("detected", "appeared", "vanished", "hit", "leave", "waypoint",
                    "collision", "reached", "no_path", "timeout")
_SAFETY_STEP = math.radians(5.0)
_SAFETY_STEPS = 72


def _wrap(a: float) -> float:
    return (a + math.pi) % _TWO_PI - math.pi


@dataclass(frozen=True)
class Bug2Params:
    """Tuning of :func:`simulate_bug2` (lengths m, angles rad, gains as documented).

    ``rays`` -- rays in the sensor ring (evenly spaced over 360 degrees).
    ``sensor_range`` -- ray range (m); ``None`` = the scenario camera's range.
    ``buffer`` -- ``d_follow = radius + margin + buffer``, and extra look-ahead at the hit.
    ``lateral_buffer`` -- half-width of the hit capsule beyond ``radius + margin``.
    ``follow_speed`` -- boundary-following speed as a fraction of the top speed.
    ``k_dist`` (rad/m), ``max_correction`` (rad) -- distance feedback of the wall follower.
    ``k_heading`` (1/s) -- heading feedback of both modes.
    ``k_line`` (1/m) -- cross-track feedback on the m-line.
    ``k_front`` (1/s) -- speed cap per metre of free space ahead while following.
    ``brake`` -- fraction of the top deceleration used to stop at the goal.
    ``goal_tol`` (m) -- remaining distance along the m-line at which the robot stops.
    ``leave_eps`` (m) -- how much closer to the goal than ``H`` a leave point must be.
    ``free_extra`` (m), ``free_widen`` (m) -- the leave capsule is longer / wider than
    the hit capsule by these.
    ``side_window`` (rad) -- the wall goes on onto another (nearer, joined) obstacle only
    when its nearest point lies within ``[-side_window, pi/2)`` of the current wall's
    tangent, towards the followed side (see the module doc: clusters).
    ``safety_lookahead`` (m) -- the follower's wanted heading is turned away from the
    followed side (5 degree steps) until the capsule of this length and half-width
    ``radius + margin + lateral_buffer`` in that direction is free.
    ``loop_radius`` (m) -- "back at the hit point" radius; ``None`` = the gap between
    the hit look-ahead and ``d_follow`` plus ``buffer``.
    """

    rays: int = 120
    sensor_range: float | None = None
    buffer: float = 0.10
    lateral_buffer: float = 0.03
    follow_speed: float = 0.6
    k_dist: float = 5.0
    max_correction: float = 1.0
    k_heading: float = 6.0
    k_line: float = 3.0
    k_front: float = 2.0
    brake: float = 0.8
    goal_tol: float = 0.01
    leave_eps: float = 0.05
    free_extra: float = 0.20
    free_widen: float = 0.02
    loop_radius: float | None = None
    side_window: float = 0.5 * math.pi
    safety_lookahead: float = 0.15

    def __post_init__(self):
        if isinstance(self.rays, bool) or not isinstance(self.rays, int) or self.rays < 8:
            raise InputError(f"rays: expected an integer >= 8, found {self.rays!r}")
        for f in fields(self):
            if f.name == "rays":
                continue
            value = getattr(self, f.name)
            if value is None and f.name in ("sensor_range", "loop_radius"):
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                math.isfinite(float(value)) and float(value) > 0.0
            ):
                raise InputError(f"{f.name}: expected a positive finite number, found {value!r}")
            object.__setattr__(self, f.name, float(value))
        if self.follow_speed > 1.0:
            raise InputError(f"follow_speed: expected a fraction in (0, 1], "
                             f"found {self.follow_speed!r}")
        if self.brake > 1.0:
            raise InputError(f"brake: expected a fraction in (0, 1], found {self.brake!r}")


#: the default parameters, as a dict (for reports)
BUG2_DEFAULTS = {f.name: getattr(Bug2Params(), f.name) for f in fields(Bug2Params)}


# ------------------------------------------------------------------ world
def _world_for(scenario):
    """The true world of a scenario (all obstacles plus the occupancy map, if any)."""
    from prfplan.sim.world import DynamicWorld

    return DynamicWorld.from_scenario(scenario)


# ------------------------------------------------------------------ geometry helpers
def _capsule_hits(px, py, hx, hy, ux, uy, length, width, end_width):
    """Mask of the sensed points ``(hx, hy)`` ahead of ``(px, py)`` (along ``u``) within
    ``width`` of the segment ``p -> p + length u`` or within ``end_width`` of its end."""
    dx = hx - px
    dy = hy - py
    along = dx * ux + dy * uy
    lat = np.abs(dx * uy - dy * ux)
    ahead = along > 0.0
    side = ahead & (along <= length) & (lat < width)
    cap = ahead & (along > length) & (np.hypot(along - length, lat) < end_width)
    return side | cap


def _capsule_blocked(px, py, hx, hy, ux, uy, length, width, end_width) -> bool:
    """Is any sensed point in the capsule of :func:`_capsule_hits`?"""
    if hx.size == 0:
        return False
    return bool(np.any(_capsule_hits(px, py, hx, hy, ux, uy, length, width, end_width)))


def _gap(hx, hy, a, b) -> float:
    """Smallest distance between the sensed points ``a`` (indices) and ``b`` (mask)."""
    bx = hx[b]
    if bx.size == 0 or a.size == 0:
        return math.inf
    d2 = (hx[a][:, None] - bx[None, :]) ** 2 + (hy[a][:, None] - hy[b][None, :]) ** 2
    return float(math.sqrt(float(d2.min())))


# ------------------------------------------------------------------ simulation
def simulate_bug2(scenario, *, dt: float = 0.02, t_max: float | None = None,
                  side: str = "left", params: Bug2Params | None = None,
                  world=None) -> SimResult:
    """Drive ``scenario``'s robot along its route with Bug2 (see the module docstring).

    ``dt`` control step (s, the PRF simulator's rate); ``t_max`` time limit (s; default
    ``30 + 4 * perimeter(grid box) / follow speed`` per leg); ``side`` ``"left"`` (keep the
    obstacle on the robot's left) or ``"right"``; ``params`` tuning (:class:`Bug2Params`);
    ``world`` the true world (default: built from the scenario).  The robot starts at rest
    at the first route point facing the first m-line.  Returns a
    :class:`~prfplan.sim.simulate.SimResult`.
    """
    wall0 = time.perf_counter()
    if side not in ("left", "right"):
        raise InputError(f"side: expected 'left' or 'right', found {side!r}")
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not (
        math.isfinite(dt) and dt > 0
    ):
        raise InputError(f"dt: expected a positive finite time step, found {dt!r}")
    dt = float(dt)
    p = Bug2Params() if params is None else params
    if not isinstance(p, Bug2Params):
        raise InputError(f"params: expected Bug2Params, found {params!r}")
    robot = scenario.robot
    drive = DiffDrive.from_robot(robot)
    if world is None:
        world = _world_for(scenario)
    dynamic = bool(getattr(world, "is_dynamic", False))
    route = [tuple(map(float, q)) for q in scenario.route]
    legs = len(route) - 1

    radius = float(robot.radius)
    clear = float(robot.clearance)
    v_max = drive.v_max
    a_brake = p.brake * drive.a_max
    v_follow = p.follow_speed * v_max
    d_follow = clear + p.buffer
    width = clear + p.lateral_buffer
    if width >= d_follow:  # the wall being followed must not look like a wall ahead
        width = 0.5 * (clear + d_follow)
    brake_dist = v_max * v_max / (2.0 * drive.a_max)
    hit_len = max(brake_dist + p.buffer + d_follow - width, 0.0)
    free_len = hit_len + p.free_extra
    free_width = min(width + p.free_widen, 0.5 * (width + d_follow))
    # the hit happens ~ brake_dist + buffer farther out than the followed offset curve
    loop_r = brake_dist + 2.0 * p.buffer if p.loop_radius is None else p.loop_radius
    loop_r = max(loop_r, 2.0 * v_max * dt)
    sensor_range = float(robot.camera.range) if p.sensor_range is None else p.sensor_range
    sensor_range = max(sensor_range, d_follow + hit_len + width + 0.05)
    ring = np.linspace(0.0, _TWO_PI, p.rays, endpoint=False)
    sgn = 1.0 if side == "left" else -1.0  # left: obstacle on the left, tangent = phi - pi/2

    if t_max is None:
        gx, gy = scenario.grid.size
        t_max = legs * (30.0 + 4.0 * 2.0 * (gx + gy) / v_follow)
    if isinstance(t_max, bool) or not isinstance(t_max, (int, float)) or not (
        math.isfinite(t_max) and t_max > 0
    ):
        raise InputError(f"t_max: expected a positive finite time (s), found {t_max!r}")
    n_max = int(math.ceil(t_max / dt))

    # ---- state
    leg = 0
    sx, sy = route[0]
    gx_, gy_ = route[1]
    th = math.atan2(gy_ - sy, gx_ - sx)
    x, y = sx, sy
    v_prev = w_prev = 0.0
    events: list = []
    detections: list = []
    seen: set[int] = set()
    rows: list[tuple] = []
    mode = "line"
    latched = False
    hit = None  # (hx, hy, d_goal, travelled at hit)
    follow_id = None  # obstacle index of the wall point (-2: the occupancy map)
    cluster: set[int] = set()  # obstacles that formed the followed wall since the hit
    max_away = 0.0
    travelled = 0.0
    e_prev = 0.0
    hits = leaves = 0
    straight = sum(math.dist(route[k], route[k + 1]) for k in range(legs))
    status = "timeout"
    min_gap = math.inf
    collisions = 0

    def leg_frame(k):
        ax, ay = route[k]
        bx, by = route[k + 1]
        length = math.hypot(bx - ax, by - ay)
        return ax, ay, bx, by, length, (bx - ax) / length, (by - ay) / length

    ax, ay, bx, by, leg_len, ux, uy = leg_frame(leg)
    t = 0.0
    for i in range(n_max + 1):
        t = i * dt
        if i > 0:
            if dynamic:
                # the simulator's rule (as for PRF): nothing appears on top of the robot or
                # closer than it can stop after the next sensing; such an appearance waits
                # until the robot is clear of it
                speed = abs(v_prev)
                world.defer_appearances(t - dt, t, (x, y), clear + 2.0 * speed * dt
                                        + speed * speed / (2.0 * drive.a_max))
            for ev in world.events_between(t - dt, t):
                events.append(SimEvent(float(ev.t), ev.kind, {"obstacle": int(ev.obstacle)}))
        # ---- independent collision check against the true geometry
        dist, which = world.distance(np.array([[x, y]]), t, which=True)
        gap = float(dist[0]) - radius
        min_gap = min(min_gap, gap)
        if gap < 0.0:
            collisions += 1
            status = "collision"
            events.append(SimEvent(t, "collision", {"obstacle": int(which[0]), "x": x, "y": y,
                                                    "clearance": gap}))
            rows.append((t, x, y, th, v_prev, w_prev))
            break
        if i == n_max:
            events.append(SimEvent(t, "timeout", {"t_max": float(t_max), "x": x, "y": y}))
            rows.append((t, x, y, th, v_prev, w_prev))
            break

        # ---- sense
        angles = ring
        ranges, index = world.raycast(np.array([x, y]), angles, sensor_range, t)
        ranges = np.asarray(ranges, dtype=float)
        index = np.asarray(index)
        ok = (index != -1) & np.isfinite(ranges) & (ranges <= sensor_range)
        hr = ranges[ok]
        ha = angles[ok]
        hidx = index[ok]
        hx = x + hr * np.cos(ha)
        hy = y + hr * np.sin(ha)
        for k in np.flatnonzero(ok & (index >= 0)):
            o = int(index[k])
            if o not in seen:
                seen.add(o)
                px_ = float(x + ranges[k] * math.cos(angles[k]))
                py_ = float(y + ranges[k] * math.sin(angles[k]))
                detections.append((t, o, px_, py_))
                events.append(SimEvent(t, "detected", {"obstacle": o, "x": px_, "y": py_}))

        # ---- m-line geometry
        rx, ry = x - ax, y - ay
        s_along = rx * ux + ry * uy
        e_cross = -rx * uy + ry * ux  # > 0: left of the m-line
        s_rem = leg_len - s_along
        d_goal = math.hypot(bx - x, by - y)

        if mode == "line" and not latched and s_rem > p.goal_tol:
            end = min(hit_len, s_rem)
            end_w = width if hit_len < s_rem else clear
            blocking = _capsule_hits(x, y, hx, hy, ux, uy, end, width, end_w)
            if blocking.any():
                mode = "follow"
                hits += 1
                hit = (x, y, d_goal, travelled)
                # follow the obstacle that blocks the way (nearest blocking ray)
                kb = np.flatnonzero(blocking)
                follow_id = int(hidx[kb[np.argmin(hr[kb])]])
                cluster = {follow_id}
                max_away = 0.0
                events.append(SimEvent(t, "hit", {"x": x, "y": y, "goal_distance": d_goal,
                                                  "leg": leg}))
        elif mode == "follow":
            hxp, hyp, hit_goal, hit_trav = hit
            away = math.hypot(x - hxp, y - hyp)
            max_away = max(max_away, away)
            crossed = (e_prev * e_cross <= 0.0) and -1e-9 <= s_along <= leg_len + 1e-9
            if crossed and d_goal < hit_goal - p.leave_eps:
                if d_goal > 1e-12:
                    gux, guy = (bx - x) / d_goal, (by - y) / d_goal
                else:
                    gux, guy = ux, uy
                end = min(free_len, d_goal)
                end_w = free_width if free_len < d_goal else clear
                # the obstacle being followed must be clear of the (longer, wider) leave
                # capsule; any other obstacle ahead simply makes the next hit point
                mine = np.isin(hidx, list(cluster))
                if not _capsule_blocked(x, y, hx[mine], hy[mine], gux, guy, end, free_width,
                                        end_w):
                    mode = "line"
                    leaves += 1
                    events.append(SimEvent(t, "leave", {"x": x, "y": y, "goal_distance": d_goal,
                                                        "leg": leg}))
            if mode == "follow" and (
                away < loop_r and max_away > 2.0 * loop_r
                and travelled - hit_trav > 4.0 * loop_r
            ):
                status = "no_path"
                events.append(SimEvent(t, "no_path", {"reason": "loop", "x": x, "y": y,
                                                      "hit": [hxp, hyp], "leg": leg}))
                rows.append((t, x, y, th, v_prev, w_prev))
                break
            if mode == "follow" and hr.size == 0:
                mode = "line"  # nothing left to follow (vanished / out of range)
                events.append(SimEvent(t, "leave", {"x": x, "y": y, "goal_distance": d_goal,
                                                    "leg": leg, "reason": "lost"}))
        e_prev = e_cross

        # ---- command
        if latched or (mode == "line" and s_rem <= p.goal_tol):
            latched = True
            v_cmd = w_cmd = 0.0
        elif mode == "line":
            psi = math.atan2(uy, ux) - math.atan(p.k_line * e_cross)
            err = _wrap(psi - th)
            v_cmd = min(v_max, math.sqrt(2.0 * a_brake * max(s_rem - p.goal_tol, 0.0)))
            v_cmd *= max(math.cos(err), 0.0) ** 2
            w_cmd = p.k_heading * err
        else:
            # the wall: the nearest sensed point of the obstacle being followed.  The wall
            # goes on onto another obstacle -- a concave junction of a cluster whose gaps
            # the follower does not pass: one obstacle at the following offset, and Bug2
            # follows the boundary of that union -- when a point of it is nearer, lies
            # ahead along the current wall's tangent (within [-side_window, pi/2) of it)
            # and the two obstacles are joined at the offset (sensed gap < 2 d_follow).
            # Other nearer points (the obstacle just left, the opposite wall of a
            # passage the robot fits through) are not the wall being followed.
            k = int(np.argmin(hr))
            if follow_id is not None and hidx[k] != follow_id:
                mine = np.flatnonzero(hidx == follow_id)
                if mine.size:
                    k1 = int(mine[np.argmin(hr[mine])])
                    tangent = float(ha[k1]) - sgn * 0.5 * math.pi
                    rel = sgn * _wrap(float(ha[k]) - tangent)
                    if not (hr[k] < hr[k1] and -p.side_window <= rel < 0.5 * math.pi
                            and _gap(hx, hy, mine, hidx == hidx[k]) < 2.0 * d_follow):
                        k = k1
            follow_id = int(hidx[k])
            cluster.add(follow_id)
            d = float(hr[k])
            phi = float(ha[k])
            corr = max(-p.max_correction, min(p.max_correction, p.k_dist * (d - d_follow)))
            psi = phi - sgn * (0.5 * math.pi - corr)
            # safety: turn away from the followed side until the short capsule is free
            for _ in range(_SAFETY_STEPS):
                if not _capsule_blocked(x, y, hx, hy, math.cos(psi), math.sin(psi),
                                        p.safety_lookahead, width, width):
                    break
                psi -= sgn * _SAFETY_STEP
            err = _wrap(psi - th)
            v_cmd = v_follow * max(math.cos(err), 0.0) ** 2
            # free travel straight ahead of the disc of radius ``radius + margin``: a point
            # at lateral offset ``lat < clear`` is met after ``along - sqrt(clear^2 - lat^2)``
            c, s = math.cos(th), math.sin(th)
            dx = hx - x
            dy = hy - y
            along = dx * c + dy * s
            lat = np.abs(-dx * s + dy * c)
            inside = (along > 0.0) & (lat < clear)
            if inside.any():
                free = float(np.min(along[inside] - np.sqrt(clear * clear - lat[inside] ** 2)))
                v_cmd = min(v_cmd, max(0.0, p.k_front * free))
            w_cmd = p.k_heading * err
        v, w = drive.saturate(v_cmd, w_cmd)
        v, w = drive.accel_limit(v, w, v_prev, w_prev, dt)
        rows.append((t, x, y, th, v, w))

        if latched and abs(v) < 1e-9 and abs(w) < 1e-9:
            events.append(SimEvent(t, "waypoint" if leg < legs - 1 else "reached",
                                   {"x": x, "y": y, "leg": leg, "goal": [bx, by],
                                    "error": d_goal}))
            if leg == legs - 1:
                status = "reached"
                break
            leg += 1
            ax, ay, bx, by, leg_len, ux, uy = leg_frame(leg)
            ax, ay = x, y  # the new m-line starts where the robot stands
            leg_len = math.hypot(bx - ax, by - ay)
            ux, uy = (bx - ax) / leg_len, (by - ay) / leg_len
            latched = False
            mode = "line"
            e_prev = 0.0
            v, w = 0.0, 0.0
        x_new, y_new, th = _scalar_step(x, y, th, v, w, dt)
        travelled += math.hypot(x_new - x, y_new - y)
        x, y = x_new, y_new
        v_prev, w_prev = v, w

    arr = np.array(rows, dtype=np.float64).reshape(-1, 6)
    T, X, Y, TH, V, W = (arr[:, k].copy() for k in range(6))
    wl, wr = drive.body_to_wheels(V, W)
    traj = {"t": T, "x": X, "y": Y, "theta": TH, "v": V, "omega": W,
            "wl": np.asarray(wl, dtype=np.float64), "wr": np.asarray(wr, dtype=np.float64)}
    for a in traj.values():
        a.setflags(write=False)
    dist = float(np.sum(np.hypot(np.diff(X), np.diff(Y)))) if len(X) > 1 else 0.0
    wall = time.perf_counter() - wall0
    sim_time = float(T[-1]) if len(T) else 0.0
    wheels = np.concatenate([np.abs(traj["wl"]), np.abs(traj["wr"])])
    metrics = {
        "time": sim_time,
        "distance": dist,
        "min_clearance": float(min_gap),
        "collisions": collisions,
        "detections": len(detections),
        "plans": 0,
        "waypoints": int(sum(e.kind == "waypoint" for e in events)),
        "max_wheel_speed": float(wheels.max()) if len(wheels) else 0.0,
        "hits": hits,
        "leaves": leaves,
        "straight_distance": straight,
        "wall_seconds": wall,
        "real_time_factor": sim_time / max(wall, 1e-12),
        "algorithm": "bug2",
        "side": side,
    }
    return SimResult(status=status, trajectory=traj, events=tuple(events), plans=(),
                     detections=tuple(detections), metrics=metrics, scenario=scenario)


def with_params(**changes) -> Bug2Params:
    """Default :class:`Bug2Params` with some fields changed (convenience)."""
    return replace(Bug2Params(), **changes)
