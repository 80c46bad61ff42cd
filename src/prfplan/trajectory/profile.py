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

import numpy as np

from prfplan.errors import InputError
from prfplan.robot.model import DiffDrive

__all__ = [
    "DEFAULT_CORNER_ANGLE",
    "PathGeometry",
    "Profile",
    "bang_bang_time",
    "path_geometry",
    "sample_profile",
    "traversal_time",
    "turn_in_place_time",
    "velocity_profile",
]

#: A sample turning the path by more than this (rad) is a corner (stop, turn in place).
DEFAULT_CORNER_ANGLE = math.pi / 4


def _frozen(a) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    a.setflags(write=False)
    return a


def _drive(drive) -> DiffDrive:
    return DiffDrive() if drive is None else DiffDrive.from_robot(drive)


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


# ---------------------------------------------------------------------- bang-bang helpers
def bang_bang_time(distance: float, v_max: float, a_max: float) -> float:
    """Rest-to-rest minimum time over ``distance`` with ``|v| <= v_max``, ``|a| <= a_max``."""
    d = abs(float(distance))
    if d >= v_max * v_max / a_max:
        return d / v_max + v_max / a_max
    return 2.0 * math.sqrt(d / a_max)


def _bang_bang_state(distance: float, v_max: float, a_max: float, tau: float):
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


def turn_in_place_time(angle: float, drive=None) -> float:
    """Minimum time (s) to turn in place by ``angle`` rad from rest to rest.

    Each wheel rotates by ``|angle| b / (2 r)`` (opposite senses) under its speed and
    acceleration limits (bang-bang, triangular or trapezoidal)."""
    d = _drive(drive)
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


def _as_points(points) -> np.ndarray:
    try:
        p = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"points: expected an (N, 2) array of floats, found {points!r}") from exc
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 1:
        raise InputError(f"points: expected shape (N, 2) with N >= 1, found {p.shape}")
    if not np.all(np.isfinite(p)):
        raise InputError("points: expected finite coordinates, found NaN or inf")
    return p


def path_geometry(points, corner_angle: float = DEFAULT_CORNER_ANGLE) -> PathGeometry:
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
        return PathGeometry(_frozen(p), _frozen(z), _frozen(z), _frozen(z), _frozen(z),
                            np.zeros(1, dtype=bool))
    d = np.diff(p, axis=0)
    ds = np.hypot(d[:, 0], d[:, 1])
    s = np.concatenate([[0.0], np.cumsum(ds)])
    seg = np.arctan2(d[:, 1], d[:, 0])
    turn = _wrap(np.diff(seg))  # (n-2,) turn at interior samples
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
    return PathGeometry(_frozen(p), _frozen(s), _frozen(kappa), _frozen(h_in), _frozen(h_out),
                        corner)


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


def _u_reach(u0, length, g, c, R):
    """Largest u1 >= u0 reachable over ``length`` under ``(u1-u0) g/(2 L) + c u1 <= R``."""
    return (2.0 * length * R + u0 * g) / (g + 2.0 * length * c)


