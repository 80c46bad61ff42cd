"""Issue 13, hostile input: every case the input campaign listed, one test each.

Each bad input must end in exit 2 with ONE line ``prfplan: error: ...`` on stderr, no
traceback, no output file left behind, and a device left a device.  Cases that could eat
memory or CPU, touch devices or block run the CLI in a subprocess under
``RLIMIT_AS`` = 2 GB and ``RLIMIT_CPU`` = 10 s (the issue's bounds: a regression is killed
and fails the test instead of hanging it); the others call ``prfplan.cli.main.main``
in-process (much faster).
"""

from __future__ import annotations

import json
import math
import os
import resource
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from prfplan.cli.main import main

SRC = Path(__file__).resolve().parents[1] / "src"
OK = "grid: {size: [4, 3], cell: 1.0}\nstart: [0, 0]\ngoal: [4, 3]\n"
MEMORY_BYTES = 2 << 30  # the 2 GB
CPU_SECONDS = 10  # the 10 s of CPU


# ---------------------------------------------------------------------------- inputs
def _laughs(prefix: str, levels: int = 9) -> str:
    """A billion-laughs chain of anchors: the last alias names 9**levels scalars."""
    text = f"{prefix}0: &a0 [0, 0, 0, 0, 0, 0, 0, 0, 0]\n"
    for k in range(1, levels):
        text += f"{prefix}{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]\n"
    return text


ROS_KEYS = "image: m.pgm\nresolution: 0.05\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.2\n"


def _write_inputs(d: Path, heavy: bool = True) -> None:
    """The hostile input files of the listed cases, in folder ``d`` (the large ones only
    when ``heavy``)."""
    (d / "ok.yaml").write_text(OK)
    (d / "m.pgm").write_bytes(b"P5 4 3 255\n" + bytes([254] * 12))
    (d / "deep.yaml").write_text("name: " + "[" * 600 + "]" * 600 + "\n" + OK)
    (d / "big_grid.yaml").write_text(
        "grid: {size: [1000000, 1000000], cell: 1}\nstart: [0, 0]\ngoal: [4, 3]\n")
    (d / "fine_cell.yaml").write_text(
        "grid: {size: [4, 3], cell: 0.0001}\nstart: [0, 0]\ngoal: [4, 3]\n")
    (d / "repeat.yaml").write_text("grid: {size: [4, 3], cell: 1}\n"
                                   "mission: {waypoints: [[0, 0], [4, 3]], repeat: 1000000000}\n")
    (d / "far.yaml").write_text("grid: {origin: [1.0e+300, 1.0e+300], size: [4, 3], cell: 1}\n"
                                "start: [1.0e+300, 1.0e+300]\ngoal: [1.0e+300, 1.0e+300]\n")
    (d / "bomb.yaml").write_text(_laughs("x") + OK)
    (d / "ros_bomb.yaml").write_text(ROS_KEYS + _laughs("x") + "origin: [*a8, *a8, *a8]\n")
    _write_links(d)
    if heavy:
        _write_large(d)


def _write_large(d: Path) -> None:
    circles = "".join(f"  - {{type: circle, center: [{1 + (k % 300) * 0.1:.2f}, "
                      f"{1 + (k // 300) * 0.01:.2f}], radius: 0.004}}\n" for k in range(20_000))
    (d / "circles.yaml").write_text("grid: {size: [40, 30], cell: 1}\nstart: [0, 0]\n"
                                    "goal: [40, 30]\nobstacles:\n" + circles)
    ring = ", ".join(f"[{20 + 5 * math.cos(2 * math.pi * k / 100_000):.6f}, "
                     f"{15 + 5 * math.sin(2 * math.pi * k / 100_000):.6f}]"
                     for k in range(100_000))
    (d / "polygon.yaml").write_text("grid: {size: [40, 30], cell: 1}\nstart: [0, 0]\n"
                                    "goal: [40, 30]\nobstacles:\n  - {type: polygon, points: ["
                                    + ring + "]}\n")


def _write_links(d: Path) -> None:
    os.symlink("loop_b.yaml", d / "loop_a.yaml")
    os.symlink("loop_a.yaml", d / "loop_b.yaml")
    (d / "loop_map.yaml").write_text("map: loop_a.yaml\nstart: [0, 0]\ngoal: [1, 1]\n")
    os.symlink("/dev/zero", d / "zero.map")
    os.mkfifo(d / "fifo.map")
    os.mkfifo(d / "fifo.yaml")
    os.mkfifo(d / "out_fifo.json")
    (d / "passwd").write_text("root:x:0:0:root:/root:/bin/bash\nsecret:x:1:1::/home:/bin/sh\n")


