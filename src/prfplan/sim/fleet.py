"""Several robots in one world (issue 10, SPEC section 7): ``robots:`` in a scenario.

Each robot runs its own closed loop (:class:`prfplan.sim.simulate._Run`: PRF plans on
what it knows, its own sensors and knowledge), all stepped in lock-step with the same
control step.  In robot A's true world every other robot B is one more obstacle: a
hidden circle of B's radius that moves where B drives (its offset and velocity are read
from B's log, so A's exact collision check sees B where it truly was at every row).  A
senses B through its camera / lidar like any hidden obstacle and from then on tracks it
as a moving obstacle (constant-velocity prediction, waiting or replanning around).  A
robot that has finished stays where it stopped.

:func:`simulate_fleet` returns a :class:`FleetResult`; its ``to_json()`` is
``{"status", "robots": {NAME: {status, trajectory, events, metrics}}, "metrics"}`` where
the top status is ``reached`` only if every robot reached (else the first of
``collision``, ``no_path``, ``timeout`` that some robot ended with).
"""

from __future__ import annotations

import bisect
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numba.core import event as numba_event

from prfplan.errors import InputError
from prfplan.io import to_jsonable
from prfplan.sim.result import RunStatus, SimResult
from prfplan.sim.simulate import _CompileClock, _Run, sensors_for
from prfplan.sim.simulate import simulate as simulate_one
from prfplan.sim.world import DynamicWorld
from prfplan.world.obstacles import Circle
from prfplan.world.scenario import Scenario, load_scenario

__all__ = ["FleetResult", "simulate", "simulate_fleet"]

_WORST = (RunStatus.COLLISION, RunStatus.NO_PATH, RunStatus.TIMEOUT)
#: up to this many times, a robot's offsets are looked up one by one (bisect)
_FEW = 16


@dataclass(frozen=True, eq=False)
class FleetResult:
    """The outcome of a fleet run: ``status`` (``reached`` only if all reached),
    ``robots`` (name -> :class:`~prfplan.sim.result.SimResult`, in the scenario's order),
    ``metrics`` (``time`` s, the latest end; ``distance`` m, summed; ``min_clearance`` m,
    the smallest of the robots'; ``robot_clearance`` m, the smallest gap between two
    robots' circles; ``collisions``, ``replans`` summed; ``wall_seconds``,
    ``compile_seconds``, ``real_time_factor``) and the ``scenario``."""

    status: RunStatus
    robots: dict[str, SimResult]
    metrics: dict[str, Any] = field(default_factory=dict)
    scenario: Any = field(default=None, repr=False)

    @property
    def reached(self) -> bool:
        return self.status == RunStatus.REACHED

    def _one_robot(self, what: str) -> Any:
        raise InputError(f"{what}: expected a one-robot simulation, found a robots: scenario "
                         f"({len(self.robots)} robots; write --json instead)")

    def to_csv(self, path: Any) -> None:
        self._one_robot("--csv")

    def to_nav_path(self, path: Any, frame_id: str = "map") -> None:
        self._one_robot("--nav-path")

    def to_mcap(self, path: Any, frame_id: str = "map") -> None:
        self._one_robot("--mcap")

    def to_json(self) -> dict[str, Any]:
        robots = {}
        for name, r in self.robots.items():
            doc = r.to_json()
            robots[name] = {"status": doc["status"], "trajectory": doc["trajectory"],
                            "events": doc["events"], "metrics": doc["metrics"]}
        return {"status": self.status.value, "robots": robots,
                "metrics": to_jsonable(self.metrics)}


def robot_scenario(scenario: Scenario, index: int) -> Scenario:
    """The single-robot scenario of robot ``index`` of ``scenario.robots``."""
    r = scenario.robots[index]
    return replace(scenario, name=f"{scenario.name}/{r.name}", start=r.start, goal=r.goal,
                   mission=r.mission, robot=r.robot, robots=(), start_heading=None,
                   goal_heading=None)


