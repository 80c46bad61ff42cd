"""Plan exports (SPEC section 6) read back by independent readers."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from readers import (  # noqa: E402
    angle_gap,
    quaternion_yaw,
    read_csv,
    read_mcap,
    reference_tangents,
)

from prfplan.cli.main import main  # noqa: E402
from prfplan.planner import plan  # noqa: E402
from prfplan.world.scenario import load_scenario  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SCENARIO = EXAMPLES / "two_obstacles.yaml"


@pytest.fixture(scope="module", params=["bezier", "smooth"])
def planned(request):
    scenario = load_scenario(SCENARIO)
    result = plan(scenario, curve=request.param)
    assert result.ok
    return scenario, result


def _controls(result) -> list[np.ndarray]:
    return [np.asarray(p.control, float) for p in result.pieces]


def test_csv_yaw_follows_the_tangent(planned, tmp_path):
    _, result = planned
    out = tmp_path / "plan.csv"
    result.to_csv(out)
    header, cols = read_csv(out)
    assert header == ["x", "y", "yaw", "s", "curvature"]
    points = np.column_stack([cols["x"], cols["y"]])
    assert np.allclose(points, result.curve, atol=1e-9, rtol=0)
    yaw, kappa = reference_tangents(_controls(result), points)
    assert np.max(angle_gap(cols["yaw"], yaw)) < 2e-3
    assert np.all(np.abs(cols["yaw"]) <= math.pi)
    assert np.allclose(cols["curvature"], kappa, atol=2e-2 * (1 + np.max(np.abs(kappa))))
    assert cols["s"][0] == 0.0 and np.all(np.diff(cols["s"]) > 0)
    chords = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    assert np.allclose(cols["s"], chords, atol=1e-8)
    assert abs(cols["s"][-1] - result.metrics["curve_length"]) < 1e-2 * cols["s"][-1]


def test_nav_path_yaml_unit_yaw_quaternions(planned, tmp_path):
    _, result = planned
    out = tmp_path / "plan.yaml"
    result.to_nav_path(out, frame_id="odom")
    doc = yaml.safe_load(out.read_text())
    assert set(doc) == {"header", "poses"}
    assert doc["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "odom"}
    assert len(doc["poses"]) == len(result.curve)
    points, yaws = [], []
    for pose in doc["poses"]:
        assert pose["header"]["frame_id"] == "odom"
        assert set(pose["header"]["stamp"]) == {"sec", "nanosec"}
        q = pose["pose"]["orientation"]
        assert q["x"] == 0.0 and q["y"] == 0.0
        assert abs(math.sqrt(sum(q[k] ** 2 for k in "xyzw")) - 1.0) < 1e-8
        position = pose["pose"]["position"]
        assert position["z"] == 0.0
        points.append((position["x"], position["y"]))
        yaws.append(quaternion_yaw(q))
    points = np.array(points)
    assert np.allclose(points, result.curve, atol=1e-9, rtol=0)
    yaw, _ = reference_tangents(_controls(result), points)
    assert np.max(angle_gap(yaws, yaw)) < 2e-3


def test_mcap_has_the_plan(planned, tmp_path):
    _, result = planned
    out = tmp_path / "plan.mcap"
    result.to_mcap(out)
    messages = read_mcap(out)
    assert [(topic, schema) for topic, schema, _, _ in messages] == \
        [("/plan", "nav_msgs/msg/Path")]
    _, _, log_time, path = messages[0]
    assert log_time == 0
    assert path.header.frame_id == "map"
    xy = np.array([(p.pose.position.x, p.pose.position.y) for p in path.poses])
    assert np.allclose(xy, result.curve, atol=1e-12, rtol=0)
    yaw, _ = reference_tangents(_controls(result), xy)
    assert np.max(angle_gap([quaternion_yaw(p.pose.orientation) for p in path.poses],
                            yaw)) < 2e-3


def test_trajectory_is_timed_within_the_wheel_limits(planned):
    scenario, result = planned
    tr = result.trajectory(scenario.robot)
    t, v = np.asarray(tr.t), np.asarray(tr.v)
    assert len(tr) > 10 and t[0] == 0.0 and np.all(np.diff(t) > 0)
    assert np.all(np.diff(t)[:-1] == pytest.approx(0.05))
    r = scenario.robot
    assert np.all(v >= 0) and np.max(v) <= r.wheel_radius * r.max_wheel_speed + 1e-9
    assert v[0] == 0.0 and v[-1] == pytest.approx(0.0, abs=1e-9)
    assert (tr.x[0], tr.y[0]) == pytest.approx(tuple(result.curve[0]), abs=1e-9)
    assert (tr.x[-1], tr.y[-1]) == pytest.approx(tuple(result.curve[-1]), abs=1e-9)
    # the speed integrates to the distance travelled
    steps = np.hypot(np.diff(tr.x), np.diff(tr.y))
    assert np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(t)) == pytest.approx(np.sum(steps),
                                                                        rel=1e-2)
    # omega is the yaw rate
    dyaw = angle_gap(tr.yaw[1:], tr.yaw[:-1]) * np.sign(np.diff(np.unwrap(tr.yaw)))
    mid = 0.5 * (tr.omega[1:] + tr.omega[:-1])
    assert np.allclose(dyaw / np.diff(t), mid, atol=0.05)


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _close(a, b) -> bool:
    if isinstance(a, dict):
        return set(a) == set(b) and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float):
        return abs(a - b) <= 1e-9
    return a == b


def test_cli_plan_writes_every_export(tmp_path, capsys):
    files = {k: tmp_path / f"plan.{k}" for k in ("json", "csv", "yaml", "mcap")}
    code, _, err = _run(capsys, "plan", str(SCENARIO), "--json", str(files["json"]),
                        "--csv", str(files["csv"]), "--nav-path", str(files["yaml"]),
                        "--mcap", str(files["mcap"]), "--trajectory")
    assert code == 0, err
    scenario = load_scenario(SCENARIO)
    reference = plan(scenario)
    text = files["json"].read_text()
    doc = json.loads(text)
    expected = reference.to_json()
    assert _close(doc["curve"], expected["curve"]) and _close(doc["nodes"], expected["nodes"])
    assert doc["status"] == "ok" and set(doc) == set(expected) | {"trajectory"}
    # compact: one point per line, no float noise
    curve_lines = [ln for ln in text.splitlines() if ln.strip().startswith("[")
                   and ln.strip().rstrip(",").endswith("]")]
    assert len(curve_lines) >= len(expected["curve"])
    points = [ln.strip().rstrip(",") for ln in curve_lines if ln.startswith("    [")]
    assert len(points) == len(expected["curve"]) + len(expected["nodes"])
    assert all(p.count(",") == 1 for p in points)  # one (x, y) per line
    assert len(text.splitlines()) < 3 * (len(expected["curve"]) + len(expected["nodes"])) + 200
    for number in json.loads(text, parse_float=str)["curve"]:
        assert all(len(v.split(".")[-1]) <= 9 for v in number)
    tr = doc["trajectory"]
    assert set(tr) == {"t", "x", "y", "yaw", "v", "omega"}
    assert len({len(v) for v in tr.values()}) == 1
    header, cols = read_csv(files["csv"])
    assert header == ["t", "x", "y", "yaw", "v", "omega"]
    assert np.allclose(cols["t"], tr["t"], atol=1e-9) and np.allclose(cols["v"], tr["v"],
                                                                       atol=1e-9)
    assert len(yaml.safe_load(files["yaml"].read_text())["poses"]) == len(expected["curve"])
    topics = [m[0] for m in read_mcap(files["mcap"])]
    assert topics[0] == "/plan" and topics.count("/odom") == len(tr["t"])


def test_cli_missing_folder_writes_nothing(tmp_path, capsys):
    json_out = tmp_path / "plan.json"
    for flag in ("--csv", "--nav-path", "--mcap"):
        code, out, err = _run(capsys, "plan", str(SCENARIO), "--json", str(json_out), flag,
                              str(tmp_path / "missing" / "out"))
        assert code == 2
        assert len(err.strip().splitlines()) == 1 and flag in err
        assert not json_out.exists() and not (tmp_path / "missing").exists()
    code, _, err = _run(capsys, "simulate", str(EXAMPLES / "hidden_obstacle.yaml"), "--mcap",
                        str(tmp_path / "missing" / "run.mcap"))
    assert code == 2 and "--mcap" in err
