"""The integer line-of-sight walk of the exact reference (prfplan.grid.exact._los_lattice,
used through _sight for lattice-point ends) decides every segment as the float walk _los
does, on random maps, for every pair of lattice points (map corners and borders included)."""

from __future__ import annotations

import numpy as np

import prfplan.grid.exact as exact


def _points(h: int, w: int) -> np.ndarray:
    jj, ii = np.mgrid[0:h + 1, 0:w + 1]
    return np.column_stack((ii.ravel(), jj.ravel())).astype(float)


def test_lattice_walk_agrees_with_the_float_walk_on_every_pair():
    rng = np.random.default_rng(7)
    checked = 0
    for density in (0.0, 0.15, 0.35, 0.6):
        for _ in range(3):
            h, w = (int(v) for v in rng.integers(2, 9, 2))
            occ = np.pad(rng.random((h, w)) < density, 1, constant_values=True)
            pts = _points(*occ.shape)
            for px, py in pts:
                for qx, qy in pts:
                    if px == qx or py == qy:
                        continue
                    a = exact._los(occ, px, py, qx, qy)
                    assert exact._los_lattice(occ, int(px), int(py), int(qx), int(qy)) == a
                    assert exact._sight(occ, px, py, qx, qy) == a
                    checked += 1
    assert checked > 10_000


def test_sight_falls_back_to_the_float_walk_off_the_lattice():
    occ = np.pad(np.array([[False, True], [False, False]]), 1, constant_values=True)
    cases = [((1.5, 1.5), (3.0, 3.0)), ((1.0, 1.0), (1.0, 3.0)), ((1.0, 2.0), (3.0, 2.0)),
             ((1.25, 1.0), (2.0, 3.0)), ((1.0, 1.0), (3.0, 3.0)), ((1.0, 3.0), (3.0, 1.0))]
    seen = set()
    for (px, py), (qx, qy) in cases:
        a = exact._los(occ, px, py, qx, qy)
        assert exact._sight(occ, px, py, qx, qy) == a
        seen.add(a)
    assert seen == {True, False}  # the cases exercise both answers
