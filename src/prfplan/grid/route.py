"""Anywhere: plan between any two nodes by splitting a grid route into monotone legs.

PRF plans *monotone* lattice paths (one direction pair per problem).  When no monotone
path joins ``start`` and ``goal`` -- a wall across their box -- the planner:

1. finds a 4-connected route over free nodes and open edges with
   :func:`scipy.sparse.csgraph.breadth_first_order` (:func:`find_route`);
2. cuts it greedily into maximal pieces monotone in both axes (:func:`split_monotone`);
   each piece lies inside its own start/goal box, so each piece *is* a feasible monotone
   path of that box, i.e. every leg is a solvable PRF problem in its own direction pair;
3. merges consecutive pieces greedily while the merged start/goal pair still has a
   monotone path somewhere in the grid (not just along the route), to use few legs
   (:func:`plan_legs`).

Why a 4-connected BFS (Manhattan-shortest) route.  A 4-connected route of ``L`` steps
from ``start`` to ``goal`` satisfies ``L = |di| + |dj| + 2 B`` where ``B`` is the number
of steps taken *against* the overall direction, so a Manhattan-shortest route minimises
the total back-tracking -- the only thing that ever forces a new leg -- and in any
obstacle-free rectangle it is already monotone.  It uses only free nodes and open edges by
construction, so no conversion is needed (an 8-connected path would have to be turned
into 4-connected steps around corners that may be blocked, and approximates a Euclidean
geodesic, which is no more monotone).  The greedy merge then removes the cuts that the
particular shortest route made needlessly.  The result is not always the fewest legs: the
shortest route can commit to a side of an obstacle that costs an extra leg (~2% of
connected random 4..13-node grids with 30% faults; on 1000 x 1000 grids with 20-30% random
faults it is usually far off, e.g. 49 route legs where 2 suffice).  :func:`plan_legs`
therefore checks the route's leg count against the exact minimum and falls back to it.

Exact minimum (:func:`min_monotone_legs`).  Monotone reachability from a *set* of nodes
in one direction pair is one compiled DP sweep (a node is reached when it is in the set,
or free and reached from its predecessor along the pair's x or y step over an open edge).
Layer 0 is ``{start}``; layer ``k + 1`` is the union of the four sweeps of layer ``k``, so
layer ``k`` holds exactly the nodes reachable by at most ``k`` monotone legs, and the
minimum leg count ``L`` is the first layer holding ``goal`` (stored as one ``level`` array:
the first layer of each node).  The legs are rebuilt backwards: a backward sweep from the
current target in each reversed pair gives the nodes from which it is monotone-reachable;
among those in layer ``L - 1`` the junction minimising BFS distance from ``start`` plus
Manhattan distance to the target is taken, and the search recurses on it with ``L - 1``.

Why scipy.sparse.csgraph: it is already a dependency, and unlike image-based cost-map
searches (``skimage.graph.MCP``, ``pyastar2d``), which only weight *cells*, a sparse graph
represents blocked *edges* (``blocked_right`` / ``blocked_up``) exactly.  The CSR matrix
is filled by one compiled pass (no COO sort); on 1000 x 1000 nodes building it takes about
10 ms and the BFS about 15-20 ms.

Monotone feasibility (:func:`monotone_path_exists` and the merge) is a compiled
reachability sweep over the start's quadrant; it stops as soon as a row has no reachable
node, so its cost is the size of the reachable region, not of the box.

Conventions (``docs/ARCHITECTURE.md``): node ``(i, j)``, arrays ``[row=j, col=i]``,
``blocked_right[j, i]`` = edge ``(i, j)-(i+1, j)``, ``blocked_up[j, i]`` = edge
``(i, j)-(i, j+1)``; edges are undirected.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from prfplan.errors import InputError
from prfplan.grid.lattice import Grid

__all__ = [
    "monotone_path_exists",
    "find_route",
    "split_monotone",
    "plan_legs",
    "min_monotone_legs",
]

Node = tuple[int, int]

_QUADRANTS = ((1, 1), (-1, 1), (1, -1), (-1, -1))


# --------------------------------------------------------------------------- checks


def _check_grid(grid) -> Grid:
    if not isinstance(grid, Grid):
        raise InputError(f"grid: expected a prfplan.grid.Grid, found {type(grid).__name__}")
    return grid


def _check_node(grid: Grid, node, name: str) -> Node:
    try:
        a = np.asarray(node)
        ok = a.shape == (2,) and np.issubdtype(a.dtype, np.integer)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InputError(f"{name}: expected an integer node (i, j), found {node!r}")
    i, j = int(a[0]), int(a[1])
    if not (0 <= i <= grid.m and 0 <= j <= grid.n):
        raise InputError(
            f"{name}: expected 0 <= i <= {grid.m} and 0 <= j <= {grid.n}, found ({i}, {j})"
        )
    return i, j


# --------------------------------------------------------------------------- kernel


@njit(cache=True, nogil=True)
def near_segment(i, j, pi, pj, qi, qj, width):  # pragma: no cover - compiled
    """Whether node ``(i, j)`` lies within ``width`` cells of the node segment ``p -> q``
    (projection parameter clipped to ``[0, 1]``, then ``hypot`` of the offset)."""
    p0, p1 = float(pi), float(pj)
    d0, d1 = float(qi) - p0, float(qj) - p1
    span = d0 * d0 + d1 * d1
    x, y = float(i) - p0, float(j) - p1
    t = 0.0
    if span != 0.0:
        t = min(max((x * d0 + y * d1) / span, 0.0), 1.0)
    return math.hypot(x - t * d0, y - t * d1) <= width


@njit(cache=True, nogil=True)
def in_corridor(i, j, segments, pad, width):  # pragma: no cover - compiled
    """Whether node ``(i, j)`` is within ``width`` cells of one of the node ``segments``
    ``(K, 4)`` rows ``(pi, pj, qi, qj)`` (``pad = ceil(width)``: boxes tested first)."""
    for k in range(segments.shape[0]):
        pi, pj, qi, qj = segments[k, 0], segments[k, 1], segments[k, 2], segments[k, 3]
        if i < min(pi, qi) - pad or i > max(pi, qi) + pad:
            continue
        if j < min(pj, qj) - pad or j > max(pj, qj) + pad:
            continue
        if near_segment(i, j, pi, pj, qi, qj, width):
            return True
    return False


@njit(cache=True, nogil=True)
def sweep_row(fault, br, bu, i0, j0, sx, sy, na, b, prev, row, lo_prev, hi_prev,
              segments, pad, width):  # pragma: no cover - compiled
    """Row ``b`` of a monotone reachability sweep from node ``(i0, j0)`` (steps ``+sx`` in
    i, ``+sy`` in j) into ``row`` ``(na+1,)`` bool (cleared here) from the previous row
    ``prev`` and its first / last reachable columns; returns this row's ``(lo, hi)``
    (``lo < 0``: none reachable).  Only free nodes within the corridor ``segments`` /
    ``width`` count (``width < 0``: no corridor).

    Row ``b`` can only be entered from row ``b-1`` at columns >= its first reachable
    column; beyond its last reachable column only moves along the row remain, so the scan
    stops at the first unreachable node there."""
    j = j0 + sy * b
    ej = j - 1 if sy > 0 else j  # blocked_up row of the edge (row b-1) -> (row b)
    lo = -1
    hi = -1
    row[:] = False
    for a in range(lo_prev, na + 1):
        i = i0 + sx * a
        ok = False
        if b == 0 and a == 0:
            ok = True
        elif not fault[j, i] and (width < 0 or in_corridor(i, j, segments, pad, width)):
            ei = i - 1 if sx > 0 else i  # blocked_right col of the edge (col a-1) -> (col a)
            if a > 0 and row[a - 1] and not br[j, ei]:
                ok = True
            elif b > 0 and prev[a] and not bu[ej, i]:
                ok = True
        if ok:
            row[a] = True
            if lo < 0:
                lo = a
            hi = a
        elif a >= hi_prev:
            break
    return lo, hi



@njit(cache=True, nogil=True)
def _reach_quadrant(fault, br, bu, i0, j0, sx, sy, na, nb):  # pragma: no cover - compiled
    """Monotone reachability from grid node ``(i0, j0)`` with steps ``+sx`` in i, ``+sy`` in j.

    Returns ``R[b, a]`` (bool, ``(nb+1, na+1)``): local node ``(a, b)`` = grid node
    ``(i0 + sx a, j0 + sy b)`` is reachable by a monotone path over free nodes and open
    edges (row by row, :func:`sweep_row`; the sweep stops at the first row with no
    reachable node).
    """
    reach = np.zeros((nb + 1, na + 1), np.bool_)
    if fault[j0, i0]:
        return reach
    segments = np.zeros((0, 4), np.int64)
    lo_prev = 0
    hi_prev = -1
    for b in range(nb + 1):
        lo, hi = sweep_row(fault, br, bu, i0, j0, sx, sy, na, b, reach[b - 1 if b else 0],
                           reach[b], lo_prev, hi_prev, segments, 0, -1.0)
        if lo < 0:
            break
        lo_prev = lo
        hi_prev = hi
    return reach


def _reach(grid: Grid, start: Node, sx: int, sy: int, na: int, nb: int) -> np.ndarray:
    return _reach_quadrant(
        grid.fault, grid.blocked_right, grid.blocked_up,
        start[0], start[1], sx, sy, na, nb,
    )


# --------------------------------------------------------------------------- API


def monotone_path_exists(grid: Grid, start, goal) -> bool:
    """Whether a monotone path (one direction pair) joins grid nodes ``start`` and ``goal``.

    Same answer as ``prfplan.engine.dp.best_path(frame_for(start, goal).lattice(grid)) is
    not None``, by a compiled forward reachability sweep that stops once a row of the box
    is unreachable.  ``False`` when ``start`` or ``goal`` is a fault node.
    """
    grid = _check_grid(grid)
    s = _check_node(grid, start, "start")
    g = _check_node(grid, goal, "goal")
    if grid.fault[s[1], s[0]] or grid.fault[g[1], g[0]]:
        return False
    sx = 1 if g[0] >= s[0] else -1
    sy = 1 if g[1] >= s[1] else -1
    na, nb = abs(g[0] - s[0]), abs(g[1] - s[1])
    return bool(_reach(grid, s, sx, sy, na, nb)[nb, na])


@njit(cache=True, nogil=True)
def _csr_arrays(fault, br, bu, indptr, indices):  # pragma: no cover - compiled
    """Fill CSR ``indptr`` / ``indices`` of the 4-connected free-node graph; returns nnz.

    Node id ``j*W + i``; each row lists its open neighbours in increasing id order
    (down ``-W``, left ``-1``, right ``+1``, up ``+W``), as CSR requires.
    """
    H, W = fault.shape
    k = 0
    indptr[0] = 0
    for j in range(H):
        for i in range(W):
            v = j * W + i
            if not fault[j, i]:
                if j > 0 and not bu[j - 1, i] and not fault[j - 1, i]:
                    indices[k] = v - W
                    k += 1
                if i > 0 and not br[j, i - 1] and not fault[j, i - 1]:
                    indices[k] = v - 1
                    k += 1
                if i < W - 1 and not br[j, i] and not fault[j, i + 1]:
                    indices[k] = v + 1
                    k += 1
                if j < H - 1 and not bu[j, i] and not fault[j + 1, i]:
                    indices[k] = v + W
                    k += 1
            indptr[v + 1] = k
    return k


def _csr_graph(grid: Grid) -> Any:
    """The undirected 4-connected graph of free nodes and open edges, node id ``j*(m+1)+i``,
    as a symmetric scipy CSR matrix of unit weights (built by one compiled pass, no COO
    sort); the reference graph of :func:`_bfs` (scipy is imported here, not at start-up)."""
    from scipy.sparse import csr_matrix

    N = (grid.m + 1) * (grid.n + 1)
    itype = np.int32 if 4 * N < 2**31 else np.int64
    indptr = np.empty(N + 1, itype)
    indices = np.empty(4 * N, itype)
    nnz = int(_csr_arrays(grid.fault, grid.blocked_right, grid.blocked_up, indptr, indices))
    data = np.ones(nnz, np.float64)
    return csr_matrix((data, indices[:nnz], indptr), shape=(N, N))


@njit(cache=True, nogil=True)
def _bfs_kernel(fault, br, bu, sid):  # pragma: no cover - compiled
    """FIFO breadth-first search of the 4-connected free-node graph from node id ``sid``.

    Neighbours are visited in increasing id order (down, left, right, up), exactly the
    row order of :func:`_csr_arrays`, so ``(order, predecessors)`` equal those of
    :func:`scipy.sparse.csgraph.breadth_first_order` on :func:`_csr_graph` (``-9999``
    where unreached and at the root), without building the graph.
    """
    H, W = fault.shape
    N = H * W
    pred = np.full(N, _NULL_PRED, np.int32)
    seen = np.zeros(N, np.bool_)
    order = np.empty(N, np.int32)
    order[0] = sid
    seen[sid] = True
    head, tail = 0, 1
    while head < tail:
        v = order[head]
        head += 1
        j, i = v // W, v % W
        if j > 0 and not bu[j - 1, i] and not fault[j - 1, i] and not seen[v - W]:
            seen[v - W] = True
            pred[v - W] = v
            order[tail] = v - W
            tail += 1
        if i > 0 and not br[j, i - 1] and not fault[j, i - 1] and not seen[v - 1]:
            seen[v - 1] = True
            pred[v - 1] = v
            order[tail] = v - 1
            tail += 1
        if i < W - 1 and not br[j, i] and not fault[j, i + 1] and not seen[v + 1]:
            seen[v + 1] = True
            pred[v + 1] = v
            order[tail] = v + 1
            tail += 1
        if j < H - 1 and not bu[j, i] and not fault[j + 1, i] and not seen[v + W]:
            seen[v + W] = True
            pred[v + W] = v
            order[tail] = v + W
            tail += 1
    return order[:tail].copy(), pred


#: scipy's marker of "no predecessor" (unreached node, or the root)
_NULL_PRED = -9999


def _bfs(grid: Grid, s: Node) -> tuple[np.ndarray, np.ndarray]:
    """BFS ``(order, predecessors)`` from free node ``s`` over the graph of
    :func:`_csr_graph` (one compiled pass, :func:`_bfs_kernel`; the same arrays as
    :func:`_bfs_scipy`)."""
    sid = s[1] * (grid.m + 1) + s[0]
    return _bfs_kernel(grid.fault, grid.blocked_right, grid.blocked_up, sid)


def _bfs_scipy(grid: Grid, s: Node) -> tuple[np.ndarray, np.ndarray]:
    """The reference of :func:`_bfs`: scipy's BFS over :func:`_csr_graph`."""
    from scipy.sparse.csgraph import breadth_first_order

    sid = s[1] * (grid.m + 1) + s[0]
    return breadth_first_order(_csr_graph(grid), sid, directed=True, return_predecessors=True)


