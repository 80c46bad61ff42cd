"""Compiled (numba, nopython, ``cache=True``) loops behind :mod:`prfplan.engine.dp`.

Array conventions are the lattice's: node arrays ``[row=j, col=i]``; ``br`` is
``blocked_right`` (``(n+1, m)``), ``bu`` is ``blocked_up`` (``(n, m+1)``).  Moves:
``0`` = Up (``j+1``), ``1`` = Right (``i+1``).

Turn tables ``T`` have shape ``(n+1, m+1, 2)``: ``T[j, i, d]`` is the best (max or min)
number of direction changes still to come on a feasible path from node ``(i, j)`` to the
goal ``(m, n)``, given that the path *arrived* at ``(i, j)`` by move ``d``; ``-1`` when no
feasible completion exists (in particular at fault nodes).
"""

from __future__ import annotations

import numpy as np
from numba import njit

# --------------------------------------------------------------------------- turn tables


@njit(cache=True, nogil=True)
def _step(above0, upb, right, rightb, faultb):
    """One interior node of the max table: ``(arrived by Up, arrived by Right)`` from the
    Up neighbour's arrived-by-Up value ``above0``, the Right neighbour's arrived-by-Right
    value ``right`` and the node's flags (0/1: Up edge blocked, Right edge blocked,
    fault).

    With ``U`` (``R``) the value after an Up (a Right) move, ``-1`` when that move is
    blocked, and ``M = max(U, R)``: arriving by Up the best is ``max(U, R + 1) = M +
    (R >= U)``, by Right ``max(R, U + 1) = M + (U >= R)`` (a ``-1`` operand never wins
    unless both are, and then ``M < 0`` marks the node infeasible: all-ones masks, no
    branches, which random faults would mispredict)."""
    U = np.int64(above0) | -np.int64(upb)
    R = right | -np.int64(rightb)
    M = U if U > R else R
    bad = (M >> 63) | -np.int64(faultb)
    return (M + np.int64(R >= U)) | bad, (M + np.int64(U >= R)) | bad


@njit(cache=True, nogil=True)
def _right_column(fault, bu, out, j, m):
    """Node ``(m, j)`` of the max table (``j < n``): only Up moves remain."""
    up = -1 if bu[j, m] else np.int32(out[j + 1, m, 0])
    u1 = up + (up >= 0)
    fl = fault[j, m]
    out[j, m, 0] = -1 if fl else up
    out[j, m, 1] = -1 if fl else u1


@njit(cache=True, nogil=True)
def _one_row(above, row, faults, rights, ups, m):
    """Row ``j`` of the max table left of the right column, from row ``j + 1``
    (``above``, ``row``: the rows flattened, ``(i, d)`` at ``2 i + d``; flags of row j)."""
    right = np.int64(row[2 * m + 1])
    for i in range(m - 1, -1, -1):
        a0, a1 = _step(above[2 * i], ups[i], right, rights[i], faults[i])
        row[2 * i] = a0
        row[2 * i + 1] = a1
        right = a1


@njit(cache=True, nogil=True)
def _two_rows(above, row, fa, ra, ua, below, fb, rb, ub, m):
    """Rows ``j`` (``row``) and ``j - 1`` (``below``) in one sweep: the lower row's node
    takes its Up neighbour's value straight from the upper row's step, and the two chains
    of Right neighbours overlap (see :func:`_one_row`)."""
    right = np.int64(row[2 * m + 1])
    right_b = np.int64(below[2 * m + 1])
    for i in range(m - 1, -1, -1):
        a0, a1 = _step(above[2 * i], ua[i], right, ra[i], fa[i])
        row[2 * i] = a0
        row[2 * i + 1] = a1
        right = a1
        b0, b1 = _step(a0, ub[i], right_b, rb[i], fb[i])
        below[2 * i] = b0
        below[2 * i + 1] = b1
        right_b = b1


