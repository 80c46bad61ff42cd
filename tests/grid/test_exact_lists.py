"""The neighbour lists an ExactReference keeps across queries (prfplan.grid.exact): a reference
that has answered many queries gives the same answers as a fresh one, the tables behind the
parent-free edge tests agree with the cone tests they replace, and a shared reference is safe
to use from several threads."""

from __future__ import annotations

import itertools
import math
import pickle
import threading
from pathlib import Path

import numpy as np
import pytest

import prfplan.grid.exact as exact
from prfplan.errors import InputError
from prfplan.grid.exact import ExactReference

_MOVINGAI = Path(__file__).resolve().parents[2] / ".." / "shared" / "maps" / "movingai"


def _random_case(rng):
    h, w = (int(v) for v in rng.integers(1, 15, 2))
    occ = rng.random((h, w)) < rng.choice([0.1, 0.3, 0.5])
    free = np.argwhere(~occ)
    if len(free) == 0:
        occ[0, 0] = False
        free = np.argwhere(~occ)
    queries = []
    for k in range(8):
        s, g = free[rng.integers(len(free))], free[rng.integers(len(free))]
        jitter = (0.0, 0.5, 0.25)[k % 3]  # cell centres, cell corners, anywhere
        queries.append(((s[1] - jitter, s[0] - jitter), (g[1] + jitter, g[0] + jitter)))
    return occ, queries


def _answer(ref, start, goal):
    try:
        return ref.path(start, goal)
    except InputError:  # a jittered corner may sit in a wall between blocked cells
        return None


def _same(a, b):
    if a is None or b is None:
        return a is None and b is None
    return a.length == b.length and np.array_equal(a.points, b.points)


def _agree_with_fresh(occ, queries):
    """Answers of one reference asked every query twice against one fresh reference each."""
    kept = ExactReference(occ)
    for start, goal in queries + queries:
        assert _same(_answer(kept, start, goal), _answer(ExactReference(occ), start, goal))
    return kept


def test_kept_lists_give_the_answers_of_fresh_references():
    rng = np.random.default_rng(2024)
    made = 0
    for _ in range(150):
        made += _agree_with_fresh(*_random_case(rng)).cached_edges > 0
    assert made > 50  # most maps had lists to reuse


def test_a_repeated_query_reuses_the_lists():
    occ = np.zeros((12, 16), bool)
    occ[2:10, 5] = True
    occ[3:12, 10] = True
    ref = ExactReference(occ)
    first = ref.path((1.0, 6.0), (14.0, 6.0))
    kept = ref.cached_edges
    assert kept > 0 and math.isfinite(first.length)
    again = ref.path((1.0, 6.0), (14.0, 6.0))
    assert ref.cached_edges == kept  # every vertex it expanded had its list already
    assert again.length == first.length and np.array_equal(again.points, first.points)
    other = ref.path((14.0, 1.0), (1.0, 11.0))
    assert _same(other, ExactReference(occ).path((14.0, 1.0), (1.0, 11.0)))


def test_a_reference_with_lists_pickles():
    occ = np.zeros((10, 10), bool)
    occ[2:8, 4] = True
    ref = ExactReference(occ)
    first = ref.path((1.0, 5.0), (8.0, 5.0))
    copy = pickle.loads(pickle.dumps(ref))
    assert copy.cached_edges == ref.cached_edges > 0
    assert _same(copy.path((1.0, 5.0), (8.0, 5.0)), first)
    assert _same(copy.path((8.0, 1.0), (1.0, 9.0)), ref.path((8.0, 1.0), (1.0, 9.0)))


@pytest.mark.parametrize("budget", [0, 30])
def test_a_full_store_expands_without_keeping(monkeypatch, budget):
    monkeypatch.setattr(exact, "EDGES_KEPT", budget)
    rng = np.random.default_rng(budget)
    for _ in range(40):
        occ, queries = _random_case(rng)
        small = ExactReference(occ)
        for start, goal in queries:
            got = _answer(small, start, goal)
            monkeypatch.setattr(exact, "EDGES_KEPT", 1 << 21)
            assert _same(got, _answer(ExactReference(occ), start, goal))
            monkeypatch.setattr(exact, "EDGES_KEPT", budget)
        assert small.cached_edges <= budget


def test_movingai_queries_in_one_reference_match_fresh_ones():
    scen = _MOVINGAI / "random-32-32-20-random-1.scen"
    if not scen.is_file():
        pytest.skip("shared MovingAI maps not available")
    from prfplan.world.maps import load_movingai_map, load_movingai_scen

    entries = load_movingai_scen(scen)[::40]
    m = load_movingai_map(_MOVINGAI / entries[0].map_name)
    queries = [tuple(m.cell_xy([e.start, e.goal])) for e in entries]
    _agree_with_fresh(m.blocked, queries)


