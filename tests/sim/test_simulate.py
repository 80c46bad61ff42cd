"""Closed-loop simulation: reached without collisions (independent check of the driven
trace), replanning only when a detected obstacle blocks the path, missions, JSON."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely

from prfplan.demo import example_path
from prfplan.sim import simulate
from prfplan.world.obstacles import Circle, Rectangle
from prfplan.world.scenario import GridSpec, Mission, Robot, Scenario, load_scenario

ROBOT = Robot()


def scenario(obstacles=(), m=4, n=3, mission=None):
    grid = GridSpec((0.0, 0.0), (float(m), float(n)), 1.0)
    if mission is not None:
        return Scenario("t", grid, robot=ROBOT, obstacles=tuple(obstacles), mission=mission)
    return Scenario("t", grid, (0.0, 0.0), (float(m), float(n)), ROBOT, tuple(obstacles))


def independent_collisions(result) -> int:
    """Rows where the robot's circle overlaps a true obstacle active at that time (shapely;
    a circle's shapely geometry circumscribes the disk, so this check is conservative)."""
    tr = result.trajectory
    pts = shapely.points(np.column_stack([tr["x"], tr["y"]]))
    r = result.scenario.robot.radius
    # appearances deferred while the robot was in the way happen at their event's time
    appeared = {e.data["obstacle"]: e.t for e in result.events_of("appeared")}
    bad = np.zeros(len(tr["t"]), bool)
    for k, ob in enumerate(result.scenario.obstacles):
        start = appeared.get(k, ob.appear_at)
        start = -np.inf if start is None else start
        stop = np.inf if ob.vanish_at is None else ob.vanish_at
        active = (tr["t"] >= start) & (tr["t"] < stop)
        bad |= active & (shapely.distance(pts, ob.geometry) < r)
    return int(bad.sum())


def check_log(result):
    tr = result.trajectory
    lengths = {len(v) for v in tr.values()}
    assert len(lengths) == 1
    assert set(tr) == {"t", "x", "y", "theta", "v", "omega", "wl", "wr"}
    dt = np.diff(tr["t"])
    assert np.all(dt > 0) and np.all(dt <= 0.1 + 1e-12)
    d = result.scenario.robot
    assert np.max(np.abs(tr["wl"])) <= d.max_wheel_speed * (1 + 1e-9)
    assert np.max(np.abs(tr["wr"])) <= d.max_wheel_speed * (1 + 1e-9)
    step = d.max_wheel_accel * dt[0] * (1 + 1e-9) + 1e-9
    assert np.max(np.abs(np.diff(tr["wl"]))) <= step
    assert np.max(np.abs(np.diff(tr["wr"]))) <= step


def kinds(result):
    return [e.kind for e in result.events]


# the dynamic-world examples (dyn_*) are checked against the true motion in test_dynamic.py
EXAMPLES = sorted(p.stem for p in example_path("free_4x3").parent.glob("*.yaml")
                  if p.stem != "spec_example" and not p.stem.startswith("dyn_"))


@pytest.mark.parametrize("name", EXAMPLES)
def test_paper_cases_reached_without_collision(name):
    result = simulate(load_scenario(example_path(name)))
    assert result.status == "reached"
    assert result.metrics["collisions"] == 0 and independent_collisions(result) == 0
    if not any(ob.hidden or ob.is_dynamic for ob in result.scenario.obstacles):
        assert result.metrics["replans"] == 0
    check_log(result)
    goal = np.array(result.scenario.route[-1])
    assert np.hypot(result.trajectory["x"][-1] - goal[0], result.trajectory["y"][-1] - goal[1]) \
        < 0.03
    assert result.metrics["cross_track_max"] < 0.05
    assert result.metrics["distance"] == pytest.approx(
        np.sum(np.hypot(*np.diff(result.xy, axis=0).T)))
    assert kinds(result)[-2:] == ["waypoint", "reached"]
    assert len(result.events_of("waypoint")) == len(result.scenario.route) - 1


