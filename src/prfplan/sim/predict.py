"""Prediction for moving obstacles: the robot's timed path against where the obstacles
will be (issue 10).

The robot knows a moving obstacle's present shape and velocity (tracked obstacles while
they exist, hidden ones once sensed) and extrapolates it at constant velocity:
``shape(t + tau) = shape(t) + v(t) * tau``.  The robot's own future is the time
parameterisation of its current path (:func:`timed_path`).  :func:`first_conflict` is the
earliest ``tau`` within the horizon at which the robot's circle would come closer than the
required clearance (plus ``growth * tau``, for the extrapolation's growing error) to a
predicted obstacle.  :func:`swept_shapes` is a moving obstacle's predicted course as
static shapes (what a replan "around" it avoids).  All lengths m, times s.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from prfplan.jit import kernel_for
from prfplan.sim.kernels import KIND_CIRCLE, KIND_EDGES, KIND_OTHER, conflict_kernel
from prfplan.trajectory.profile import Profile
from prfplan.world.obstacles import Circle, Rectangle

__all__ = ["HORIZON", "STEP", "Mover", "MoverSet", "first_conflict", "mover_conflicts",
           "movers_at", "swept_shapes", "taus", "timed_path"]

#: how far ahead (s) the robot predicts
HORIZON = 4.0
#: sampling step (s) of the prediction
STEP = 0.05


@dataclass(frozen=True)
class Mover:
    """A moving obstacle as the robot knows it: its ``index``, its ``base`` shape (as
    written) and present ``offset`` (m) from it -- the shape now is ``base`` shifted by
    ``offset`` -- and its ``velocity`` (vx, vy) m/s."""

    index: int
    base: Any
    offset: tuple[float, float]
    velocity: tuple[float, float]

    @property
    def shape(self) -> Any:
        """The present static shape."""
        return self.base.shifted(*self.offset)


@functools.lru_cache(maxsize=64)
def taus(horizon: float = HORIZON, step: float = STEP) -> np.ndarray:
    """Prediction times ``0, step, ..., horizon`` (s); read-only, shared."""
    out = np.arange(0.0, horizon + 0.5 * step, step)
    out.setflags(write=False)
    return out


def timed_path(profile: Profile | None, t_ref: float, pose_xy: Any,
               tau: np.ndarray) -> np.ndarray:
    """``(K, 2)`` where the robot will be at ``tau`` (s) from now: along ``profile`` from
    its time ``t_ref`` (s) on (resting at its end), or standing at ``pose_xy``."""
    if profile is None or profile.xy is None:
        return np.tile(np.asarray(pose_xy, float).reshape(1, 2), (len(tau), 1))
    ts = t_ref + tau
    out = np.empty((len(tau), 2))
    out[:, 0] = np.interp(ts, profile.t, profile.xy[:, 0])
    out[:, 1] = np.interp(ts, profile.t, profile.xy[:, 1])
    return out


@dataclass(frozen=True, eq=False)
class MoverSet:
    """Movers packed once for :func:`first_conflict` (the kernel's arrays): per mover its
    obstacle ``index``, ``base`` shape, kind, base geometry (circle ``cx, cy, r``;
    rectangle bounds), offset and velocity; :attr:`movers` the same as :class:`Mover`
    objects (built when first asked for: a frame's check needs only the arrays)."""

    index: tuple[int, ...]
    bases: tuple[Any, ...]
    kind: np.ndarray
    geom: np.ndarray
    off: np.ndarray
    vel: np.ndarray

    @functools.cached_property
    def movers(self) -> tuple[Mover, ...]:
        """The movers, in order."""
        off, vel = self.off.tolist(), self.vel.tolist()
        return tuple(Mover(k, b, (o[0], o[1]), (v[0], v[1]))
                     for k, b, o, v in zip(self.index, self.bases, off, vel, strict=True))

    @classmethod
    def of(cls, movers: Any) -> MoverSet:
        if isinstance(movers, MoverSet):
            return movers
        ms = tuple(movers)
        n = len(ms)
        kind = np.full(n, KIND_OTHER, np.int64)
        geom = np.zeros((n, 4))
        for i, m in enumerate(ms):
            if isinstance(m.base, Circle):
                kind[i] = KIND_CIRCLE
                geom[i] = (m.base.center[0], m.base.center[1], m.base.radius, 0.0)
            elif isinstance(m.base, Rectangle):
                kind[i] = KIND_EDGES
                geom[i] = m.base.bounds
        off = np.array([m.offset for m in ms], float).reshape(n, 2)
        vel = np.array([m.velocity for m in ms], float).reshape(n, 2)
        return cls(tuple(m.index for m in ms), tuple(m.base for m in ms), kind, geom, off,
                   vel)

    @functools.cached_property
    def others(self) -> list[int]:
        """Positions of the movers the kernel does not handle (polygons)."""
        return np.flatnonzero(self.kind == KIND_OTHER).tolist()

    def __len__(self) -> int:
        return len(self.index)

    def __iter__(self) -> Iterator[Mover]:
        return iter(self.movers)


def movers_at(world: Any, t: float, candidates: np.ndarray) -> MoverSet:
    """The obstacles ``candidates`` (ascending indices of moving obstacles the robot
    knows of) of ``world`` (a :class:`~prfplan.sim.world.DynamicWorld`) that exist at
    ``t`` (s), packed with their offsets and velocities then."""
    idx = candidates[world.active_mask(t)[candidates]] if len(candidates) else candidates
    if not len(idx):
        return MoverSet.of(())
    off, vel = world.motion_state(t)
    kind, geom = world.kernel_shapes()
    return MoverSet(tuple(idx.tolist()), tuple(world.obstacles[k] for k in idx), kind[idx],
                    geom[idx], off[idx], vel[idx])


def first_conflict(xy: np.ndarray, tau: np.ndarray, movers: Any, required: float,
                   growth: float = 0.0, cap: float = math.inf) -> tuple[float, int] | None:
    """``(tau, index)`` of the earliest predicted contact closer than ``required +
    min(growth * tau, cap)`` (m) between the robot at ``xy[k]`` and a mover at
    ``tau[k]``, or None; ``movers`` a list of :class:`Mover` or a :class:`MoverSet`
    (ties: the first in order)."""
    ms = MoverSet.of(movers)
    if len(ms) == 0 or len(tau) == 0:
        return None
    first = mover_conflicts(xy, tau, ms, required, growth, cap).tolist()
    best = -1
    for i, k in enumerate(first):  # the earliest sample; ties: the first mover
        if k >= 0 and (best < 0 or k < first[best]):
            best = i
    if best < 0:
        return None
    return float(tau[first[best]]), ms.index[best]


def mover_conflicts(xy: np.ndarray, tau: np.ndarray, movers: Any, required: float,
                    growth: float = 0.0, cap: float = math.inf) -> np.ndarray:
    """``(M,)`` per mover (in order) the first sample of a predicted contact as in
    :func:`first_conflict`, or -1."""
    ms = MoverSet.of(movers)
    if len(ms) == 0 or len(tau) == 0:
        return np.full(len(ms), -1, np.int64)
    need, reach = _need(tau, float(required), float(growth), float(cap))
    first = np.empty(len(ms), np.int64)
    kernel_for(conflict_kernel, len(ms) * len(tau))(
        np.ascontiguousarray(xy, float), np.ascontiguousarray(tau, float), need, reach,
        ms.kind, ms.geom, ms.off, ms.vel, first)
    if ms.others:  # polygons: in numpy
        lo, hi = xy.min(axis=0) - reach, xy.max(axis=0) + reach
        for j in ms.others:
            first[j] = _first_other(xy, tau, need, lo, hi, ms.movers[j])
    return first


#: ``need`` per shared sample times (:func:`taus`) and clearance: (tau, need, reach)
_NEED_MEMO: dict[tuple[int, float, float, float], tuple[np.ndarray, np.ndarray, float]] = {}


def _need(tau: np.ndarray, required: float, growth: float,
          cap: float) -> tuple[np.ndarray, float]:
    """``required + min(growth * tau, cap)`` (m) and its largest value; kept for the
    read-only arrays of :func:`taus` (asked for at every frame)."""
    key = (id(tau), required, growth, cap)
    got = _NEED_MEMO.get(key)
    if got is not None and got[0] is tau:
        return got[1], got[2]
    need = required + np.minimum(growth * tau, cap)
    reach = float(need.max())
    if not tau.flags.writeable:
        if len(_NEED_MEMO) > 256:
            _NEED_MEMO.clear()
        _NEED_MEMO[key] = (tau, need, reach)
    return need, reach


def _first_other(xy: np.ndarray, tau: np.ndarray, need: np.ndarray, lo: np.ndarray,
                 hi: np.ndarray, m: Mover) -> int:
    """:func:`conflict_kernel` for one mover of another shape (a polygon), in numpy."""
    (vx, vy), (ox, oy) = m.velocity, m.offset
    T = float(tau[-1])
    x0, y0, x1, y1 = m.base.bounds
    x0, x1 = x0 + ox + min(0.0, vx * T), x1 + ox + max(0.0, vx * T)
    y0, y1 = y0 + oy + min(0.0, vy * T), y1 + oy + max(0.0, vy * T)
    if x0 > hi[0] or x1 < lo[0] or y0 > hi[1] or y1 < lo[1]:
        return -1
    q = np.empty_like(xy)
    q[:, 0] = xy[:, 0] - ox - vx * tau
    q[:, 1] = xy[:, 1] - oy - vy * tau
    bad = np.flatnonzero(m.base.distance(q) < need)
    return int(bad[0]) if len(bad) else -1


def inflated(shape: Any, by: float) -> Any:
    """``shape`` grown by ``by`` (m): a circle's radius, a rectangle's sides; a polygon
    becomes its bounding box grown (conservative)."""
    if by <= 0:
        return shape
    if isinstance(shape, Circle):
        return replace(shape, radius=shape.radius + by)
    x0, y0, x1, y1 = shape.bounds
    return Rectangle((x0 - by, y0 - by), (x1 + by, y1 + by))


def swept_shapes(mover: Mover, until: float, avoid_xy: Any = None,
                 keep_out: float = 0.0, max_shapes: int = 24, growth: float = 0.0,
                 pad: float = 0.0) -> list[Any]:
    """The mover's predicted course over ``[0, until]`` s as static shapes, spaced at most
    half the grown shape's smaller side apart, each grown by ``pad + growth * tau`` (m);
    shapes within ``keep_out`` (m) of ``avoid_xy`` (the robot) are left out so that the
    robot's start stays free.  (Circles of radius ``R = r + pad`` spaced ``R`` apart cover
    the course of the radius-``r`` shape whenever ``pad >= 0.16 r``.)"""
    shape = mover.shape
    x0, y0, x1, y1 = shape.bounds
    size = max(min(x1 - x0, y1 - y0) + 2.0 * pad, 1e-3)
    speed = math.hypot(*mover.velocity)
    n = 1 if speed * until <= 1e-9 else int(math.ceil(speed * until / (0.5 * size))) + 1
    n = max(1, min(n, max_shapes))
    out = []
    p = None if avoid_xy is None else np.asarray(avoid_xy, float).reshape(1, 2)
    for tau in np.linspace(0.0, until, n):
        s = inflated(shape.shifted(mover.velocity[0] * tau, mover.velocity[1] * tau),
                     pad + growth * tau)
        if p is not None and float(s.distance(p)[0]) < keep_out:
            continue
        out.append(s)
    return out
