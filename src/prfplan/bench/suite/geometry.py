"""Path geometry of the records and the independent collision re-check (in cells)."""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from prfplan.curve.collision import GeometryChecker
from prfplan.grid.lattice import Grid

SQRT2 = math.sqrt(2.0)


def _polyline_length(pts: np.ndarray | None) -> float | None:
    if pts is None or len(pts) == 0:
        return None
    return float(np.sum(np.hypot(*np.diff(pts, axis=0).T))) if len(pts) > 1 else 0.0


def _max_turn_deg(pts: np.ndarray | None) -> float | None:
    if pts is None or len(pts) < 3:
        return 0.0 if pts is not None else None
    d = np.diff(pts, axis=0)
    d = d[np.hypot(*d.T) > 1e-12]
    if len(d) < 2:
        return 0.0
    a = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs((np.diff(a) + np.pi) % (2 * np.pi) - np.pi)
    return float(np.degrees(turn.max()))


def _corners(pts: np.ndarray | None, degrees: float = 10.0) -> int | None:
    """Joints of a densely sampled polyline where the direction turns by more than
    ``degrees`` between consecutive (non-degenerate) segments: 0 for a G1 curve sampled
    finely enough (the turn per sample is curvature x spacing)."""
    if pts is None:
        return None
    d = np.diff(np.asarray(pts, float).reshape(-1, 2), axis=0)
    d = d[np.hypot(*d.T) > 1e-12] if len(d) else d
    if len(d) < 2:
        return 0
    a = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs((np.diff(a) + np.pi) % (2 * np.pi) - np.pi)
    return int(np.count_nonzero(turn > np.radians(degrees)))


def _densify(pts: np.ndarray, spacing: float) -> np.ndarray:
    if len(pts) < 2:
        return pts
    seg = np.hypot(*np.diff(pts, axis=0).T)
    k = np.maximum(1, np.ceil(seg / spacing).astype(int))
    out = [pts[:1]]
    for a, b, n in zip(pts[:-1], pts[1:], k, strict=True):
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.vstack(out)


def recheck(occupied: np.ndarray, points, band: int = 3) -> dict:
    """Independent collision check of a polyline ``points`` (cells, ``(K, 2)`` x, y) against
    the blocked unit squares of ``occupied[y, x]``, with
    :class:`prfplan.curve.collision.GeometryChecker` (exact segment geometry).

    Only blocked cells within ``band`` cells of the path take part (every square a segment
    could meet is among them); ``min_distance`` is exact when below ``band`` and ``None``
    (no blocked cell that close) otherwise.  Returns ``{"collision_free", "min_distance",
    "inside"}``."""
    occ = np.asarray(occupied, bool)
    pts = np.asarray(points, float).reshape(-1, 2)
    h, w = occ.shape
    inside = bool(np.all((pts[:, 0] >= -0.5) & (pts[:, 0] <= w - 0.5)
                         & (pts[:, 1] >= -0.5) & (pts[:, 1] <= h - 0.5)))
    dense = _densify(pts, 0.25)
    ij = np.clip(np.rint(dense).astype(np.int64), 0, [w - 1, h - 1])
    i0, j0 = np.maximum(ij.min(axis=0) - band, 0)
    i1, j1 = np.minimum(ij.max(axis=0) + band, [w - 1, h - 1])
    mask = np.zeros((j1 - j0 + 1, i1 - i0 + 1), bool)
    mask[ij[:, 1] - j0, ij[:, 0] - i0] = True
    mask = ndimage.binary_dilation(mask, np.ones((3, 3), bool), iterations=band)
    near = occ[j0:j1 + 1, i0:i1 + 1] & mask
    if not near.any():
        return {"collision_free": inside, "min_distance": None, "inside": inside}
    grid = Grid.from_occupancy(near, cell=1.0, origin=(float(i0), float(j0)))
    report = GeometryChecker([grid]).check(pts, 0.0, 0.0)
    dist = float(report.min_distance)
    return {"collision_free": bool(report.ok and inside),
            "min_distance": dist if dist < band else None, "inside": inside}


def _curve_points(plan, cell: float, origin, spacing_cells: float = 1 / 32) -> np.ndarray:
    """prfplan's curve pieces sampled at most ``spacing_cells`` apart, in cells."""
    chunks = []
    for k, piece in enumerate(plan.pieces):
        pts = piece.sample(spacing_cells * cell)
        chunks.append(pts if k == 0 else pts[1:])
    if not chunks:
        pts = np.asarray(plan.curve, float).reshape(-1, 2)
    else:
        pts = np.vstack(chunks)
    return (pts - np.asarray(origin, float)) / cell


class _OctileReference:
    """Octile distances (8-connected, diagonal sqrt 2, no corner cutting) by Dijkstra."""

    def __init__(self, occ: np.ndarray):
        h, w = occ.shape
        free = ~occ
        idx = np.arange(h * w).reshape(h, w)
        rows, cols, vals = [], [], []
        for di, dj, cost in ((1, 0, 1.0), (0, 1, 1.0), (1, 1, SQRT2), (-1, 1, SQRT2)):
            js, jd = slice(0, h - dj), slice(dj, h)
            i_lo, i_hi = max(0, -di), w - max(0, di)
            is_, id_ = slice(i_lo, i_hi), slice(i_lo + di, i_hi + di)
            ok = free[js, is_] & free[jd, id_]
            if di and dj:  # diagonal: no corner cutting
                ok &= free[jd, is_] & free[js, id_]
            rows.append(idx[js, is_][ok])
            cols.append(idx[jd, id_][ok])
            vals.append(np.full(int(ok.sum()), cost))
        r = np.concatenate(rows)
        c = np.concatenate(cols)
        v = np.concatenate(vals)
        self.graph = coo_matrix((np.r_[v, v], (np.r_[r, c], np.r_[c, r])),
                                shape=(h * w, h * w)).tocsr()
        self.w = w
        self._cache: dict[int, np.ndarray] = {}

    def length(self, start, goal) -> float | None:
        s = int(start[1]) * self.w + int(start[0])
        g = int(goal[1]) * self.w + int(goal[0])
        if s not in self._cache:
            if len(self._cache) > 4:
                self._cache.clear()
            self._cache[s] = dijkstra(self.graph, indices=s)
        d = float(self._cache[s][g])
        return d if math.isfinite(d) else None

