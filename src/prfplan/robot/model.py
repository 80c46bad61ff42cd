"""Differential-drive (two-wheeled) robot model: limits, wheel <-> body maps, exact step.

Conventions: world frame x right, y up, metres, radians; heading ``theta`` measured
counter-clockwise from +x.  Wheel speeds are *angular* (rad/s), positive = forward.

With track width ``b`` and wheel radius ``r``::

    v     = r (w_l + w_r) / 2          w_r = (v + omega b / 2) / r
    omega = r (w_r - w_l) / b          w_l = (v - omega b / 2) / r

The body speed limit on a straight line is ``v_max = r * max_wheel_speed`` and the turn
rate limit in place is ``omega_max = 2 r max_wheel_speed / b``.

Everything here is pure: no global state, every function returns new values.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, TypeVar

import numpy as np

from prfplan.errors import InputError, finite_number

__all__ = [
    "DEFAULT_ROBOT",
    "DiffDrive",
    "Pose",
    "arc_step",
    "as_drive",
    "positive_finite",
    "step",
    "unicycle_step",
    "wrap_angle",
]

_TWO_PI = 2.0 * math.pi
#: a float, or an array of floats (broadcasting helpers keep the kind they are given)
FloatOrArray = TypeVar("FloatOrArray", float, np.ndarray)

#: Defaults of the scenario's ``robot`` keys that concern the drive (SPEC.md section 3).
DEFAULT_ROBOT = {
    "track": 0.30,
    "wheel_radius": 0.05,
    "max_wheel_speed": 10.0,
    "max_wheel_accel": 20.0,
    "radius": 0.15,
}


def positive_finite(name: str, value: object) -> float:
    """``value`` as a float if it is a positive finite (non-bool) number, else
    :class:`~prfplan.errors.InputError` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{name}: expected a positive finite number, found {value!r}")
    x = float(value)
    if not (math.isfinite(x) and x > 0.0):
        raise InputError(f"{name}: expected a positive finite number, found {value!r}")
    return x


@dataclass(frozen=True)
class Pose:
    """A planar pose: position (m) and heading (rad, CCW from +x)."""

    x: float
    y: float
    theta: float

    def as_array(self) -> np.ndarray:
        return np.array([self.x, self.y, self.theta], dtype=np.float64)

    @classmethod
    def from_array(cls, a: Any) -> Pose:
        a = np.asarray(a, dtype=np.float64)
        if a.shape != (3,):
            raise InputError(f"pose: expected shape (3,), found {a.shape}")
        return cls(float(a[0]), float(a[1]), float(a[2]))


