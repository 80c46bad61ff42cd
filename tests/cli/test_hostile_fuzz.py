"""Property-based fuzzing of the command line with hostile scenarios, maps, YAML and options
(issue 13, item 5).

For every generated input the CLI either refuses it (exit 2, ONE line ``prfplan: error:``,
no traceback, no output file left, a device left a device) or, when the input happens to be
valid, gives a clean plan outcome (exit 0 or 1, its outputs written).  Most properties call
``prfplan.cli.main.main`` in-process (fast); one batch runs generated cases in a child
process under 2 GB of address space and 10 s of CPU per case, so a regression that eats
memory or time fails instead of hanging.  The profile is bounded and reproducible
(``derandomize``); ``PRFPLAN_FUZZ_EXAMPLES=N`` runs N examples per property instead, and
``PRFPLAN_FUZZ_RANDOM=1`` draws new ones each run.
"""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from prfplan.cli.main import main

EXAMPLES = int(os.environ.get("PRFPLAN_FUZZ_EXAMPLES", "25"))
FIXED = not os.environ.get("PRFPLAN_FUZZ_RANDOM")  # set it to explore new examples
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=FIXED, database=None,
                suppress_health_check=[HealthCheck.too_slow,
                                       HealthCheck.function_scoped_fixture])
SRC = Path(__file__).resolve().parents[2] / "src"
BASE = {"grid": {"origin": [0.0, 0.0], "size": [4.0, 3.0], "cell": 1.0},
        "start": [0.0, 0.0], "goal": [4.0, 3.0],
        "robot": {"radius": 0.1, "margin": 0.0},
        "obstacles": [{"type": "circle", "center": [2.0, 1.5], "radius": 0.3},
                      {"type": "rectangle", "min": [0.5, 2.0], "max": [1.0, 2.5]},
                      {"type": "polygon", "points": [[3.0, 0.2], [3.5, 0.2], [3.2, 0.8]]}]}


@pytest.fixture(autouse=True)
def small_limits(monkeypatch):
    """Valid-but-large generated worlds stay small: the limits are adjustable by
    environment (the documented override), so the fuzzing plans in milliseconds."""
    monkeypatch.setenv("PRFPLAN_MAX_CELLS", "20000")
    monkeypatch.setenv("PRFPLAN_MAX_MISSION_LEGS", "12")
    monkeypatch.setenv("PRFPLAN_MAX_OBSTACLES", "50")


# ----------------------------------------------------------------------------- strategies
NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, -1.0, 1e-300, 1e-9, 1e300, 1e308, -1e300, 2.0 ** 53]),
    st.integers(min_value=-10 ** 30, max_value=10 ** 30),
)
JUNK = st.one_of(
    NUMBERS,
    st.text(max_size=12),
    st.booleans(),
    st.none(),
    st.lists(NUMBERS, max_size=4),
    st.lists(st.lists(NUMBERS, max_size=3), max_size=3),
    st.dictionaries(st.text(max_size=5), NUMBERS, max_size=3),
)
PATHS = ["grid", "grid.origin", "grid.size", "grid.cell", "start", "goal", "start_heading",
         "robot", "robot.radius", "robot.margin", "robot.track", "robot.wheel_radius",
         "robot.max_wheel_speed", "robot.max_wheel_accel", "robot.camera",
         "robot.camera.fov_deg", "robot.camera.range", "obstacles", "obstacles.0",
         "obstacles.0.center", "obstacles.0.radius", "obstacles.1.min", "obstacles.1.max",
         "obstacles.2.points", "obstacles.0.appear_at", "obstacles.0.hidden", "name", "map",
         "mission", "mission.repeat", "mission.waypoints", "bogus", "grid.bogus"]


