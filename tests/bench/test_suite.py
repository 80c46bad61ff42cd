"""Smoke test of the benchmark suite: a 20x20 random case and one MovingAI .scen row.

Peers whose packages are not installed are skipped (the suite records them as skipped);
no timing is asserted.
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from prfplan.bench.peers import PEERS, available_peers
from prfplan.bench.suite import (
    RECORD_KEYS,
    SUMMARY_KEYS,
    format_summary,
    movingai_cases,
    random_case,
    random_occupancy,
    recheck,
    run_suite,
)
from prfplan.errors import InputError
from prfplan.grid import exact_disc
from prfplan.grid.exact import ExactReference

FAST = ["prfplan", "prfplan-smooth", "prfplan-optimal", "prfplan-dp", "pyastar2d", "astar-los",
        "pathfinding"]
CURVES = ("prfplan", "prfplan-smooth", "prfplan-optimal")

# 6 x 5 map (top row first).  The scen row goes from (x=0, y=4) (bottom-left) to
# (x=5, y=0) (top-right); octile optimum = 4 diagonals + 1 straight move (the blocked
# cells leave an optimal route free).
MAP = """type octile
height 5
width 6
map
@@....
......
......
...@..
......
"""
SCEN = f"version 1\n0\ttiny.map\t6\t5\t0\t4\t5\t0\t{4 * math.sqrt(2) + 1:.8f}\n"


@pytest.fixture()
def tiny_maps(tmp_path):
    root = tmp_path / "maps"
    (root / "movingai").mkdir(parents=True)
    (root / "movingai" / "tiny.map").write_text(MAP)
    (root / "movingai" / "tiny-even-1.scen").write_text(SCEN)
    return root


def test_random_occupancy_is_seeded_with_free_corners_and_monotone_path():
    from prfplan.engine import dp
    from prfplan.grid.frames import frame_for
    from prfplan.grid.lattice import Grid

    a = random_occupancy(20, 0.3, seed=3)
    b = random_occupancy(20, 0.3, seed=3)
    assert a.shape == (20, 20) and np.array_equal(a, b)
    assert not a[0, 0] and not a[-1, -1]
    lat = frame_for((0, 0), (19, 19)).lattice(Grid.from_occupancy(a))
    assert dp.max_vertices(lat) is not None


def test_recheck_flags_a_segment_through_a_blocked_square():
    occ = np.zeros((5, 5), bool)
    occ[2, 2] = True
    hit = recheck(occ, np.array([[0.0, 2.0], [4.0, 2.0]]))
    assert hit["collision_free"] is False
    ok = recheck(occ, np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0]]))
    assert ok["collision_free"] is True
    assert ok["min_distance"] == pytest.approx(1.5)  # square (2,2) spans [1.5, 2.5]^2


def test_suite_smoke(tmp_path, tiny_maps):
    planners = available_peers(FAST)
    assert "prfplan" in planners and "prfplan-dp" in planners
    cases = [random_case(20, 0.2, seed=1)] + movingai_cases(tiny_maps, scen_sample=1)
    assert len(cases) == 2 and cases[1].queries[0]["start"] == (0, 0)
    assert cases[1].queries[0]["goal"] == (5, 4)  # y flipped: row 0 is the lowest row
    calls = []
    doc = run_suite(cases=cases, repeats=2, out_dir=tmp_path / "out", planners=FAST,
                    progress=lambda done, total, label: calls.append((done, total, label)))
    out = tmp_path / "out"
    for name in ("results.json", "results.csv", "results.png"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0
    assert calls and calls[-1][0] == calls[-1][1]  # progress reached the total

    loaded = json.loads((out / "results.json").read_text())
    assert loaded["record_keys"] == list(RECORD_KEYS)
    records = loaded["records"]
    assert {r["case"] for r in records} == {"random-20-20", "movingai-tiny"}
    for r in records:
        assert set(r) == set(RECORD_KEYS)
        if r["status"] == "skipped":
            assert r["planner"] not in planners  # only missing peers are skipped here
            continue
        assert r["planner"] in planners
        assert r["repeats"] >= 1 and 0 < r["time_median_s"] < 60
        assert r["time_min_s"] <= r["time_median_s"]
        assert r["connected"] is True and r["monotone_exists"] is True
        assert r["status"] == "ok" and r["success"] is True, r
        assert r["collision_free"] is True and r["endpoints_ok"] is True
        assert r["path_length"] >= math.dist(r["start"], r["goal"]) - 1e-9
        assert r["optimal_length"] > 0 and r["length_ratio"] > 0.7
        assert isinstance(r["exact_length"], float) and r["exact_note"] is None
        assert 0 < r["exact_length"] <= r["optimal_length"] + 1e-9
        assert r["length_ratio_exact"] == pytest.approx(
            (r["curve_length"] if r["planner"].startswith("prfplan") and r["curve_length"]
             else r["path_length"]) / r["exact_length"])
        assert r["length_ratio_exact"] >= 1 - 1e-9
        if r["planner"] in CURVES:
            assert r["curve_length"] > 0 and r["max_curvature"] >= 0
            assert r["plan_seconds"] > 0 and r["search_seconds"] >= 0
            assert r["length_ratio"] <= 1.5
            assert isinstance(r["corners"], int) and r["corners"] >= 0
            assert isinstance(r["max_curvature_cells"], float) and r["max_curvature_cells"] >= 0
            assert isinstance(r["shorter_than_astar_los"], bool)
        else:
            assert r["corners"] is None and r["shorter_than_astar_los"] is None
    scen = [r for r in records if r["case"] == "movingai-tiny" and r["status"] == "ok"]
    assert scen and all(r["scen_line"] == 2 for r in scen)
    assert all(r["reference_length"] == pytest.approx(r["optimal_length"], abs=1e-6)
               for r in scen)

    summary = loaded["summary"]
    assert summary and all(set(SUMMARY_KEYS) <= set(s) for s in summary)
    dp_row = next(s for s in summary
                  if s["case"] == "random-20-20" and s["planner"] == "prfplan-dp")
    assert dp_row["success_rate"] == 1.0
    if "pyastar2d" in planners:
        assert dp_row["speedup_vs_pyastar2d"] > 0
    for row in summary:
        if row["planner"] in CURVES and row["solved"]:
            assert row["exact_ratio_median"] <= row["exact_ratio_p90"] <= row["exact_ratio_worst"]
            assert 0 <= row["shorter_than_astar_los_share"] <= 1
            assert row["max_curvature_cells_median"] <= row["max_curvature_cells_p90"]
            assert isinstance(row["corners_total"], int)
    overall = {row["planner"]: row for row in loaded["overall"]}
    assert set(overall) == set(FAST) and overall["astar-los"]["exact_ratio_worst"] >= 1 - 1e-9
    table = format_summary(summary, loaded["overall"], hide=loaded["meta"]["missing"])
    assert "len/exact med" in table and "len/octile med" in table and "<astar-los %" in table
    assert all(f" {p} " in table for p in planners)

    with open(out / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows and list(rows[0]) == list(RECORD_KEYS) and len(rows) == len(records)
    assert doc["meta"]["versions"]["prfplan"] == PEERS["prfplan"].version


def test_exact_reference_skipped_on_large_grids():
    from prfplan.bench.suite import Case
    from prfplan.bench.suite.run import EXACT_MAX_CELLS, _queries
    from prfplan.grid.lattice import Grid

    side = int(EXACT_MAX_CELLS ** 0.5) + 2
    occ = np.zeros((side, side), bool)
    case = Case("big", "random", occ, [{"start": (0, 0), "goal": (3, 2)}])
    (q,) = _queries(case, Grid.from_occupancy(occ), occ)
    assert q["exact_length"] is None and q["exact_note"].startswith("skipped")
    small = Case("small", "random", occ[:8, :8], [{"start": (0, 0), "goal": (3, 2)}])
    (q,) = _queries(small, Grid.from_occupancy(occ[:8, :8]), occ[:8, :8])
    assert q["exact_length"] == pytest.approx(math.hypot(3, 2)) and q["exact_note"] is None


def test_random_cases_connectivity_and_any_sizes():
    from prfplan.bench.suite.cases import default_cases

    def random_only(**options):
        return [c for c in default_cases((20,), (0.2,), any_sizes=(30,), scen_sample=1,
                                         **options) if c.kind == "random"]

    four, eight = random_only(), random_only(random_diagonal=True)
    assert [c.name for c in four] == ["random-20-20", "random-30-20-any"] == \
        [c.name for c in eight]
    assert [c.diagonal for c in four] == [False, False]
    assert [c.diagonal for c in eight] == [True, True]


@pytest.mark.parametrize("argv, fragment", [
    (["--sizes", "99999"], "--sizes: expected sizes in [2, 5000]"),
    (["--any-sizes", "1"], "--any-sizes: expected sizes in [2, 5000]"),
    (["--densities", "1.5"], "--densities: expected densities in [0, 1)"),
])
def test_suite_sizes_and_densities_are_checked(argv, fragment, capsys):
    from prfplan.cli.main import main

    assert main(["bench", "suite", *argv]) == 2
    assert fragment in capsys.readouterr().err


def test_suite_with_a_disc_robot_compares_with_the_disc_optimum(tmp_path, tiny_maps):
    cases = [random_case(12, 0.2, seed=3)] + movingai_cases(tiny_maps, scen_sample=1)
    doc = run_suite(cases=cases, repeats=1, out_dir=tmp_path / "out", plot=False,
                    planners=["prfplan", "prfplan-optimal", "astar-los"], radius=0.3,
                    show_progress=False)
    assert doc["meta"]["robot_radius_cells"] == 0.3
    by = {}
    for r in doc["records"]:
        by.setdefault(r["planner"], []).append(r)
    assert all(r["status"] == "skipped" and "point planner" in r["error"]
               for r in by["astar-los"])
    for name in ("prfplan", "prfplan-optimal"):
        for r in by[name]:
            assert r["success"] and r["collision_free"]
            assert r["recheck_min_distance"] is None or r["recheck_min_distance"] >= 0.3 - 1e-6
            # the disc's optimum: longer than the point's, never longer than the curve
            point = ExactReference(cases[0].occupied if r["case"] == cases[0].name
                                   else cases[1].occupied).path(r["start"], r["goal"]).length
            assert r["exact_length"] >= point - 1e-9
            assert r["length_ratio_exact"] >= 1 - 1e-9
            assert r["shorter_than_astar_los"] is None  # a point path is no fair comparison


def test_suite_radius_is_checked(tmp_path):
    with pytest.raises(InputError, match="radius"):
        run_suite(cases=[random_case(8, 0.1)], out_dir=tmp_path, radius=-1.0, plot=False,
                  show_progress=False)


def test_suite_skips_the_disc_optimum_of_a_map_of_too_many_corners(tmp_path, monkeypatch):
    """A map whose convex corners exceed the disc reference's limit keeps planning: its
    exact column is empty with a note naming the limit (no abort)."""
    monkeypatch.setattr(exact_disc, "MAX_CIRCLES", 3)
    case = random_case(12, 0.2, seed=3)
    doc = run_suite(cases=[case], repeats=1, out_dir=tmp_path / "out", plot=False,
                    planners=["prfplan"], radius=0.3, show_progress=False)
    records = doc["records"]
    assert records and all(r["exact_length"] is None for r in records)
    assert all("skipped" in r["exact_note"] and "at most 3 convex corners" in r["exact_note"]
               for r in records)
    assert any(r["success"] for r in records)
