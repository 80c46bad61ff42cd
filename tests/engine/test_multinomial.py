"""Multinomial (Up/Right/Diagonal) PRF: counts, order, rank, feasibility, DP and geometry.

Everything is checked against brute force: itertools.product over move strings for the
combinatorics, and shapely segment distances for the blocked diagonals.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from prfplan.engine import dp
from prfplan.engine import multinomial as mn
from prfplan.engine.rank import rank_of_moves
from prfplan.errors import InputError, LimitError
from prfplan.grid import Grid, Lattice
from prfplan.grid.diagonal import (
    blocked_diagonals,
    blocked_diagonals_from_occupancy,
    diagonal_square_d2,
)
from prfplan.ranking import sorted_paths
from prfplan.world.obstacles import Circle, Polygon, Rectangle

TIE = 1e-9


# ----------------------------------------------------------------------------- brute force
def end_of(seq) -> tuple[int, int]:
    return (sum(1 for s in seq if s >= 1), sum(1 for s in seq if s != 1))


def brute_paths(m: int, n: int) -> list[tuple[int, ...]]:
    """Every 0/1/2 string reaching (m, n), sorted lexicographically."""
    out = []
    for length in range(max(m, n), m + n + 1):
        for seq in itertools.product(range(3), repeat=length):
            if end_of(seq) == (m, n):
                out.append(seq)
    return sorted(out)


def brute_feasible(lat: Lattice, diag: np.ndarray, seq) -> bool:
    i = j = 0
    if lat.fault[0, 0]:
        return False
    for s in seq:
        if s == 0:
            if lat.blocked_up[j, i]:
                return False
            j += 1
        elif s == 1:
            if lat.blocked_right[j, i]:
                return False
            i += 1
        else:
            if diag[j, i]:
                return False
            i, j = i + 1, j + 1
        if lat.fault[j, i]:
            return False
    return True


def vertices(seq) -> int:
    return sum(1 for a, b in itertools.pairwise(seq) if a != b)


def padded(seqs, width):
    out = np.full((len(seqs), width), mn.MOVE_PAD, np.uint8)
    for r, s in enumerate(seqs):
        out[r, : len(s)] = s
    return out


@st.composite
def lattices(draw, max_m=4, max_n=4):
    m, n = draw(st.integers(0, max_m)), draw(st.integers(0, max_n))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    p = draw(st.sampled_from([0.0, 0.15, 0.3]))
    lat = Lattice(m, n, rng.random((n + 1, m + 1)) < p, rng.random((n + 1, m)) < p,
                  rng.random((n, m + 1)) < p)
    diag = rng.random((n, m)) < draw(st.sampled_from([0.0, 0.3, 0.7, 1.0]))
    return lat, diag


# ----------------------------------------------------------------------------- counting
def test_delannoy_numbers_and_formula():
    assert [mn.multinomial_path_count(k, k) for k in range(5)] == [1, 3, 13, 63, 321]
    assert mn.multinomial_path_count(3, 2) == 25 and mn.multinomial_path_count(0, 7) == 1
    for m in range(12):
        for n in range(12):
            formula = sum(math.factorial(m + n - d)
                          // (math.factorial(d) * math.factorial(m - d) * math.factorial(n - d))
                          for d in range(min(m, n) + 1))
            assert mn.multinomial_path_count(m, n) == formula
            assert sum(mn.diagonal_path_count(m, n, d) for d in range(min(m, n) + 2)) == formula
    # central Delannoy recurrence n D(n) = 3(2n-1) D(n-1) - (n-1) D(n-2), far out
    d = [mn.multinomial_path_count(k, k) for k in range(200, 203)]
    assert 202 * d[2] == 3 * 403 * d[1] - 201 * d[0]


def test_counts_equal_brute_force():
    for m in range(5):
        for n in range(5):
            assert mn.multinomial_path_count(m, n) == len(brute_paths(m, n))


# ----------------------------------------------------------------------------- enumeration
@pytest.mark.parametrize("chunk", [1, 7, 1 << 16])
def test_enumeration_order_is_sorted_brute_force(chunk):
    for m in range(5):
        for n in range(5):
            want = brute_paths(m, n)
            got, ranks = [], []
            for c in mn.iter_multinomial_chunks(m, n, chunk_size=chunk):
                assert c.moves.shape == (len(c), m + n) and c.moves.dtype == np.uint8
                assert np.array_equal(c.diagonals, m + n - c.lengths)
                got += [tuple(c.path(r).tolist()) for r in range(len(c))]
                ranks += list(range(c.first_rank, c.stop_rank))
                assert (c.moves[np.arange(m + n)[None, :] >= c.lengths[:, None]]
                        == mn.MOVE_PAD).all()
                assert mn.multinomial_vertex_counts(c.moves).tolist() == [
                    vertices(c.path(r).tolist()) for r in range(len(c))]
            assert got == want and ranks == list(range(len(want)))


def test_enumeration_windows_and_limit():
    m, n = 4, 3
    full = mn.multinomial_paths(m, n)
    for start, stop in [(0, 0), (5, 6), (17, 60), (0, 129), (128, 129)]:
        rows = np.concatenate([c.moves for c in mn.iter_multinomial_chunks(
            m, n, chunk_size=10, start=start, stop=stop)] or [np.zeros((0, 7), np.uint8)])
        assert np.array_equal(rows, full.moves[start:stop])
    with pytest.raises(InputError):
        list(mn.iter_multinomial_chunks(m, n, start=130))
    with pytest.raises(LimitError, match="D\\(10, 10\\)"):
        mn.multinomial_paths(10, 10, max_paths=1000)
    assert mn.check_multinomial_limit(10, 10, None) == 8097453
    one = mn.multinomial_paths(0, 0)
    assert len(one) == 1 and one.moves.shape == (1, 0)


# ----------------------------------------------------------------------------- rank
def test_rank_unrank_every_small_path():
    for m in range(5):
        for n in range(5):
            for k, seq in enumerate(brute_paths(m, n)):
                assert mn.multinomial_rank(seq) == k
                assert mn.multinomial_unrank(k, m, n).tolist() == list(seq)
    assert mn.multinomial_rank("0212") == mn.multinomial_rank([0, 2, 1, 2])
    with pytest.raises(InputError):
        mn.multinomial_rank("0213")
    with pytest.raises(InputError):
        mn.multinomial_rank("02", 3, 3)
    with pytest.raises(InputError):
        mn.multinomial_unrank(13, 2, 2)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 400), st.integers(0, 400), st.integers(0, 2**32 - 1))
def test_rank_unrank_round_trip_large(m, n, seed):
    rng = np.random.default_rng(seed)
    total = mn.multinomial_path_count(m, n)
    # a random path: random diagonal count, random arrangement
    d = int(rng.integers(0, min(m, n) + 1))
    moves = np.array([0] * (n - d) + [1] * (m - d) + [2] * d, np.uint8)
    rng.shuffle(moves)
    r = mn.multinomial_rank(moves, m, n)
    assert 0 <= r < total
    assert np.array_equal(mn.multinomial_unrank(r, m, n), moves)
    # and the other way round, from a random rank (exact big ints)
    k = int.from_bytes(rng.bytes(total.bit_length() // 8 + 8), "little") % total
    assert mn.multinomial_rank(mn.multinomial_unrank(k, m, n)) == k
    # extremes: all Ups then Rights is first, all diagonals then Rights/Ups is last
    assert mn.multinomial_rank([0] * n + [1] * m) == 0
    k = min(m, n)
    assert mn.multinomial_rank([2] * k + [1] * (m - k) + [0] * (n - k)) == total - 1


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 60), st.integers(1, 60), st.integers(0, 2**32 - 1))
def test_rank_order_is_lexicographic(m, n, seed):
    """Two random paths: rank order == lexicographic order of the strings."""
    rng = np.random.default_rng(seed)
    total = mn.multinomial_path_count(m, n)
    a, b = sorted(int(v) for v in rng.integers(0, min(total, 2**62), size=2))
    pa, pb = mn.multinomial_unrank(a, m, n).tolist(), mn.multinomial_unrank(b, m, n).tolist()
    assert (pa < pb) == (a < b) and (pa == pb) == (a == b)


# ----------------------------------------------------------------------------- feasibility
@settings(max_examples=120, deadline=None)
@given(lattices())
def test_feasibility_count_and_best_path_equal_brute_force(case):
    lat, diag = case
    m, n = lat.m, lat.n
    seqs = brute_paths(m, n)
    want = [brute_feasible(lat, diag, s) for s in seqs]
    got = mn.multinomial_feasible_mask(lat, diag, padded(seqs, m + n))
    assert got.tolist() == want
    feas = [s for s, ok in zip(seqs, want, strict=True) if ok]
    assert mn.feasible_multinomial_count(lat, diag) == len(feas)
    for criterion, sign in [("shortest-most-vertices", 1), ("shortest-fewest-vertices", -1)]:
        best = mn.best_multinomial_path(lat, diag, criterion, with_rank=True)
        if not feas:
            assert best is None
            continue
        ref = min(feas, key=lambda s: (-(m + n - len(s)), -sign * vertices(s), s))
        assert best.moves.tolist() == list(ref)
        assert best.diagonals == m + n - len(ref) and best.vertices == vertices(ref)
        assert best.rank == seqs.index(ref)
        assert best.length_cells == pytest.approx(mn.multinomial_path_length(ref))
        assert best.nodes[-1].tolist() == [m, n]


@settings(max_examples=60, deadline=None)
@given(lattices(max_m=5, max_n=4))
def test_all_diagonals_blocked_is_the_binomial_prf(case):
    lat, _ = case
    m, n = lat.m, lat.n
    closed = np.ones((n, m), bool)
    chunk = mn.multinomial_paths(m, n)
    ok = mn.MultinomialFeasibility(lat, closed)(chunk.moves)
    rows = [chunk.path(r).tolist() for r in np.flatnonzero(ok)]
    assert all(2 not in r for r in rows)
    ranks = [rank_of_moves(r) for r in rows]  # multinomial order == binomial PRF order
    assert ranks == sorted(ranks)
    verts = [vertices(r) for r in rows]
    order = sorted(range(len(rows)), key=lambda k: -verts[k])  # stable: PRF index ties
    vector = sorted_paths(lat)
    assert [ranks[k] for k in order] == vector.ranks.tolist()
    assert [verts[k] for k in order] == vector.vertices.tolist()
    assert mn.feasible_multinomial_count(lat, closed) == dp.feasible_path_count(lat)
    best, ref = mn.best_multinomial_path(lat, closed), dp.best_path(lat)
    assert (best is None) == (ref is None)
    if ref is not None:
        assert np.array_equal(best.moves, ref.moves) and best.vertices == ref.vertices


def test_free_large_lattice_count_and_best_path():
    lat = Lattice.free(300, 200)
    assert mn.feasible_multinomial_count(lat) == mn.multinomial_path_count(300, 200)
    best = mn.best_multinomial_path(lat)
    # 200 diagonals, the 100 Rights each between two diagonals (2 turns each; a leading
    # Right would give 1), lexicographically smallest: 2 1 2 1 ... 2 1 2 2 ... 2
    assert best.diagonals == 200 and best.vertices == 200
    assert best.moves.tolist() == [2, 1] * 100 + [2] * 100
    smooth = mn.best_multinomial_path(lat, criterion="shortest-fewest-vertices")
    assert smooth.diagonals == 200 and smooth.vertices == 1
    assert smooth.moves.tolist() == [1] * 100 + [2] * 200
    with pytest.raises(InputError):
        mn.best_multinomial_path(lat, criterion="fastest")
    with pytest.raises(InputError):
        mn.best_multinomial_path(lat, np.zeros((300, 200), bool))


def test_vertex_counts_three_move_types():
    assert mn.multinomial_vertex_count("0202") == 3
    assert mn.multinomial_vertex_count("0011") == 1
    assert mn.multinomial_vertex_count("222") == 0
    batch = padded([(0, 2, 0, 2), (2, 2), (1, 0, 0)], 5)
    assert mn.multinomial_vertex_counts(batch).tolist() == [3, 0, 1]


# ----------------------------------------------------------------------------- geometry
def brute_obstacle_diagonals(m, n, cell, origin, obstacles, c):
    """(blocked (n, m), tie mask) from shapely, independently of prfplan's distances."""
    ox, oy = origin
    blocked = np.zeros((n, m), bool)
    tie = np.zeros((n, m), bool)

    def node_hit(x, y):
        pt = shapely.Point(x, y)
        for ob in obstacles:
            if isinstance(ob, Circle):
                d = math.hypot(x - ob.center[0], y - ob.center[1]) - ob.radius
                if (d < c) if c > 0 else d < 0:
                    return True
            else:
                g = shapely.Polygon(ob.geometry.exterior)
                if (g.distance(pt) < c) if c > 0 else g.contains_properly(pt):
                    return True
        return False

    for j in range(n):
        for i in range(m):
            a = (ox + i * cell, oy + j * cell)
            b = (ox + (i + 1) * cell, oy + (j + 1) * cell)
            line = shapely.LineString([a, b])
            hit = node_hit(*a) or node_hit(*b)
            near = False
            for ob in obstacles:
                if isinstance(ob, Circle):
                    dc = line.distance(shapely.Point(ob.center))
                    d = max(dc - ob.radius, 0.0)
                    hit |= (d < c) if c > 0 else dc < ob.radius
                    near |= abs((d if c > 0 else dc - ob.radius) - (c if c > 0 else 0)) < TIE
                else:
                    g = shapely.Polygon(ob.geometry.exterior)
                    d = line.distance(g)
                    hit |= (d < c) if c > 0 else line.relate_pattern(g, "T********")
                    near |= c > 0 and abs(d - c) < TIE
            blocked[j, i] = hit
            tie[j, i] = near
    return blocked, tie