def _set(doc: dict, path: str, value) -> dict:
    """``doc`` with ``value`` at the dotted ``path`` (list indices as numbers); a mission
    replaces start/goal."""
    parts = path.split(".")
    if parts[0] == "mission":
        doc.pop("start", None)
        doc.pop("goal", None)
        doc["mission"] = {"waypoints": [[0.0, 0.0], [4.0, 3.0]], "repeat": 2}
    node = doc
    for part in parts[:-1]:
        node = node[int(part)] if isinstance(node, list) else node[part]
    last = parts[-1]
    if isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value
    return doc


@st.composite
def hostile_scenarios(draw) -> dict:
    """The valid base scenario with one to three values replaced by hostile ones."""
    doc = json.loads(json.dumps(BASE))
    for path in draw(st.lists(st.sampled_from(PATHS), min_size=1, max_size=3, unique=True)):
        try:
            _set(doc, path, draw(JUNK))
        except (KeyError, IndexError, TypeError, ValueError):  # parent replaced already
            pass
    return doc


YAML_CHARS = st.sampled_from(list("[]{}:,-&*!|>'\"#?%@` \n\t") + list("abxyz019.e+"))


@st.composite
def hostile_yaml(draw) -> str:
    """YAML-ish text: random punctuation soup, deep nesting, alias chains, long scalars."""
    kind = draw(st.sampled_from(["soup", "nest", "laughs", "long", "tags"]))
    if kind == "soup":
        return "".join(draw(st.lists(YAML_CHARS, max_size=120)))
    if kind == "nest":
        depth = draw(st.integers(min_value=50, max_value=3000))
        opener, closer = draw(st.sampled_from([("[", "]"), ("{a: ", "}"), ("- ", "")]))
        if opener == "- ":
            return "".join("  " * k + "-\n" for k in range(depth))
        return "grid: " + opener * depth + closer * depth + "\n"
    if kind == "laughs":
        width = draw(st.integers(min_value=2, max_value=12))
        levels = draw(st.integers(min_value=2, max_value=12))
        text = "a0: &a0 [" + ", ".join(["x"] * width) + "]\n"
        for k in range(1, levels):
            text += f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * width) + "]\n"
        return text + f"grid: *a{levels - 1}\n"
    if kind == "long":
        return "name: " + "9" * draw(st.integers(min_value=4000, max_value=20000)) + "\n"
    return draw(st.sampled_from(["a: !!python/object/apply:os.system [echo]\n",
                                 "a: !!binary '%%%'\n", "a: 2001-13-45\n", "--- 1\n--- 2\n",
                                 "a: *undefined\n", "\x00\x01\x02", "a: 1\na: 2\n"]))


@st.composite
def hostile_maps(draw) -> tuple[str, bytes, str, bytes]:
    """``(map file name, its bytes, image name, image bytes)``: ROS map YAML with hostile
    values and a PGM with a hostile header, or a hostile MovingAI map."""
    if draw(st.booleans()):
        header = {"image": "m.pgm", "resolution": 0.5, "origin": [0.0, 0.0, 0.0],
                  "negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.2}
        for key in draw(st.lists(st.sampled_from(sorted(header) + ["mode"]), max_size=3,
                                 unique=True)):
            header[key] = draw(JUNK)
        w, h, maxval = (draw(st.one_of(st.integers(0, 12), st.integers(-5, 10 ** 12)))
                        for _ in range(3))
        pixels = draw(st.binary(max_size=200))
        pgm = f"P5 {w} {h} {maxval}\n".encode() + pixels
        return "m.yaml", yaml.safe_dump(header).encode(), "m.pgm", pgm
    w, h = draw(st.integers(-3, 10 ** 12)), draw(st.integers(-3, 10 ** 12))
    rows = draw(st.lists(st.text(alphabet=".G@OTSWx\t", max_size=12), max_size=8))
    text = f"type {draw(st.sampled_from(['octile', 'hex', '']))}\nheight {h}\nwidth {w}\nmap\n"
    return "m.map", (text + "\n".join(rows) + "\n").encode(), "unused.pgm", b""


OPTION_VALUES = st.one_of(NUMBERS.map(str), st.text(max_size=10),
                          st.sampled_from(["nan,0", "1,inf", "0,0,nan", "1e999,1", "-0,-0",
                                           "4,3", "0,0", "2,1.5", "1,2,3,4", ""]))
PLAN_OPTIONS = ["--start", "--goal", "--radius", "--max-candidates", "--method",
                "--objective", "--moves", "--curve", "--legs", "--index", "--scen"]
OUTPUTS = ["out.json", "nodir/out.json", "/dev/full", "sub", "fifo", "ok.yaml", "-", ""]


# ----------------------------------------------------------------------------- the checks
def _run(argv: list[str], capsys) -> tuple[int, str]:
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse refuses an option: exit 2 with one line
        rc = int(exc.code or 0)
    return rc, capsys.readouterr().err


def _check(rc: int, err: str, folder: Path, before: set[str]) -> None:
    """Exit 2 with one line and nothing new on disk, or a clean plan outcome."""
    event(f"exit {rc}")  # --hypothesis-show-statistics: how many were refused / planned
    assert "Traceback" not in err, err
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)
    if rc == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("prfplan: error: "), err
        assert {p.name for p in folder.iterdir()} == before, err
    else:
        assert rc in (0, 1), (rc, err)
        assert not [p for p in folder.iterdir() if p.name.startswith(".")]  # no temp file


