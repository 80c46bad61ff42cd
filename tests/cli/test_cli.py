"""The command line: outputs of every subcommand and one-line errors for bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from prfplan.cli.main import build_parser, main

EXAMPLES = Path(__file__).resolve().parents[2] / "src" / "prfplan" / "examples"


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_paths_json_table_ii(capsys):
    code, out, _ = run(capsys, "paths", "3", "2", "--json")
    assert code == 0
    records = json.loads(out)
    assert [r["moves"] for r in records] == [
        "00111", "01011", "01101", "01110", "10011", "10101", "10110", "11001", "11010", "11100"]
    assert [r["vertices"] for r in records] == [1, 3, 3, 2, 2, 4, 3, 2, 3, 1]
    assert records[5] == {"index": 6, "moves": "10101", "engine": [2, 2], "vertices": 4,
                          "feasible": True}


def test_paths_text_marks_infeasible(capsys):
    code, out, _ = run(capsys, "paths", "3", "2", "--fault", "1,1")
    assert code == 0
    lines = out.strip().splitlines()
    assert len(lines) == 11
    assert lines[6].split()[-1] == "X"  # path 6 (10101) visits (1, 1)


def test_vprf_json_pages_and_sorted(capsys):
    code, out, _ = run(capsys, "vprf", "4", "3", "--json")
    doc = json.loads(out)
    assert code == 0 and set(doc) == {"m", "n", "pages", "sorted"}
    assert doc["pages"][0] == [[1, 3, 3, 3, 2], [3, 5, 5, 4], [3, 5, 4], [3, 4], [2]]
    assert doc["pages"][4] == [[1]]
    assert doc["sorted"][0] == {"index": 21, "engine": [2, 2, 2], "vertices": 6}
    assert len(doc["sorted"]) == 35


def test_vprf_json_null_for_infeasible(capsys):
    _, out, _ = run(capsys, "vprf", "4", "3", "--json", "--fault", "0,1")
    doc = json.loads(out)
    assert doc["pages"][0][0][0] is None  # engine [1 1 1] goes up through (0, 1)
    assert all(e["index"] != 1 for e in doc["sorted"])


def test_bezier_matrix_json(capsys):
    code, out, _ = run(capsys, "bezier-matrix", "2", "--json")
    assert code == 0
    assert json.loads(out) == {"N": 2, "matrix": [[1, 0, 0], [-2, 2, 0], [1, -2, 1]]}


def test_plan_writes_json_and_plot(tmp_path, capsys):
    out_json, out_png = tmp_path / "plan.json", tmp_path / "plan.png"
    code, out, err = run(capsys, "plan", str(EXAMPLES / "two_obstacles.yaml"),
                         "--json", str(out_json), "--plot", str(out_png))
    assert code == 0
    doc = json.loads(out_json.read_text())
    assert doc["status"] == "ok"
    assert doc["curve"][0] == [0.0, 0.0] and doc["curve"][-1] == [4.0, 3.0]
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "wrote" in err


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    return path


GOOD = """grid: {origin: [0, 0], size: [4, 3], cell: 1}
start: [0, 0]
goal: [4, 3]
"""


@pytest.mark.parametrize("text,needle", [
    ("grid: {origin: [0, 0], size: [4, 3]\nstart: [0, 0]\n", "line"),
    (GOOD + "colour: red\n", "colour"),
    (GOOD.replace("size: [4, 3]", "size: [-4, 3]"), "grid.size"),
    (GOOD.replace("start: [0, 0]", "start: [-0.5, 0]"), "start"),
    (GOOD.replace("goal: [4, 3]", "goal: [9, 3]"), "goal"),
    (GOOD + "robot: {track: -1}\n", "robot.track"),
])
def test_bad_scenarios_give_one_line_and_no_output(tmp_path, capsys, text, needle):
    path = write(tmp_path, text)
    out_json = tmp_path / "out.json"
    code, out, err = run(capsys, "plan", str(path), "--json", str(out_json))
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("prfplan: error: ")
    assert str(path) in err and needle in err
    assert not out_json.exists()


def test_start_inside_obstacle_exits_nonzero_with_status(tmp_path, capsys):
    path = write(tmp_path, GOOD + "obstacles:\n  - {type: circle, center: [0, 0], radius: 0.5}\n")
    out_json = tmp_path / "out.json"
    code, _, err = run(capsys, "plan", str(path), "--json", str(out_json))
    assert code == 1
    problems = [line for line in err.splitlines() if line.startswith("prfplan:")]
    assert len(problems) == 1 and "invalid_start" in problems[0]
    assert json.loads(out_json.read_text())["status"] == "invalid_start"


def test_too_large_to_enumerate(capsys):
    code, out, err = run(capsys, "paths", "40", "40")
    assert code == 2 and out == ""
    assert "C(80, 40)" in err and "--limit" in err and err.count("\n") == 1


def test_negative_arguments(capsys):
    with pytest.raises(SystemExit) as info:
        main(["bezier-matrix", "-3"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "expected an integer >= 0" in err or "error" in err
    with pytest.raises(SystemExit):
        main(["paths", "3", "x"])


def test_missing_scenario_file(capsys, tmp_path):
    code, _, err = run(capsys, "plan", str(tmp_path / "nope.yaml"))
    assert code == 2 and "nope.yaml" in err and err.count("\n") == 1


def test_console_script_has_no_traceback(tmp_path):
    path = write(tmp_path, "grid: [1, 2\n")
    proc = subprocess.run([sys.executable, "-m", "prfplan.cli.main", "plan", str(path)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1


def test_simulate_writes_json_plot_and_gif(tmp_path, capsys):
    out = {k: tmp_path / f"sim.{k}" for k in ("json", "png", "gif")}
    code, stdout, err = run(capsys, "simulate", str(EXAMPLES / "hidden_obstacle.yaml"),
                            "--json", str(out["json"]), "--plot", str(out["png"]),
                            "--gif", str(out["gif"]), "--fps", "5", "--speedup", "4")
    assert code == 0 and "reached" in stdout
    doc = json.loads(out["json"].read_text())
    assert set(doc) == {"status", "trajectory", "events", "metrics"}
    assert set(doc["trajectory"]) == {"t", "x", "y", "theta", "v", "omega"}
    assert doc["status"] == "reached" and doc["metrics"]["replans"] >= 1
    kinds = [e["kind"] for e in doc["events"]]
    assert "detected" in kinds and "replan" in kinds
    from PIL import Image

    with Image.open(out["gif"]) as gif:
        assert gif.n_frames > 10
    assert out["png"].stat().st_size > 10_000


def test_simulate_bad_output_dir_writes_nothing(tmp_path, capsys):
    code, _, err = run(capsys, "simulate", str(EXAMPLES / "free_4x3.yaml"),
                       "--gif", str(tmp_path / "missing" / "a.gif"))
    assert code == 2 and "--gif" in err and err.count("\n") == 1


@pytest.mark.parametrize("text,key", [
    (GOOD + "robot: {track: -0.3}\n", "robot.track"),
    (GOOD + "robot: {camera: {fov_deg: 400}}\n", "robot.camera.fov_deg"),
    (GOOD + "obstacles:\n  - {type: circle, center: [2, 2], radius: 0.2, appear_at: 9, "
     "vanish_at: 3}\n", "obstacles[0]"),
])
def test_simulate_bad_values_one_line(tmp_path, capsys, text, key):
    path = write(tmp_path, text)
    code, _, err = run(capsys, "simulate", str(path))
    assert code == 2 and key in err and err.count("\n") == 1


def test_plan_on_a_map_with_unknown_cells(tmp_path, capsys):
    import numpy as np

    pixels = np.full((4, 6), 254, np.uint8)
    pixels[1:3, 2:4] = 205  # unknown (trinary): blocked by default
    (tmp_path / "m.pgm").write_bytes(b"P5\n6 4\n255\n" + pixels.tobytes())
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 1.0\norigin: [0, 0, 0]\n"
                                     "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    argv = ["plan", str(tmp_path / "m.yaml"), "--start", "0.5,1.5", "--goal", "5.5,2.5",
            "--json", str(tmp_path / "p.json")]
    code, _, _ = run(capsys, *argv)
    assert code == 0
    blocked = json.loads((tmp_path / "p.json").read_text())["nodes"]
    code, _, _ = run(capsys, *argv, "--unknown-free")
    assert code == 0
    free = json.loads((tmp_path / "p.json").read_text())["nodes"]
    assert not any(2 < x < 4 and 1 < y < 3 for x, y in blocked)  # around the unknown block
    assert len(free) <= len(blocked)


@pytest.mark.parametrize("text, expected", [
    ("-1.5,-0.5", (-1.5, -0.5)), ("-2,3", (-2.0, 3.0)), ("-.5,1e-3", (-0.5, 1e-3)),
    ("-1E2,-3.", (-100.0, -3.0)),
])
def test_negative_points_need_no_equals_sign(text, expected):
    args = build_parser().parse_args(["plan", "map.yaml", "--start", text, "--goal", text])
    assert args.start == expected and args.goal == expected


def test_an_option_after_a_point_option_is_still_an_option(capsys):
    with pytest.raises(SystemExit) as stop:
        build_parser().parse_args(["plan", "map.yaml", "--start", "--goal", "1,2"])
    assert stop.value.code == 2
    assert "--start: expected one argument" in capsys.readouterr().err


ROS_SANDBOX = (Path(__file__).resolve().parents[2] / ".." / "shared" / "maps" / "ros"
               / "turtlebot3_world" / "tb3_sandbox.yaml")


@pytest.mark.skipif(not ROS_SANDBOX.is_file(), reason="../shared/maps not present")
def test_plan_on_a_ros_map_with_negative_start(tmp_path, capsys):
    out = tmp_path / "plan.json"
    code = main(["plan", str(ROS_SANDBOX), "--start", "-1.5,-0.5", "--goal", "1.0,1.5",
                 "--json", str(out)])
    capsys.readouterr()
    assert code == 0
    curve = json.loads(out.read_text())["curve"]
    assert curve[0] == [-1.5, -0.5]  # exactly the given start (not its cell centre)
