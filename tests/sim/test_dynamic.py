"""Dynamic worlds (issue 10): moving obstacles, prediction, waiting, retries, deferred
appearances, lidar -- each run checked against the TRUE motion (tests/sim/truth.py)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from prfplan.demo import example_path
from prfplan.errors import ConfigError
from prfplan.sim import simulate
from prfplan.sim.world import DynamicWorld
from prfplan.world.obstacles import Circle, Motion, Rectangle
from prfplan.world.scenario import (
    Camera,
    GridSpec,
    Lidar,
    Robot,
    Scenario,
    load_scenario,
    scenario_from_dict,
)

from .truth import min_gap, raw_scenario, robots_min_gap, true_offset

DONE_WHEN = ["dyn_crossing_walker", "dyn_patrol_corridor", "dyn_lidar_hidden",
             "goal_opens", "dyn_oncoming"]
HERE = Path(__file__).resolve().parent


def scenario_path(name: str) -> Path:
    """An example scenario, or one kept with these tests (tests/sim/scenarios)."""
    own = HERE / "scenarios" / f"{name}.yaml"
    return own if own.is_file() else Path(example_path(name))


def run_checked(name: str):
    path = scenario_path(name)
    result = simulate(load_scenario(path))
    doc = result.to_json()
    gap = min_gap(raw_scenario(path), doc["trajectory"], doc["events"],
                  result.scenario.robot.radius)
    return result, doc, gap


@pytest.mark.parametrize("name", DONE_WHEN)
def test_done_when_scenarios_reach_without_contact(name):
    result, doc, gap = run_checked(name)
    assert result.status == "reached", [(e.t, e.kind, e.data) for e in result.events]
    assert gap > 0.0, gap
    assert result.metrics["collisions"] == 0
    # the simulator's own clearance agrees with the independent one
    assert result.metrics["min_clearance"] == pytest.approx(gap, abs=1e-6)


def test_crossing_walker_waits_or_goes_around_and_says_so():
    result, _, _ = run_checked("dyn_crossing_walker")
    kinds = {e.kind for e in result.events}
    assert "waiting" in kinds or any(e.data.get("choice") == "around"
                                     for e in result.events_of("replan"))


def test_oncoming_obstacle_is_avoided_by_a_way_around():
    result, _, gap = run_checked("dyn_oncoming")
    assert any(e.data.get("choice") == "around" for e in result.events_of("replan"))
    assert gap > 0.1


def test_goal_boxed_in_until_6_s_waits_and_retries():
    result, _, _ = run_checked("goal_opens")
    first = result.events_of("no_path")[0]
    assert first.t == 0.0 and first.data["retry"] is True
    replan = result.events_of("replan")[0]
    assert replan.data["reason"] == "retry" and replan.t >= 6.0
    # it stood still until then
    tr = result.trajectory
    before = tr["t"] < 6.0
    assert np.ptp(tr["x"][before]) < 1e-9 and np.ptp(tr["y"][before]) < 1e-9


def test_lidar_only_finds_hidden_obstacles_and_is_reproducible():
    result, doc, _ = run_checked("dyn_lidar_hidden")
    seen = {e.data["obstacle"] for e in result.events_of("detected")}
    assert seen == {0, 1, 2}
    assert {e.data["sensor"] for e in result.events_of("detected")} == {"lidar"}
    again = simulate(load_scenario(example_path("dyn_lidar_hidden"))).to_json()
    assert again["trajectory"] == doc["trajectory"]


def test_a_collision_with_a_moving_obstacle_is_reported():
    # blind to it: hidden and no sensor sees it (camera off), so it runs the robot over
    grid = GridSpec((0.0, 0.0), (6.0, 2.0), 0.5)
    walker = Circle((6.0, 1.0), 0.3, hidden=True, motion=Motion(velocity=(-0.3, 0.0)))
    sc = Scenario("blind", grid, (0.0, 1.0), (6.0, 1.0), Robot(), (walker,))
    result = simulate(sc, camera=False)
    assert result.status == "collision"
    ev = result.events_of("collision")[0]
    assert ev.data["moving"] is True and ev.data["obstacle"] == 0
    # the true walker centre at the collision row really is within reach
    t, x, y = ev.t, ev.data["x"], ev.data["y"]
    dx, dy = true_offset({"velocity": [-0.3, 0.0]}, t)
    assert math.hypot(x - 6.0 - dx, y - 1.0 - dy) < 0.3 + Robot().radius
    # min_clearance is over the trace as returned (the rows after the hit are cut)
    tr = result.trajectory
    d = np.hypot(tr["x"] - (6.0 - 0.3 * tr["t"]), tr["y"] - 1.0) - 0.3 - Robot().radius
    assert result.metrics["min_clearance"] == pytest.approx(float(d.min()), abs=1e-9)


def test_world_moves_obstacles_exactly():
    m = Motion(waypoints=((1.0, 3.0), (4.0, 3.0)), speed=0.3, loop=True)
    box = Rectangle((1.0, 3.0), (1.4, 3.4), motion=m)
    world = DynamicWorld([box])
    for t in (0.0, 3.3, 10.0, 14.2, 21.7):
        dx, dy = true_offset(m.to_dict(), t)
        assert np.allclose(m.offset(t), (dx, dy))
        # a ray from below through the box's true centre hits its bottom edge
        cx, cy = 1.2 + dx, 3.2 + dy
        r, h = world.raycast((cx, 0.0), np.array([math.pi / 2]), 10.0, t)
        assert h[0] == 0 and r[0] == pytest.approx(3.0 + dy)
        assert world.distance(np.array([[cx, cy]]), t)[0] == 0.0


def test_deferred_appearance_is_an_event_with_its_scheduled_time():
    result = simulate(load_scenario(example_path("spec_example")))
    ev = result.events_of("deferred")
    assert len(ev) == 1 and ev[0].data == {"obstacle": 4, "scheduled": 5.0}
    app = result.events_of("appeared")[0]
    assert app.data["scheduled"] == 5.0 and app.t > 5.0


def test_an_appearance_covering_the_map_is_not_postponed_forever():
    grid = GridSpec((0.0, 0.0), (4.0, 3.0), 1.0)
    cover = Rectangle((-1.0, -1.0), (5.0, 4.0), appear_at=0.5)
    result = simulate(Scenario("cover", grid, (0.0, 0.0), (4.0, 3.0), Robot(), (cover,)))
    assert result.status == "collision"
    assert result.events_of("appeared")[0].t == pytest.approx(0.5)


def test_moving_and_lidar_keys_load_and_bad_ones_fail_in_one_line(tmp_path):
    base = {"grid": {"size": [4, 3], "cell": 1}, "start": [0, 0], "goal": [4, 3]}
    sc = scenario_from_dict({**base, "seed": 3, "robot": {
        "camera": None, "lidar": {"range": 3, "beams": 90}, "stop_within_sensing": True},
        "obstacles": [{"type": "circle", "center": [2, 1], "radius": 0.3,
                       "motion": {"velocity": [0, 0.2]}}]})
    assert sc.robot.camera is None and sc.robot.lidar.beams == 90 and sc.seed == 3
    assert sc.obstacles[0].motion.velocity == (0.0, 0.2)
    bad = {**base, "obstacles": [{"type": "circle", "center": [2, 1], "radius": 0.3,
                                  "motion": {"waypoints": [[1, 1], [2, 2]]}}]}
    with pytest.raises(ConfigError, match=r"obstacles\[0\]\.motion\.speed"):
        scenario_from_dict(bad)
    with pytest.raises(ConfigError, match=r"robot\.lidar\.beams"):
        scenario_from_dict({**base, "robot": {"lidar": {"beams": 0}}})


def _slow_braking(stop: bool) -> Scenario:
    # a = 0.05 * 4 = 0.2 m/s^2: 0.625 m to stop from 0.5 m/s; the camera sees 0.5 m
    robot = Robot(max_wheel_accel=4.0, camera=Camera(60.0, 0.5), stop_within_sensing=stop)
    grid = GridSpec((0.0, 0.0), (8.0, 3.0), 0.5)
    return Scenario("slow", grid, (0.0, 1.5), (8.0, 1.5), robot,
                    (Circle((5.0, 1.5), 0.3, hidden=True),))


def test_stop_within_sensing_caps_speed_so_the_robot_can_stop_in_what_it_saw():
    fast = simulate(_slow_braking(False))
    assert fast.status == "collision"  # it sees the obstacle too late to stop
    safe = simulate(_slow_braking(True))
    assert safe.status == "reached" and safe.metrics["collisions"] == 0
    a, d = 0.2, 0.5 - 0.2
    assert np.max(np.abs(safe.trajectory["v"])) <= math.sqrt(2 * a * d) + 1e-9


def test_cli_t_max_limits_the_run_and_bad_values_are_one_line(tmp_path, capsys):
    from prfplan.cli.main import main

    out = tmp_path / "sim.json"
    code = main(["simulate", str(example_path("dyn_oncoming")), "--t-max", "3",
                 "--json", str(out)])
    doc = json.loads(out.read_text())
    assert code != 0 and doc["status"] == "timeout"
    assert doc["trajectory"]["t"][-1] <= 3.0 + 1e-9
    capsys.readouterr()
    with pytest.raises(SystemExit) as refused:  # the parser checks the range
        main(["simulate", str(example_path("dyn_oncoming")), "--t-max", "0"])
    assert refused.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--t-max" in err[0]


def test_a_vanished_door_opens_a_shortcut_and_the_robot_takes_it():
    result, _, gap = run_checked("shortcut")
    assert result.status == "reached" and gap > 0
    short = [e for e in result.events_of("replan") if e.data["reason"] == "shortcut"]
    assert len(short) == 1 and short[0].t >= 2.0 and short[0].data["saves"] > 2.0
    # it went through the door (x = 3 crossed above the remaining wall piece at y < 1)
    tr = result.trajectory
    k = int(np.argmin(np.abs(tr["x"] - 3.0)))
    assert tr["y"][k] > 1.2


def test_a_marginal_shortcut_is_not_taken():
    # the same door, but the way round is barely longer: no replan for it (hysteresis)
    sc = load_scenario(scenario_path("shortcut"))
    door, low = sc.obstacles
    near = Rectangle((2.8, 3.0), (3.2, 4.0), vanish_at=2.0)
    result = simulate(Scenario("marginal", sc.grid, sc.start, sc.goal, sc.robot, (near,)))
    assert result.status == "reached"
    assert not [e for e in result.events_of("replan") if e.data["reason"] == "shortcut"]


def test_two_robots_swapping_ends_both_reach_without_contact():
    path = example_path("dyn_swap_ends")
    result = simulate(load_scenario(path))
    doc = result.to_json()
    assert doc["status"] == "reached" and set(doc["robots"]) == {"r1", "r2"}
    raw = raw_scenario(path)
    radii = {}
    for name, entry in doc["robots"].items():
        assert entry["status"] == "reached"
        assert set(entry) == {"status", "trajectory", "events", "metrics"}
        radius = result.robots[name].scenario.robot.radius
        radii[name] = radius
        assert min_gap(raw, entry["trajectory"], entry["events"], radius) > 0
        end = raw["robots"][[r["name"] for r in raw["robots"]].index(name)]["goal"]
        tr = entry["trajectory"]
        assert math.hypot(tr["x"][-1] - end[0], tr["y"][-1] - end[1]) < 0.03
    gap = robots_min_gap({n: e["trajectory"] for n, e in doc["robots"].items()}, radii)
    assert gap > 0.0
    assert doc["metrics"]["robot_clearance"] == pytest.approx(gap, abs=1e-9)
    # each saw the other and dealt with it as a moving obstacle
    for entry in doc["robots"].values():
        assert any(e["kind"] == "detected" and e["obstacle"] == 1 for e in entry["events"])
        assert any(e["kind"] in ("waiting", "replan") for e in entry["events"])


def test_bug2_runs_a_lidar_only_robot_with_its_lidar_range():
    from prfplan.sim.bug2 import simulate_bug2

    grid = GridSpec((0.0, 0.0), (4.0, 2.0), 0.5)
    robot = Robot(camera=None, lidar=Lidar(range=1.5, beams=90))
    sc = Scenario("bug2-lidar", grid, (0.0, 1.0), (4.0, 1.0), robot,
                  (Circle((2.0, 1.0), 0.3, hidden=True),))
    result = simulate_bug2(sc)
    assert result.status == "reached"
    assert [e.data["index"] for e in result.events_of("waypoint")] == [1]


def test_distance_along_matches_shapes_moved_one_by_one():
    from prfplan.world.obstacles import Polygon

    rng = np.random.default_rng(3)
    obs = (Circle((1.0, 1.0), 0.3, motion=Motion(velocity=(0.2, 0.1))),
           Rectangle((2.0, 0.0), (2.5, 0.4), appear_at=1.0,
                     motion=Motion(waypoints=((2.0, 0.0), (2.0, 2.0)), speed=0.4, loop=True)),
           Polygon(((3.0, 3.0), (3.6, 3.1), (3.2, 3.7)), vanish_at=4.0),
           Circle((0.0, 3.0), 0.2))
    world = DynamicWorld(obs)
    pts = rng.uniform(-0.5, 4.5, (40, 2))
    ts = rng.uniform(0.0, 8.0, 40)
    d, which = world.distance_along(pts, ts)
    for p, t, dk, wk in zip(pts, ts, d, which, strict=True):
        here = [(float(ob.at(t).distance(p)[0]), k) for k, ob in enumerate(obs)
                if ob.active_at(t)]
        best = min(here)
        assert dk == pytest.approx(best[0], abs=1e-12) and wk == best[1]
