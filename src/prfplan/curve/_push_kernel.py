"""Compiled push of a vertex whose slack exceeds its blend's radius of curvature.

:func:`numeric_push` is the hot spot of the smooth layout (:mod:`prfplan.curve.smooth`):
the fixed-point iteration asks for it at every such vertex on every round.  The distance
from the pushed vertex to the first spiral of a unit blend (and to the tangent ray behind
it) is exact: the nearest point of the cubic is a root in [0, 1] of the quintic
``(B(t) - X) . B'(t)`` (``np.roots``) or an end point.  The push is the root of
``distance(p) - slack`` by Brent's method (bracketed by doubling), nudged by 1e-12 to the
clearing side.  Units: the blend size ``d`` (the caller scales).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["numeric_push", "unit_push"]

#: Brent's method stops when the bracket is below this (units of ``d``)
_XTOL = 1e-14
_RTOL = 4.0 * np.finfo(float).eps


@numba.njit(cache=True, nogil=True)
def _distance(X0: float, X1: float, P: np.ndarray, a0: float, a1: float
              ) -> float:  # pragma: no cover - compiled
    """Distance from ``(X0, X1)`` to the cubic ``P`` (4, 2) and its ray ``P[0] - s a``."""
    # power basis of the cubic: c[k] t^k
    c = np.empty((4, 2))
    for j in range(2):
        p0, p1, p2, p3 = P[0, j], P[1, j], P[2, j], P[3, j]
        c[0, j] = p0
        c[1, j] = -3.0 * p0 + 3.0 * p1
        c[2, j] = 3.0 * p0 - 6.0 * p1 + 3.0 * p2
        c[3, j] = -p0 + 3.0 * p1 - 3.0 * p2 + p3
    c[0, 0] -= X0
    c[0, 1] -= X1
    # (c(t) - X) . c'(t): a quintic, coefficients from t^0 up
    poly = np.zeros(6)
    for j in range(2):
        for i in range(4):
            for k in range(1, 4):
                poly[i + k - 1] += c[i, j] * k * c[k, j]
    high = poly[::-1].copy()  # np.roots wants the leading coefficient first
    roots = np.roots(high.astype(np.complex128))
    best = math.inf
    for t in (0.0, 1.0):
        x = ((c[3, 0] * t + c[2, 0]) * t + c[1, 0]) * t + c[0, 0]
        y = ((c[3, 1] * t + c[2, 1]) * t + c[1, 1]) * t + c[0, 1]
        best = min(best, math.hypot(x, y))
    for r in roots:
        t = r.real
        if abs(r.imag) <= 1e-9 and 0.0 <= t <= 1.0:
            x = ((c[3, 0] * t + c[2, 0]) * t + c[1, 0]) * t + c[0, 0]
            y = ((c[3, 1] * t + c[2, 1]) * t + c[1, 1]) * t + c[0, 1]
            best = min(best, math.hypot(x, y))
    r0, r1 = X0 - P[0, 0], X1 - P[0, 1]
    along = max(0.0, -(r0 * a0 + r1 * a1))  # the ray runs backwards along a
    return min(best, math.hypot(r0 + along * a0, r1 + along * a1))


@numba.njit(cache=True, nogil=True)
def _brent(f_args, lo: float, hi: float, flo: float, fhi: float
           ) -> float:  # pragma: no cover - compiled
    """Root of ``_gap`` in [lo, hi] (signs of ``flo``/``fhi`` differ), Brent-Dekker."""
    a, b, fa, fb = lo, hi, flo, fhi
    c, fc = a, fa
    d = e = b - a
    for _ in range(200):
        if fb * fc > 0.0:
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 2.0 * _RTOL * abs(b) + 0.5 * _XTOL
        m = 0.5 * (c - b)
        if abs(m) <= tol or fb == 0.0:
            return b
        if abs(e) < tol or abs(fa) <= abs(fb):
            d = e = m  # bisection
        else:
            s = fb / fa
            if a == c:  # secant
                p = 2.0 * m * s
                q = 1.0 - s
            else:  # inverse quadratic interpolation
                q = fa / fc
                r = fb / fc
                p = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if p > 0.0:
                q = -q
            else:
                p = -p
            if 2.0 * p < min(3.0 * m * q - abs(tol * q), abs(e * q)):
                e = d
                d = p / q
            else:
                d = e = m
        a, fa = b, fb
        b += d if abs(d) > tol else (tol if m > 0.0 else -tol)
        fb = _gap(b, f_args)
    return b


@numba.njit(cache=True, nogil=True)
def _gap(p: float, f_args) -> float:  # pragma: no cover - compiled
    P, n0, n1, a0, a1, slack = f_args
    return _distance(p * n0, p * n1, P, a0, a1) - slack


@numba.njit(cache=True, nogil=True)
def _push_kernel(P: np.ndarray, n0: float, n1: float, lo: float,
                 slack: float) -> float:  # pragma: no cover - compiled
    args = (P, n0, n1, 1.0, 0.0, slack)
    hi = lo + slack
    fhi = _gap(hi, args)
    while fhi < 0.0:
        hi = lo + 2.0 * (hi - lo)
        fhi = _gap(hi, args)
    flo = _gap(lo, args)
    if flo >= 0.0:
        return lo
    return _brent(args, lo, hi, flo, fhi) * (1.0 + 1e-12)


def numeric_push(P: np.ndarray, phi: float, lo: float, slack: float) -> float:
    """Push (units of ``d``) putting the blend ``P`` (the first spiral (4, 2) of a unit
    blend at the origin, incoming direction (1, 0), turn ``phi`` rad) exactly ``slack``
    (units of ``d``) from the pushed vertex; ``lo`` is the apex push ``E(phi)``."""
    return unit_push(np.ascontiguousarray(P, dtype=float), math.cos(phi) - 1.0,
                     math.sin(phi), lo, slack)


def unit_push(P: np.ndarray, b0: float, b1: float, lo: float, slack: float) -> float:
    """:func:`numeric_push` given ``b - a`` = ``(b0, b1)`` (the outgoing minus the incoming
    unit direction; the push runs along it) and ``P`` a contiguous float64 (4, 2)."""
    norm = math.hypot(b0, b1)
    return float(_push_kernel(P, float(b0 / norm), float(b1 / norm), float(lo),
                              float(slack)))
