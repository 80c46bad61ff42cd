"""Minimum-time velocity profile of a differential-drive robot along a planar path.

Model (``b`` track, ``r`` wheel radius, ``W`` wheel speed limit, ``A`` wheel angular
acceleration limit, ``v_max = r W``, ``R = r A``).  Moving forward at speed ``v >= 0`` on
curvature ``kappa``, the wheels turn at ``w = v (1 +- kappa b / 2) / r``.

* **Speed.**  Both wheels within ``W``  <=>  ``v (1 + |kappa| b / 2) <= v_max``.
* **Acceleration.**  ``r dw/dt = a (1 +- kappa b/2) +- (b/2) kappa' v^2`` with
  ``a = dv/dt`` and ``kappa' = dkappa/ds``.  We do *not* neglect the ``kappa'`` term; we
  bound it conservatively by the triangle inequality: on every piece between two profile
  entries (curvature linear in ``s`` there, speed linear in time) we require

      |a| g + c u_hi <= R,   g = 1 + (b/2) max|kappa|,  c = (b/2) |dkappa/ds|,

  with ``u_hi`` the larger squared speed of the piece.  This implies both wheels'
  accelerations are within ``A`` everywhere on the piece.  It also caps the speed at
  ``v^2 <= R / c`` where the curvature changes fast.

The input path is linear interpolation between samples: arc length ``s`` (chords) and a
discrete curvature (Menger curvature ``2 sin(turn) / |p[i+1] - p[i-1]|``, exact for
samples of a circle) interpolated linearly in ``s``.  A sample where the path turns by
more than ``corner_angle`` is a **corner**: the robot stops there (``v = 0``) and turns in
place with both wheels at the bang-bang optimum (:func:`turn_in_place_time`).

Algorithm: speed caps at the samples, a forward pass (accelerate) and a backward pass
(decelerate) in ``u = v^2`` with the closed-form per-piece bound above, and inside each
segment the peak between the two passes is inserted as an extra entry (so a straight
line of two points gives the exact trapezoid/triangle).  Times by trapezoidal
integration ``dt = 2 ds / (v_i + v_{i+1})``, exact for constant acceleration, which is
what the pieces are.  A turn in place adds two entries at the same ``s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from prfplan.errors import InputError
from prfplan.robot.model import DiffDrive, as_drive, wrap_angle

__all__ = [
    "DEFAULT_CORNER_ANGLE",
    "PathGeometry",
    "Profile",
    "bang_bang_state",
    "bang_bang_time",
    "frozen_array",
    "path_geometry",
    "sample_profile",
    "traversal_time",
    "turn_in_place_time",
    "velocity_profile",
]

#: A sample turning the path by more than this (rad) is a corner (stop, turn in place).
DEFAULT_CORNER_ANGLE = math.pi / 4


def frozen_array(a: object) -> np.ndarray:
    """A read-only contiguous float64 copy (or view) of ``a``."""
    out = np.ascontiguousarray(a, dtype=np.float64)
    out.setflags(write=False)
    return out


# ---------------------------------------------------------------------- bang-bang helpers
def bang_bang_time(distance: float, v_max: float, a_max: float) -> float:
    """Rest-to-rest minimum time over ``distance`` with ``|v| <= v_max``, ``|a| <= a_max``."""
    d = abs(float(distance))
    if d >= v_max * v_max / a_max:
        return d / v_max + v_max / a_max
    return 2.0 * math.sqrt(d / a_max)


def bang_bang_state(distance: float, v_max: float, a_max: float,
                    tau: float) -> tuple[float, float]:
    """Position and speed at time ``tau`` of the rest-to-rest bang-bang over ``distance``."""
    d = abs(distance)
    if d == 0.0:
        return 0.0, 0.0
    if d >= v_max * v_max / a_max:
        t1 = v_max / a_max
        peak = v_max
        total = d / v_max + t1
    else:
        t1 = math.sqrt(d / a_max)
        peak = a_max * t1
        total = 2.0 * t1
    tau = min(max(tau, 0.0), total)
    if tau <= t1:
        q, w = 0.5 * a_max * tau * tau, a_max * tau
    elif tau <= total - t1:
        q, w = 0.5 * peak * t1 + peak * (tau - t1), peak
    else:
        rest = total - tau
        q, w = d - 0.5 * a_max * rest * rest, a_max * rest
    sign = 1.0 if distance >= 0 else -1.0
    return sign * q, sign * w


def turn_in_place_time(angle: float, drive: object = None) -> float:
    """Minimum time (s) to turn in place by ``angle`` rad from rest to rest.

    Each wheel rotates by ``|angle| b / (2 r)`` (opposite senses) under its speed and
    acceleration limits (bang-bang, triangular or trapezoidal)."""
    d = as_drive(drive)
    wheel_angle = abs(float(angle)) * d.track / (2.0 * d.wheel_radius)
    return bang_bang_time(wheel_angle, d.max_wheel_speed, d.max_wheel_accel)


# ---------------------------------------------------------------------- path geometry
@dataclass(frozen=True, eq=False)
class PathGeometry:
    """Samples of a path: arc length, curvature, headings in/out, turn at each sample."""

    points: np.ndarray  # (P, 2), consecutive duplicates removed
    s: np.ndarray  # (P,) m
    kappa: np.ndarray  # (P,) 1/m, 0 at corners
    heading_in: np.ndarray  # (P,) rad, unwrapped
    heading_out: np.ndarray  # (P,) rad; != heading_in only at corners
    corner: np.ndarray  # (P,) bool


def _as_points(points: object) -> np.ndarray:
    try:
        p = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"points: expected an (N, 2) array of floats, found {points!r}") from exc
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 1:
        raise InputError(f"points: expected shape (N, 2) with N >= 1, found {p.shape}")
    if not np.all(np.isfinite(p)):
        raise InputError("points: expected finite coordinates, found NaN or inf")
    return p


def path_geometry(points: object, corner_angle: float = DEFAULT_CORNER_ANGLE) -> PathGeometry:
    """Arc length, discrete curvature and headings of a polyline (see module doc)."""
    p = _as_points(points)
    scale = max(1.0, float(np.max(np.abs(p))))
    keep = np.ones(len(p), dtype=bool)
    if len(p) > 1:
        keep[1:] = np.hypot(*np.diff(p, axis=0).T) > 1e-12 * scale
    p = p[keep]
    n = len(p)
    if n == 1:
        z = np.zeros(1)
        return PathGeometry(frozen_array(p), frozen_array(z), frozen_array(z), frozen_array(z),
                            frozen_array(z), np.zeros(1, dtype=bool))
    d = np.diff(p, axis=0)
    ds = np.hypot(d[:, 0], d[:, 1])
    s = np.concatenate([[0.0], np.cumsum(ds)])
    seg = np.arctan2(d[:, 1], d[:, 0])
    turn = wrap_angle(np.diff(seg))  # (n-2,) turn at interior samples
    turn[np.abs(turn) < 1e-10] = 0.0  # rounding noise of collinear samples
    seg_u = np.concatenate([[seg[0]], seg[0] + np.cumsum(turn)])  # unwrapped segment headings
    corner = np.zeros(n, dtype=bool)
    corner[1:-1] = np.abs(turn) > corner_angle
    kappa = np.zeros(n)
    if n > 2:
        chord = np.hypot(*(p[2:] - p[:-2]).T)
        kappa[1:-1] = np.where(corner[1:-1], 0.0, 2.0 * np.sin(turn) / np.maximum(chord, 1e-300))
        kappa[0] = 0.0 if corner[1] else kappa[1]
        kappa[-1] = 0.0 if corner[-2] else kappa[-2]
    h_in = np.empty(n)
    h_out = np.empty(n)
    h_in[0] = h_out[0] = seg_u[0]
    h_in[-1] = h_out[-1] = seg_u[-1]
    if n > 2:
        h_in[1:-1] = np.where(corner[1:-1], seg_u[:-1], seg_u[:-1] + 0.5 * turn)
        h_out[1:-1] = np.where(corner[1:-1], seg_u[1:], h_in[1:-1])
    corner.setflags(write=False)
    return PathGeometry(frozen_array(p), frozen_array(s), frozen_array(kappa), frozen_array(h_in),
                        frozen_array(h_out), corner)


# ---------------------------------------------------------------------- the profile
@dataclass(frozen=True, eq=False)
class Profile:
    """A time-parameterised path (arrays of equal length E, one per *entry*).

    ``s`` arc length (m, non-decreasing; repeated where the robot turns in place),
    ``v`` speed (m/s), ``t`` time (s, non-decreasing), ``kappa`` curvature (1/m),
    ``omega = kappa v`` (rad/s), ``heading`` (rad, unwrapped), ``xy`` positions (E, 2)
    or ``None`` when the profile was built from ``(s, kappa)``.  Between consecutive
    entries with ``s[k] < s[k+1]`` the acceleration is constant; between entries with
    equal ``s`` the robot turns in place (bang-bang) from ``heading[k]`` to
    ``heading[k+1]``.  ``total_time`` = ``t[-1]``.
    """

    s: np.ndarray
    v: np.ndarray
    t: np.ndarray
    kappa: np.ndarray
    omega: np.ndarray
    heading: np.ndarray
    xy: np.ndarray | None
    total_time: float
    drive: DiffDrive

    @property
    def length(self) -> float:
        return float(self.s[-1])

    @property
    def turn_time(self) -> float:
        """Time spent turning in place (s)."""
        dt = np.diff(self.t)
        return float(np.sum(dt[np.diff(self.s) == 0.0]))


def _u_reach(u0: float, length: float, g: float, c: float, R: float) -> float:
    """Largest u1 >= u0 reachable over ``length`` under ``(u1-u0) g/(2 L) + c u1 <= R``."""
    return (2.0 * length * R + u0 * g) / (g + 2.0 * length * c)


def _check_options(v_start: float, v_end: float, corner_angle: float, kappa: object,
                   turns: object) -> None:
    for name, val in (("v_start", v_start), ("v_end", v_end)):
        ok = isinstance(val, (int, float, np.integer, np.floating)) and not isinstance(val, bool)
        if not (ok and math.isfinite(float(val)) and float(val) >= 0.0):
            raise InputError(f"{name}: expected a finite speed >= 0, found {val!r}")
    if not (0.0 < float(corner_angle) <= math.pi):
        raise InputError(f"corner_angle: expected an angle in (0, pi], found {corner_angle!r}")
    if kappa is None and turns is not None:
        raise InputError("turns: expected only together with (s, kappa), found points")


@dataclass(frozen=True, eq=False)
class _Samples:
    """What the profile needs of a path: arc length ``s``, curvature ``k``, headings
    into / out of each sample (rad, unwrapped) and the points (``None`` for (s, kappa))."""

    s: np.ndarray
    k: np.ndarray
    h_in: np.ndarray
    h_out: np.ndarray
    points: np.ndarray | None


def _samples_of_points(path: object, corner_angle: float) -> _Samples:
    geo = path_geometry(path, corner_angle)
    return _Samples(geo.s, geo.kappa, geo.heading_in.copy(), geo.heading_out.copy(),
                    geo.points)


def _samples_of_curvature(path: object, kappa: object, turns: object) -> _Samples:
    try:
        s = np.asarray(path, dtype=np.float64)
        k = np.asarray(kappa, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"s, kappa: expected arrays of floats, found {path!r}") from exc
    if s.ndim != 1 or k.shape != s.shape or len(s) < 1:
        raise InputError(
            f"s, kappa: expected two 1-D arrays of equal length, found {s.shape}, {k.shape}"
        )
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(k))):
        raise InputError("s, kappa: expected finite values, found NaN or inf")
    if np.any(np.diff(s) <= 0.0):
        raise InputError("s: expected strictly increasing arc lengths, found a non-increase")
    tr = np.zeros_like(s) if turns is None else np.asarray(turns, dtype=np.float64)
    if tr.shape != s.shape or not np.all(np.isfinite(tr)):
        raise InputError(f"turns: expected finite shape {s.shape}, found {tr.shape}")
    s = s - s[0]
    ds = np.diff(s)
    h = np.concatenate([[0.0], np.cumsum(0.5 * (k[1:] + k[:-1]) * ds)])
    cum_turn = np.cumsum(tr)
    h_out = h + cum_turn
    h_in = h_out - tr
    return _Samples(s, k, h_in, h_out, None)


@dataclass(frozen=True, eq=False)
class _Pieces:
    """Per-piece constants of the acceleration bound (module doc) and the speed caps."""

    ds: np.ndarray  # (n-1,) m
    g: np.ndarray  # (n-1,) 1 + (b/2) max|kappa|
    c: np.ndarray  # (n-1,) (b/2) |dkappa/ds|
    cap_seg: np.ndarray  # (n-1,) squared speed cap of each piece
    cap: np.ndarray  # (n,) squared speed cap at each sample


def _pieces(sm: _Samples, turn: np.ndarray, d: DiffDrive, v_start: float,
            v_end: float) -> _Pieces:
    s, k = sm.s, sm.k
    n = len(s)
    half_b = 0.5 * d.track
    R = d.a_max
    vmax = d.v_max
    ds = np.diff(s)
    kabs = np.abs(k)
    g = 1.0 + half_b * np.maximum(kabs[:-1], kabs[1:])
    c = half_b * np.abs(np.diff(k)) / np.where(ds > 0, ds, 1.0)
    with np.errstate(divide="ignore"):
        cap_seg = np.minimum((vmax / g) ** 2, np.where(c > 0, R / np.where(c > 0, c, 1.0), np.inf))
    cap = np.full(n, vmax * vmax)
    if n > 1:
        cap[:-1] = np.minimum(cap[:-1], cap_seg)
        cap[1:] = np.minimum(cap[1:], cap_seg)
    cap[turn != 0.0] = 0.0
    cap[0] = min(cap[0], float(v_start) ** 2)
    cap[-1] = min(cap[-1], float(v_end) ** 2)
    return _Pieces(ds, g, c, cap_seg, cap)


def _reachable_speeds(pc: _Pieces, R: float) -> list[float]:
    """Squared speeds at the samples: the caps after a forward (accelerate) and a backward
    (decelerate) pass (plain floats: sequential by nature)."""
    u = pc.cap.tolist()
    dsl, gl, cl = pc.ds.tolist(), pc.g.tolist(), pc.c.tolist()
    n = len(u)
    for j in range(n - 1):
        reach = _u_reach(u[j], dsl[j], gl[j], cl[j], R)
        if reach < u[j + 1]:
            u[j + 1] = reach
    for j in range(n - 2, -1, -1):
        reach = _u_reach(u[j + 1], dsl[j], gl[j], cl[j], R)
        if reach < u[j]:
            u[j] = reach
    return u


def _piece_marks(a: float, b: float, L: float, g: float, c: float, cp: float, R: float,
                 tol: float) -> list[tuple[float, float]]:
    """Extra entries ``(distance into the piece, u)`` inside a piece of length ``L`` from
    squared speed ``a`` to ``b``: the peak between the passes, or the two ends of a cruise
    at the cap ``cp``; none when one pass decides the whole piece."""
    if not (_u_reach(a, L, g, c, R) > b + tol and _u_reach(b, L, g, c, R) > a + tol):
        return []
    sigma = (2.0 * L * (R - a * c) - (a - b) * g) / (4.0 * R - 2.0 * c * (a + b))
    sigma = min(max(sigma, 0.0), L)
    up = _u_reach(a, sigma, g, c, R)
    den = 2.0 * (R - c * cp)
    if up > cp and den > 0.0:
        s1 = g * (cp - a) / den
        s2 = L - g * (cp - b) / den
        return [(s1, cp), (s2, cp)]
    if up > max(a, b) + tol:
        return [(sigma, up)]
    return []


class _Entries:
    """The profile's entries as they are built: arc length, squared speed, curvature,
    heading and fractional sample index (for positions)."""

    def __init__(self) -> None:
        self.s: list[float] = []
        self.u: list[float] = []
        self.k: list[float] = []
        self.h: list[float] = []
        self.f: list[float] = []

    def add(self, sv: float, uv: float, kv: float, hv: float, fv: float) -> None:
        self.s.append(sv)
        self.u.append(uv)
        self.k.append(kv)
        self.h.append(hv)
        self.f.append(fv)


def _build_entries(sm: _Samples, turn: np.ndarray, pc: _Pieces, u: list[float],
                   d: DiffDrive) -> _Entries:
    """Nodes, in-piece peaks / cruise points and turn-in-place pairs."""
    R = d.a_max
    vmax = d.v_max
    n = len(sm.s)
    kl = sm.k.tolist()
    sl = sm.s.tolist()
    hin, hout = sm.h_in.tolist(), sm.h_out.tolist()
    dsl, gl, cl, capl = pc.ds.tolist(), pc.g.tolist(), pc.c.tolist(), pc.cap_seg.tolist()
    E = _Entries()
    tol = 1e-12 * (1.0 + vmax * vmax)
    for i in range(n):
        if turn[i] != 0.0:
            E.add(sl[i], u[i], kl[i], hin[i], float(i))
        E.add(sl[i], u[i], kl[i], hout[i], float(i))
        if i == n - 1:
            break
        L = dsl[i]
        marks = _piece_marks(u[i], u[i + 1], L, gl[i], cl[i], capl[i], R, tol)
        # skip points within 1e-6 (1 + s) of a sample: their arc length would lose
        # too many digits to keep the piece accelerations exact (and they gain nothing)
        edge = 1e-6 * (1.0 + abs(sl[i + 1]))
        for sig, uu in marks:
            if edge < sig < L - edge:
                f = sig / L
                E.add(sl[i] + sig, uu, kl[i] + f * (kl[i + 1] - kl[i]),
                      hout[i] + f * (hin[i + 1] - hout[i]), i + f)
        # the next node's "in" entry is added at the top of the loop
    return E


def _entry_times(s: np.ndarray, v: np.ndarray, h: np.ndarray, d: DiffDrive) -> np.ndarray:
    """Times (s) of the entries: trapezoidal on moving pieces (exact for constant
    acceleration), the bang-bang turn in place between entries at the same ``s``."""
    dS = np.diff(s)
    dT = np.empty_like(dS)
    mov = dS > 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        dT[mov] = 2.0 * dS[mov] / (v[:-1][mov] + v[1:][mov])
    dH = np.diff(h)
    wheel = d.track / (2.0 * d.wheel_radius)
    for idx in np.flatnonzero(~mov):
        dT[idx] = bang_bang_time(dH[idx] * wheel, d.max_wheel_speed, d.max_wheel_accel)
    return np.concatenate([[0.0], np.cumsum(dT)]) if len(dS) else np.zeros(1)


def _entry_positions(f_index: list[float], pts: np.ndarray) -> np.ndarray:
    """Positions (E, 2) of the entries, linear between the samples ``pts``."""
    f = np.array(f_index)
    i0 = np.minimum(np.floor(f).astype(np.int64), len(pts) - 1)
    i1 = np.minimum(i0 + 1, len(pts) - 1)
    w = (f - i0)[:, None]
    return frozen_array(pts[i0] * (1.0 - w) + pts[i1] * w)


def velocity_profile(
    path: object,
    drive: object = None,
    v_start: float = 0.0,
    v_end: float = 0.0,
    *,
    kappa: object = None,
    turns: object = None,
    start_heading: float | None = None,
    corner_angle: float = DEFAULT_CORNER_ANGLE,
) -> Profile:
    """Minimum-time speed profile along a path under the wheel limits of ``drive``.

    ``path``: points ``(S, 2)`` (curvature, corners and headings computed by
    :func:`path_geometry`), or arc lengths ``(S,)`` together with ``kappa`` ``(S,)``
    (and optionally ``turns`` ``(S,)``, signed turn-in-place angles at the samples).
    ``drive``: a :class:`DiffDrive` or anything :meth:`DiffDrive.from_robot` accepts
    (default robot when ``None``).  ``v_start``/``v_end`` (m/s) are clamped to the caps
    at the ends.  ``start_heading`` (rad): initial heading; when it differs from the
    path's, the profile starts at rest with a turn in place.  ``corner_angle`` (rad): a
    sample turning the polyline by more than this is a corner (stop, turn in place).
    """
    d = as_drive(drive)
    _check_options(v_start, v_end, corner_angle, kappa, turns)
    if kappa is None:
        sm = _samples_of_points(path, corner_angle)
    else:
        sm = _samples_of_curvature(path, kappa, turns)
    if start_heading is not None:
        delta = float(wrap_angle(sm.h_in[0] - float(start_heading)))
        sm.h_in[0] = sm.h_in[0] - delta
    turn = sm.h_out - sm.h_in
    pc = _pieces(sm, turn, d, v_start, v_end)
    u = _reachable_speeds(pc, d.a_max)
    E = _build_entries(sm, turn, pc, u, d)
    E_s = np.array(E.s)
    v = np.sqrt(np.maximum(np.array(E.u), 0.0))
    E_h = np.array(E.h)
    t = _entry_times(E_s, v, E_h, d)
    E_k = np.array(E.k)
    xy = None if sm.points is None else _entry_positions(E.f, sm.points)
    return Profile(
        s=frozen_array(E_s),
        v=frozen_array(v),
        t=frozen_array(t),
        kappa=frozen_array(E_k),
        omega=frozen_array(E_k * v),
        heading=frozen_array(E_h),
        xy=xy,
        total_time=float(t[-1]),
        drive=d,
    )


def sample_profile(profile: Profile, t: Any) -> tuple[Any, Any]:
    """Arc length and speed ``(s, v)`` at time(s) ``t`` (clamped to ``[0, total_time]``).

    Constant acceleration between entries: ``s = s_k + v_k tau + a tau^2 / 2``."""
    tt = np.clip(np.asarray(t, dtype=np.float64), 0.0, profile.total_time)
    T = profile.t
    k = np.clip(np.searchsorted(T, tt, side="right") - 1, 0, max(len(T) - 2, 0))
    if len(T) == 1:
        z = np.zeros_like(tt)
        return z + profile.s[0], z
    tau = tt - T[k]
    span = T[k + 1] - T[k]
    v0, v1 = profile.v[k], profile.v[k + 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.where(span > 0, (v1 - v0) / np.where(span > 0, span, 1.0), 0.0)
    moving = profile.s[k + 1] > profile.s[k]
    tau = np.minimum(tau, span)
    s = np.where(moving, profile.s[k] + v0 * tau + 0.5 * a * tau * tau, profile.s[k])
    v = np.where(moving, v0 + a * tau, 0.0)
    s = np.minimum(s, profile.s[k + 1])
    if np.ndim(t) == 0:
        return float(s), float(v)
    return s, v


def traversal_time(points: object, drive: object = None, **options: Any) -> float:
    """Minimum traversal time (s) of a path from rest to rest (see :func:`velocity_profile`)."""
    return velocity_profile(points, drive, **options).total_time

