"""BC-PRF: the chosen lattice path's nodes as Bezier control points, verified and split.

A *piece* is a Bezier curve whose control points are consecutive path nodes, except that
its first/last control point may be the midpoint of a path edge.  A piece is accepted when
an independent checker certifies it collision-free.  A rejected piece is split at the
midpoint of one of its control-polygon edges: the midpoint ends one piece and starts the
next, and both pieces are tangent to that edge there, so the joined curve stays G1.  A
piece of one edge is the edge itself, and a corner piece shrinks onto its (free) corner
node, so splitting ends; after ``max_depth`` levels a piece falls back to its own control
polygon (straight segments along free lattice edges, a turn in place at the corner).
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np

from prfplan import jit
from prfplan.curve.bezier import (
    _GL_W,
    _GL_X,
    PARALLEL_SAMPLES,
    WINDOW_TOL,
    BezierCurve,
    _eval_kernel,
    _speed_curvature_kernel,
    speed_curvature,
    trusted_curve,
)

#: verdict(points (S, 2), deviation m) -> (ok, certified minimum clearance m): what a
#: :class:`~prfplan.curve.collision.Checker` answers at a fixed required clearance
Verdict = Callable[[np.ndarray, float], tuple[bool, float]]


@dataclass(frozen=True)
class CurveFit:
    """Result of fitting a (possibly split) BC-PRF curve to a control polygon.

    ``pieces``: Bezier pieces in order (each ends where the next starts);
    ``polyline_pieces``: indices of pieces that fell back to their control polygon;
    ``ok``: every piece certified collision-free; ``min_clearance``: certified lower
    bound (m) of the distance from the curve to the nearest obstacle; ``shapes``: per
    piece :func:`piece_metrics` (arc length m, max |curvature| 1/m) when the fit computed
    them already (empty: not computed).
    """

    pieces: tuple[BezierCurve, ...]
    ok: bool
    min_clearance: float
    polyline_pieces: tuple[int, ...] = ()
    samples: tuple[np.ndarray, ...] = ()  # per piece: the certified points (S_i, 2)
    kind: str = "bezier"  # the curve type that produced the pieces
    shapes: tuple[tuple[float, float], ...] = ()

    @property
    def splits(self) -> int:
        return len(self.pieces) - 1


def certification_samples(control: np.ndarray, tolerance: float,
                           max_spacing: float = np.inf) -> tuple[int, float]:
    """Uniform-parameter sample count for certification and output; ``(samples, deviation)``.

    Between samples ``h`` apart in t, a curve deviates from its chord by at most
    ``h**2 / 8 * max|B''|``, and ``max|B''| <= N (N - 1) max_k |P[k+2] - 2 P[k+1] + P[k]|``
    (the second hodograph's control points bound it): enough samples keep that deviation
    within ``tolerance`` (m).  Consecutive samples are also at most ``max_spacing`` (m)
    apart, since ``|B'| <= N max_k |P[k+1] - P[k]|``.
    """
    if _compiled():
        return _sampling_kernel(np.asarray(control, dtype=float), float(tolerance),
                                float(max_spacing))
    return _certification_samples_numpy(control, tolerance, max_spacing)


def _compiled() -> bool:
    """True once numba is set up in the process (:mod:`prfplan.jit`): from then on the
    compiled kernels below give the same numbers as the numpy expressions they replace
    (the numpy bodies stay for the pure-Python start of a process)."""
    return bool(jit._compiled_in_use)


def _certification_samples_numpy(control: np.ndarray, tolerance: float,
                                 max_spacing: float) -> tuple[int, float]:
    """:func:`certification_samples` in numpy (before numba is set up)."""
    degree = len(control) - 1
    if degree < 1:
        return 1, 0.0
    first = np.diff(control, axis=0)
    speed = degree * float(np.max(np.hypot(first[:, 0], first[:, 1])))
    intervals = 1 if not np.isfinite(max_spacing) else int(np.ceil(speed / max_spacing))
    bound = 0.0
    if degree >= 2:
        second = np.diff(control, n=2, axis=0)
        bound = degree * (degree - 1) * float(np.max(np.hypot(second[:, 0], second[:, 1])))
        if bound > 0.0:
            intervals = max(intervals, 8, int(np.ceil(np.sqrt(bound / (8.0 * tolerance)))))
    intervals = max(intervals, 1)
    h = 1.0 / intervals
    return intervals + 1, h * h / 8.0 * bound



@numba.njit(cache=True, nogil=True)
def _sampling_kernel(P, tolerance, max_spacing):  # pragma: no cover - compiled
    """:func:`_certification_samples_numpy` in one compiled pass (the same operations)."""
    degree = P.shape[0] - 1
    if degree < 1:
        return 1, 0.0
    speed = 0.0
    for k in range(degree):
        v = np.hypot(P[k + 1, 0] - P[k, 0], P[k + 1, 1] - P[k, 1])
        if v > speed:
            speed = v
    speed = degree * speed
    intervals = 1 if not np.isfinite(max_spacing) else int(np.ceil(speed / max_spacing))
    bound = 0.0
    if degree >= 2:
        worst = 0.0
        for k in range(degree - 1):
            ax = (P[k + 2, 0] - P[k + 1, 0]) - (P[k + 1, 0] - P[k, 0])
            ay = (P[k + 2, 1] - P[k + 1, 1]) - (P[k + 1, 1] - P[k, 1])
            v = np.hypot(ax, ay)
            if v > worst:
                worst = v
        bound = (degree * (degree - 1)) * worst
        if bound > 0.0:
            intervals = max(intervals, 8, int(np.ceil(np.sqrt(bound / (8.0 * tolerance)))))
    intervals = max(intervals, 1)
    h = 1.0 / intervals
    return intervals + 1, h * h / 8.0 * bound


@functools.lru_cache(maxsize=4096)
def _unit_parameters(samples: int) -> np.ndarray:
    """``np.linspace(0, 1, samples)``, built once per count (callers never write to it)."""
    return np.linspace(0.0, 1.0, samples)


#: reject(points (S, 2)) -> True if a point of the curve itself is in collision
Rejecter = Callable[[np.ndarray], bool]


def certify_piece(curve: BezierCurve, checker: Verdict, tolerance: float,
                  max_spacing: float = np.inf,
                  reject: Rejecter | None = None) -> tuple[bool, float, np.ndarray]:
    """Certify one piece: sample it finely enough and ask ``checker`` with the chord bound.

    With ``reject``, a few points on the curve are tested first: one of them in collision
    proves the piece collides, and the fine certification is skipped.  Returns ``(ok,
    certified clearance (m) or -inf when rejected early, the sample points (S, 2))``.
    """
    samples, deviation = certification_samples(curve.control, tolerance, max_spacing)
    if reject is not None and samples > 64:
        ts = _unit_parameters(min(samples, 32 + curve.degree))
        probe = _probe(curve, ts)
        if probe is not None and reject(probe):
            return False, -np.inf, probe
        coarse = curve.evaluate_unchecked(ts)
        if reject(coarse):
            return False, -np.inf, coarse
    points = curve.evaluate_unchecked(_unit_parameters(samples))
    ok, clearance = checker(points, deviation)
    return ok, clearance, points


#: every this many coarse parameters, a probe point is tested before the coarse set
PROBE_STRIDE = 16


def _probe(curve: BezierCurve, ts: np.ndarray) -> np.ndarray | None:
    """The curve at every :data:`PROBE_STRIDE`-th of the coarse parameters ``ts`` (None
    when the coarse set is small).  Each point equals the coarse point at that parameter
    bit for bit (the same compiled serial kernel, evaluated point by point), so a probe
    point in collision rejects the piece exactly as the coarse set would, at a fraction
    of the cost: the doomed whole-curve attempts of a big grid end here."""
    if not _compiled() or len(ts) >= PARALLEL_SAMPLES or len(ts) < 4 * PROBE_STRIDE:
        return None
    return curve.evaluate_unchecked(np.ascontiguousarray(ts[::PROBE_STRIDE]))


def _split_edge(control: np.ndarray) -> int:
    """Index ``e`` of the control-polygon edge ``control[e] -> control[e+1]`` to split."""
    edges = len(control) - 1
    if edges == 2:  # a corner: halve its longer leg so both legs shrink onto the node
        legs = np.hypot(*np.diff(control, axis=0).T)
        return int(np.argmax(legs))
    return edges // 2


def fit_curve(
    control: np.ndarray,
    checker: Verdict,
    tolerance: float,
    max_depth: int = 40,
    split: bool = True,
    max_spacing: float = np.inf,
    chunk_edges: int | None = None,
    reject: Rejecter | None = None,
) -> CurveFit:
    """Fit the BC-PRF curve over ``control`` (K, 2) path nodes, splitting until certified.

    ``tolerance`` (m) bounds the chord error used in certification; the certified sample
    points, kept in :attr:`CurveFit.samples`, are at most ``max_spacing`` (m) apart.
    With ``split=False`` only the single Bezier curve over all nodes is tried.  With
    ``chunk_edges``, a rejected curve of more than ``2 * chunk_edges`` edges is cut at
    edge midpoints straight into pieces of about ``chunk_edges`` edges (skipping halving
    levels that would almost surely fail on a dense map); halving goes on from there.
    ``reject`` (see :func:`certify_piece`) rejects colliding pieces cheaply.
    """
    control = np.asarray(control, dtype=float)
    accepted: list[BezierCurve] = []
    fallback: list[int] = []
    clearances: list[float] = []
    sampled: list[np.ndarray] = []
    all_ok = True
    stack: list[tuple[np.ndarray, int]] = [(control, 0)]
    while stack:
        points, depth = stack.pop()
        curve = trusted_curve(points)
        ok, clearance, samples = certify_piece(curve, checker, tolerance, max_spacing, reject)
        if ok or len(points) <= 2 or not split:
            accepted.append(curve)
            clearances.append(clearance)
            sampled.append(samples)
            all_ok = all_ok and ok
            continue
        if depth >= max_depth:
            # Straight pieces along the (free) control polygon, turning in place at nodes.
            for a, b in zip(points[:-1], points[1:], strict=True):
                if np.allclose(a, b):
                    continue
                segment = trusted_curve(np.vstack((a, b)))
                seg_ok, seg_clearance, seg_samples = certify_piece(segment, checker, tolerance,
                                                                   max_spacing)
                fallback.append(len(accepted))
                accepted.append(segment)
                clearances.append(seg_clearance)
                sampled.append(seg_samples)
                all_ok = all_ok and seg_ok
            continue
        if chunk_edges is not None and depth == 0 and len(points) - 1 > 2 * chunk_edges:
            for chunk in reversed(_chunks(points, chunk_edges)):
                stack.append((chunk, 1))
            continue
        e = _split_edge(points)
        mid = 0.5 * (points[e] + points[e + 1])
        left = np.vstack((points[: e + 1], mid))
        right = np.vstack((mid, points[e + 1 :]))
        stack.append((right, depth + 1))  # processed after left: pieces stay in order
        stack.append((left, depth + 1))
    return CurveFit(tuple(accepted), all_ok, float(min(clearances)), tuple(fallback),
                    tuple(sampled))


def _chunks(points: np.ndarray, edges: int) -> list[np.ndarray]:
    """Cut a control polygon at edge midpoints into pieces of about ``edges`` edges."""
    total = len(points) - 1
    count = int(np.ceil(total / edges))
    cuts = np.round(np.linspace(0, total, count + 1))[1:-1].astype(int)  # edges to halve
    pieces, first, nxt = [], points[0], 1
    for k in cuts:  # halve edge k: points[k] -> points[k + 1]
        mid = 0.5 * (points[k] + points[k + 1])
        pieces.append(np.vstack((first, points[nxt : k + 1], mid)))
        first, nxt = mid, k + 1
    pieces.append(np.vstack((first, points[nxt:])))
    return pieces


def piece_metrics(piece: BezierCurve) -> tuple[float, float]:
    """``(arc length m, max |curvature| 1/m)`` of one piece from one compiled pass.

    Length: 16-point Gauss-Legendre on ``max(4, (N + 1) // 2)`` panels (exact to rounding
    for the cusp-free pieces of monotone control polygons, whose speed never vanishes);
    curvature: the maximum over the same (about 8 N) nodes.
    """
    if piece.degree <= 1:
        return float(np.hypot(*(piece.control[-1] - piece.control[0]))), 0.0
    N = piece.degree
    panels = max(4, (N + 1) // 2)
    if _compiled() and panels * len(_GL_X) < PARALLEL_SAMPLES:
        length, kappa = _piece_metrics_kernel(piece.control, panels, _GL_X, _GL_W)
        return float(length), float(kappa)
    edges = np.linspace(0.0, 1.0, panels + 1)
    nodes = (edges[:-1, None] + (1.0 / panels) * _GL_X[None, :]).reshape(-1)
    weights = np.tile(_GL_W / panels, panels)
    d1 = N * np.diff(piece.control, axis=0)
    d2 = (N - 1) * np.diff(d1, axis=0)
    length, kappa = speed_curvature(d1, d2, nodes, weights)
    return float(length), float(kappa)


@numba.njit(cache=True, nogil=True)
def _metric_terms(P, panels, glx, glw):  # pragma: no cover - compiled
    """What :func:`piece_metrics` evaluates for control points ``P`` (degree N >= 2): the
    Gauss-Legendre nodes and weights on ``panels`` panels of [0, 1] (as numpy's
    ``linspace`` edges give them) and the first and second hodographs ``(N, 2)``,
    ``(N - 1, 2)``."""
    N = P.shape[0] - 1
    G = glx.shape[0]
    step = 1.0 / panels  # np.linspace(0, 1, panels + 1): edge p is p * step (p < panels)
    width = 1.0 / panels
    nodes = np.empty(panels * G)
    weights = np.empty(panels * G)
    for p in range(panels):
        edge = p * step
        for k in range(G):
            nodes[p * G + k] = edge + width * glx[k]
            weights[p * G + k] = glw[k] / panels
    d1 = np.empty((N, 2))
    for k in range(N):
        for c in range(2):
            d1[k, c] = N * (P[k + 1, c] - P[k, c])
    d2 = np.empty((N - 1, 2))
    for k in range(N - 1):
        for c in range(2):
            d2[k, c] = (N - 1) * (d1[k + 1, c] - d1[k, c])
    return nodes, weights, d1, d2


@numba.njit(cache=True, nogil=True)
def _piece_metrics_kernel(P, panels, glx, glw):  # pragma: no cover - compiled
    """:func:`piece_metrics` of a piece of degree >= 2 in one compiled call: the same
    nodes, weights and hodographs, evaluated by the same kernels."""
    nodes, weights, d1, d2 = _metric_terms(P, panels, glx, glw)
    v1 = np.empty((nodes.shape[0], 2))
    v2 = np.empty((nodes.shape[0], 2))
    _eval_kernel(d1, nodes, WINDOW_TOL, v1)
    _eval_kernel(d2, nodes, WINDOW_TOL, v2)
    return _speed_curvature_kernel(v1, v2, weights)


def piece_curvatures(pieces) -> list[float]:
    """``piece_metrics(p)[1]`` (max |curvature|, 1/m) of each piece, 0 for a straight one;
    once numba is set up, the pieces small enough for :func:`_piece_metrics_kernel` are
    measured in one compiled call (the same kernel, so the same numbers)."""
    out = [0.0] * len(pieces)
    compiled = _compiled()
    batch: list[int] = []
    controls: list[np.ndarray] = []
    for k, piece in enumerate(pieces):
        control = piece.control
        degree = len(control) - 1
        if degree <= 1:
            continue
        if compiled and max(4, (degree + 1) // 2) * len(_GL_X) < PARALLEL_SAMPLES:
            batch.append(k)
            controls.append(control)
        else:
            out[k] = piece_metrics(piece)[1]
    if batch:
        offsets = np.array([0, *itertools.accumulate(len(c) for c in controls)], np.int64)
        kappas = _curvatures_kernel(np.ascontiguousarray(np.concatenate(controls), float),
                                    offsets, _GL_X, _GL_W)
        for k, kappa in zip(batch, kappas.tolist(), strict=True):
            out[k] = kappa
    return out


@numba.njit(cache=True, nogil=True)
def _curvatures_kernel(flat, offsets, glx, glw):  # pragma: no cover - compiled
    """:func:`_piece_metrics_kernel`'s curvature of each piece ``flat[offsets[k]:
    offsets[k + 1]]`` (degree >= 2)."""
    count = offsets.shape[0] - 1
    kappas = np.empty(count)
    for k in range(count):
        P = np.ascontiguousarray(flat[offsets[k]:offsets[k + 1]])
        N = P.shape[0] - 1
        kappas[k] = _piece_metrics_kernel(P, max(4, (N + 1) // 2), glx, glw)[1]
    return kappas


#: a join whose unit tangents differ by more than this (rad) is a corner (G1 broken)
CORNER_RADIANS = 1e-6


def _end_direction(control: np.ndarray, at_start: bool) -> np.ndarray | None:
    """Unit tangent of a Bezier control polygon (K, 2) at its start or end: the first
    non-degenerate control-polygon edge from that end (``None`` if all points coincide)."""
    last = len(control) - 1
    for k in range(last):  # edges from that end, computed only as far as needed
        edge = control[k + 1] - control[k] if at_start \
            else -(control[last - k] - control[last - k - 1])
        norm = float(np.hypot(edge[0], edge[1]))
        if norm > 1e-12:
            return edge / norm if at_start else -edge / norm
    return None


def corner_count(pieces) -> int:
    """Joins between consecutive pieces where the curve's direction jumps by more than
    :data:`CORNER_RADIANS`: 0 for a G1 curve.  (A corner has unbounded curvature, so a
    plan with corners reports ``max_curvature = inf``.)

    Once numba is set up, the end tangents of all pieces come from one compiled pass and
    the turns from whole-array numpy operations (the same numbers as
    :func:`_corner_count_reference`, which does it join by join: the dot products by the
    same numpy dot routine, see the tests)."""
    if len(pieces) < 2:
        return 0
    if not _compiled():
        return _corner_count_reference(pieces)
    controls = [p.control for p in pieces]
    offsets = np.zeros(len(controls) + 1, np.int64)
    np.cumsum([len(c) for c in controls], out=offsets[1:])
    first, last, valid = _end_directions_kernel(np.concatenate(controls), offsets)
    a, b = last[:-1], first[1:]
    dot = np.matmul(a[:, None, :], b[:, :, None]).reshape(-1)  # per row: a @ b
    turn = np.abs(np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], dot))
    return int(np.count_nonzero((turn > CORNER_RADIANS) & valid[:-1] & valid[1:]))


@numba.njit(cache=True, nogil=True)
def _end_directions_kernel(flat, offsets):  # pragma: no cover - compiled
    """Per piece ``flat[offsets[k]:offsets[k + 1]]``: :func:`_end_direction` at its start
    and at its end (the same operations), and whether both exist."""
    count = offsets.shape[0] - 1
    first = np.zeros((count, 2))
    last = np.zeros((count, 2))
    valid = np.zeros(count, np.bool_)
    for p in range(count):
        lo = offsets[p]
        hi = offsets[p + 1] - 1
        for k in range(lo, hi):
            ex = flat[k + 1, 0] - flat[k, 0]
            ey = flat[k + 1, 1] - flat[k, 1]
            norm = np.hypot(ex, ey)
            if norm > 1e-12:
                first[p, 0] = ex / norm
                first[p, 1] = ey / norm
                valid[p] = True
                break
        for k in range(hi, lo, -1):
            ex = flat[k, 0] - flat[k - 1, 0]
            ey = flat[k, 1] - flat[k - 1, 1]
            norm = np.hypot(ex, ey)
            if norm > 1e-12:
                last[p, 0] = ex / norm
                last[p, 1] = ey / norm
                break
    return first, last, valid


def _corner_count_reference(pieces) -> int:
    """:func:`corner_count` join by join (the Python path)."""
    corners = 0
    for before, after in zip(pieces[:-1], pieces[1:], strict=True):
        a = _end_direction(before.control, at_start=False)
        b = _end_direction(after.control, at_start=True)
        if a is None or b is None:
            continue
        turn = abs(float(np.arctan2(a[0] * b[1] - a[1] * b[0], a @ b)))
        corners += turn > CORNER_RADIANS
    return corners


def join_samples(chunks) -> np.ndarray:
    """Concatenate per-piece point arrays (S_i, 2), dropping each repeated join point."""
    parts = [c if k == 0 else c[1:] for k, c in enumerate(chunks)]
    return np.concatenate(parts) if parts else np.empty((0, 2))


def sample_pieces(pieces, max_spacing: float) -> np.ndarray:
    """Points (S, 2) along the joined pieces, at most ``max_spacing`` (m) apart."""
    return join_samples([piece.sample(max_spacing) for piece in pieces])
