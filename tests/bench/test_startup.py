"""The start-up benchmark runs end to end on tiny settings (no timing is asserted)."""

from __future__ import annotations

from prfplan.bench.startup import TARGET_RATIO, bench_startup


def test_bench_startup_reports_the_ratio_keys():
    result = bench_startup(repeats=1, cold=False)
    assert set(result) == {"scenario", "repeats", "plan_seconds", "imports_seconds", "ratio",
                           "target_ratio", "cold_seconds"}
    assert result["plan_seconds"] > 0 and result["imports_seconds"] > 0
    assert result["ratio"] == result["plan_seconds"] / result["imports_seconds"]
    assert result["target_ratio"] == TARGET_RATIO and result["cold_seconds"] is None
