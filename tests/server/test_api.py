"""The playground's JSON API through FastAPI's test client: the CLI's objects and messages,
uploads, limits, exports."""

from __future__ import annotations

import base64
import json
import tracemalloc
import warnings
from pathlib import Path

import pytest
import yaml

pytest.importorskip("fastapi")
with warnings.catch_warnings():  # starlette's test client warns that httpx is deprecated
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient  # noqa: E402

from prfplan.cli.main import main as cli  # noqa: E402
from prfplan.export import PATH_CSV_KEYS  # noqa: E402
from prfplan.server import Limits  # noqa: E402
from prfplan.server.app import create_app  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[2] / "src" / "prfplan" / "examples"


@pytest.fixture(scope="module")
def client():
    return TestClient(create_app(warm=False))


def example(name: str) -> dict:
    return yaml.safe_load((EXAMPLES / f"{name}.yaml").read_text())


def b64(path: Path) -> str:
    return base64.b64encode(path.read_bytes()).decode()


def cli_error(tmp_path: Path, capsys, document: dict) -> str:
    """The message ``prfplan plan`` prints for ``document`` saved as a YAML file, without
    the ``prfplan: error: FILE: `` prefix (the API names no file)."""
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(document))
    assert cli(["plan", str(path)]) == 2
    line = capsys.readouterr().err.strip()
    prefix = f"prfplan: error: {path}: "
    assert line.startswith(prefix)
    return line[len(prefix):]


# ---------------------------------------------------------------------- examples
def test_examples_list_the_bundled_scenarios_and_maps(client):
    listed = client.get("/api/examples").json()
    names = {e["name"]: e["kind"] for e in listed}
    scenarios = {p.stem for p in EXAMPLES.glob("*.yaml")}
    assert {n for n, k in names.items() if k == "scenario"} == scenarios
    assert names["warehouse"] == "map" and names["small_lab"] == "map"


def test_an_example_is_its_yaml_as_json(client):
    assert client.get("/api/examples/two_obstacles").json() == example("two_obstacles")
    missing = client.get("/api/examples/nope")
    assert missing.status_code == 404 and "two_obstacles" in missing.json()["error"]


# ---------------------------------------------------------------------- plan
TIMING = {"plan_seconds", "search_seconds", "wall_seconds", "real_time_factor"}


def without_timing(document: dict) -> dict:
    return {**document, "metrics": {k: v for k, v in document["metrics"].items()
                                    if k not in TIMING}}


def test_plan_returns_the_cli_object(client, tmp_path):
    out = tmp_path / "plan.json"
    assert cli(["plan", str(EXAMPLES / "two_obstacles.yaml"), "--json", str(out)]) == 0
    expected = json.loads(out.read_text())
    answer = client.post("/api/plan", json=example("two_obstacles"))
    assert answer.headers["content-type"] == "application/json"
    got = answer.json()
    assert got["status"] == "ok" and set(got) == {"status", "engine", "nodes", "curve",
                                                  "metrics"}
    assert set(got["metrics"]) == set(expected["metrics"])
    assert without_timing(got) == without_timing(expected)  # the same numbers, to 1e-9


def test_plan_options_are_the_cli_options(client, tmp_path):
    args = ["--objective", "length", "--moves", "multinomial", "--curve", "bspline"]
    out = tmp_path / "plan.json"
    assert cli(["plan", str(EXAMPLES / "fig18_cluster.yaml"), "--json", str(out), *args]) == 0
    expected = json.loads(out.read_text())
    got = client.post("/api/plan?objective=length&moves=multinomial&curve=bspline",
                      json=example("fig18_cluster")).json()
    assert got["metrics"]["curve"] == expected["metrics"]["curve"] == "bspline"
    assert got["metrics"]["curve_length"] == pytest.approx(
        expected["metrics"]["curve_length"], abs=1e-8)
    moved = client.post("/api/plan?start=0.5,0.5&goal=5.5,3.5",
                        json=example("fig18_cluster")).json()
    assert moved["curve"][0] == [0.5, 0.5] and moved["curve"][-1] == [5.5, 3.5]


