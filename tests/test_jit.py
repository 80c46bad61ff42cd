"""prfplan.jit: Python bodies for small work until numba pays for itself."""

from __future__ import annotations

import numpy as np

from prfplan import jit
from prfplan.ranking.vertices import _vertex_kernel


def _count(kernel_or_body) -> int:
    moves = np.array([[0, 1, 1, 0, 1]], np.uint8)
    out = np.zeros(1, np.int64)
    kernel_or_body(moves, out)
    return int(out[0])


def test_small_work_runs_the_python_body_until_the_budget_is_spent(monkeypatch):
    monkeypatch.setattr(jit, "_compiled_in_use", False)
    monkeypatch.setattr(jit, "_python_seconds", 0.0)
    monkeypatch.setattr(jit, "PYTHON_BODY_BUDGET", 1e9)
    body = jit.kernel_for(_vertex_kernel, 5)
    assert body is not _vertex_kernel
    assert _count(body) == 3
    assert jit.python_body_seconds() > 0.0
    assert jit.kernel_for(_vertex_kernel, 5) is not _vertex_kernel  # budget left
    monkeypatch.setattr(jit, "PYTHON_BODY_BUDGET", 0.0)
    assert _count(jit.kernel_for(_vertex_kernel, 5)) == 3  # this call spends the budget
    compiled = jit.kernel_for(_vertex_kernel, 5)
    assert compiled is _vertex_kernel
    assert _count(compiled) == 3


def test_large_work_always_gets_the_compiled_kernel(monkeypatch):
    monkeypatch.setattr(jit, "_compiled_in_use", False)
    monkeypatch.setattr(jit, "_python_seconds", 0.0)
    assert jit.kernel_for(_vertex_kernel, jit.SMALL_WORK + 1) is _vertex_kernel
    assert jit.kernel_for(_vertex_kernel, 1) is _vertex_kernel  # numba is set up now
