import itertools
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prfplan.engine import engine_of_rank, engine_to_moves, moves_to_str, path_count
from prfplan.errors import InputError, LimitError
from prfplan.grid import Lattice
from prfplan.ranking import (
    SortedPaths,
    format_pages,
    iter_path_records,
    pages_from_values,
    paths_json,
    scan_paths,
    sorted_paths,
    vertex_count,
    vprf_json,
    vprf_pages,
)

V_4X3 = [  # SPEC §1 / paper Fig. 13: V(i2, i1, i3), page k = i3
    [[1, 3, 3, 3, 2], [3, 5, 5, 4], [3, 5, 4], [3, 4], [2]],
    [[2, 4, 4, 3], [4, 6, 5], [4, 5], [3]],
    [[2, 4, 3], [4, 5], [3]],
    [[2, 3], [3]],
    [[1]],
]

TABLE_II = [  # (index, moves, engine, vertices) of the 3x2 grid
    (1, "00111", [1, 1], 1), (2, "01011", [1, 2], 3), (3, "01101", [1, 3], 3),
    (4, "01110", [1, 4], 2), (5, "10011", [2, 1], 2), (6, "10101", [2, 2], 4),
    (7, "10110", [2, 3], 3), (8, "11001", [3, 1], 2), (9, "11010", [3, 2], 3),
    (10, "11100", [4, 1], 1),
]


def test_4x3_pages_all_35_entries():
    pages = vprf_pages(Lattice.free(4, 3))
    assert pages == V_4X3
    assert sum(len(row) for page in pages for row in page) == 35


def test_4x3_page_indexing_is_i2_i1_i3():
    pages = vprf_pages(Lattice.free(4, 3))
    for rank in range(35):
        i3, i2, i1 = engine_of_rank(rank, 4, 3)
        v = vertex_count(engine_to_moves((i3, i2, i1), 4))
        assert pages[i3 - 1][i2 - 1][i1 - 1] == v
    # engine [2 2 2] (1010101) is V(2, 2, 2) = 6, the maximum
    assert pages[1][1][1] == 6


def test_3x2_page_is_table_ii():
    assert vprf_pages(Lattice.free(3, 2)) == [[[1, 3, 3, 2], [2, 4, 3], [2, 3], [1]]]
    flat = [v for row in vprf_pages(Lattice.free(3, 2))[0] for v in row]
    assert flat == [t[3] for t in TABLE_II]


def test_paths_json_is_table_ii_row_for_row():
    records = paths_json(Lattice.free(3, 2))
    assert records == [
        {"index": i, "moves": mv, "engine": e, "vertices": v, "feasible": True}
        for i, mv, e, v in TABLE_II
    ]
    json.dumps(records)  # JSON-serialisable (plain ints, bools, strings)


def test_small_n_page_shapes():
    assert vprf_pages(Lattice.free(0, 0)) == [[[0]]]
    assert vprf_pages(Lattice.free(5, 0)) == [[[0]]]
    assert vprf_pages(Lattice.free(3, 1)) == [[[1, 2, 2, 1]]]
    assert vprf_pages(Lattice.free(0, 3)) == [[[0]]]
    assert vprf_pages(Lattice.with_faults(0, 0, [(0, 0)])) == [[[None]]]
    # n = 4: pages follow the outer engines (i4, i3) in PRF order
    pages = vprf_pages(Lattice.free(2, 4))
    assert len(pages) == path_count(2, 2)
    assert [len(p) for p in pages] == [3, 2, 1, 2, 1, 1]


def test_faults_mark_infeasible_entries():
    # Fault at node (1, 1) and (3, 2) of the 4x3 grid
    lat = Lattice.with_faults(4, 3, [(1, 1), (3, 2)])
    pages = vprf_pages(lat)
    assert pages[0][0] == [1, 3, 3, None, None]
    assert pages[4] == [[1]]
    flat = [v for p in pages for row in p for v in row]
    assert len(flat) == 35
    text = format_pages(pages)
    assert text.splitlines()[0] == "V(:,:,1)"
    assert "X" in text and "None" not in text


def _brute_scan(lat):
    """(moves string, vertices, feasible) of every path, by plain Python, in lex order."""
    m, n = lat.m, lat.n
    out = []
    for ups in itertools.combinations(range(m + n), n):
        s = "".join("0" if k in ups else "1" for k in range(m + n))
        a = b = 0
        ok = not lat.fault[0, 0]
        for c in s:
            if c == "1":
                ok = ok and not lat.blocked_right[b, a]
                a += 1
            else:
                ok = ok and not lat.blocked_up[b, a]
                b += 1
            ok = ok and not lat.fault[b, a]
        out.append((s, sum(x != y for x, y in zip(s, s[1:], strict=False)), bool(ok)))
    out.sort()
    return out