def test_spec_example_appearance_waits_until_the_robot_is_clear():
    # SPEC section 3's example: the rectangle [1, 1]-[2, 2] is due at t = 5 s right where
    # the robot is.  Things do not materialise on a robot: it appears once the robot is
    # clear (beyond its clearance plus stopping distance), and the run ends reached.
    result = simulate(load_scenario(example_path("spec_example")))
    assert result.status == "reached"
    appeared = result.events_of("appeared")
    assert len(appeared) == 1 and appeared[0].data["obstacle"] == 4
    assert appeared[0].t > 5.0
    assert independent_collisions(result) == 0
    check_log(result)


def test_appearance_far_from_the_robot_is_on_time():
    late = Rectangle((3.2, 0.2), (3.8, 0.6), appear_at=0.5)
    result = simulate(scenario([late]))
    appeared = result.events_of("appeared")
    assert len(appeared) == 1 and appeared[0].t == pytest.approx(0.5, abs=0.03)
    assert result.status == "reached" and independent_collisions(result) == 0


def test_hidden_obstacle_on_path_triggers_replan():
    result = simulate(scenario([Circle((2.0, 1.5), 0.25, hidden=True)]))
    assert result.status == "reached"
    assert result.metrics["replans"] >= 1
    assert independent_collisions(result) == 0 and result.metrics["min_clearance"] > 0
    k = kinds(result)
    assert k.index("detected") < k.index("replan")
    replan = result.events_of("replan")[0]
    assert replan.data["reason"] == "blocked" and replan.data["obstacles"] == [0]
    assert len(result.plans) == 1 + result.metrics["replans"]
    # the robot stopped before replanning
    row = int(np.searchsorted(result.trajectory["t"], replan.t))
    assert result.trajectory["v"][row - 1] == 0.0 and result.trajectory["omega"][row - 1] == 0.0
    check_log(result)


def test_hidden_obstacle_off_path_seen_but_no_replan():
    result = simulate(scenario([Circle((2.8, 1.0), 0.2, hidden=True)]))
    assert result.status == "reached"
    assert [e.data["obstacle"] for e in result.events_of("detected")] == [0]
    assert result.metrics["replans"] == 0 and len(result.plans) == 1
    assert independent_collisions(result) == 0


def test_obstacle_appearing_ahead_is_detected_and_avoided():
    result = simulate(scenario([Circle((3.0, 2.2), 0.25, appear_at=2.0)]))
    assert result.status == "reached"
    k = kinds(result)
    assert k.index("appeared") < k.index("detected") < k.index("replan")
    assert result.events_of("appeared")[0].t == pytest.approx(2.0)
    assert independent_collisions(result) == 0
    check_log(result)


def test_mission_repeat_keeps_knowledge():
    mission = Mission(((0.0, 0.0), (4.0, 3.0)), repeat=2)
    result = simulate(scenario([Circle((2.0, 1.5), 0.25, hidden=True)], mission=mission))
    assert result.status == "reached"
    wps = result.events_of("waypoint")
    assert [e.data["index"] for e in wps] == [1, 2, 3]
    assert [(e.data["x"], e.data["y"]) for e in wps] == [(4.0, 3.0), (0.0, 0.0), (4.0, 3.0)]
    assert all(a.t < b.t for a, b in zip(wps, wps[1:], strict=False))
    replans = result.events_of("replan")
    assert len(replans) >= 1 and all(e.t < wps[0].t for e in replans)  # first traversal only
    assert len(result.events_of("detected")) == 1  # known from then on
    assert independent_collisions(result) == 0
    check_log(result)


def test_without_camera_a_hidden_obstacle_is_hit():
    result = simulate(scenario([Circle((2.0, 1.5), 0.25, hidden=True)]), camera=False)
    assert result.status == "collision"
    assert result.metrics["collisions"] == 1 and result.metrics["min_clearance"] < 0
    event = result.events_of("collision")[0]
    assert event.data["obstacle"] == 0
    # the trace ends at the first overlapping row, found independently too
    assert independent_collisions(result) >= 1
    tr = result.trajectory
    d = math.hypot(tr["x"][-2] - 2.0, tr["y"][-2] - 1.5)
    assert d >= 0.25 + ROBOT.radius - 1e-9


