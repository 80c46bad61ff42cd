"""The results store (whole parts, resume keys, settings), a chunk planned in-process,
the summary figures and the plot."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

pytest.importorskip("pyarrow")

import pyarrow.parquet as pq  # noqa: E402

from prfplan.batch import COLUMNS, PlanSettings, ResultStore, summarize, summary_csv  # noqa: E402
from prfplan.batch.queries import Query, read_queries  # noqa: E402
from prfplan.batch.store import part_name  # noqa: E402
from prfplan.batch.summary import format_summary, ratios  # noqa: E402
from prfplan.batch.worker import _MAPS, StoreRef, plan_chunk  # noqa: E402
from prfplan.errors import InputError  # noqa: E402
from prfplan.grid import exact_disc  # noqa: E402

MAP = "type octile\nheight 4\nwidth 6\nmap\n......\n.@@...\n......\n......\n"


def _row(source: str, index: int, **values) -> dict:
    row = dict.fromkeys(name for name, _ in COLUMNS)
    row.update({"map": "m.map", "map_path": "/maps/m.map", "source": source, "index": index,
                "sx": 0.0, "sy": 0.0, "gx": 1.0, "gy": 1.0, "status": "ok", "radius": 0.0})
    row.update(values)
    return row


def test_parts_are_whole_and_keys_resume(tmp_path):
    store = ResultStore(tmp_path / "r.parquet")
    store.open({"format": 1, "radius": None})
    assert store.done_keys() == set()
    store.write_part([_row("a.scen", 0), _row("a.scen", 1)])
    store.write_part([_row("b.csv", 0, status="error", error="InputError: x")])
    (store.path / ".part-123.parquet.abc.tmp").write_bytes(b"half a file")  # a killed write
    assert store.done_keys() == {("a.scen", 0), ("a.scen", 1), ("b.csv", 0)}
    table = pq.read_table(store.path)  # the directory is one dataset for pyarrow
    assert table.num_rows == 3 and table.column_names == [name for name, _ in COLUMNS]
    ResultStore(store.path).open({"format": 1, "radius": None})  # resume: same settings
    assert not list(store.path.glob(".part-*.tmp"))  # the leftover temp file is removed


def test_resume_with_other_settings_or_over_a_file_is_refused(tmp_path):
    store = ResultStore(tmp_path / "r.parquet")
    store.open({"format": 1, "radius": None, "objective": "vertices"})
    with pytest.raises(InputError, match=r"other values of objective, radius \(stored: "
                       r"objective='vertices', radius=None\)"):
        store.open({"format": 1, "radius": 0.2, "objective": "length"})
    (tmp_path / "file.parquet").write_bytes(b"x")
    with pytest.raises(InputError, match="expected a results directory"):
        ResultStore(tmp_path / "file.parquet").open({})
    with pytest.raises(InputError, match="existing directory"):
        ResultStore(tmp_path / "no" / "r.parquet").open({})


def test_a_chunk_loads_its_map_once_and_records_errors(tmp_path):
    (tmp_path / "tiny.map").write_text(MAP)
    (tmp_path / "q.csv").write_text("map,sx,sy,gx,gy\ntiny.map,0,0,5,3\ntiny.map,-4,0,5,3\n"
                                    "tiny.map,0,3,5,0\ntiny.map,1,2,5,3\n")
    queries = read_queries([tmp_path / "q.csv"])
    _MAPS.clear()
    first = plan_chunk(queries[:2], PlanSettings(exact_max_cells=100))
    second = plan_chunk(queries[2:], PlanSettings(exact_max_cells=100))
    assert (first.map_loads, second.map_loads) == (1, 0)  # cached in this process
    rows = first.rows + second.rows
    assert [r["status"] for r in rows] == ["ok", "error", "ok", "invalid_start"]
    assert rows[1]["error"].startswith("InputError: start: expected a point inside the grid")
    assert rows[3]["error"] is None  # a plan that fails is a status, not an error
    ok = rows[0]
    # the tiny map's optimum from (0, 0) to (5, 3) is a straight line: nothing blocks it
    assert ok["exact"] == pytest.approx(math.hypot(5, 3))
    assert ok["curve_length"] >= ok["exact"] - 1e-9
    assert ok["legs"] >= 1 and ok["plan_seconds"] > 0


def test_a_disc_optimum_refused_by_its_corner_limit_leaves_the_row_planned(tmp_path,
                                                                           monkeypatch):
    (tmp_path / "tiny.map").write_text(MAP)
    (tmp_path / "q.csv").write_text("map,sx,sy,gx,gy,radius\ntiny.map,0,0,5,3,0.3\n")
    queries = read_queries([tmp_path / "q.csv"])
    _MAPS.clear()
    row = plan_chunk(queries, PlanSettings(exact_max_cells=100)).rows[0]
    assert row["status"] == "ok" and math.hypot(5, 3) - 1e-9 <= row["exact"] <= 7.0
    assert row["curve_length"] >= row["exact"] - 1e-9
    monkeypatch.setattr(exact_disc, "MAX_CIRCLES", 1)  # the map has 4 convex corners
    _MAPS.clear()
    row = plan_chunk(queries, PlanSettings(exact_max_cells=100)).rows[0]
    assert row["status"] == "ok" and row["error"] is None and row["exact"] is None


def test_a_part_is_named_by_its_queries_so_a_chunk_written_twice_is_stored_once(tmp_path):
    assert part_name([("a.scen", 1), ("a.scen", 0)]) == part_name([("a.scen", 0),
                                                                   ("a.scen", 1)])
    assert part_name([("a.scen", 0)]) != part_name([("b.scen", 0)])
    store = ResultStore(tmp_path / "r.parquet")
    store.open({"format": 1})
    first = store.write_part([_row("a.scen", 0), _row("a.scen", 1)])
    again = store.write_part([_row("a.scen", 1, status="no_path"), _row("a.scen", 0)])
    assert first == again and store.parts() == [first]  # replaced, not added
    assert sorted(pq.read_table(store.path).column("status").to_pylist()) == ["no_path", "ok"]


def test_a_worker_writes_its_part_only_into_the_store_it_was_sent(tmp_path):
    """``plan_chunk`` with the store's path and identity writes the part and returns only
    a count; with another identity (another directory at the same path, on another
    machine) it writes nothing and returns the rows for the driver."""
    (tmp_path / "tiny.map").write_text(MAP)
    (tmp_path / "q.csv").write_text("map,sx,sy,gx,gy\ntiny.map,0,0,5,3\ntiny.map,0,3,5,0\n")
    queries = read_queries([tmp_path / "q.csv"])
    store = ResultStore(tmp_path / "r.parquet")
    store.open({"format": 1})
    identity = store.identity()
    assert len(identity) == 32
    ResultStore(store.path).open({"format": 1})
    assert store.identity() == identity  # kept when the store is opened again
    elsewhere = plan_chunk(queries, PlanSettings(), StoreRef(str(store.path), "0" * 32))
    assert (elsewhere.stored, len(elsewhere.rows), store.parts()) == (0, 2, [])
    written = plan_chunk(queries, PlanSettings(), StoreRef(str(store.path), identity))
    assert (written.stored, written.rows) == (2, [])
    assert [p.name for p in store.parts()] == [part_name(q.key for q in queries)]
    assert sorted(store.done_keys()) == sorted(q.key for q in queries)


def test_a_map_that_fails_to_load_is_every_rows_error(tmp_path):
    (tmp_path / "broken.map").write_text("type octile\nheight 4\nwidth six\nmap\n")
    query = Query(str(tmp_path / "broken.map"), "q.csv", 0, (0.0, 0.0), (1.0, 1.0))
    result = plan_chunk([query, Query(query.map, "q.csv", 1, (0.0, 0.0), (1.0, 0.0))],
                        PlanSettings())
    assert [r["status"] for r in result.rows] == ["error", "error"]
    assert "broken.map" in result.rows[0]["error"] and "\n" not in result.rows[0]["error"]


def test_ratios_and_summary():
    np.testing.assert_allclose(ratios(np.array([2.0, 1.0, np.nan, 0.0, 3.0]),
                                      np.array([1.0, 0.0, 1.0, 0.0, np.nan])), [2.0, 1.0])
    lengths = [1.0, 1.1, 1.2, 1.3, None]
    table = {name: [] for name, _ in COLUMNS}
    for k, length in enumerate(lengths):
        row = _row("a.scen", k, curve_length=length, optimal=1.0, exact=None if k else 0.5,
                   plan_seconds=0.01 * (k + 1), status="ok" if length else "error")
        for name in table:
            table[name].append(row[name])
    table["map_path"][-1], table["map"][-1] = "/maps/n.map", "n.map"
    (m, n, everything) = summarize(table)
    assert (m.map, m.queries, m.ok, m.errors, m.success_rate) == ("m.map", 4, 4, 0, 1.0)
    assert m.optimal_ratio_median == pytest.approx(1.15)
    assert m.optimal_ratio_p90 == pytest.approx(np.quantile([1.0, 1.1, 1.2, 1.3], 0.9))
    assert m.exact_ratio_median == pytest.approx(2.0)
    assert m.plan_seconds_median == pytest.approx(0.025)
    assert (n.queries, n.ok, n.errors, n.success_rate, n.optimal_ratio_median) == \
        (1, 0, 1, 0.0, None)
    assert (everything.map, everything.queries, everything.ok) == ("(all)", 5, 4)
    text = format_summary([m, n, everything])
    assert text.splitlines()[1].split()[:5] == ["m.map", "4", "4", "0", "100.0%"]
    csv_lines = summary_csv([m, n]).splitlines()
    assert csv_lines[0].startswith("map,queries,ok,errors,success_rate,optimal_ratio_median")
    assert csv_lines[2].startswith("n.map,1,0,1,0.0,,")


def test_distribution_figure_has_a_panel_per_measure():
    from prfplan.batch.plot import distribution_figure

    table = {name: [] for name, _ in COLUMNS}
    for k in range(6):
        row = _row("a.scen", k, curve_length=1.0 + 0.1 * k, optimal=1.0, plan_seconds=0.01)
        for name in table:
            table[name].append(row[name])
    fig = distribution_figure(table)
    assert [ax.get_title() for ax in fig.axes] == ["curve length / .scen optimum", "plan time"]
    table["exact"] = [0.9] * 6
    assert len(distribution_figure(table).axes) == 3


def test_bench_batch_report_and_bad_maps_folder(tmp_path):
    from prfplan.bench.batch import _scen_files, format_batch_bench

    with pytest.raises(InputError, match=r"--maps: expected a folder with MovingAI \.scen "
                       r"files"):
        _scen_files(tmp_path)
    figures = {"queries": 300, "files": ["a.scen", "b.scen"], "repeats": 3, "cpus": 2,
               "load_average_before": [0.5, 0, 0], "load_average_after": [1.5, 0, 0],
               "workers": {"1": {"queries_per_second": 100.0},
                           "2": {"queries_per_second": 180.0}}, "ratio": 1.8}
    text = format_batch_bench(figures)
    assert "1 worker(s):    100.0 queries/s" in text
    assert "ratio 2 / 1 workers: 1.80x" in text and "load average before 0.50" in text
    shares = {"workers": 0.9, "driver": 0.05, "idle_cluster": 0.01, "other_processes": 0.5,
              "steal": 0.02, "idle": 0.5}
    figures["workers"]["1"].update(shares, startup_seconds=5.0)
    figures["workers"]["2"].update(shares, workers=1.8, startup_seconds=7.0)
    figures.update(ratios=[1.7, 1.9, 1.8], ratio_of_medians=1.75)
    text = format_batch_bench(figures)
    assert "median of the per-repeat ratios 1.70 1.90 1.80; ratio of the medians 1.75x" in text
    assert [line.split()[-3:] for line in text.splitlines()
            if line.strip().startswith(("workers", "other processes", "host steal"))] == [
        ["0.90", "/", "1.80"], ["0.50", "/", "0.50"], ["0.02", "/", "0.02"]]
    assert "untimed start (cluster, warm-up, one run): 5.0 s / 7.0 s" in text
    assert "NOTE: other processes and host steal took 0.52 / 0.52 cores" in text
    for n in "12":
        figures["workers"][n].update(other_processes=0.03, steal=0.01)
    assert "NOTE" not in format_batch_bench(figures)


def test_proc_stat_seconds():
    from prfplan.bench.batch import proc_stat_seconds

    tick = os.sysconf("SC_CLK_TCK")
    stat = proc_stat_seconds(f"cpu  {3 * tick} {tick} {tick} {5 * tick} {tick} 0 {tick} "
                             f"{2 * tick} 0 0")
    assert stat == {"busy": 6.0, "idle": 6.0, "steal": 2.0}
    assert proc_stat_seconds("intr 1 2 3") is None
