"""V-PRF: the vertex matrix in the paper's page form, and the sorted optimum-paths vector.

Page convention
---------------
Engines are ``[i_n ... i_1]`` (outermost first).  The V-PRF matrix is printed as pages of
ragged rows:

* **rows** are indexed by ``i2`` and **columns** by ``i1`` (1-based, both starting at 1);
* **pages** are indexed by the outer engines ``(i_n, ..., i_3)`` taken in PRF
  (lexicographic) order.  For ``n = 3`` page ``k`` is ``i3 = k``, so
  ``pages[k-1][r][c] == V(r+1, c+1, k)`` is exactly the paper's ``V(i2, i1, i3)``
  (Fig. 13, 35 entries for the 4x3 grid).
* A page whose outer engines leave ``r = m - sum_{k>=3}(i_k - 1)`` Right moves has
  ``r + 1`` rows; row ``i2`` has ``r - i2 + 2`` entries (``i1 = 1 .. r - i2 + 2``).
  The pages of an ``m`` x ``n`` grid (``n >= 2``) correspond one to one to the paths of the
  ``m`` x ``(n - 2)`` grid, in the same order.
* ``n = 2``: a single page, rows ``i2``, columns ``i1`` (3x2: ``[[1,3,3,2],[2,4,3],[2,3],[1]]``,
  Table II read row by row).  ``n = 1``: a single page with a single row (``i1 = 1 .. m+1``).
  ``n = 0``: a single page ``[[0]]`` (the one straight path).
* Entries are the vertex counts (:mod:`prfplan.ranking.vertices`) as Python ints, or
  ``None`` where the path is infeasible (the paper's ``X``).

Flattening the pages (page by page, row by row) gives the paths in PRF order: the entry
of rank ``k`` (0-based) is the ``k``-th entry.

Sorted optimum-paths vector
---------------------------
:func:`sorted_paths`: the feasible paths only, by **vertices descending**, ties by **PRF
index ascending** (a stable sort of the PRF order).

Everything streams through :func:`prfplan.engine.enumerate.iter_path_chunks`; results that
hold one entry per path are guarded by ``max_paths`` (:class:`~prfplan.errors.LimitError`).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from math import comb

import numpy as np

from prfplan.engine.codes import MOVES_DTYPE, moves_from_engines
from prfplan.engine.count import check_count
from prfplan.engine.enumerate import (
    DEFAULT_CHUNK_SIZE,
    DEFAULT_MAX_PATHS,
    ENGINE_DTYPE,
    FeasibilityChecker,
    check_enumeration_limit,
    check_lattice,
    iter_path_chunks,
)
from prfplan.errors import InputError
from prfplan.grid.lattice import Lattice
from prfplan.ranking.vertices import VERTEX_DTYPE, vertex_counts_unchecked

Pages = list[list[list[int | None]]]


@dataclass(frozen=True, eq=False)
class PathValues:
    """Vertices and feasibility of every path of a lattice, in PRF order.

    ``vertices`` ``(P,)`` int32 and ``feasible`` ``(P,)`` bool, entry ``k`` = rank ``k``;
    ``feasible_engines`` ``(K, n)`` int32 are the engines of the feasible paths in PRF order.
    """

    m: int
    n: int
    vertices: np.ndarray
    feasible: np.ndarray
    feasible_engines: np.ndarray


@dataclass(frozen=True, eq=False)
class SortedPaths:
    """The sorted optimum-paths vector: feasible paths, best (most vertices) first.

    ``ranks`` ``(K,)`` int64 are 0-based PRF ranks (paper index = rank + 1),
    ``vertices`` ``(K,)`` int32, ``engines`` ``(K, n)`` int32, all in sorted order:
    vertices descending, ties by rank ascending.
    """

    m: int
    n: int
    ranks: np.ndarray
    vertices: np.ndarray
    engines: np.ndarray

    def __len__(self) -> int:
        return int(self.ranks.shape[0])

    @property
    def indices(self) -> np.ndarray:
        """1-based paper indices ``(K,)`` int64."""
        return self.ranks + 1

    def engine(self, k: int) -> tuple[int, ...]:
        """Engine of the ``k``-th best path (0-based position in the vector)."""
        return tuple(int(v) for v in self.engines[k])

    def moves(self) -> np.ndarray:
        """Moves ``(K, m + n)`` uint8 of all paths of the vector, in sorted order."""
        return moves_from_engines(self.engines, self.m)

    def to_json(self) -> list[dict]:
        """``[{"index", "engine", "vertices"}, ...]`` best first (SPEC §3 ``vprf --json``)."""
        return [
            {"index": i, "engine": e, "vertices": v}
            for i, e, v in zip(self.indices.tolist(), self.engines.tolist(),
                               self.vertices.tolist(), strict=True)
        ]


# ---------------------------------------------------------------------- scanning
def scan_paths(lattice: Lattice, max_paths=DEFAULT_MAX_PATHS,
               chunk_size=DEFAULT_CHUNK_SIZE) -> PathValues:
    """Vertices and feasibility of every path of ``lattice`` (one streamed pass).

    Raises :class:`~prfplan.errors.LimitError` if the grid has more than ``max_paths``
    paths (``None``: no limit).
    """
    lattice = check_lattice(lattice)
    m, n = lattice.m, lattice.n
    check_enumeration_limit(m, n, max_paths)
    feasible_of = FeasibilityChecker(lattice)
    verts, feas, engs = [], [], []
    for chunk in iter_path_chunks(m, n, chunk_size=chunk_size):
        ok = feasible_of(chunk.moves)
        verts.append(vertex_counts_unchecked(chunk.moves))
        feas.append(ok)
        engs.append(chunk.engines if ok.all() else chunk.engines[ok])
    return PathValues(
        m,
        n,
        np.concatenate(verts).astype(VERTEX_DTYPE, copy=False),
        np.concatenate(feas),
        np.concatenate(engs) if engs else np.zeros((0, n), ENGINE_DTYPE),
    )


def _page_budgets(m: int, n: int) -> Iterator[np.ndarray]:
    """Right moves ``r`` left to (i2, i1) by each page's outer engines, in page order."""
    if n < 2:
        yield np.asarray([m], dtype=np.int64)
        return
    for chunk in iter_path_chunks(m, n - 2):
        yield m - (chunk.engines.sum(axis=1, dtype=np.int64) - (n - 2))


