"""``legs="optimal"``: cut a pair of route points into monotone legs along the exact
Euclidean shortest path, each leg confined to a corridor around its segment.

1. The exact optimum of a point among the grid's fault squares (the obstacles grown by
   the robot's radius + margin; the occupied cells for a point robot), with the diagonal
   pinches a lattice path cannot pass closed (:func:`pinch_closed`), comes from
   :class:`prfplan.grid.exact.ExactReference` (which counts the outside of the map as
   blocked), cached per grid content
   (:func:`exact_reference`).
2. Each interior vertex of that path sits on a (quarter-)square corner; it is snapped to
   the free node among the nodes around it nearest to a point half a cell out
   along the turn's outward bisector (:func:`snap_candidates`), preferring one that a
   monotone path joins to the previous snapped node.
3. Consecutive snapped nodes are hops.  A hop's corridor is the set of nodes within
   :data:`~prfplan.planner.defaults.CORRIDOR_CELLS` cells of its segment (the other nodes
   become faults for its search), doubled while it holds no monotone path, up to
   :data:`~prfplan.planner.defaults.CORRIDOR_MAX_CELLS`, then the full grid; a hop with
   no monotone path at all (a diagonal pinch the lattice cannot pass) is replaced by
   :func:`prfplan.grid.route.plan_legs` of its two nodes.
4. Consecutive hops are merged greedily while the merged pair still has a monotone path
   inside the union of their corridors (fewer legs, fewer joins).

The snapping and every corridor test run in compiled code on the grid's own arrays
(:mod:`prfplan.planner.corridor`: no grid copy per test; two calls in all when every hop
has a corridor); only the chosen legs get their corridor grids.

Only grids of at most :data:`~prfplan.planner.defaults.EXACT_LEGS_MAX_NODES` nodes are
handled (:func:`optimal_legs` returns ``None`` above it, or when no exact path exists).
"""

from __future__ import annotations

import math

import numpy as np

from prfplan.grid.cache import GridCache
from prfplan.grid.exact import ExactReference
from prfplan.grid.lattice import Grid
from prfplan.grid.route import plan_legs
from prfplan.planner.corridor import corridor_legs, snap_hops
from prfplan.planner.defaults import CORRIDOR_CELLS, CORRIDOR_MAX_CELLS, EXACT_LEGS_MAX_NODES

__all__ = ["clear_cache", "diagonal_pinches", "exact_reference", "obstacle_points",
           "open_reference", "optimal_legs", "pinch_closed", "snap_candidates", "snap_vertex"]

Node = tuple[int, int]

#: Corridor half-widths (cells) tried for a hop, narrowest first: CORRIDOR_CELLS doubled
#: up to CORRIDOR_MAX_CELLS.
WIDTHS = np.array([CORRIDOR_CELLS * 2.0**k for k in range(64)
                   if CORRIDOR_CELLS * 2.0**k <= CORRIDOR_MAX_CELLS])
#: How many grids keep their exact references and obstacle points (least recently used
#: dropped first).
CACHE_SIZE = 8
#: per grid content: ``"closed"`` / ``"open"`` exact references and ``"points"``
_CACHE = GridCache(max_entries=3 * CACHE_SIZE)


def exact_reference(grid: Grid) -> ExactReference | None:
    """The :class:`ExactReference` of ``grid``'s fault squares (``None`` above
    :data:`EXACT_LEGS_MAX_NODES` nodes), built once per grid content and kept in a small
    thread-safe LRU (:class:`~prfplan.grid.cache.GridCache`) of :data:`CACHE_SIZE` grids
    shared by all ``plan()`` calls."""
    if (grid.m + 1) * (grid.n + 1) > EXACT_LEGS_MAX_NODES:
        return None
    half = 0.5 * grid.cell  # pinch_closed doubles the resolution
    return _CACHE.get(grid, "closed", lambda: ExactReference(
        pinch_closed(np.asarray(grid.fault, bool)), half, np.asarray(grid.origin) - 0.5 * half))


