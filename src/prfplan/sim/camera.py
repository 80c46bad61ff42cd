"""The robot's forward camera and what the robot knows about the world.

* :class:`Camera` -- field of view ``fov_deg`` (degrees, centred on the heading), ``range``
  (m) and ``rays`` (number of rays spread evenly over the field of view, both edges
  included; default one ray per degree, at least 3).  A 360 degree camera spreads its rays
  over the full circle without repeating the first one.
* :func:`observe` -- raycast the camera from a pose in a :class:`DynamicWorld` at time
  ``t``: obstacles hit by some ray are *visible* (occlusion is exact: a ray stops at its
  first hit, so an obstacle hidden behind another one is not seen); obstacles *not*
  active at ``t`` whose region some ray reaches before its first hit (or before range)
  are *cleared* -- the robot sees that the place is free.
* :class:`Knowledge` -- the robot's map: the indices of the obstacles it believes in.
  It starts with the non-hidden obstacles active at ``t = 0`` (what the planner sees);
  hidden (or later appearing) obstacles become known only once seen, vanished ones are
  forgotten only once seen free.  Perception is ideal once an obstacle is seen: its true
  shape becomes known.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from prfplan.errors import InputError
from prfplan.robot.model import wrap_angle
from prfplan.sim.world import DynamicWorld

__all__ = ["Camera", "Knowledge", "Observation", "observe", "visible_of"]


@dataclass(frozen=True)
class Camera:
    """Forward camera: ``fov_deg`` in (0, 360], ``range`` > 0 m, ``rays`` >= 1 (``None``:
    one per degree of field of view plus one, at least 3)."""

    fov_deg: float = 60.0
    range: float = 2.0
    rays: int | None = None
    _offsets: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        fov = float(self.fov_deg)
        if not (math.isfinite(fov) and 0.0 < fov <= 360.0):
            raise InputError(f"fov_deg: expected a number in (0, 360], found {self.fov_deg!r}")
        rng = float(self.range)
        if not (math.isfinite(rng) and rng > 0.0):
            raise InputError(f"range: expected a finite number > 0 (m), found {self.range!r}")
        rays = self.rays
        if rays is None:
            rays = max(3, int(math.ceil(fov)) + 1)
        if isinstance(rays, bool) or not isinstance(rays, (int, np.integer)) or rays < 1:
            raise InputError(f"rays: expected an integer >= 1, found {self.rays!r}")
        object.__setattr__(self, "fov_deg", fov)
        object.__setattr__(self, "range", rng)
        n_rays = int(rays)
        object.__setattr__(self, "rays", n_rays)
        if fov >= 360.0:
            offsets = np.linspace(-math.pi, math.pi, n_rays, endpoint=False)
        elif n_rays == 1:
            offsets = np.zeros(1)
        else:
            half = 0.5 * math.radians(fov)
            offsets = np.linspace(-half, half, n_rays)
        offsets.setflags(write=False)
        object.__setattr__(self, "_offsets", offsets)

    @classmethod
    def from_config(cls, config: Any, rays: int | None = None) -> Camera:
        """From a scenario's ``robot.camera`` (:class:`prfplan.world.scenario.Camera`) or a
        robot having a ``camera`` attribute."""
        config = getattr(config, "camera", config)
        return cls(config.fov_deg, config.range, rays)

    @property
    def offsets(self) -> np.ndarray:
        """Ray directions relative to the heading (rad), ascending."""
        return self._offsets

    def angles(self, theta: float) -> np.ndarray:
        """World ray directions (rad) for heading ``theta``."""
        return float(theta) + self._offsets

    def contains(self, pose: Any, point: Any) -> bool:
        """True if ``point`` lies in the camera's field-of-view sector (ignoring occlusion)."""
        x, y, th = (float(v) for v in pose)
        dx, dy = float(point[0]) - x, float(point[1]) - y
        if math.hypot(dx, dy) > self.range:
            return False
        if self.fov_deg >= 360.0:
            return True
        e = wrap_angle(math.atan2(dy, dx) - th)
        return abs(e) <= 0.5 * math.radians(self.fov_deg) + 1e-12