def pages_from_values(values, m, n) -> Pages:
    """Arrange per-path entries (any sequence in PRF order, length ``C(m+n, n)``) as pages."""
    m, n = check_count(m, "m"), check_count(n, "n")
    values = list(values)
    total = comb(m + n, n)
    if len(values) != total:
        raise InputError(f"values: expected {total} entries (one per path of the {m}x{n} "
                         f"grid), found {len(values)}")
    if n < 2:  # n = 1: one row over i1; n = 0: the single straight path
        return [[values]]
    pages: Pages = []
    pos = 0
    for budgets in _page_budgets(m, n):
        for r in budgets.tolist():
            rows = []
            for i2 in range(1, r + 2):
                width = r - i2 + 2
                rows.append(values[pos:pos + width])
                pos += width
            pages.append(rows)
    return pages


def _entries(values: PathValues) -> list:
    obj = values.vertices.astype(object)
    obj[~values.feasible] = None
    return obj.tolist()


def vprf_pages(lattice: Lattice, max_paths=DEFAULT_MAX_PATHS) -> Pages:
    """The V-PRF matrix of ``lattice`` as ragged pages (see the module docstring).

    ``pages[k][r][c]`` is the vertex count of the path with outer engines of page ``k``
    (0-based, PRF order), ``i2 = r + 1``, ``i1 = c + 1``; ``None`` if infeasible.
    """
    values = scan_paths(lattice, max_paths)
    return pages_from_values(_entries(values), values.m, values.n)


