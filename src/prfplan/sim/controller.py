"""Tracking controllers for the time-parameterised path and the closed loop that runs them.

A :class:`Reference` turns a :class:`~prfplan.trajectory.Profile` into the reference pose
and velocity at any time.  Controllers share one interface, ``command(state, t) ->
(v, omega)``, and one output stage: the raw command is wheel-saturated by
:meth:`DiffDrive.saturate` (one factor on both wheels, so the curvature is kept), then
acceleration-limited per step by :meth:`DiffDrive.accel_limit`.  At the goal a
controller *latches*: it commands zero, ramps the wheels to rest and then stays at
``(0, 0)`` for good, so it cannot oscillate around the goal.

Registry :data:`CONTROLLERS`: ``"kanayama"`` (feedforward + Kanayama feedback) and
``"pure_pursuit"`` (adaptive look-ahead, speed from the profile).  :func:`track` runs the
closed loop with the exact arc step of :mod:`prfplan.robot.model`.
"""

from __future__ import annotations

import bisect
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely

from prfplan.errors import InputError
from prfplan.robot.model import DiffDrive, Pose, arc_step, as_drive, wrap_angle
from prfplan.trajectory.profile import Profile, bang_bang_state, frozen_array, velocity_profile

__all__ = [
    "CONTROLLERS",
    "Controller",
    "Kanayama",
    "PurePursuit",
    "Reference",
    "TrackLog",
    "cross_track_error",
    "make_controller",
    "track",
]

# ---------------------------------------------------------------------- reference
class Reference:
    """Reference pose ``(x, y, theta)`` and velocity ``(v, omega)`` along a profile.

    Between entries with increasing ``s``: constant acceleration in time, position linear
    between the entries' points, heading and curvature linear in ``s``, feedforward
    ``omega = kappa v``.  Between entries at the same ``s``: a bang-bang turn in place.
    Before 0 and after ``total_time`` the reference rests at the start / the goal.
    """

    def __init__(self, profile: Profile):
        if profile.xy is None:
            raise InputError("profile: expected a profile built from points (with xy), found none")
        self.profile = profile
        self.drive = profile.drive
        self.total_time = profile.total_time
        self._T = profile.t.tolist()
        self._S = profile.s.tolist()
        self._V = profile.v.tolist()
        self._K = profile.kappa.tolist()
        self._H = profile.heading.tolist()
        self._X = profile.xy[:, 0].tolist()
        self._Y = profile.xy[:, 1].tolist()
        self._wheel = self.drive.track / (2.0 * self.drive.wheel_radius)
        self.goal = (self._X[-1], self._Y[-1], self._H[-1])
        self.start = (self._X[0], self._Y[0], self._H[0])

    @classmethod
    def from_points(cls, points: Any, drive: Any = None, **profile_options: Any) -> Reference:
        return cls(velocity_profile(points, drive, **profile_options))

    def at(self, t: float) -> tuple[float, ...]:
        """``(x, y, theta, v, omega)`` at time ``t`` (floats)."""
        return self.at_s(t)[:5]

    def speed_at_s(self, s: float) -> float:
        """The profile's speed (m/s) at arc length ``s`` (0 at corners, ends clamped)."""
        S = self._S
        k = bisect.bisect_right(S, s) - 1
        if k < 0:
            return self._V[0]
        if k >= len(S) - 1:
            return self._V[-1]
        u0, u1 = self._V[k] ** 2, self._V[k + 1] ** 2
        f = (s - S[k]) / (S[k + 1] - S[k])
        return math.sqrt(max(u0 + f * (u1 - u0), 0.0))

    def at_s(self, t: float) -> tuple[float, ...]:
        """``(x, y, theta, v, omega, s)`` at time ``t``: :meth:`at` plus the arc length."""
        T = self._T
        n = len(T)
        if n == 1:
            return self._X[0], self._Y[0], self._H[0], 0.0, 0.0, self._S[0]
        k = bisect.bisect_right(T, t) - 1
        if k < 0:
            k = 0
        elif k > n - 2:
            k = n - 2
        span = T[k + 1] - T[k]
        tau = t - T[k]
        if tau < 0.0:
            tau = 0.0
        elif tau > span:
            tau = span
        S0, S1 = self._S[k], self._S[k + 1]
        if S1 > S0:
            V0, V1 = self._V[k], self._V[k + 1]
            a = (V1 - V0) / span if span > 0.0 else 0.0
            f = (V0 * tau + 0.5 * a * tau * tau) / (S1 - S0)
            if f > 1.0:
                f = 1.0
            x = self._X[k] + f * (self._X[k + 1] - self._X[k])
            y = self._Y[k] + f * (self._Y[k + 1] - self._Y[k])
            th = self._H[k] + f * (self._H[k + 1] - self._H[k])
            kap = self._K[k] + f * (self._K[k + 1] - self._K[k])
            v = V0 + a * tau
            return x, y, th, v, kap * v, S0 + f * (S1 - S0)
        d = self.drive
        q, w = bang_bang_state(
            (self._H[k + 1] - self._H[k]) * self._wheel, d.max_wheel_speed, d.max_wheel_accel, tau
        )
        return self._X[k], self._Y[k], self._H[k] + q / self._wheel, 0.0, w / self._wheel, S0

    def sample(self, t: Any) -> np.ndarray:
        """:meth:`at` over an array of times: ``(len(t), 5)`` of ``(x, y, theta, v, omega)``."""
        return np.array([self.at(float(ti)) for ti in np.ravel(t)], dtype=np.float64)