def test_a_failed_plan_is_a_value_not_an_error(client):
    walled = example("free_4x3")
    walled["obstacles"] = [{"type": "rectangle", "min": [1.8, -1.0], "max": [2.2, 4.0]}]
    answer = client.post("/api/plan", json=walled)
    assert answer.status_code == 200 and answer.json()["status"] == "no_path"


def test_pieces_are_the_curve_pieces(client):
    doc = client.post("/api/plan?pieces=true", json=example("fig16_building")).json()
    assert len(doc["pieces"]) == doc["metrics"]["pieces"]
    assert doc["pieces"][0][0] == doc["curve"][0] and doc["pieces"][-1][-1] == doc["curve"][-1]


# ---------------------------------------------------------------------- bad requests
@pytest.mark.parametrize("raw, found", [
    (b"{bad", "expected JSON, found Expecting property name"),
    (b"", "expected a JSON document, found nothing"),
    (b"\xff\xfe{", "expected"),
    (b"[" * 100_000, "expected JSON, found"),
])
def test_malformed_bodies_are_400_json(client, raw, found):
    answer = client.post("/api/plan", content=raw)
    assert answer.status_code == 400
    assert found in answer.json()["error"]


@pytest.mark.parametrize("change", [
    {"grd": 1},
    {"grid": {"size": [4.0, 3.0], "cell": -1}},
    {"start": [9.0, 9.0]},
    {"obstacles": [{"type": "circle", "center": [1, 1], "radius": 0.3, "colour": "red"}]},
    {"robot": {"radius": "big"}},
])
def test_bad_scenarios_get_the_cli_message(client, tmp_path, capsys, change):
    document = {**example("two_obstacles"), **change}
    answer = client.post("/api/plan", json=document)
    assert answer.status_code == 400
    assert answer.json() == {"error": cli_error(tmp_path, capsys, document)}


def test_bad_query_parameters_are_422_json(client):
    answer = client.post("/api/plan?method=magic", json=example("two_obstacles"))
    assert answer.status_code == 422
    assert answer.json()["error"].startswith("method: ") and "'magic'" in answer.json()["error"]
    answer = client.post("/api/plan?objective=magic", json=example("two_obstacles"))
    assert answer.status_code == 400 and "objective" in answer.json()["error"]
    answer = client.post("/api/plan?start=1,x", json=example("two_obstacles"))
    assert answer.status_code == 400
    assert answer.json()["error"] == ("start: expected X,Y or X,Y,YAW (finite numbers: m, m, "
                                      "rad), found '1,x'")


def test_a_huge_grid_is_refused_without_allocating(client):
    huge = {"grid": {"size": [1e6, 1e6], "cell": 1.0}, "start": [0, 0], "goal": [1, 1]}
    tracemalloc.start()
    try:
        answer = client.post("/api/plan", json=huge)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert answer.status_code == 413
    assert answer.json()["error"] == ("grid: expected at most 4,000,000 nodes on this server, "
                                      "found 1,000,001 x 1,000,001 = 1,000,002,000,001")
    assert peak < 20e6  # bytes: nothing the size of the grid was made


def test_tiny_cells_count_as_many_nodes(client):
    fine = {**example("free_4x3"), "grid": {"size": [4.0, 3.0], "cell": 0.0001}}
    answer = client.post("/api/plan", json=fine)
    assert answer.status_code == 413 and "40,001 x 30,001" in answer.json()["error"]


def test_oversized_bodies_are_refused():
    small = TestClient(create_app(Limits(max_body_bytes=2000), warm=False))
    body = json.dumps({**example("two_obstacles"), "name": "x" * 3000}).encode()
    answer = small.post("/api/plan", content=body)
    assert answer.status_code == 413
    assert answer.json()["error"] == f"request body: expected at most 2,000 bytes, found " \
                                     f"{len(body):,}"

    def chunks():  # no Content-Length: counted while read
        for k in range(0, len(body), 500):
            yield body[k:k + 500]

    answer = small.post("/api/plan", content=chunks())
    assert answer.status_code == 413 and "at most 2,000 bytes" in answer.json()["error"]