def _no_rays() -> np.ndarray:
    return np.zeros(0)


@dataclass(frozen=True, eq=False)
class Observation:
    """One camera frame.  ``visible``: obstacle indices hit by some ray; ``cleared``:
    indices of obstacles *not* active at ``t`` whose region some ray saw free.  Also the
    raw scan: ``t``, ``pose`` (x, y, theta), ``angles`` (K,), ``ranges`` (K,) m and
    ``hits`` (K,) obstacle index per ray (-1 nothing, -2 occupancy map)."""

    visible: frozenset[int]
    cleared: frozenset[int]
    t: float = 0.0
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    angles: np.ndarray = field(default_factory=_no_rays, repr=False)
    ranges: np.ndarray = field(default_factory=_no_rays, repr=False)
    hits: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64), repr=False)

    def points(self) -> np.ndarray:
        """``(K, 2)`` end points of the rays (hit points, or range ends)."""
        x, y, _ = self.pose
        return np.column_stack([x + self.ranges * np.cos(self.angles),
                                y + self.ranges * np.sin(self.angles)])

    def hit_point(self, obstacle: int) -> tuple[float, float]:
        """The nearest point of ``obstacle`` seen in this frame (x, y) m."""
        k = np.flatnonzero(self.hits == obstacle)
        if len(k) == 0:
            raise InputError(f"obstacle: expected an obstacle visible in this frame, found "
                             f"{obstacle!r}")
        j = k[np.argmin(self.ranges[k])]
        x, y, _ = self.pose
        return (float(x + self.ranges[j] * math.cos(self.angles[j])),
                float(y + self.ranges[j] * math.sin(self.angles[j])))


def observe(camera: Camera, pose: Any, world: DynamicWorld, t: float) -> Observation:
    """Raycast ``camera`` from ``pose`` = (x, y, theta) in ``world`` at time ``t`` (s)."""
    x, y, th = (float(v) for v in pose)
    angles = camera.angles(th)
    ranges, hits, seen = world.raycast_all((x, y), angles, camera.range, t)
    return Observation(visible_of(hits), frozenset(int(k) for k in seen), float(t), (x, y, th),
                       angles, ranges, hits)


def visible_of(hits: np.ndarray) -> frozenset[int]:
    """The obstacle indices (>= 0) among a scan's per-ray ``hits``."""
    hit = hits[hits >= 0]
    if len(hit) == 0:
        return frozenset()
    return frozenset(np.flatnonzero(np.bincount(hit)).tolist())


@dataclass(frozen=True)
class Knowledge:
    """What the robot believes: ``known`` obstacle indices (see the module doc)."""

    known: frozenset[int] = frozenset()

    @classmethod
    def initial(cls, world_or_obstacles: Any, t: float = 0.0) -> Knowledge:
        """The non-hidden obstacles active at ``t`` (default 0)."""
        obstacles = getattr(world_or_obstacles, "obstacles", world_or_obstacles)
        return cls(frozenset(k for k, ob in enumerate(obstacles)
                             if not ob.hidden and ob.active_at(t)))

    def update(self, observation: Observation
               ) -> tuple[Knowledge, frozenset[int], frozenset[int]]:
        """``(new knowledge, detected, forgotten)``: obstacles seen that were not known
        become known (``detected``); known obstacles seen free are dropped
        (``forgotten``)."""
        detected = frozenset(observation.visible) - self.known
        forgotten = frozenset(observation.cleared) & self.known
        if not detected and not forgotten:
            return self, detected, forgotten
        return Knowledge((self.known | detected) - forgotten), detected, forgotten

    def obstacles(self, world: DynamicWorld) -> list[Any]:
        """The known obstacles' shapes, in index order."""
        return [world.obstacles[k] for k in sorted(self.known)]

    def __contains__(self, index: object) -> bool:
        return index in self.known

    def __len__(self) -> int:
        return len(self.known)