# ---------------------------------------------------------------------- controllers
def _state(state) -> tuple[float, float, float]:
    if isinstance(state, Pose):
        return state.x, state.y, state.theta
    x, y, th = state
    return float(x), float(y), float(th)


class Controller:
    """Common output stage and goal latch.  Subclasses implement ``_raw(x, y, th, t)``.

    ``goal_tol`` (m) and ``heading_tol`` (rad): goal tolerance; ``settle_time`` (s): after
    ``total_time + settle_time`` the controller stops even if the goal is not reached
    (``reached`` stays False).  Attributes after the run: ``done`` (at rest for good),
    ``reached``, ``arrival_time`` (s, time of the first zero command after the latch).
    """

    name = "controller"

    def __init__(self, reference: Reference, drive: DiffDrive | None = None, dt: float = 0.02,
                 *, goal_tol: float = 0.02, heading_tol: float = 0.05,
                 settle_time: float = 5.0):
        if not (math.isfinite(dt) and dt > 0.0):
            raise InputError(f"dt: expected a positive finite time step, found {dt!r}")
        self.reference = reference
        self.drive = reference.drive if drive is None else DiffDrive.from_robot(drive)
        self.dt = float(dt)
        self.goal_tol = float(goal_tol)
        self.heading_tol = float(heading_tol)
        self.settle_time = float(settle_time)
        self._prev = (0.0, 0.0)
        self.stopping = False
        self.done = False
        self.reached = False
        self.arrival_time = math.nan

    def _raw(self, x: float, y: float, th: float, t: float) -> tuple[float, float]:
        raise NotImplementedError

    def _goal_reached(self, x: float, y: float, th: float, t: float) -> bool:
        raise NotImplementedError

    def command(self, state: Any, t: float) -> tuple[float, float]:
        """Body command ``(v m/s, omega rad/s)`` for the robot at ``state`` at time ``t``;
        to be applied for one step ``dt``."""
        if self.done:
            return 0.0, 0.0
        x, y, th = _state(state)
        if not self.stopping:
            if self._goal_reached(x, y, th, t):
                self.stopping = True
                self.reached = True
            elif t > self.reference.total_time + self.settle_time:
                self.stopping = True
        if self.stopping:
            v, w = 0.0, 0.0
        else:
            v, w = self._raw(x, y, th, t)
            v, w = self.drive.saturate(v, w)
        v, w = self.drive.accel_limit(v, w, self._prev[0], self._prev[1], self.dt)
        self._prev = (v, w)
        if self.stopping and v == 0.0 and w == 0.0:
            self.done = True
            if self.reached:
                self.arrival_time = t
        return v, w


