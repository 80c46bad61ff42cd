"""Bug2 baseline (prfplan.sim.bug2): free space, a circle, a wall, an enclosed goal, clusters."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import shapely

from prfplan.errors import InputError
from prfplan.robot.model import DiffDrive
from prfplan.sim.bug2 import Bug2Params, simulate_bug2
from prfplan.sim.simulate import SimResult
from prfplan.sim.world import DynamicWorld
from prfplan.world.obstacles import Circle, Rectangle
from prfplan.world.scenario import GridSpec, Mission, Scenario

KEYS = ("t", "x", "y", "theta", "v", "omega", "wl", "wr")


def _scenario(obstacles, goal=(4.0, 0.0), **kw):
    return Scenario(name="bug2", grid=GridSpec((0.0, -1.0), (4.0, 2.0), 1.0), start=(0.0, 0.0),
                    goal=goal, obstacles=tuple(obstacles), **kw)


def _true_geometry(obstacles):
    """Exact-enough shapely geometry, built here independently of the world module."""
    parts = []
    for o in obstacles:
        if isinstance(o, Circle):
            parts.append(shapely.Point(o.center).buffer(o.radius, quad_segs=256))
        else:
            parts.append(shapely.box(*o.min, *o.max))
    return shapely.union_all(parts)


def _check_trace(result, scenario):
    """Logged arrays consistent; wheel limits hold; the driven trace never collides."""
    tr = result.trajectory
    n = len(tr["t"])
    assert n > 1 and all(len(tr[k]) == n for k in KEYS)
    assert np.allclose(np.diff(tr["t"]), 0.02)
    drive = DiffDrive.from_robot(scenario.robot)
    assert np.max(np.abs(tr["wl"])) <= drive.max_wheel_speed * (1 + 1e-9)
    assert np.max(np.abs(tr["wr"])) <= drive.max_wheel_speed * (1 + 1e-9)
    acc = drive.max_wheel_accel * 0.02 * (1 + 1e-9)
    assert np.max(np.abs(np.diff(tr["wl"]))) <= acc
    assert np.max(np.abs(np.diff(tr["wr"]))) <= acc
    assert abs(tr["v"][0]) <= drive.a_max * 0.02 + 1e-12  # starts from rest
    if scenario.obstacles:
        geom = _true_geometry(scenario.obstacles)
        trace = shapely.LineString(np.column_stack([tr["x"], tr["y"]]))
        gap = trace.distance(geom) - scenario.robot.radius
        assert gap > 0.0
        assert result.metrics["min_clearance"] == pytest.approx(gap, abs=0.01)
    assert result.metrics["collisions"] == 0
    assert result.metrics["max_wheel_speed"] <= drive.max_wheel_speed * (1 + 1e-9)


def test_free_space_straight_line():
    sc = _scenario([])
    r = simulate_bug2(sc)
    assert isinstance(r, SimResult)
    assert r.status == "reached" and r.plans == ()
    _check_trace(r, sc)
    tr = r.trajectory
    assert np.max(np.abs(tr["y"])) < 1e-9  # on the m-line
    assert math.hypot(tr["x"][-1] - 4.0, tr["y"][-1]) < 0.02
    v_max, a_max = sc.robot.max_speed, sc.robot.max_accel
    ideal = 4.0 / v_max + v_max / a_max  # trapezoid: cruise + the two acceleration phases
    assert ideal - 0.05 <= r.metrics["time"] <= ideal + 0.5
    assert r.metrics["distance"] == pytest.approx(4.0, abs=0.02)
    assert [e.kind for e in r.events] == ["waypoint", "reached"]  # as PRF's simulator


@pytest.mark.parametrize("side", ["left", "right"])
def test_circle_on_the_m_line(side):
    sc = _scenario([Circle((2.0, 0.0), 0.5)])
    r = simulate_bug2(sc, side=side)
    assert r.status == "reached"
    _check_trace(r, sc)
    kinds = [e.kind for e in r.events]
    assert kinds.count("hit") == 1 and kinds.count("leave") == 1 and kinds[-1] == "reached"
    assert r.metrics["distance"] > 4.0 + 0.5
    y = r.trajectory["y"]
    # left hand on the wall: the robot turns right (goes below the circle); right: above
    if side == "left":
        assert y.min() < -0.7 and y.max() < 0.3
    else:
        assert y.max() > 0.7 and y.min() > -0.3
    hit = next(e for e in r.events if e.kind == "hit")
    leave = next(e for e in r.events if e.kind == "leave")
    assert leave.data["goal_distance"] < hit.data["goal_distance"]
    assert abs(leave.data["y"]) < 0.02  # leaves on the m-line
    # the circle is on the map (not hidden): known from the start, as for PRF
    assert r.detections == ()


def test_rectangle_wall():
    sc = replace(_scenario([Rectangle((2.0, -0.8), (2.3, 0.8))]),
                 grid=GridSpec((0.0, -2.0), (4.0, 4.0), 1.0))
    r = simulate_bug2(sc)
    assert r.status == "reached"
    _check_trace(r, sc)
    assert r.metrics["distance"] > 4.0 + 2 * 0.8
    assert r.metrics["time"] > r.metrics["distance"] / sc.robot.max_speed


@pytest.mark.parametrize("sensor", ["robot", "ring"])
def test_bug2_stays_inside_the_grid_box(sensor):
    # the wall leaves 0.2 m to the box's edge (y = +-1), less than the follower's offset:
    # the way round runs outside the box, which Bug2 does not take -- it comes back to the
    # hit point (no_path, as PRF: no way inside the box) with its centre inside the box
    sc = _scenario([Rectangle((2.0, -0.8), (2.3, 0.8))])
    r = simulate_bug2(sc, params=Bug2Params(sensor=sensor), t_max=120.0)
    assert r.status == "no_path" and r.events[-1].data["reason"] == "loop"
    _check_trace(r, sc)
    assert np.abs(r.trajectory["y"]).max() <= 1.0
    assert r.trajectory["x"].min() >= -0.02  # at most the start's overshoot
    # a big robot (radius 0.6) in the paper's dense passage: it does not fit (PRF says
    # no_path too); before, Bug2 went round outside the box, 1.16 m beyond its edge
    from prfplan.demo import example_path
    from prfplan.world.scenario import load_scenario

    big = load_scenario(example_path("fig17_dense_passage"))
    big = replace(big, robot=replace(big.robot, radius=0.6))
    r = simulate_bug2(big, params=Bug2Params(sensor=sensor))
    assert r.status == "no_path" and r.metrics["collisions"] == 0
    (x0, y0), (w, h) = big.grid.origin, big.grid.size
    tr = r.trajectory
    assert tr["x"].min() >= x0 - 0.02 and tr["x"].max() <= x0 + w + 0.02
    assert tr["y"].min() >= y0 - 0.02 and tr["y"].max() <= y0 + h + 0.02


def test_enclosed_goal_is_no_path():
    walls = [Rectangle((2.5, -1.0), (3.5, -0.9)), Rectangle((2.5, 0.9), (3.5, 1.0)),
             Rectangle((2.5, -1.0), (2.6, 1.0)), Rectangle((3.4, -1.0), (3.5, 1.0))]
    sc = _scenario(walls, goal=(3.0, 0.0))
    r = simulate_bug2(sc, t_max=60.0)
    assert r.status == "no_path"
    _check_trace(r, sc)
    ev = r.events[-1]
    assert ev.kind == "no_path" and ev.data["reason"] == "loop"
    assert r.metrics["time"] < 60.0
    # it went all the way round the box (perimeter of the walls ~ 6 m)
    assert r.metrics["distance"] > 6.0
    assert r.metrics["leaves"] == 0


def test_timeout():
    sc = _scenario([])
    r = simulate_bug2(sc, t_max=2.0)
    assert r.status == "timeout" and r.events[-1].kind == "timeout"
    assert r.trajectory["t"][-1] == pytest.approx(2.0)


def test_two_obstacles_example_and_mission():
    from prfplan.demo import example_path
    from prfplan.world.scenario import load_scenario

    sc = load_scenario(example_path("two_obstacles"))
    for side in ("left", "right"):
        r = simulate_bug2(sc, side=side)
        assert r.status == "reached", side
        _check_trace(r, sc)
    ms = Scenario(name="shuttle", grid=GridSpec((0.0, -1.0), (4.0, 2.0), 1.0),
                  mission=Mission(((0.0, 0.0), (4.0, 0.0)), repeat=2),
                  obstacles=(Circle((2.0, 0.0), 0.4),))
    r = simulate_bug2(ms)
    assert r.status == "reached"
    _check_trace(r, ms)
    # aligned with PRF's simulator: a waypoint event (with its index) per leg, then reached
    marks = [e for e in r.events if e.kind in ("waypoint", "reached")]
    assert [e.kind for e in marks] == ["waypoint", "waypoint", "waypoint", "reached"]
    assert [e.data["index"] for e in marks[:3]] == [1, 2, 3]
    # A B A B: ends at B, went round the circle three times
    assert math.hypot(r.trajectory["x"][-1] - 4.0, r.trajectory["y"][-1]) < 0.02
    assert r.metrics["hits"] == 3 and r.metrics["straight_distance"] == pytest.approx(12.0)


class _BlindWorld(DynamicWorld):
    """The true world with a sensor that sees nothing: Bug2 drives straight into things."""

    def raycast(self, origin, angles, max_range, t):
        n = len(np.asarray(angles).reshape(-1))
        return np.full(n, float(max_range)), np.full(n, -1, np.int64)


def test_collision_is_detected_independently():
    # the sensor misses the wall on the m-line: the independent check stops the run there
    sc = _scenario([Rectangle((2.0, -0.5), (2.4, 0.5))])
    r = simulate_bug2(sc, world=_BlindWorld.from_scenario(sc),
                      params=Bug2Params(sensor="ring"))
    assert r.status == "collision"
    assert r.metrics["collisions"] == 1 and r.metrics["min_clearance"] < 0
    assert r.events[-1].kind == "collision" and r.events[-1].data["obstacle"] == 0
    assert 2.0 - sc.robot.radius < r.trajectory["x"][-1] < 2.0 - sc.robot.radius + 0.02
    assert r.metrics["hits"] == 0


def test_appearance_on_top_of_the_robot_waits():
    # an obstacle due at t = 1 s where the robot is (the simulator's rule, as for PRF):
    # it appears only once the robot is clear of it, so the run does not collide
    sc = _scenario([Rectangle((0.4, -0.5), (0.8, 0.5), appear_at=1.0)])
    r = simulate_bug2(sc)
    assert r.status == "reached"
    _check_trace(r, _scenario([]))  # wheel limits, logs (the box is not there throughout)
    assert r.metrics["collisions"] == 0 and r.metrics["min_clearance"] > 0.0
    appeared = [e for e in r.events if e.kind == "appeared"]
    assert len(appeared) == 1 and appeared[0].t > 1.0
    tr = r.trajectory
    after = tr["t"] >= appeared[0].t
    trace = shapely.LineString(np.column_stack([tr["x"][after], tr["y"][after]]))
    assert trace.distance(_true_geometry(sc.obstacles)) > sc.robot.clearance


def test_bad_arguments():
    sc = _scenario([])
    with pytest.raises(InputError):
        simulate_bug2(sc, side="up")
    with pytest.raises(InputError):
        simulate_bug2(sc, dt=0.0)
    with pytest.raises(InputError):
        simulate_bug2(sc, t_max=-1.0)
    with pytest.raises(InputError):
        Bug2Params(rays=3)
    with pytest.raises(InputError):
        Bug2Params(follow_speed=2.0)
    with pytest.raises(InputError):
        simulate_bug2(sc, params=Bug2Params(buffer=-0.1))


@pytest.mark.parametrize("name", ["fig18_cluster", "fig19_cluster_wall"])
def test_clusters_are_followed_round(name):
    # fig18: a cluster of circles and a box with gaps narrower than the robot (and a dead-end
    # pocket); fig19: a wall of boxes with gaps narrower than the robot, ended by a circle.
    # Bug2 follows the cluster as one obstacle (through the concave junctions between its
    # members, without stalling at the gaps) and leaves it on the m-line beyond.
    from prfplan.demo import example_path
    from prfplan.world.scenario import load_scenario

    sc = load_scenario(example_path(name))
    r = simulate_bug2(sc)
    assert r.status == "reached", (r.status, r.metrics["time"], r.metrics["distance"])
    _check_trace(r, sc)
    assert r.metrics["hits"] == 1 and r.metrics["leaves"] == 1
    assert r.metrics["time"] < 60.0
    gx, gy = sc.goal
    assert math.hypot(r.trajectory["x"][-1] - gx, r.trajectory["y"][-1] - gy) < 0.02
    # it went round the cluster: the leave point is beyond the whole cluster on the m-line
    leave = next(e for e in r.events if e.kind == "leave")
    hit = next(e for e in r.events if e.kind == "hit")
    assert leave.data["goal_distance"] < hit.data["goal_distance"] - 1.0
    if name == "fig19_cluster_wall":
        # round the end of the wall (the circle at x = 4.7 + 0.3), not through a gap
        assert r.trajectory["x"].max() > 5.0 + sc.robot.radius


def test_bug2_senses_with_the_robots_own_camera_by_default():
    # a hidden post beside the m-line, never inside the forward camera's 60 degree cone
    # within its 2 m: the robot's own camera (default) never sees it; the old 360 degree
    # ring (explicit) does
    post = Circle((2.0, 1.2), 0.2, hidden=True)
    sc = replace(_scenario([post]), grid=GridSpec((0.0, -2.0), (4.0, 4.0), 1.0))
    own = simulate_bug2(sc)
    ring = simulate_bug2(sc, params=Bug2Params(sensor="ring"))
    assert own.status == ring.status == "reached"
    assert own.detections == () and [d[1] for d in ring.detections] == [0]
    # a hidden wall on the m-line is found by the camera and followed round
    wall = Rectangle((2.0, -0.5), (2.3, 0.5), hidden=True)
    sc = replace(_scenario([wall]), grid=GridSpec((0.0, -2.0), (4.0, 4.0), 1.0))
    r = simulate_bug2(sc)
    assert r.status == "reached"
    _check_trace(r, sc)
    found = [e for e in r.events if e.kind == "detected"]
    assert [e.data["obstacle"] for e in found] == [0] and found[0].data["sensor"] == "camera"
    assert found[0].t < next(e.t for e in r.events if e.kind == "hit")
    with pytest.raises(InputError, match="sensor"):
        Bug2Params(sensor="sonar")
    blind = replace(sc, robot=replace(sc.robot, camera=None))
    with pytest.raises(InputError, match="camera or a lidar"):
        simulate_bug2(blind)


@pytest.mark.parametrize("name", ["dyn_crossing_walker", "dyn_oncoming"])
def test_bug2_waits_for_or_steps_aside_from_moving_obstacles(name):
    # with the PRF robot's prediction (prfplan.sim.predict): it stands while the walker
    # crosses, and steps aside from the obstacle coming straight at it (it collided in both
    # before); the trace is checked against the TRUE motion (tests/sim/truth.py)
    from pathlib import Path

    from prfplan.demo import example_path
    from prfplan.world.scenario import load_scenario

    from .truth import min_gap, raw_scenario

    path = Path(example_path(name))
    sc = load_scenario(path)
    r = simulate_bug2(sc)
    doc = r.to_json()
    gap = min_gap(raw_scenario(path), doc["trajectory"], doc["events"], sc.robot.radius)
    assert r.status == "reached", [(e.t, e.kind) for e in r.events]
    assert gap > 0.05 and r.metrics["collisions"] == 0
    assert any(e.kind == "waiting" for e in r.events)
    if name == "dyn_oncoming":
        assert np.abs(r.trajectory["y"] - 2.0).max() > sc.robot.clearance  # it stepped aside
