"""Feasibility of multinomial paths against a lattice plus blocked diagonals."""

from __future__ import annotations

import numba
import numpy as np

from prfplan.engine.count import check_lattice
from prfplan.engine.multinomial.codes import (
    MOVE_DIAG,
    MOVE_RIGHT,
    MOVE_UP,
    MOVES_DTYPE,
    multinomial_grid_of,
)
from prfplan.errors import InputError
from prfplan.grid.lattice import Lattice


def check_blocked_diag(lattice, blocked_diag) -> np.ndarray:
    """``blocked_diag`` as a ``(n, m)`` bool array (``None`` -> all open); validates shape."""
    lat = check_lattice(lattice)
    shape = (lat.n, lat.m)
    if blocked_diag is None:
        return np.zeros(shape, bool)
    a = np.asarray(blocked_diag)
    if a.shape != shape:
        raise InputError(f"blocked_diag: expected shape {shape} (rows=y, cols=x; [j, i] = edge "
                         f"(i, j)->(i+1, j+1)), found {a.shape}")
    return np.ascontiguousarray(a, dtype=bool)


def _bad3(lat: Lattice, diag: np.ndarray) -> np.ndarray:
    """``bad[j, i, mv]``: move ``mv`` from node ``(i, j)`` is forbidden (blocked edge, fault
    at its target, or leaving the box).  Shape ``(n + 1, m + 1, 3)`` bool."""
    m, n = lat.m, lat.n
    bad = np.ones((n + 1, m + 1, 3), np.bool_)
    bad[:n, :, MOVE_UP] = lat.blocked_up | lat.fault[1:, :]
    bad[:, :m, MOVE_RIGHT] = lat.blocked_right | lat.fault[:, 1:]
    bad[:n, :m, MOVE_DIAG] = diag | lat.fault[1:, 1:]
    return bad


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _feasible_kernel(moves, bad, stride, start_bad, out):  # pragma: no cover - compiled
    rows, width = moves.shape
    for r in range(rows):
        ok = not start_bad
        node = 0
        if ok:
            for t in range(width):
                mv = moves[r, t]
                if mv == 255:
                    break
                if mv > 2 or bad[3 * node + mv]:
                    ok = False
                    break
                if mv == 0:
                    node += stride
                elif mv == 1:
                    node += 1
                else:
                    node += stride + 1
        out[r] = ok


class MultinomialFeasibility:
    """Reusable feasibility test of padded batches ``(R, W)`` for one lattice + diagonals.

    Rows are assumed to be paths to ``(m, n)`` (e.g. enumeration chunks); not validated.
    """

    def __init__(self, lattice: Lattice, blocked_diag=None):
        self.lattice = check_lattice(lattice)
        self.blocked_diag = check_blocked_diag(lattice, blocked_diag)
        self.bad = _bad3(lattice, self.blocked_diag).reshape(-1)
        self.stride = lattice.m + 1
        self.start_bad = bool(lattice.fault[0, 0])

    def __call__(self, moves: np.ndarray) -> np.ndarray:
        out = np.empty(moves.shape[0], np.bool_)
        if moves.shape[0]:
            _feasible_kernel(np.ascontiguousarray(moves, dtype=MOVES_DTYPE), self.bad,
                             self.stride, self.start_bad, out)
        return out


def multinomial_feasible_mask(lattice: Lattice, blocked_diag, moves2d) -> np.ndarray:
    """``(R,)`` bool: which paths of the padded batch ``moves2d`` are feasible.

    Every row must be a path from ``(0, 0)`` to ``(m, n)`` (checked).  Infeasible = visits a
    fault node (start/goal included) or uses a blocked Up/Right edge of ``lattice`` or a
    diagonal with ``blocked_diag[j, i]`` (``(n, m)``, ``None`` = none blocked).
    """
    lat = check_lattice(lattice)
    a = np.asarray(moves2d)
    if a.ndim == 1:
        a = a.reshape(1, -1)
    if a.ndim != 2:
        raise InputError(f"moves2d: expected a 2-D array (paths, moves), found shape {a.shape}")
    for r in range(a.shape[0]):
        end = multinomial_grid_of(a[r])
        if end != (lat.m, lat.n):
            raise InputError(f"moves2d: expected paths to ({lat.m}, {lat.n}), found row {r} "
                             f"ending at {end}")
    return MultinomialFeasibility(lat, blocked_diag)(a.astype(MOVES_DTYPE))

