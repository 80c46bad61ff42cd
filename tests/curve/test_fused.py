"""The fused compiled certification (:mod:`prfplan.curve.fused`) equals the Python path
(:func:`prfplan.curve.bcprf.fit_curve` with the checker's verdict) bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from numba.typed import List

from prfplan import jit
from prfplan.curve.bcprf import certify_piece, fit_curve, piece_metrics
from prfplan.curve.bezier import (
    PARALLEL_SAMPLES,
    WINDOW_TOL,
    BezierCurve,
    _eval_kernel,
    _eval_kernel_2d_parallel,
)
from prfplan.curve.fused import (
    _unit_grid,
    certify_rows_occupancy,
    fit_curve_occupancy,
)
from prfplan.curve.occupancy import OccupancyChecker
from prfplan.engine import moves_to_nodes


@pytest.fixture(autouse=True, scope="module")
def _compiled():
    jit.use_compiled()  # the fused path runs once numba is set up (as after any big plan)


def _python_fit(control, checker, required, tolerance, **kw):
    reject = kw.pop("reject", True)
    return fit_curve(control, lambda p, d: checker.verdict(p, required, d), tolerance,
                     reject=(lambda p: checker.collides_at(p, required)) if reject else None,
                     **kw)


def _per_piece(rows):
    """:func:`certify_rows_occupancy`'s rows as ``[(ok, clearance, points)]`` per piece."""
    assert rows is not None
    oks, clearances, points, cuts = rows
    assert cuts[0] == 0 and cuts[-1] == len(points)
    return [(ok, clearance, points[a:b]) for ok, clearance, a, b in
            zip(oks, clearances, cuts[:-1], cuts[1:], strict=True)]


def _assert_same(a, b):
    assert set(vars(a)) == set(vars(b))  # every field of a CurveFit, however it was built
    assert a.kind == b.kind
    assert len(a.pieces) == len(b.pieces)
    for p, q in zip(a.pieces, b.pieces, strict=True):
        assert p.control.shape == q.control.shape
        assert np.array_equal(p.control, q.control)
    for p, q in zip(a.samples, b.samples, strict=True):
        assert p.shape == q.shape and np.array_equal(p, q)
    assert a.ok == b.ok
    assert a.polyline_pieces == b.polyline_pieces
    assert np.float64(a.min_clearance).tobytes() == np.float64(b.min_clearance).tobytes()


def _random_leg(rng, size):
    """A monotone staircase through a random grid, the cells under it cleared."""
    moves = rng.permutation(np.repeat(np.array([0, 1], np.uint8), size - 1))
    nodes = moves_to_nodes(moves)
    occ = rng.random((size, size)) < rng.uniform(0.05, 0.35)
    occ[nodes[:, 1], nodes[:, 0]] = False
    return nodes.astype(float), occ


@pytest.mark.parametrize("seed", range(24))
def test_fused_fit_equals_python_path(seed):
    rng = np.random.default_rng(seed)
    size = int(rng.integers(4, 90))
    nodes, occ = _random_leg(rng, size)
    cell = float(rng.choice([1.0, 0.05, 0.3]))
    origin = rng.uniform(-5, 5, 2)
    control = origin + cell * nodes
    checker = OccupancyChecker(occ, cell=cell, origin=origin,
                               outside_blocked=bool(rng.integers(0, 2)))
    required = float(rng.choice([0.0, 0.0, 0.2 * cell, 0.45 * cell]))
    tolerance = min(cell / 20, 0.01)
    kw = dict(max_spacing=cell / 4, split=bool(rng.integers(0, 4)),
              chunk_edges=int(rng.choice([4, 32])) if rng.integers(0, 2) else None,
              max_depth=int(rng.choice([2, 5, 40])), reject=bool(rng.integers(0, 3)))
    fused = fit_curve_occupancy(control, checker, required, tolerance, **kw)
    python = _python_fit(control, checker, required, tolerance, **kw)
    _assert_same(fused, python)
    if fused.ok:
        assert len(fused.shapes) == len(fused.pieces)
        for piece, shape in zip(fused.pieces, fused.shapes, strict=True):
            assert shape == piece_metrics(piece)
    else:
        assert fused.shapes == ()


