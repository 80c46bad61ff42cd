"""The exact number of feasible multinomial paths (compiled multi-limb big-integer sweep)."""

from __future__ import annotations

import math

import numba
import numpy as np

from prfplan.engine.count import check_lattice
from prfplan.engine.multinomial.feasible import _bad3, check_blocked_diag
from prfplan.grid.lattice import Lattice


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _add_into(dst, src, used, nl):  # pragma: no cover - compiled
    """``dst += src`` on ``used`` uint32 limbs; returns the new ``used`` (-1: overflow)."""
    mask = np.uint64(0xFFFFFFFF)
    carry = np.uint64(0)
    for k in range(used):
        s = np.uint64(dst[k]) + np.uint64(src[k]) + carry
        dst[k] = np.uint32(s & mask)
        carry = s >> np.uint64(32)
    if carry != 0:
        if used == nl:
            return -1
        dst[used] = np.uint32(carry)
        used += 1
    return used


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _count_limbs(bad, start_bad, prev, cur):  # pragma: no cover - compiled
    """Exact path counts in base-2^32 limbs, two rolled rows ``(m+1, nl)``; the goal's
    count ends in ``prev[m]``.  Returns the limbs used (-1 on capacity overflow)."""
    n = bad.shape[0] - 1
    m = bad.shape[1] - 1
    nl = prev.shape[1]
    used = 1
    for j in range(n + 1):
        for i in range(m + 1):
            for k in range(used):
                cur[i, k] = 0
            if i == 0 and j == 0:
                cur[0, 0] = 0 if start_bad else 1
                continue
            # bad[.., mv] includes a fault at the target node, i.e. at (i, j)
            if j > 0 and not bad[j - 1, i, 0]:
                used = _add_into(cur[i], prev[i], used, nl)
            if used > 0 and i > 0 and not bad[j, i - 1, 1]:
                used = _add_into(cur[i], cur[i - 1], used, nl)
            if used > 0 and i > 0 and j > 0 and not bad[j - 1, i - 1, 2]:
                used = _add_into(cur[i], prev[i - 1], used, nl)
            if used < 0:
                return -1
        for i in range(m + 1):
            for k in range(used):
                prev[i, k] = cur[i, k]
    return used


def feasible_multinomial_count(lattice: Lattice, blocked_diag=None) -> int:
    """Exact number of feasible Up/Right/Diagonal paths of ``lattice`` (Python ``int``).

    Sweep ``N(i, j) = N(i, j-1) + N(i-1, j) + N(i-1, j-1)`` over open edges into free nodes
    in compiled multi-limb arithmetic (uint32 limbs sized by ``C(m+n, n) 2^min(m, n) >=
    D(m, n)``).  0 when the start or the goal is a fault node.
    """
    lat = check_lattice(lattice)
    diag = check_blocked_diag(lat, blocked_diag)
    m, n = lat.m, lat.n
    if lat.fault[0, 0] or lat.fault[n, m]:
        return 0
    bits = (math.lgamma(m + n + 1) - math.lgamma(m + 1) - math.lgamma(n + 1)) / math.log(2)
    limbs = int((bits + min(m, n)) // 32) + 2
    prev = np.zeros((m + 1, limbs), np.uint32)
    cur = np.zeros((m + 1, limbs), np.uint32)
    used = int(_count_limbs(_bad3(lat, diag), False, prev, cur))
    if used < 0:  # pragma: no cover - the capacity is a proven bound
        raise AssertionError("limb capacity exceeded")
    return int.from_bytes(prev[m, :used].astype("<u4").tobytes(), "little")
