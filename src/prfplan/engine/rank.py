"""Rank and unrank paths in PRF order with the combinatorial number system.

PRF order is the lexicographic order of the engines ``[i_n ... i_1]`` (outer engine
slowest), which is the lexicographic order of the move strings with ``0 < 1``.
``rank`` is 0-based (``0 .. C(m+n, n) - 1``); the paper's / CLI ``index`` is ``rank + 1``.
All arithmetic uses exact Python integers, so any grid size works (e.g. 60x60, where
``C(120, 60)`` is about 1e35); nothing is enumerated.

With Up positions ``u_1 < ... < u_n`` (0-based, ``u_0 = -1``) and ``L = m + n`` the rank is

    rank = sum_k [ C(L - u_{k-1} - 1, n - k + 1) - C(L - u_k, n - k + 1) ]

(the hockey-stick sum of ``C(L - p - 1, n - k)`` over the Right moves ``p`` before Up ``k``:
each Right at position ``p`` skips the paths that put an Up there instead).
"""

from __future__ import annotations

from math import comb

import numpy as np

from prfplan import jit
from prfplan.engine._rank_kernel import rank_limbs
from prfplan.engine.codes import MOVE_UP, MOVES_DTYPE, as_moves, check_engine
from prfplan.engine.count import check_count, check_grid
from prfplan.errors import InputError


def check_rank(rank, m: int, n: int, name: str = "rank") -> int:
    """``rank`` as a Python int in ``[0, C(m+n, n))``; :class:`InputError` otherwise."""
    return rank_below(rank, comb(m + n, n), m, n, name)


def rank_below(rank, total: int, m: int, n: int, name: str = "rank") -> int:
    """``rank`` as a Python int in ``[0, total)`` (``total`` paths of the ``m`` x ``n``
    grid); :class:`InputError` otherwise."""
    if isinstance(rank, (bool, np.bool_)) or not isinstance(rank, (int, np.integer)):
        raise InputError(f"{name}: expected an integer in [0, {total}) for the {m}x{n} grid, "
                         f"found {rank!r}")
    rank = int(rank)
    if not 0 <= rank < total:
        raise InputError(f"{name}: expected an integer in [0, {total}) for the {m}x{n} grid "
                         f"(0-based; index = rank + 1), found {rank}")
    return rank


def _rank_of_ups(ups, length: int) -> int:
    """Rank of the string of ``length`` moves with Ups at sorted positions ``ups``.

    For every Right at position ``t``, count the strings that agree before ``t`` and hold
    an Up there: ``C(positions after t, Ups remaining - 1)``.  The binomial is walked along
    the path with one exact multiply/divide by small integers per move, so the cost is
    ``length`` big-integer steps, not ``length`` calls of ``math.comb``.
    """
    ups_left = len(ups)
    if ups_left == 0:
        return 0
    is_up = [False] * length
    for u in ups:
        is_up[u] = True
    rank = 0
    remaining = length  # positions from t on (t included)
    b = comb(remaining - 1, ups_left - 1)  # strings with an Up at t, given the prefix
    for t in range(length):
        if ups_left == 0:
            break
        if is_up[t]:
            if remaining > 1:
                b = b * (ups_left - 1) // (remaining - 1)  # C(remaining-2, ups_left-2)
            ups_left -= 1
        else:
            rank += b
            if remaining > 1:
                b = b * (remaining - ups_left) // (remaining - 1)  # C(remaining-2, ups_left-1)
        remaining -= 1
    return rank


#: From this many moves on, a process that has numba set up ranks in compiled code.
COMPILED_RANK_MOVES = 64


def rank_of_moves(moves) -> int:
    """0-based PRF rank of a move sequence (0/1 array, list or string ``"0110101"``).

    Long strings in a process that has numba set up (:mod:`prfplan.jit`) are ranked by the
    compiled limb arithmetic of :mod:`prfplan.engine._rank_kernel` (the same integer,
    several times faster than Python integers); otherwise by :func:`_rank_of_ups`."""
    return rank_of_valid_moves(as_moves(moves))


def rank_of_valid_moves(moves: np.ndarray) -> int:
    """:func:`rank_of_moves` of an already valid 1-D ``uint8`` 0/1 array (e.g. a search's
    candidate), not checked again."""
    if moves.size >= COMPILED_RANK_MOVES and jit._compiled_in_use:
        limbs = rank_limbs(np.ascontiguousarray(moves))
        return int.from_bytes(limbs.astype("<u4").tobytes(), "little")
    ups = np.flatnonzero(moves == MOVE_UP).tolist()
    return _rank_of_ups(ups, int(moves.size))


def rank_of_engine(engine, m) -> int:
    """0-based PRF rank of engine ``[i_n ... i_1]`` of the ``m`` x ``len(engine)`` grid."""
    e = check_engine(engine, m)
    ups, pos = [], -1
    for v in e:
        pos += v
        ups.append(pos)
    return _rank_of_ups(ups, int(m) + len(e))


def ups_of_rank(rank, m, n) -> list[int]:
    """0-based Up positions ``u_1 < ... < u_n`` of the path of PRF ``rank`` (Python ints)."""
    m, n = check_grid(m, n)
    return ups_of_valid_rank(check_rank(rank, m, n), m, n)


def ups_of_valid_rank(rank: int, m: int, n: int) -> list[int]:
    """:func:`ups_of_rank` of checked Python ints (``0 <= rank < C(m + n, n)``), not
    checked again.  The binomials are updated from one position to the next: with ``z``
    Ups left among the ``L`` moves from ``pos`` on, ``C(L - 1, z - 1) = C(L, z) z / L``
    paths have an Up at ``pos`` (exact integer division)."""
    length = m + n
    count = comb(length, n)  # paths of the moves from pos on, with z Ups among them
    ups = []
    z = n  # Up moves still to place
    pos = 0
    while z:
        with_up = count * z // (length - pos)
        if rank < with_up:
            ups.append(pos)
            count = with_up
            z -= 1
        else:
            rank -= with_up
            count -= with_up
        pos += 1
    return ups


def moves_of_rank(rank, m, n) -> np.ndarray:
    """Moves ``(m + n,)`` uint8 of the path of 0-based PRF ``rank`` in the ``m`` x ``n`` grid."""
    ups = ups_of_rank(rank, m, n)
    moves = np.ones(int(m) + int(n), dtype=MOVES_DTYPE)
    moves[ups] = MOVE_UP
    return moves


def engine_of_rank(rank, m, n) -> tuple[int, ...]:
    """Engine ``(i_n, ..., i_1)`` of the path of 0-based PRF ``rank`` in the ``m`` x ``n`` grid."""
    ups = ups_of_rank(rank, m, n)
    out, prev = [], -1
    for u in ups:
        out.append(u - prev)
        prev = u
    return tuple(out)


def index_of_rank(rank) -> int:
    """The paper's 1-based index of a 0-based rank."""
    return check_count(rank, "rank") + 1


__all__ = [
    "check_rank",
    "rank_of_moves",
    "rank_of_valid_moves",
    "rank_of_engine",
    "ups_of_rank",
    "moves_of_rank",
    "engine_of_rank",
    "index_of_rank",
]