def test_split_fit_after_several_failed_unsplit_fits_skips_the_first_curve_too():
    """The planner may try several candidates unsplit before splitting the first: each
    of the last REJECTED_KEPT rejected curves is remembered, and the split fit of any of
    them still equals the Python path."""
    from prfplan.curve import fused

    rng = np.random.default_rng(77)
    rejected = []
    while len(rejected) < 3:
        nodes, occ = _random_leg(rng, int(rng.integers(30, 90)))
        checker = OccupancyChecker(occ)
        if not fit_curve_occupancy(nodes, checker, 0.0, 0.01, split=False,
                                   max_spacing=0.25).ok:
            rejected.append((nodes, checker))
    terms = (0.0, 0.01, 0.25, True)
    for nodes, checker in rejected:
        assert fused._rejected_before(np.array(nodes, float), checker, terms)
        assert not fused._rejected_before(np.array(nodes, float), checker,
                                          (0.0, 0.02, 0.25, True))
    for _ in range(fused.REJECTED_KEPT):  # older ones are forgotten
        fused._remember_rejected(np.zeros((2, 2)), rejected[0][1], terms)
    assert not fused._rejected_before(np.array(rejected[1][0], float), rejected[1][1], terms)
    nodes, checker = rejected[0]
    kw = dict(max_spacing=0.25, chunk_edges=32)
    _assert_same(fit_curve_occupancy(nodes, checker, 0.0, 0.01, split=True, **kw),
                 _python_fit(nodes, checker, 0.0, 0.01, split=True, **kw))


@pytest.mark.parametrize("seed", range(4))
def test_fused_fit_without_shapes_is_the_same_fit(seed):
    """``shapes=False`` leaves :attr:`CurveFit.shapes` empty and changes nothing else."""
    rng = np.random.default_rng(300 + seed)
    nodes, occ = _random_leg(rng, int(rng.integers(8, 60)))
    checker = OccupancyChecker(occ)
    for split in (False, True):
        kw = dict(max_spacing=0.25, split=split, chunk_edges=4 if split else None)
        with_shapes = fit_curve_occupancy(nodes, checker, 0.0, 0.01, **kw)
        without = fit_curve_occupancy(nodes, checker, 0.0, 0.01, shapes=False, **kw)
        _assert_same(without, with_shapes)
        assert without.shapes == ()
        if with_shapes.ok:
            assert with_shapes.shapes == tuple(piece_metrics(p) for p in without.pieces)


def test_fused_fit_on_an_empty_map_and_a_big_leg():
    rng = np.random.default_rng(7)
    nodes, occ = _random_leg(rng, 400)  # degree ~800: parallel-size evaluations
    for grid in (occ, np.zeros_like(occ)):
        checker = OccupancyChecker(grid)
        fused = fit_curve_occupancy(nodes, checker, 0.0, 0.01, max_spacing=0.25,
                                    chunk_edges=32)
        _assert_same(fused, _python_fit(nodes, checker, 0.0, 0.01, max_spacing=0.25,
                                        chunk_edges=32))
    assert fused.ok and len(fused.pieces) == 1  # the empty map certifies the whole curve
    assert fused.shapes[0] == piece_metrics(fused.pieces[0])


def test_unit_grid_is_linspace():
    for n in [1, 2, 3, 7, 64, 65, 100, 999, 4096, 12345]:
        assert np.array_equal(_unit_grid(n), np.linspace(0.0, 1.0, n))


@pytest.mark.parametrize("degree", [3, 50, 900])
def test_serial_and_parallel_evaluation_agree(degree):
    rng = np.random.default_rng(degree)
    P = np.cumsum(rng.random((degree + 1, 2)), axis=0)
    ts = np.linspace(0.0, 1.0, 5000)
    serial, parallel = np.empty((ts.size, 2)), np.empty((ts.size, 2))
    _eval_kernel(P, ts, WINDOW_TOL, serial)
    _eval_kernel_2d_parallel(P, ts, WINDOW_TOL, parallel)
    assert np.array_equal(serial, parallel)
    assert np.array_equal(BezierCurve(P).evaluate_unchecked(ts), serial)


def test_compiled_chunks_equal_python_chunks():
    from prfplan.curve.bcprf import _chunks
    from prfplan.curve.fused import _push_chunks, _round_half_even

    for v in [0.5, 1.5, 2.5, 2.4999999999999996, 3.5000000000000004, 7.0, 1e6 + 0.5]:
        assert _round_half_even(v) == int(np.round(v))
    rng = np.random.default_rng(3)
    for total in list(range(3, 140)) + [1999, 2000, 4001]:
        P = rng.random((total + 1, 2))
        for edges in (1, 2, 5, 32, 33):
            stack, depths = List([P[:1].copy()]), List([0])
            _push_chunks(P, edges, stack, depths)
            expected = _chunks(P, edges)
            assert len(stack) - 1 == len(expected) and list(depths)[1:] == [1] * len(expected)
            for got, want in zip(reversed(list(stack)[1:]), expected, strict=True):
                assert np.array_equal(got, want)