class Kanayama(Controller):
    """Feedforward from the profile + Kanayama (1990) feedback on the robot-frame error.

    With ``e_x, e_y`` the reference position in the robot frame and ``e_th = theta_r -
    theta``::

        v     = v_r cos(e_th) + kx e_x
        omega = omega_r + v_r (ky e_y + kth sin(e_th)) + k0 sin(e_th)

    Defaults ``kx = 10 1/s``, ``ky = 64 1/m^2``, ``kth = 16 1/m`` (Kanayama's values; the
    lateral loop is critically damped, ``kth = 2 sqrt(ky)``, natural frequency ``8 v_r``
    rad/s) and ``k0 = 3 1/s`` (heading feedback that also acts at ``v_r = 0``, i.e. in
    turns in place and at the goal).  ``|kx e_x|`` is kept below ``sqrt(a_max |e_x|)`` (the
    position loop can always brake in time), and ``v`` never exceeds
    ``max(v_r, V(s_robot))``, the profile's speed at the robot's own arc length, so a robot
    lagging after a saturated stretch brakes on the profile's curve instead of late.
    Goal: reference finished, position within ``goal_tol``, heading within
    ``heading_tol``.
    """

    name = "kanayama"

    def __init__(self, reference, drive=None, dt=0.02, *, kx: float = 10.0, ky: float = 64.0,
                 kth: float = 16.0, k0: float = 3.0, **options):
        super().__init__(reference, drive, dt, **options)
        self.kx, self.ky, self.kth, self.k0 = float(kx), float(ky), float(kth), float(k0)
        # |kx e_x| <= sqrt(2 (a_max / 2) |e_x|): the position loop can always brake in time
        self._fb_limit = math.sqrt(self.drive.a_max)

    def _goal_reached(self, x, y, th, t):
        if t < self.reference.total_time:
            return False
        gx, gy, gth = self.reference.goal
        return (math.hypot(gx - x, gy - y) <= self.goal_tol
                and abs(wrap_angle(gth - th)) <= self.heading_tol)

    def _raw(self, x, y, th, t):
        ref = self.reference
        xr, yr, thr, _, _, sr = ref.at_s(t)
        # feedforward = mean reference velocity over the coming step (the command is held
        # for dt, so the value at mid-step is exact for constant acceleration)
        _, _, _, vr, wr = ref.at(t + 0.5 * self.dt)
        c, s = math.cos(th), math.sin(th)
        dx, dy = xr - x, yr - y
        ex = c * dx + s * dy
        ey = -s * dx + c * dy
        se = math.sin(thr - th)
        ce = math.cos(thr - th)
        fx = self.kx * ex
        lim = self._fb_limit * math.sqrt(abs(ex))  # braking envelope of the x loop
        if abs(fx) > lim:
            fx = math.copysign(lim, ex)
        v = vr * ce + fx
        # braking envelope: never faster than the profile allows at the robot's own arc
        # length (mid-step), unless the reference itself is faster.  A robot that lags
        # after a saturated stretch thus brakes on the profile's curve, not late.
        env = ref.speed_at_s(sr - ex + 0.5 * self._prev[0] * self.dt)
        if v > env and v > vr:
            v = max(env, vr)
        w = wr + vr * (self.ky * ey + self.kth * se) + self.k0 * se
        return v, w


