"""The shadow masks of the exact reference (prfplan.grid.exact._shadow_mask, a sight
prefilter): a segment the mask of either end declares out of sight is out of sight by the
exact walk _los, for lattice points, half-integer points and points on cell edges, on random
maps; the masks decide most blocked segments of cluttered maps; the diamond angle they bin
by increases with the angle."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import prfplan.grid.exact as exact
from prfplan.errors import InputError


def _mask(occ: np.ndarray, x: float, y: float) -> np.ndarray:
    words = np.zeros((1, exact.SHADOW_WORDS), np.uint64)
    exact._shadow_mask(occ, x, y, words[0])
    return words


def _free_points(occ: np.ndarray, step: float) -> list[tuple[float, float]]:
    """Points of the lattice of spacing ``step`` in the map rectangle not inside the union of
    blocked cells (the ends a search may have)."""
    h, w = occ.shape
    out = []
    for y in np.arange(0.0, h + 1e-9, step):
        for x in np.arange(0.0, w + 1e-9, step):
            if not exact._in_wall(occ, float(x), float(y)):
                out.append((float(x), float(y)))
    return out


def _check_map(occ: np.ndarray, step: float) -> tuple[int, int, int]:
    """(pairs, pairs the masks decide, pairs out of sight), asserting every decided pair is
    out of sight."""
    pts = _free_points(occ, step)
    masks = {p: _mask(occ, *p) for p in pts}
    pairs = decided = blocked = 0
    for p in pts:
        for q in pts:
            if p == q:
                continue
            dx, dy = q[0] - p[0], q[1] - p[1]
            shadow = exact._in_shadow(masks[p], 0, dx, dy) or \
                exact._in_shadow(masks[q], 0, -dx, -dy)
            seen = exact._los(occ, p[0], p[1], q[0], q[1])
            assert not (shadow and seen), (occ.astype(int), p, q)
            pairs += 1
            decided += shadow
            blocked += not seen
    return pairs, decided, blocked


def _walled(rng: np.random.Generator, h: int, w: int, density: float) -> np.ndarray:
    return np.pad(rng.random((h, w)) < density, 1, constant_values=True)


def test_masked_segments_are_out_of_sight_between_lattice_points():
    rng = np.random.default_rng(11)
    decided = blocked = 0
    for density in (0.05, 0.15, 0.3, 0.5):
        for _ in range(2):
            h, w = (int(v) for v in rng.integers(10, 24, 2))
            _, d, b = _check_map(_walled(rng, h, w, density), 1.0)
            decided, blocked = decided + d, blocked + b
    assert decided > blocked // 2  # the prefilter decides most blocked segments


def test_masked_segments_are_out_of_sight_between_half_integer_points():
    rng = np.random.default_rng(12)
    for density in (0.1, 0.3):
        pairs, decided, _ = _check_map(_walled(rng, 11, 13, density), 0.5)
        assert pairs > 50_000 and decided > 0


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), density=st.floats(0.0, 0.7),
       px=st.floats(0.0, 1.0), py=st.floats(0.0, 1.0))
def test_masks_of_arbitrary_points_never_hide_a_segment_in_sight(seed, density, px, py):
    rng = np.random.default_rng(seed)
    h, w = (int(v) for v in rng.integers(4, 26, 2))
    occ = _walled(rng, h, w, density)
    x, y = 1.0 + px * w, 1.0 + py * h
    if rng.random() < 0.5:  # on a grid line or a lattice point half the time
        x = float(round(x)) if rng.random() < 0.5 else x
        y = float(round(y))
    if exact._in_wall(occ, x, y):
        return
    mask = _mask(occ, x, y)
    for qx, qy in _free_points(occ, 1.0) + _free_points(occ, 0.5)[::7]:
        if (qx, qy) == (x, y):
            continue
        if exact._in_shadow(mask, 0, qx - x, qy - y):
            assert not exact._los(occ, x, y, qx, qy), (x, y, qx, qy)


def test_diamond_angle_increases_with_the_angle():
    rng = np.random.default_rng(13)
    dirs = [(float(a), float(b)) for a, b in rng.integers(-40, 41, (2000, 2)) if (a, b) != (0, 0)]
    dirs += [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0), (3.0, -1e-9)]
    dirs.sort(key=lambda d: math.atan2(d[1], d[0]) % (2 * math.pi))
    turns = [math.atan2(y, x) % (2 * math.pi) for x, y in dirs]
    angles = [exact._diamond(x, y) for x, y in dirs]
    assert angles[0] == 0.0 and all(0.0 <= a < 4.0 for a in angles)
    for k in range(len(dirs) - 1):
        if turns[k] < turns[k + 1]:
            assert angles[k] <= angles[k + 1]


def test_a_reference_asked_in_turn_answers_as_fresh_ones():
    """One reference asked many queries in turn (its vertices' masks kept, the ends' made
    per query) answers each as a fresh reference does."""
    rng = np.random.default_rng(14)
    for _ in range(12):
        h, w = (int(v) for v in rng.integers(12, 30, 2))
        occ = rng.random((h, w)) < rng.choice([0.1, 0.25, 0.4])
        free = np.argwhere(~occ)
        pairs = []
        for k in range(10):
            (j0, i0), (j1, i1) = free[rng.integers(len(free))], free[rng.integers(len(free))]
            off = (0.0, 0.5)[k % 2]  # cell centres, cell corners
            pairs.append(((i0 - off, j0 - off), (i1 - off, j1 - off)))
        fresh = [_answer(exact.ExactReference(occ), s, g) for s, g in pairs]
        kept = exact.ExactReference(occ)
        for (s, g), want in zip(pairs + pairs, fresh + fresh, strict=True):
            got = _answer(kept, s, g)
            assert (got is None and want is None) or (
                got.length == want.length and np.array_equal(got.points, want.points))


def _answer(ref, start, goal):
    try:
        return ref.path(start, goal)
    except InputError:  # a corner may sit in a wall between blocked cells
        return None
