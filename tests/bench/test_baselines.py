"""astar-los (A* + exact line-of-sight shortcut) against the exact and the octile optimum,
with an independent shapely collision check; no timing is asserted."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from prfplan.bench.baselines import AstarLosSolver, astar_octile, los_shortcut
from prfplan.bench.peers import PEERS
from prfplan.bench.suite.cases import _components
from prfplan.bench.suite.geometry import _OctileReference, _polyline_length
from prfplan.grid.exact import ExactReference, segment_visible


def _blocked_interior(occ: np.ndarray):
    """Open interior of the union of the blocked unit squares (shrunk by 1e-7)."""
    boxes = [shapely.box(i - 0.5, j - 0.5, i + 0.5, j + 0.5) for j, i in np.argwhere(occ)]
    return shapely.union_all(boxes).buffer(-1e-7)


def _queries(occ: np.ndarray, rng, n: int):
    labels = _components(occ)
    free = np.argwhere(labels > 0)
    out = []
    while len(out) < n:
        (sj, si), (gj, gi) = free[rng.choice(len(free), 2, replace=False)]
        if labels[sj, si] == labels[gj, gi]:
            out.append(((int(si), int(sj)), (int(gi), int(gj))))
    return out


@pytest.mark.parametrize("seed", range(6))
def test_astar_los_between_exact_and_octile_and_collision_free(seed):
    rng = np.random.default_rng(seed)
    occ = rng.random((14, 17)) < 0.3
    exact = ExactReference(occ)
    octile = _OctileReference(occ)
    solver = AstarLosSolver(occ)
    interior = _blocked_interior(occ)
    h, w = occ.shape
    rect = shapely.box(-0.5, -0.5, w - 0.5, h - 0.5)
    for s, g in _queries(occ, rng, 6):
        pts = solver(s, g)
        assert pts is not None
        assert np.allclose(pts[0], s) and np.allclose(pts[-1], g)
        length = _polyline_length(pts)
        astar_len = _polyline_length(solver.last_astar)
        assert length <= astar_len + 1e-9
        assert length >= exact.path(s, g).length - 1e-9
        assert length <= octile.length(s, g) + 1e-9  # octile: no corner cutting
        if len(pts) > 1:
            line = shapely.LineString(pts)
            assert not line.intersects(interior)
            assert rect.covers(line)


def test_astar_is_octile_optimal_on_an_open_map():
    occ = np.zeros((6, 9), bool)
    path = astar_octile(occ, (0, 0), (8, 5))
    assert _polyline_length(path) == pytest.approx(3 + 5 * math.sqrt(2))
    assert _polyline_length(los_shortcut(occ, path)) == pytest.approx(math.hypot(8, 5))


def test_diagonal_through_a_pinch_point_and_blocked_edges():
    occ = np.zeros((2, 2), bool)
    occ[0, 1] = occ[1, 0] = True  # (1, 0) and (0, 1) touch only at a corner
    assert segment_visible(occ, 0.0, 0.0, 1.0, 1.0)
    path = astar_octile(occ, (0, 0), (1, 1))
    assert path is not None and _polyline_length(path) == pytest.approx(math.sqrt(2))
    wall = np.zeros((3, 3), bool)
    wall[1, :] = True  # a full row: no way across
    assert astar_octile(wall, (0, 0), (0, 2)) is None
    assert not segment_visible(wall, 0.0, 0.0, 2.0, 2.0)
    assert astar_octile(wall, (0, 1), (0, 0)) is None  # start blocked


def test_astar_los_peer_is_registered_and_runs():
    peer = PEERS["astar-los"]
    assert peer.available
    occ = np.zeros((5, 5), bool)
    occ[1:4, 2] = True
    pts = peer(occ, (0, 2), (4, 2))
    assert pts is not None and np.allclose(pts[-1], (4, 2))
