"""Conversions between the three codings of a lattice path: engine, moves and nodes.

Conventions (see ``docs/ARCHITECTURE.md``):

* **Moves**: a path of the ``m`` x ``n`` grid is ``m + n`` moves, ``0`` = Up, ``1`` = Right,
  ``n`` of them Up; stored as a ``uint8`` array of shape ``(m + n,)`` (batches:
  ``(R, m + n)``, one path per row).
* **Engine** ``[i_n ... i_1]`` (tuple, outermost first, one value per Up move):
  ``i_k - 1`` Right moves precede the corresponding Up move, counted from the previous
  Up.  So ``i_n`` is the 1-based position of the first Up, ``1 <= i_k`` and
  ``sum(i_k - 1) <= m``; the remaining ``m - sum(i_k - 1)`` Right moves end the path.
  Engine ``[1 3 2]`` of the 4x3 grid is ``0110101`` and ``[2 2 2]`` is ``1010101``.
* **Up positions**: the 0-based indices of the Up moves in the move string,
  ``u_k = i_n + ... + i_k - 1`` (cumulative engine sum minus one).
* **Nodes**: the ``m + n + 1`` local nodes ``(a, b)`` visited, ``a`` = Rights so far
  (local x), ``b`` = Ups so far (local y), from ``(0, 0)`` to ``(m, n)``.
  ``node_vectors`` gives the paper's ``X``, ``Y`` vectors (Fig. 7).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from prfplan import jit
from prfplan.engine.count import check_count
from prfplan.errors import InputError

MOVE_UP = 0
MOVE_RIGHT = 1
MOVES_DTYPE = np.uint8


def _show(seq) -> str:
    text = repr(list(seq))
    return text if len(text) <= 80 else text[:77] + "..."


# ---------------------------------------------------------------------- validation
def as_moves(moves, name: str = "moves") -> np.ndarray:
    """``moves`` (a 0/1 sequence, array or string) as a 1-D ``uint8`` array; validates."""
    if isinstance(moves, str):
        return parse_moves(moves)
    a = np.asarray(moves)
    if a.ndim != 1:
        raise InputError(f"{name}: expected a 1-D sequence of 0 (Up) / 1 (Right), "
                         f"found shape {a.shape}")
    if a.size and not (np.issubdtype(a.dtype, np.integer) or a.dtype == bool):
        raise InputError(f"{name}: expected integer 0/1 moves, found dtype {a.dtype}")
    if a.size and (a.min() < 0 or a.max() > 1):
        bad = int(np.flatnonzero((a < 0) | (a > 1))[0])
        raise InputError(f"{name}: expected only 0 (Up) and 1 (Right), found {a[bad].item()!r} "
                         f"at position {bad}")
    return a.astype(MOVES_DTYPE, copy=False)


def as_moves2d(moves2d, m: int | None = None, n: int | None = None,
               name: str = "moves2d") -> np.ndarray:
    """``moves2d`` as a ``(R, m + n)`` ``uint8`` array, each row a path with ``n`` Up moves.

    With ``m``/``n`` given the width and the number of Ups per row are checked; without,
    every row must just have the same number of Ups.
    """
    a = np.asarray(moves2d)
    if a.ndim != 2:
        raise InputError(f"{name}: expected a 2-D array (paths, moves), found shape {a.shape}")
    if a.size and not (np.issubdtype(a.dtype, np.integer) or a.dtype == bool):
        raise InputError(f"{name}: expected integer 0/1 moves, found dtype {a.dtype}")
    if m is not None and n is not None and a.shape[1] != m + n:
        raise InputError(f"{name}: expected {m + n} moves per row (m={m}, n={n}), "
                         f"found {a.shape[1]}")
    if a.size and (a.min() < 0 or a.max() > 1):
        raise InputError(f"{name}: expected only 0 (Up) and 1 (Right), found values "
                         f"{sorted(set(np.unique(a).tolist()) - {0, 1})[:5]}")
    a = a.astype(MOVES_DTYPE, copy=False)
    if a.shape[0]:
        rights = a.sum(axis=1, dtype=np.int64)
        want = rights[0] if m is None else m
        bad = np.flatnonzero(rights != want)
        if bad.size:
            r = int(bad[0])
            raise InputError(f"{name}: expected {want} Right moves in every row, "
                             f"found {int(rights[r])} in row {r}")
    return a


def check_engine(engine, m) -> tuple[int, ...]:
    """Validate an engine ``[i_n ... i_1]`` for ``m`` Right moves; return it as a tuple."""
    m = check_count(m, "m")
    if isinstance(engine, (str, bytes)):
        raise InputError(f"engine: expected a sequence of integers, found {engine!r}")
    try:
        values = list(engine)
    except TypeError:
        raise InputError(f"engine: expected a sequence of integers, found {engine!r}") from None
    out = []
    for k, v in enumerate(values):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
            raise InputError(f"engine: expected integers, found {v!r} at position {k} "
                             f"of {_show(values)}")
        v = int(v)
        if v < 1:
            raise InputError(f"engine: expected every value >= 1, found {v} at position {k} "
                             f"of {_show(values)}")
        out.append(v)
    extra = sum(out) - len(out)
    if extra > m:
        raise InputError(f"engine: expected sum(i_k - 1) <= m = {m}, found {extra} "
                         f"for {_show(out)}")
    return tuple(out)


# ---------------------------------------------------------------------- single paths
def engine_to_moves(engine, m) -> np.ndarray:
    """Moves ``(m + n,)`` uint8 of engine ``[i_n ... i_1]`` (``n = len(engine)``) in ``m`` x ``n``.

    >>> moves_to_str(engine_to_moves([1, 3, 2], 4))
    '0110101'
    """
    e = check_engine(engine, m)
    n = len(e)
    moves = np.ones(int(m) + n, dtype=MOVES_DTYPE)
    if n:
        moves[np.cumsum(e) - 1] = MOVE_UP
    return moves


def moves_to_engine(moves) -> tuple[int, ...]:
    """Engine ``(i_n, ..., i_1)`` of a move sequence (0/1 array, list or ``"0110101"``)."""
    return engine_of_valid_moves(as_moves(moves))


#: :func:`engine_of_valid_moves` of at least this many moves runs compiled (once numba is
#: set up): a byte search per Up costs more there.
COMPILED_ENGINE_MOVES = 48


@njit(cache=True, nogil=True)
def _engine_kernel(moves):  # pragma: no cover - compiled
    """The gaps ``(n,)`` int64 between the Up positions of 0/1 ``moves`` (uint8), the first
    from position -1."""
    ups = 0
    for k in range(moves.shape[0]):
        if moves[k] == MOVE_UP:
            ups += 1
    out = np.empty(ups, np.int64)
    prev = -1
    u = 0
    for k in range(moves.shape[0]):
        if moves[k] == MOVE_UP:
            out[u] = k - prev
            prev = k
            u += 1
    return out


def engine_of_valid_moves(moves: np.ndarray) -> tuple[int, ...]:
    """:func:`moves_to_engine` of an already valid 0/1 array (not checked again): the gaps
    between the Up positions, the first from position -1 (Python ints); in one compiled
    call from :data:`COMPILED_ENGINE_MOVES` moves on (the same ints)."""
    if moves.size >= COMPILED_ENGINE_MOVES and jit._compiled_in_use:
        return tuple(_engine_kernel(np.ascontiguousarray(moves, MOVES_DTYPE)).tolist())
    # a byte search per Up: far cheaper than numpy's calls on the short arrays of a leg
    data = moves.astype(MOVES_DTYPE, copy=False).tobytes()
    gaps = []
    prev = -1
    pos = data.find(MOVE_UP)
    while pos >= 0:
        gaps.append(pos - prev)
        prev = pos
        pos = data.find(MOVE_UP, pos + 1)
    return tuple(gaps)


def up_positions(moves) -> np.ndarray:
    """0-based positions ``(n,)`` int64 of the Up moves in ``moves``."""
    return np.flatnonzero(as_moves(moves) == MOVE_UP).astype(np.int64)


def moves_to_nodes(moves) -> np.ndarray:
    """Local nodes ``(m + n + 1, 2)`` int64 of rows ``(a, b)`` visited by ``moves``.

    ``a`` = Right moves so far (local x), ``b`` = Up moves so far (local y); the first row
    is ``(0, 0)`` and the last ``(m, n)``.
    """
    a = as_moves(moves).astype(np.int64)
    nodes = np.zeros((a.size + 1, 2), dtype=np.int64)
    np.cumsum(a, out=nodes[1:, 0])
    np.cumsum(1 - a, out=nodes[1:, 1])
    return nodes


def node_vectors(moves) -> tuple[np.ndarray, np.ndarray]:
    """The paper's node vectors ``(X, Y)``, each ``(m + n + 1,)`` int64 (Fig. 7).

    >>> X, Y = node_vectors("0001111")
    >>> X.tolist(), Y.tolist()
    ([0, 0, 0, 0, 1, 2, 3, 4], [0, 1, 2, 3, 3, 3, 3, 3])
    """
    nodes = moves_to_nodes(moves)
    return nodes[:, 0].copy(), nodes[:, 1].copy()


def parse_moves(text: str, *, diagonal: bool = False) -> np.ndarray:
    """``"0110101"`` -> uint8 moves; whitespace is ignored, any other non-0/1 is an error.

    ``diagonal=True`` also accepts ``2`` (Diagonal), the multinomial alphabet."""
    if diagonal:
        alphabet, kinds = "012", "0 (Up) / 1 (Right) / 2 (Diagonal)"
        only = "'0' (Up), '1' (Right) and '2' (Diagonal)"
    else:
        alphabet, kinds, only = "01", "0 (Up) / 1 (Right)", "'0' (Up) and '1' (Right)"
    if not isinstance(text, str):
        raise InputError(f"moves: expected a string of {kinds}, found {text!r}")
    s = "".join(text.split())
    for k, ch in enumerate(s):
        if ch not in alphabet:
            raise InputError(f"moves: expected only {only}, found {ch!r} "
                             f"at position {k} of {text!r}")
    return (np.frombuffer(s.encode("ascii"), dtype=np.uint8) - ord("0")).astype(MOVES_DTYPE)


def moves_to_str(moves) -> str:
    """uint8 moves -> ``"0110101"``."""
    a = as_moves(moves)
    return (a + ord("0")).astype(np.uint8).tobytes().decode("ascii")


# ---------------------------------------------------------------------- batches
def engines_from_moves(moves2d, dtype=np.int32) -> np.ndarray:
    """Engines ``(R, n)`` of a batch of paths ``(R, m + n)`` (every row with ``n`` Ups)."""
    a = as_moves2d(moves2d)
    rows, width = a.shape
    if rows == 0:
        return np.zeros((0, 0), dtype=dtype)
    n = width - int(a[0].sum())
    ups = np.nonzero(a == MOVE_UP)[1].reshape(rows, n)
    return np.diff(ups, axis=1, prepend=-1).astype(dtype, copy=False)


def moves_from_engines(engines2d, m) -> np.ndarray:
    """Moves ``(R, m + n)`` uint8 of a batch of engines ``(R, n)`` of the ``m`` x ``n`` grid."""
    m = check_count(m, "m")
    e = np.asarray(engines2d)
    if e.ndim != 2:
        raise InputError(f"engines2d: expected a 2-D array (paths, n), found shape {e.shape}")
    if e.size and not np.issubdtype(e.dtype, np.integer):
        raise InputError(f"engines2d: expected integers, found dtype {e.dtype}")
    rows, n = e.shape
    if e.size:
        if e.min() < 1:
            raise InputError(f"engines2d: expected every value >= 1, found {int(e.min())}")
        extra = e.sum(axis=1, dtype=np.int64) - n
        if extra.max() > m:
            r = int(np.argmax(extra))
            raise InputError(f"engines2d: expected sum(i_k - 1) <= m = {m} in every row, "
                             f"found {int(extra[r])} in row {r}")
    moves = np.ones((rows, m + n), dtype=MOVES_DTYPE)
    if e.size:
        ups = np.cumsum(e, axis=1, dtype=np.int64) - 1
        moves[np.arange(rows)[:, None], ups] = MOVE_UP
    return moves


def up_positions_from_engines(engines2d) -> np.ndarray:
    """Up positions ``(R, n)`` int64 (0-based move indices of the Ups) of engines ``(R, n)``."""
    e = np.asarray(engines2d)
    return np.cumsum(e, axis=1, dtype=np.int64) - 1


__all__ = [
    "short_engine",
    "MOVE_UP",
    "MOVE_RIGHT",
    "MOVES_DTYPE",
    "as_moves",
    "as_moves2d",
    "check_engine",
    "engine_to_moves",
    "moves_to_engine",
    "up_positions",
    "moves_to_nodes",
    "node_vectors",
    "parse_moves",
    "moves_to_str",
    "engines_from_moves",
    "moves_from_engines",
    "up_positions_from_engines",
]


def short_engine(engine: Sequence[int] | np.ndarray | None, limit: int = 8) -> str:
    """``[i_n ... i_1]`` for display, abbreviated beyond ``limit`` values (``-``: none)."""
    if engine is None or len(engine) == 0:
        return "-"
    values = [str(v) for v in engine]
    if len(values) <= limit:
        return "[" + " ".join(values) + "]"
    return "[" + " ".join(values[:limit // 2]) + f" ... {values[-1]}] (n={len(values)})"
