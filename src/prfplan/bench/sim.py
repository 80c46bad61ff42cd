"""Simulation speed (SPEC section 4: ``>= 100x`` real time with the camera on).

:func:`bench_sim` builds a seeded ``size x size`` m world (1 m cells) with ``obstacles``
random circles and rectangles (a share of them hidden, so the camera has something to
find and the robot replans), keeps the start and goal corners free, and simulates it with
the camera on and off.  Real-time factor = simulated seconds / wall-clock seconds of the
whole :func:`prfplan.sim.simulate` call (planning and replanning included).  A warm-up run
on a small scenario first keeps one-off compilation out of the figures.  Nothing is
asserted.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

TARGET_REAL_TIME_FACTOR = 100.0


def bench_world(size: int = 20, obstacles: int = 50, seed: int = 0, hidden: float = 0.3):
    """The seeded benchmark scenario: ``(0, 0) -> (size, size)``, ``obstacles`` shapes of
    0.2-0.5 m radius (circles) or 0.3-1.2 m sides (rectangles), ``hidden`` share of them
    hidden; none within 1.5 m of the start or goal."""
    from prfplan.world.obstacles import Circle, Obstacle, Rectangle
    from prfplan.world.scenario import GridSpec, Robot, Scenario

    rng = np.random.default_rng(seed)
    out: list[Obstacle] = []
    ends = np.array([[0.0, 0.0], [size, size]], float)
    while len(out) < obstacles:
        c = rng.uniform(0.5, size - 0.5, 2)
        if np.min(np.hypot(*(ends - c).T)) < 1.5 + 0.8:
            continue
        hide = bool(rng.random() < hidden)
        if rng.random() < 0.5:
            out.append(Circle(tuple(c), float(rng.uniform(0.2, 0.5)), hidden=hide))
        else:
            w, h = rng.uniform(0.3, 1.2, 2)
            out.append(Rectangle((c[0] - w / 2, c[1] - h / 2), (c[0] + w / 2, c[1] + h / 2),
                                 hidden=hide))
    grid = GridSpec((0.0, 0.0), (float(size), float(size)), 1.0)
    return Scenario(f"bench-{size}x{size}-{obstacles}-seed{seed}", grid, (0.0, 0.0),
                    (float(size), float(size)), Robot(), tuple(out))


def bench_sim(size: int = 20, obstacles: int = 50, seed: int = 0, repeats: int = 3,
              dt: float = 0.02, camera_period: float = 0.1,
              log: Callable[[str], None] | None = None) -> dict:
    """Real-time factor of :func:`prfplan.sim.simulate` with the camera on vs off.

    Returns ``{"world", "camera_on", "camera_off", "target", "met"}``; each run entry has
    the best (max) and median real-time factor over ``repeats``, the status, simulated
    time, replans, detections, wall and planning seconds, and the per-step cost.
    """
    from prfplan.sim.simulate import simulate as simulate_one
    from prfplan.world.obstacles import Circle
    from prfplan.world.scenario import GridSpec, Robot, Scenario

    warm = Scenario("warm-up", GridSpec((0.0, 0.0), (4.0, 3.0), 1.0), (0.0, 0.0), (4.0, 3.0),
                    Robot(), (Circle((2.0, 1.5), 0.25, hidden=True),))
    simulate_one(warm)
    scenario = bench_world(size, obstacles, seed)
    result: dict = {"world": {"name": scenario.name, "size_m": size, "obstacles": obstacles,
                              "hidden": int(sum(o.hidden for o in scenario.obstacles)),
                              "seed": seed, "dt": dt, "camera_period": camera_period}}
    for key, camera in (("camera_on", True), ("camera_off", False)):
        rtf, runs = [], []
        for _ in range(max(1, repeats)):
            t0 = time.perf_counter()
            r = simulate_one(scenario, dt=dt, camera_period=camera_period, camera=camera)
            wall = time.perf_counter() - t0
            rtf.append(r.metrics["time"] / wall)
            runs.append(r)
        r = runs[-1]
        steps = len(r.trajectory["t"])
        entry = {
            "status": r.status,
            "real_time_factor": float(max(rtf)),
            "real_time_factor_median": float(np.median(rtf)),
            "sim_seconds": r.metrics["time"],
            "wall_seconds": float(r.metrics["wall_seconds"]),
            "plan_seconds": float(r.metrics["plan_seconds"]),
            "replans": r.metrics["replans"],
            "detections": r.metrics["detections"],
            "collisions": r.metrics["collisions"],
            "steps": steps,
            "us_per_step": 1e6 * (r.metrics["wall_seconds"] - r.metrics["plan_seconds"])
            / max(steps, 1),
        }
        result[key] = entry
        if log is not None:
            log(f"{key}: {entry['status']}, {entry['sim_seconds']:.1f} s simulated, "
                f"RTF {entry['real_time_factor']:.0f}x (median "
                f"{entry['real_time_factor_median']:.0f}x), {entry['replans']} replans, "
                f"{entry['detections']} detections, planning {entry['plan_seconds']:.3f} s, "
                f"{entry['us_per_step']:.0f} us/step")
    result["target"] = TARGET_REAL_TIME_FACTOR
    result["met"] = result["camera_on"]["real_time_factor"] >= TARGET_REAL_TIME_FACTOR
    return result


def dynamic_world(seed: int = 0, movers: int = 10, beams: int = 360):
    """The seeded dynamic benchmark scenario (issue 10): a 12 x 8 m room (0.5 m cells),
    ``movers`` moving obstacles (patrols along seeded loops, 0.15-0.3 m circles and boxes,
    0.1-0.3 m/s, half of them hidden) and two robots swapping ends, each with a
    ``beams``-beam 360-degree lidar of 4 m range (10 Hz) beside its camera."""
    from prfplan.world.obstacles import Circle, Motion, Obstacle, Rectangle
    from prfplan.world.scenario import FleetRobot, GridSpec, Lidar, Robot, Scenario

    rng = np.random.default_rng(seed)
    ends = np.array([[0.0, 4.0], [12.0, 4.0]])
    out: list[Obstacle] = []
    while len(out) < movers:
        c = rng.uniform([2.0, 1.0], [10.0, 7.0])
        if np.min(np.hypot(*(ends - c).T)) < 2.0:
            continue
        d = rng.normal(size=2)
        d = d / np.linalg.norm(d) * rng.uniform(1.0, 3.0)
        wps = (tuple(c), tuple(np.clip(c + d, [0.5, 0.5], [11.5, 7.5])))
        motion = Motion(waypoints=wps, speed=float(rng.uniform(0.1, 0.3)), loop=True)
        hide = len(out) % 2 == 1
        if rng.random() < 0.5:
            out.append(Circle(wps[0], float(rng.uniform(0.15, 0.3)), hidden=hide,
                              motion=motion))
        else:
            h = float(rng.uniform(0.15, 0.3))
            out.append(Rectangle((c[0] - h, c[1] - h), (c[0] + h, c[1] + h), hidden=hide,
                                 motion=motion))
    robot = Robot(lidar=Lidar(range=4.0, beams=beams, fov_deg=360.0, rate_hz=10.0))
    fleet = (FleetRobot("r1", tuple(ends[0]), tuple(ends[1]), robot=robot),
             FleetRobot("r2", tuple(ends[1]), tuple(ends[0]), robot=robot))
    grid = GridSpec((0.0, 0.0), (12.0, 8.0), 0.5)
    return Scenario(f"bench-dynamic-{movers}-movers-seed{seed}", grid, fleet[0].start,
                    fleet[0].goal, robot, tuple(out), seed=seed, robots=fleet)


def bench_dynamic(seed: int = 0, repeats: int = 3, t_max: float = 60.0,
                  log: Callable[[str], None] | None = None) -> dict:
    """Real-time factor of a fleet run in :func:`dynamic_world` (10 moving obstacles, a
    360-beam lidar on each of two robots), warm: one run first keeps compilation out.
    Returns ``{"world", "status", "real_time_factor" (best), "real_time_factor_median",
    "sim_seconds", "wall_seconds", "robots", "target", "met"}``; nothing is asserted."""
    from prfplan.sim import simulate_fleet

    scenario = dynamic_world(seed)
    simulate_fleet(scenario, t_max=t_max)  # warm-up (numba, caches)
    rtf, runs = [], []
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        r = simulate_fleet(scenario, t_max=t_max)
        rtf.append(r.metrics["time"] / (time.perf_counter() - t0))
        runs.append(r)
    r = runs[-1]
    result = {
        "world": {"name": scenario.name, "moving_obstacles": len(scenario.obstacles),
                  "robots": len(scenario.robots), "lidar_beams": 360, "seed": seed},
        "status": r.status.value,
        "robots": {name: res.status.value for name, res in r.robots.items()},
        "real_time_factor": float(max(rtf)),
        "real_time_factor_median": float(np.median(rtf)),
        "sim_seconds": r.metrics["time"],
        "wall_seconds": r.metrics["wall_seconds"],
        "collisions": r.metrics["collisions"],
        "target": TARGET_REAL_TIME_FACTOR,
    }
    result["met"] = result["real_time_factor"] >= TARGET_REAL_TIME_FACTOR
    if log is not None:
        log(f"dynamic: {result['status']} {result['robots']}, {result['sim_seconds']:.1f} s "
            f"simulated, RTF {result['real_time_factor']:.0f}x (median "
            f"{result['real_time_factor_median']:.0f}x)")
    return result


if __name__ == "__main__":  # pragma: no cover
    import json

    print(json.dumps(bench_sim(log=print), indent=1))
