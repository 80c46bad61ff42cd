"""Stable Bezier curves of any degree (N up to many thousands).

The Bernstein weight ``B_{k,N}(t) = C(N,k) t^k (1-t)^(N-k)`` is exactly the binomial
probability ``P[Binomial(N, t) = k]``, so a curve point is the *expected control point*
``B(t) = E[P_K]``, ``K ~ Binomial(N, t)``.  :class:`BezierCurve` evaluates it without
ever forming powers of ``t``:

* a window around the mode ``m = floor((N+1) t)``: weights relative to the mode are
  produced by the ratio recurrence ``w_{k+1}/w_k = (N-k)/(k+1) . t/(1-t)`` (upwards) and
  its inverse (downwards) until they fall below ``WINDOW_TOL = 1e-18`` of the mode weight
  (about ``±9 sqrt(N t (1-t))`` terms; the dropped tails are < 1e-16 relative);
* the point is the weighted mean ``sum w_k P_k / sum w_k`` -- normalising by the summed
  weights replaces the mode probability, so no gamma functions or underflow are involved;
* ``t == 0`` and ``t == 1`` return the first/last control point exactly.

The kernel is compiled with numba (``cache=True``).  Cost is ``O(S sqrt(N))`` for ``S``
samples.  Measured (``prfplan.bench.bezier.bench_bezier()``, 2-core machine, one thread): N = 2000,
10 000 samples in ~7.5 ms (median), max relative error 1.8e-15 against an mpmath
reference (target SPEC §4: <= 20 ms, <= 1e-12).

:func:`bernstein_basis` gives the dense ``(S, N+1)`` basis by the same ratio recurrence
from the mode over all ``k``, normalised by the row sum (no ``scipy.stats``, whose import
alone costs about a second).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np

from prfplan.errors import InputError, LimitError, require
from prfplan.jit import kernel_for

__all__ = ["WINDOW_TOL", "MAX_SAMPLES", "BezierCurve", "bernstein_basis"]

#: Weights below this fraction of the mode weight are dropped by the windowed evaluation.
WINDOW_TOL = 1e-18

#: Largest number of points :meth:`BezierCurve.sample` will return.
MAX_SAMPLES = 10_000_000

# 16-point Gauss-Legendre rule on [0, 1].
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W

_MAX_ARC_PANELS = 1 << 14


# --------------------------------------------------------------------------- kernels


@numba.njit(cache=True, nogil=True)
def _eval_kernel(P, ts, tol, out):  # noqa: C901 numba hot loop; pragma: no cover
    N = P.shape[0] - 1
    d = P.shape[1]
    up = np.empty(max(N, 1))  # up[k] = C(N,k+1)/C(N,k)
    down = np.empty(N + 1)  # down[k] = C(N,k-1)/C(N,k)
    for k in range(N):
        up[k] = (N - k) / (k + 1.0)
    for k in range(1, N + 1):
        down[k] = k / (N - k + 1.0)
    acc = np.empty(d)
    for s in range(ts.shape[0]):
        t = ts[s]
        if N == 0 or t == 0.0:
            for c in range(d):
                out[s, c] = P[0, c]
            continue
        if t == 1.0:
            for c in range(d):
                out[s, c] = P[N, c]
            continue
        u = 1.0 - t
        q = t / u
        qi = u / t
        m = int((N + 1) * t)
        if m > N:
            m = N
        for c in range(d):
            acc[c] = P[m, c]
        sw = 1.0
        w = 1.0
        k = m
        while k < N:
            w *= up[k] * q
            k += 1
            sw += w
            for c in range(d):
                acc[c] += w * P[k, c]
            if w < tol:
                break
        w = 1.0
        k = m
        while k > 0:
            w *= down[k] * qi
            k -= 1
            sw += w
            for c in range(d):
                acc[c] += w * P[k, c]
            if w < tol:
                break
        for c in range(d):
            out[s, c] = acc[c] / sw


@numba.njit(cache=True, nogil=True, parallel=True)
def _eval_kernel_2d_parallel(P, ts, tol, out):  # pragma: no cover - compiled
    """:func:`_eval_kernel` for planar curves, samples spread over the cores."""
    N = P.shape[0] - 1
    for s in numba.prange(ts.shape[0]):
        t = ts[s]
        if N == 0 or t == 0.0:
            out[s, 0] = P[0, 0]
            out[s, 1] = P[0, 1]
            continue
        if t == 1.0:
            out[s, 0] = P[N, 0]
            out[s, 1] = P[N, 1]
            continue
        u = 1.0 - t
        q = t / u
        qi = u / t
        m = min(int((N + 1) * t), N)
        ax = P[m, 0]
        ay = P[m, 1]
        sw = 1.0
        w = 1.0
        k = m
        while k < N:
            w *= (N - k) / (k + 1.0) * q
            k += 1
            sw += w
            ax += w * P[k, 0]
            ay += w * P[k, 1]
            if w < tol:
                break
        w = 1.0
        k = m
        while k > 0:
            w *= k / (N - k + 1.0) * qi
            k -= 1
            sw += w
            ax += w * P[k, 0]
            ay += w * P[k, 1]
            if w < tol:
                break
        out[s, 0] = ax / sw
        out[s, 1] = ay / sw


@numba.njit(cache=True, nogil=True)
def _speed_curvature_kernel(v1, v2, weights):  # pragma: no cover - compiled
    """Gauss-Legendre sum of the speed over equal panels and max |curvature|.

    ``v1``/``v2``: (S, 2) first/second derivative at the nodes; ``weights``: GL weights
    per node (already scaled by the panel width)."""
    S = v1.shape[0]
    length = 0.0
    kmax = 0.0
    for s in range(S):
        sp = math.hypot(v1[s, 0], v1[s, 1])
        length += weights[s] * sp
        if sp > 0.0:
            k = abs(v1[s, 0] * v2[s, 1] - v1[s, 1] * v2[s, 0]) / (sp * sp * sp)
            if k > kmax:
                kmax = k
    return length, kmax


#: Sample count from which planar evaluation runs on all cores.
PARALLEL_SAMPLES = 4096


@numba.njit(cache=True, nogil=True)
def _casteljau_kernel(P, t, left, right):  # pragma: no cover - compiled
    N = P.shape[0] - 1
    d = P.shape[1]
    b = P.copy()
    u = 1.0 - t
    for c in range(d):
        left[0, c] = b[0, c]
        right[N, c] = b[N, c]
    for r in range(1, N + 1):
        for k in range(N - r + 1):
            for c in range(d):
                b[k, c] = u * b[k, c] + t * b[k + 1, c]
        for c in range(d):
            left[r, c] = b[0, c]
            right[N - r, c] = b[N - r, c]


# --------------------------------------------------------------------------- helpers


def _check_t(t) -> np.ndarray:
    try:
        ts = np.asarray(t, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"t: expected real numbers in [0, 1], found {t!r}") from exc
    if ts.ndim > 1:
        raise InputError(f"t: expected a scalar or 1-D array, found shape {ts.shape}")
    ts = np.ascontiguousarray(ts.reshape(-1))
    if not np.all(np.isfinite(ts)):
        raise InputError("t: expected finite values in [0, 1], found NaN or inf")
    if ts.size and (ts.min() < 0.0 or ts.max() > 1.0):
        raise InputError(f"t: expected values in [0, 1], found range [{ts.min()!r}, {ts.max()!r}]")
    return ts


def _check_control(control) -> np.ndarray:
    try:
        P = np.array(control, dtype=float, copy=True)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"control: expected an (N+1, 2) array of floats, found {control!r}"
        ) from exc
    if P.ndim != 2 or P.shape[0] < 1 or P.shape[1] != 2:
        raise InputError(f"control: expected shape (N+1, 2) with N >= 0, found {P.shape}")
    if not np.all(np.isfinite(P)):
        raise InputError("control: expected finite values, found NaN or inf")
    P = np.ascontiguousarray(P)
    P.setflags(write=False)
    return P


@numba.njit(cache=True, nogil=True)
def _basis_kernel(N, ts, out):  # pragma: no cover - compiled
    """Rows ``out[s] = P[Binomial(N, ts[s]) = k]``: weights relative to the mode by the
    ratio recurrence (as :func:`_eval_kernel`), divided by their sum (the pmf sums to 1)."""
    for s in range(ts.size):
        t = ts[s]
        row = out[s]
        row[:] = 0.0
        if t <= 0.0 or t >= 1.0 or N == 0:
            row[0 if t < 0.5 or N == 0 else N] = 1.0
            continue
        r = t / (1.0 - t)
        m = min(int(math.floor((N + 1) * t)), N)
        row[m] = 1.0
        for k in range(m, N):  # w_{k+1} = w_k (N-k)/(k+1) r
            row[k + 1] = row[k] * ((N - k) / (k + 1.0)) * r
        for k in range(m, 0, -1):  # w_{k-1} = w_k k/(N-k+1) / r
            row[k - 1] = row[k] * (k / (N - k + 1.0)) / r
        row /= row.sum()


def bernstein_basis(N: int, t) -> np.ndarray:
    """Dense Bernstein basis ``(S, N+1)``: entry ``[s, k] = P[Binomial(N, t_s) = k]``.

    Computed by the ratio recurrence from the mode, normalised by the row sum (stable for
    huge ``N``: no powers of ``t``, no gamma functions; tails underflow to 0).  Memory is
    ``S (N+1)`` floats; prefer :meth:`BezierCurve.evaluate` for curve points.
    """
    require(
        isinstance(N, (int, np.integer)) and not isinstance(N, bool) and N >= 0,
        "N",
        "an integer degree >= 0",
        N,
    )
    ts = np.ascontiguousarray(_check_t(t), dtype=float)
    out = np.empty((ts.size, int(N) + 1))
    _basis_kernel(int(N), ts, out)
    return out


_LEG_NODES = np.polynomial.legendre.leggauss(16)[0]  # the nodes of _GL_X on [-1, 1]
# node values f (16) -> Legendre coefficients of their interpolant: c = f @ _LEG_PROJ
# (discrete orthogonality of the 16-point rule is exact up to degree 31)
_LEG_PROJ = (
    np.polynomial.legendre.legvander(_LEG_NODES, 15)
    * (2.0 * _GL_W)[:, None]
    * ((2.0 * np.arange(16) + 1.0) / 2.0)[None, :]
)
# ... -> coefficients of its antiderivative vanishing at -1 (17 terms)
_LEG_INT = _LEG_PROJ @ np.stack([np.polynomial.legendre.legint(e, lbnd=-1.0) for e in np.eye(16)])


def _gl_panels(hod: BezierCurve, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """16-point Gauss-Legendre integral of the speed on each panel ``[a_k, b_k]``."""
    h = b - a
    nodes = np.clip((a[:, None] + h[:, None] * _GL_X[None, :]).reshape(-1), 0.0, 1.0)
    v = hod.evaluate(nodes)
    sp = np.hypot(v[:, 0], v[:, 1]).reshape(a.size, _GL_X.size)
    return h * (sp @ _GL_W)


def _speed_cusps(hod: BezierCurve, samples: int) -> list[float]:
    """Parameters where the speed (nearly) vanishes: kinks of |B'| (cusps, doubling back)."""
    from scipy.optimize import minimize_scalar  # heavy (~0.4 s): only for cusp searches

    t = np.linspace(0.0, 1.0, samples)
    v = hod.evaluate(t)
    sp = np.hypot(v[:, 0], v[:, 1])
    top = float(sp.max())
    if top == 0.0:
        return []
    interior = np.flatnonzero((sp[1:-1] <= sp[:-2]) & (sp[1:-1] <= sp[2:])) + 1
    cusps = []
    for k in interior[sp[interior] < 0.05 * top]:
        res = minimize_scalar(lambda x: float(np.hypot(*hod.evaluate(np.array([x]))[0])),
                              bounds=(t[k - 1], t[k + 1]), method="bounded",
                              options={"xatol": 1e-15})
        if res.fun < 1e-7 * top:
            cusps.append(float(res.x))
    return cusps


