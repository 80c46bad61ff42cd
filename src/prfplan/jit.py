"""Small problems skip numba's one-off start-up by running a kernel's Python body.

The first call of any compiled kernel in a process sets numba up (its typing and target
contexts: about half a second, even when the machine code comes from the cache), which is
far more than a small problem costs in plain Python: the paper's 4 x 3 grid has 35 paths.
:func:`kernel_for` returns the kernel's pure-Python body (``py_func``, the same source, so
the same results) for work below :data:`SMALL_WORK` elements until some call has needed
the compiled kernel, or until the Python bodies have run for as long as numba's set-up
takes (:data:`PYTHON_BODY_BUDGET`: a script or server making many small plans then pays the
set-up once instead of running slow bodies forever, at most twice the better choice's
cost); from then on numba is set up and the compiled kernel is always faster.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

__all__ = ["PYTHON_BODY_BUDGET", "SMALL_WORK", "kernel_for", "python_body_seconds",
           "use_compiled"]

#: Inner-loop iterations up to which the Python body of a kernel is used before numba
#: has been set up in the process.
SMALL_WORK = 4096
#: Seconds of Python-body time after which the compiled kernels are used (about numba's
#: set-up time on a warm cache).
PYTHON_BODY_BUDGET = 0.5

_compiled_in_use = False
_python_seconds = 0.0


def python_body_seconds() -> float:
    """Seconds this process has spent in kernels' Python bodies so far."""
    return _python_seconds


def _timed(body: Callable[..., Any]) -> Callable[..., Any]:
    def run(*args: Any) -> Any:
        global _python_seconds, _compiled_in_use
        t0 = time.perf_counter()
        try:
            return body(*args)
        finally:
            _python_seconds += time.perf_counter() - t0
            if _python_seconds > PYTHON_BODY_BUDGET:
                _compiled_in_use = True

    return run


def kernel_for(kernel: Any, work: int) -> Callable[..., Any]:
    """``kernel`` (a numba dispatcher), or its Python body (timed against
    :data:`PYTHON_BODY_BUDGET`) while numba is not yet set up in this process and ``work``
    (inner-loop iterations) is at most :data:`SMALL_WORK`."""
    global _compiled_in_use
    if not _compiled_in_use and work <= SMALL_WORK:
        return _timed(kernel.py_func)
    _compiled_in_use = True
    return kernel


def use_compiled() -> None:
    """From now on always hand out the compiled kernels (for warming them up)."""
    global _compiled_in_use
    _compiled_in_use = True
