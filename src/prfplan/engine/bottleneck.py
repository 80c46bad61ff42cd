"""Bottleneck DP: the largest value ``b`` such that a feasible monotone path keeps every
node's ``field`` value (e.g. clearance in metres) at least ``b``.

Used by the clearance-aware objective: restrict the lattice to nodes with
``field >= b*`` and rank what is left by the paper's vertex criterion.
"""

from __future__ import annotations

import numba
import numpy as np

from prfplan.errors import InputError
from prfplan.grid.lattice import Lattice


@numba.njit(cache=True)
def _bottleneck_kernel(field, fault, blocked_right, blocked_up):  # pragma: no cover - compiled
    rows, cols = field.shape
    best = np.full((rows, cols), -np.inf)
    for j in range(rows):
        for i in range(cols):
            if fault[j, i]:
                continue
            if i == 0 and j == 0:
                best[j, i] = field[j, i]
                continue
            reach = -np.inf
            if i > 0 and not blocked_right[j, i - 1] and best[j, i - 1] > reach:
                reach = best[j, i - 1]
            if j > 0 and not blocked_up[j - 1, i] and best[j - 1, i] > reach:
                reach = best[j - 1, i]
            best[j, i] = min(reach, field[j, i])
    return best[rows - 1, cols - 1]


def max_bottleneck(lattice: Lattice, field) -> float:
    """Max over feasible paths of the min of ``field[b, a]`` (local frame, shape (n+1, m+1))
    along the path; ``-inf`` when no feasible path exists."""
    values = np.ascontiguousarray(field, dtype=np.float64)
    if values.shape != (lattice.n + 1, lattice.m + 1):
        raise InputError(f"field: expected shape {(lattice.n + 1, lattice.m + 1)} (rows=y, "
                         f"cols=x), found {values.shape}")
    return float(_bottleneck_kernel(values, lattice.fault, lattice.blocked_right,
                                    lattice.blocked_up))