@st.composite
def lattices(draw):
    m = draw(st.integers(0, 6))
    n = draw(st.integers(0, 6))
    p = draw(st.sampled_from([0.0, 0.05, 0.15]))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    return Lattice(m, n, rng.random((n + 1, m + 1)) < p, rng.random((n + 1, m)) < p,
                   rng.random((n, m + 1)) < p)


@settings(max_examples=60, deadline=None)
@given(lattices())
def test_sorted_vector_properties(lat):
    ref = _brute_scan(lat)
    sp = sorted_paths(lat)
    assert isinstance(sp, SortedPaths)
    feasible = [(r, v) for r, (_, v, ok) in enumerate(ref) if ok]
    assert len(sp) == len(feasible)
    assert sp.ranks.tolist() == [r for r, _ in sorted(feasible, key=lambda t: (-t[1], t[0]))]
    keys = list(zip((-sp.vertices).tolist(), sp.ranks.tolist(), strict=True))
    assert keys == sorted(keys)  # vertices descending, ties by index ascending
    for k in range(len(sp)):
        assert ref[sp.ranks[k]][1] == sp.vertices[k]
        assert sp.engine(k) == engine_of_rank(int(sp.ranks[k]), lat.m, lat.n)
    if len(sp):
        assert [moves_to_str(r) for r in sp.moves()] == [ref[r][0] for r in sp.ranks]
    assert sp.indices.tolist() == (sp.ranks + 1).tolist()
    # pages hold the same values, None where infeasible, in PRF order
    flat = [v for p in vprf_pages(lat) for row in p for v in row]
    assert flat == [v if ok else None for _, v, ok in ref]
    # path records agree with everything
    recs = list(iter_path_records(lat, chunk_size=5))
    assert [(r["moves"], r["vertices"], r["feasible"]) for r in recs] == ref
    assert [r["index"] for r in recs] == list(range(1, len(ref) + 1))


def test_vprf_json_layout():
    lat = Lattice.with_faults(3, 2, [(1, 0)])
    doc = vprf_json(lat)
    assert set(doc) == {"m", "n", "pages", "sorted"}
    assert doc["m"] == 3 and doc["n"] == 2
    assert doc["pages"] == [[[1, 3, 3, 2], [None, None, None], [None, None], [None]]]
    assert doc["sorted"] == [
        {"index": 2, "engine": [1, 2], "vertices": 3},
        {"index": 3, "engine": [1, 3], "vertices": 3},
        {"index": 4, "engine": [1, 4], "vertices": 2},
        {"index": 1, "engine": [1, 1], "vertices": 1},
    ]
    assert "null" in json.dumps(doc)


def test_free_3x2_sorted_order():
    sp = sorted_paths(Lattice.free(3, 2))
    assert sp.indices.tolist() == [6, 2, 3, 7, 9, 4, 5, 8, 1, 10]
    assert sp.vertices.tolist() == [4, 3, 3, 3, 3, 2, 2, 2, 1, 1]
    assert sp.engines.shape == (10, 2)


def test_streaming_records_window_and_scan():
    lat = Lattice.free(10, 10)
    recs = list(iter_path_records(lat, start=100, stop=103))
    assert [r["index"] for r in recs] == [101, 102, 103]
    values = scan_paths(Lattice.free(4, 3))
    assert values.vertices.shape == (35,) and values.feasible.all()
    assert values.feasible_engines.shape == (35, 3)


def test_limits_and_bad_inputs():
    with pytest.raises(LimitError, match=r"10x10 grid has C\(20, 10\) = 184756 paths.*1000"
                                         r".*max_paths="):
        vprf_pages(Lattice.free(10, 10), max_paths=1000)
    with pytest.raises(LimitError, match="max_paths="):
        sorted_paths(Lattice.free(10, 10), max_paths=1000)
    with pytest.raises(LimitError):
        paths_json(Lattice.free(10, 10), max_paths=10)
    with pytest.raises(LimitError):
        vprf_json(Lattice.free(10, 10), max_paths=10)
    with pytest.raises(InputError, match="Lattice"):
        vprf_pages((4, 3))
    with pytest.raises(InputError, match=r"expected 35 entries"):
        pages_from_values([1, 2], 4, 3)
