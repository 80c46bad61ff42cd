"""The paper's simulation cases (Figs. 15-20) and the hidden-obstacle case, driven."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from prfplan.demo import SIMULATION_CASES, example_path
from prfplan.robot.model import DiffDrive
from prfplan.sim import simulate
from prfplan.trajectory.profile import velocity_profile
from prfplan.world import load_scenario

RESULTS = {}


def run(name):
    if name not in RESULTS:
        RESULTS[name] = simulate(load_scenario(example_path(name)))
    return RESULTS[name]


def trace_collisions(result) -> int:
    """Independent check: robot circle vs the true geometry active at each logged time."""
    tr = result.trajectory
    pts = shapely.points(np.column_stack([tr["x"], tr["y"]]))
    appeared = {e.data["obstacle"]: e.t for e in result.events_of("appeared")}
    bad = np.zeros(len(tr["t"]), bool)
    for k, ob in enumerate(result.scenario.obstacles):
        start = appeared.get(k, ob.appear_at)
        start = -np.inf if start is None else start
        stop = np.inf if ob.vanish_at is None else ob.vanish_at
        if hasattr(ob, "radius"):
            d = shapely.distance(pts, shapely.Point(ob.center)) - ob.radius
        else:
            d = shapely.distance(pts, ob.geometry)
        bad |= (tr["t"] >= start) & (tr["t"] < stop) & (d < result.scenario.robot.radius)
    return int(bad.sum())


@pytest.mark.parametrize("name", [n for n, _ in SIMULATION_CASES])
def test_case_is_reached_without_collision_within_limits(name):
    result = run(name)
    assert result.status == "reached"
    assert trace_collisions(result) == 0 and result.metrics["collisions"] == 0
    drive = DiffDrive.from_robot(result.scenario.robot)
    tr = result.trajectory
    assert np.abs(tr["wl"]).max() <= drive.max_wheel_speed + 1e-9
    assert np.abs(tr["wr"]).max() <= drive.max_wheel_speed + 1e-9
    dw = np.abs(np.diff(np.column_stack([tr["wl"], tr["wr"]]), axis=0))
    assert dw.max() <= drive.max_wheel_accel * 0.02 + 1e-9
    assert result.metrics["cross_track_max"] <= 0.5 * result.scenario.robot.radius


@pytest.mark.parametrize("name", [n for n, _ in SIMULATION_CASES[:6]])
def test_known_world_needs_no_replan_and_meets_the_profile_time(name):
    result = run(name)
    assert result.metrics["replans"] == 0
    (_t0, curve), = result.plans
    profile = velocity_profile(curve, DiffDrive.from_robot(result.scenario.robot))
    assert profile.total_time - 0.05 <= result.metrics["time"] <= 1.10 * profile.total_time


def test_hidden_obstacle_on_the_path_is_detected_and_replanned():
    result = run("hidden_obstacle")
    kinds = [e.kind for e in result.events]
    assert "detected" in kinds and result.metrics["replans"] >= 1
    assert kinds.index("detected") < kinds.index("replan")


def test_mission_keeps_knowledge_between_traversals():
    result = run("mission_store")
    waypoints = [e for e in result.events if e.kind == "waypoint"]
    assert [e.data["index"] for e in waypoints] == [1, 2, 3]
    replans = [e.t for e in result.events if e.kind == "replan"]
    # whatever the first traversal learned, the later ones need no replan for it
    assert all(t < waypoints[0].t for t in replans if t)
