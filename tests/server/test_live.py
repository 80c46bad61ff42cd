"""Against a running ``prfplan serve`` (a subprocess), with an independent client (urllib):
the "done when" of issue 11 for the API."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from urllib.parse import urlsplit

import pytest
import yaml

SRC = Path(__file__).resolve().parents[2] / "src"
EXAMPLES = SRC / "prfplan" / "examples"


def scenario(name: str) -> dict:
    return yaml.safe_load((EXAMPLES / f"{name}.yaml").read_text())


@pytest.fixture
def post(http):
    def send(base: str, path: str, document) -> tuple[int, object]:
        return http(base + path, json.dumps(document).encode())
    return send


def test_plans_a_posted_scenario(live_server, post):
    status, doc = post(live_server, "/api/plan", scenario("two_obstacles"))
    assert status == 200
    assert doc["status"] == "ok"
    assert set(doc) == {"status", "engine", "nodes", "curve", "metrics"}
    assert doc["nodes"][0] == [0.0, 0.0] and doc["nodes"][-1] == [4.0, 3.0]
    assert doc["metrics"]["curve_length"] > 5.0  # the straight line is 5 m


def test_malformed_json_is_a_400_json_error(live_server, http):
    status, doc = http(live_server + "/api/plan", b'{"grid": ')
    assert status == 400
    assert doc["error"].startswith("request body: expected JSON")


def test_a_huge_grid_is_refused_before_any_work(live_server, post):
    huge = {"grid": {"size": [1e6, 1e6], "cell": 1.0}, "start": [0, 0], "goal": [5, 5]}
    status, doc = post(live_server, "/api/plan", huge)
    assert status == 413
    assert "1,000,001 x 1,000,001" in doc["error"]


def test_sixteen_concurrent_plans_are_answered(live_server, http):
    base = scenario("fig16_building")
    bodies = []
    for k in range(16):  # 16 different worlds: the obstacle slides along x
        body = json.loads(json.dumps(base))
        body["obstacles"][0]["min"][0] += 0.01 * k
        body["obstacles"][0]["max"][0] += 0.01 * k
        bodies.append(json.dumps(body).encode())
    with ThreadPoolExecutor(16) as pool:
        answers = list(pool.map(lambda b: http(live_server + "/api/plan", b), bodies))
    assert [status for status, _ in answers] == [200] * 16
    assert all(doc["status"] == "ok" for _, doc in answers)


def test_serve_refuses_a_taken_port_in_one_line(live_server):
    port = urlsplit(live_server).port
    env = dict(os.environ, PYTHONPATH=str(SRC))
    out = subprocess.run([sys.executable, "-m", "prfplan.cli.main", "serve", "--port",
                          str(port)], env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0] == (f"prfplan: error: --port: expected a free port on 127.0.0.1, found "
                        f"{port} in use (another server? try --port 0)")


@pytest.mark.parametrize("path", ["/", "/docs", "/openapi.json"])
def test_pages_are_served_without_a_cdn(live_server, http, path):
    status, body = http(live_server + path)
    assert status == 200
    text = body if isinstance(body, str) else json.dumps(body)
    if path == "/openapi.json":
        assert "/api/plan" in text and "/api/simulate" in text
    else:
        assert "<script" in text and "https://" not in text and "http://" not in text


def test_the_cli_does_not_import_fastapi():
    """``prfplan --help`` (which imports the serve command) does not import FastAPI."""
    code = ("import sys; import prfplan.cli.main as m; m.build_parser(); "
            "print('fastapi' in sys.modules, 'uvicorn' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=str(SRC)), timeout=60,
                         cwd=Path(__file__).parent)
    assert out.stdout.split() == ["False", "False"]