def test_too_many_obstacles_and_visits_are_refused():
    small = TestClient(create_app(Limits(max_obstacles=1), warm=False))
    answer = small.post("/api/plan", json=example("two_obstacles"))
    assert answer.status_code == 413 and answer.json()["error"] == (
        "obstacles: expected at most 1 on this server, found 2")
    short = TestClient(create_app(Limits(max_route_points=3), warm=False))
    answer = short.post("/api/plan", json=example("mission_store"))
    assert answer.status_code == 413 and answer.json()["error"].startswith("mission:")


def test_work_past_the_time_limit_is_a_504():
    hurried = TestClient(create_app(Limits(max_seconds=0.01), warm=False))
    answer = hurried.post("/api/simulate", json=example("mission_store"))
    assert answer.status_code == 504
    assert "within 0.01 s" in answer.json()["error"]


# ---------------------------------------------------------------------- maps
def test_a_bundled_map_example_plans(client):
    for name in ("warehouse", "small_lab"):
        scenario = client.get(f"/api/examples/{name}").json()
        doc = client.post("/api/plan", json=scenario).json()
        assert doc["status"] == "ok", name
        assert doc["curve"][0] == scenario["start"] and doc["curve"][-1] == scenario["goal"]


def test_uploaded_maps_plan_and_draw(client):
    files = {"lab.yaml": base64.b64encode(
        (EXAMPLES / "maps" / "small_lab.yaml").read_bytes()).decode(),
        "small_lab.pgm": b64(EXAMPLES / "maps" / "small_lab.pgm")}
    drawn = client.post("/api/map", json={"map": "lab.yaml", "files": files}).json()
    assert (drawn["width"], drawn["height"], drawn["resolution"]) == (120, 80, 0.05)
    cells = base64.b64decode(drawn["cells"])
    assert len(cells) == 120 * 80 and set(cells) <= {0, 1, 2} and 1 in cells
    scenario = {"map": "lab.yaml", "start": [-1.5, -1.0], "goal": [3.5, 2.0],
                "robot": {"radius": 0.0, "margin": 0.0}}
    doc = client.post("/api/plan", json={"scenario": scenario, "files": files}).json()
    bundled = client.post("/api/plan", json=client.get("/api/examples/small_lab").json()
                          | {"robot": {"radius": 0.0, "margin": 0.0}}).json()
    assert doc["status"] == bundled["status"] == "ok"
    assert doc["curve"] == bundled["curve"]  # the same map, uploaded or bundled
    movingai = {"scenario": {"map": "w.map", "start": [2, 27], "goal": [37, 2]},
                "files": {"w.map": b64(EXAMPLES / "warehouse.map")}}
    assert client.post("/api/plan", json=movingai).json()["status"] == "ok"


@pytest.mark.parametrize("body, status, found", [
    ({"scenario": {"map": "/etc/hostname", "start": [0, 0], "goal": [1, 1]}}, 400,
     "map: expected an uploaded file (send files) or a bundled map"),
    ({"scenario": {"map": "../../errors.py", "start": [0, 0], "goal": [1, 1]}}, 400,
     "map: expected an uploaded file"),
    ({"scenario": {"map": "a.map"}, "files": {"../a.map": "AAAA"}}, 400,
     "files: expected plain file names"),
    ({"scenario": {"map": "a.map"}, "files": {"a.map": "not base64!"}}, 400,
     "files.a.map: expected base64 text"),
    ({"scenario": {"map": "b.map"}, "files": {"a.map": "AAAA"}}, 400,
     "map: expected one of the uploaded files a.map, found 'b.map'"),
    ({"scenario": {"map": "m.yaml"}, "files": {"m.yaml": base64.b64encode(
        b"image: /etc/hostname\nresolution: 1\norigin: [0, 0, 0]\n").decode()}}, 400,
     "m.yaml: image: expected one of the uploaded files m.yaml, found '/etc/hostname'"),
    ({"scenario": {"map": "big.map", "start": [0, 0], "goal": [1, 1]}, "files": {
        "big.map": base64.b64encode(b"type octile\nheight 100000\nwidth 100000\nmap\n")
        .decode()}}, 413, "big.map"),
    ({"scenario": {}, "files": {}, "extra": 1}, 400, "request: expected only the keys"),
])
def test_bad_uploads_are_refused(client, body, status, found):
    answer = client.post("/api/plan", json=body)
    assert answer.status_code == status, answer.json()
    assert found in answer.json()["error"]


