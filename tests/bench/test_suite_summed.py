"""The suite's summed time ratio against pyastar2d (the small-map speed target)."""

from __future__ import annotations

import pytest

from prfplan.bench.suite.report import _quality, format_summary


def test_summed_ratio_divides_the_summed_times_of_the_same_queries():
    solved = [{"case": "m", "query": q, "time_median_s": t, "time_first_s": 2 * t,
               "query_setup_s": 0.0}
              for q, t in enumerate((0.004, 0.001, 0.010))]
    # (median, first run); query 2: no A* time
    astar = {("m", 0): (0.001, 0.001), ("m", 1): (0.001, 0.003), ("m", 2): (None, None)}
    quality = _quality(solved, astar)
    assert quality["time_vs_pyastar2d_summed"] == pytest.approx(0.005 / 0.002)
    assert quality["time_vs_pyastar2d_first_summed"] == pytest.approx(0.010 / 0.004)
    assert quality["time_vs_pyastar2d_median"] == pytest.approx(2.5)  # median of 4 and 1
    row = {"case": "all", "planner": "prfplan", "solved": 3, "queries": 3, **quality}
    table = format_summary([], [row])
    assert "sum t/pyastar2d" in table.splitlines()[0] and "2.5" in table.splitlines()[2]
    assert "sum 1st/pyastar2d" in table.splitlines()[0]


def test_the_first_run_of_each_query_is_timed_apart():
    from prfplan.bench.timing import time_runs

    calls = iter([0.02, 0.0, 0.0, 0.0, 0.0])

    def work():
        import time

        time.sleep(next(calls))
        return 7

    timing = time_runs(work, 5)
    assert timing.result == 7 and timing.runs == 5
    assert timing.first_s >= 0.02 > timing.median_s


def test_summed_ratio_is_none_without_a_common_query():
    assert _quality([], {})["time_vs_pyastar2d_summed"] is None
