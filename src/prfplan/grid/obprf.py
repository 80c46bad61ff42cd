"""OB-PRF (paper section IV.A): locate obstacles on the grid as fault nodes and blocked edges.

Collision rule (docs/ARCHITECTURE.md): with required clearance ``c = radius + margin`` a
node is a *fault node* iff its distance to an obstacle is ``< c`` (for ``c == 0``: iff it
lies in the obstacle's open interior); an edge -- the segment between two neighbouring
nodes -- is *blocked* iff its distance to an obstacle is ``< c`` (for ``c == 0``: iff it
meets the interior), even when both its nodes are free.  Every edge touching a fault node
is therefore blocked too.

Distances are exact: circles analytically, rectangles analytically (grid edges are
axis-aligned), polygons with shapely 2.  Each obstacle is only tested against the window of
nodes and edges inside its bounding box grown by ``c`` (a regular grid makes that window a
pair of index ranges), so the cost is proportional to the area the obstacles cover.
"""

from __future__ import annotations

import numpy as np

from prfplan.errors import InputError, non_negative_metres
from prfplan.grid.lattice import Grid
from prfplan.world.obstacles import select_obstacles
from prfplan.world.scenario import GridSpec, Scenario


def _geometry(spec) -> tuple[int, int, float, tuple[float, float], Grid | None]:
    """``(m, n, cell, origin, base_grid)`` from a GridSpec, Grid, Scenario or tuple."""
    if isinstance(spec, Scenario):
        spec = spec.grid
    if isinstance(spec, GridSpec):
        return spec.m, spec.n, spec.cell, spec.origin, None
    if isinstance(spec, Grid):
        return spec.m, spec.n, spec.cell, spec.origin, spec
    try:
        m, n, cell, origin = spec
    except (TypeError, ValueError):
        raise InputError(
            f"spec: expected a GridSpec, a Grid or (m, n, cell, origin), found {spec!r}"
        ) from None
    g = Grid(m, n, cell, origin)  # validates
    return g.m, g.n, g.cell, g.origin, None


def _clearance(clearance) -> float:
    return non_negative_metres(clearance, "clearance")


def _window(coords: np.ndarray, lo: float, hi: float, pad: float) -> tuple[int, int]:
    """Index range ``[a, b)`` of sorted ``coords`` in ``[lo - pad, hi + pad]`` (grown a hair)."""
    slack = 1e-9 * max(1.0, abs(lo), abs(hi), pad)
    a = int(np.searchsorted(coords, lo - pad - slack, side="left"))
    b = int(np.searchsorted(coords, hi + pad + slack, side="right"))
    return a, b


def _edge_hits(obstacle, da, db, ia, ib, a, b, c: float, length: float) -> np.ndarray:
    """Blocked flags of edges ``a``-``b`` given their end-node distances ``da``, ``db``.

    ``ia`` / ``ib``: end nodes in the open interior.  The distance along an edge is at least
    ``(da + db - length) / 2`` (distance is 1-Lipschitz), so only edges near the obstacle's
    boundary need the exact segment test.
    """
    tol = 1e-9 * max(1.0, length, c)
    lower = 0.5 * (da + db - length)
    if c > 0:
        hit = (da < c) | (db < c)
        unsure = ~hit & (lower < c + tol)
        if unsure.any():
            hit[unsure] = obstacle.segment_distance(a[unsure], b[unsure]) < c
    else:
        hit = ia | ib
        unsure = ~hit & (lower <= tol)
        if unsure.any():
            hit[unsure] = obstacle.segment_meets_interior(a[unsure], b[unsure])
    return hit


