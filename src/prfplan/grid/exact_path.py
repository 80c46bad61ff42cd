"""What the exact references (:mod:`prfplan.grid.exact`, :mod:`~.exact_disc`) share: the answer
type and the checks of a map and of a point."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from prfplan.errors import InputError, require

__all__ = ["ExactPath", "checked_map", "world_point"]


@dataclass(frozen=True)
class ExactPath:
    """``length`` (m, ``math.inf`` if unreachable) and ``points`` ``(K, 2)`` world ``(x, y)``
    from start to goal (``(0, 2)`` when unreachable)."""

    length: float
    points: np.ndarray = field(repr=False)

    @property
    def found(self) -> bool:
        return math.isfinite(self.length)


def world_point(value, name: str) -> np.ndarray:
    """``value`` as a finite world point ``(2,)`` (m), else :class:`InputError` naming it."""
    try:
        p = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a point (x, y) in metres, found {value!r}") from None
    if p.shape != (2,):
        require(False, name, "a point (x, y) in metres", f"shape {p.shape}")
    x, y = p.tolist()
    if not (math.isfinite(x) and math.isfinite(y)):
        require(False, name, "finite coordinates (m)", tuple(p))
    return p


def checked_map(occupied, cell) -> tuple[np.ndarray, float]:
    """``(occupied as a C-contiguous bool array [y, x], cell as a float m)``, checked: a
    non-empty 2-D bool or 0/1 array and a finite cell > 0."""
    occ = np.asarray(occupied)
    require(occ.ndim == 2 and occ.size > 0, "occupied", "a non-empty 2-D array [y, x]",
            f"shape {occ.shape}")
    require(occ.dtype == bool or np.issubdtype(occ.dtype, np.number), "occupied",
            "a bool (or 0/1) array", f"dtype {occ.dtype}")
    try:
        cell_f = float(cell)
    except (TypeError, ValueError):
        raise InputError(f"cell: expected a finite number > 0 (m), found {cell!r}") from None
    require(math.isfinite(cell_f) and cell_f > 0, "cell", "a finite number > 0 (m)", cell)
    return np.ascontiguousarray(occ.astype(bool)), cell_f