def run_main(argv: list[str]) -> int:
    """``main(argv)``'s exit status, argparse's ``SystemExit`` included."""
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)


def _listing(d: Path) -> set[str]:
    return {p.name for p in d.iterdir()}


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("inputs")
    _write_inputs(d, heavy=False)
    circles = "".join(f"  - {{type: circle, center: [{1 + (k % 100) * 0.3:.1f}, "
                      f"{1 + (k // 100) * 0.5:.1f}], radius: 0.01}}\n" for k in range(5001))
    (d / "circles_5001.yaml").write_text("grid: {size: [40, 30], cell: 1}\nstart: [0, 0]\n"
                                         "goal: [40, 30]\nobstacles:\n" + circles)
    ring = [[round(2 + 0.5 * math.cos(a / 10 * 2 * math.pi), 6),
             round(2 + 0.5 * math.sin(a / 10 * 2 * math.pi), 6)] for a in range(10)]
    (d / "vertices.yaml").write_text("grid: {size: [40, 30], cell: 1}\nstart: [0, 0]\n"
                                     "goal: [40, 30]\nobstacles:\n"
                                     + f"  - {{type: polygon, points: {ring}}}\n" * 2001)
    return d


def _assert_one_line(err: str, *, not_in: tuple[str, ...] = ()) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("prfplan: error: "), err
    assert "Traceback" not in err
    for text in not_in:
        assert text not in err, err
    return lines[0]


# ---------------------------------------------------------------------------- in-process
# (id, argv, a fragment the one line must contain)
IN_PROCESS = [
    ("nesting_depth_600", ["plan", "deep.yaml", "--json", "out.json"], "levels of nesting"),
    ("scenario_alias_bomb", ["plan", "bomb.yaml", "--json", "out.json"], "aliases expanded"),
    ("origin_1e300_nodes_collapse", ["plan", "far.yaml", "--json", "out.json"],
     "grid.origin"),
    ("map_symlink_loop", ["plan", "loop_map.yaml", "--json", "out.json"],
     "symbolic link loop"),
    ("map_symlink_loop_simulate", ["simulate", "loop_map.yaml", "--json", "out.json"],
     "symbolic link loop"),
    ("json_dev_full", ["plan", "ok.yaml", "--json", "/dev/full"], "character device"),
    ("json_over_a_fifo", ["plan", "ok.yaml", "--json", "out_fifo.json"], "FIFO"),
    ("plot_in_missing_folder", ["plan", "ok.yaml", "--json", "out.json", "--plot",
                                "nodir/p.png"], "nodir"),
    ("plot_unknown_format", ["plan", "ok.yaml", "--json", "out.json", "--plot", "p.xyz"],
     "--plot"),
    ("gif_fps_0", ["simulate", "ok.yaml", "--json", "out.json", "--gif", "g.gif", "--fps",
                   "0"], "--fps"),
    ("gif_speedup_0", ["simulate", "ok.yaml", "--json", "out.json", "--gif", "g.gif",
                       "--speedup", "0"], "--speedup"),
    ("gif_speedup_negative", ["simulate", "ok.yaml", "--json", "out.json", "--gif", "g.gif",
                              "--speedup", "-1"], "--speedup"),
    ("gif_wrong_suffix", ["simulate", "ok.yaml", "--json", "out.json", "--gif", "g.txt"],
     "--gif"),
    ("dt_1e-9", ["simulate", "ok.yaml", "--json", "out.json", "--dt", "1e-9"], "--dt"),
    ("dt_nan", ["simulate", "ok.yaml", "--json", "out.json", "--dt", "nan"], "--dt"),
    ("steps_limit", ["simulate", "ok.yaml", "--json", "out.json", "--dt", "1e-4",
                     "--t-max", "1e6"], "control steps"),
    ("steps_limit_bug2", ["simulate", "ok.yaml", "--json", "out.json", "--bug2", "--dt",
                          "1e-4", "--t-max", "1e6"], "control steps"),
    ("radius_inf", ["plan", "ok.yaml", "--json", "out.json", "--radius", "inf"], "--radius"),
    ("start_nan", ["simulate", "ok.yaml", "--json", "out.json", "--start", "nan,0",
                   "--goal", "4,3"], "--start"),
    ("output_over_input", ["plan", "ok.yaml", "--json", "ok.yaml"], "input"),
    ("two_outputs_one_path", ["plan", "ok.yaml", "--json", "out.json", "--csv", "out.json"],
     "--csv"),
    ("passwd_not_quoted", ["plan", "passwd", "--json", "out.json"], "top level"),
    ("fifo_scenario", ["plan", "fifo.yaml", "--json", "out.json"], "FIFO"),
    ("obstacles_5001", ["plan", "circles_5001.yaml", "--json", "out.json"], "obstacles"),
    ("polygon_vertices_20010", ["plan", "vertices.yaml", "--json", "out.json"],
     "polygon vertices"),
    ("paths_huge_lattice", ["paths", "30000", "30000"], "M + N"),
    ("batch_summary_dev_full", ["batch", "q.csv", "--out", "r.parquet", "--summary",
                                "/dev/full"], "character device"),
    ("batch_radius_inf", ["batch", "q.csv", "--out", "r.parquet", "--radius", "inf"],
     "--radius"),
    ("bezier_matrix_huge", ["bezier-matrix", "100000"], "order"),
]


