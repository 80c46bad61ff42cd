"""BC-PRF curve fitting: certification bounds, splitting, chunks, samples, metrics."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prfplan.curve import BezierCurve, GeometryChecker
from prfplan.curve.bcprf import (
    _chunks,
    certification_samples,
    corner_count,
    fit_curve,
    join_samples,
    piece_metrics,
)
from prfplan.engine import moves_to_nodes
from prfplan.world import Circle, Rectangle

monotone_moves = st.lists(st.integers(0, 1), min_size=2, max_size=40)


def staircase(moves) -> np.ndarray:
    return moves_to_nodes(np.array(moves, np.uint8)).astype(float)


@settings(max_examples=60, deadline=None)
@given(monotone_moves, st.floats(1e-3, 0.2), st.floats(0.05, 1.0))
def test_certification_bound_holds(moves, tolerance, spacing):
    control = staircase(moves)
    samples, deviation = certification_samples(control, tolerance, spacing)
    curve = BezierCurve(control)
    t = np.linspace(0, 1, samples)
    pts = curve.evaluate(t)
    assert deviation <= tolerance + 1e-15
    assert np.hypot(*np.diff(pts, axis=0).T).max() <= spacing + 1e-12
    # the true curve between samples stays within `deviation` of each chord
    fine = np.linspace(0, 1, 20 * (samples - 1) + 1)
    dense = curve.evaluate(fine)
    k = np.minimum((fine * (samples - 1)).astype(int), samples - 2)
    a, b = pts[k], pts[k + 1]
    ab = b - a
    u = np.clip(np.einsum("ij,ij->i", dense - a, ab) / np.maximum((ab**2).sum(1), 1e-300), 0, 1)
    dist = np.hypot(*(dense - (a + u[:, None] * ab)).T)
    assert dist.max() <= deviation + 1e-9


def test_chunks_cut_at_edge_midpoints_and_cover_the_polygon():
    control = staircase([0, 1] * 50)
    pieces = _chunks(control, 16)
    assert len(pieces) == 7
    for left, right in zip(pieces[:-1], pieces[1:], strict=True):
        np.testing.assert_array_equal(left[-1], right[0])
        # the join is the midpoint of one polygon edge: collinear with its neighbours
        d1, d2 = left[-1] - left[-2], right[1] - right[0]
        assert d1[0] * d2[1] - d1[1] * d2[0] == 0 and d1 @ d2 > 0
    assert np.allclose(pieces[0][0], control[0]) and np.allclose(pieces[-1][-1], control[-1])


def checker_for(obstacles, required):
    clearance = GeometryChecker(obstacles)

    def check(points, deviation):
        report = clearance.check(points, required, deviation)
        return report.ok, report.min_clearance

    return check


@pytest.mark.parametrize("chunk_edges", [None, 4])
def test_split_curve_is_certified_and_g1(chunk_edges):
    control = staircase([0, 1] * 6 + [1, 1, 0, 0])
    obstacles = [Circle((2.6, 3.4), 0.3), Rectangle((4.25, 5.2), (4.8, 5.8))]
    fit = fit_curve(control, checker_for(obstacles, 0.05), 0.01, chunk_edges=chunk_edges,
                    max_spacing=0.25)
    assert fit.ok and len(fit.pieces) > 1
    curve = join_samples(fit.samples)
    assert np.hypot(*np.diff(curve, axis=0).T).max() <= 0.25 + 1e-12
    np.testing.assert_allclose(curve[0], control[0])
    np.testing.assert_allclose(curve[-1], control[-1])
    for a, b in zip(fit.pieces[:-1], fit.pieces[1:], strict=True):
        ta, tb = a.velocity([1.0])[0], b.velocity([0.0])[0]
        assert abs(ta[0] * tb[1] - ta[1] * tb[0]) <= 1e-9 * np.hypot(*ta) * np.hypot(*tb)


def test_unsplit_fit_reports_failure():
    control = staircase([0, 0, 1, 1])
    fit = fit_curve(control, checker_for([Circle((0.4, 1.6), 0.3)], 0.0), 0.01, split=False)
    assert not fit.ok and len(fit.pieces) == 1


@settings(max_examples=40, deadline=None)
@given(monotone_moves)
def test_piece_metrics_match_adaptive_arc_length(moves):
    curve = BezierCurve(staircase(moves))
    length, kappa = piece_metrics(curve)
    assert length == pytest.approx(curve.arc_length(), rel=1e-10)
    t = np.linspace(0, 1, 2001)
    sampled = np.nanmax(np.abs(curve.curvature(t))) if curve.degree >= 2 else 0.0
    assert kappa >= 0.98 * sampled - 1e-9


def test_early_rejection_is_only_a_shortcut():
    control = staircase([0, 1] * 10 + [1, 1, 0, 0])
    obstacles = [Circle((2.6, 3.4), 0.3), Rectangle((4.25, 5.2), (4.8, 5.8)),
                 Circle((6.5, 7.5), 0.2)]
    clearance = GeometryChecker(obstacles)
    check = checker_for(obstacles, 0.05)
    plain = fit_curve(control, check, 0.01, max_spacing=0.25)
    fast = fit_curve(control, check, 0.01, max_spacing=0.25,
                     reject=lambda pts: clearance.collides_at(pts, 0.05))
    assert fast.ok and plain.ok
    assert len(fast.pieces) == len(plain.pieces)
    for a, b in zip(fast.pieces, plain.pieces, strict=True):
        np.testing.assert_array_equal(a.control, b.control)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 5), st.floats(-1, 5)), min_size=1, max_size=30),
       st.sampled_from([0.0, 0.1, 0.3]))
def test_collides_at_means_some_point_collides(points, required):
    from prfplan.curve import OccupancyChecker
    from prfplan.grid import Grid

    pts = np.array(points, float)
    occ = np.zeros((5, 6), bool)
    occ[1:3, 2] = True
    occ[4, 4] = True
    grid = Grid.from_occupancy(occ, cell=1.0)
    for checker in (GeometryChecker([grid]), OccupancyChecker(grid)):
        flagged = checker.collides_at(pts, required)
        report = checker.check(np.vstack([pts, pts[-1:]]) if len(pts) == 1 else pts, required)
        if flagged:  # a flagged point lies on the polyline, so the polyline collides too
            assert not report.ok
        if required > 0:
            assert flagged == bool(np.any(checker.distance(pts) < required))


def test_corner_count_finds_tangent_jumps_only():
    smooth = [BezierCurve(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])),
              BezierCurve(np.array([[1.0, 1.0], [1.0, 2.0], [2.0, 2.0]]))]
    assert corner_count(smooth) == 0  # tangent (0, 1) on both sides of the join
    # a corner piece shrunk onto its node (repeated last control point), then a turn
    shrunk = [BezierCurve(np.array([[0.5, 0.0], [1.0, 0.0], [1.0, 0.0]])),
              BezierCurve(np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 0.5]]))]
    assert corner_count(shrunk) == 1
    polyline = [BezierCurve(np.array([[0.0, 0.0], [1.0, 0.0]])),
                BezierCurve(np.array([[1.0, 0.0], [2.0, 1.0]])),
                BezierCurve(np.array([[2.0, 1.0], [3.0, 2.0]]))]
    assert corner_count(polyline) == 1  # the 45-degree kink, not the straight join
    assert corner_count(polyline[:1]) == 0


@pytest.mark.parametrize("compiled", [True, False])
def test_piece_curvatures_are_piece_metrics(monkeypatch, compiled):
    """The batched curvatures equal ``piece_metrics`` piece by piece, bit for bit, with
    straight pieces 0, in both the compiled and the Python state."""
    from prfplan import jit
    from prfplan.curve.bcprf import piece_curvatures

    monkeypatch.setattr(jit, "_compiled_in_use", compiled)
    rng = np.random.default_rng(7)
    pieces = [BezierCurve(np.cumsum(rng.uniform(0.1, 1.0, (k, 2)), axis=0))
              for k in (2, 3, 4, 7, 2, 12, 40, 3)]
    expected = [piece_metrics(p)[1] if p.degree > 1 else 0.0 for p in pieces]
    assert piece_curvatures(pieces) == expected
    assert piece_curvatures([]) == []