class _Folder:
    """A fresh working folder per example (with ``ok.yaml``, a FIFO and a sub-folder)."""

    def __enter__(self) -> Path:
        self.old = os.getcwd()
        self.path = Path(tempfile.mkdtemp(prefix="prf-fuzz-"))
        (self.path / "ok.yaml").write_text(yaml.safe_dump(BASE))
        os.mkfifo(self.path / "fifo")
        (self.path / "sub").mkdir()
        os.chdir(self.path)
        return self.path

    def __exit__(self, *exc) -> None:
        os.chdir(self.old)
        shutil.rmtree(self.path, ignore_errors=True)


@FUZZ
@given(doc=hostile_scenarios(), out=st.sampled_from(OUTPUTS))
def test_hostile_scenarios(capsys, doc, out):
    with _Folder() as folder:
        (folder / "s.yaml").write_text(yaml.safe_dump(doc))
        before = {p.name for p in folder.iterdir()}
        argv = ["plan", "s.yaml"] + (["--json", out] if out else [])
        rc, err = _run(argv, capsys)
        _check(rc, err, folder, before)


@FUZZ
@given(text=hostile_yaml())
def test_hostile_yaml_text(capsys, text):
    with _Folder() as folder:
        (folder / "s.yaml").write_text(text, errors="surrogatepass")
        before = {p.name for p in folder.iterdir()}
        rc, err = _run(["plan", "s.yaml", "--json", "out.json"], capsys)
        assert rc == 2, err  # none of these is a scenario
        _check(rc, err, folder, before)


@FUZZ
@given(files=hostile_maps(), start=OPTION_VALUES, goal=OPTION_VALUES)
def test_hostile_maps(capsys, files, start, goal):
    name, data, image, pixels = files
    with _Folder() as folder:
        (folder / name).write_bytes(data)
        (folder / image).write_bytes(pixels)
        before = {p.name for p in folder.iterdir()}
        rc, err = _run(["plan", name, f"--start={start}", f"--goal={goal}", "--json",
                        "out.json"], capsys)
        _check(rc, err, folder, before)


@FUZZ
@given(options=st.lists(st.tuples(st.sampled_from(PLAN_OPTIONS), OPTION_VALUES),
                        min_size=1, max_size=3),
       out=st.sampled_from(OUTPUTS), extra=st.sampled_from(["--csv", "--nav-path", "--plot"]),
       extra_out=st.sampled_from(OUTPUTS))
def test_hostile_plan_options(capsys, options, out, extra, extra_out):
    with _Folder() as folder:
        before = {p.name for p in folder.iterdir()}
        argv = ["plan", "ok.yaml"] + [f"{flag}={value}" for flag, value in options]
        argv += (["--json", out] if out else []) + ([extra, extra_out] if extra_out else [])
        rc, err = _run(argv, capsys)
        _check(rc, err, folder, before)