shapes = st.one_of(
    st.builds(lambda x, y, r: Circle((x, y), r), st.floats(-1, 4), st.floats(-1, 3),
              st.floats(0.05, 1.5)),
    st.builds(lambda x, y, w, h: Rectangle((x, y), (x + w, y + h)), st.floats(-1, 4),
              st.floats(-1, 3), st.floats(0.05, 2), st.floats(0.05, 2)),
    st.builds(lambda x, y, s: Polygon([(x, y), (x + s, y + 0.3 * s), (x + 0.2 * s, y + s)]),
              st.floats(-1, 4), st.floats(-1, 3), st.floats(0.2, 2)),
)


@settings(max_examples=80, deadline=None)
@given(st.integers(1, 6), st.integers(1, 5), st.sampled_from([0.5, 1.0, 0.7]),
       st.lists(shapes, max_size=3), st.sampled_from([0.0, 0.1, 0.35, 0.8]))
def test_blocked_diagonals_vs_shapely(m, n, cell, obstacles, c):
    origin = (-0.3, 0.2)
    got = blocked_diagonals((m, n, cell, origin), obstacles, c)
    want, tie = brute_obstacle_diagonals(m, n, cell, origin, obstacles, c)
    assert got.shape == (n, m) and got.dtype == bool
    assert not ((got != want) & ~tie).any(), (np.argwhere(got != want).tolist(), obstacles, c)


