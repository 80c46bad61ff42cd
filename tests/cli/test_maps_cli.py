"""Maps on the command line: ``plan --scen/--index``, ``simulate`` on a map, the shipped
example map, every command of the README's "Use it" block, and self-contained ``--help``."""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import numpy as np
import pytest

import prfplan
from prfplan.cli.commands import COMMANDS
from prfplan.cli.main import build_parser, main
from prfplan.world.maps import load_movingai_scen

ROOT = Path(__file__).resolve().parents[2]
MAPS = ROOT / "src" / "prfplan" / "examples" / "maps"
LAB_ROS, LAB_MAP = MAPS / "small_lab.yaml", MAPS / "small_lab.map"
LAB_SCEN = MAPS / "small_lab.scen"


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


# ------------------------------------------------------------------------------ --scen
def test_scen_index_plans_the_flipped_row(capsys, tmp_path):
    out_json = tmp_path / "p.json"
    code, _, err = run(capsys, "plan", LAB_MAP, "--scen", LAB_SCEN, "--index", 1,
                       "--json", out_json)
    assert code == 0, err
    # row 1 of the file (0-based), read independently: x, y-down on a 20-row map
    fields = LAB_SCEN.read_text().splitlines()[2].split("\t")
    sx, sy, gx, gy = (int(v) for v in fields[4:8])
    height = int(fields[3])
    start, goal = (sx, height - 1 - sy), (gx, height - 1 - gy)
    curve = np.asarray(json.loads(out_json.read_text())["curve"], float)
    assert np.allclose(curve[0], start) and np.allclose(curve[-1], goal)
    assert f"row 1 (line 3): start cell [{sx}, {sy}] -> [{start[0]:.1f}, {start[1]:.1f}]" in err
    assert f"optimal length {float(fields[8]):g}" in err


@pytest.mark.parametrize("extra, needle", [
    (["--index", "4"], "--index: expected 0 <= K < 4"),
    ([], "--index: expected the 0-based row K of --scen"),
    (["--index", "0", "--start", "1,1", "--goal", "2,2"], "either --scen/--index or --start"),
])
def test_scen_bad_index_one_line_exit_2(capsys, extra, needle):
    code, _, err = run(capsys, "plan", LAB_MAP, "--scen", LAB_SCEN, *extra)
    assert code == 2
    assert needle in err and len(err.strip().splitlines()) == 1


def test_index_without_scen_and_scen_for_a_ros_map(capsys):
    code, _, err = run(capsys, "plan", LAB_MAP, "--index", "0")
    assert code == 2 and "--index: expected together with --scen" in err
    code, _, err = run(capsys, "plan", LAB_ROS, "--scen", LAB_SCEN, "--index", "0")
    assert code == 2 and "--scen: expected a MovingAI .map" in err


def test_scen_for_another_map(capsys, tmp_path):
    other = tmp_path / "other.map"  # same size, another name
    other.write_text(LAB_MAP.read_text())
    code, _, err = run(capsys, "plan", other, "--scen", LAB_SCEN, "--index", "0")
    assert code == 2 and "--scen: expected rows for other.map, found small_lab.map" in err
    assert len(err.strip().splitlines()) == 1
    small = tmp_path / "small.map"  # another size
    small.write_text("type octile\nheight 2\nwidth 3\nmap\n...\n...\n")
    code, _, err = run(capsys, "plan", small, "--scen", LAB_SCEN, "--index", "0")
    assert code == 2 and "expected the map's 3 x 2, found 30 x 20" in err
    assert len(err.strip().splitlines()) == 1


# ------------------------------------------------------------------------------ simulate
def test_simulate_on_a_ros_map(capsys, tmp_path):
    out = tmp_path / "sim.json"
    code, stdout, err = run(capsys, "simulate", LAB_ROS, "--start", "-1.263,-0.781", "--goal",
                            "3.318,1.669", "--radius", "0.2", "--json", out)
    assert code == 0, err
    assert stdout.startswith("small_lab: reached")
    doc = json.loads(out.read_text())
    assert doc["status"] == "reached" and doc["metrics"]["collisions"] == 0


