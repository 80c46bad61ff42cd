"""The answer of the exact references: :mod:`prfplan.grid.exact`, :mod:`~.exact_disc`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["ExactPath"]


@dataclass(frozen=True)
class ExactPath:
    """``length`` (m, ``math.inf`` if unreachable) and ``points`` ``(K, 2)`` world ``(x, y)``
    from start to goal (``(0, 2)`` when unreachable)."""

    length: float
    points: np.ndarray = field(repr=False)

    @property
    def found(self) -> bool:
        return math.isfinite(self.length)
