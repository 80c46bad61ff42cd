"""The robot's sensors as one protocol: the forward camera and a 2D lidar (issue 10).

A :class:`Sensor` has a ``name``, a ``period`` (s between frames), a ``range`` (m) and
``observe(pose, world, t) -> Observation`` (:class:`prfplan.sim.camera.Observation`: the
obstacles hit by some ray, those seen free, and the raw scan).  :data:`SENSORS` maps a
name to a factory ``factory(robot, rng) -> Sensor | None`` reading the scenario's
``robot`` section, so the simulator builds whatever the robot carries without knowing the
kinds: :func:`sensors_of`.

* :class:`CameraSensor` -- the forward camera (:class:`prfplan.sim.camera.Camera`), ideal.
* :class:`LidarSensor` -- ``beams`` rays spread over ``fov_deg`` (a full circle without
  repeating the first ray), ``range`` m, a scan every ``1 / rate_hz`` s.  Occlusion is
  exact (:meth:`prfplan.sim.world.DynamicWorld.raycast_all`: a ray stops at its first
  hit).  With ``noise_std`` > 0 each returned range gets Gaussian noise (clipped to
  ``[0, range]``); with ``dropout`` > 0 each beam returns nothing with that probability.
  Both come from a ``numpy.random.Generator`` seeded from the scenario's ``seed`` (0 when
  absent): the same seed gives the same run.  A noisy return still names the obstacle it
  hit (perception is ideal once an obstacle is seen, as for the camera).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from prfplan.errors import InputError
from prfplan.sim.camera import Camera, Observation, observe, visible_of
from prfplan.sim.world import HIT_NONE, DynamicWorld

__all__ = ["SENSORS", "CameraSensor", "LidarSensor", "Sensor", "sensors_of"]


@runtime_checkable
class Sensor(Protocol):
    """What the simulator needs of a sensor."""

    @property
    def name(self) -> str: ...

    @property
    def period(self) -> float: ...

    @property
    def range(self) -> float: ...

    def observe(self, pose: Any, world: DynamicWorld, t: float) -> Observation: ...


@dataclass(frozen=True)
class CameraSensor:
    """The forward camera, a frame every ``period`` s."""

    camera: Camera
    period: float = 0.1
    name: str = "camera"

    @property
    def range(self) -> float:
        return self.camera.range

    def observe(self, pose: Any, world: DynamicWorld, t: float) -> Observation:
        return observe(self.camera, pose, world, t)


@dataclass(frozen=True, eq=False)
class LidarSensor:
    """A 2D scanning lidar (module doc)."""

    range: float = 4.0
    beams: int = 360
    fov_deg: float = 360.0
    period: float = 0.1
    noise_std: float = 0.0
    dropout: float = 0.0
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    name: str = "lidar"
    _offsets: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.range) and self.range > 0):
            raise InputError(f"range: expected a finite number > 0 (m), found {self.range!r}")
        if isinstance(self.beams, bool) or not isinstance(self.beams, int) or self.beams < 1:
            raise InputError(f"beams: expected an integer >= 1, found {self.beams!r}")
        if not 0.0 < self.fov_deg <= 360.0:
            raise InputError(f"fov_deg: expected a number in (0, 360], found {self.fov_deg!r}")
        if self.fov_deg >= 360.0:
            off = np.linspace(-math.pi, math.pi, self.beams, endpoint=False)
        elif self.beams == 1:
            off = np.zeros(1)
        else:
            half = 0.5 * math.radians(self.fov_deg)
            off = np.linspace(-half, half, self.beams)
        off.setflags(write=False)
        object.__setattr__(self, "_offsets", off)

    @classmethod
    def from_config(cls, config: Any, rng: np.random.Generator) -> LidarSensor:
        """From a scenario's ``robot.lidar`` (:class:`prfplan.world.scenario.Lidar`)."""
        return cls(float(config.range), int(config.beams), float(config.fov_deg),
                   float(config.period), float(config.noise_std),
                   float(getattr(config, "dropout", 0.0)), rng)

    @property
    def offsets(self) -> np.ndarray:
        """Beam directions relative to the heading (rad), ascending."""
        return self._offsets

    def observe(self, pose: Any, world: DynamicWorld, t: float) -> Observation:
        x, y, th = (float(v) for v in pose)
        angles = th + self._offsets
        ranges, hits, seen = world.raycast_all((x, y), angles, self.range, t)
        if self.dropout > 0.0:
            lost = self.rng.random(len(angles)) < self.dropout
            ranges = np.where(lost, self.range, ranges)
            hits = np.where(lost, HIT_NONE, hits)
        if self.noise_std > 0.0:
            hit = hits != HIT_NONE
            noisy = ranges + self.rng.normal(0.0, self.noise_std, len(angles))
            ranges = np.where(hit, np.clip(noisy, 0.0, self.range), ranges)
        return Observation(visible_of(hits), frozenset(int(k) for k in seen), float(t), (x, y, th),
                           angles, ranges, hits)


def _camera(robot: Any, rng: np.random.Generator, period: float) -> Sensor | None:
    cam = getattr(robot, "camera", None)
    return None if cam is None else CameraSensor(Camera.from_config(cam), period)


def _lidar(robot: Any, rng: np.random.Generator, period: float) -> Sensor | None:
    cfg = getattr(robot, "lidar", None)
    return None if cfg is None else LidarSensor.from_config(cfg, rng)


#: sensor name -> ``factory(robot, rng, camera_period) -> Sensor | None``
SENSORS: dict[str, Callable[[Any, np.random.Generator, float], Sensor | None]] = {
    "camera": _camera,
    "lidar": _lidar,
}


def sensors_of(robot: Any, seed: int | None = None, camera_period: float = 0.1,
               only: tuple[str, ...] | None = None) -> tuple[Sensor, ...]:
    """The sensors ``robot`` carries (those named in ``only``, default all of
    :data:`SENSORS`), each with its own generator spawned from ``seed``."""
    names = tuple(SENSORS) if only is None else only
    seeds = np.random.SeedSequence(0 if seed is None else int(seed)).spawn(len(SENSORS))
    out = []
    for k, name in enumerate(SENSORS):
        if name not in names:
            continue
        s = SENSORS[name](robot, np.random.default_rng(seeds[k]), camera_period)
        if s is not None:
            out.append(s)
    return tuple(out)