@njit(cache=True, nogil=True)
def max_turn_table(fault, br, bu, out):
    """Fill ``out`` (C-contiguous ``(n+1, m+1, 2)`` int16/int32) with max remaining turns;
    backward sweep, two rows at a time.

    Branch-free interior (:func:`_step`); the top row and the right column are swept
    apart so the interior needs no boundary tests, and the Right neighbour's value is
    carried in a register.
    """
    n = fault.shape[0] - 1
    m = fault.shape[1] - 1
    out[n, m, 0] = -1 if fault[n, m] else 0
    out[n, m, 1] = out[n, m, 0]
    # top row j = n: only Right moves remain
    for i in range(m - 1, -1, -1):
        right = -1 if br[n, i] else np.int32(out[n, i + 1, 1])
        r1 = right + (right >= 0)
        fl = fault[n, i]
        out[n, i, 0] = -1 if fl else r1
        out[n, i, 1] = -1 if fl else right
    f8 = fault.view(np.uint8)
    br8 = br.view(np.uint8)
    bu8 = bu.view(np.uint8)
    j = n - 1
    while j >= 1:
        _right_column(fault, bu, out, j, m)
        _right_column(fault, bu, out, j - 1, m)
        _two_rows(out[j + 1].reshape(-1), out[j].reshape(-1), f8[j], br8[j], bu8[j],
                  out[j - 1].reshape(-1), f8[j - 1], br8[j - 1], bu8[j - 1], m)
        j -= 2
    if j == 0:
        _right_column(fault, bu, out, 0, m)
        _one_row(out[1].reshape(-1), out[0].reshape(-1), f8[0], br8[0], bu8[0], m)


@njit(cache=True, nogil=True)
def min_turn_table(fault, br, bu, out):
    """Like :func:`max_turn_table` with the fewest remaining turns (``-1`` = infeasible)."""
    n = fault.shape[0] - 1
    m = fault.shape[1] - 1
    big = 1 << 30  # infeasible, inside the loop
    out[n, m, 0] = -1 if fault[n, m] else 0
    out[n, m, 1] = out[n, m, 0]
    for j in range(n, -1, -1):
        for i in range(m, -1, -1):
            if j == n and i == m:
                continue
            up = big
            if j < n and not bu[j, i]:
                v = np.int32(out[j + 1, i, 0])
                up = v if v >= 0 else big
            right = big
            if i < m and not br[j, i]:
                v = np.int32(out[j, i + 1, 1])
                right = v if v >= 0 else big
            a0 = min(up, right + 1)
            a1 = min(right, up + 1)
            fl = fault[j, i]
            out[j, i, 0] = -1 if (fl or a0 >= big) else a0
            out[j, i, 1] = -1 if (fl or a1 >= big) else a1


@njit(cache=True, nogil=True)
def start_value(fault, br, bu, T, maximize):
    """Best total turns of a path from the start (no previous move), ``-1`` if none."""
    n = fault.shape[0] - 1
    m = fault.shape[1] - 1
    if fault[0, 0]:
        return -1
    if m == 0 and n == 0:
        return 0
    up = -1
    if n > 0 and not bu[0, 0]:
        up = T[1, 0, 0]
    right = -1
    if m > 0 and not br[0, 0]:
        right = T[0, 1, 1]
    if up < 0:
        return right
    if right < 0:
        return up
    if maximize:
        return up if up >= right else right
    return up if up <= right else right


# --------------------------------------------------------------------------- paths


@njit(cache=True, nogil=True)
def _walk_prefix(moves, q):
    """``(i, j, turns, d)`` after the prefix ``moves[:q]``: its end node, its turns and its
    last move (``-1`` for ``q == 0``)."""
    i = 0
    j = 0
    turns = 0
    for t in range(q):
        if t > 0 and moves[t] != moves[t - 1]:
            turns += 1
        if moves[t] == 0:
            j += 1
        else:
            i += 1
    d = -1
    if q > 0:
        d = moves[q - 1]
    return i, j, turns, d


@njit(cache=True, nogil=True)
def _greedy_up(bu, T, i, j, d, cur):
    """The greedy completion's choice at node ``(i, j)`` after move ``d`` with remaining
    value ``cur``: True when Up attains it (else Right does: the table guarantees it)."""
    n = T.shape[0] - 1
    if j < n and not bu[j, i]:
        v = T[j + 1, i, 0]
        if v >= 0 and v + (1 if d == 1 else 0) == cur:
            return True
    return False


