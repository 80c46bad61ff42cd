"""A real ``prfplan serve`` on a free port, shared by the live API and browser tests."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def request(url: str, body: bytes | None = None, timeout: float = 60.0):
    """``(status, parsed JSON or text)`` of a GET (or POST of ``body``), with urllib."""
    req = urllib.request.Request(url, data=body, method="POST" if body is not None else "GET",
                                 headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=timeout) as response:
            status, raw, kind = response.status, response.read(), response.headers.get(
                "Content-Type", "")
    except urllib.error.HTTPError as exc:
        status, raw, kind = exc.code, exc.read(), exc.headers.get("Content-Type", "")
    return status, (json.loads(raw) if "json" in kind else raw.decode())


@pytest.fixture(scope="session")
def http():
    """The urllib client: ``http(url, body=None, timeout=60) -> (status, JSON or text)``."""
    return request


@pytest.fixture(scope="session")
def live_server(tmp_path_factory):
    """Base URL of ``python -m prfplan.cli.main serve --port P`` (stopped at the end)."""
    port = free_port()
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(SRC), *filter(None, [os.environ.get("PYTHONPATH")])]))
    log_path = tmp_path_factory.mktemp("serve") / "serve.log"
    log = log_path.open("w")  # a file, not a pipe: a full pipe would stall the server
    proc = subprocess.Popen([sys.executable, "-m", "prfplan.cli.main", "serve", "--port",
                             str(port)], env=env, stdout=log, stderr=subprocess.STDOUT)
    base = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 120  # a cold numba cache compiles first (~20-40 s)
    try:
        while True:
            if proc.poll() is not None:
                raise RuntimeError(f"prfplan serve exited: {log_path.read_text()}")
            try:
                status, _ = request(base + "/api/examples", timeout=2)
                if status == 200:
                    break
            except OSError:
                pass
            if time.monotonic() > deadline:
                raise RuntimeError("prfplan serve did not answer within 120 s")
            time.sleep(0.2)
        yield base
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:  # pragma: no cover
            proc.kill()
            proc.wait()
        log.close()
