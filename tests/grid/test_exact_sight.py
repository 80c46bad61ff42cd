"""The integer line-of-sight test of the exact reference (prfplan.grid.exact._los_runs, used
through _sight for lattice-point ends: one blocked-run look-up per line of cells, taken from
both ends until they meet) decides every segment as the float walk _los does, on random maps,
for every pair of lattice points (map corners and borders included; long segments across open
maps too)."""

from __future__ import annotations

import numpy as np

import prfplan.grid.exact as exact


def _points(h: int, w: int) -> np.ndarray:
    jj, ii = np.mgrid[0:h + 1, 0:w + 1]
    return np.column_stack((ii.ravel(), jj.ravel())).astype(float)


def _agree_on_every_pair(occ: np.ndarray) -> tuple[int, int]:
    """(pairs checked, pairs in sight) of ``occ``, asserting agreement on each."""
    checked = seen = 0
    pts = _points(*occ.shape)
    runs = exact._run_tables(occ)
    for px, py in pts:
        for qx, qy in pts:
            if px == qx or py == qy:
                continue
            a = exact._los(occ, px, py, qx, qy)
            assert exact._los_runs(*runs, int(px), int(py), int(qx), int(qy)) == a
            assert exact._sight(occ, runs, px, py, qx, qy) == a
            checked += 1
            seen += bool(a)
    return checked, seen


def test_lattice_walk_agrees_with_the_float_walk_on_every_pair():
    rng = np.random.default_rng(7)
    checked = seen = 0
    for density in (0.0, 0.15, 0.35, 0.6):
        for _ in range(3):
            h, w = (int(v) for v in rng.integers(2, 9, 2))
            occ = np.pad(rng.random((h, w)) < density, 1, constant_values=True)
            pairs, visible = _agree_on_every_pair(occ)
            checked, seen = checked + pairs, seen + visible
    assert checked > 10_000 and 0 < seen < checked


def test_walks_from_both_ends_meet_on_long_open_segments():
    # few obstacles: long visible segments (the two walks meet in the middle), and
    # blocked ones whose blocker lies near either end or near the middle
    rng = np.random.default_rng(5)
    for density in (0.0, 0.02):
        occ = np.pad(rng.random((14, 17)) < density, 1, constant_values=True)
        occ[7, 9] = occ[3, 2] = occ[12, 15] = True
        pairs, visible = _agree_on_every_pair(occ)
        assert pairs > 80_000 and visible > pairs // 4 and visible < pairs


def test_sight_falls_back_to_the_float_walk_off_the_lattice():
    occ = np.pad(np.array([[False, True], [False, False]]), 1, constant_values=True)
    runs = exact._run_tables(occ)
    cases = [((1.5, 1.5), (3.0, 3.0)), ((1.0, 1.0), (1.0, 3.0)), ((1.0, 2.0), (3.0, 2.0)),
             ((1.25, 1.0), (2.0, 3.0)), ((1.0, 1.0), (3.0, 3.0)), ((1.0, 3.0), (3.0, 1.0))]
    seen = set()
    for (px, py), (qx, qy) in cases:
        a = exact._los(occ, px, py, qx, qy)
        assert exact._sight(occ, runs, px, py, qx, qy) == a
        seen.add(a)
    assert seen == {True, False}  # the cases exercise both answers