def _route_from_pred(grid: Grid, pred: np.ndarray, s: Node, g: Node) -> np.ndarray | None:
    """The BFS-tree route ``s -> g`` as ``(K, 2)`` nodes, ``None`` when ``g`` is unreached."""
    if s == g:
        return np.array([s], np.int64)
    W = grid.m + 1
    sid, gid = s[1] * W + s[0], g[1] * W + g[0]
    if pred[gid] < 0:
        return None
    ids = [gid]
    v = gid
    while v != sid:
        v = int(pred[v])
        ids.append(v)
    path = np.asarray(ids[::-1], np.int64)
    return np.column_stack((path % W, path // W))


def find_route(grid: Grid, start, goal) -> np.ndarray | None:
    """A Manhattan-shortest 4-connected route from ``start`` to ``goal``.

    Returns ``(K, 2)`` int64 nodes ``(i, j)``, ``K = length + 1``, consecutive nodes one
    unit step apart, every node free and every traversed edge open (fault nodes and
    ``blocked_right`` / ``blocked_up`` respected).  ``None`` when ``goal`` cannot be reached
    (also when ``start`` or ``goal`` is a fault node).  Breadth-first search of
    :func:`scipy.sparse.csgraph.breadth_first_order` on the grid graph.
    """
    grid = _check_grid(grid)
    s = _check_node(grid, start, "start")
    g = _check_node(grid, goal, "goal")
    if grid.fault[s[1], s[0]] or grid.fault[g[1], g[0]]:
        return None
    if s == g:
        return np.array([s], np.int64)
    _order, pred = _bfs(grid, s)
    return _route_from_pred(grid, pred, s, g)


def split_monotone(route) -> list[tuple[Node, Node]]:
    """Cut ``route`` (``(K, 2)`` nodes) greedily into maximal pieces monotone in both axes.

    A piece is extended while the signs of its i-steps and of its j-steps never flip (a
    zero step keeps either sign); it is cut at the node where a step would flip one.  Each
    piece lies inside the box of its ``(start, goal)``, so the box always holds a monotone
    path.  Returns the pieces as ``[(start_node, goal_node), ...]``, chained (piece ``k``'s
    goal is piece ``k+1``'s start); one ``(node, node)`` piece for a single-node route.
    """
    r = np.asarray(route)
    if r.ndim != 2 or r.shape[1] != 2 or r.shape[0] < 1 or not np.issubdtype(r.dtype, np.integer):
        raise InputError(f"route: expected a (K, 2) integer array of nodes, K >= 1, found {r!r}")
    r = r.astype(np.int64)
    nodes = [(int(a), int(b)) for a, b in r.tolist()]
    if len(nodes) == 1:
        return [(nodes[0], nodes[0])]
    steps = np.sign(np.diff(r, axis=0)).tolist()
    pieces: list[tuple[Node, Node]] = []
    first = 0
    sx = sy = 0
    for k, (di, dj) in enumerate(steps):
        if (di and sx and di != sx) or (dj and sy and dj != sy):
            pieces.append((nodes[first], nodes[k]))
            first = k
            sx = sy = 0
        sx = sx or di
        sy = sy or dj
    pieces.append((nodes[first], nodes[-1]))
    return pieces


def _merge(grid: Grid, points: list[Node]) -> list[tuple[Node, Node]]:
    """Greedy farthest-jump merge of the chained cut points ``points[0..P]``.

    From the current point, one reachability sweep per quadrant (bounded by the farthest
    later point in that quadrant) tells which later points a monotone path reaches; the
    leg goes to the farthest such point.  The next route point is always reached (its
    piece is a monotone path), so the result chains and never has more legs than pieces.
    """
    pts = np.asarray(points, np.int64)
    legs: list[tuple[Node, Node]] = []
    cur = 0
    last = len(points) - 1
    while cur < last:
        c = points[cur]
        rest = pts[cur + 1:]
        d = rest - pts[cur]
        best = cur + 1
        for sx, sy in _QUADRANTS:
            inq = (d[:, 0] * sx >= 0) & (d[:, 1] * sy >= 0)
            idx = np.flatnonzero(inq)
            if idx.size == 0 or idx[-1] + cur + 1 <= best:
                continue
            a = d[idx, 0] * sx
            b = d[idx, 1] * sy
            R = _reach(grid, c, sx, sy, int(a.max()), int(b.max()))
            ok = idx[R[b, a]]
            if ok.size:
                best = max(best, int(ok[-1]) + cur + 1)
        legs.append((c, points[best]))
        cur = best
    return legs


# --------------------------------------------------------------------------- fewest legs

_UNSET = np.iinfo(np.int32).max


@njit(cache=True, nogil=True)
def _leg_levels(fault, br, bu, si, sj, gi, gj, kmax):  # noqa: C901 numba hot loop; pragma: no cover
    """First monotone-leg layer of every node: ``level[j, i]`` (int32, ``_UNSET`` if none).

    Layer 0 is ``{(si, sj)}``; layer ``k + 1`` is the union over the four direction pairs of
    the nodes monotone-reachable from layer ``k`` (one row-by-row sweep per pair, keeping
    only the previous row's reach).  Stops after the first layer holding ``(gi, gj)``, when
    a layer adds nothing, or after layer ``kmax``.

    Only the frontier (``level == k``) need be swept from, and nothing need be propagated
    through an older node (``level < k``): whatever a monotone path reaches after passing
    an older node is already in layer ``k`` (reachable from layer ``k - 1`` in that pair).
    Each row is scanned only from the first column holding a frontier node or reached in
    the previous row; past the last such column only moves along the row remain, so the
    scan stops at its first unreached node there.  Rows with neither are skipped.
    """
    H, W = fault.shape
    level = np.full((H, W), _UNSET, np.int32)
    if fault[sj, si]:
        return level
    level[sj, si] = 0
    # frontier columns per row: [flo, fhi] (empty when flo > fhi)
    flo = np.full(H, W, np.int64)
    fhi = np.full(H, -1, np.int64)
    flo[sj] = si
    fhi[sj] = si
    nlo = np.full(H, W, np.int64)
    nhi = np.full(H, -1, np.int64)
    prev = np.zeros(W, np.bool_)
    cur = np.zeros(W, np.bool_)
    k = 0
    while level[gj, gi] > k and k < kmax:
        nlo[:] = W
        nhi[:] = -1
        for q in range(4):
            sx = 1 if q % 2 == 0 else -1
            sy = 1 if q < 2 else -1
            last = -1  # last row (sweep order) holding a frontier node
            first = H
            for jj in range(H):
                j = jj if sy > 0 else H - 1 - jj
                if flo[j] <= fhi[j]:
                    if first == H:
                        first = jj
                    last = jj
            plo = W  # reached local columns of the previous row: [plo, phi]
            phi = -1
            for jj in range(first, H):
                j = jj if sy > 0 else H - 1 - jj
                if flo[j] <= fhi[j]:  # frontier columns in local order
                    a0 = flo[j] if sx > 0 else W - 1 - fhi[j]
                    a1 = fhi[j] if sx > 0 else W - 1 - flo[j]
                else:
                    a0 = W
                    a1 = -1
                lo = min(a0, plo)
                hi = max(a1, phi)
                if lo > hi:
                    if jj > last:
                        break
                    plo = W
                    phi = -1
                    continue
                ej = j - 1 if sy > 0 else j  # blocked_up row of the edge from the prev row
                lrow = level[j]
                frow = fault[j]
                brow = br[j]
                urow = bu[max(ej, 0)] if H > 1 else frow  # only read when H > 1
                dx = 1 if sx > 0 else 0  # br column of the edge into column i: i - dx
                run = False
                rlo = W
                rhi = -1
                mlo = W
                mhi = -1
                for ii in range(lo, W):
                    i = ii if sx > 0 else W - 1 - ii
                    lv = lrow[i]
                    r = False
                    if lv == k:
                        r = True
                    elif lv > k and not frow[i]:
                        if run and not brow[i - dx]:
                            r = True
                        elif plo <= ii <= phi and prev[i] and not urow[i]:
                            r = True
                        if r and lv == _UNSET:
                            lrow[i] = k + 1
                            mlo = min(mlo, i)
                            mhi = max(mhi, i)
                    cur[i] = r
                    run = r
                    if r:
                        if rlo == W:
                            rlo = ii
                        rhi = ii
                    elif ii >= hi:
                        break
                nlo[j] = min(nlo[j], mlo)
                nhi[j] = max(nhi[j], mhi)
                prev, cur = cur, prev
                plo = rlo
                phi = rhi
                if rlo > rhi and jj > last:
                    break
        k += 1
        added = False
        for j in range(H):
            flo[j] = nlo[j]
            fhi[j] = nhi[j]
            added = added or nlo[j] <= nhi[j]
        if not added:
            break
    return level


@njit(cache=True, nogil=True)
def _best_junction(fault, br, bu, level, dist, ti, tj, k):  # pragma: no cover - compiled
    """The node ``(i, j, sx, sy)`` of layer ``<= k`` from which ``(ti, tj)`` is monotone-
    reachable in pair ``(sx, sy)``, minimising ``dist[node] + |node - target|_1``.

    For each pair a backward sweep from the target with steps ``(-sx, -sy)`` (edges are
    undirected) over the whole quadrant gives the candidates.  ``i = -1`` when none.
    """
    H, W = fault.shape
    best = np.iinfo(np.int64).max
    bi = bj = -1
    bsx = bsy = 0
    for q in range(4):
        sx = 1 if q % 2 == 0 else -1
        sy = 1 if q < 2 else -1
        na = ti if sx > 0 else W - 1 - ti
        nb = tj if sy > 0 else H - 1 - tj
        R = _reach_quadrant(fault, br, bu, ti, tj, -sx, -sy, na, nb)
        for b in range(nb + 1):
            j = tj - sy * b
            for a in range(na + 1):
                if R[b, a]:
                    i = ti - sx * a
                    if level[j, i] <= k:
                        c = dist[j * W + i] + a + b
                        if c < best:
                            best = c
                            bi, bj, bsx, bsy = i, j, sx, sy
    return bi, bj, bsx, bsy


@njit(cache=True, nogil=True)
def _bfs_dist(order, pred, N):  # pragma: no cover - compiled
    """BFS hop distances from the root ``order[0]`` (``-1`` where unreached)."""
    dist = np.full(N, -1, np.int64)
    dist[order[0]] = 0
    for t in range(1, order.shape[0]):
        v = order[t]
        dist[v] = dist[pred[v]] + 1
    return dist


def _min_legs(grid: Grid, s: Node, g: Node, order, pred, kmax: int):
    """Fewest monotone legs ``s -> g`` (``s != g``, connected), or ``None`` when more than
    ``kmax`` legs are needed.  ``order`` / ``pred``: :func:`_bfs` from ``s``."""
    level = _leg_levels(grid.fault, grid.blocked_right, grid.blocked_up,
                        s[0], s[1], g[0], g[1], kmax)
    L = int(level[g[1], g[0]])
    if L > kmax:
        return None
    N = (grid.m + 1) * (grid.n + 1)
    dist = _bfs_dist(order, pred.astype(np.int64), N)
    legs: list[tuple[Node, Node]] = []
    t = g
    for k in range(L - 1, -1, -1):
        i, j, _sx, _sy = _best_junction(grid.fault, grid.blocked_right, grid.blocked_up,
                                        level, dist, t[0], t[1], k)
        if i < 0:  # pragma: no cover - the layers guarantee a junction
            raise AssertionError(f"no junction of layer {k} for {t}")
        legs.append(((int(i), int(j)), t))
        t = (int(i), int(j))
    legs.reverse()
    return legs


def min_monotone_legs(grid: Grid, start, goal) -> list[tuple[Node, Node]] | None:
    """The fewest monotone legs ``[(start, a1), ..., (a_k, goal)]`` joining the two nodes.

    Exact: monotone-leg layers from ``start`` (module docstring), rebuilt backwards choosing
    each junction by BFS distance from ``start`` plus Manhattan distance onward.  Every leg
    has a feasible monotone path in ``frame_for(a, b).lattice(grid)``.  ``[(start, start)]``
    when ``start == goal`` (a free node); ``None`` when no route exists (disconnected, or
    ``start`` / ``goal`` a fault node).
    """
    grid = _check_grid(grid)
    s = _check_node(grid, start, "start")
    g = _check_node(grid, goal, "goal")
    if grid.fault[s[1], s[0]] or grid.fault[g[1], g[0]]:
        return None
    if s == g:
        return [(s, g)]
    order, pred = _bfs(grid, s)
    if pred[g[1] * (grid.m + 1) + g[0]] < 0:
        return None
    return _min_legs(grid, s, g, order, pred, np.iinfo(np.int32).max - 1)


def plan_legs(grid: Grid, start, goal) -> list[tuple[Node, Node]] | None:
    """Monotone legs ``[(start, a1), ..., (a_k, goal)]``: the fewest short of a long detour.

    ``[(start, goal)]`` when one monotone path joins them; otherwise the :func:`find_route`
    route is cut by :func:`split_monotone` and consecutive pieces are merged greedily
    (farthest jump) while the merged pair still has a monotone path in the grid.  Those
    route legs are kept when no decomposition has fewer legs (always when there are two),
    or when the fewest legs (:func:`min_monotone_legs`) would lengthen the lattice path by
    more than :data:`DETOUR_LIMIT`; otherwise the fewest legs are returned.  Every leg has
    a feasible monotone path in ``frame_for(a, b).lattice(grid)``.
    ``None`` when no route exists at all (disconnected, or ``start`` / ``goal`` a fault node).
    """
    grid = _check_grid(grid)
    s = _check_node(grid, start, "start")
    g = _check_node(grid, goal, "goal")
    if monotone_path_exists(grid, s, g):
        return [(s, g)]
    if grid.fault[s[1], s[0]] or grid.fault[g[1], g[0]]:
        return None
    order, pred = _bfs(grid, s)
    route = _route_from_pred(grid, pred, s, g)
    if route is None:
        return None
    pieces = split_monotone(route)
    points = [pieces[0][0]] + [p[1] for p in pieces]
    legs = _merge(grid, points)
    if len(legs) <= 2:  # not monotone, so at least two legs: already the minimum
        return legs
    fewer = _min_legs(grid, s, g, order, pred, len(legs) - 1)
    if fewer is None or _legs_length(fewer) > DETOUR_LIMIT * _legs_length(legs):
        return legs  # fewer legs, but only by a long detour: keep the near-shortest route
    return fewer


#: Fewer legs are taken only while their lattice length stays within this factor of the
#: shortest route's (a turn is cheaper than a long way round).
DETOUR_LIMIT = 1.10


def _legs_length(legs) -> int:
    """Lattice length of monotone legs: each leg's paths are Manhattan-long."""
    return sum(abs(b[0] - a[0]) + abs(b[1] - a[1]) for a, b in legs)