def test_simulate_on_a_map_needs_start_and_goal(capsys):
    code, _, err = run(capsys, "simulate", LAB_ROS, "--start", "-1.263,-0.781")
    assert code == 2 and "--start/--goal: expected both for a map" in err
    code, _, err = run(capsys, "simulate", LAB_ROS, "--start", "-9,0", "--goal", "0,0")
    assert code == 2 and "--start: expected a point inside the map" in err


# ------------------------------------------------------------------------------ example map
def test_example_ros_map_frame_and_api():
    omap = prfplan.load_map(LAB_ROS)
    assert omap.shape == (80, 120) and omap.resolution == pytest.approx(0.05)
    assert omap.corner == pytest.approx((-2.0, -1.5))
    assert omap.occupied[0].all() and omap.occupied[:, -1].all()  # walls round the border
    result = prfplan.plan(omap, start=(-1.275, -0.775), goal=(3.325, 1.675),
                          robot=prfplan.Robot(radius=0.2, margin=0.0))
    assert result.status == "ok" and result.metrics["collision_free"]


def test_example_movingai_files_agree():
    rows = load_movingai_scen(LAB_SCEN, LAB_MAP)
    omap = prfplan.load_map(LAB_MAP)
    assert len(rows) == 4
    for row in rows:
        for cell in (row.start, row.goal):
            assert not omap.occupied[cell[1], cell[0]]
        straight = float(np.hypot(*np.subtract(row.goal, row.start)))
        assert row.optimal_length >= straight - 1e-9


# ------------------------------------------------------------------------------ README
#: README commands not run here, and why: ``demo`` renders every figure of the paper
#: (minutes; tests/test_demo.py covers it), ``bench core`` times the machine (over a
#: minute; tests/bench covers it), ``bench suite`` needs the [bench] extra and the maps.
SKIPPED = (("demo",), ("bench", "core"), ("bench", "suite"))


def readme_commands() -> list[list[str]]:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Use it\s+```bash\n(.*?)```", text, flags=re.S)
    assert block, "README has no 'Use it' bash block"
    commands = []
    for line in block.group(1).splitlines():
        words = shlex.split(line, comments=True)
        if words:
            assert words[0] == "prfplan", line
            commands.append(words[1:])
    return commands


def test_readme_commands_use_repository_files():
    commands = readme_commands()
    assert len(commands) >= 10
    for words in commands:
        for w in words:
            assert "../shared" not in w, words
            if w.startswith("examples/"):
                assert (ROOT / w).is_file(), w


@pytest.mark.slow
def test_readme_use_it_commands_run(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "examples").symlink_to(ROOT / "src" / "prfplan" / "examples")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    ran = 0
    for words in readme_commands():
        if any(tuple(words[:len(s)]) == s for s in SKIPPED):
            continue
        code, _, err = run(capsys, *words)
        assert code == 0, (words, err)
        ran += 1
    assert ran >= 10
    assert (tmp_path / "lab.png").stat().st_size > 10_000
    assert (tmp_path / "sim.gif").stat().st_size > 10_000


# ------------------------------------------------------------------------------ --help
def _help_texts() -> list[str]:
    parser = build_parser()
    texts = [parser.format_help()]
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    texts += [p.format_help() for p in sub.choices.values()]  # type: ignore[union-attr]
    return texts


def test_help_is_self_contained():
    texts = _help_texts()
    assert len(texts) == 1 + len(COMMANDS) >= 10  # the top level and every command
    for text in texts:
        assert "SPEC" not in text
    plan_help = next(t for t in texts if "--scen" in t and "--legs" in t)
    assert "0-based" in " ".join(plan_help.split())
    simulate_help = next(t for t in texts if "--bug2" in t)
    assert "--radius" in simulate_help and "--start" in simulate_help