class PurePursuit(Controller):
    """Pure pursuit with adaptive look-ahead; speed from the profile at the robot's place.

    Look-ahead ``L = clip(l_min + l_gain |v|, l_min, l_max)`` (defaults 0.06 m, 0.5 s,
    0.6 m) along the path from the robot's projection; past the end of a leg the target
    runs on along the leg's end tangent.  Curvature ``kappa = 2 y_t / (x_t^2 + y_t^2)``
    (target in the robot frame), speed ``max(v_profile(s), creep)`` (``creep`` 0.03 m/s),
    ``omega = kappa v``.  At a corner of the profile (a turn in place) and at the goal the
    robot stops within ``stop_tol`` (0.003 m) of the point, or on passing it; at a corner
    it then turns in place on the braking curve
    ``omega = sign(e) min(omega_max, sqrt(2 * 0.8 alpha_max |e|), k_turn |e|)``
    (``k_turn`` 8 1/s) until the heading error is within ``heading_tol``.
    """

    name = "pure_pursuit"

    def __init__(self, reference, drive=None, dt=0.02, *, l_min: float = 0.06,
                 l_gain: float = 0.5, l_max: float = 0.6, creep: float = 0.03,
                 k_turn: float = 8.0, stop_tol: float = 0.003, **options):
        super().__init__(reference, drive, dt, **options)
        self.stop_tol = float(stop_tol)
        self.l_min, self.l_gain, self.l_max = float(l_min), float(l_gain), float(l_max)
        self.creep, self.k_turn = float(creep), float(k_turn)
        ref = reference
        S, T = ref._S, ref._T
        # legs: maximal runs of moving pieces; between legs a turn in place
        self._legs: list[tuple[int, int]] = []  # (first entry, last entry)
        self._turn_to: list[float | None] = []  # heading to turn to before the leg
        k, n = 0, len(S)
        pending: float | None = None
        while k < n - 1:
            if S[k + 1] == S[k]:
                if T[k + 1] > T[k]:
                    pending = ref._H[k + 1]
                k += 1
                continue
            j = k
            while j < n - 1 and S[j + 1] > S[j]:
                j += 1
            self._legs.append((k, j))
            self._turn_to.append(pending)
            pending = None
            k = j
        self._final_turn = pending
        self._leg = 0
        self._piece = self._legs[0][0] if self._legs else 0
        self._turning = bool(self._legs) and self._turn_to[0] is not None
        self._finished = not self._legs
        self._v = 0.0

    def _goal_reached(self, x, y, th, t):
        return self._finished

    def _turn(self, th, target):
        e = wrap_angle(target - th)
        if abs(e) <= self.heading_tol:
            return None
        d = self.drive
        w = min(d.omega_max, math.sqrt(1.6 * d.alpha_max * abs(e)), self.k_turn * abs(e))
        return 0.0, math.copysign(w, e)

    def _raw(self, x, y, th, t):
        ref = self.reference
        if self._turning:
            cmd = self._turn(th, self._turn_to[self._leg])
            if cmd is not None:
                return cmd
            self._turning = False
        a, b = self._legs[self._leg]
        S, X, Y, V = ref._S, ref._X, ref._Y, ref._V
        # project onto the leg near the last piece
        best, best_d2, best_f = self._piece, math.inf, 0.0
        for k in range(max(a, self._piece - 1), min(b, self._piece + 12)):
            px, py = X[k], Y[k]
            qx, qy = X[k + 1] - px, Y[k + 1] - py
            L2 = qx * qx + qy * qy
            f = ((x - px) * qx + (y - py) * qy) / L2
            f = 0.0 if f < 0.0 else (1.0 if f > 1.0 else f)
            ex, ey = px + f * qx - x, py + f * qy - y
            d2 = ex * ex + ey * ey
            if d2 < best_d2:
                best, best_d2, best_f = k, d2, f
        self._piece = best
        s_proj = S[best] + best_f * (S[best + 1] - S[best])
        # the leg end: stop there (goal or corner)
        hx, hy = math.cos(ref._H[b]), math.sin(ref._H[b])
        to_end = (X[b] - x) * hx + (Y[b] - y) * hy
        near_end = S[b] - s_proj <= self.goal_tol + 1e-9
        if near_end and (math.hypot(X[b] - x, Y[b] - y) <= self.stop_tol or to_end <= 0.0):
            if self._leg + 1 < len(self._legs):
                self._leg += 1
                self._piece = self._legs[self._leg][0]
                self._turning = self._turn_to[self._leg] is not None
                return 0.0, 0.0
            self._finished = True
            return 0.0, 0.0
        # speed from the profile (u = v^2 linear in s on a piece) half a step ahead: the
        # command is held for dt, so this is the mean speed over the step
        sm = s_proj + 0.5 * self._v * self.dt
        k = best
        while k < b - 1 and S[k + 1] < sm:
            k += 1
        f = min(max((sm - S[k]) / (S[k + 1] - S[k]), 0.0), 1.0)
        u0, u1 = V[k] ** 2, V[k + 1] ** 2
        v = math.sqrt(max(u0 + f * (u1 - u0), 0.0))
        v = max(v, self.creep)
        # look-ahead target
        L = min(max(self.l_min + self.l_gain * abs(self._v), self.l_min), self.l_max)
        st = s_proj + L
        if st >= S[b]:
            over = st - S[b]
            tx, ty = X[b] + over * hx, Y[b] + over * hy
        else:
            k = best
            while S[k + 1] < st:
                k += 1
            f = (st - S[k]) / (S[k + 1] - S[k])
            tx, ty = X[k] + f * (X[k + 1] - X[k]), Y[k] + f * (Y[k + 1] - Y[k])
        c, s = math.cos(th), math.sin(th)
        dx, dy = tx - x, ty - y
        lx = c * dx + s * dy
        ly = -s * dx + c * dy
        kappa = 2.0 * ly / (lx * lx + ly * ly)
        self._v = v
        return v, kappa * v


#: name -> factory(reference, drive, dt, **options) -> Controller
CONTROLLERS: dict[str, Callable[..., Controller]] = {
    "kanayama": Kanayama,
    "pure_pursuit": PurePursuit,
}


def make_controller(name: str, reference: Reference, drive: Any = None, dt: float = 0.02,
                    **options: Any) -> Controller:
    """Instantiate a registered controller by name."""
    try:
        factory = CONTROLLERS[name]
    except KeyError:
        raise InputError(
            f"controller: expected one of {sorted(CONTROLLERS)}, found {name!r}"
        ) from None
    return factory(reference, drive, dt, **options)