@njit(cache=True, nogil=True)
def _greedy_step(T, i, j, turns, d, up):
    """``(i, j, cur, turns, d)`` after the greedy move (Up when ``up``) from ``(i, j)``."""
    if up:
        return i, j + 1, T[j + 1, i, 0], turns + (1 if d == 1 else 0), 0
    return i + 1, j, T[j, i + 1, 1], turns + (1 if d == 0 else 0), 1


@njit(cache=True, nogil=True)
def complete_path(fault, br, bu, T, moves, q, target):
    """Fill ``moves[q:]`` greedily (Up first when it attains the table value).

    ``moves[:q]`` is a given feasible prefix whose remaining-turn value is ``target``
    (for ``q == 0``: the start value).  The greedy choice keeps the table value, so the
    completion is optimal and, preferring ``0``, lexicographically smallest.
    Returns the number of turns of the whole path.
    """
    L = fault.shape[0] + fault.shape[1] - 2  # m + n
    i, j, turns, d = _walk_prefix(moves, q)
    cur = target
    for t in range(q, L):
        up = _greedy_up(bu, T, i, j, d, cur)
        moves[t] = 0 if up else 1
        i, j, cur, turns, d = _greedy_step(T, i, j, turns, d, up)
    return turns


@njit(cache=True, nogil=True)
def _flip_value(br, bu, T, moves, t, i, j, turns):
    """Best total turns of a path with prefix ``moves[:t]`` (ending at node ``(i, j)`` after
    ``turns`` turns) and move ``t`` flipped; -1 if that cylinder holds no feasible path."""
    n = T.shape[0] - 1
    m = T.shape[1] - 1
    f = 1 - moves[t]
    r = -1
    if f == 0:
        if j < n and not bu[j, i]:
            r = T[j + 1, i, 0]
    elif i < m and not br[j, i]:
        r = T[j, i + 1, 1]
    if r < 0:
        return -1
    add = 1 if (t > 0 and f != moves[t - 1]) else 0
    return turns + add + r


@njit(cache=True, nogil=True)
def _complete_with_children(fault, br, bu, T, moves, q, target, val):
    """:func:`complete_path` of ``moves[q:]`` and, in the same walk, ``val[t]`` (``q <= t
    < L``): the value of the child flipping move ``t`` (``-1``: none).  Returns ``(turns
    of the whole path, largest child value or -1)``.

    One walk instead of a completion and then a second pass: each step reads the table
    near the path once, while its rows are still in cache."""
    L = fault.shape[0] + fault.shape[1] - 2  # m + n
    i, j, turns, d = _walk_prefix(moves, q)
    cur = target
    vmax = -1
    for t in range(q, L):
        up = _greedy_up(bu, T, i, j, d, cur)  # the greedy move of complete_path
        moves[t] = 0 if up else 1
        v = _flip_value(br, bu, T, moves, t, i, j, turns)
        val[t] = v
        if v > vmax:
            vmax = v
        i, j, cur, turns, d = _greedy_step(T, i, j, turns, d, up)
    return turns, vmax


@njit(cache=True, nogil=True)
def _lexicographic_children(moves, val, q, order):
    """Children ``t`` in lexicographic order of their cylinders into ``order``: Right->Up
    flips by increasing t, then Up->Right flips by decreasing t.  Returns their number."""
    L = val.shape[0]
    k = 0
    for t in range(q, L):
        if moves[t] == 1 and val[t] >= 0:
            order[k] = t
            k += 1
    for t in range(L - 1, q - 1, -1):
        if moves[t] == 0 and val[t] >= 0:
            order[k] = t
            k += 1
    return k


@njit(cache=True, nogil=True)
def _sort_children(val, order, k, vmax, child_t, child_v):
    """Stable counting sort of ``order[:k]`` by value descending into ``child_t/child_v``."""
    counts = np.zeros(vmax + 2, np.int64)
    for a in range(k):
        counts[vmax - val[order[a]] + 1] += 1
    for b in range(1, vmax + 2):
        counts[b] += counts[b - 1]
    for a in range(k):
        t = order[a]
        slot = vmax - val[t]
        pos = counts[slot]
        counts[slot] += 1
        child_t[pos] = t
        child_v[pos] = val[t]


