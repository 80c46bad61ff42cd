"""Counting lattice paths: an ``m`` x ``n`` grid has ``C(m + n, n)`` Up/Right paths.

``m`` is the number of x-segments (Right moves), ``n`` the number of y-segments (Up moves).
Counts are exact Python integers (``C(40, 20)`` is about 1.4e11, ``C(120, 60)`` about 1e35).
"""

from __future__ import annotations

import math

from prfplan.errors import InputError, integer_at_least
from prfplan.grid.lattice import Lattice


def check_count(value: object, name: str) -> int:
    """``value`` as a Python ``int`` >= 0; raise :class:`InputError` naming ``name`` otherwise.

    Accepts ``int`` and numpy integers, rejects ``bool``, floats and everything else.
    """
    if type(value) is int and value >= 0:  # the usual case, without the general test
        return value
    return integer_at_least(value, name, 0)


def check_lattice(lattice: object) -> Lattice:
    """``lattice`` if it is a :class:`~prfplan.grid.Lattice`; :class:`InputError` otherwise."""
    if not isinstance(lattice, Lattice):
        raise InputError(
            f"lattice: expected a prfplan.grid.Lattice, found {type(lattice).__name__}"
        )
    return lattice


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


def path_count_at_most(m, n, limit: int) -> bool:
    """``path_count(m, n) <= limit``, without building the whole count: ``C(k + j, j)``
    grows with ``j``, so the exact products stop as soon as one passes ``limit`` (a few
    steps for a big grid, where ``C(2000, 1000)`` alone is a 2000-bit number)."""
    m, n = check_grid(m, n)
    big, small = max(m, n), min(m, n)
    count = 1
    for j in range(1, small + 1):
        count = count * (big + j) // j  # C(big + j, j), exact
        if count > limit:
            return False
    return count <= limit


def short_count(count: int | None) -> str:
    """An exact count for display, or its order of magnitude beyond 12 digits (``-``: none)."""
    if count is None:
        return "-"
    text = str(count)
    return text if len(text) <= 12 else f"{text[0]}.{text[1:4]}e+{len(text) - 1}"