def test_corner_clipping_rectangles_and_occupancy():
    # unit cell (0,0)-(1,1); blocked squares centred on the two other corners
    occ = np.array([[0, 1], [1, 0]], bool)  # rows = y: (x=1, y=0) and (x=0, y=1)
    assert not blocked_diagonals_from_occupancy(occ, 1.0, 0.0)[0, 0]  # touches, no interior
    assert blocked_diagonals_from_occupancy(occ, 1.0, 0.0, corner_touch=True)[0, 0]
    assert blocked_diagonals_from_occupancy(occ, 1.0, 0.01)[0, 0]  # distance 0 < 0.01
    one = np.array([[0, 1], [0, 0]], bool)  # a single corner square also clips it
    assert blocked_diagonals_from_occupancy(one, 2.0, 0.01)[0, 0]
    # the nodes themselves stay free at this clearance: it is the segment that collides
    squares = [Rectangle((0.5, -0.5), (1.5, 0.5)), Rectangle((-0.5, 0.5), (0.5, 1.5))]
    spec = (1, 1, 1.0, (0.0, 0.0))
    assert blocked_diagonals(spec, squares, 0.01)[0, 0]
    assert not blocked_diagonals(spec, squares, 0.0)[0, 0]
    assert blocked_diagonals(spec, squares[:1], 0.3)[0, 0]
    # a rectangle off to the side: blocked exactly when clearance exceeds its distance
    far = [Rectangle((1.6, -0.5), (2.6, 0.5))]
    d = shapely.LineString([(0, 0), (1, 1)]).distance(shapely.box(1.6, -0.5, 2.6, 0.5))
    assert blocked_diagonals(spec, far, d + 1e-6)[0, 0]
    assert not blocked_diagonals(spec, far, d - 1e-6)[0, 0]
    # a Grid with occupancy contributes its squares at its own clearance
    g = Grid.from_occupancy(occ)
    g = Grid(g.m, g.n, g.cell, g.origin, g.fault, g.blocked_right, g.blocked_up, occ, 0.2)
    assert blocked_diagonals(g, [], 0.0)[0, 0]