# ---------------------------------------------------------------------- simulate
def test_simulate_returns_the_cli_object(client, tmp_path):
    out = tmp_path / "sim.json"
    assert cli(["simulate", str(EXAMPLES / "hidden_obstacle.yaml"), "--json", str(out)]) == 0
    expected = json.loads(out.read_text())
    got = client.post("/api/simulate", json=example("hidden_obstacle")).json()
    assert got["status"] == expected["status"] == "reached"
    assert without_timing(got) == without_timing(expected)
    with_plans = client.post("/api/simulate?plans=true", json=example("hidden_obstacle"))
    plans = with_plans.json()["plans"]
    assert len(plans) == got["metrics"]["plans"] and plans[0]["t"] == 0.0


# ---------------------------------------------------------------------- exports
def test_plan_exports_match_the_cli_files(client, tmp_path):
    csv, nav = tmp_path / "p.csv", tmp_path / "p.yaml"
    assert cli(["plan", str(EXAMPLES / "two_obstacles.yaml"), "--csv", str(csv),
                "--nav-path", str(nav)]) == 0
    got = client.post("/api/plan?format=csv", json=example("two_obstacles"))
    assert got.headers["content-type"].startswith("text/csv")
    assert got.text.splitlines()[0] == ",".join(PATH_CSV_KEYS)
    assert got.text == csv.read_text()
    got = client.post("/api/plan?format=nav_path", json=example("two_obstacles"))
    assert 'filename="plan.yaml"' in got.headers["content-disposition"]
    assert got.text == nav.read_text()
    walled = example("free_4x3") | {"obstacles": [
        {"type": "rectangle", "min": [1.8, -1.0], "max": [2.2, 4.0]}]}
    failed = client.post("/api/plan?format=csv", json=walled)
    assert failed.status_code == 400 and "status no_path" in failed.json()["error"]


def test_simulation_exports_match_the_cli_files(client, tmp_path):
    csv, nav = tmp_path / "s.csv", tmp_path / "s.yaml"
    assert cli(["simulate", str(EXAMPLES / "free_4x3.yaml"), "--csv", str(csv),
                "--nav-path", str(nav)]) == 0
    assert client.post("/api/simulate?format=csv", json=example("free_4x3")).text \
        == csv.read_text()
    assert client.post("/api/simulate?format=nav_path", json=example("free_4x3")).text \
        == nav.read_text()


# ---------------------------------------------------------------------- V-PRF
def test_vprf_is_the_cli_vprf_of_the_faulted_lattice(client, capsys):
    doc = client.post("/api/vprf", json=example("two_obstacles")).json()
    faults = [f"{round(x)},{round(y)}" for x, y in doc["faults"]]
    args = ["vprf", "4", "3", "--json"] + [a for f in faults for a in ("--fault", f)]
    assert cli(args) == 0
    assert doc["vprf"] == json.loads(capsys.readouterr().out)
    plan = client.post("/api/plan", json=example("two_obstacles")).json()
    assert doc["vprf"]["sorted"][0]["index"] == plan["metrics"]["index"]
    assert doc["paths"][0] == plan["nodes"]
    big = client.post("/api/vprf", json=example("mission_store")).json()
    assert big["vprf"] is None and "at most 5,000 paths" in big["note"]


# ---------------------------------------------------------------------- pages
def test_the_page_carries_the_spec_test_ids(client):
    page = client.get("/").text
    for test_id in ("example-select", "plan-button", "simulate-button", "canvas", "metrics",
                    "status"):
        assert f'data-testid="{test_id}"' in page
    for asset in ("/static/app.js", "/static/style.css"):
        answer = client.get(asset)
        assert answer.status_code == 200 and len(answer.text) > 1000
    assert client.get("/static/nope.js").json() == {"error": "Not Found"}