# ---------------------------------------------------------------------- closed loop
def cross_track_error(xy: object, path: object) -> np.ndarray:
    """Distance (m) from each point of ``xy`` (T, 2) to the polyline ``path`` (P, 2)."""
    q = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    p = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    if len(p) > 1:
        p = p[np.concatenate([[True], np.any(np.diff(p, axis=0) != 0.0, axis=1)])]
    if len(p) == 1:
        return np.hypot(q[:, 0] - p[0, 0], q[:, 1] - p[0, 1])
    return np.asarray(shapely.distance(shapely.points(q), shapely.LineString(p)),
                      dtype=np.float64)


@dataclass(frozen=True, eq=False)
class TrackLog:
    """Closed-loop log, one row per step (state at ``t`` and the command applied from ``t``).

    ``t`` s, ``x, y`` m, ``theta`` rad, ``v`` m/s, ``omega`` rad/s, ``wl, wr`` wheel speeds
    rad/s, ``cross_track`` m (distance to the path polyline).  ``reached``: the goal
    condition held; ``arrival_time``: time the robot came to rest at the goal (NaN if
    never); ``wall_seconds``: simulation run time.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    wl: np.ndarray
    wr: np.ndarray
    cross_track: np.ndarray
    reached: bool
    arrival_time: float
    profile: Profile
    controller: str
    wall_seconds: float

    @property
    def final_pose(self) -> Pose:
        return Pose(float(self.x[-1]), float(self.y[-1]), float(self.theta[-1]))

    @property
    def max_cross_track(self) -> float:
        return float(np.max(self.cross_track))

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return float(self.t[-1]) / max(self.wall_seconds, 1e-12)


def track(points: Any, drive: Any = None, controller: str = "kanayama", dt: float = 0.02,
          t_max: float | None = None, *, profile: Profile | None = None, start: Any = None,
          hold: float = 0.0, **controller_options: Any) -> TrackLog:
    """Drive the robot along ``points`` (N, 2) with a registered controller.

    The profile is :func:`velocity_profile` of the points (unless given; with
    ``start_heading`` from ``start``, so a robot facing elsewhere first turns in place).
    The robot starts at rest at ``start`` (a :class:`Pose` or ``(x, y, theta)``; default
    the path start with the path heading).  The loop ends ``hold`` s after the robot has
    come to rest at the goal, or at ``t_max`` (default ``2 total_time + 10`` s).  Each step
    applies the command for ``dt`` with the exact arc of
    :func:`prfplan.robot.model.unicycle_step`.
    """
    wall0 = time.perf_counter()
    if profile is None:
        d = as_drive(drive)
        heading = None if start is None else _state(start)[2]
        profile = velocity_profile(points, d, start_heading=heading)
    else:
        d = profile.drive if drive is None else DiffDrive.from_robot(drive)
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise InputError(f"dt: expected a positive finite time step, found {dt!r}")
    ref = Reference(profile)
    ctrl = make_controller(controller, ref, d, dt, **controller_options)
    if t_max is None:
        t_max = 2.0 * profile.total_time + 10.0
    n_max = int(math.ceil(t_max / dt)) + 1
    if start is None:
        x, y, th = ref.start
    else:
        x, y, th = _state(start)
    rows_t, rows_x, rows_y, rows_th, rows_v, rows_w = [], [], [], [], [], []
    command = ctrl.command
    hold_until = math.inf
    for i in range(n_max):
        t = i * dt
        v, w = command((x, y, th), t)
        rows_t.append(t)
        rows_x.append(x)
        rows_y.append(y)
        rows_th.append(th)
        rows_v.append(v)
        rows_w.append(w)
        if ctrl.done:
            if hold_until == math.inf:
                hold_until = t + hold
            if t >= hold_until - 1e-12:
                break
        x, y, th = arc_step(x, y, th, v, w, dt)
    T = np.array(rows_t)
    X, Y, TH = np.array(rows_x), np.array(rows_y), np.array(rows_th)
    Vv, Ww = np.array(rows_v), np.array(rows_w)
    wl, wr = d.body_to_wheels(Vv, Ww)
    path = profile.xy
    cte = cross_track_error(np.column_stack([X, Y]), path)
    wall = time.perf_counter() - wall0
    return TrackLog(
        t=frozen_array(T), x=frozen_array(X), y=frozen_array(Y), theta=frozen_array(TH),
        v=frozen_array(Vv), omega=frozen_array(Ww), wl=frozen_array(wl), wr=frozen_array(wr),
        cross_track=frozen_array(cte),
        reached=ctrl.reached, arrival_time=float(ctrl.arrival_time), profile=profile,
        controller=controller, wall_seconds=wall,
    )