def obstacle_masks(obstacle, xs: np.ndarray, ys: np.ndarray, clearance: float):
    """Fault / blocked masks of one obstacle on a grid with node coordinates ``xs``, ``ys``.

    Returns ``None`` when the obstacle cannot reach any node or edge, else
    ``((j0, j1, i0, i1), fault, blocked_right, blocked_up)``: the node window (array slice
    ``[j0:j1, i0:i1]``) and the masks of its nodes, of the right edges ``[j0:j1, i0:i1-1]``
    and of the up edges ``[j0:j1-1, i0:i1]``.
    """
    c = clearance
    x0, y0, x1, y1 = obstacle.bounds
    i0, i1 = _window(xs, x0, x1, c)
    j0, j1 = _window(ys, y0, y1, c)
    # grow by one node so that every edge that can be hit has both ends in the window
    i0, i1 = max(i0 - 1, 0), min(i1 + 1, len(xs))
    j0, j1 = max(j0 - 1, 0), min(j1 + 1, len(ys))
    if i0 >= i1 or j0 >= j1:
        return None
    X, Y = np.meshgrid(xs[i0:i1], ys[j0:j1])
    P = np.stack((X, Y), axis=-1)  # (rows, cols, 2)
    D = obstacle.distance(P.reshape(-1, 2)).reshape(X.shape)
    inside = D == 0
    if inside.any():
        inside[inside] = obstacle.contains(P[inside])
    fault = D < c if c > 0 else inside
    length = float(xs[1] - xs[0]) if len(xs) > 1 else float(ys[1] - ys[0]) if len(ys) > 1 else 0
    right = _edge_hits(obstacle, D[:, :-1].ravel(), D[:, 1:].ravel(), inside[:, :-1].ravel(),
                       inside[:, 1:].ravel(), P[:, :-1].reshape(-1, 2), P[:, 1:].reshape(-1, 2),
                       c, length).reshape(D.shape[0], D.shape[1] - 1)
    up = _edge_hits(obstacle, D[:-1].ravel(), D[1:].ravel(), inside[:-1].ravel(),
                    inside[1:].ravel(), P[:-1].reshape(-1, 2), P[1:].reshape(-1, 2),
                    c, length).reshape(D.shape[0] - 1, D.shape[1])
    return (j0, j1, i0, i1), fault, right, up


def grid_from_obstacles(spec, obstacles, clearance=0.0, *, at_time: float | None = 0.0,
                        include_hidden: bool = False) -> Grid:
    """OB-PRF: the :class:`Grid` whose fault nodes and blocked edges come from ``obstacles``.

    ``spec`` is a :class:`~prfplan.world.scenario.GridSpec`, a :class:`Scenario` (its grid),
    a ``(m, n, cell, origin)`` tuple, or a :class:`Grid` -- whose existing ``fault``,
    ``blocked_*`` and ``occupied`` arrays are kept and OR-ed with the obstacles' (e.g. a map
    already inflated).  ``clearance`` (m, or anything with a ``.clearance`` such as a
    ``Robot``) is the radius + margin.  Obstacles that are ``hidden`` (unless
    ``include_hidden``) or not active at ``at_time`` (s; ``None`` ignores timing) are
    skipped.  The result's ``clearance`` is ``clearance``.
    """
    m, n, cell, origin, base = _geometry(spec)
    c = _clearance(clearance)
    active = select_obstacles(obstacles, at_time=at_time, include_hidden=include_hidden)
    if base is not None:
        fault = base.fault.copy()
        right = base.blocked_right.copy()
        up = base.blocked_up.copy()
        occupied = base.occupied
    else:
        fault = np.zeros((n + 1, m + 1), bool)
        right = np.zeros((n + 1, m), bool)
        up = np.zeros((n, m + 1), bool)
        occupied = None
    # Same arithmetic as Grid.node_xy: origin + index * cell.
    xs = origin[0] + np.arange(m + 1, dtype=float) * cell
    ys = origin[1] + np.arange(n + 1, dtype=float) * cell
    for ob in active:
        res = obstacle_masks(ob, xs, ys, c)
        if res is None:
            continue
        (j0, j1, i0, i1), f, r, u = res
        fault[j0:j1, i0:i1] |= f
        right[j0:j1, i0:i1 - 1] |= r
        up[j0:j1 - 1, i0:i1] |= u
    return Grid(m, n, cell, origin, fault, right, up, occupied, c)


def grid_from_scenario(scenario: Scenario, *, at_time: float | None = 0.0,
                       include_hidden: bool = False, clearance=None) -> Grid:
    """OB-PRF for a scenario's grid, obstacles and robot clearance (``map`` not included)."""
    if not isinstance(scenario, Scenario):
        raise InputError(f"scenario: expected a Scenario, found {scenario!r}")
    c = scenario.robot.clearance if clearance is None else clearance
    return grid_from_obstacles(scenario.grid, scenario.obstacles, c, at_time=at_time,
                               include_hidden=include_hidden)