def obstacle_points(grid: Grid) -> np.ndarray:
    """One point ``(C, 2)`` (m, a fault square's centre) in each obstacle: each group of
    fault squares joined by edges or corners (8-connected), as a route that cannot pass
    diagonal pinches sees them; cached per grid content like :func:`exact_reference`."""
    def build() -> np.ndarray:
        from scipy import ndimage  # ~0.1 s to import: only smooth point-robot plans use it

        labels, count = ndimage.label(np.asarray(grid.fault, bool), np.ones((3, 3), int))
        flat = labels.ravel()
        _, first = np.unique(flat, return_index=True)
        first = first[flat[first] > 0]
        jj, ii = np.unravel_index(first, labels.shape)
        return grid.node_xy(np.column_stack((ii, jj))) if count else np.zeros((0, 2))

    return _CACHE.get(grid, "points", build)


def open_reference(grid: Grid) -> ExactReference | None:
    """The :class:`ExactReference` of ``grid``'s fault squares as they are (a point may pass
    the shared corner of two diagonally touching squares), ``None`` above
    :data:`EXACT_LEGS_MAX_NODES` nodes; cached like :func:`exact_reference`."""
    if (grid.m + 1) * (grid.n + 1) > EXACT_LEGS_MAX_NODES:
        return None
    return _CACHE.get(grid, "open", lambda: ExactReference(np.asarray(grid.fault, bool),
                                                            grid.cell, grid.origin))


def pinch_closed(fault: np.ndarray) -> np.ndarray:
    """``fault`` ``[j, i]`` at twice the resolution with every diagonal pinch closed.

    A point may pass the single shared corner of two diagonally touching squares, a
    lattice path (and a certified curve) may not; so each such corner gets one blocked
    quarter-square (in one of the two free squares there), joining the pair into one
    obstacle.  The free region shrinks by that quarter-square only."""
    f = np.asarray(fault, bool)
    out = np.kron(f, np.ones((2, 2), bool))
    (jj, ii), (kk, ll) = diagonal_pinches(f)
    out[2 * jj + 1, 2 * ii + 2] = True  # the quarter of square (i+1, j) at the corner
    out[2 * kk + 1, 2 * ll + 1] = True  # the quarter of square (i, j) at the corner
    return out


def diagonal_pinches(fault: np.ndarray) -> tuple[tuple[np.ndarray, np.ndarray],
                                                 tuple[np.ndarray, np.ndarray]]:
    """The diagonal pinches of ``fault`` ``[j, i]`` (bool): indices ``(jj, ii)`` of the
    square corners ``(i + 1, j + 1)`` where squares ``(i, j)`` and ``(i + 1, j + 1)`` are
    blocked and the other two free, then those where ``(i + 1, j)`` and ``(i, j + 1)``
    are."""
    a, b, c, d = fault[:-1, :-1], fault[:-1, 1:], fault[1:, :-1], fault[1:, 1:]
    jj, ii = np.nonzero(a & d & ~b & ~c)
    kk, ll = np.nonzero(b & c & ~a & ~d)
    return (jj, ii), (kk, ll)


def clear_cache() -> None:
    """Forget the cached exact references and obstacle points."""
    _CACHE.clear()


def _unit(v: np.ndarray) -> np.ndarray:
    norm = float(np.hypot(*v))
    return v / norm if norm > 1e-12 else np.zeros(2)


def snap_candidates(fault: np.ndarray, prev: np.ndarray, corner: np.ndarray,
                    nxt: np.ndarray) -> list[Node]:
    """The free nodes within one cell (per axis) of path vertex ``corner`` (cell
    coordinates: node ``(i, j)`` at ``(i + 0.5, j + 0.5)``; the 4 nodes around a square
    corner), best first: nearest to ``corner`` + half a cell along the outward bisector
    of the turn ``prev -> corner -> nxt`` (its outer side)."""
    out = _unit(_unit(corner - prev) - _unit(nxt - corner))
    target = corner + 0.5 * out
    h, w = fault.shape
    cols = range(max(0, math.ceil(corner[0] - 1.5)), min(w - 1, math.floor(corner[0] + 0.5)) + 1)
    rows = range(max(0, math.ceil(corner[1] - 1.5)), min(h - 1, math.floor(corner[1] + 0.5)) + 1)
    free = [(i, j) for j in rows for i in cols if not fault[j, i]]
    return sorted(free, key=lambda n: float(np.hypot(n[0] + 0.5 - target[0],
                                                     n[1] + 0.5 - target[1])))