class _Track:
    """Where a robot is at time ``t``, from its run's log (its current pose beyond it)."""

    def __init__(self, run: _Run) -> None:
        self.run = run

    def _row(self, t: float) -> int:
        ts = self.run.rows["t"]
        return bisect.bisect_right(ts, t + 1e-12) - 1

    def position(self, t: float) -> tuple[float, float]:
        rows = self.run.rows
        k = self._row(t)
        if k < 0 or k == len(rows["t"]) - 1 and not self.run.done and t > rows["t"][k]:
            x, y, _ = self.run.pose
            return (x, y)
        return (rows["x"][k], rows["y"][k])

    def velocity(self, t: float) -> tuple[float, float]:
        rows = self.run.rows
        k = self._row(t)
        if k < 0 or self.run.done and k == len(rows["t"]) - 1:
            return (0.0, 0.0)
        v, th = rows["v"][k], rows["theta"][k]
        return (v * math.cos(th), v * math.sin(th))


class _Offset:
    """A robot's shift from its start at time(s) ``t``: ``(2,)`` for a scalar (the
    simulator's frames), ``(N, 2)`` for an array of past times (the collision check)."""

    vectorized = True

    def __init__(self, track: _Track, x0: float, y0: float) -> None:
        self.track, self.x0, self.y0 = track, x0, y0

    def __call__(self, t: Any) -> Any:
        if np.ndim(t) == 0:
            x, y = self.track.position(float(t))
            return (x - self.x0, y - self.y0)
        run = self.track.run
        rows = run.rows
        ts = np.asarray(t, float).reshape(-1)
        if len(ts) <= _FEW:  # a frame's rows: position() per time beats numpy's overhead
            out = np.empty((len(ts), 2))
            for i, v in enumerate(ts.tolist()):
                x, y = self.track.position(v)
                out[i, 0], out[i, 1] = x - self.x0, y - self.y0
            return out
        n = len(rows["t"])
        tail = max(0, n - len(ts) - 2)  # the times asked for are recent: search the tail
        rt = np.asarray(rows["t"][tail:])
        if len(rt) == 0 or len(ts) == 0 or (tail and ts.min() < rt[0]):
            return np.array([self(float(v)) for v in ts]).reshape(-1, 2)
        k = np.searchsorted(rt, ts + 1e-12, side="right") - 1
        kk = np.maximum(k, 0)
        out = np.column_stack([np.asarray(rows["x"][tail:])[kk] - self.x0,
                               np.asarray(rows["y"][tail:])[kk] - self.y0])
        # as position(): before the log, or past its last row while driving: where it is
        now = (k < 0) | ((k == len(rt) - 1) & (ts > rt[-1]) & (not run.done))
        if now.any():
            out[now] = (run.pose[0] - self.x0, run.pose[1] - self.y0)
        return out


def simulate_fleet(scenario: Scenario | str | Path, *, dt: float = 0.02,
                   camera_period: float = 0.1, controller: str = "kanayama",
                   t_max: float | None = None,
                   progress: Callable[[float, float], object] | None = None,
                   camera: Any = True, plan_options: dict[str, Any] | None = None,
                   controller_options: dict[str, Any] | None = None) -> FleetResult:
    """Simulate every robot of ``scenario.robots`` (module doc); the keywords are those of
    :func:`prfplan.sim.simulate.simulate`, for every robot."""
    wall0 = time.perf_counter()
    if isinstance(scenario, (str, Path)):
        scenario = load_scenario(scenario)
    if not isinstance(scenario, Scenario) or not scenario.robots:
        raise InputError("scenario: expected a Scenario with a robots: list, found "
                         f"{type(scenario).__name__}")
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and 0 < dt <= 0.1):
        raise InputError(f"dt: expected a control step in (0, 0.1] s, found {dt!r}")
    clock = _CompileClock()
    with numba_event.install_listener("numba:compile", clock):
        runs = _build_runs(scenario, float(dt), camera_period, controller, t_max, camera,
                           plan_options or {}, controller_options or {}, wall0)
        results = _drive(runs, progress)
    return _gather(scenario, runs, results, wall0, clock.duration)


