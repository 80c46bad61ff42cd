"""Counting lattice paths: an ``m`` x ``n`` grid has ``C(m + n, n)`` Up/Right paths.

``m`` is the number of x-segments (Right moves), ``n`` the number of y-segments (Up moves).
Counts are exact Python integers (``C(40, 20)`` is about 1.4e11, ``C(120, 60)`` about 1e35).
"""

from __future__ import annotations

import math

import numpy as np

from prfplan.errors import InputError


def check_count(value, name: str) -> int:
    """``value`` as a Python ``int`` >= 0; raise :class:`InputError` naming ``name`` otherwise.

    Accepts ``int`` and numpy integers, rejects ``bool``, floats and everything else.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{name}: expected an integer >= 0, found {value!r}")
    value = int(value)
    if value < 0:
        raise InputError(f"{name}: expected an integer >= 0, found {value}")
    return value


def check_grid(m, n) -> tuple[int, int]:
    """Validate the grid size: ``m`` (Right moves) and ``n`` (Up moves), both integers >= 0."""
    return check_count(m, "m"), check_count(n, "n")


def path_count(m, n) -> int:
    """The exact number ``C(m + n, n)`` of monotone Up/Right paths of an ``m`` x ``n`` grid.

    >>> path_count(4, 3)
    35
    """
    m, n = check_grid(m, n)
    return math.comb(m + n, n)