@pytest.mark.parametrize("argv, fragment", [c[1:] for c in IN_PROCESS],
                         ids=[c[0] for c in IN_PROCESS])
def test_listed_case_in_process(inputs, monkeypatch, capsys, argv, fragment):
    monkeypatch.chdir(inputs)
    before = _listing(inputs)
    rc = run_main(argv)
    assert rc == 2
    line = _assert_one_line(capsys.readouterr().err, not_in=("root:x:0:0", "secret:x"))
    assert fragment in line, line
    assert _listing(inputs) == before  # nothing written, no hidden temp file
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)  # a device stays a device


def test_passwd_file_is_not_echoed(capsys):
    if not Path("/etc/passwd").is_file():
        pytest.skip("no /etc/passwd")
    first = Path("/etc/passwd").read_text(errors="replace").splitlines()[0]
    assert main(["plan", "/etc/passwd"]) == 2
    line = _assert_one_line(capsys.readouterr().err)
    assert first not in line and first.split(":")[0] + ":" not in line.split("found", 1)[1]


def test_json_written_only_when_all_outputs_can_be(tmp_path, monkeypatch, capsys):
    """The earlier bug: exit 2 with a complete JSON left behind.  Now the folder of every
    output is checked first, and an output that still fails later removes the new files
    this command wrote (here: a --plot format matplotlib rejects only when saving)."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ok.yaml").write_text(OK)
    assert main(["plan", "ok.yaml", "--json", "out.json", "--plot", "nodir/p.png"]) == 2
    assert _listing(tmp_path) == {"ok.yaml"}
    assert main(["plan", "ok.yaml", "--json", "out.json"]) == 0
    assert (tmp_path / "out.json").is_file()  # the same run with good outputs writes it
    capsys.readouterr()


# ---------------------------------------------------------------------------- subprocess
def _limits() -> None:  # pragma: no cover - runs in the child
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_BYTES, MEMORY_BYTES))
    resource.setrlimit(resource.RLIMIT_CPU, (CPU_SECONDS, CPU_SECONDS))


def _spawn(argv: list[str], cwd: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.Popen([sys.executable, "-m", "prfplan.cli.main", *argv], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, preexec_fn=_limits)


LIMITED = [
    ("grid_1e6_x_1e6", ["plan", "big_grid.yaml", "--json", "out.json"], "grid nodes"),
    ("grid_4x3_cell_1e-4", ["plan", "fine_cell.yaml", "--json", "out.json"], "grid nodes"),
    ("mission_repeat_1e9_plan", ["plan", "repeat.yaml", "--json", "out.json"], "legs"),
    ("mission_repeat_1e9_simulate", ["simulate", "repeat.yaml", "--json", "out.json"], "legs"),
    ("ros_map_alias_bomb", ["plan", "ros_bomb.yaml", "--start", "0,0", "--goal", "0.1,0.1",
                            "--json", "out.json"], "aliases expanded"),
    ("dev_zero_as_map", ["plan", "zero.map", "--start", "0,0", "--goal", "1,1", "--json",
                         "out.json"], "character device"),
    ("fifo_as_map", ["plan", "fifo.map", "--start", "0,0", "--goal", "1,1", "--json",
                     "out.json"], "FIFO"),
    ("polygon_100k_vertices", ["plan", "polygon.yaml", "--json", "out.json"], "YAML nodes"),
    ("circles_20k", ["plan", "circles.yaml", "--json", "out.json"], "obstacles"),
]

# One child runs every limited case in turn: 2 GB of address space for all, and before each
# case a CPU limit of 10 s more than used so far (a case beyond it kills the child: SIGXCPU).
RUNNER = """
import contextlib, io, json, resource, sys
from prfplan.cli.main import main
for line in sys.stdin:
    argv = json.loads(line)
    used = resource.getrusage(resource.RUSAGE_SELF)
    cpu = int(used.ru_utime + used.ru_stime) + 1 + {cpu}
    hard = resource.getrlimit(resource.RLIMIT_CPU)[1]
    resource.setrlimit(resource.RLIMIT_CPU, (cpu, hard))  # soft: SIGXCPU ends the child
    err, escaped = io.StringIO(), None
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()) as out:
        try:
            rc = main(argv)
        except SystemExit as exc:
            rc = exc.code
        except BaseException as exc:
            rc, escaped = None, type(exc).__name__ + ": " + str(exc)[:300]
    print(json.dumps({"rc": rc, "err": err.getvalue(), "out": out.getvalue(),
                      "escaped": escaped}), flush=True)