@dataclass(frozen=True)
class DiffDrive:
    """Differential drive: geometry and wheel limits (positive and finite; the footprint
    ``radius`` may be 0, a point robot).

    ``track`` (m) distance between the wheels, ``wheel_radius`` (m), ``max_wheel_speed``
    (rad/s), ``max_wheel_accel`` (rad/s^2), ``radius`` (m) footprint circle.
    """

    track: float = DEFAULT_ROBOT["track"]
    wheel_radius: float = DEFAULT_ROBOT["wheel_radius"]
    max_wheel_speed: float = DEFAULT_ROBOT["max_wheel_speed"]
    max_wheel_accel: float = DEFAULT_ROBOT["max_wheel_accel"]
    radius: float = DEFAULT_ROBOT["radius"]

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            checked = (finite_number(value, "radius", minimum=0.0, open_min=False)
                       if f.name == "radius" else positive_finite(f.name, value))
            object.__setattr__(self, f.name, checked)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_robot(cls, obj: object) -> DiffDrive:
        """Build from the scenario's robot: any object with attributes ``track,
        wheel_radius, max_wheel_speed, max_wheel_accel, radius`` (all required), or a
        mapping with those keys (missing keys take the documented defaults)."""
        if isinstance(obj, DiffDrive):
            return obj
        values: dict[str, Any] = {}
        for name in DEFAULT_ROBOT:
            if isinstance(obj, Mapping):
                values[name] = obj.get(name, DEFAULT_ROBOT[name])
            elif hasattr(obj, name):
                values[name] = getattr(obj, name)
            else:
                raise InputError(
                    f"{name}: expected robot attribute {name!r}, found {type(obj).__name__} "
                    "without it"
                )
        return cls(**values)

    # ------------------------------------------------------------------ derived limits
    @property
    def v_max(self) -> float:
        """Top straight-line body speed (m/s): ``wheel_radius * max_wheel_speed``."""
        return self.wheel_radius * self.max_wheel_speed

    @property
    def a_max(self) -> float:
        """Top straight-line body acceleration (m/s^2): ``wheel_radius * max_wheel_accel``."""
        return self.wheel_radius * self.max_wheel_accel

    @property
    def omega_max(self) -> float:
        """Top turn rate in place (rad/s)."""
        return 2.0 * self.wheel_radius * self.max_wheel_speed / self.track

    @property
    def alpha_max(self) -> float:
        """Top angular acceleration in place (rad/s^2)."""
        return 2.0 * self.wheel_radius * self.max_wheel_accel / self.track

    # ------------------------------------------------------------------ kinematics
    def wheels_to_body(self, wl: Any, wr: Any) -> tuple[Any, Any]:
        """Wheel angular speeds (rad/s) -> body ``(v m/s, omega rad/s)``; arrays broadcast."""
        r = self.wheel_radius
        return 0.5 * r * (wl + wr), r * (wr - wl) / self.track

    def body_to_wheels(self, v: Any, omega: Any) -> tuple[Any, Any]:
        """Body ``(v, omega)`` -> wheel angular speeds ``(w_l, w_r)`` (rad/s)."""
        half = 0.5 * self.track * omega
        r = self.wheel_radius
        return (v - half) / r, (v + half) / r

    def saturate(self, v: Any, omega: Any) -> tuple[Any, Any]:
        """Scale ``(v, omega)`` by one factor in (0, 1] so that both wheels are within
        ``max_wheel_speed``; the curvature ``omega / v`` (and the turn direction) is kept.
        Scalars take a fast path; arrays are handled elementwise."""
        if isinstance(v, float) and isinstance(omega, float) or (
            np.ndim(v) == 0 and np.ndim(omega) == 0
        ):
            v = float(v)
            omega = float(omega)
            half = 0.5 * self.track * abs(omega)
            peak = (abs(v) + half) / self.wheel_radius  # = max(|w_l|, |w_r|)
            if peak > self.max_wheel_speed:
                k = self.max_wheel_speed / peak
                return v * k, omega * k
            return v, omega
        v = np.asarray(v, dtype=np.float64)
        omega = np.asarray(omega, dtype=np.float64)
        peak = (np.abs(v) + 0.5 * self.track * np.abs(omega)) / self.wheel_radius
        limit = self.max_wheel_speed
        k = np.where(peak > limit, limit / np.maximum(peak, 1e-300), 1.0)
        return v * k, omega * k

    def accel_limit(self, v: float, omega: float, v_prev: float, omega_prev: float,
                    dt: float) -> tuple[float, float]:
        """Limit the change of the wheel speeds over ``dt`` to ``max_wheel_accel * dt``.

        First tries to keep the requested curvature: the command is scaled by the
        factor ``lam >= 0`` closest to 1 for which both wheels stay within the
        acceleration (and speed) limits.  When no such factor exists (e.g. from a turn in
        place to a straight line), the wheels move from the previous speeds towards the
        requested ones by one common fraction (the largest allowed).  If the requested and
        previous commands are within the speed limits, so is the result.  Scalars only.
        """
        dw = self.max_wheel_accel * float(dt)
        wmax = self.max_wheel_speed
        r = self.wheel_radius
        half = 0.5 * self.track
        dl = (v - half * omega) / r
        dr = (v + half * omega) / r
        pl = (v_prev - half * omega_prev) / r
        pr = (v_prev + half * omega_prev) / r
        if abs(dl - pl) <= dw and abs(dr - pr) <= dw:
            return v, omega
        lo, hi = 0.0, math.inf
        for d, p in ((dl, pl), (dr, pr)):
            if abs(d) < 1e-12:  # (near) zero request: the factor cannot move this wheel
                if abs(p) > dw:
                    lo, hi = 1.0, 0.0  # infeasible
                continue
            a = (p - dw) / d
            b = (p + dw) / d
            if a > b:
                a, b = b, a
            s = wmax / abs(d)
            lo = max(lo, a, -s)
            hi = min(hi, b, s)
        if lo <= hi and math.isfinite(lo):
            lam = min(max(1.0, lo), hi)
            return v * lam, omega * lam
        gap = max(abs(dl - pl), abs(dr - pr))
        f = min(1.0, dw / gap)
        wl = pl + (dl - pl) * f
        wr = pr + (dr - pr) * f
        return 0.5 * r * (wl + wr), r * (wr - wl) / self.track

    def step(self, state: Any, wl: Any, wr: Any, dt: float) -> Any:
        """Exact pose after ``dt`` s at constant wheel speeds (see :func:`step`)."""
        return step(self, state, wl, wr, dt)