def _adaptive_arc_length(hod: BezierCurve, degree: int, rtol: float) -> float:
    """Arc length by locally adaptive Gauss-Legendre.

    Panels start at the speed's cusps (where |B'| has a kink, e.g. collinear control
    points doubling back: a dyadic panel edge can sit just beside such a kink at every
    level, and the estimates then agree while all being wrong), and a panel is accepted
    when its rule agrees with the sum over its halves; only the others are refined."""
    n = max(4, math.ceil((degree + 1) / 8))
    edges = np.unique(np.concatenate((np.linspace(0.0, 1.0, n + 1),
                                      _speed_cusps(hod, 32 * n + 1))))
    a, b = edges[:-1], edges[1:]
    whole = _gl_panels(hod, a, b)
    accepted = 0.0
    for _level in range(60):
        mid = 0.5 * (a + b)
        left, right = _gl_panels(hod, a, mid), _gl_panels(hod, mid, b)
        halves = left + right
        scale = max(accepted + float(halves.sum()), 1e-300)
        done = np.abs(halves - whole) <= rtol * scale * np.maximum(b - a, 1e-3) + 1e-300
        accepted += float(halves[done].sum())
        if done.all() or a.size > _MAX_ARC_PANELS:
            return accepted + float(halves[~done].sum())
        keep = ~done
        a, b = np.concatenate((a[keep], mid[keep])), np.concatenate((mid[keep], b[keep]))
        whole = np.concatenate((left[keep], right[keep]))
    return accepted + float(whole.sum())  # pragma: no cover - 60 levels always suffice