@pytest.mark.parametrize("seed", range(12))
def test_compiled_verdict_and_rejecter_equal_the_checker(seed):
    """The skips of :func:`prfplan.curve.fused._far` never change an answer: random walks
    of short steps over random maps, across the map's rim too."""
    from prfplan.curve.fused import _collides, _verdict

    rng = np.random.default_rng(100 + seed)
    rows, cols, cell, origin, checker, args = _random_map(rng, 3, (0.0, 0.5))
    for _ in range(40):
        start = origin + cell * rng.uniform(-2, [cols + 1, rows + 1])
        steps = rng.normal(0, 0.15 * cell, size=(int(rng.integers(2, 60)), 2))
        pts = np.ascontiguousarray(start + np.cumsum(steps, axis=0))
        if rng.integers(0, 3) == 0:  # a point on a cell boundary or corner
            pts[0] = origin + cell * (np.round(pts[0] / cell - origin / cell) + 0.5)
        required = float(rng.choice([0.0, 0.0, 0.1 * cell, 0.6 * cell]))
        deviation = float(rng.choice([0.0, 1e-3 * cell]))
        want = checker.verdict(pts, required, deviation)
        got = _verdict(pts, deviation, *args, required, False)
        assert got[0] == want[0]
        assert np.float64(got[1]).tobytes() == np.float64(want[1]).tobytes()
        assert _verdict(pts, deviation, *args, required, True)[0] == want[0]
        assert _collides(pts, *args[:5], args[6], args[7], required) == \
            checker.collides_at(pts, required)


def test_corner_count_equals_the_join_by_join_count():
    from prfplan.curve.bcprf import _corner_count_reference, corner_count

    rng = np.random.default_rng(11)
    for _ in range(300):
        pieces, point = [], rng.normal(size=2)
        heading = rng.uniform(0, 2 * np.pi)
        for _k in range(int(rng.integers(1, 12))):
            kind = rng.integers(0, 4)
            # the join turns by about 1e-6 rad (the threshold), by a corner, or not at all
            heading += [0.0, 1e-6 * rng.uniform(0.5, 1.5), rng.normal(), 0.0][kind]
            d = np.array([np.cos(heading), np.sin(heading)])
            ctrl = [point, point + rng.uniform(0.1, 2) * d]
            ctrl += list(ctrl[-1] + np.cumsum(rng.normal(size=(int(rng.integers(0, 4)), 2)),
                                              axis=0))
            if kind == 3:
                ctrl = [point, point]  # degenerate: no direction
            else:
                end_d = ctrl[-1] - ctrl[-2]
                heading = np.arctan2(end_d[1], end_d[0])
            point = ctrl[-1]
            pieces.append(BezierCurve(np.array(ctrl)))
        assert corner_count(pieces) == _corner_count_reference(pieces)
    A, B = rng.normal(size=(5000, 2)), rng.normal(size=(5000, 2))
    stacked = np.matmul(A[:, None, :], B[:, :, None]).reshape(-1)
    assert np.array_equal(stacked, [a @ b for a, b in zip(A, B, strict=True)])


def _random_pieces(rng, cols, rows, cell, origin, count):
    """Segments, cubics and a few higher-degree pieces wandering over (and off) a map."""
    pieces = []
    for _ in range(count):
        degree = int(rng.choice([1, 1, 3, 3, 3, 6]))
        start = rng.uniform(-1, [cols + 1, rows + 1])
        steps = rng.normal(0, rng.choice([0.3, 2.0]), size=(degree, 2))
        nodes = np.vstack((start, start + np.cumsum(steps, axis=0)))
        pieces.append(BezierCurve(origin + cell * nodes))
    return pieces


