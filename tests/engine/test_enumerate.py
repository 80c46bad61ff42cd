import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prfplan.engine import (
    DEFAULT_MAX_PATHS,
    ENGINE_DTYPE,
    PathChunk,
    check_enumeration_limit,
    engine_of_rank,
    engines_from_moves,
    feasible_mask,
    iter_path_chunks,
    moves_of_rank,
    moves_to_str,
    path_count,
)
from prfplan.errors import InputError, LimitError
from prfplan.grid import Lattice


def brute_force(m, n):
    """All paths as an (R, m+n) uint8 array in lexicographic order (0 < 1)."""
    rows = []
    for ups in itertools.combinations(range(m + n), n):
        row = [1] * (m + n)
        for u in ups:
            row[u] = 0
        rows.append(row)
    rows.sort()
    return np.array(rows, dtype=np.uint8).reshape(len(rows), m + n)


def collect(m, n, **kw):
    chunks = list(iter_path_chunks(m, n, **kw))
    moves = np.concatenate([c.moves for c in chunks]) if chunks else None
    engines = np.concatenate([c.engines for c in chunks]) if chunks else None
    return chunks, moves, engines


def test_table_ii_order_and_chunk_layout():
    (chunk,) = list(iter_path_chunks(3, 2))
    assert isinstance(chunk, PathChunk)
    assert chunk.first_rank == 0 and len(chunk) == 10 and chunk.stop_rank == 10
    assert chunk.moves.dtype == np.uint8 and chunk.moves.shape == (10, 5)
    assert chunk.engines.dtype == ENGINE_DTYPE and chunk.engines.shape == (10, 2)
    assert [moves_to_str(r) for r in chunk.moves] == [
        "00111", "01011", "01101", "01110", "10011",
        "10101", "10110", "11001", "11010", "11100"]
    assert chunk.engines.tolist() == [[1, 1], [1, 2], [1, 3], [1, 4], [2, 1],
                                      [2, 2], [2, 3], [3, 1], [3, 2], [4, 1]]
    assert chunk.ranks.tolist() == list(range(10))
    assert chunk.up_positions.tolist()[5] == [1, 3]


def test_4x3_has_35_paths_including_paper_engines():
    _, moves, engines = collect(4, 3, chunk_size=8)
    assert moves.shape == (35, 7)
    strings = [moves_to_str(r) for r in moves]
    engs = [tuple(e) for e in engines.tolist()]
    assert strings[engs.index((1, 3, 2))] == "0110101"
    assert strings[engs.index((2, 2, 2))] == "1010101"
    assert engs[0] == (1, 1, 1) and engs[-1] == (5, 1, 1)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 7), st.integers(0, 7), st.integers(1, 40))