OUT_OF_RANGE = {"--dt": st.one_of(st.floats(max_value=9.9e-5), st.floats(min_value=0.1001),
                                  st.just("nan"), st.just("1e-9")),
                "--fps": st.one_of(st.floats(max_value=0.0), st.floats(min_value=120.01),
                                   st.just("inf")),
                "--speedup": st.one_of(st.floats(max_value=0.0), st.floats(min_value=1000.1),
                                       st.just("-1"))}


@FUZZ
@given(flag=st.sampled_from(sorted(OUT_OF_RANGE)), data=st.data(),
       movie=st.sampled_from(["--gif", "--mp4"]))
def test_hostile_simulate_options(capsys, flag, data, movie):
    value = data.draw(OUT_OF_RANGE[flag])
    with _Folder() as folder:
        before = {p.name for p in folder.iterdir()}
        argv = ["simulate", "ok.yaml", "--json", "out.json", movie, "m" + movie.replace(
            "--", "."), f"{flag}={value}"]
        rc, err = _run(argv, capsys)
        assert rc == 2, err  # every value drawn is out of range: refused before any work
        _check(rc, err, folder, before)


# ----------------------------------------------------------------- bounded, in a child
RUNNER = """
import contextlib, io, json, os, resource, sys
from prfplan.cli.main import main
for line in sys.stdin:
    case = json.loads(line)
    used = resource.getrusage(resource.RUSAGE_SELF)
    cpu = int(used.ru_utime + used.ru_stime) + 11
    resource.setrlimit(resource.RLIMIT_CPU, (cpu, resource.getrlimit(resource.RLIMIT_CPU)[1]))
    with open(case["file"], "w") as fh:
        fh.write(case["text"])
    err, escaped = io.StringIO(), None
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = main(["plan", case["file"], "--json", "out.json"])
        except SystemExit as exc:
            rc = exc.code
        except BaseException as exc:
            rc, escaped = None, type(exc).__name__ + ": " + str(exc)[:300]
    left = os.path.exists("out.json")
    for name in (case["file"], "out.json"):
        with contextlib.suppress(FileNotFoundError):
            os.unlink(name)
    print(json.dumps({"rc": rc, "err": err.getvalue(), "escaped": escaped, "left": left}),
          flush=True)
"""


def _limits() -> None:  # pragma: no cover - runs in the child
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))


def test_generated_cases_bounded_in_memory_and_cpu(tmp_path):
    """Generated hostile YAML and scenarios at the default limits (no small-limit override:
    the defaults themselves must keep each case under 2 GB and 10 s of CPU)."""
    cases: list[dict] = []

    @settings(max_examples=max(8, EXAMPLES // 2), deadline=None, derandomize=FIXED,
              database=None)
    @given(st.one_of(hostile_yaml(), hostile_scenarios().map(yaml.safe_dump)))
    def collect(text):
        cases.append({"file": "s.yaml", "text": text})

    collect()
    env = {k: v for k, v in os.environ.items() if not k.startswith("PRFPLAN_")}
    env["PYTHONPATH"] = str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", "")
    proc = subprocess.run([sys.executable, "-c", RUNNER], cwd=tmp_path, env=env,
                          input="".join(json.dumps(c) + "\n" for c in cases),
                          capture_output=True, text=True, timeout=600, preexec_fn=_limits)
    results = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
    assert len(results) == len(cases), (proc.returncode, proc.stderr[-2000:])
    for case, result in zip(cases, results, strict=True):
        assert result["escaped"] is None, (case["text"][:200], result)
        assert result["rc"] in (0, 1, 2), (case["text"][:200], result)
        if result["rc"] == 2:
            lines = result["err"].strip().splitlines()
            assert len(lines) == 1 and lines[0].startswith("prfplan: error: "), result
            assert not result["left"], (case["text"][:200], result)
    assert [p.name for p in tmp_path.iterdir()] == []
