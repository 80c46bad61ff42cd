"""The per-grid structures and the branch-free candidate pass of the exact reference
(prfplan.grid.exact): the vertices by the blocked flags of their four cells are those of the
per-point pattern test, and _candidates keeps exactly the vertices that pass the cone tables
and are not hidden by the point's shadow mask (the per-vertex tests it replaces), from
vertices and from arbitrary start points."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import prfplan.grid.exact as exact


def _pointwise_vertices(occ: np.ndarray) -> tuple[list[int], list[int], list[int]]:
    """The old vertex scan: :func:`prfplan.grid.exact._pattern` at every lattice point."""
    table = exact._table()
    h, w = occ.shape
    xs, ys, pats = [], [], []
    for b in range(h + 1):
        for a in range(w + 1):
            pat = exact._pattern(occ, a, b)
            if table[pat]:
                xs.append(a)
                ys.append(b)
                pats.append(pat)
    return xs, ys, pats


def _walled(seed: int, density: float, size: int = 24) -> np.ndarray:
    rng = np.random.default_rng(seed)
    h, w = (int(v) for v in rng.integers(1, size, 2))
    return np.pad(rng.random((h, w)) < density, 1, constant_values=True)


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), density=st.floats(0.0, 1.0))
def test_vertices_by_cell_flags_are_the_pointwise_scan(seed, density):
    occ = _walled(seed, density)
    xs, ys, pats = exact._vertices(occ, exact._table())
    want = _pointwise_vertices(occ)
    assert xs.tolist() == want[0] and ys.tolist() == want[1] and pats.tolist() == want[2]


def _state(ref: exact.ExactReference, sx: float, sy: float):
    """The search state tuple the candidate pass reads (start at (sx, sy), walled cells)."""
    tan, out = exact._class_table()
    nv = ref.vertex_count
    px = np.concatenate((ref._vx, [sx, sx]))
    py = np.concatenate((ref._vy, [sy, sy]))
    masks, made = ref._shadows
    for v in range(nv + 1):
        exact._shadow_mask(ref._walled, px[v], py[v], masks[v])
        made[v] = True
    none = np.zeros(1)
    return (none, none, none, px, py, nv + 1, ref._walled, ref._pats, nv, tan, out,
            masks, made, ref._runs)


def _wanted(st_, cx, cy, allowed, own):
    """The per-vertex tests _candidates replaces: n is not the point, the point may be
    left towards n (``allowed`` of the class), n is tangent entered from it, and the
    point's mask does not hide n."""
    tan, pats, masks = st_[9], st_[7], st_[11]
    px, py = st_[3], st_[4]
    keep = []
    for n in range(st_[8]):
        dx, dy = px[n] - cx, py[n] - cy
        if dx == 0 and dy == 0:
            continue
        cls = exact._dir_class(dx, dy)
        if allowed(cls) and tan[pats[n], exact._dir_class(-dx, -dy)] \
                and not exact._in_shadow(masks, own, dx, dy):
            keep.append(n)
    return keep


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), density=st.floats(0.05, 0.6),
       fx=st.floats(0.0, 1.0), fy=st.floats(0.0, 1.0))
def test_candidates_are_the_per_vertex_tests(seed, density, fx, fy):
    rng = np.random.default_rng(seed)
    h, w = (int(v) for v in rng.integers(4, 40, 2))
    occ = rng.random((h, w)) < density
    ref = exact.ExactReference(occ)
    nv = ref.vertex_count
    sx, sy = 1.0 + fx * w, 1.0 + fy * h
    if rng.random() < 0.5:
        sx, sy = float(round(sx)), float(round(sy))
    if exact._in_wall(ref._walled, sx, sy) or nv == 0:
        return
    st_ = _state(ref, sx, sy)
    tmp = ref._tmp
    out = exact._class_table()[1]
    cnt = exact._candidates(st_, ref._vbits, sx, sy, 0xFFFF, st_[11][nv], tmp)
    assert tmp[:cnt].tolist() == _wanted(st_, sx, sy, lambda cls: True, nv)
    ix, iy, outbits = ref._vbits[0], ref._vbits[1], ref._vbits[2]
    for c in rng.choice(nv, size=min(nv, 6), replace=False):
        cnt = exact._candidates(st_, ref._vbits, ix[c], iy[c], outbits[c], st_[11][c], tmp)
        want = _wanted(st_, float(ix[c]), float(iy[c]),
                       lambda cls, c=c: out[ref._pats[c], cls], c)
        assert tmp[:cnt].tolist() == want
