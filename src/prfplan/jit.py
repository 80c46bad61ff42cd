"""Small problems skip numba's one-off start-up by running a kernel's Python body.

The first call of any compiled kernel in a process sets numba up (its typing and target
contexts: about half a second, even when the machine code comes from the cache), which is
far more than a small problem costs in plain Python: the paper's 4 x 3 grid has 35 paths.
:func:`kernel_for` returns the kernel's pure-Python body (``py_func``, the same source, so
the same results) for work below :data:`SMALL_WORK` elements until some call has needed
the compiled kernel; from then on numba is set up and the compiled kernel is always faster.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["SMALL_WORK", "kernel_for", "use_compiled"]

#: Inner-loop iterations up to which the Python body of a kernel is used before numba
#: has been set up in the process.
SMALL_WORK = 4096

_compiled_in_use = False


def kernel_for(kernel: Any, work: int) -> Callable[..., Any]:
    """``kernel`` (a numba dispatcher), or its Python body while numba is not yet set up
    in this process and ``work`` (inner-loop iterations) is at most :data:`SMALL_WORK`."""
    global _compiled_in_use
    if not _compiled_in_use and work <= SMALL_WORK:
        return kernel.py_func
    _compiled_in_use = True
    return kernel


def use_compiled() -> None:
    """From now on always hand out the compiled kernels (for warming them up)."""
    global _compiled_in_use
    _compiled_in_use = True