def _build_runs(scenario: Scenario, dt: float, camera_period: float, controller: str,
                t_max: float | None, camera: Any, plan_options: dict[str, Any],
                controller_options: dict[str, Any], wall0: float) -> list[_Run]:
    fleet = scenario.robots
    base = DynamicWorld.from_scenario(scenario)
    J = len(scenario.obstacles)
    runs: list[_Run] = []
    for a in range(len(fleet)):
        sc = robot_scenario(scenario, a)
        others = [b for b in range(len(fleet)) if b != a]
        bodies = [Circle(fleet[b].route[0], max(fleet[b].robot.radius, 1e-3), hidden=True)
                  for b in others]
        world = DynamicWorld(tuple(scenario.obstacles) + tuple(bodies), base.grid)
        sensors = sensors_for(sc.robot, None if scenario.seed is None else scenario.seed + a,
                              camera, camera_period)
        run = _Run(sc, dt, camera_period, controller, t_max, None, sensors, plan_options,
                   controller_options, wall0, world=world)
        run.can_retry = True  # the other robots move: a way can open
        runs.append(run)
    for a, run in enumerate(runs):
        others = [b for b in range(len(fleet)) if b != a]
        for slot, b in enumerate(others):
            track = _Track(runs[b])
            x0, y0 = fleet[b].route[0]
            run.world.set_motion(J + slot, _Offset(track, x0, y0), track.velocity)
        run.movers = frozenset(run.world.moving)
    return runs


def _drive(runs: list[_Run], progress: Callable[[float, float], object] | None
           ) -> list[SimResult | None]:
    alive = [r.begin() for r in runs]
    n_max = max(r.n_max for r in runs)
    t_limit = max(r.t_limit for r in runs)
    for i in range(n_max):
        if not any(alive[k] and not runs[k].done for k in range(len(runs))):
            break
        if progress is not None and i % runs[0].cam_every == 0:
            progress(i * runs[0].dt, t_limit)
        for k, run in enumerate(runs):
            if alive[k] and not run.done and i < run.n_max:
                run.step(i)
    return [None if alive[k] else r.finish(RunStatus.NO_PATH) for k, r in enumerate(runs)]


def _robot_clearance(runs: list[_Run]) -> float:
    best = math.inf
    for a in range(len(runs)):
        for b in range(a + 1, len(runs)):
            ta, tb = np.asarray(runs[a].rows["t"]), np.asarray(runs[b].rows["t"])
            if len(ta) == 0 or len(tb) == 0:
                continue
            ts = np.union1d(ta, tb)
            pa = [np.interp(ts, ta, runs[a].rows[c]) for c in ("x", "y")]
            pb = [np.interp(ts, tb, runs[b].rows[c]) for c in ("x", "y")]
            gap = np.hypot(pa[0] - pb[0], pa[1] - pb[1]) - runs[a].robot.radius \
                - runs[b].robot.radius
            best = min(best, float(gap.min()))
    return best


def _gather(scenario: Scenario, runs: list[_Run], early: list[SimResult | None],
            wall0: float, compile_s: float) -> FleetResult:
    robots: dict[str, SimResult] = {}
    for r, run, done in zip(scenario.robots, runs, early, strict=True):
        robots[r.name] = done if done is not None else run.finish(run.end_status())
    statuses = [res.status for res in robots.values()]
    status = RunStatus.REACHED
    for worst in _WORST:
        if worst in statuses:
            status = worst
            break
    wall = time.perf_counter() - wall0
    compile_s = min(compile_s, wall)
    t_end = max((res.metrics["time"] for res in robots.values()), default=0.0)
    metrics = {
        "time": t_end,
        "distance": float(sum(res.metrics["distance"] for res in robots.values())),
        "min_clearance": float(min(res.metrics["min_clearance"] for res in robots.values())),
        "robot_clearance": _robot_clearance(runs),
        "collisions": int(sum(res.metrics["collisions"] for res in robots.values())),
        "replans": int(sum(res.metrics["replans"] for res in robots.values())),
        "robots": len(robots),
        "wall_seconds": wall,
        "compile_seconds": compile_s,
        "real_time_factor": t_end / max(wall - compile_s, 1e-12),
    }
    return FleetResult(status, robots, metrics, scenario)


def simulate(scenario: Scenario | str | Path, **options: Any) -> SimResult | FleetResult:
    """:func:`prfplan.sim.simulate.simulate` for one robot, :func:`simulate_fleet` for a
    scenario with ``robots:`` (same keywords)."""
    if isinstance(scenario, (str, Path)):
        scenario = load_scenario(scenario)
    if isinstance(scenario, Scenario) and scenario.robots:
        return simulate_fleet(scenario, **options)
    return simulate_one(scenario, **options)