""".replace("{cpu}", str(CPU_SECONDS))


def _limits() -> None:  # pragma: no cover - runs in the child
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_BYTES, MEMORY_BYTES))


def _spawn(argv: list[str], cwd: Path, stdin=None) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.Popen([sys.executable, *argv], cwd=cwd, stdin=stdin,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, preexec_fn=_limits)


@pytest.fixture(scope="module")
def limited_runs(tmp_path_factory):
    """Every limited case, run by :data:`RUNNER` in one child under the issue's limits."""
    d = tmp_path_factory.mktemp("hostile")
    _write_inputs(d)
    before = _listing(d)
    proc = _spawn(["-c", RUNNER], d, stdin=subprocess.PIPE)
    cases = "".join(json.dumps(argv) + "\n" for _, argv, _ in LIMITED)
    try:
        out, err = proc.communicate(cases, timeout=300)
    except subprocess.TimeoutExpired:  # a case blocked (a FIFO opened?): fail, do not hang
        proc.kill()
        out, err = proc.communicate()
    results = [json.loads(line) for line in out.splitlines() if line.startswith("{")]
    return d, before, results, proc.returncode, err


@pytest.mark.parametrize("k, fragment", [(k, c[2]) for k, c in enumerate(LIMITED)],
                         ids=[c[0] for c in LIMITED])
def test_listed_case_bounded(limited_runs, k, fragment):
    d, before, results, child_rc, child_err = limited_runs
    assert k < len(results), f"the child died before this case (exit {child_rc}, killed by " \
        f"a limit?): {child_err[-1000:]}"
    result = results[k]
    assert result["escaped"] is None, result["escaped"]  # would have been a traceback
    assert result["rc"] == 2, result
    assert fragment in _assert_one_line(result["err"])
    assert result["out"] == ""
    assert _listing(d) == before


# ---------------------------------------------------------------------------- SIGTERM
def _hidden(d: Path) -> list[str]:
    return sorted(p.name for p in d.iterdir() if p.name.startswith("."))


def test_sigterm_mid_run_leaves_no_temp_or_output(tmp_path):
    """SIGTERM while the animation is written (after the JSON): exit 143, no hidden temp
    file, and the JSON this run wrote is removed too (nothing half-done is left)."""
    (tmp_path / "ok.yaml").write_text(OK)
    proc = _spawn(["-m", "prfplan.cli.main", "simulate", "ok.yaml", "--json", "s.json",
                   "--gif", "g.gif", "--fps", "60"], tmp_path)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if (tmp_path / "s.json").exists() and _hidden(tmp_path):  # writing the GIF now
            break
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()[1][-2000:]
    time.sleep(0.3)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err[-2000:]
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "prfplan: terminated"
    assert _hidden(tmp_path) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ok.yaml"]


