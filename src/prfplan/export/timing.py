"""Timed samples of a planned path: the minimum-time wheel-limited profile of
:mod:`prfplan.trajectory` sampled at a fixed period."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from prfplan.errors import InputError
from prfplan.export.geometry import PathTable
from prfplan.trajectory import sample_profile, velocity_profile

__all__ = ["TRAJECTORY_KEYS", "Trajectory", "timed_samples"]

#: the columns of a timed trajectory, in CSV / JSON order
TRAJECTORY_KEYS = ("t", "x", "y", "yaw", "v", "omega")


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Equal-length arrays: ``t`` (s), ``x``, ``y`` (m), ``yaw`` (rad, in ``[-pi, pi)``),
    ``v`` (m/s, forward speed) and ``omega`` (rad/s, yaw rate)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    v: np.ndarray
    omega: np.ndarray

    def __len__(self) -> int:
        return len(self.t)

    def columns(self) -> dict[str, np.ndarray]:
        """The arrays by name, in :data:`TRAJECTORY_KEYS` order."""
        return {key: getattr(self, key) for key in TRAJECTORY_KEYS}

    def to_json(self) -> dict[str, list[float]]:
        """``{t, x, y, yaw, v, omega}`` as lists of floats (the JSON ``trajectory``)."""
        return {key: np.asarray(value, float).tolist() for key, value in self.columns().items()}

    @classmethod
    def from_columns(cls, columns: dict[str, Any]) -> Trajectory:
        """From a mapping with the six keys (``yaw`` may be given as ``theta``)."""
        data = dict(columns)
        if "yaw" not in data and "theta" in data:
            data["yaw"] = data["theta"]
        missing = [k for k in TRAJECTORY_KEYS if k not in data]
        if missing:
            raise InputError(f"trajectory: expected the keys {list(TRAJECTORY_KEYS)}, "
                             f"found none for {missing}")
        arrays = {k: np.asarray(data[k], float) for k in TRAJECTORY_KEYS}
        return cls(**arrays)


def _unwrap_interp(x: np.ndarray, xp: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    return np.interp(x, xp, np.unwrap(yaw))


def timed_samples(table: PathTable, drive: object = None, dt: float = 0.05) -> Trajectory:
    """Sample the minimum-time profile of ``table``'s path every ``dt`` seconds (and at
    its end) under the wheel limits of ``drive`` (a robot or
    :class:`prfplan.robot.model.DiffDrive`; default robot for ``None``), from rest to rest.

    Positions are interpolated along the samples by arc length, yaw is the table's
    tangent yaw (interpolated in ``s``; during a turn in place, linear in time between
    the profile's headings), ``omega`` the curvature times the speed (the yaw rate of
    the turn while turning in place)."""
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise InputError(f"dt: expected a positive period (s), found {dt!r}")
    if len(table) < 2 or table.s[-1] <= 0.0:
        p = table.points[0]
        one = np.zeros(1)
        return Trajectory(one, one + p[0], one + p[1], table.yaw[:1].copy(), one, one)
    keep = np.concatenate([[True], np.diff(table.s) > 0])
    s_tab, pts, yaw_tab = table.s[keep], table.points[keep], table.yaw[keep]
    kappa_tab = table.curvature[keep]
    profile = velocity_profile(pts, drive)
    total = profile.total_time
    n = max(1, math.ceil(total / dt - 1e-9))
    t = np.minimum(np.arange(n + 1) * dt, total)
    t[-1] = total
    s, v = sample_profile(profile, t)
    s = np.asarray(s, float)
    v = np.asarray(v, float)
    x = np.interp(s, s_tab, pts[:, 0])
    y = np.interp(s, s_tab, pts[:, 1])
    yaw = _unwrap_interp(s, s_tab, yaw_tab)
    omega = np.interp(s, s_tab, kappa_tab) * v
    # turns in place: entries k, k+1 at the same arc length
    same = np.flatnonzero(np.diff(profile.s) == 0.0)
    for k in same:
        t0, t1 = profile.t[k], profile.t[k + 1]
        inside = (t >= t0) & (t < t1)
        if t1 > t0 and np.any(inside):
            h0, h1 = profile.heading[k], profile.heading[k + 1]
            rate = (h1 - h0) / (t1 - t0)
            yaw[inside] = h0 + rate * (t[inside] - t0)
            omega[inside] = rate
            v[inside] = 0.0
    wrapped = (yaw + math.pi) % (2.0 * math.pi) - math.pi
    return Trajectory(t=t, x=x, y=y, yaw=wrapped, v=v, omega=omega)
