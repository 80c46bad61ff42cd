"""The smooth layout's kernels (prfplan.curve._layout_kernel) give the same bits as the
numpy expressions they replaced, compiled and as Python bodies."""

from __future__ import annotations

import math

import numpy as np
import pytest

from prfplan import jit
from prfplan.curve import _layout_kernel as K
from prfplan.curve import smooth
from prfplan.curve._push_kernel import numeric_push

RNG = np.random.default_rng(20261215)


def _both(kernel, *args):
    """Run the compiled kernel and its Python body on copies of ``args``; the copies
    after each run and the returned values."""
    out = []
    for body in (kernel, kernel.py_func):
        copies = [a.copy() if isinstance(a, np.ndarray) else a for a in args]
        out.append((body(*copies), copies))
    return out


def _same(x, y) -> bool:
    return all(np.array_equal(a, b, equal_nan=True) if isinstance(a, np.ndarray) else a == b
               for a, b in zip(x, y, strict=True))


def _polygon(k: int) -> np.ndarray:
    V = np.cumsum(RNG.normal(size=(k, 2)) * RNG.uniform(0.01, 5.0), axis=0)
    V[k // 2] = V[k // 2 - 1]  # a zero-length segment
    return V


def test_geometry_matches_numpy():
    V = _polygon(40)
    (_, comp), (_, py) = _both(K.geometry, V, np.zeros((39, 2)), np.zeros(39), np.zeros(38),
                               np.zeros(38))
    assert _same(comp, py)
    _, u, L, cross, dot = comp
    seg = np.diff(V, axis=0)
    L0 = np.hypot(seg[:, 0], seg[:, 1])
    u0 = seg / np.where(L0 > 0, L0, 1.0)[:, None]
    a, b = u0[:-1], u0[1:]
    assert np.array_equal(L, L0) and np.array_equal(u, u0)
    assert np.array_equal(cross, a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    assert np.array_equal(dot, np.einsum("ij,ij->i", a, b))


def test_blends_match_the_tabulated_factors_and_the_numpy_sizes():
    n = 400
    phi = np.concatenate((RNG.uniform(0.0, math.pi, n - 6),
                          [0.0, 1e-12, math.pi - 1e-10, math.pi, smooth._TABLE_PHI[7], 3.0]))
    L = RNG.uniform(0.0, 3.0, n + 1)
    cross = RNG.normal(size=n)
    sigma = np.sign(RNG.normal(size=n))
    scale = RNG.choice([1.0, 0.5, 0.25], n)
    fixed = RNG.random(n) < 0.2
    R = 0.7
    args = (phi, L, cross, sigma, scale, fixed, R, smooth._BLEND_CONSTS, smooth._TABLE_PHI,
            smooth._peak_to_joint(), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
            np.zeros(n, bool))
    (nbad, comp), (nbad_py, py) = _both(K.blends, *args)
    assert nbad == nbad_py and _same(comp, py)
    Kf, E, need, d, bad = comp[10:]
    K0, E0 = smooth.tabulated_blend_factors(phi)
    assert np.array_equal(Kf, K0) and np.array_equal(E, E0)
    need0 = np.where(fixed & (phi < smooth._COLLINEAR), 0.0, K0 * R)
    want = np.concatenate(([0.0], need0 * scale, [0.0]))
    left = L[:-1] - np.minimum(want[:-2], 0.5 * L[:-1])
    right = L[1:] - np.minimum(want[2:], 0.5 * L[1:])
    assert np.array_equal(need, need0)
    assert np.array_equal(d, np.maximum(np.minimum(want[1:-1], np.minimum(left, right)), 0.0))
    flipped = (sigma * cross < -1e-12) & ~fixed
    assert np.array_equal(bad, flipped | (phi > math.pi - smooth._UTURN))
    assert nbad == bad.sum() > 0


def test_push_and_advance_match_numpy():
    k = 30
    n = k - 2
    V = _polygon(k)
    u = np.zeros((k - 1, 2))
    K.geometry(V, u, np.zeros(k - 1), np.zeros(n), np.zeros(n))
    u[5] = u[4]  # a straight vertex: the normal on the sigma side
    Kf, E, d = RNG.uniform(0.1, 3.0, n), RNG.uniform(0.0, 0.4, n), RNG.uniform(0.0, 2.0, n)
    d[3] = 0.0
    sigma = np.sign(RNG.normal(size=n))
    slack = RNG.uniform(0.0, 0.5, n)
    fixed = RNG.random(n) < 0.2
    args = (u, Kf, E, d, sigma, slack, fixed, np.zeros(n), np.zeros((n, 2)), np.zeros(n, bool))
    (count, comp), (count_py, py) = _both(K.push, *args)
    assert count == count_py and _same(comp, py)
    p, nvec, numeric = comp[7:]
    a, b = u[:-1], u[1:]
    out = a - b
    norm = np.hypot(out[:, 0], out[:, 1])
    perp = sigma[:, None] * np.column_stack((a[:, 1], -a[:, 0]))
    n0 = np.where((norm > 1e-12)[:, None], out / np.where(norm > 0, norm, 1.0)[:, None], perp)
    assert np.array_equal(nvec, n0)
    beyond = slack * Kf > d * (1.0 - 1e-12)
    assert np.array_equal(numeric, beyond & (d > 0) & ~fixed) and count == numeric.sum()
    p0 = np.where(beyond & (d <= 0), slack, E * d + slack)
    p0[fixed] = 0.0
    assert np.array_equal(np.where(numeric, 0.0, p), np.where(numeric, 0.0, p0))
    W = V + RNG.normal(size=V.shape) * 1e-3
    for damped in (False, True):
        (status, comp), (status_py, py) = _both(K.advance, V, W, p0, n0, damped, 1e-9, 1e3)
        assert status == status_py == K.RUNNING and _same(comp, py)
        step = W[1:-1] + p0[:, None] * n0 - V[1:-1]
        moved = V.copy()
        moved[1:-1] += 0.5 * step if damped else step
        assert np.array_equal(comp[0], moved)
    assert K.advance(V.copy(), W, p0, n0, False, 1e-9, 1e-6) == K.DIVERGED
    still = W.copy()
    still[1:-1] += p0[:, None] * n0
    assert K.advance(still, W, p0, n0, False, 0.0, 1e3) == K.CONVERGED


@pytest.mark.parametrize("m", [1, 33, 129])
def test_cubic_terms_give_numpy_curvature(m: int):
    n = 50
    P = RNG.normal(size=(n, 4, 2)) * RNG.uniform(0.01, 50.0, (n, 1, 1))
    P[0] = 1.0  # all control points equal: speed 0, curvature 0
    t = RNG.uniform(0.0, 1.0, (1 if m == 129 else n, m))
    (_, comp), (_, py) = _both(K.cubic_terms, P, t, np.zeros((n, m)), np.zeros((n, m)))
    assert _same(comp, py)
    cross, sp = comp[2], comp[3]
    tt = np.broadcast_to(t, (n, m))
    D = np.diff(P, axis=1)
    DD = np.diff(D, axis=1)
    s = 1.0 - tt
    v = 3.0 * ((s * s)[..., None] * D[:, None, 0] + (2.0 * s * tt)[..., None] * D[:, None, 1]
               + (tt * tt)[..., None] * D[:, None, 2])
    w = 6.0 * (s[..., None] * DD[:, None, 0] + tt[..., None] * DD[:, None, 1])
    c0 = v[..., 0] * w[..., 1] - v[..., 1] * w[..., 0]
    sp0 = np.hypot(v[..., 0], v[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        k0 = np.abs(np.where(sp0 > 0.0, c0 / sp0**3, 0.0))
    assert np.array_equal(cross / sp**3, k0)
    assert np.all(k0[0] == 0.0)


def test_spirals_match_the_stacked_formula():
    n = 60
    W = RNG.normal(size=(n, 2)) * 30.0
    a, b = RNG.normal(size=(n, 2)), RNG.normal(size=(n, 2))
    d = RNG.uniform(0.0, 4.0, n)
    (_, comp), (_, py) = _both(K.spirals, W, a, b, d, smooth.SPIRAL_G, smooth.SPIRAL_Q,
                               np.zeros((n, 4, 2)), np.zeros((n, 4, 2)))
    assert _same(comp, py)
    G, Q = smooth.SPIRAL_G, smooth.SPIRAL_Q
    da, db = d[:, None] * a, d[:, None] * b
    B = np.stack((W - da, W - (1.0 - G) * da, W - Q * da, W), axis=1)
    E = np.stack((W, W + Q * db, W + (1.0 - G) * db, W + db), axis=1)
    B[:, 3] = E[:, 0] = 0.5 * (B[:, 2] + E[:, 1])
    assert np.array_equal(comp[6], B) and np.array_equal(comp[7], E)
    assert all(np.array_equal(x, y) for x, y in zip(smooth.blend_controls(W, a, b, d), (B, E),
                                                     strict=True))


def test_scalar_numeric_push_is_the_vectorised_one():
    """smooth._numeric_push (scalars, cached) against numeric_push on blend_controls."""
    for phi, slack in ((0.3, 2.0), (1.2, 0.9), (2.5, 5.0), (0.05, 30.0)):
        a = np.array([[1.0, 0.0]])
        b = np.array([[math.cos(phi), math.sin(phi)]])
        B, _ = smooth.blend_controls(np.zeros((1, 2)), a, b, np.ones(1))
        want = numeric_push(B[0], phi, smooth.SPIRAL_Q * math.sin(0.5 * phi), slack)
        assert smooth._numeric_push(phi, slack) == want
        assert smooth._numeric_push(phi, slack) == want  # from the cache


def test_big_calls_take_numpy_and_give_the_kernels_numbers():
    """Above SMALL_WORK the curvature and the spirals are numpy's vectorised forms (no
    numba set-up for the first, big, table call): the kernels' numbers exactly."""
    n = 300
    P = RNG.normal(size=(n, 4, 2)) * RNG.uniform(0.01, 50.0, (n, 1, 1))
    P[0] = 1.0  # speed 0: curvature 0
    t = np.broadcast_to(np.linspace(0.0, 1.0, 129), (n, 129)).copy()
    cross, sp = np.zeros((n, 129)), np.zeros((n, 129))
    K.cubic_terms(P, t, cross, sp)
    with np.errstate(divide="ignore", invalid="ignore"):
        assert np.array_equal(smooth._abs_curvature(P, t), cross / sp**3)
        assert np.array_equal(smooth._abs_curvature(P, t[:1]), cross / sp**3)
    W, d = RNG.normal(size=(n * 2, 2)), RNG.uniform(0.0, 4.0, n * 2)
    a, b = RNG.normal(size=(n * 2, 2)), RNG.normal(size=(n * 2, 2))
    B, E = np.zeros((n * 2, 4, 2)), np.zeros((n * 2, 4, 2))
    K.spirals(W, a, b, d, smooth.SPIRAL_G, smooth.SPIRAL_Q, B, E)
    B0, E0 = smooth.blend_controls(W, a, b, d)
    assert 8 * len(d) > jit.SMALL_WORK
    assert np.array_equal(B0, B) and np.array_equal(E0, E)


def _cubics(n: int) -> np.ndarray:
    """Spiral pairs of random turns and sizes, random cubics, straight and degenerate ones."""
    phi = RNG.uniform(1e-4, math.pi - 1e-3, n)
    th = RNG.uniform(0.0, 2.0 * math.pi, n)
    a = np.column_stack((np.cos(th), np.sin(th)))
    b = np.column_stack((np.cos(th + phi), np.sin(th + phi)))
    B, E = smooth.blend_controls(RNG.normal(size=(n, 2)) * 50.0, a, b, RNG.uniform(0.01, 5, n))
    free = RNG.normal(size=(n, 4, 2)) * RNG.uniform(0.01, 50.0, (n, 1, 1))
    straight = RNG.normal(size=(n, 1, 2)) + RNG.normal(size=(n, 1, 2)) * np.linspace(
        0.0, 1.0, 4)[None, :, None]
    straight[0] = 1.0  # all control points equal
    P = np.concatenate((B, E, free, straight))
    return P[RNG.permutation(len(P))]


@pytest.mark.parametrize("body", ["compiled", "python"])
def test_max_abs_curvature_is_the_numpy_zooms(body, monkeypatch):
    """The compiled zoom steps give numpy's grid-and-zoom maximum bit for bit, compiled
    and as Python bodies."""
    monkeypatch.setattr(jit, "_compiled_in_use", body == "compiled")
    monkeypatch.setattr(jit, "_python_seconds", 0.0)
    for n in (1, 3, 7, 12):  # more than SMALL_WORK / 129 cubics: numpy's form until
        P = _cubics(n)  # numba is set up, then the kernels'
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            want = smooth._max_abs_curvature_numpy(P)
        assert np.array_equal(smooth._max_abs_curvature(P), want)
        assert np.all(want[np.all(P == P[:, :1], axis=(1, 2))] == 0.0)


def test_one_call_curvature_peaks_are_numpys_on_flat_and_clipped_peaks(monkeypatch):
    """The one-call peaks (:func:`K.curvature_peaks`) give numpy's maximum bit for bit on
    many spirals (whose curvature peak is very flat: about 1 % of them are left to the
    step-by-step zooms), peaks at an end (clipped zooms) and straight cubics."""
    monkeypatch.setattr(jit, "_compiled_in_use", True)
    rng = np.random.default_rng(7)
    uncertain = total = 0
    for trial in range(300):
        P = _cubics(int(rng.integers(1, 5)))
        if trial % 3 == 0:
            P = P[:, ::-1].copy()  # the second spiral's peak is at t = 0
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            want = smooth._max_abs_curvature_numpy(P)
        assert np.array_equal(smooth._max_abs_curvature(P), want)
        n = len(P)
        rows = 5 + smooth._ZOOM_OFFSETS.size
        certain = np.empty(n, bool)
        uncertain += K.curvature_peaks(P, smooth._CURVATURE_GRID[0], smooth._ZOOM_OFFSETS,
                                       1.0 / 128, 5, smooth._PEAK_TOL, np.empty((n, rows)),
                                       np.empty((n, rows)), certain)
        total += n
    assert uncertain < 0.2 * total


def _old_pieces(V, u, d, eps):
    """The pieces as the Python loop before :func:`K.build` made them."""
    B, E = smooth.blend_controls(V[1:-1], u[:-1], u[1:], d)
    controls, owners, start = [], [], V[0]
    for i in range(len(V) - 1):
        blend = i + 1 < len(V) - 1 and d[i] > 0
        end = B[i, 0] if blend else V[i + 1]
        apart = np.hypot(end[0] - start[0], end[1] - start[1]) > eps
        if apart:
            controls.append(np.array((start, end)))
            owners.append((0, i))
        elif blend:
            B[i, 0] = start
        if blend:
            controls += [B[i], E[i]]
            owners += [(1, i + 1), (1, i + 1)]
            start = E[i, 3]
        elif apart:
            start = end
    if owners and owners[-1][0] == 1:
        controls[-1] = controls[-1].copy()
        controls[-1][3] = V[-1]
    return controls, owners


@pytest.mark.parametrize("body", ["compiled", "python"])
def test_build_lengths_and_pieces_match_the_python_loop(body):
    k = 12
    V = _polygon(k)
    u, L = np.zeros((k - 1, 2)), np.zeros(k - 1)
    K.geometry(V, u, L, np.zeros(k - 2), np.zeros(k - 2))
    d = np.minimum(RNG.uniform(0.0, 1.0, k - 2), 0.4 * np.minimum(L[:-1], L[1:]))
    d[[2, 7]] = 0.0  # vertices without a blend
    d[4] = 0.5 * L[5]
    d[5] = 0.5 * L[5]  # blends meeting: the segment between them vanishes
    lay = smooth._Layout(V, u, d, d, d)
    want, owners = _old_pieces(V, u, d.copy(), 1e-12)
    build = K.build if body == "compiled" else K.build.py_func
    n = k - 2
    flat, off = np.empty((2 * (k - 1) + 8 * n + 2, 2)), np.empty(k + 2 * n + 1, np.int64)
    own, cub = np.empty((k + 2 * n, 2), np.int64), np.empty((2 * n, 4, 2))
    count, nc = build(V, u, d, 1e-12, smooth.SPIRAL_G, smooth.SPIRAL_Q, np.empty((n, 4, 2)),
                      np.empty((n, 4, 2)), flat, off, own, cub)
    assert count == len(want) and own[:count].tolist() == [list(o) for o in owners]
    assert np.array_equal(cub[:nc], np.array([c for c in want if len(c) == 4]))
    got = [flat[off[p]:off[p + 1]] for p in range(count)]
    assert all(np.array_equal(g, w) for g, w in zip(got, want, strict=True))
    pieces = smooth._build(lay, 1e-12)
    assert all(np.array_equal(g, w) for g, w in zip(pieces.controls, want, strict=True))
    assert not pieces.flat.flags.writeable
    # lengths: the segments summed in order, the cubics' Gauss-Legendre speeds as numpy
    lines = np.array([c for c in want if len(c) == 2])
    cubics = np.array([c for c in want if len(c) == 4])
    assert np.array_equal(pieces.cubics, cubics)
    step = lines[:, 1] - lines[:, 0]
    total = float(sum(np.hypot(step[:, 0], step[:, 1])))
    D = 3.0 * np.diff(cubics, axis=1)
    c0, c1, c2 = (c[None, :, None] for c in (smooth._LEN_C0, smooth._LEN_C1, smooth._LEN_C2))
    v = c0 * D[:, None, 0] + c1 * D[:, None, 1] + c2 * D[:, None, 2]
    total += float(np.hypot(v[..., 0], v[..., 1]).sum(axis=0) @ smooth._LEN_W) / 16.0
    assert smooth._lengths(pieces) == total


def test_route_terms_and_checks_match_numpy():
    P = _polygon(30)  # one zero-length segment
    k = len(P)
    out = _both(K.route_terms, P, 1e-12, np.zeros(k - 1), np.zeros(k - 2), np.zeros(k - 2))
    (apart, comp), (apart_py, py) = out
    assert _same(comp, py) and apart is apart_py is False
    Q = np.delete(P, k // 2, axis=0)
    (apart, comp), _ = _both(K.route_terms, Q, 1e-12, np.zeros(k - 2), np.zeros(k - 3),
                             np.zeros(k - 3))
    seg = np.diff(Q, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    u = seg / length[:, None]
    a, b = u[:-1], u[1:]
    assert apart and np.array_equal(comp[2], length)
    assert np.array_equal(comp[3], np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]))
    assert np.array_equal(comp[4], np.einsum("ij,ij->i", a, b))
    phi = np.array([0.5, 1e-12, 2.0, math.pi - 1e-7, 1e-12])
    fixed = np.array([False, False, True, False, False, False, False])  # point 2 (turn 1)
    for body in (K.route_checks, K.route_checks.py_func):
        assert tuple(body(phi, fixed, 1e-9, math.pi - 1e-6)) == (3, -1)
        assert tuple(body(phi[:3], fixed[:5], 1e-9, math.pi - 1e-6)) == (-1, -1)
        assert tuple(body(phi[:3], np.zeros(5, bool), 1e-9, math.pi - 1e-6)) == (-1, 1)


def test_sides_are_numpys_sign_of_the_segment_cross_products():
    W = _polygon(25)  # one zero-length segment: straight (0) turns
    W[7] = W[6] + 0.5 * (W[6] - W[5])  # collinear
    seg = np.diff(W, axis=0)
    want = np.sign(seg[:-1, 0] * seg[1:, 1] - seg[:-1, 1] * seg[1:, 0])
    assert np.count_nonzero(want == 0.0) >= 2
    (_, comp), (_, py) = _both(K.sides, W, np.zeros(len(W) - 2))
    assert _same(comp, py) and np.array_equal(comp[1], want)
    assert np.array_equal(np.signbit(comp[1]), np.signbit(want))


@pytest.mark.parametrize("n", [0, 1, 7])
def test_gauss_curvature_is_the_greatest_piece_metrics_curvature(n: int):
    """gauss_curvature (compiled and as a Python body) is max(piece_curvatures, 0.0) of the
    cubics, bit for bit, spirals and random cubics alike."""
    from prfplan.curve.bcprf import piece_curvatures
    from prfplan.curve.bezier import _GL_W, _GL_X, BezierCurve

    jit.use_compiled()
    cubics = np.cumsum(RNG.normal(size=(n, 4, 2)) * RNG.uniform(0.01, 5.0), axis=1)
    if n:
        B, _E = smooth.blend_controls(np.zeros((1, 2)), np.array([[1.0, 0.0]]),
                                      np.array([[0.6, 0.8]]), np.array([0.7]))
        cubics[0] = B[0]
    want = max(piece_curvatures([BezierCurve(c) for c in cubics]), default=0.0)
    for body in (K.gauss_curvature, K.gauss_curvature.py_func):
        got = body(cubics, _GL_X, _GL_W)
        assert np.float64(got).tobytes() == np.float64(want).tobytes()