def test_one_reference_shared_by_threads():
    rng = np.random.default_rng(7)
    occ = rng.random((40, 40)) < 0.25
    free = np.argwhere(~occ)
    pairs = [(tuple(free[i][::-1] * 1.0), tuple(free[j][::-1] * 1.0))
             for i, j in rng.integers(len(free), size=(24, 2))]
    expected = [ExactReference(occ).path(s, g) for s, g in pairs]
    shared = ExactReference(occ)  # lists made while threads query it
    found: dict[int, object] = {}
    errors: list[BaseException] = []

    def work(offset):
        try:
            for k in range(len(pairs)):
                i = (k + offset) % len(pairs)
                found[i * 10 + offset] = shared.path(*pairs[i])
        except BaseException as exc:  # noqa: BLE001 - reported by the assertion below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(t,)) for t in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert len(found) == 4 * len(pairs)
    for key, got in found.items():
        assert _same(got, expected[key // 10])


# ------------------------------------------------------------- tables of the cone tests
def _realizable_patterns():
    """The cone patterns a lattice point can have (quadrant states free / blocked / outside)."""
    out = set()
    for q in itertools.product(range(3), repeat=4):
        pat = 0
        for k in range(4):
            if q[k] == 0:
                pat |= 1 << (4 + k)
            if not (q[(k + 3) % 4] == q[k] != 0):
                pat |= 1 << k
        out.add(pat)
    return sorted(out)


def _directions(rng, n):
    """Random directions: integer ones (axes, diagonals and between) and floats."""
    ints = rng.integers(-5, 6, size=(n, 2)).astype(float)
    floats = rng.normal(size=(n, 2))
    both = np.concatenate((ints, floats, np.array([[1.0, 1.0], [-2.0, 2.0], [0.0, -3.0]])))
    return [(float(x), float(y)) for x, y in both if (x, y) != (0.0, 0.0)]


def test_direction_classes_follow_the_angle():
    rng = np.random.default_rng(1)
    for x, y in _directions(rng, 300):
        eighths = math.atan2(y, x) % (2 * math.pi) / (math.pi / 4)
        cls = exact._dir_class(x, y)
        if abs(eighths - round(eighths)) < 1e-12:
            assert cls == 2 * (round(eighths) % 8)
        else:
            assert cls == 2 * math.floor(eighths) + 1


def test_tangency_table_is_the_tangency_test():
    tan, _ = exact._class_table()
    rng = np.random.default_rng(2)
    dirs = _directions(rng, 40)
    for pat in range(256):
        for x, y in dirs:
            assert tan[pat, exact._dir_class(x, y)] == exact._tangent(pat, x, y)


def test_out_table_is_necessary_for_a_taut_bend():
    """An edge is dropped from a list only when no way into the vertex (a back-direction in
    its free cone) makes the bend taut; on the patterns lattice points have this is the
    tangency test itself, so the parent-free tests are the same at both ends (symmetric)."""
    tan, out = exact._class_table()
    vertex = exact._table()
    rng = np.random.default_rng(3)
    dirs = _directions(rng, 25)
    assert not out[[p for p in _realizable_patterns() if vertex[p]]].all()  # it drops edges
    for pat in _realizable_patterns():
        if not vertex[pat]:
            continue
        assert np.array_equal(out[pat], tan[pat])
        for (ux, uy), (vx, vy) in itertools.product(dirs, dirs):
            if exact._in_cone(pat, ux, uy) and exact._taut(pat, ux, uy, vx, vy):
                assert out[pat, exact._dir_class(vx, vy)]


def test_class_by_signs_is_the_direction_class():
    rng = np.random.default_rng(4)
    for x, y in _directions(rng, 300):
        assert exact._class_of(x, y) == exact._dir_class(x, y)
    for x, y in itertools.product(range(-3, 4), repeat=2):
        if (x, y) != (0, 0):
            assert exact._class_of(x, y) == exact._dir_class(float(x), float(y))


def test_class_bits_are_the_table_rows():
    tan, out = exact._class_table()
    pats = np.arange(256, dtype=np.int64)
    for table in (tan, out):
        bits = exact._class_bits(pats, table)
        for pat in range(256):
            assert [(bits[pat] >> cls) & 1 == 1 for cls in range(16)] == list(table[pat])
