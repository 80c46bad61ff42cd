"""Grids of nodes with fault nodes and blocked edges.

Conventions (stated once, used everywhere):

* Node ``(i, j)``: ``i`` counts x-segments (columns, 0..m), ``j`` counts y-segments
  (rows, 0..n).  Its world position is ``origin + (i * cell, j * cell)`` in metres.
* Every node array is indexed ``[row=j (y), col=i (x)]``; shape ``(n + 1, m + 1)``.
* ``blocked_right[j, i]`` is the edge ``(i, j) -> (i + 1, j)``; shape ``(n + 1, m)``.
* ``blocked_up[j, i]`` is the edge ``(i, j) -> (i, j + 1)``; shape ``(n, m + 1)``.
* Point arrays are ``(N, 2)`` float64 rows of ``(x, y)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import cast

import numpy as np

from prfplan.errors import InputError, require

NODE_TOLERANCE = 1e-9  # m: how far a start/goal may sit from its node

#: The default of :class:`Grid`'s node and edge arrays: ``None`` (nothing blocked), replaced
#: by an all-False array in ``__post_init__`` -- so the attributes are always arrays.
_ALL_FREE = cast(np.ndarray, None)


def _segments(value, name: str) -> int:
    """Validate a segment count (integer >= 0)."""
    if type(value) is int and value >= 0:  # the usual case, checked without the general test
        return value
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, bool) and bool(value >= 0)
    require(ok, name, "an integer >= 0", value)
    return int(value)


def _frozen_bool(array, name: str, shape: tuple[int, int]) -> np.ndarray:
    a = array if type(array) is np.ndarray else np.asarray(array)
    if a.shape != shape:
        raise InputError(f"{name}: expected shape {shape} (rows=y, cols=x), found {a.shape}")
    flags = a.flags
    if a.dtype == np.bool_ and flags.c_contiguous and not flags.writeable:
        return a  # e.g. a frame's view of a Grid's frozen array: no copy
    a = np.array(a, dtype=bool, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Lattice:
    """The combinatorial Up/Right problem: ``m`` Right and ``n`` Up moves from (0,0) to (m,n).

    ``fault``, ``blocked_right`` and ``blocked_up`` follow the module conventions.
    Start is node (0, 0), goal node (m, n).
    """

    m: int
    n: int
    fault: np.ndarray = field(repr=False)
    blocked_right: np.ndarray = field(repr=False)
    blocked_up: np.ndarray = field(repr=False)

    def __init__(self, m: int, n: int, fault, blocked_right, blocked_up) -> None:
        # written out (not generated): each field checked and set once, through the
        # instance dict (the class is frozen), not set and then set again checked
        m, n = _segments(m, "m"), _segments(n, "n")
        self.__dict__.update(
            m=m, n=n, fault=_frozen_bool(fault, "fault", (n + 1, m + 1)),
            blocked_right=_frozen_bool(blocked_right, "blocked_right", (n + 1, m)),
            blocked_up=_frozen_bool(blocked_up, "blocked_up", (n, m + 1)))

    @classmethod
    def free(cls, m: int, n: int) -> Lattice:
        """An obstacle-free ``m`` x ``n`` lattice."""
        m, n = _segments(m, "m"), _segments(n, "n")
        return cls(
            m,
            n,
            np.zeros((n + 1, m + 1), bool),
            np.zeros((n + 1, m), bool),
            np.zeros((n, m + 1), bool),
        )

    @classmethod
    def with_faults(cls, m: int, n: int, faults) -> Lattice:
        """A lattice whose fault nodes are the ``(i, j)`` pairs in ``faults``."""
        base = cls.free(m, n)
        fault = base.fault.copy()
        for node in faults:
            i, j = (int(v) for v in node)
            if not (0 <= i <= m and 0 <= j <= n):
                raise InputError(
                    f"fault node: expected 0 <= i <= {m} and 0 <= j <= {n}, found ({i}, {j})"
                )
            fault[j, i] = True
        return cls(m, n, fault, base.blocked_right, base.blocked_up)

    @property
    def is_free(self) -> bool:
        return not (self.fault.any() or self.blocked_right.any() or self.blocked_up.any())


@dataclass(frozen=True, eq=False)
class Grid:
    """A world grid: ``m`` x ``n`` segments of side ``cell`` metres, node (0, 0) at ``origin``.

    ``fault[j, i]`` marks nodes the robot may not visit (obstacles already grown by the
    robot's radius + margin); ``blocked_right`` / ``blocked_up`` mark edges it may not
    traverse.  ``occupied[j, i]`` (optional) is the raw occupancy before growing: a blocked
    cell is the square of side ``cell`` centred on its node.  ``clearance`` (m) is the
    radius + margin the faults were grown by (0 for a point robot).
    """

    m: int
    n: int
    cell: float = 1.0
    origin: tuple[float, float] = (0.0, 0.0)
    fault: np.ndarray = field(default=_ALL_FREE, repr=False)
    blocked_right: np.ndarray = field(default=_ALL_FREE, repr=False)
    blocked_up: np.ndarray = field(default=_ALL_FREE, repr=False)
    occupied: np.ndarray | None = field(default=None, repr=False)
    clearance: float = 0.0

    def __post_init__(self):
        m, n = _segments(self.m, "m"), _segments(self.n, "n")
        object.__setattr__(self, "m", m)
        object.__setattr__(self, "n", n)
        cell = float(self.cell)
        require(np.isfinite(cell) and cell > 0, "cell", "a finite number > 0 (m)", self.cell)
        object.__setattr__(self, "cell", cell)
        origin = tuple(float(v) for v in np.asarray(self.origin, dtype=float).reshape(-1))
        require(len(origin) == 2 and all(np.isfinite(origin)), "origin", "two finite numbers (m)",
                self.origin)
        object.__setattr__(self, "origin", origin)
        clearance = float(self.clearance)
        require(np.isfinite(clearance) and clearance >= 0, "clearance", "a number >= 0 (m)",
                self.clearance)
        object.__setattr__(self, "clearance", clearance)
        defaults = {
            "fault": (n + 1, m + 1),
            "blocked_right": (n + 1, m),
            "blocked_up": (n, m + 1),
        }
        for name, shape in defaults.items():
            value = getattr(self, name)
            value = np.zeros(shape, bool) if value is None else value
            object.__setattr__(self, name, _frozen_bool(value, name, shape))
        if self.occupied is not None:
            occupied = _frozen_bool(self.occupied, "occupied", (n + 1, m + 1))
            object.__setattr__(self, "occupied", occupied)

    # ------------------------------------------------------------------ builders
    @classmethod
    def from_occupancy(cls, occupied, cell: float = 1.0, origin=(0.0, 0.0)) -> Grid:
        """A grid whose nodes are the cells of ``occupied[y, x]`` (True where blocked).

        Cell ``(x, y)`` becomes node ``(i=x, j=y)``; row 0 is the *lowest* row (y up).
        A ``H x W`` array gives ``m = W - 1`` and ``n = H - 1`` segments.  Point robot.
        """
        occ = np.asarray(occupied)
        if occ.ndim != 2 or occ.shape[0] < 1 or occ.shape[1] < 1:
            raise InputError(f"occupied: expected a 2-D array [y, x], found shape {occ.shape}")
        occ = occ.astype(bool)
        n, m = occ.shape[0] - 1, occ.shape[1] - 1
        return cls(m=m, n=n, cell=cell, origin=origin, fault=occ, occupied=occ)

    # ------------------------------------------------------------------ geometry
    @property
    def shape(self) -> tuple[int, int]:
        """Node-array shape ``(n + 1, m + 1)`` = (rows=y, cols=x)."""
        return (self.n + 1, self.m + 1)

    def node_xy(self, nodes) -> np.ndarray:
        """World positions (m) of integer nodes ``(K, 2)`` of ``(i, j)`` -> ``(K, 2)`` (x, y)."""
        ij = np.asarray(nodes, dtype=float).reshape(-1, 2)
        return np.asarray(self.origin) + ij * self.cell

    def node_of(self, point, name: str = "point") -> tuple[int, int]:
        """The node ``(i, j)`` at world ``point`` (m); raises unless it lies on a grid node."""
        p = np.asarray(point, dtype=float).reshape(-1)
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise InputError(f"{name}: expected two finite numbers [x, y] (m), found {point!r}")
        rel = (p - np.asarray(self.origin)) / self.cell
        ij = np.rint(rel)
        if np.any(np.abs(rel - ij) * self.cell > NODE_TOLERANCE):
            raise InputError(
                f"{name}: expected a grid node (origin {list(self.origin)} + multiples of cell "
                f"{self.cell}), found {p.tolist()}"
            )
        i, j = int(ij[0]), int(ij[1])
        if not (0 <= i <= self.m and 0 <= j <= self.n):
            raise InputError(
                f"{name}: expected a point inside the grid x in [{self.origin[0]}, "
                f"{self.origin[0] + self.m * self.cell}], y in [{self.origin[1]}, "
                f"{self.origin[1] + self.n * self.cell}], found {p.tolist()}"
            )
        return i, j

    def snap(self, point, name: str = "point") -> tuple[float, float]:
        """World position (m) of the node whose cell contains ``point`` (m); raises when the
        point lies outside every cell (more than half a cell beyond the outer nodes)."""
        p = np.asarray(point, dtype=float).reshape(-1)
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise InputError(f"{name}: expected two finite numbers [x, y] (m), found {point!r}")
        ij = np.floor((p - np.asarray(self.origin)) / self.cell + 0.5)
        if not (0 <= ij[0] <= self.m and 0 <= ij[1] <= self.n):
            lo = np.asarray(self.origin) - self.cell / 2
            hi = lo + self.cell * np.array([self.m + 1, self.n + 1])
            raise InputError(f"{name}: expected a point inside the map x in [{lo[0]:g}, "
                             f"{hi[0]:g}], y in [{lo[1]:g}, {hi[1]:g}] (m), found {p.tolist()}")
        x, y = self.node_xy([ij])[0]
        return float(x), float(y)

    def with_fault_array(self, fault) -> Grid:
        """A copy whose fault nodes are ``fault`` (bool ``[j, i]`` of :attr:`shape`,
        checked and frozen as the constructor does; no copy of a frozen C-contiguous bool
        array).  The other fields are this grid's, already valid, so they are not checked
        again: the cheap way to derive many grids (e.g. one per corridor) from one."""
        frozen = _frozen_bool(fault, "fault", self.shape)
        grid = object.__new__(Grid)
        grid.__dict__.update(self.__dict__)
        grid.__dict__["fault"] = frozen
        return grid

    def with_faults(self, faults) -> Grid:
        """A copy with the extra fault nodes ``(i, j)`` in ``faults``."""
        fault = self.fault.copy()
        for node in faults:
            i, j = (int(v) for v in node)
            if not (0 <= i <= self.m and 0 <= j <= self.n):
                raise InputError(f"fault node: expected 0 <= i <= {self.m} and "
                                 f"0 <= j <= {self.n}, found ({i}, {j})")
            fault[j, i] = True
        return Grid(self.m, self.n, self.cell, self.origin, fault, self.blocked_right,
                    self.blocked_up, self.occupied, self.clearance)
