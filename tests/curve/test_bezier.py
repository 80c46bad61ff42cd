"""Stable Bezier evaluation, derivatives, curvature, arc length, splitting and sampling."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from prfplan.bench.bezier import bench_bezier, mpmath_reference
from prfplan.curve import MAX_SAMPLES, BezierCurve, bernstein_basis
from prfplan.errors import InputError, LimitError

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])

coord = st.floats(-100.0, 100.0, allow_nan=False, allow_infinity=False, width=64)


@st.composite
def controls(draw, max_degree=25):
    n = draw(st.integers(0, max_degree))
    return draw(arrays(np.float64, (n + 1, 2), elements=coord))


unit = st.floats(0.0, 1.0, allow_nan=False, width=64)


# ------------------------------------------------------------------ accuracy


def test_stable_matches_mpmath_at_N2000():
    rng = np.random.default_rng(7)
    P = rng.uniform(0.0, 10.0, (2001, 2))
    t = np.array([1e-300, 1e-4, 0.003, 0.25, 0.5, 0.61803398875, 0.9, 0.9995, 1 - 2.0**-53])
    got = BezierCurve(P).evaluate(t)
    ref = mpmath_reference(P, t)
    rel = np.hypot(*(got - ref).T) / np.hypot(*ref.T)
    assert rel.max() <= 1e-12


def test_stable_matches_mpmath_with_signed_controls_large_N():
    rng = np.random.default_rng(11)
    P = rng.normal(size=(5001, 2)) + [3.0, -4.0]
    t = np.array([0.01, 0.37, 0.5, 0.99])
    got = BezierCurve(P).evaluate(t)
    ref = mpmath_reference(P, t)
    assert np.abs(got - ref).max() <= 1e-12 * np.abs(P).max()


def test_bernstein_basis_is_binomial_pmf_and_gives_the_curve():
    rng = np.random.default_rng(1)
    N = 300
    P = rng.uniform(-5, 5, (N + 1, 2))
    t = np.concatenate(([0.0, 1.0], rng.uniform(0, 1, 50)))
    B = bernstein_basis(N, t)
    assert B.shape == (t.size, N + 1)
    np.testing.assert_allclose(B.sum(axis=1), 1.0, rtol=0, atol=1e-13)
    assert B[0, 0] == 1.0 and B[1, -1] == 1.0
    np.testing.assert_allclose(B @ P, BezierCurve(P).evaluate(t), rtol=0, atol=1e-12)
    b3 = bernstein_basis(3, 0.25)[0]
    np.testing.assert_allclose(b3, [0.75**3, 3 * 0.25 * 0.75**2, 3 * 0.25**2 * 0.75, 0.25**3])


def test_high_degree_constant_and_linear_precision():
    N = 20000
    P = np.tile([[2.5, -1.25]], (N + 1, 1))
    t = np.linspace(0, 1, 101)
    np.testing.assert_allclose(BezierCurve(P)(t), np.tile(P[:1], (101, 1)), rtol=1e-14)
    # equally spaced collinear controls reproduce B(t) = A + t (B - A) (linear precision)
    A, Bp = np.array([1.0, 2.0]), np.array([4.0, -2.0])
    P = A + np.linspace(0, 1, N + 1)[:, None] * (Bp - A)
    np.testing.assert_allclose(BezierCurve(P)(t), A + t[:, None] * (Bp - A), rtol=0, atol=1e-13)


# ------------------------------------------------------------------ hypothesis properties


@SETTINGS
@given(controls(max_degree=60))
def test_endpoints_are_exact(P):
    c = BezierCurve(P)
    ends = c.evaluate([0.0, 1.0])
    assert np.array_equal(ends[0], P[0]) and np.array_equal(ends[1], P[-1])
    assert c.degree == P.shape[0] - 1


@SETTINGS
@given(controls(max_degree=40), unit, st.lists(unit, min_size=1, max_size=8))
def test_split_halves_reproduce_curve(P, s, us):
    c = BezierCurve(P)
    left, right = c.split(s)
    u = np.array(us)
    scale = 1.0 + np.abs(P).max()
    np.testing.assert_allclose(left(u), c(s * u), rtol=0, atol=1e-10 * scale)
    back = c(np.clip(s + (1 - s) * u, 0, 1))
    np.testing.assert_allclose(right(u), back, rtol=0, atol=1e-10 * scale)
    assert np.array_equal(left.control[-1], right.control[0])
    assert np.array_equal(left.control[0], P[0]) and np.array_equal(right.control[-1], P[-1])


@SETTINGS
@given(controls(max_degree=40), st.floats(0.0, 1.0))
def test_arc_length_is_additive_over_split(P, s):
    c = BezierCurve(P)
    left, right = c.split(s)
    L = c.arc_length()
    assert left.arc_length() + right.arc_length() == pytest.approx(L, rel=1e-9, abs=1e-9)


@SETTINGS
@given(controls(max_degree=20), st.floats(0.05, 0.95))
def test_derivative_matches_finite_differences(P, t):
    c = BezierCurve(P)
    h = 1e-5
    fd = (c(t + h) - c(t - h)) / (2 * h)
    n = max(c.degree, 1)
    # truncation ~ h^2 |B'''| / 6 <= h^2 n^3 (2 max|P|) 4 / 6; rounding ~ eps |P| / h
    scale = 1.0 + np.abs(P).max()
    tol = 1e-8 * scale * n**3 + 1e-9 * scale
    np.testing.assert_allclose(c.velocity(t), fd, rtol=0, atol=tol)
    # the hodograph has the documented control points
    if c.degree >= 1:
        np.testing.assert_allclose(c.derivative().control, c.degree * np.diff(P, axis=0))
        assert c.derivative().degree == c.degree - 1


@SETTINGS
@given(controls(max_degree=30), st.integers(1, 8))
def test_convex_hull_property(P, seed):
    c = BezierCurve(P)
    pts = c(np.linspace(0, 1, 257))
    rng = np.random.default_rng(seed)
    ang = rng.uniform(0, 2 * np.pi, 64)
    dirs = np.column_stack([np.cos(ang), np.sin(ang)])
    scale = 1.0 + np.abs(P).max()
    assert np.all((pts @ dirs.T).max(axis=0) <= (P @ dirs.T).max(axis=0) + 1e-12 * scale)
    lo, hi = P.min(axis=0), P.max(axis=0)
    assert np.all(pts >= lo - 1e-12 * scale) and np.all(pts <= hi + 1e-12 * scale)


@SETTINGS
@given(
    st.integers(1, 50),
    arrays(np.float64, 2, elements=coord),
    arrays(np.float64, 2, elements=coord),
    st.integers(0, 2**31),
)
def test_arc_length_of_straight_line_is_distance(n, A, B, seed):
    s = np.sort(np.random.default_rng(seed).uniform(0, 1, n + 1))
    s[0], s[-1] = 0.0, 1.0
    P = A + s[:, None] * (B - A)
    d = float(np.hypot(*(B - A)))
    assert BezierCurve(P).arc_length() == pytest.approx(d, rel=1e-9, abs=1e-9)


@SETTINGS
@given(controls(max_degree=12), st.floats(0.05, 20.0))
def test_sample_spacing_and_endpoints(P, spacing):
    c = BezierCurve(P)
    pts = c.sample(spacing)
    assert pts.shape[1] == 2 and pts.shape[0] >= 2
    assert np.array_equal(pts[0], P[0]) and np.array_equal(pts[-1], P[-1])
    gaps = np.hypot(*np.diff(pts, axis=0).T)
    assert np.all(gaps <= spacing)
    # nearly uniform: not many more points than length / spacing needs
    L = c.arc_length()
    assert pts.shape[0] <= math.ceil(L / spacing) + 1 + max(3, 0.05 * L / spacing)


# ------------------------------------------------------------------ curvature, arc length


def test_curvature_of_parabola_y_equals_x_squared():
    # x = -1 + 2t, y = (2t - 1)^2 = x^2
    c = BezierCurve([[-1.0, 1.0], [0.0, -1.0], [1.0, 1.0]])
    t = np.linspace(0, 1, 41)
    x = -1 + 2 * t
    np.testing.assert_allclose(c(t)[:, 1], x**2, rtol=0, atol=1e-14)
    np.testing.assert_allclose(c.curvature(t), 2 / (1 + 4 * x**2) ** 1.5, rtol=1e-12)
    # reversed direction: same shape, curvature changes sign
    r = BezierCurve(c.control[::-1])
    np.testing.assert_allclose(r.curvature(t), -(2 / (1 + 4 * x[::-1] ** 2) ** 1.5), rtol=1e-12)
    exact = math.sqrt(5) + math.asinh(2) / 2  # integral of sqrt(1 + 4x^2) on [-1, 1]
    assert c.arc_length() == pytest.approx(exact, rel=1e-13)


def test_curvature_of_cubic_quarter_circle():
    r = 2.0
    k = 4 / 3 * (math.sqrt(2) - 1)
    c = BezierCurve(np.array([[1, 0], [1, k], [k, 1], [0, 1]]) * r)
    t = np.linspace(0, 1, 101)
    np.testing.assert_allclose(np.hypot(*c(t).T), r, rtol=3e-4)
    kappa = c.curvature(t)
    np.testing.assert_allclose(kappa, 1 / r, rtol=2.5e-2)  # the cubic is not a circle
    # independent estimate: curvature of the circle through three close curve points
    h = 1e-4
    tm = t[1:-1]
    a, b, d = c(tm - h), c(tm), c(tm + h)
    ab, bd, ad = (np.hypot(*(q - p).T) for p, q in ((a, b), (b, d), (a, d)))
    cross = (b - a)[:, 0] * (d - a)[:, 1] - (b - a)[:, 1] * (d - a)[:, 0]
    np.testing.assert_allclose(kappa[1:-1], 2 * cross / (ab * bd * ad), rtol=1e-5)
    assert c.arc_length() == pytest.approx(math.pi * r / 2, rel=1e-3)


def test_curvature_straight_and_degenerate():
    line = BezierCurve([[0, 0], [1, 1], [3, 3]])
    assert np.all(line.curvature([0.0, 0.3, 1.0]) == 0.0)
    point = BezierCurve([[1, 1], [1, 1], [1, 1]])
    assert np.all(np.isnan(point.curvature([0.0, 0.5])))
    assert point.arc_length() == 0.0
    assert np.array_equal(point.sample(0.1), [[1, 1], [1, 1]])


def test_arc_length_high_degree_adaptive_vs_fixed_rule():
    rng = np.random.default_rng(5)
    c = BezierCurve(rng.uniform(0, 10, (2001, 2)))
    L = c.arc_length()
    assert c.arc_length(samples=200_000) == pytest.approx(L, rel=1e-10)
    # a length is at most the control polygon's
    assert L <= np.hypot(*np.diff(c.control, axis=0).T).sum()


def test_sample_high_degree_uniform_in_arc_length():
    rng = np.random.default_rng(2)
    c = BezierCurve(np.cumsum(rng.uniform(0, 1, (401, 2)), axis=0))
    L = c.arc_length()
    pts = c.sample(0.25)
    gaps = np.hypot(*np.diff(pts, axis=0).T)
    assert gaps.max() <= 0.25
    assert pts.shape[0] == math.ceil(L / 0.25) + 1  # no bisection was needed
    assert gaps.min() >= 0.9 * L / (pts.shape[0] - 1)
    np.testing.assert_allclose(gaps.sum(), L, rtol=1e-4)


def test_derivative_beyond_degree_is_zero_curve():
    c = BezierCurve([[0, 0], [1, 2]])
    d2 = c.derivative(2)
    assert d2.degree == 0 and np.array_equal(d2.control, [[0.0, 0.0]])
    assert c.derivative(0).control is not c.control
    np.testing.assert_array_equal(c.derivative(0).control, c.control)
    np.testing.assert_allclose(c.velocity([0.2, 0.9]), [[1, 2], [1, 2]])


# ------------------------------------------------------------------ validation


@pytest.mark.parametrize(
    "bad",
    [np.zeros((0, 2)), np.zeros((3, 3)), np.zeros(4), [[0, 0], [np.inf, 0]], [["a", "b"]]],
)
def test_control_validation(bad):
    with pytest.raises(InputError):
        BezierCurve(bad)


@pytest.mark.parametrize("t", [-1e-12, 1.0000001, np.nan, [[0.5]], "x", [0.2, np.inf]])
def test_parameter_validation(t):
    c = BezierCurve([[0, 0], [1, 0], [1, 1]])
    with pytest.raises(InputError):
        c.evaluate(t)
    with pytest.raises(InputError):
        c.curvature(t)


def test_other_argument_validation():
    c = BezierCurve([[0, 0], [1, 0], [1, 1]])
    with pytest.raises(InputError):
        c.split([0.2, 0.3])
    with pytest.raises(InputError):
        c.derivative(-1)
    for bad in (0.0, -1.0, np.nan, np.inf, True):
        with pytest.raises(InputError):
            c.sample(bad)
    with pytest.raises(LimitError):
        c.sample(c.arc_length() / (2 * MAX_SAMPLES))
    with pytest.raises(InputError):
        c.arc_length(samples=0)
    with pytest.raises(InputError):
        bernstein_basis(-1, 0.5)


def test_control_is_read_only_copy():
    P = np.array([[0.0, 0.0], [1.0, 1.0]])
    c = BezierCurve(P)
    P[0, 0] = 9.0
    assert c.control[0, 0] == 0.0
    with pytest.raises(ValueError):
        c.control[0, 0] = 1.0
    assert c.evaluate(0.5).shape == (1, 2)
    assert c.evaluate([]).shape == (0, 2)


# ------------------------------------------------------------------ benchmark smoke


def test_bench_bezier_returns_figures():
    out = bench_bezier(
        N=300,
        samples=2000,
        repeats=3,
        reference_points=4,
        matrix_degrees=(5, 40),
        matrix_samples=200,
        matrix_reference_points=10,
    )
    s = out["stable"]
    assert s["N"] == 300 and s["median_seconds"] > 0 and s["max_rel_error"] <= 1e-12
    m5, m40 = out["matrix_form"]
    assert m5["max_abs_error"] < 1e-10 and m40["max_abs_error"] > 1e-3
    assert m40["error_ratio"] > 1e6


def test_benchmark_stable_evaluation(benchmark):
    rng = np.random.default_rng(0)
    c = BezierCurve(rng.uniform(0, 10, (2001, 2)))
    t = np.linspace(0, 1, 10_000)
    out = benchmark(c.evaluate, t)
    assert out.shape == (10_000, 2)


def test_arc_length_exact_across_a_cusp_near_a_dyadic_panel_edge():
    # Collinear control points doubling back: |B'| has kinks at the speed's zeros. Exact
    # length from the polynomial antiderivative between the roots.
    from numpy.polynomial import polynomial as poly

    P = np.array([[0.0, 35.5], [0.0, -40.125], [0.0, 1.0], [0.0, 0.0]])
    d = 3.0 * np.diff(P[:, 1])
    coeffs = np.array([d[0], -2 * d[0] + 2 * d[1], d[0] - 2 * d[1] + d[2]])
    roots = sorted(r.real for r in np.roots(coeffs[::-1]) if abs(r.imag) < 1e-14 and 0 < r < 1)
    edges = [0.0, *roots, 1.0]
    anti = poly.polyint(coeffs)
    exact = sum(abs(poly.polyval(b, anti) - poly.polyval(a, anti))
                for a, b in zip(edges[:-1], edges[1:], strict=True))
    curve = BezierCurve(P)
    assert curve.arc_length() == pytest.approx(exact, rel=1e-12)
    left, right = curve.split(0.7009493888564354)
    assert left.arc_length() + right.arc_length() == pytest.approx(exact, rel=1e-12)
