"""G2 spiral-blend smoothing of route polylines (prfplan.curve.smooth)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, box

from prfplan import jit
from prfplan.curve.bcprf import piece_curvatures
from prfplan.curve.bezier import BezierCurve
from prfplan.curve.smooth import (
    PieceControls,
    SmoothCurve,
    blend_controls,
    blend_factors,
    max_piece_curvature,
    smooth_route,
    tabulated_blend_factors,
)
from prfplan.errors import InputError

DENSE = np.linspace(0.0, 1.0, 4001)


def always(piece: BezierCurve) -> tuple[bool, float]:
    return True, 1.0


def turn_route(deg: float, leg: float = 10.0) -> np.ndarray:
    th = math.radians(deg)
    return np.array([[0.0, 0.0], [leg, 0.0], [leg + leg * math.cos(th), leg * math.sin(th)]])


def dense_points(curve: SmoothCurve) -> np.ndarray:
    return np.vstack([p.evaluate(DENSE) for p in curve.pieces])


def dense_curvature(curve: SmoothCurve) -> np.ndarray:
    return np.concatenate([p.curvature(DENSE) for p in curve.pieces if p.degree > 1])


def tangent(piece: BezierCurve, t: float) -> np.ndarray:
    v = piece.derivative().evaluate(t)[0]
    return v / np.hypot(*v)


def assert_g1(curve: SmoothCurve, tol: float = 1e-7) -> None:
    for p, q in zip(curve.pieces[:-1], curve.pieces[1:], strict=True):
        assert np.array_equal(p.end, q.start)
        assert np.hypot(*(tangent(p, 1.0) - tangent(q, 0.0))) <= tol


def assert_g2(curve: SmoothCurve, tol: float = 1e-7) -> None:
    for p, q in zip(curve.pieces[:-1], curve.pieces[1:], strict=True):
        k1, k2 = p.curvature(1.0)[0], q.curvature(0.0)[0]
        assert abs(k1 - k2) <= tol * max(1.0, abs(k1))


def route_distance(curve: SmoothCurve, point) -> float:
    pts = dense_points(curve)
    return LineString(pts).distance(Point(point))


# --------------------------------------------------------------------------- the spiral


@pytest.mark.parametrize("phi", [0.01, 0.3, 1.0, math.pi / 2, 2.5, 3.0])
def test_blend_factors_match_the_geometry(phi):
    K, E = blend_factors(phi)
    W = np.array([[1.0, 2.0]])
    a, b = np.array([[1.0, 0.0]]), np.array([[math.cos(phi), math.sin(phi)]])
    d = 2.5
    first, second = blend_controls(W, a, b, np.array([d]))
    pieces = [BezierCurve(first[0]), BezierCurve(second[0])]
    k = np.abs(np.concatenate([p.curvature(np.linspace(0, 1, 20001)) for p in pieces]))
    assert k.max() <= K[0] / d * (1 + 1e-9)
    assert k.max() >= K[0] / d * (1 - 1e-7)
    # closed form of the joint curvature (the peak is within 3e-5 of it)
    joint = 2 / 3 * (1 - 0.2006 - 0.4534) / 0.4534**2 * math.sin(phi / 2) / math.cos(phi / 2) ** 2
    assert joint <= K[0] <= joint * (1 + 1e-4)
    # apex deviation: towards the inside (the left for this left turn)
    apex = pieces[0].end - W[0]
    assert np.isclose(np.hypot(*apex), E[0] * d, rtol=1e-12)
    assert np.dot(apex, b[0] - a[0]) > 0
    # zero curvature at the straight ends, G2 at the joint
    assert abs(pieces[0].curvature(0.0)[0]) < 1e-12 and abs(pieces[1].curvature(1.0)[0]) < 1e-12
    assert np.isclose(pieces[0].curvature(1.0)[0], pieces[1].curvature(0.0)[0], rtol=1e-10)
    assert np.hypot(*(tangent(pieces[0], 1.0) - tangent(pieces[1], 0.0))) < 1e-12


@settings(max_examples=200)
@given(st.floats(1e-4, math.pi - 1e-3))
def test_tabulated_blend_factors_bound_the_numeric_peak(phi):
    """The layout's fast K never under-estimates the peak curvature factor (so a blend it
    sizes honours the radius) and is within 2e-7 of it."""
    K, E = blend_factors(phi)
    fast_K, fast_E = tabulated_blend_factors(phi)
    assert K[0] <= fast_K[0] <= K[0] * (1 + 2e-7)
    assert fast_E[0] == E[0]


def test_push_is_apex_deviation_plus_slack():
    route = np.array([[-5.0, 0.0], [0.0, 0.0], [3.0, 4.0]])
    c = smooth_route(route, always, min_turn_radius=1.0, slack=0.03)
    V = c.vertices
    a, b = V[1] - V[0], V[2] - V[1]
    a, b = a / np.hypot(*a), b / np.hypot(*b)
    phi = math.atan2(abs(a[0] * b[1] - a[1] * b[0]), np.dot(a, b))
    K, E = blend_factors(phi)
    assert np.isclose(np.hypot(*(V[1] - route[1])), E[0] * c.blend_sizes[0] + 0.03, rtol=1e-8)
    # the blend is as large as the radius asks (sized by the tabulated K: at most 2e-7 more)
    assert K[0] * 1.0 <= c.blend_sizes[0] <= K[0] * 1.0 * (1 + 2e-7)
    assert abs(route_distance(c, route[1]) - 0.03) <= 1e-5  # the apex is the nearest point


# --------------------------------------------------------------------------- continuity


@pytest.mark.parametrize("deg", [10, 30, 60, 90, 135])
def test_single_turn_g2_ends_radius_and_slack(deg):
    route = turn_route(deg, leg=100.0)
    c = smooth_route(route, always, min_turn_radius=1.0, slack=0.05)
    assert c.ok
    assert np.array_equal(c.pieces[0].start, route[0])
    assert np.array_equal(c.pieces[-1].end, route[-1])
    assert_g1(c)
    assert_g2(c)
    assert c.radius_met
    k = np.abs(dense_curvature(c))
    assert k.max() <= 1.0 * (1 + 1e-7)
    assert c.max_curvature >= k.max()
    assert route_distance(c, route[1]) >= 0.05 - 1e-6
    assert np.isclose(c.length, sum(p.arc_length() for p in c.pieces), rtol=1e-10)


def test_sharp_turn_cannot_meet_the_radius_but_stays_g2_and_clear():
    route = turn_route(170.0)
    c = smooth_route(route, always, min_turn_radius=1.0, slack=0.05)
    assert c.ok and not c.radius_met
    assert_g1(c)
    assert_g2(c)
    assert route_distance(c, route[1]) >= 0.05 - 1e-6
    assert c.max_curvature >= np.abs(dense_curvature(c)).max()


def test_curve_bends_outside_each_corner():
    route = np.array([[0, 0], [6, 0], [12, 3], [18, 2], [24, 7], [30, 5]], float)
    c = smooth_route(route, always, min_turn_radius=0.8, slack=0.02)
    assert c.ok and c.radius_met
    assert_g1(c)
    assert_g2(c)
    pts = dense_points(c)
    for W, V in zip(route[1:-1], c.vertices[1:-1], strict=True):
        assert LineString(pts).distance(Point(W)) >= 0.02 - 1e-6
        # on the outer side: the pushed vertex lies beyond W, away from the turn's inside
        assert np.hypot(*(V - W)) > 0.02
    k = np.abs(dense_curvature(c))
    assert k.max() <= 1 / 0.8 * (1 + 1e-7) and c.max_curvature >= k.max()


def test_slack_beyond_the_blend_radius_still_clears_the_vertex():
    # short legs squeeze the blend; its radius of curvature is below the slack
    route = np.array([[0, 0], [3, 0], [3, 3]], float)
    c = smooth_route(route, always, min_turn_radius=0.05, slack=0.2)
    assert c.radius_met
    K, _ = blend_factors(math.pi / 2)
    assert c.blend_sizes[0] / K[0] < 0.2
    assert route_distance(c, route[1]) >= 0.2 - 1e-6
    assert_g1(c)
    assert_g2(c)


def test_length_is_close_to_the_route_for_gentle_turns():
    for deg in (15, 30, 45):
        route = turn_route(deg)
        c = smooth_route(route, always, min_turn_radius=1.0, slack=0.01)
        assert 0.99 * 20.0 <= c.length <= 1.05 * 20.0


def test_blends_share_short_segments_without_overlap():
    route = np.array([[0, 0], [5, 0], [5.5, 0.5], [5.5, 5]], float)
    c = smooth_route(route, always, min_turn_radius=3.0, slack=0.01)
    assert not c.radius_met
    V = c.vertices
    L = np.hypot(*np.diff(V, axis=0).T)
    assert c.blend_sizes[0] + c.blend_sizes[1] <= L[1] * (1 + 1e-12)
    assert_g1(c)
    assert_g2(c)


# --------------------------------------------------------------------------- degenerate input


def test_nearly_straight_vertex_does_not_shrink_its_neighbours_blends():
    """A taut route on den312d (55,39) -> (27,8) has a vertex that turns by about 0.1 deg
    between two real turns; the neighbours' pushes flip its side whichever side it takes.
    It is dropped instead of halving every blend around it (before: blends at 1/16 of
    the radius asked, max curvature 16 / m with R = 1 m)."""
    route = np.array([[55.0, 39.0], [38.834265, 37.680263], [35.426016, 37.297027],
                      [30.6, 35.6], [29.313477, 34.772407], [28.935184, 31.30397],
                      [27.38088, 16.662056], [27.0, 8.0]])
    curve = smooth_route(route, always, min_turn_radius=1.0, slack=0.03)
    assert curve.ok and curve.radius_met
    assert curve.max_curvature <= 1.0 + 1e-6
    assert dense_curvature(curve).max() <= curve.max_curvature
    assert_g1(curve)
    assert_g2(curve, tol=1e-6)
    assert np.array_equal(curve.pieces[0].start, route[0])
    assert np.array_equal(curve.pieces[-1].end, route[-1])


def test_two_points_is_one_segment():
    c = smooth_route([[0, 0], [3, 4]], always, min_turn_radius=1.0, slack=0.1)
    assert len(c.pieces) == 1 and c.pieces[0].degree == 1
    assert c.ok and c.length == 5.0 and c.max_curvature == 0.0 and c.radius_met


def test_repeated_and_collinear_points_are_dropped():
    c = smooth_route([[0, 0], [0, 0], [1, 0], [2, 0], [2, 0], [3, 0]], always,
                     min_turn_radius=1.0, slack=0.1)
    assert len(c.pieces) == 1 and c.vertices.shape == (2, 2)


@pytest.mark.parametrize("route", [[[0, 0], [1, 0], [0, 0]], [[0, 0], [2, 0], [1, 0]],
                                   [[0, 0]], [[1, 1], [1, 1]], [[0, 0, 0], [1, 1, 1]],
                                   [[0, 0], [np.nan, 1]]])
def test_misuse_raises(route):
    with pytest.raises(InputError):
        smooth_route(route, always, min_turn_radius=1.0, slack=0.1)


def test_bad_arguments_raise():
    with pytest.raises(InputError):
        smooth_route(turn_route(30), always, min_turn_radius=-1.0, slack=0.1)
    with pytest.raises(InputError):
        smooth_route(turn_route(30), always, min_turn_radius=1.0, slack=0.1, max_repairs=-1)


# --------------------------------------------------------------------------- certification


def shapely_certify(obstacle):
    """ok when the piece's dense samples stay outside the obstacle's interior."""

    def certify(piece: BezierCurve) -> tuple[bool, float]:
        line = LineString(piece.evaluate(np.linspace(0, 1, 801)))
        clearance = line.distance(obstacle)
        return not line.intersects(obstacle.buffer(-1e-12)), clearance

    return certify


def corner_locate(obstacle):
    """The obstacle vertex nearest to the failing piece."""
    corners = np.array(obstacle.exterior.coords)[:-1]

    def locate(points: np.ndarray) -> np.ndarray | None:
        line = LineString(points)
        d = [line.distance(Point(c)) for c in corners]
        return corners[int(np.argmin(d))]

    return locate


def test_square_touching_the_route_at_a_vertex():
    square = box(3.0, 0.0, 5.0, 2.0)  # the turn at (5, 0) wraps around its corner
    route = np.array([[0, 0], [5, 0], [5, 6]], float)
    c = smooth_route(route, shapely_certify(square), min_turn_radius=1.0, slack=0.01)
    assert c.ok and c.radius_met
    line = LineString(dense_points(c))
    assert line.distance(square) >= 0.01 - 1e-6
    assert not line.intersects(square)
    assert c.min_clearance >= 0.0


def test_segment_that_cuts_a_touched_corner_gets_a_new_vertex():
    square = box(5.0, -1.0, 6.0, 0.0)  # below the first leg, touching it along its top
    route = np.array([[0, 0], [10, 0], [10, 10]], float)
    certify = shapely_certify(square)
    plain = smooth_route(route, certify, min_turn_radius=1.0, slack=0.01, max_repairs=0)
    assert not plain.ok  # the push at (10, 0) tilts the first leg into the square
    c = smooth_route(route, certify, min_turn_radius=1.0, slack=0.01,
                     locate=corner_locate(square))
    assert c.ok and c.repairs >= 1
    assert len(c.vertices) > 3
    line = LineString(dense_points(c))
    assert not line.intersects(square.buffer(-1e-9))
    assert_g1(c)
    assert_g2(c)


def test_outer_obstacle_is_repaired_with_a_smaller_blend():
    # the outward push would run into a wall just outside the corner
    wall = box(4.0, -3.0, 8.0, -0.1)
    route = np.array([[0, 0], [10, 0], [10, 10]], float)
    c = smooth_route(route, shapely_certify(wall), min_turn_radius=2.0, slack=0.005,
                     locate=corner_locate(wall))
    assert c.ok
    assert not c.radius_met  # tighter than asked, and reported
    assert not LineString(dense_points(c)).intersects(wall)


def test_always_failing_certify_is_a_value():
    def never(piece):
        return False, -1.0

    c = smooth_route(turn_route(60), never, min_turn_radius=1.0, slack=0.01, max_repairs=3)
    assert not c.ok and c.min_clearance == -1.0
    assert c.repairs == 3


# --------------------------------------------------------------------------- properties


@st.composite
def polylines(draw):
    k = draw(st.integers(2, 8))
    pts = draw(st.lists(st.tuples(st.floats(-20, 20), st.floats(-20, 20)), min_size=k,
                        max_size=k))
    return np.array(pts, float)


def _usable(route: np.ndarray) -> bool:
    try:
        from prfplan.curve.smooth import _clean

        _clean(route)
    except InputError:
        return False
    return True


@settings(max_examples=40, deadline=None)
@given(polylines(), st.floats(0.05, 3.0), st.floats(0.0, 0.3))
def test_random_polylines_are_finite_and_g1(route, radius, slack):
    if not _usable(route):
        return
    c = smooth_route(route, always, min_turn_radius=radius, slack=slack)
    assert all(np.all(np.isfinite(p.control)) for p in c.pieces)
    assert math.isfinite(c.length) and math.isfinite(c.max_curvature)
    assert np.array_equal(c.pieces[0].start, route[0])
    assert np.array_equal(c.pieces[-1].end, route[-1])
    if c.ok:
        assert_g1(c, tol=1e-6)
        curved = [p for p in c.pieces if p.degree > 1]
        if curved:
            k = np.abs(np.concatenate([p.curvature(DENSE) for p in curved]))
            assert not np.any(np.isnan(k))
            assert c.max_curvature >= k.max()
            if c.radius_met:
                assert k.max() <= (1 + 1e-6) / radius


@settings(max_examples=30, deadline=None)
@given(st.floats(0.05, math.pi - 0.05), st.floats(0.1, 5.0))
def test_max_curvature_is_never_below_dense_samples(phi, radius):
    a, b = np.array([1.0, 0.0]), np.array([math.cos(phi), math.sin(phi)])
    route = np.array([-50 * a, [0.0, 0.0], 50 * b])
    c = smooth_route(route, always, min_turn_radius=radius, slack=0.01)
    k = np.abs(np.concatenate([p.curvature(np.linspace(0, 1, 20001)) for p in c.pieces
                               if p.degree > 1]))
    assert c.max_curvature >= k.max()
    assert c.max_curvature <= k.max() * (1 + 1e-6)


# --------------------------------------------------------------------------- fixed points


def test_fixed_points_stay_and_the_curve_runs_straight_through_them():
    # a gate along y = 0 from (3, 0) to (4, 0), its middle (3.5, 0) a collinear fixed point
    route = np.array([[0, 2], [3, 0], [3.5, 0], [4, 0], [7, 2]], float)
    c = smooth_route(route, always, min_turn_radius=1.0, slack=0.1, fixed=[1, 2, 3])
    assert c.ok
    np.testing.assert_array_equal(c.vertices, route)  # nothing pushed or dropped
    ends = [k for k, p in enumerate(c.pieces) if np.array_equal(p.end, [3.5, 0.0])]
    assert len(ends) == 1
    k = ends[0]
    before, after = c.pieces[k], c.pieces[k + 1]
    assert before.degree == 1 and after.degree == 1
    assert before.control[:, 1].tolist() == [0.0, 0.0]  # exactly on the gate's line
    assert after.control[:, 1].tolist() == [0.0, 0.0]
    assert np.array_equal(after.start, [3.5, 0.0])
    assert_g1(c)
    assert np.isfinite(c.max_curvature)
    assert c.max_curvature >= float(np.abs(dense_curvature(c)).max())


def test_unfixed_collinear_point_is_dropped_and_the_route_pushed():
    route = np.array([[0, 2], [3, 0], [3.5, 0], [4, 0], [7, 2]], float)
    c = smooth_route(route, always, min_turn_radius=1.0, slack=0.1)
    assert len(c.vertices) == 4
    assert c.vertices[1, 1] < 0.0  # pushed outside the turn


def test_fixed_vertex_gets_no_slack_when_repaired():
    # an obstacle inside the turn at the fixed vertex: only its blend may shrink
    square = box(4.6, 0.2, 5.0, 0.6)
    route = np.array([[0, 0], [5, 0], [5, 5]], float)
    c = smooth_route(route, shapely_certify(square), min_turn_radius=2.0, slack=0.05,
                     locate=corner_locate(square), fixed=[1])
    np.testing.assert_array_equal(c.vertices[1], [5.0, 0.0])
    if c.ok:
        assert not LineString(dense_points(c)).intersects(square.buffer(-1e-9))


@pytest.mark.parametrize("fixed", [[0], [2], [5], [[1]], ["a"]])
def test_fixed_indices_are_interior(fixed):
    with pytest.raises(InputError):
        smooth_route(turn_route(30), always, min_turn_radius=1.0, slack=0.1, fixed=fixed)


def test_diverging_pushes_give_smaller_blends_not_a_far_curve():
    # a near U-turn into a very short last segment (found by hypothesis): the pushes ran
    # away (vertices ~1e7 m off), the end tangents then broke G1
    route = np.array([[0.0, 0.0], [0.0, 17.12851913], [-8.22398467, 19.5], [0.0, 0.0],
                      [0.0, 0.16992188]])
    c = smooth_route(route, always, min_turn_radius=1.0, slack=0.1875)
    assert np.abs(c.vertices).max() <= 10.0 * 19.5
    assert np.all(np.isfinite(c.vertices))
    assert_g1(c, 1e-6)
    assert np.array_equal(c.pieces[-1].end, route[-1])


@settings(max_examples=40)
@given(phi=st.floats(0.05, 3.0), slack=st.floats(0.05, 30.0))
def test_numeric_push_puts_the_blend_exactly_slack_away(phi: float, slack: float):
    """The compiled push (prfplan.curve._push_kernel) against shapely's distance from the
    pushed vertex to a densely sampled first spiral and its tangent ray."""
    from prfplan.curve._push_kernel import numeric_push
    from prfplan.curve.smooth import SPIRAL_Q

    a, b = np.array([1.0, 0.0]), np.array([math.cos(phi), math.sin(phi)])
    B, _ = blend_controls(np.zeros((1, 2)), a[None], b[None], np.ones(1))
    lo = SPIRAL_Q * math.sin(0.5 * phi)
    p = numeric_push(B[0], phi, lo, slack)
    n_in = (b - a) / np.linalg.norm(b - a)
    spiral = BezierCurve(B[0]).evaluate(DENSE)
    ray = np.array([B[0, 0] - 1e3 * a, B[0, 0]])
    where = Point(*(p * n_in))
    distance = min(where.distance(LineString(spiral)), where.distance(LineString(ray)))
    assert p >= lo
    if p > lo:  # the push is the root: exactly ``slack`` away (sampling error ~1e-8)
        assert distance == pytest.approx(slack, rel=1e-6, abs=1e-7)
    else:  # the apex push already clears the slack
        assert distance >= slack - 1e-7


@pytest.mark.parametrize("case", ["touched corner", "outer wall"])
def test_batch_certify_certifies_the_same_pieces_and_gives_the_same_curve(case):
    """``certify_batch`` is handed, round by round, exactly the pieces ``certify`` would be
    called on (each control polygon once, in travel order, as read-only float64 arrays),
    and the curve is the same."""
    obstacle = box(5.0, -1.0, 6.0, 0.0) if case == "touched corner" else box(4.0, -3.0, 8.0,
                                                                             -0.1)
    route = np.array([[0, 0], [10, 0], [6, 10], [12, 12]], float)
    certify = shapely_certify(obstacle)
    one_by_one: list[bytes] = []

    def logged(piece: BezierCurve) -> tuple[bool, float]:
        one_by_one.append(piece.control.tobytes())
        return certify(piece)

    batches: list[list[bytes]] = []
    whole: list[bool] = []

    def batch(controls: list[np.ndarray]) -> list[tuple[bool, float]]:
        assert all(c.dtype == float and c.ndim == 2 and not c.flags.writeable
                   for c in controls)
        if isinstance(controls, PieceControls):  # all of a round's pieces, also as rows
            off = controls.off.tolist()
            assert off[0] == 0 and off[-1] == len(controls.flat) == sum(map(len, controls))
            assert all(np.array_equal(controls.flat[a:b], c)
                       for a, b, c in zip(off[:-1], off[1:], controls, strict=True))
        whole.append(isinstance(controls, PieceControls))
        batches.append([c.tobytes() for c in controls])
        return [certify(BezierCurve(c)) for c in controls]

    kw = dict(min_turn_radius=2.0, slack=0.01, locate=corner_locate(obstacle))
    plain = smooth_route(route, logged, **kw)
    batched = smooth_route(route, lambda p: pytest.fail("certify called"), **kw,
                           certify_batch=batch)
    assert plain.repairs >= 1 and len(batches) == plain.repairs + 1
    assert whole[0]  # the first round certifies every piece
    assert [k for b in batches for k in b] == one_by_one
    assert len(set(one_by_one)) == len(one_by_one)
    assert (batched.ok, batched.repairs, batched.radius_met) == \
        (plain.ok, plain.repairs, plain.radius_met)
    assert [p.control.tobytes() for p in batched.pieces] == \
        [p.control.tobytes() for p in plain.pieces]
    for name in ("min_clearance", "max_curvature", "length"):
        assert np.float64(getattr(batched, name)).tobytes() == \
            np.float64(getattr(plain, name)).tobytes()
    assert np.array_equal(batched.vertices, plain.vertices)
    assert np.array_equal(batched.blend_sizes, plain.blend_sizes)


@pytest.mark.parametrize("slack", [0.05, 1.5])  # 1.5: beyond the blend radius (numeric)
def test_python_bodies_give_the_compiled_curve(slack, monkeypatch):
    """Before numba is set up the kernels' Python bodies run (prfplan.jit): the same
    curve, bit for bit, as the compiled kernels give, repairs included."""
    from prfplan import jit

    obstacle = box(5.0, -1.0, 6.0, 0.0)
    route = np.array([[0, 0], [10, 0], [6, 10], [12, 12], [20, 9], [25, 14]], float)
    kw = dict(min_turn_radius=2.0, slack=slack, locate=corner_locate(obstacle))
    curves = []
    for compiled in (True, False):
        monkeypatch.setattr(jit, "_compiled_in_use", compiled)
        monkeypatch.setattr(jit, "_python_seconds", 0.0)
        monkeypatch.setattr(jit, "PYTHON_BODY_BUDGET", 1e9)  # no switch half way
        curves.append(smooth_route(route, shapely_certify(obstacle), **kw))
        assert jit._compiled_in_use is compiled
    a, b = curves
    assert a.repairs >= 1 or slack > 1.0
    assert [p.control.tobytes() for p in a.pieces] == [p.control.tobytes() for p in b.pieces]
    assert (a.ok, a.repairs, a.radius_met, a.min_clearance, a.max_curvature, a.length) == \
        (b.ok, b.repairs, b.radius_met, b.min_clearance, b.max_curvature, b.length)
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.blend_sizes,
                                                                     b.blend_sizes)


def test_certify_rows_occupancy_takes_the_rows_of_piece_controls(monkeypatch):
    """Given a :class:`PieceControls`, the compiled batch certification uses its rows as
    they are: the same verdicts and samples as for the plain list of the same pieces."""
    from prfplan import jit
    from prfplan.curve.fused import certify_rows_occupancy
    from prfplan.curve.occupancy import OccupancyChecker

    monkeypatch.setattr(jit, "_compiled_in_use", True)
    occ = np.zeros((12, 12), bool)
    occ[4:7, 5:8] = True
    occ[0:3, 4:6] = True  # across the first segment: some pieces fail
    checker = OccupancyChecker(occ)
    route = np.array([[0.5, 0.5], [10.0, 1.0], [9.0, 10.0], [2.0, 8.0]])
    pieces = smooth_route(route, always, min_turn_radius=1.0, slack=0.05).pieces
    controls = [p.control for p in pieces]
    flat = np.concatenate(controls)
    off = np.cumsum([0] + [len(c) for c in controls])
    rows = PieceControls(controls, flat, off.astype(np.int64))
    plain = certify_rows_occupancy(controls, checker, 0.0, 0.01, 0.2)
    given = certify_rows_occupancy(rows, checker, 0.0, 0.01, 0.2)
    assert plain is not None and given is not None and len(plain[0]) == len(pieces)
    assert not all(plain[0]) and any(plain[0])
    assert plain[0] == given[0] and plain[3] == given[3]
    assert np.array(plain[1]).tobytes() == np.array(given[1]).tobytes()
    assert np.array_equal(plain[2], given[2])


@pytest.mark.parametrize("compiled", [False, True])
def test_max_piece_curvature_is_the_max_of_piece_curvatures(monkeypatch, compiled):
    """max_piece_curvature (compiled: one call over SmoothCurve.cubics) is the maximum of
    bcprf.piece_curvatures over all the pieces, bit for bit; cubics are the cubic pieces'
    control points in travel order."""
    if compiled:
        jit.use_compiled()
    else:
        monkeypatch.setattr(jit, "_compiled_in_use", False)
    routes = [np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 2.0], [7.0, 5.0], [9.0, 5.5]]),
              np.array([[0.0, 0.0], [5.0, 0.0]]),
              np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])]
    for route in routes:
        curve = smooth_route(route, always, min_turn_radius=0.5, slack=0.01)
        cubic = [p.control for p in curve.pieces if p.degree == 3]
        assert len(cubic) == len(curve.cubics)
        for a, b in zip(cubic, curve.cubics, strict=True):
            assert np.array_equal(a, b)
        want = max(piece_curvatures(curve.pieces), default=0.0)
        assert max_piece_curvature(curve) == want
        assert (want > 0.0) == bool(cubic)