@dataclass(frozen=True, eq=False)
class _ArcTable:
    """Cumulative arc length on uniform panels, with a Legendre interpolant per panel."""

    edges: np.ndarray  # (P+1,) parameter values
    S: np.ndarray  # (P+1,) arc length at the edges
    cint: np.ndarray  # (P, 17) antiderivative coefficients of the speed, local x in [-1, 1]
    cspd: np.ndarray  # (P, 16) speed coefficients

    @classmethod
    def build(cls, hod: BezierCurve, panels: int) -> _ArcTable:
        edges = np.linspace(0.0, 1.0, panels + 1)
        h = np.diff(edges)
        nodes = np.clip((edges[:-1, None] + h[:, None] * _GL_X[None, :]).reshape(-1), 0.0, 1.0)
        v = hod.evaluate(nodes)
        sp = np.hypot(v[:, 0], v[:, 1]).reshape(panels, _GL_X.size)
        pieces = h * (sp @ _GL_W)
        S = np.concatenate(([0.0], np.cumsum(pieces)))
        return cls(edges, S, sp @ _LEG_INT, sp @ _LEG_PROJ)

    @property
    def length(self) -> float:
        return float(self.S[-1])

    def _local(self, tt: np.ndarray, p: np.ndarray) -> np.ndarray:
        a, b = self.edges[p], self.edges[p + 1]
        return np.clip(2.0 * (tt - a) / (b - a) - 1.0, -1.0, 1.0)

    def _panel(self, tt: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self.edges, tt, side="right") - 1, 0, self.edges.size - 2)

    def s(self, tt: np.ndarray, p: np.ndarray | None = None) -> np.ndarray:
        """Arc length from 0 to each ``tt``."""
        p = self._panel(tt) if p is None else p
        x = self._local(tt, p)
        half = 0.5 * (self.edges[p + 1] - self.edges[p])
        V = np.polynomial.legendre.legvander(x, 16)
        return self.S[p] + half * np.einsum("ij,ij->i", V, self.cint[p])

    def speed(self, tt: np.ndarray, p: np.ndarray) -> np.ndarray:
        V = np.polynomial.legendre.legvander(self._local(tt, p), 15)
        return np.einsum("ij,ij->i", V, self.cspd[p])

    def invert(self, targets: np.ndarray, tol: float) -> np.ndarray:
        """Parameters with ``s(t) = targets`` (safeguarded Newton inside each panel)."""
        if targets.size == 0:
            return np.empty(0)
        npanel = self.edges.size - 1
        p = np.clip(np.searchsorted(self.S, targets, side="right") - 1, 0, npanel - 1)
        a, b = self.edges[p], self.edges[p + 1]
        span = self.S[p + 1] - self.S[p]
        with np.errstate(divide="ignore", invalid="ignore"):
            frac = np.where(span > 0, (targets - self.S[p]) / span, 0.5)
        tt = a + np.clip(frac, 0.0, 1.0) * (b - a)
        lo, hi = a.copy(), b.copy()
        active = np.arange(targets.size)
        for _ in range(40):
            ta, pa = tt[active], p[active]
            f = self.s(ta, pa) - targets[active]
            # keep a bracket so a bad Newton step falls back to bisection
            lo[active] = np.where(f < 0, ta, lo[active])
            hi[active] = np.where(f > 0, ta, hi[active])
            keep = np.abs(f) > tol
            active, ta, pa, f = active[keep], ta[keep], pa[keep], f[keep]
            if active.size == 0:
                break
            sp = self.speed(ta, pa)
            with np.errstate(divide="ignore", invalid="ignore"):
                nxt = ta - f / sp
            l, r = lo[active], hi[active]
            ok = np.isfinite(nxt) & (nxt > l) & (nxt < r)
            tt[active] = np.where(ok, nxt, 0.5 * (l + r))
        return tt


