"""Compiled (numba, ``cache=True``) exact PRF rank of a long move string, in 32-bit limbs.

:func:`prfplan.engine.rank.rank_of_moves` walks the binomial ``C(positions after t, Ups
after t - 1)`` along the path with one Python big-integer multiply and divide per move;
for ``L = m + n = 2000`` moves that is about a millisecond of interpreter steps.  This
kernel computes the same integer with the binomial and the rank held in little-endian
32-bit limbs (``uint64`` arrays whose entries are below ``2**32``):

* the path is walked from its end, so the binomial starts at ``1`` (no ``math.comb`` of
  a ~2000-bit number first): before position ``t`` is read, ``a`` positions lie after it,
  ``u`` of them Ups, and ``B = C(a, u - 1)``; a Right at ``t`` adds ``B`` to the rank;
  moving on to ``t - 1`` multiplies ``B`` by ``(a + 1) / (a + 2 - u)`` (``t`` a Right) or
  ``(a + 1) / u`` (``t`` an Up);
* the factors of consecutive moves between two Rights are multiplied together (while
  they stay below ``2**31``), so ``B`` is updated once per Right in the common case;
* ``B * num / den`` is exact, so the division needs no trial quotients: the odd part of
  ``den`` is divided out limb by limb from the low end with its inverse modulo ``2**32``
  (exact division, one multiplication per limb), the power of two by a shift.

Everything is integer arithmetic: the limbs read as an integer equal the Python result
exactly (the tests compare them over random and extreme strings).
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: numerator and denominator of pending factors stay below this (limb x factor < 2**63)
_FACTOR_LIMIT = 1 << 31


@njit(cache=True, nogil=True)
def _inverse_mod_2_32(d):  # pragma: no cover - compiled
    """``d**-1 mod 2**32`` of an odd ``d`` (Newton steps: 3, 6, 12, 24, 48 correct bits)."""
    mask = np.uint64(0xFFFFFFFF)
    d = np.uint64(d)
    inv = d
    for _ in range(4):
        inv = (inv * (np.uint64(2) - ((d * inv) & mask))) & mask
    return inv


@njit(cache=True, nogil=True)
def _gcd(a, b):  # pragma: no cover - compiled
    while b:
        a, b = b, a % b
    return a


@njit(cache=True, nogil=True)
def _scale(B, size, num, den):  # pragma: no cover - compiled
    """``B[:size] <- B * num / den`` for a quotient known to be an integer (``0 < num,
    den < 2**31``); ``B`` has room for one more limb.  Returns the new size (>= 1)."""
    mask = np.uint64(0xFFFFFFFF)
    g = _gcd(num, den)
    num //= g
    den //= g
    shift = 0
    odd = den
    while odd % 2 == 0:
        odd //= 2
        shift += 1
    factor = np.uint64(num)
    inv = _inverse_mod_2_32(odd)
    odd64 = np.uint64(odd)
    carry = np.uint64(0)  # of the multiplication
    borrow = np.uint64(0)  # of the exact division
    for i in range(size + 1):
        p = (B[i] * factor if i < size else np.uint64(0)) + carry
        carry = p >> np.uint64(32)
        s = p & mask
        low = (s - borrow) & mask
        borrow = np.uint64(1) if s < borrow else np.uint64(0)
        q = (low * inv) & mask  # q * odd == low (mod 2**32)
        B[i] = q
        borrow += (q * odd64) >> np.uint64(32)
    size += 1
    if shift:
        right = np.uint64(shift)
        left = np.uint64(32 - shift)
        for i in range(size - 1):
            B[i] = ((B[i] >> right) | (B[i + 1] << left)) & mask
        B[size - 1] = B[size - 1] >> right
    while size > 1 and B[size - 1] == 0:
        size -= 1
    return size


@njit(cache=True, nogil=True)
def _add(R, rsize, B, bsize):  # pragma: no cover - compiled
    """``R += B[:bsize]`` (``R`` zero beyond ``rsize``, with room); returns R's size."""
    mask = np.uint64(0xFFFFFFFF)
    carry = np.uint64(0)
    for i in range(bsize):
        s = R[i] + B[i] + carry
        R[i] = s & mask
        carry = s >> np.uint64(32)
    i = bsize
    while carry:
        s = R[i] + carry
        R[i] = s & mask
        carry = s >> np.uint64(32)
        i += 1
    return max(rsize, i)


@njit(cache=True, nogil=True)
def rank_limbs(moves):  # noqa: C901 - one compiled walk; pragma: no cover - compiled
    """0-based PRF rank of ``moves`` (1-D, ``0`` Up / ``1`` Right) as little-endian 32-bit
    limbs (``uint64`` array, at least one entry)."""
    L = moves.shape[0]
    room = L // 32 + 4  # rank < C(L, n) <= 2**L
    B = np.zeros(room, np.uint64)
    R = np.zeros(room, np.uint64)
    bsize = 0
    rsize = 1
    a = 0  # positions after t
    u = 0  # Ups after t
    num = 1  # pending factor num / den of B (moves passed since B was last updated)
    den = 1
    for t in range(L - 1, -1, -1):
        up = moves[t] == 0
        if not up and u >= 1:
            if num != 1 or den != 1:
                bsize = _scale(B, bsize, num, den)
                num = 1
                den = 1
            rsize = _add(R, rsize, B, bsize)
        if t == 0:
            break
        if up and u == 0:
            B[0] = 1  # C(a + 1, 0)
            bsize = 1
        elif u >= 1:
            f = a + 1
            g = u if up else a + 2 - u
            if num * f >= _FACTOR_LIMIT or den * g >= _FACTOR_LIMIT:
                bsize = _scale(B, bsize, num, den)
                num = 1
                den = 1
            num *= f
            den *= g
        if up:
            u += 1
        a += 1
    return R[:rsize]
