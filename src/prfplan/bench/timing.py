"""The one timing helper of the benchmarks: run a callable a few times, keep the median."""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, TypeVar

T = TypeVar("T")


@dataclass(frozen=True)
class Timing(Generic[T]):
    """Wall times of ``runs`` calls: ``median_s``, ``min_s`` and the first call's
    ``first_s`` (s: what a query asked once costs, before any per-map state it leaves
    behind helps the repeats); ``result`` of the last."""

    result: T
    median_s: float
    min_s: float
    runs: int
    first_s: float


def time_runs(fn: Callable[[], T], repeats: int, time_cap_s: float = math.inf) -> Timing[T]:
    """Call ``fn`` ``repeats`` times (at least once; stop early once the calls have used
    ``time_cap_s`` seconds) and return the median and minimum wall time (``perf_counter``)."""
    times: list[float] = []
    spent = 0.0
    result = fn_result = None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        fn_result = fn()
        dt = time.perf_counter() - t0
        times.append(dt)
        spent += dt
        if spent >= time_cap_s:
            break
    result = fn_result
    return Timing(result, statistics.median(times), min(times), len(times),  # type: ignore[arg-type]
                  times[0])
