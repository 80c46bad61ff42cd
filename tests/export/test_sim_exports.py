"""Simulation exports (SPEC section 6) read back by independent readers."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from readers import angle_gap, quaternion_yaw, read_csv, read_mcap  # noqa: E402

from prfplan.cli.main import main  # noqa: E402
from prfplan.sim import simulate  # noqa: E402
from prfplan.world.scenario import load_scenario  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SCENARIO = EXAMPLES / "hidden_obstacle.yaml"


@pytest.fixture(scope="module")
def run():
    result = simulate(load_scenario(SCENARIO), dt=0.05)
    assert result.reached and result.events and len(result.plans) >= 2
    return result


def test_csv_is_the_driven_trajectory(run, tmp_path):
    out = tmp_path / "run.csv"
    run.to_csv(out)
    header, cols = read_csv(out)
    assert header == ["t", "x", "y", "yaw", "v", "omega"]
    tr = run.trajectory
    for key, name in (("t", "t"), ("x", "x"), ("y", "y"), ("v", "v"), ("omega", "omega")):
        assert np.allclose(cols[key], tr[name], atol=1e-9, rtol=0)
    assert np.max(angle_gap(cols["yaw"], tr["theta"])) < 1e-8


def test_mcap_topics_counts_and_sim_times(run, tmp_path):
    out = tmp_path / "run.mcap"
    run.to_mcap(out)
    messages = read_mcap(out)
    topics = {topic: schema for topic, schema, _, _ in messages}
    assert topics == {"/plan": "nav_msgs/msg/Path", "/odom": "nav_msgs/msg/Odometry",
                      "/obstacles": "visualization_msgs/msg/MarkerArray",
                      "/events": "std_msgs/msg/String"}
    tr = run.trajectory
    odom = [(log, m) for topic, _, log, m in messages if topic == "/odom"]
    assert len(odom) == len(tr["t"])
    for (log, m), t, x, y, theta, v, w in zip(odom, tr["t"], tr["x"], tr["y"], tr["theta"],
                                             tr["v"], tr["omega"], strict=True):
        assert log == round(t * 1e9)
        assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == log
        assert (m.pose.pose.position.x, m.pose.pose.position.y) == (x, y)
        q = m.pose.pose.orientation
        assert abs(math.hypot(q.z, q.w) - 1.0) < 1e-12 and q.x == q.y == 0.0
        assert angle_gap(quaternion_yaw(q), theta) < 1e-9
        assert (m.twist.twist.linear.x, m.twist.twist.angular.z) == (v, w)
    plans = [(log, m) for topic, _, log, m in messages if topic == "/plan"]
    assert [log for log, _ in plans] == [round(t * 1e9) for t, _ in run.plans]
    for (_, m), (_, path) in zip(plans, run.plans, strict=True):
        xy = np.array([(p.pose.position.x, p.pose.position.y) for p in m.poses])
        assert np.allclose(xy, path, atol=1e-12, rtol=0)
    events = [(log, json.loads(m.data)) for topic, _, log, m in messages if topic == "/events"]
    assert [e["kind"] for _, e in events] == [e.kind for e in run.events]
    assert [log for log, _ in events] == [round(e.t * 1e9) for e in run.events]
    markers = [m for topic, _, _, m in messages if topic == "/obstacles"]
    assert len(markers[0].markers) == len(run.scenario.obstacles)
    assert all(len(mk.points) >= 4 and mk.header.frame_id == "map"
               for mk in markers[0].markers)


def test_nav_path_of_the_run(run, tmp_path):
    out = tmp_path / "run.yaml"
    run.to_nav_path(out)
    doc = yaml.safe_load(out.read_text())
    poses = doc["poses"]
    assert len(poses) == len(run.trajectory["t"])
    yaws = [quaternion_yaw(p["pose"]["orientation"]) for p in poses]
    assert np.max(angle_gap(yaws, run.trajectory["theta"])) < 1e-8
    times = [p["header"]["stamp"]["sec"] + 1e-9 * p["header"]["stamp"]["nanosec"]
             for p in poses]
    assert np.allclose(times, run.trajectory["t"], atol=1e-9)


def test_cli_simulate_json_is_compact_and_round_trips(run, tmp_path, capsys):
    out = tmp_path / "run.json"
    csv_out = tmp_path / "run.csv"
    code = main(["simulate", str(SCENARIO), "--dt", "0.05", "--json", str(out),
                 "--csv", str(csv_out)])
    _, err = capsys.readouterr()
    assert code == 0, err
    text = out.read_text()
    doc = json.loads(text)
    expected = run.to_json()
    assert set(doc) == set(expected) and doc["status"] == expected["status"]
    for key, values in expected["trajectory"].items():
        assert np.allclose(doc["trajectory"][key], values, atol=1e-9, rtol=0)
    assert len(text.splitlines()) < len(expected["trajectory"]["t"])  # not one number a line
    header, cols = read_csv(csv_out)
    assert header == ["t", "x", "y", "yaw", "v", "omega"]
    assert len(cols["t"]) == len(expected["trajectory"]["t"])


def test_simulate_on_a_map_writes_every_topic(tmp_path, capsys):
    # A map without obstacle shapes still gets /obstacles (an empty MarkerArray at t = 0),
    # so a viewer finds all four topics of SPEC section 6.
    lab = Path(__file__).resolve().parents[2] / "examples" / "maps" / "small_lab.yaml"
    out = tmp_path / "run.mcap"
    code = main(["simulate", str(lab), "--start", "-1.263,-0.781", "--goal", "3.318,1.669",
                 "--radius", "0.2", "--mcap", str(out)])
    capsys.readouterr()
    assert code == 0
    messages = read_mcap(out)
    assert {topic for topic, *_ in messages} == {"/plan", "/odom", "/obstacles", "/events"}
    obstacles = [(log, m) for topic, _, log, m in messages if topic == "/obstacles"]
    assert len(obstacles) == 1 and obstacles[0][0] == 0 and list(obstacles[0][1].markers) == []