def sort_values(values: PathValues) -> SortedPaths:
    """The sorted optimum-paths vector of precomputed :class:`PathValues`."""
    ranks = np.flatnonzero(values.feasible).astype(np.int64)
    verts = values.vertices[values.feasible]
    order = np.argsort(-verts.astype(np.int64), kind="stable")  # ranks already ascending
    return SortedPaths(values.m, values.n, ranks[order], verts[order],
                       values.feasible_engines[order])


def sorted_paths(lattice: Lattice, max_paths=DEFAULT_MAX_PATHS) -> SortedPaths:
    """Feasible paths of ``lattice`` by vertices descending, ties by PRF index ascending."""
    return sort_values(scan_paths(lattice, max_paths))


def vprf_json(lattice: Lattice, max_paths=DEFAULT_MAX_PATHS) -> dict:
    """``{"m", "n", "pages", "sorted"}`` exactly as ``prfplan vprf --json`` (SPEC §3).

    ``pages[k-1][r][c]`` is ``V(r+1, c+1, k)`` (``None`` -> JSON ``null`` if infeasible);
    ``sorted`` is ``[{"index", "engine", "vertices"}, ...]``, best first.
    """
    values = scan_paths(lattice, max_paths)
    return {
        "m": values.m,
        "n": values.n,
        "pages": pages_from_values(_entries(values), values.m, values.n),
        "sorted": sort_values(values).to_json(),
    }


def format_pages(pages: Pages, infeasible: str = "X") -> str:
    """Plain-text pages ``V(:,:,k)`` with ``infeasible`` for ``None`` entries."""
    out = []
    for k, page in enumerate(pages, start=1):
        out.append(f"V(:,:,{k})")
        cells = [[infeasible if v is None else str(v) for v in row] for row in page]
        width = max((len(c) for row in cells for c in row), default=1)
        out.extend(" ".join(c.rjust(width) for c in row) for row in cells)
    return "\n".join(out)


# ---------------------------------------------------------------------- path records
def iter_path_records(lattice: Lattice, start=0, stop=None,
                      chunk_size=DEFAULT_CHUNK_SIZE) -> Iterator[dict]:
    """Yield ``{"index", "moves", "engine", "vertices", "feasible"}`` per path in PRF order.

    The record of ``prfplan paths --json`` (``index`` 1-based, ``moves`` a 0/1 string,
    ``engine`` a list of ints).  Streams; applies no limit.
    """
    lattice = check_lattice(lattice)
    feasible_of = FeasibilityChecker(lattice)
    width = lattice.m + lattice.n
    for chunk in iter_path_chunks(lattice.m, lattice.n, chunk_size=chunk_size,
                                  start=start, stop=stop):
        text = (chunk.moves + MOVES_DTYPE(ord("0"))).tobytes().decode("ascii")
        verts = vertex_counts_unchecked(chunk.moves).tolist()
        ok = feasible_of(chunk.moves).tolist()
        engines = chunk.engines.tolist()
        base = chunk.first_rank + 1
        for r in range(len(chunk)):
            yield {
                "index": base + r,
                "moves": text[r * width:(r + 1) * width],
                "engine": engines[r],
                "vertices": verts[r],
                "feasible": ok[r],
            }


def paths_json(lattice: Lattice, max_paths=DEFAULT_MAX_PATHS) -> list[dict]:
    """The ``prfplan paths --json`` list (limit-checked :func:`iter_path_records`)."""
    lattice = check_lattice(lattice)
    check_enumeration_limit(lattice.m, lattice.n, max_paths)
    return list(iter_path_records(lattice))


__all__ = [
    "Pages",
    "PathValues",
    "SortedPaths",
    "scan_paths",
    "pages_from_values",
    "vprf_pages",
    "sort_values",
    "sorted_paths",
    "vprf_json",
    "format_pages",
    "iter_path_records",
    "paths_json",
]