def velocity_profile(
    path,
    drive=None,
    v_start: float = 0.0,
    v_end: float = 0.0,
    *,
    kappa=None,
    turns=None,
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
    d = _drive(drive)
    for name, val in (("v_start", v_start), ("v_end", v_end)):
        ok = isinstance(val, (int, float, np.integer, np.floating)) and not isinstance(val, bool)
        if not (ok and math.isfinite(float(val)) and float(val) >= 0.0):
            raise InputError(f"{name}: expected a finite speed >= 0, found {val!r}")
    if not (0.0 < float(corner_angle) <= math.pi):
        raise InputError(f"corner_angle: expected an angle in (0, pi], found {corner_angle!r}")
    if kappa is None and turns is not None:
        raise InputError("turns: expected only together with (s, kappa), found points")
    if kappa is None:
        geo = path_geometry(path, corner_angle)
        s, k = geo.s, geo.kappa
        h_in, h_out = geo.heading_in.copy(), geo.heading_out.copy()
        pts = geo.points
    else:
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
        pts = None
    if start_heading is not None:
        delta = float(_wrap(h_in[0] - float(start_heading)))
        h_in[0] = h_in[0] - delta
    turn = h_out - h_in
    n = len(s)
    half_b = 0.5 * d.track
    R = d.a_max
    vmax = d.v_max

    # per-segment constants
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

    # forward and backward passes (plain floats: sequential by nature)
    u = cap.tolist()
    dsl, gl, cl = ds.tolist(), g.tolist(), c.tolist()
    for j in range(n - 1):
        reach = _u_reach(u[j], dsl[j], gl[j], cl[j], R)
        if reach < u[j + 1]:
            u[j + 1] = reach
    for j in range(n - 2, -1, -1):
        reach = _u_reach(u[j + 1], dsl[j], gl[j], cl[j], R)
        if reach < u[j]:
            u[j] = reach

    # build entries: nodes, in-segment peaks / cruise points, turn-in-place pairs
    kl = k.tolist()
    sl = s.tolist()
    hin, hout = h_in.tolist(), h_out.tolist()
    capl = cap_seg.tolist()
    E_s: list[float] = []
    E_u: list[float] = []
    E_k: list[float] = []
    E_h: list[float] = []
    E_f: list[float] = []  # fractional sample index (for positions)

    def add(sv, uv, kv, hv, fv):
        E_s.append(sv)
        E_u.append(uv)
        E_k.append(kv)
        E_h.append(hv)
        E_f.append(fv)

    tol = 1e-12 * (1.0 + vmax * vmax)
    for i in range(n):
        if turn[i] != 0.0:
            add(sl[i], u[i], kl[i], hin[i], float(i))
        add(sl[i], u[i], kl[i], hout[i], float(i))
        if i == n - 1:
            break
        a, b_, L = u[i], u[i + 1], dsl[i]
        gj, cj, cp = gl[i], cl[i], capl[i]
        if _u_reach(a, L, gj, cj, R) > b_ + tol and _u_reach(b_, L, gj, cj, R) > a + tol:
            sigma = (2.0 * L * (R - a * cj) - (a - b_) * gj) / (4.0 * R - 2.0 * cj * (a + b_))
            sigma = min(max(sigma, 0.0), L)
            up = _u_reach(a, sigma, gj, cj, R)
            marks: list[tuple[float, float]] = []
            den = 2.0 * (R - cj * cp)
            if up > cp and den > 0.0:
                s1 = gj * (cp - a) / den
                s2 = L - gj * (cp - b_) / den
                marks = [(s1, cp), (s2, cp)]
            elif up > max(a, b_) + tol:
                marks = [(sigma, up)]
            # skip points within 1e-6 (1 + s) of a sample: their arc length would lose
            # too many digits to keep the piece accelerations exact (and they gain nothing)
            edge = 1e-6 * (1.0 + abs(sl[i + 1]))
            for sig, uu in marks:
                if edge < sig < L - edge:
                    f = sig / L
                    add(sl[i] + sig, uu, kl[i] + f * (kl[i + 1] - kl[i]),
                        hout[i] + f * (hin[i + 1] - hout[i]), i + f)
        # the next node's "in" entry is added at the top of the loop
    E_s_a = np.array(E_s)
    E_u_a = np.maximum(np.array(E_u), 0.0)
    v = np.sqrt(E_u_a)
    dS = np.diff(E_s_a)
    dT = np.empty_like(dS)
    mov = dS > 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        dT[mov] = 2.0 * dS[mov] / (v[:-1][mov] + v[1:][mov])
    E_h_a = np.array(E_h)
    dH = np.diff(E_h_a)
    wheel = d.track / (2.0 * d.wheel_radius)
    for idx in np.flatnonzero(~mov):
        dT[idx] = bang_bang_time(dH[idx] * wheel, d.max_wheel_speed, d.max_wheel_accel)
    t = np.concatenate([[0.0], np.cumsum(dT)]) if len(dS) else np.zeros(1)
    E_k_a = np.array(E_k)
    xy = None
    if pts is not None:
        f = np.array(E_f)
        i0 = np.minimum(np.floor(f).astype(np.int64), len(pts) - 1)
        i1 = np.minimum(i0 + 1, len(pts) - 1)
        w = (f - i0)[:, None]
        xy = _frozen(pts[i0] * (1.0 - w) + pts[i1] * w)
    return Profile(
        s=_frozen(E_s_a),
        v=_frozen(v),
        t=_frozen(t),
        kappa=_frozen(E_k_a),
        omega=_frozen(E_k_a * v),
        heading=_frozen(E_h_a),
        xy=xy,
        total_time=float(t[-1]),
        drive=d,
    )


def sample_profile(profile: Profile, t):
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


def traversal_time(points, drive=None, **options) -> float:
    """Minimum traversal time (s) of a path from rest to rest (see :func:`velocity_profile`)."""
    return velocity_profile(points, drive, **options).total_time