def snap_vertex(fault: np.ndarray, prev: np.ndarray, corner: np.ndarray,
                nxt: np.ndarray) -> Node | None:
    """The best of :func:`snap_candidates` (``None`` when all four nodes are faults)."""
    free = snap_candidates(fault, prev, corner, nxt)
    return free[0] if free else None


def _snapped_hops(grid: Grid, ref: ExactReference, start: Node,
                  goal: Node) -> tuple[np.ndarray, np.ndarray, bool] | None:
    """The hops between ``start``, the exact path's snapped interior vertices and
    ``goal`` (no repeats): segments ``(H, 4)`` int64, widths ``(H,)`` (cells; ``-1``: no
    corridor of :data:`WIDTHS` holds a monotone path) and whether every hop has a width.

    Each vertex takes the best of its :func:`snap_candidates` that a monotone path joins
    to the previous snapped node (the best one when none does); each hop the narrowest
    corridor holding a monotone path; one compiled call
    (:func:`prfplan.planner.corridor.snap_hops`).  ``None``: no exact path, or a vertex
    without a free node around it."""
    (si, sj), (gi, gj) = start, goal
    cell = grid.cell
    ox, oy = grid.origin
    # the nodes' world points as Grid.node_xy places them: origin + node * cell
    path = ref.path((ox + si * cell, oy + sj * cell), (ox + gi * cell, oy + gj * cell))
    if not path.found:
        return None
    segments, widths, all_found = snap_hops(
        grid.fault, grid.blocked_right, grid.blocked_up, path.points, float(ox), float(oy),
        float(cell), si, sj, gi, gj, WIDTHS)
    return (segments, widths, all_found) if len(segments) else None


def _route_hops(grid: Grid, segments: np.ndarray,
                widths: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """``segments`` / ``widths`` with each hop of width ``-1`` replaced by the Manhattan
    route legs of its two nodes (:func:`~prfplan.grid.route.plan_legs`, full-grid hops);
    ``None``: unreachable."""
    rows: list[tuple[int, int, int, int]] = []
    out: list[float] = []
    for (ai, aj, bi, bj), width in zip(segments.tolist(), widths.tolist(), strict=True):
        pairs = [((ai, aj), (bi, bj))] if width >= 0 else plan_legs(grid, (ai, aj), (bi, bj))
        if pairs is None:
            return None
        rows.extend((p[0], p[1], q[0], q[1]) for p, q in pairs)
        out.extend([width] * len(pairs))
    return np.array(rows, np.int64).reshape(-1, 4), np.array(out)


def optimal_legs(grid: Grid, start: Node, goal: Node) -> list[tuple[Node, Node, Grid]] | None:
    """Monotone legs ``(a, b, leg_grid)`` from free node ``start`` to free node ``goal``
    along the exact Euclidean optimum (module docstring); ``leg_grid`` is ``grid`` with
    the nodes outside the leg's corridor made faults (``grid`` itself for a full-grid
    leg).  ``None`` when the grid is too large for the exact optimum, no exact path
    exists or the snapped nodes cannot be joined.

    The hops come from :func:`_snapped_hops` (in the narrowest corridor of
    :data:`WIDTHS` holding a monotone path, else as :func:`_route_hops`); they are merged
    and each leg's corridor faults made in one compiled call
    (:func:`prfplan.planner.corridor.corridor_legs`)."""
    ref = exact_reference(grid)
    if ref is None:
        return None
    hops = _snapped_hops(grid, ref, (int(start[0]), int(start[1])),
                         (int(goal[0]), int(goal[1])))
    if hops is None:
        return None
    segments, widths, all_found = hops
    if not all_found:
        routed = _route_hops(grid, segments, widths)
        if routed is None:
            return None
        segments, widths = routed
    groups, faults = corridor_legs(grid.fault, grid.blocked_right, grid.blocked_up, segments,
                                   widths)
    faults.setflags(write=False)  # frozen: each leg's Grid keeps its view without a copy
    rows = segments.tolist()
    legs = []
    for g, (first, last, width) in enumerate(groups.tolist()):
        a, b = rows[int(first)], rows[int(last)]
        leg_grid = grid if width < 0 else grid.with_fault_array(faults[g])
        legs.append(((a[0], a[1]), (b[2], b[3]), leg_grid))
    return legs
