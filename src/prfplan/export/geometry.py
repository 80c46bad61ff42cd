"""Pose tables of planned curves: yaw (rad), arc length ``s`` (m) and curvature (1/m) at
each sample point, from the Bezier pieces' derivatives where the pieces are known."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from prfplan.curve.bezier import BezierCurve
from prfplan.errors import InputError

__all__ = ["PathTable", "path_table", "yaw_quaternion"]

_NEWTON_STEPS = 12


@dataclass(frozen=True, eq=False)
class PathTable:
    """One row per sample of a path: ``points`` (S, 2) world xy (m), ``yaw`` (S,) the
    tangent's heading (rad, in ``[-pi, pi)``), ``s`` (S,) arc length along the samples
    (m, chords) and ``curvature`` (S,) signed curvature (1/m, positive turning left)."""

    points: np.ndarray
    yaw: np.ndarray
    s: np.ndarray
    curvature: np.ndarray

    def __len__(self) -> int:
        return len(self.points)


def yaw_quaternion(yaw: np.ndarray | float) -> np.ndarray:
    """Unit quaternions ``(..., 4)`` as ``(x, y, z, w)`` of rotations by ``yaw`` (rad)
    about +z."""
    half = 0.5 * np.asarray(yaw, float)
    zero = np.zeros_like(half)
    return np.stack([zero, zero, np.sin(half), np.cos(half)], axis=-1)


def _as_points(points: object) -> np.ndarray:
    try:
        p = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"points: expected an (S, 2) array of floats, found {points!r}") \
            from exc
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 1:
        raise InputError(f"points: expected shape (S, 2) with S >= 1, found {p.shape}")
    if not np.all(np.isfinite(p)):
        raise InputError("points: expected finite coordinates, found NaN or inf")
    return p


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _chord_yaw(p: np.ndarray) -> np.ndarray:
    """Finite-difference headings (central inside, one-sided at the ends); 0 for one point."""
    if len(p) < 2:
        return np.zeros(len(p))
    d = np.empty_like(p)
    d[0] = p[1] - p[0]
    d[-1] = p[-1] - p[-2]
    d[1:-1] = p[2:] - p[:-2]
    return np.arctan2(d[:, 1], d[:, 0])


def _parameters(piece: BezierCurve, pts: np.ndarray) -> np.ndarray | None:
    """Parameters ``t`` (in [0, 1]) of ``pts`` lying on ``piece`` (first and last are its
    ends), by Newton steps on the foot-point condition from the chord fraction; ``None``
    when a point is not on the piece."""
    chord = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    t = chord / chord[-1] if chord[-1] > 0 else np.linspace(0.0, 1.0, len(pts))
    d1, d2 = piece.derivative(1), piece.derivative(2)
    inner = slice(1, len(pts) - 1)
    for _ in range(_NEWTON_STEPS):
        ti = t[inner]
        if ti.size == 0:
            break
        r = piece.evaluate_unchecked(ti) - pts[inner]
        v = d1.evaluate_unchecked(ti)
        a = d2.evaluate_unchecked(ti)
        g = np.einsum("ij,ij->i", r, v)
        dg = np.einsum("ij,ij->i", v, v) + np.einsum("ij,ij->i", r, a)
        step = np.where(dg > 0, g / np.where(dg > 0, dg, 1.0), 0.0)
        t[inner] = np.clip(ti - step, 0.0, 1.0)
    scale = max(1.0, float(np.max(np.abs(pts))))
    if np.max(np.hypot(*(piece.evaluate_unchecked(t) - pts).T)) > 1e-7 * scale:
        return None
    return t


def _piece_spans(points: np.ndarray, pieces: Sequence[BezierCurve]) -> list[tuple[int, int]]:
    """Index ranges ``[i0, i1]`` of the samples of each piece (shared joints), or ``[]``
    when the samples are not the pieces' (their ends not found in order)."""
    scale = max(1.0, float(np.max(np.abs(points))))
    tol = 1e-9 * scale
    spans: list[tuple[int, int]] = []
    i0 = 0
    for k, piece in enumerate(pieces):
        if np.hypot(*(points[i0] - piece.control[0])) > tol:
            return []
        gaps = np.hypot(*(points[i0 + 1:] - piece.control[-1]).T)
        hits = np.flatnonzero(gaps <= tol)
        if k == len(pieces) - 1:
            hits = hits[hits == len(points) - 2 - i0]
        if hits.size == 0:
            return []
        i1 = i0 + 1 + int(hits[0])
        spans.append((i0, i1))
        i0 = i1
    return spans if i0 == len(points) - 1 else []


def _fill_nan(values: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    bad = ~np.isfinite(values)
    values[bad] = fallback[bad]
    return values


def path_table(points: object, pieces: Sequence[BezierCurve] = ()) -> PathTable:
    """The :class:`PathTable` of sample ``points`` (S, 2), m.

    With the curve's ``pieces`` (the samples being theirs, joined: each piece's first
    and last control points among them in order), yaw and curvature come from each
    piece's derivatives at the samples' parameters (a joint takes the outgoing piece's
    values, the last point the last piece's end); otherwise, or where a piece has no
    tangent (zero speed), yaw is the chord heading (central differences) and curvature
    0.  ``s`` is the cumulative chord length (m)."""
    p = _as_points(points)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    chord_yaw = _chord_yaw(p)
    yaw = np.full(len(p), np.nan)
    kappa = np.full(len(p), np.nan)
    spans = _piece_spans(p, pieces) if len(pieces) and len(p) > 1 else []
    for piece, (i0, i1) in zip(pieces if spans else (), spans, strict=True):
        t = _parameters(piece, p[i0:i1 + 1])
        if t is None:
            yaw[:] = np.nan
            kappa[:] = np.nan
            break
        v = piece.derivative(1).evaluate_unchecked(t)
        with np.errstate(invalid="ignore"):
            k = piece.curvature(t) if piece.degree >= 2 else np.zeros(len(t))
        speed = np.hypot(v[:, 0], v[:, 1])
        heading = np.where(speed > 0, np.arctan2(v[:, 1], v[:, 0]), np.nan)
        yaw[i0:i1 + 1] = heading  # the next piece overwrites the shared joint
        kappa[i0:i1 + 1] = np.where(speed > 0, k, np.nan)
    yaw = _wrap(_fill_nan(yaw, chord_yaw))
    kappa = _fill_nan(kappa, np.zeros(len(p)))
    return PathTable(points=p, yaw=yaw, s=s, curvature=kappa)