@pytest.mark.parametrize("seed", range(12))
def test_batch_certification_equals_piece_by_piece(seed):
    """:func:`certify_rows_occupancy` gives :func:`certify_piece`'s verdict, clearance
    and sample points, bit for bit, piece by piece and in order."""
    rng = np.random.default_rng(200 + seed)
    rows, cols = (int(v) for v in rng.integers(3, 50, size=2))
    occ = rng.random((rows, cols)) < rng.uniform(0.0, 0.4)
    if seed == 0:
        occ[:] = False  # the empty map: clearance inf
    cell = float(rng.choice([1.0, 0.05, 0.3]))
    origin = rng.uniform(-3, 3, 2)
    checker = OccupancyChecker(occ, cell=cell, origin=origin,
                               outside_blocked=bool(rng.integers(0, 2)))
    required = float(rng.choice([0.0, 0.0, 0.2 * cell, 0.45 * cell]))
    tolerance = float(rng.choice([cell / 20, 1e-3]))
    spacing = float(rng.choice([cell / 4, np.inf]))
    pieces = _random_pieces(rng, cols, rows, cell, origin, 30)
    got = _per_piece(certify_rows_occupancy([p.control for p in pieces], checker, required,
                                            tolerance, spacing))
    assert len(got) == len(pieces)
    oks = []
    for piece, (ok, clearance, points) in zip(pieces, got, strict=True):
        want_ok, want_clearance, want_points = certify_piece(
            piece, lambda p, d: checker.verdict(p, required, d), tolerance, spacing)
        assert ok == bool(want_ok)
        assert np.float64(clearance).tobytes() == np.float64(want_clearance).tobytes()
        assert points.shape == want_points.shape and np.array_equal(points, want_points)
        oks.append(ok)
    if seed:
        assert 0 < sum(oks) < len(oks)  # both verdicts were compared
    empty = certify_rows_occupancy([], checker, required, tolerance, spacing)
    assert empty is not None and empty[0] == empty[1] == [] and empty[3] == [0]
    assert empty[2].shape == (0, 2)


def test_batch_certification_of_long_pieces_equals_piece_by_piece():
    """Pieces with more than PARALLEL_SAMPLES samples (the Python path evaluates them
    with the parallel kernel) and a degree-1 one, on a sparse map."""
    rng = np.random.default_rng(5)
    occ = rng.random((120, 120)) < 0.02
    checker = OccupancyChecker(occ, cell=0.5)
    pieces = [BezierCurve(np.array([[1.0, 1.0], [20.0, 55.0], [40.0, 2.0], [59.0, 58.0]])),
              BezierCurve(np.array([[0.3, 59.0], [59.5, 0.2]])),
              BezierCurve(np.cumsum(rng.random((9, 2)) * 6.0, axis=0))]
    got = _per_piece(certify_rows_occupancy([p.control for p in pieces], checker, 0.0, 1e-3,
                                            0.01))
    for piece, (ok, clearance, points) in zip(pieces, got, strict=True):
        want = certify_piece(piece, lambda p, d: checker.verdict(p, 0.0, d), 1e-3, 0.01)
        assert len(points) > PARALLEL_SAMPLES
        assert (ok, np.float64(clearance).tobytes()) == \
            (bool(want[0]), np.float64(want[1]).tobytes())
        assert np.array_equal(points, want[2])


def test_paired_evaluation_equals_the_kernel():
    """:func:`prfplan.curve.fused._evaluate_pairs` (two points' sums stepped together) and
    :func:`_evaluate` give :func:`_eval_kernel`'s points bit for bit: ends, degree 0 and 1,
    windows cut by the tolerance (high degree near the ends), odd and even counts."""
    from prfplan.curve.fused import _evaluate, _evaluate_pairs

    rng = np.random.default_rng(21)
    for degree_a, degree_b in [(0, 0), (0, 5), (1, 1), (2, 40), (33, 31), (200, 3), (900, 899)]:
        A = np.cumsum(rng.normal(size=(degree_a + 1, 2)), axis=0)
        B = np.cumsum(rng.normal(size=(degree_b + 1, 2)), axis=0)
        ts = np.concatenate(([0.0, 1.0, 1e-9, 1 - 1e-9], rng.random(60),
                             np.linspace(0, 1, 37)))
        ss = rng.permutation(ts)
        got_a, got_b = np.empty((ts.size, 2)), np.empty((ts.size, 2))
        _evaluate_pairs(A, ts, got_a, B, ss, got_b)
        want_a, want_b = np.empty((ts.size, 2)), np.empty((ts.size, 2))
        _eval_kernel(A, ts, WINDOW_TOL, want_a)
        _eval_kernel(B, ss, WINDOW_TOL, want_b)
        assert np.array_equal(got_a, want_a) and np.array_equal(got_b, want_b)
        for count in (0, 1, 2, 7, 64):
            grid = _unit_grid(count) if count else np.zeros(0)
            want = np.empty((count, 2))
            if count:
                _eval_kernel(A, grid, WINDOW_TOL, want)
            assert np.array_equal(_evaluate(A, grid), want)


