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
(:mod:`prfplan.planner.corridor`: no grid copy per test); only the chosen legs get their
corridor grids.

Only grids of at most :data:`~prfplan.planner.defaults.EXACT_LEGS_MAX_NODES` nodes are
handled (:func:`optimal_legs` returns ``None`` above it, or when no exact path exists).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from prfplan.grid.cache import GridCache
from prfplan.grid.exact import ExactReference
from prfplan.grid.lattice import Grid
from prfplan.grid.route import plan_legs
from prfplan.planner.corridor import corridor_faults, hop_widths, merge_hops, snap_walk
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


def _snapped_nodes(grid: Grid, ref: ExactReference, start: Node,
                   goal: Node) -> np.ndarray | None:
    """``start``, the exact path's snapped interior vertices, ``goal`` (no repeats), as
    ``(K, 2)`` int64 nodes.

    Each vertex takes the best of its :func:`snap_candidates` that a monotone path joins
    to the previous snapped node (the best one when none does); one compiled walk
    (:func:`prfplan.planner.corridor.snap_walk`)."""
    xy = grid.node_xy([start, goal])
    path = ref.path(xy[0], xy[1])
    if not path.found:
        return None
    cells = (path.points - np.asarray(grid.origin)) / grid.cell + 0.5
    nodes = snap_walk(grid.fault, grid.blocked_right, grid.blocked_up, cells,
                      start[0], start[1], goal[0], goal[1])
    return nodes if len(nodes) else None


@dataclass(frozen=True, eq=False)
class _Hop:
    """A leg between two nodes: its corridor's segments ``(K, 4)`` int64 rows
    ``(pi, pj, qi, qj)`` and half-width (cells), or ``width`` ``None`` for the full grid."""

    start: Node
    goal: Node
    segments: np.ndarray
    width: float | None


def _corridor_grid(grid: Grid, hop: _Hop) -> Grid:
    """``grid`` with the nodes outside ``hop``'s corridor made faults."""
    if hop.width is None:
        return grid
    fault = corridor_faults(grid.fault, hop.segments, float(hop.width))
    fault.setflags(write=False)  # frozen already: the Grid keeps it without a copy
    return grid.with_fault_array(fault)


def _hops(grid: Grid, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The hops between consecutive ``nodes`` ``(N, 2)``: segments ``(H, 4)`` and widths
    ``(H,)`` (cells; ``-1``: a full-grid hop).  Each pair in the narrowest corridor of
    :data:`WIDTHS` holding a monotone path, else as the Manhattan route legs of the pair
    (:func:`~prfplan.grid.route.plan_legs`, full-grid hops); ``None``: unreachable."""
    widths = hop_widths(grid.fault, grid.blocked_right, grid.blocked_up, nodes, WIDTHS)
    if (widths >= 0).all():
        return np.hstack((nodes[:-1], nodes[1:])), widths
    rows: list[tuple[int, int, int, int]] = []
    out: list[float] = []
    for k, width in enumerate(widths.tolist()):
        (ai, aj), (bi, bj) = nodes[k].tolist(), nodes[k + 1].tolist()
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
    exists or the snapped nodes cannot be joined."""
    ref = exact_reference(grid)
    if ref is None:
        return None
    nodes = _snapped_nodes(grid, ref, start, goal)
    if nodes is None:
        return None
    hops = _hops(grid, nodes)
    if hops is None:
        return None
    segments, widths = hops
    groups = merge_hops(grid.fault, grid.blocked_right, grid.blocked_up, segments, widths)
    legs = []
    for first, last, width in groups.tolist():
        rows = segments[int(first):int(last) + 1]
        hop = _Hop((int(rows[0, 0]), int(rows[0, 1])), (int(rows[-1, 2]), int(rows[-1, 3])),
                   rows, None if width < 0 else width)
        legs.append((hop.start, hop.goal, _corridor_grid(grid, hop)))
    return legs