def test_sigterm_at_any_moment_leaves_whole_outputs_or_none(tmp_path):
    """The campaign's trials: SIGTERM at several moments of ``plan --json --plot`` (start-up,
    planning, writing).  Each run either finished (both outputs whole) or was terminated
    (exit 143, no output and no hidden temporary file)."""
    runs = []
    for k, delay in enumerate((0.3, 1.0, 1.8, 2.6, 3.4)):
        d = tmp_path / f"trial{k}"
        d.mkdir()
        (d / "ok.yaml").write_text(OK)
        runs.append((d, delay, _spawn(["-m", "prfplan.cli.main", "plan", "ok.yaml", "--json",
                                       "p.json", "--plot", "p.png"], d)))
    start = time.monotonic()
    for _, delay, proc in sorted(runs, key=lambda r: r[1]):
        time.sleep(max(0.0, start + delay - time.monotonic()))
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
    for d, delay, proc in runs:
        _, err = proc.communicate(timeout=120)
        assert "Traceback" not in err, err
        assert _hidden(d) == [], (delay, err)
        names = sorted(p.name for p in d.iterdir())
        if proc.returncode == 0:
            assert names == ["ok.yaml", "p.json", "p.png"], (delay, err)
            assert json.loads((d / "p.json").read_text())["status"] == "ok"
        else:
            # 143: handled by the CLI; -15: killed while Python was still starting, before
            # main() installed its handler (nothing had been written yet)
            assert proc.returncode in (128 + signal.SIGTERM, -signal.SIGTERM), (delay, err)
            if "terminated" not in err and names == ["ok.yaml", "p.json", "p.png"]:
                # the command had finished, both outputs whole, when the signal came
                # (after main() restored the default handler, during interpreter exit)
                assert proc.returncode == -signal.SIGTERM, (delay, err)
                assert json.loads((d / "p.json").read_text())["status"] == "ok"
            else:
                assert names == ["ok.yaml"], (delay, err)


def test_sigterm_restored_after_main(capsys):
    """The CLI's SIGTERM handler is installed only while ``main`` runs."""
    before = signal.getsignal(signal.SIGTERM)
    assert main(["bezier-matrix", "2"]) == 0
    assert signal.getsignal(signal.SIGTERM) is before
    capsys.readouterr()


# ---------------------------------------------------------------------------- the pieces
def test_limits_adjustable_by_environment(tmp_path, monkeypatch, capsys):
    """Each limit is a module constant that ``PRFPLAN_<NAME>`` overrides for one run; a
    bad override is itself one line."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ok.yaml").write_text(OK)  # 5 x 4 = 20 nodes
    monkeypatch.setenv("PRFPLAN_MAX_CELLS", "19")
    assert run_main(["plan", "ok.yaml"]) == 2
    assert "at most 19 grid nodes" in _assert_one_line(capsys.readouterr().err)
    monkeypatch.setenv("PRFPLAN_MAX_CELLS", "20")
    assert run_main(["plan", "ok.yaml"]) == 0
    capsys.readouterr()
    monkeypatch.setenv("PRFPLAN_MAX_CELLS", "lots")
    assert run_main(["plan", "ok.yaml"]) == 2
    assert "PRFPLAN_MAX_CELLS: expected a finite number > 0" in _assert_one_line(
        capsys.readouterr().err)


def test_atomic_writer_cleans_up_on_sigterm(tmp_path):
    """A SIGTERM handler that raises (as the CLI installs) runs the writer's cleanup: no
    temporary file, no target."""
    from prfplan.cli.main import Terminated, _on_sigterm
    from prfplan.io import atomic_writer

    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        with pytest.raises(Terminated), atomic_writer(tmp_path / "out.bin") as fh:
            fh.write(b"half")
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1)  # the handler raises here, at the latest
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert list(tmp_path.iterdir()) == []


def test_read_regular_file_refuses_what_is_not_a_file(tmp_path):
    from prfplan.errors import ConfigError, LimitError
    from prfplan.io import read_regular_file

    (tmp_path / "f.txt").write_bytes(b"12345")
    assert read_regular_file(tmp_path / "f.txt", 5) == b"12345"
    with pytest.raises(LimitError, match="at most 4 bytes"):
        read_regular_file(tmp_path / "f.txt", 4)
    os.mkfifo(tmp_path / "fifo")
    os.symlink("loop", tmp_path / "loop")
    for name, found in (("fifo", "FIFO"), ("loop", "symbolic link loop"), (".", "directory"),
                        ("missing", "no such file")):
        with pytest.raises(ConfigError, match=found):
            read_regular_file(tmp_path / name, 100)
    with pytest.raises(ConfigError, match="character device"):
        read_regular_file("/dev/zero", 100)
