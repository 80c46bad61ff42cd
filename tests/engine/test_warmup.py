"""Kernel warm-up: compiles or loads every engine kernel; the cold-cache probe compiles nothing."""

from __future__ import annotations

import os

from prfplan.engine import kernel_cache_is_cold, warm_up
from prfplan.engine.warmup import KERNELS, _index_path


def test_warm_up_leaves_every_engine_kernel_cached():
    seconds = warm_up()
    assert seconds >= 0.0
    assert all(k.signatures for k in KERNELS)
    assert all(os.path.exists(_index_path(k)) for k in KERNELS)
    assert kernel_cache_is_cold() is False
