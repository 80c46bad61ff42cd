"""Real Dask clusters on small data: a LocalCluster of 2 worker processes (with a worker
killed once), a scheduler and a worker started as separate processes, and a CLI run
killed half way and resumed.  Every process started here is stopped here."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

import pyarrow.parquet as pq  # noqa: E402

import prfplan  # noqa: E402
from prfplan.batch import PlanSettings, ResultStore, read_queries, run_batch  # noqa: E402
from prfplan.batch.queries import group_by_map  # noqa: E402
from prfplan.batch.store import part_name  # noqa: E402
from prfplan.batch.worker import DELAY_ENV, KILL_ONCE_ENV  # noqa: E402
from prfplan.cli.main import main  # noqa: E402

MOVINGAI = Path(__file__).resolve().parents[2] / ".." / "shared" / "maps" / "movingai"
SCENS = [MOVINGAI / "room-32-32-4-even-10.scen", MOVINGAI / "maze-32-32-2-even-10.scen"]
pytestmark = [pytest.mark.skipif(not all(p.is_file() for p in SCENS),
                                 reason="../shared/maps not present"), pytest.mark.slow]
SRC = str(Path(prfplan.__file__).resolve().parents[1])


def _env(**extra: str) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (SRC, env.get("PYTHONPATH")) if p)
    env.update(extra)
    return env


def _rows(out: Path) -> list[tuple[str, int]]:
    table = pq.read_table(out, columns=["source", "index"])
    return list(zip(table.column("source").to_pylist(), table.column("index").to_pylist(),
                    strict=True))


def _stop(process: subprocess.Popen) -> None:
    """Stop a process this module started (and the processes of its session)."""
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(10)


def test_local_cluster_two_workers_one_killed_once(tmp_path, monkeypatch):
    """2 worker processes; the first chunk kills its worker (test hook): Dask replaces the
    worker and re-runs the chunk, and the run still stores every query exactly once; a
    query that raises is an ``error`` row; running again adds nothing."""
    (tmp_path / "bad.csv").write_text(f"map,sx,sy,gx,gy\n{MOVINGAI / 'room-32-32-4.map'},"
                                      "-5,3,3,3\n")
    queries = read_queries([*SCENS, tmp_path / "bad.csv"], limit=12)
    marker = tmp_path / "killed-once"
    monkeypatch.setenv(KILL_ONCE_ENV, str(marker))
    out = tmp_path / "r.parquet"
    run = run_batch(queries, str(out), PlanSettings(), workers=2, chunk_size=3)
    assert marker.is_file()  # a worker process did die
    assert run.seconds > 0 and run.startup_seconds > 0  # the cluster start is not in seconds
    assert (run.total, run.planned, run.skipped, run.failed, run.workers) == (25, 25, 0, (), 2)
    rows = _rows(out)
    assert sorted(rows) == sorted(q.key for q in queries)  # all, each once
    table = pq.read_table(out).to_pydict()
    status = dict(zip(zip(table["source"], table["index"], strict=True), table["status"],
                      strict=True))
    bad = str((tmp_path / "bad.csv").resolve())
    assert status.pop((bad, 0)) == "error"
    assert set(status.values()) == {"ok"}
    error = table["error"][table["source"].index(bad)]
    assert error.startswith("InputError: start: expected a point inside the grid")
    # two maps of the scen files + the CSV's (the same room map, another source): each
    # worker loads a map at most once, whatever the number of chunks (9 here)
    assert run.map_loads <= 2 * 2 + 2  # +2: the replaced worker loads its maps again
    killed = marker.read_text().strip()  # host:pid of the worker that died
    assert killed not in set(table["worker"])  # its chunk was planned again, elsewhere
    # one part per chunk (the workers wrote them), chunks shrinking towards the end
    chunks = group_by_map(queries, 3, workers=2)
    assert sorted(p.name for p in out.glob("part-*.parquet")) == sorted(
        part_name(q.key for q in chunk) for chunk in chunks)
    assert [len(c) for c in chunks][-3:] == [1, 1, 1]
    again = run_batch(queries, str(out), PlanSettings(), workers=2, chunk_size=3)
    assert (again.planned, again.skipped) == (0, 25)
    assert len(_rows(out)) == 25


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """``dask scheduler`` and one ``dask worker`` as separate processes; the address."""
    folder = tmp_path_factory.mktemp("dask")
    scheduler_file = folder / "scheduler.json"
    common = dict(env=_env(), cwd=folder, stdout=subprocess.DEVNULL,
                  stderr=subprocess.DEVNULL, start_new_session=True)
    processes = [subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
         "--port", "0", "--dashboard-address", ":0", "--no-dashboard",
         "--scheduler-file", str(scheduler_file)], **common)]
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.is_file() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(scheduler_file.read_text())["address"]
        processes.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1",
             "--nthreads", "1", "--no-dashboard"], **common))
        yield address
    finally:
        for process in reversed(processes):
            _stop(process)


def test_cli_on_a_separate_scheduler(scheduler, tmp_path, capsys):
    out, summary = tmp_path / "r.parquet", tmp_path / "s.csv"
    argv = ["batch", *map(str, SCENS), "--limit", "8", "--scheduler", scheduler, "--out",
            str(out), "--summary", str(summary), "--chunk-size", "4"]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert [line.split()[:3] for line in printed.splitlines()[1:]] == [
        ["maze-32-32-2.map", "8", "8"], ["room-32-32-4.map", "8", "8"], ["(all)", "16", "16"]]
    assert summary.read_text().splitlines()[2].startswith("room-32-32-4.map,8,8,0,1.0,")
    assert len(set(_rows(out))) == len(_rows(out)) == 16
    assert main(argv) == 0
    assert len(_rows(out)) == 16  # nothing added


def test_cli_bad_scheduler_is_one_line(capsys, tmp_path):
    code = main(["batch", str(SCENS[0]), "--limit", "1", "--scheduler", "tcp://127.0.0.1:9",
                 "--out", str(tmp_path / "r.parquet")])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("prfplan: error: --scheduler: expected a reachable "
                                        "Dask scheduler, found none at tcp://127.0.0.1:9")
    assert len(err.strip().splitlines()) == 1


def test_killed_half_way_then_resumed(scheduler, tmp_path):
    """A CLI run (its own LocalCluster, 1 worker, slowed by the test hook) is killed with
    its workers after some parts are written; re-running completes it, no duplicate."""
    out = tmp_path / "r.parquet"
    argv = ["batch", *map(str, SCENS), "--limit", "10", "--out", str(out), "--chunk-size", "2"]
    run = subprocess.Popen([sys.executable, "-m", "prfplan.cli.main", *argv, "--workers", "1"],
                           env=_env(**{DELAY_ENV: "0.4"}), stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 90
        while len(list(out.glob("part-*.parquet"))) < 3 and run.poll() is None \
                and time.monotonic() < deadline:
            time.sleep(0.05)
        os.killpg(run.pid, signal.SIGKILL)  # the driver and its cluster, mid-write or not
        run.wait(10)
    finally:
        _stop(run)
    first = _rows(out)
    assert 6 <= len(first) < 20 and len(set(first)) == len(first)
    assert main(argv + ["--scheduler", scheduler]) == 0
    rows = _rows(out)
    assert len(rows) == len(set(rows)) == 20
    assert set(first) <= set(rows)


def test_a_chunk_that_fails_every_retry_is_reported_and_planned_next_time(tmp_path,
                                                                          monkeypatch):
    """A task that raises outside any query (here: a bad test-hook value) is re-run
    ``retries`` times, then reported; nothing is stored for it, and the next run plans it.
    (An in-process cluster: the hook reads this process's environment.)"""
    from distributed import Client, LocalCluster

    queries = read_queries([SCENS[0]], limit=4)
    out = tmp_path / "r.parquet"
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        monkeypatch.setenv(DELAY_ENV, "not-a-number")
        run = run_batch(queries, str(out), PlanSettings(), client=client, chunk_size=2,
                        retries=1)
        assert (run.planned, len(run.failed)) == (0, 2)
        assert "ValueError" in run.failed[0] and "room-32-32-4.map" in run.failed[0]
        assert list(out.glob("part-*")) == []
        monkeypatch.delenv(DELAY_ENV)
        # workers that do not see the store (another machine): the driver writes the parts
        monkeypatch.setattr(ResultStore, "writable_by_worker", lambda self, identity: False)
        again = run_batch(queries, str(out), PlanSettings(), client=client, chunk_size=2)
    assert (again.planned, again.failed) == (4, ())
    assert sorted(_rows(out)) == sorted(q.key for q in queries)
    assert len(list(out.glob("part-*.parquet"))) == 2  # one thread: full chunks (2 + 2)