def test_timeout_and_no_path():
    result = simulate(scenario(), t_max=2.0)
    assert result.status == "timeout" and result.trajectory["t"][-1] <= 2.0 + 1e-9
    blocked = simulate(scenario([Circle((4.0, 3.0), 0.5)]))
    assert blocked.status == "no_path" and kinds(blocked) == ["no_path"]


def test_json_document_keys():
    result = simulate(scenario([Circle((2.0, 1.5), 0.25, hidden=True)]))
    doc = result.to_json()
    assert set(doc) == {"status", "trajectory", "events", "metrics"}
    assert set(doc["trajectory"]) == {"t", "x", "y", "theta", "v", "omega"}
    assert doc["status"] == "reached"
    assert all({"t", "kind"} <= set(e) for e in doc["events"])
    for key in ("time", "distance", "min_clearance", "replans", "cross_track_mean",
                "cross_track_max", "collisions", "wall_seconds", "real_time_factor"):
        assert key in doc["metrics"]
    text = json.dumps(doc, allow_nan=False)
    assert json.loads(text)["metrics"]["replans"] == result.metrics["replans"]
    assert len(doc["trajectory"]["t"]) == len(result.trajectory["t"])


def test_only_the_path_ahead_of_the_robot_counts_as_blocked():
    from prfplan.sim.simulate import path_progress, rest_of_path_blocked

    path = np.column_stack([np.linspace(0.0, 4.0, 81), np.zeros(81)])  # 0.05 m apart
    behind = [Circle((1.0, 0.1), 0.05)]
    ahead = [Circle((3.5, 0.1), 0.05)]
    prog = 0
    for x in np.arange(0.0, 3.0, 0.05):  # followed frame by frame, as the loop does
        prog = path_progress(path, prog, x, 0.0)
    assert 2.9 - 1e-9 <= path[prog, 0] <= 2.95 + 1e-9  # the segment under the robot
    assert not rest_of_path_blocked(path, prog, (3.0, 0.0), behind, 0.1)
    assert rest_of_path_blocked(path, prog, (3.0, 0.0), ahead, 0.1)


def _leaving_angle(points: np.ndarray) -> float:
    """Direction (rad) in which a path leaves its first point."""
    d = np.diff(points, axis=0)
    k = int(np.flatnonzero(np.hypot(d[:, 0], d[:, 1]) > 1e-9)[0])
    return math.atan2(d[k, 1], d[k, 0])


@pytest.mark.parametrize("name", ["hidden_obstacle", "dyn_oncoming"])
def test_a_replan_leaves_tangent_to_the_heading(name):
    # SPEC section 7: a replan starts from the pose, heading included
    result = simulate(load_scenario(example_path(name)))
    assert result.status == "reached"
    replans = result.events_of("replan")
    met = [e for e in replans if e.data.get("heading_met")]
    assert met, [e.data for e in replans]
    for e in met:
        t, points = result.plans[e.data["plan"]]
        assert t == e.t
        assert np.allclose(points[0], (e.data["x"], e.data["y"]), atol=1e-9)
        gap = math.remainder(_leaving_angle(points) - e.data["theta"], 2 * math.pi)
        assert abs(gap) < math.radians(1.0), (e.t, math.degrees(gap))
    # no turn on the spot where the new curve begins: the heading holds as it sets out
    tr = result.trajectory
    for e in met:
        k = int(np.searchsorted(tr["t"], e.t))
        turn = np.remainder(tr["theta"][k:k + 15] - e.data["theta"] + math.pi, 2 * math.pi)
        assert np.all(np.abs(turn - math.pi) < math.radians(5.0)), e.t