@njit(cache=True, nogil=True)
def expand(fault, br, bu, T, moves, q, target, child_t, child_v):
    """Complete ``moves`` (see :func:`complete_path`) and list its Lawler children.

    The children of the completed path ``p`` inside the cylinder of prefix ``p[:q]`` are
    the cylinders ``p[:t] + flip(p[t])`` for ``t >= q`` that hold a feasible path; their
    best total turns are exact from ``T``.  They are written to ``child_t`` / ``child_v``
    sorted by (turns descending, lexicographic order of the cylinders) -- within one
    parent, the cylinder at ``t`` flipping a Right to Up precedes every later cylinder,
    one flipping an Up to Right follows every later one -- by a stable counting sort,
    so the whole call is O(L).  Returns ``(turns of p, number of children)``.
    """
    L = fault.shape[0] + fault.shape[1] - 2  # m + n
    val = np.full(L, -1, np.int64)  # values of the children by t (-1 = none)
    total, vmax = _complete_with_children(fault, br, bu, T, moves, q, target, val)
    order = np.empty(L, np.int64)
    k = _lexicographic_children(moves, val, q, order)
    if k == 0:
        return total, 0
    _sort_children(val, order, k, vmax, child_t, child_v)
    return total, k


# --------------------------------------------------------------------------- counting


@njit(cache=True, nogil=True)
def count_limbs(fault, br, bu, row):
    """Exact feasible-path counts in base-2^32 limbs, one row of nodes rolled in place.

    ``row`` is ``(m+1, L)`` uint32, zeroed, with ``L`` limbs enough for ``C(m+n, n)``.
    Sweeps rows ``j = 0..n``; before node ``(i, j)`` is updated ``row[i]`` holds the count
    of ``(i, j-1)``.  Returns the number of limbs in use; the goal's count is ``row[m]``.
    """
    n = fault.shape[0] - 1
    m = fault.shape[1] - 1
    nl = row.shape[1]
    used = 1
    mask = np.uint64(0xFFFFFFFF)
    for j in range(n + 1):
        for i in range(m + 1):
            if j == 0 and i == 0:
                row[0, 0] = 0 if fault[0, 0] else 1
                continue
            if j > 0 and bu[j - 1, i]:
                for k in range(used):
                    row[i, k] = 0
            if fault[j, i]:
                for k in range(used):
                    row[i, k] = 0
                continue
            if i > 0 and not br[j, i - 1]:
                carry = np.uint64(0)
                for k in range(used):
                    s = np.uint64(row[i, k]) + np.uint64(row[i - 1, k]) + carry
                    row[i, k] = np.uint32(s & mask)
                    carry = s >> np.uint64(32)
                if carry != 0:
                    if used == nl:
                        return -1  # capacity too small (cannot happen with a true bound)
                    row[i, used] = np.uint32(carry)
                    used += 1
    return used


@njit(cache=True, nogil=True)
def count_log(fault, br, bu, row):
    """Natural log of feasible-path counts (``-inf`` = 0 paths); ``row`` is ``(m+1,)`` f64."""
    n = fault.shape[0] - 1
    m = fault.shape[1] - 1
    ninf = -np.inf
    for i in range(m + 1):
        row[i] = ninf
    for j in range(n + 1):
        for i in range(m + 1):
            if j == 0 and i == 0:
                row[0] = ninf if fault[0, 0] else 0.0
                continue
            a = row[i]
            if j == 0 or bu[j - 1, i]:
                a = ninf
            if fault[j, i]:
                row[i] = ninf
                continue
            b = ninf
            if i > 0 and not br[j, i - 1]:
                b = row[i - 1]
            if a == ninf:
                row[i] = b
            elif b == ninf:
                row[i] = a
            elif a >= b:
                row[i] = a + np.log1p(np.exp(b - a))
            else:
                row[i] = b + np.log1p(np.exp(a - b))
    return row[m]
