"""Per-grid caches: what a planning call builds from a grid alone, kept across calls.

A :class:`GridCache` maps ``(grid content, key)`` to a value built once by a factory (the
planner keeps the collision checker of a grid and the grown grid of a robot this way).
The content is a fingerprint of everything a :class:`~prfplan.grid.lattice.Grid` holds
(shape, cell, origin, clearance and the fault / blocked-edge / occupied arrays), so two
grids with the same cells share entries and a grid with one cell changed never does.  A
Grid's arrays are read-only, so a grid object's fingerprint is computed once and
remembered (weakly) for that object.

The cache is a bounded LRU (``max_entries``) guarded by a lock: planner threads may
share it.  Two threads missing the same entry at once may both build it; one result
is kept, and both are equal, since a factory is a pure function of the grid and key.
"""

from __future__ import annotations

import hashlib
import threading
import weakref
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import TypeVar

import numpy as np

from prfplan.grid.lattice import Grid

T = TypeVar("T")

#: how many ``(grid, key)`` entries :data:`GRID_CACHE` keeps (least recently used dropped)
DEFAULT_MAX_ENTRIES = 4

_ABSENT = object()  # an entry not in the cache (any value, None too, may be cached)


def _no_grid() -> Grid | None:
    """A dead reference: :attr:`GridCache._last` before any fingerprint."""
    return None


def _array_digest(h: hashlib.blake2b, array: np.ndarray | None) -> None:
    """Feed ``array`` (bool, any shape, or None) into ``h`` unambiguously."""
    if array is None:
        h.update(b"none")
        return
    a = np.ascontiguousarray(array, dtype=bool)
    h.update(repr(a.shape).encode())
    h.update(np.packbits(a, axis=None).tobytes())


def grid_fingerprint(grid: Grid) -> bytes:
    """A digest of everything ``grid`` holds: equal for grids with equal content, and
    (up to a 128-bit hash collision) different for any difference."""
    h = hashlib.blake2b(digest_size=16)
    h.update(repr((grid.m, grid.n, float(grid.cell), tuple(map(float, grid.origin)),
                   float(grid.clearance))).encode())
    for array in (grid.fault, grid.blocked_right, grid.blocked_up, grid.occupied):
        _array_digest(h, array)
    return h.digest()


class GridCache:
    """Bounded, thread-safe LRU of values built from a grid (see the module docstring)."""

    def __init__(self, max_entries: int = DEFAULT_MAX_ENTRIES):
        self.max_entries = int(max_entries)
        self._lock = threading.Lock()
        self._entries: OrderedDict[tuple[bytes, Hashable], object] = OrderedDict()
        self._prints: weakref.WeakKeyDictionary[Grid, bytes] = weakref.WeakKeyDictionary()
        # the grid asked last (weakly) and its fingerprint: one plan asks several times
        self._last: tuple[Callable[[], Grid | None], bytes] = (_no_grid, b"")
        self.hits = 0
        self.misses = 0

    def fingerprint(self, grid: Grid) -> bytes:
        """:func:`grid_fingerprint` of ``grid``, computed once per grid object."""
        last = self._last  # one read: the pair is replaced whole, never changed
        if last[0]() is grid:
            return last[1]
        with self._lock:
            known = self._prints.get(grid)
        if known is None:
            known = grid_fingerprint(grid)
            with self._lock:
                self._prints[grid] = known
        self._last = (weakref.ref(grid), known)
        return known

    def get(self, grid: Grid, key: Hashable, build: Callable[[], T]) -> T:
        """The value cached for ``(grid content, key)``, else ``build()`` (stored)."""
        entry = (self.fingerprint(grid), key)
        with self._lock:
            value = self._entries.get(entry, _ABSENT)
            if value is not _ABSENT:
                self._entries.move_to_end(entry)
                self.hits += 1
                return value  # type: ignore[return-value]
            self.misses += 1
        value = build()
        with self._lock:
            self._entries[entry] = value
            self._entries.move_to_end(entry)
            while len(self._entries) > self.max_entries:
                self._entries.popitem(last=False)
        return value

    def clear(self) -> None:
        """Forget every entry (and the counters)."""
        with self._lock:
            self._entries.clear()
            self._prints = weakref.WeakKeyDictionary()
            self._last = (_no_grid, b"")
            self.hits = self.misses = 0

    def __len__(self) -> int:
        return len(self._entries)


#: the planner's cache of per-grid checkers and grown grids
GRID_CACHE = GridCache()