# --------------------------------------------------------------------------- the curve


@dataclass(frozen=True, eq=False)
class BezierCurve:
    """A planar Bezier curve of degree ``N`` with control points ``control`` ``(N+1, 2)``.

    The array is copied to read-only float64; it must be finite.  All evaluators take
    ``t`` as a scalar or 1-D array in [0, 1] and return ``(S, ...)`` arrays
    (``S = 1`` for a scalar).
    """

    control: np.ndarray = field(repr=False)

    def __post_init__(self):
        object.__setattr__(self, "control", _check_control(self.control))

    def __repr__(self) -> str:
        start, end = self.start.tolist(), self.end.tolist()
        return f"BezierCurve(degree={self.degree}, start={start}, end={end})"

    # ------------------------------------------------------------------ basics
    @property
    def degree(self) -> int:
        """``N`` (number of control points minus one)."""
        return self.control.shape[0] - 1

    @property
    def start(self) -> np.ndarray:
        return self.control[0].copy()

    @property
    def end(self) -> np.ndarray:
        return self.control[-1].copy()

    def evaluate(self, t) -> np.ndarray:
        """Curve points ``(S, 2)`` at parameters ``t`` (stable windowed Bernstein sum).

        ``t = 0`` and ``t = 1`` give the first and last control points exactly.
        """
        return self.evaluate_unchecked(_check_t(t))

    def evaluate_unchecked(self, ts: np.ndarray) -> np.ndarray:
        """:meth:`evaluate` for a trusted float64 array of ``t`` in [0, 1] (no checks)."""
        out = np.empty((ts.size, 2))
        if ts.size >= PARALLEL_SAMPLES and self.control.shape[1] == 2:
            _eval_kernel_2d_parallel(self.control, ts, WINDOW_TOL, out)
        elif ts.size:
            work = ts.size * len(self.control)
            kernel_for(_eval_kernel, work)(self.control, ts, WINDOW_TOL, out)
        return out

    __call__ = evaluate

    def derivative(self, order: int = 1) -> BezierCurve:
        """The ``order``-th hodograph: degree ``N - order`` with control ``N ΔP`` (repeated).

        Differentiating past the degree gives the zero curve of degree 0.
        """
        require(
            isinstance(order, (int, np.integer)) and not isinstance(order, bool) and order >= 0,
            "order",
            "an integer >= 0",
            order,
        )
        P = np.array(self.control)
        for _ in range(int(order)):
            n = P.shape[0] - 1
            if n == 0:
                P = np.zeros((1, 2))
                break
            P = n * np.diff(P, axis=0)
        return BezierCurve(P)

    def velocity(self, t) -> np.ndarray:
        """``dB/dt`` ``(S, 2)`` in metres per unit parameter."""
        return self.derivative(1).evaluate(t)

    def speed(self, t) -> np.ndarray:
        """``|dB/dt|`` ``(S,)``."""
        return np.hypot(*self.velocity(t).T)

    def curvature(self, t) -> np.ndarray:
        """Signed curvature ``(x'y'' - y'x'') / |B'|^3`` in 1/m, ``(S,)``.

        Positive where the curve turns left (counter-clockwise).  ``nan`` where the
        speed is zero (a cusp or a degenerate curve), ``0`` for straight curves.
        """
        ts = _check_t(t)
        d1 = self.derivative(1).evaluate(ts)
        d2 = self.derivative(2).evaluate(ts)
        cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
        sp = np.hypot(d1[:, 0], d1[:, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            k = cross / sp**3
        return np.where(sp > 0.0, k, np.nan)

    # ------------------------------------------------------------------ arc length
    def _arc_table(self, rtol: float, panels: int | None = None) -> _ArcTable:
        """Arc-length table on uniform panels (fixed count, or doubled until converged)."""
        hod = self.derivative(1)
        if panels is not None:
            return _ArcTable.build(hod, panels)
        n = max(4, math.ceil((self.degree + 1) / 8))
        table = _ArcTable.build(hod, n)
        while n < _MAX_ARC_PANELS:
            n *= 2
            finer = _ArcTable.build(hod, n)
            done = abs(finer.length - table.length) <= rtol * max(finer.length, 1e-300)
            table = finer
            if done:
                break
        return table

    def arc_length(self, samples: int | None = None, *, rtol: float = 1e-12) -> float:
        """Length of the curve in metres.

        ``samples=None`` (default): 16-point Gauss-Legendre on the speed, panels refined
        locally until each agrees with its two halves to ``rtol`` (relative to the
        length).  ``samples=S``: a fixed rule with ``ceil(S/16)`` panels.
        Degree 0/1 curves are exact.
        """
        if self.degree <= 1:
            return float(np.hypot(*(self.control[-1] - self.control[0])))
        if samples is not None:
            require(
                isinstance(samples, (int, np.integer)) and samples >= 1,
                "samples",
                "an integer >= 1",
                samples,
            )
            table = self._arc_table(rtol, panels=math.ceil(int(samples) / _GL_X.size))
        else:
            require(rtol > 0, "rtol", "a positive tolerance", rtol)
            return _adaptive_arc_length(self.derivative(1), self.degree, rtol)
        return table.length

    # ------------------------------------------------------------------ split / sample
    def split(self, t: float) -> tuple[BezierCurve, BezierCurve]:
        """De Casteljau subdivision at ``t``: ``(left on [0, t], right on [t, 1])``.

        ``left.evaluate(u) == self.evaluate(t u)`` and
        ``right.evaluate(u) == self.evaluate(t + (1 - t) u)``; the shared point is exact
        (left's last control point is right's first).  Cost ``O(N^2)``.
        """
        ts = _check_t(t)
        if ts.size != 1:
            raise InputError(f"t: expected one split parameter, found {ts.size} values")
        N = self.degree
        left = np.empty((N + 1, 2))
        right = np.empty((N + 1, 2))
        _casteljau_kernel(self.control, float(ts[0]), left, right)
        return BezierCurve(left), BezierCurve(right)

    def sample(self, max_spacing: float, *, rtol: float = 1e-12) -> np.ndarray:
        """Points ``(S, 2)`` along the curve, consecutive ones at most ``max_spacing`` apart.

        Spacing is (nearly) uniform in arc length: the parameter values invert the
        arc-length table of :meth:`arc_length` (the speed at the Gauss-Legendre nodes of
        each panel, interpolated by its degree-15 Legendre series and integrated
        exactly) by safeguarded Newton steps -- no curve evaluations beyond the table and
        the returned points -- and every
        interval whose arc length or chord exceeds ``max_spacing`` is then bisected, so
        both the arc length and the straight distance between consecutive points are
        ``<= max_spacing``.  The first and last points are exactly the end control points.
        Raises :class:`LimitError` for more than :data:`MAX_SAMPLES` points.
        """
        require(
            isinstance(max_spacing, (int, float, np.floating, np.integer))
            and not isinstance(max_spacing, bool)
            and math.isfinite(max_spacing)
            and max_spacing > 0,
            "max_spacing",
            "a positive finite distance (m)",
            max_spacing,
        )
        h_max = float(max_spacing)
        if self.degree == 0:
            return np.array([self.control[0], self.control[-1]])
        table = self._arc_table(rtol)
        L = table.length
        if L == 0.0:
            return np.array([self.control[0], self.control[-1]])
        n = max(1, math.ceil(L / (h_max * (1.0 - 1e-9))))
        if n + 1 > MAX_SAMPLES:
            raise LimitError(
                f"max_spacing: expected at most {MAX_SAMPLES} samples, found a request for "
                f"{n + 1} (length {L:.6g} m / spacing {h_max:.6g} m)"
            )
        ts = np.concatenate(([0.0], table.invert(np.arange(1, n) * (L / n), 1e-9 * h_max), [1.0]))
        ts = np.maximum.accumulate(np.clip(ts, 0.0, 1.0))
        pts = self.evaluate(ts)
        sv = table.s(ts)
        sv[0], sv[-1] = 0.0, L
        for _ in range(60):
            arc = np.diff(sv)
            chord = np.hypot(*np.diff(pts, axis=0).T)
            bad = np.flatnonzero((arc > h_max) | (chord > h_max))
            if bad.size == 0:
                break
            if ts.size + bad.size > MAX_SAMPLES:
                raise LimitError(f"max_spacing: expected at most {MAX_SAMPLES} samples")
            mids = 0.5 * (ts[bad] + ts[bad + 1])
            ts = np.insert(ts, bad + 1, mids)
            pts = np.insert(pts, bad + 1, self.evaluate(mids), axis=0)
            sv = np.insert(sv, bad + 1, table.s(mids))
        pts[0] = self.control[0]
        pts[-1] = self.control[-1]
        return pts


def speed_curvature(d1: np.ndarray, d2: np.ndarray, nodes: np.ndarray,
                    weights: np.ndarray) -> tuple[float, float]:
    """``(sum of weights * speed, max |curvature| 1/m)`` at ``nodes`` (t values) of the
    curve whose first and second hodographs have control points ``d1``, ``d2``."""
    v1 = BezierCurve(d1).evaluate_unchecked(nodes)
    v2 = BezierCurve(d2).evaluate_unchecked(nodes)
    length, kappa = kernel_for(_speed_curvature_kernel, len(nodes))(v1, v2, weights)
    return float(length), float(kappa)


def trusted_curve(control: np.ndarray, *, copy: bool = True) -> BezierCurve:
    """``BezierCurve(control)`` for finite (K, 2) float64 control points that prfplan made
    itself, without validating them again: a read-only C-contiguous copy (``copy=False``:
    ``control`` already is such an array, kept as it is)."""
    if copy:
        control = np.array(control, dtype=float, order="C", copy=True)
        control.setflags(write=False)
    curve = object.__new__(BezierCurve)
    object.__setattr__(curve, "control", control)
    return curve