def as_drive(drive: object | None) -> DiffDrive:
    """``drive`` as a :class:`DiffDrive` (:meth:`DiffDrive.from_robot`); ``None``: the
    default robot."""
    return DiffDrive() if drive is None else DiffDrive.from_robot(drive)


def wrap_angle(angle: FloatOrArray) -> FloatOrArray:
    """``angle`` (rad) wrapped into ``[-pi, pi)`` (a float or an array, elementwise)."""
    return (angle + math.pi) % _TWO_PI - math.pi


def _sinc(u: Any) -> Any:
    """sin(u)/u, accurate near 0 (scalar or array)."""
    if np.ndim(u) == 0:
        u = float(u)
        if abs(u) < 1e-4:
            return 1.0 - u * u / 6.0
        return math.sin(u) / u
    return np.sinc(np.asarray(u) / np.pi)


def unicycle_step(state: Any, v: Any, omega: Any, dt: float) -> Any:
    """Exact integration of the unicycle ``x' = v cos th, y' = v sin th, th' = omega`` for
    constant ``(v, omega)`` over ``dt``: the robot moves along a circular arc (a segment
    when ``omega == 0``).  The chord is ``v dt sinc(omega dt / 2)`` at the mid-heading
    ``theta + omega dt / 2``, which has no singularity at ``omega -> 0``.

    ``state``: a :class:`Pose` (returns a Pose) or an array ``(..., 3)`` of
    ``(x, y, theta)`` (returns a new array; ``v``, ``omega`` broadcast against it).
    """
    if isinstance(state, Pose):
        x, y, th = arc_step(state.x, state.y, state.theta, float(v), float(omega), float(dt))
        return Pose(x, y, th)
    s = np.asarray(state, dtype=np.float64)
    if s.shape[-1:] != (3,):
        raise InputError(f"state: expected shape (..., 3), found {s.shape}")
    half = 0.5 * np.asarray(omega, dtype=np.float64) * dt
    mid = s[..., 2] + half
    chord = np.asarray(v, dtype=np.float64) * dt * _sinc(np.asarray(half))
    out = np.empty(np.broadcast_shapes(s.shape, np.shape(mid) + (3,)), dtype=np.float64)
    out[..., 0] = s[..., 0] + chord * np.cos(mid)
    out[..., 1] = s[..., 1] + chord * np.sin(mid)
    out[..., 2] = s[..., 2] + 2.0 * half
    return out


def arc_step(x: float, y: float, th: float, v: float, omega: float,
             dt: float) -> tuple[float, float, float]:
    """Pose ``(x, y, theta)`` after ``dt`` s at constant ``(v m/s, omega rad/s)``: the
    float-only fast path of :func:`unicycle_step` (used by the closed loops)."""
    half = 0.5 * omega * dt
    if abs(half) < 1e-4:
        k = 1.0 - half * half / 6.0
    else:
        k = math.sin(half) / half
    chord = v * dt * k
    mid = th + half
    return x + chord * math.cos(mid), y + chord * math.sin(mid), th + 2.0 * half


def step(drive: DiffDrive, state: Any, wl: Any, wr: Any, dt: float) -> Any:
    """Pose after ``dt`` s with constant wheel speeds ``(wl, wr)`` rad/s (exact arc)."""
    v, omega = drive.wheels_to_body(wl, wr)
    return unicycle_step(state, v, omega, dt)
