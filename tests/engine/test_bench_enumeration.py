import pytest

from prfplan.bench.enumeration import bench_enumeration
from prfplan.errors import InputError


def test_bench_returns_figures():
    r = bench_enumeration(m=6, n=5, repeats=1, paths=400, naive_paths=100)
    assert r["total_paths"] == 462 and r["paths"] == 400 and r["naive_paths"] == 100
    for key in ("paths_per_second", "full_paths_per_second", "naive_paths_per_second",
                "speedup", "full_speedup", "seconds", "full_seconds"):
        assert r[key] > 0


def test_bench_validates():
    with pytest.raises(InputError, match="repeats"):
        bench_enumeration(m=3, n=3, repeats=0)