def test_chunks_equal_brute_force(m, n, chunk_size):
    ref = brute_force(m, n)
    chunks, moves, engines = collect(m, n, chunk_size=chunk_size)
    assert len(chunks) == -(-len(ref) // chunk_size)
    assert all(len(c) <= chunk_size for c in chunks)
    assert sum(len(c) for c in chunks) == path_count(m, n)
    assert moves.shape == (path_count(m, n), m + n)
    assert np.array_equal(moves, ref)
    assert engines.shape == (len(ref), n)
    if n:
        assert np.array_equal(engines, engines_from_moves(ref))
    ranks = [c.first_rank for c in chunks]
    assert ranks == list(range(0, len(ref), chunk_size))


@settings(max_examples=80, deadline=None)
@given(st.data(), st.integers(0, 8), st.integers(0, 8), st.integers(1, 50))
def test_start_stop_and_chunk_size_do_not_change_output(data, m, n, chunk_size):
    total = path_count(m, n)
    start = data.draw(st.integers(0, total))
    stop = data.draw(st.integers(start, total))
    _, full, full_eng = collect(m, n)
    chunks, moves, engines = collect(m, n, chunk_size=chunk_size, start=start, stop=stop)
    if start == stop:
        assert chunks == []
        return
    assert chunks[0].first_rank == start and chunks[-1].stop_rank == stop
    for a, b in zip(chunks, chunks[1:], strict=False):
        assert a.stop_rank == b.first_rank
    assert np.array_equal(moves, full[start:stop])
    assert np.array_equal(engines, full_eng[start:stop])


@settings(max_examples=25, deadline=None)
@given(st.data(), st.integers(0, 60), st.integers(0, 60))
def test_window_of_huge_grid_matches_unranking(data, m, n):
    total = path_count(m, n)
    start = data.draw(st.integers(0, total - 1))
    stop = min(total, start + data.draw(st.integers(1, 30)))
    chunks, moves, engines = collect(m, n, chunk_size=7, start=start, stop=stop)
    for r in range(stop - start):
        assert np.array_equal(moves[r], moves_of_rank(start + r, m, n))
        assert tuple(engines[r].tolist()) == engine_of_rank(start + r, m, n)


def test_degenerate_grids():
    for m, n, expect in [(0, 0, ""), (4, 0, "1111"), (0, 4, "0000")]:
        (chunk,) = list(iter_path_chunks(m, n))
        assert [moves_to_str(r) for r in chunk.moves] == [expect]
        assert chunk.engines.shape == (1, n)
        assert chunk.engines.tolist() == [[1] * n]


def test_stream_of_large_grid_is_lazy():
    it = iter_path_chunks(60, 60, chunk_size=1000)
    first = next(it)
    assert len(first) == 1000 and first.first_rank == 1000 * 0
    second = next(it)
    assert second.first_rank == 1000
    assert moves_to_str(second.moves[0]) == moves_to_str(moves_of_rank(1000, 60, 60))
    with pytest.raises(LimitError, match=r"below 2\*\*63"):
        _ = next(iter_path_chunks(60, 60, start=path_count(60, 60) - 3)).ranks


def test_bad_arguments():
    with pytest.raises(InputError, match=r"^chunk_size: expected an integer >= 1, found 0"):
        iter_path_chunks(3, 2, chunk_size=0)
    with pytest.raises(InputError, match=r"^start: expected a rank in \[0, 10\] for the 3x2 "
                                         r"grid, found 11"):
        iter_path_chunks(3, 2, start=11)
    with pytest.raises(InputError, match=r"^stop: expected a rank in \[start=5, 10\]"):
        iter_path_chunks(3, 2, start=5, stop=4)
    with pytest.raises(InputError, match=r"^m: "):
        iter_path_chunks(-1, 2)


def test_enumeration_limit():
    assert check_enumeration_limit(4, 3, 35) == 35
    assert check_enumeration_limit(40, 40, None) == path_count(40, 40)
    with pytest.raises(LimitError) as err:
        check_enumeration_limit(16, 16, 1000)
    text = str(err.value)
    for piece in ("16x16", "601080390", "1000", "max_paths=", "--limit"):
        assert piece in text
    assert isinstance(err.value, InputError)
    with pytest.raises(LimitError, match=str(DEFAULT_MAX_PATHS)):
        check_enumeration_limit(20, 20)
    with pytest.raises(InputError, match=r"^limit: "):
        check_enumeration_limit(2, 2, -5)


# ---------------------------------------------------------------- feasibility
def path_nodes_edges(row):
    a = b = 0
    nodes, edges = [(0, 0)], []
    for mv in row:
        if mv == 1:
            edges.append(("R", a, b))
            a += 1
        else:
            edges.append(("U", a, b))
            b += 1
        nodes.append((a, b))
    return nodes, edges


def brute_feasible(lat, row):
    nodes, edges = path_nodes_edges(row)
    if any(lat.fault[j, i] for i, j in nodes):
        return False
    for kind, i, j in edges:
        if kind == "R" and lat.blocked_right[j, i]:
            return False
        if kind == "U" and lat.blocked_up[j, i]:
            return False
    return True


@st.composite
def lattices(draw):
    m = draw(st.integers(0, 6))
    n = draw(st.integers(0, 6))
    p = draw(st.sampled_from([0.0, 0.05, 0.15, 0.3]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    return Lattice(m, n, rng.random((n + 1, m + 1)) < p, rng.random((n + 1, m)) < p,
                   rng.random((n, m + 1)) < p)


@settings(max_examples=120, deadline=None)
@given(lattices())
def test_feasible_paths_avoid_faults_and_blocked_edges(lat):
    _, moves, _ = collect(lat.m, lat.n, chunk_size=13)
    ok = feasible_mask(lat, moves)
    assert ok.dtype == bool and ok.shape == (moves.shape[0],)
    for row, flag in zip(moves, ok, strict=True):
        assert flag == brute_feasible(lat, row.tolist())
        if flag:
            nodes, edges = path_nodes_edges(row.tolist())
            assert not any(lat.fault[j, i] for i, j in nodes)
            assert not any(lat.blocked_right[j, i] for k, i, j in edges if k == "R")
            assert not any(lat.blocked_up[j, i] for k, i, j in edges if k == "U")


def test_feasibility_conventions_on_non_square_grid():
    m, n = 4, 2
    free = Lattice.free(m, n)
    _, moves, _ = collect(m, n)
    assert feasible_mask(free, moves).all()
    # start and goal faults kill every path
    assert not feasible_mask(Lattice.with_faults(m, n, [(0, 0)]), moves).any()
    assert not feasible_mask(Lattice.with_faults(m, n, [(4, 2)]), moves).any()
    # blocked_right[j=0, i=3]: edge (3,0)->(4,0): only paths along the bottom to (4,0)
    br = np.zeros((n + 1, m), bool)
    br[0, 3] = True
    lat = Lattice(m, n, np.zeros((n + 1, m + 1), bool), br, np.zeros((n, m + 1), bool))
    bad = [moves_to_str(r) for r, f in zip(moves, feasible_mask(lat, moves), strict=True) if not f]
    assert bad == ["111100"]
    # blocked_up[j=1, i=0]: edge (0,1)->(0,2)
    bu = np.zeros((n, m + 1), bool)
    bu[1, 0] = True
    lat = Lattice(m, n, np.zeros((n + 1, m + 1), bool), np.zeros((n + 1, m), bool), bu)
    bad = [moves_to_str(r) for r, f in zip(moves, feasible_mask(lat, moves), strict=True) if not f]
    assert bad == ["001111"]


def test_feasible_mask_validates():
    lat = Lattice.free(3, 2)
    with pytest.raises(InputError, match=r"expected 5 moves per row"):
        feasible_mask(lat, np.zeros((2, 4), np.uint8))
    with pytest.raises(InputError, match=r"expected 3 Right moves in every row, found 4"):
        feasible_mask(lat, np.array([[1, 1, 1, 1, 0]]))
    with pytest.raises(InputError, match=r"Lattice"):
        feasible_mask((3, 2), np.zeros((0, 5), np.uint8))
    assert feasible_mask(lat, np.zeros((0, 5), np.uint8)).shape == (0,)