def test_diagonal_square_d2_hand_values():
    assert diagonal_square_d2(0, 0) == 0 and diagonal_square_d2(1, 0) == 0
    assert diagonal_square_d2(2, 0) == 0.5  # corner (1.5, 0.5) to the segment: 1/sqrt(2)
    assert diagonal_square_d2(2, 1) == 0.25  # face x = 1.5 to the end (1, 1)
    assert diagonal_square_d2(-1, 2) == diagonal_square_d2(2, -1)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 7), st.integers(1, 6), st.integers(0, 2**32 - 1),
       st.sampled_from([0.3, 0.6]), st.sampled_from([0.0, 0.1, 0.5, 0.75, 1.3]),
       st.sampled_from([0.5, 1.0]), st.booleans())
def test_occupancy_diagonals_vs_shapely(w, h, seed, p, c, cell, corner_touch):
    occ = np.random.default_rng(seed).random((h, w)) < p
    got = blocked_diagonals_from_occupancy(occ, cell, c, corner_touch=corner_touch)
    assert got.shape == (h - 1, w - 1)
    ys, xs = np.nonzero(occ)
    boxes = [shapely.box((x - .5) * cell, (y - .5) * cell, (x + .5) * cell, (y + .5) * cell)
             for x, y in zip(xs.tolist(), ys.tolist(), strict=True)]
    for j in range(h - 1):
        for i in range(w - 1):
            line = shapely.LineString([(i * cell, j * cell), ((i + 1) * cell, (j + 1) * cell)])
            if c > 0:
                d = min((line.distance(b) for b in boxes), default=math.inf)
                if abs(d - c) < TIE:
                    continue
                want = d < c
            elif corner_touch:
                want = any(line.intersects(b) for b in boxes)
            else:
                want = any(line.relate_pattern(b, "T********") for b in boxes)
            assert got[j, i] == want, (i, j, c, occ.astype(int).tolist())