def test_fused_piece_metrics_equal_the_kernel():
    from prfplan.curve.bcprf import _piece_metrics_kernel
    from prfplan.curve.bezier import _GL_W, _GL_X
    from prfplan.curve.fused import _shape

    rng = np.random.default_rng(22)
    for degree in [1, 2, 3, 5, 9, 17, 33, 64, 150]:
        for _ in range(5):
            P = np.cumsum(rng.random((degree + 1, 2)) * rng.uniform(0.01, 3), axis=0)
            got = _shape(P, _GL_X, _GL_W)
            if degree == 1:
                assert got == (float(np.hypot(*(P[1] - P[0]))), 0.0)
                continue
            want = _piece_metrics_kernel(P, max(4, (degree + 1) // 2), _GL_X, _GL_W)
            assert np.float64(got[0]).tobytes() == np.float64(want[0]).tobytes()
            assert np.float64(got[1]).tobytes() == np.float64(want[1]).tobytes()


def _random_map(rng, min_size: int, density: tuple[float, float]):
    """``(rows, cols, cell, origin, checker, kernel args)`` of a random occupancy map of
    ``min_size`` to 39 cells a side and a density drawn from ``density``: the checker's
    arrays as the fused kernels take them."""
    rows, cols = (int(v) for v in rng.integers(min_size, 40, size=2))
    occ = rng.random((rows, cols)) < rng.uniform(*density)
    cell = float(rng.choice([1.0, 0.05]))
    origin = rng.uniform(-3, 3, 2)
    checker = OccupancyChecker(occ, cell=cell, origin=origin,
                               outside_blocked=bool(rng.integers(0, 2)))
    args = (checker.occupied, checker._sat, checker.origin[0], checker.origin[1], cell,
            checker.horizon, checker.outside_blocked, checker.empty)
    return rows, cols, cell, origin, checker, args


@pytest.mark.parametrize("seed", range(6))
def test_verdict_with_a_known_clearance_keeps_the_verdict_and_the_least_clearance(seed):
    """With ``known`` (the least clearance of the pieces kept so far) the verdict searches
    only what can change it: the same ``ok``, and ``min(known, clearance)`` bit for bit."""
    from prfplan.curve.fused import _verdict

    rng = np.random.default_rng(300 + seed)
    rows, cols, cell, origin, checker, args = _random_map(rng, 4, (0.05, 0.4))
    for _ in range(60):
        start = origin + cell * rng.uniform(0, [cols, rows])
        steps = rng.normal(0, 0.1 * cell, size=(int(rng.integers(2, 40)), 2))
        pts = np.ascontiguousarray(start + np.cumsum(steps, axis=0))
        required = float(rng.choice([0.0, 0.0, 0.1 * cell, 0.3 * cell]))
        deviation = float(rng.choice([0.0, 1e-3 * cell, 0.0123 * cell]))
        ok, clearance = _verdict(pts, deviation, *args, required, False)
        for known in (clearance, np.nextafter(clearance, -np.inf), np.nextafter(clearance, np.inf),
                      clearance - 0.3 * cell, clearance + 0.3 * cell, required, -np.inf, 0.0):
            for decide_only in (False, True):
                got_ok, got = _verdict(pts, deviation, *args, required, decide_only, known)
                assert got_ok == ok
                if not decide_only or ok:
                    assert np.float64(min(known, got)).tobytes() == \
                        np.float64(min(known, clearance)).tobytes()


@pytest.mark.parametrize("seed", range(6))
def test_split_fit_after_a_failed_unsplit_fit_equals_python_path(seed):
    """The planner fits a leg unsplit, then split: the split fit skips the whole-curve
    certification that just failed, and still equals the Python path bit for bit."""
    from prfplan.curve import fused

    rng = np.random.default_rng(400 + seed)
    nodes, occ = _random_leg(rng, int(rng.integers(30, 120)))
    checker = OccupancyChecker(occ)
    required = float(rng.choice([0.0, 0.2]))
    kw = dict(max_spacing=0.25, chunk_edges=int(rng.choice([4, 32])))
    whole = fit_curve_occupancy(nodes, checker, required, 0.01, split=False, **kw)
    if whole.ok:
        return
    assert fused._rejected_before(np.array(nodes, float), checker,
                                  (required, 0.01, 0.25, True))
    assert not fused._rejected_before(np.array(nodes, float) + 1e-9, checker,
                                      (required, 0.01, 0.25, True))
    assert not fused._rejected_before(np.array(nodes, float), OccupancyChecker(occ),
                                      (required, 0.01, 0.25, True))
    assert not fused._rejected_before(np.array(nodes, float), checker,
                                      (required, 0.02, 0.25, True))
    split = fit_curve_occupancy(nodes, checker, required, 0.01, split=True, **kw)
    _assert_same(split, _python_fit(nodes, checker, required, 0.01, split=True, **kw))
    for piece, shape in zip(split.pieces, split.shapes, strict=False):
        assert shape == piece_metrics(piece)


@pytest.mark.parametrize("seed", range(6))
def test_certify_before_the_coarse_test_keeps_every_answer(seed):
    """A piece that is split when rejected is certified before its coarse points are
    tested; the verdict, and when certified the clearance and samples, equal the
    coarse-test-first order (``decide_only=False``), and a certified margin proves the
    coarse points clear (:func:`prfplan.curve.fused._coarse_clear`)."""
    from prfplan.curve.bcprf import _sampling_kernel
    from prfplan.curve.fused import _certify, _coarse_clear, _collides, _evaluate

    rng = np.random.default_rng(500 + seed)
    rows, cols, cell, origin, checker, args = _random_map(rng, 8, (0.02, 0.3))
    clear = long = 0
    for piece in _random_pieces(rng, cols, rows, cell, origin, 60):
        P = np.ascontiguousarray(piece.control)
        if len(P) < 3:
            continue
        required = float(rng.choice([0.0, 0.0, 0.1 * cell]))
        tolerance = float(rng.choice([cell / 20, cell / 2000]))
        long += _sampling_kernel(P, tolerance, cell / 4)[0] > 64  # the coarse test runs
        fast = _certify(P, tolerance, cell / 4, True, *args, required, True, np.inf)
        slow = _certify(P, tolerance, cell / 4, True, *args, required, False, np.inf)
        assert fast[0] == slow[0]
        if slow[0]:
            assert np.float64(fast[1]).tobytes() == np.float64(slow[1]).tobytes()
            assert np.array_equal(fast[2], slow[2])
            if _coarse_clear(P, slow[1], required, cell):
                clear += 1
                coarse = _evaluate(P, _unit_grid(min(len(slow[2]), 32 + len(P) - 1)))
                assert not _collides(coarse, *args[:5], args[6], args[7], required)
    assert long >= 5 and clear  # the reordered path ran, and its shortcut was taken


@pytest.mark.parametrize("seed", range(8))
def test_chunked_split_verdict_equals_evaluate_then_verdict(seed):
    """:func:`prfplan.curve.fused._verdict_split` (points evaluated round by round of the
    verdict's coarse-to-fine order, stopping at the first segment that proves a
    collision) gives the verdict of all the points, and, when it certifies, that
    clearance and all the points bit for bit; a rejection returns no wrong point."""
    from prfplan.curve.fused import _evaluate, _verdict, _verdict_split

    rng = np.random.default_rng(700 + seed)
    rows, cols, cell, origin, checker, args = _random_map(rng, 4, (0.0, 0.4))
    for _ in range(40):
        degree = int(rng.integers(2, 40))
        start = origin + cell * rng.uniform(0, [cols, rows])
        P = np.ascontiguousarray(start + np.cumsum(rng.normal(0, 0.6 * cell, (degree + 1, 2)),
                                                   axis=0))
        samples = int(rng.choice([2, 3, 31, 32, 33, 64, 65, 97, 200]))
        required = float(rng.choice([0.0, 0.0, 0.1 * cell, 0.3 * cell]))
        deviation = float(rng.choice([0.0, 1e-3 * cell]))
        points = _evaluate(P, _unit_grid(samples))
        for known in (np.inf, 0.2 * cell, required):
            ok, clearance = _verdict(points, deviation, *args, required, True, known)
            got_ok, got, got_points = _verdict_split(P, samples, deviation, *args, required,
                                                     known)
            assert got_ok == ok
            assert np.array_equal(got_points, points[:len(got_points)])
            if ok:
                assert np.float64(got).tobytes() == np.float64(clearance).tobytes()
                assert len(got_points) == samples
