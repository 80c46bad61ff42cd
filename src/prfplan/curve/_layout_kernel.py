"""Compiled steps of the smooth layout's fixed point (:func:`prfplan.curve.smooth._layout`).

One round of the fixed point (directions -> blends -> pushes) is a handful of arithmetic
operations per vertex, which numpy spreads over some forty small-array calls.  These
kernels do the same operations vertex by vertex, in the same order, so they give the same
bits as the vectorised formulation they replace:

* :func:`geometry`: segment lengths and unit directions of the pushed polygon, and the
  cross and dot products of consecutive directions;
* :func:`blends`: blend factors ``K``/``E`` from the turn angles (closed-form joint value
  times the tabulated peak ratio, interpolated exactly as ``np.interp`` does), blend
  sizes, and the turns a push flipped or reversed;
* :func:`push`: the pushed-out vertex offsets, flagging the vertices whose slack exceeds
  the blend's radius of curvature (their push is the numeric root of
  :mod:`prfplan.curve._push_kernel`, filled in by the caller);
* :func:`advance`: the damped step towards the pushed vertices, with the divergence and
  convergence tests.

The turn angles themselves (``np.arctan2``) stay with numpy: its vectorised ``arctan2``
differs from the C library's in the last bit for a few percent of inputs.  ``np.hypot``
is the C library's ``hypot`` in both numpy and numba (Python's ``math.hypot`` is not).
The minimum/maximum follow numpy's rules (NaN propagates; of equal values the second).
The Python bodies run while numba is not set up (:func:`prfplan.jit.kernel_for`).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba.extending import register_jitable

__all__ = ["CONVERGED", "DIVERGED", "RUNNING", "advance", "blends", "cubic_terms", "geometry",
           "push", "spirals"]

#: :func:`advance` results
RUNNING, CONVERGED, DIVERGED = 0, 1, 2


@numba.njit(cache=True, nogil=True)
def geometry(V, u, L, cross, dot):  # pragma: no cover - compiled
    """Fill ``L`` (K-1,) segment lengths, ``u`` (K-1, 2) unit directions (a zero-length
    segment keeps its zero vector) and ``cross``/``dot`` (K-2,) of consecutive directions
    of the polygon ``V`` (K, 2)."""
    for i in range(V.shape[0] - 1):
        sx = V[i + 1, 0] - V[i, 0]
        sy = V[i + 1, 1] - V[i, 1]
        length = np.hypot(sx, sy)
        L[i] = length
        den = length if length > 0 else 1.0
        u[i, 0] = sx / den
        u[i, 1] = sy / den
    for i in range(V.shape[0] - 2):
        cross[i] = u[i, 0] * u[i + 1, 1] - u[i, 1] * u[i + 1, 0]
        dot[i] = u[i, 0] * u[i + 1, 0] + u[i, 1] * u[i + 1, 1]


@numba.njit(cache=True, nogil=True)
def blends(phi, L, cross, sigma, scale, fixed, R, consts, tphi, tratio, K, E, need, d,
           bad):  # noqa: C901  # pragma: no cover - compiled
    """Fill ``K``, ``E`` (the blend factors of the turn angles ``phi`` (K-2,) rad),
    ``need`` (blend sizes m the radius ``R`` asks; 0 at a fixed vertex that does not
    turn), ``d`` (the blend sizes that fit the segments ``L``) and ``bad`` (turns that
    flipped side against ``sigma``, unless fixed, or reversed); returns how many are bad.

    ``consts``: ``(joint-curvature constant, SPIRAL_Q, 1 + table head-room, collinear
    angle, U-turn angle limit)``; ``tphi``/``tratio``: the peak-ratio table."""
    c0, q, head, collinear, uturn = consts[0], consts[1], consts[2], consts[3], consts[4]
    n = phi.shape[0]
    last = tphi.shape[0] - 1
    nbad = 0
    for i in range(n):
        x = phi[i]
        half = 0.5 * x
        s = math.sin(half)
        c = math.cos(half)
        if x != x:  # np.interp: NaN in, NaN out
            ratio = x
        elif x < tphi[0]:
            ratio = tratio[0]
        elif x > tphi[last]:
            ratio = tratio[last]
        else:
            j = np.searchsorted(tphi, x, side="right") - 1
            if j >= last or tphi[j] == x:
                ratio = tratio[j]
            else:
                slope = (tratio[j + 1] - tratio[j]) / (tphi[j + 1] - tphi[j])
                ratio = slope * (x - tphi[j]) + tratio[j]
                if ratio != ratio:
                    ratio = slope * (x - tphi[j + 1]) + tratio[j + 1]
                    if ratio != ratio and tratio[j] == tratio[j + 1]:
                        ratio = tratio[j]
        K[i] = c0 * s / (c * c) * ratio * head
        E[i] = q * s
        need[i] = 0.0 if fixed[i] and x < collinear else K[i] * R
        flipped = sigma[i] * cross[i] < -1e-12 and not fixed[i]
        bad[i] = flipped or x > uturn
        if bad[i]:
            nbad += 1
    for i in range(n):
        want = need[i] * scale[i]
        before = need[i - 1] * scale[i - 1] if i > 0 else 0.0
        after = need[i + 1] * scale[i + 1] if i + 1 < n else 0.0
        left = L[i] - _nmin(before, 0.5 * L[i])
        right = L[i + 1] - _nmin(after, 0.5 * L[i + 1])
        d[i] = _nmax(_nmin(want, _nmin(left, right)), 0.0)
    return nbad


@register_jitable
def _nmin(a, b):
    """``np.minimum(a, b)``: NaN propagates, of equal values (0.0, -0.0) the second."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a < b else b


@register_jitable
def _nmax(a, b):
    """``np.maximum(a, b)``: NaN propagates, of equal values the second."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a > b else b


@numba.njit(cache=True, nogil=True)
def push(u, K, E, d, sigma, slack, fixed, p, nvec, numeric):  # pragma: no cover - compiled
    """Fill ``nvec`` (K-2, 2) (outward unit bisectors; for a nearly straight vertex the
    normal on the ``sigma`` side) and ``p`` (K-2,) (push m: ``E d + slack``, 0 at a fixed
    vertex, ``slack`` when the blend vanished), and flag in ``numeric`` the vertices
    whose slack exceeds the blend's radius of curvature (``p`` is theirs to fill; never
    a fixed vertex, whose slack is 0); returns how many are flagged."""
    count = 0
    for i in range(K.shape[0]):
        ax, ay = u[i, 0], u[i, 1]
        ox, oy = ax - u[i + 1, 0], ay - u[i + 1, 1]
        norm = np.hypot(ox, oy)
        if norm > 1e-12:
            nvec[i, 0] = ox / norm
            nvec[i, 1] = oy / norm
        else:
            nvec[i, 0] = sigma[i] * ay
            nvec[i, 1] = sigma[i] * -ax
        p[i] = E[i] * d[i] + slack[i]
        numeric[i] = False
        if fixed[i]:
            p[i] = 0.0
        elif slack[i] * K[i] > d[i] * (1.0 - 1e-12):  # slack beyond the radius
            if d[i] > 0:
                numeric[i] = True
                count += 1
            else:
                p[i] = slack[i]
    return count


@numba.njit(cache=True, nogil=True)
def advance(V, W, p, nvec, damped, tol, far):  # pragma: no cover - compiled
    """Move the interior vertices of ``V`` (K, 2) towards ``W + p nvec`` (all the way, or
    half way when ``damped``); :data:`DIVERGED` when a vertex is not finite or further
    than ``far`` (m) from its route point ``W``, :data:`CONVERGED` when no step exceeded
    ``tol`` (m), else :data:`RUNNING`."""
    biggest = 0.0
    for i in range(p.shape[0]):
        for c in range(2):
            step = (W[i + 1, c] + p[i] * nvec[i, c]) - V[i + 1, c]
            V[i + 1, c] += step if not damped else 0.5 * step
            a = abs(step)
            if a > biggest or a != a:
                biggest = a
    finite = True
    worst = 0.0
    for i in range(V.shape[0]):
        for c in range(2):
            v = V[i, c]
            if not math.isfinite(v):
                finite = False
            gap = abs(v - W[i, c])
            if gap > worst or gap != gap:
                worst = gap
    if not finite or worst > far:
        return DIVERGED
    if p.shape[0] == 0 or biggest <= tol:
        return CONVERGED
    return RUNNING


@numba.njit(cache=True, nogil=True)
def cubic_terms(P, t, cross, sp):  # pragma: no cover - compiled
    """Fill ``cross`` (n, m) (``|velocity x acceleration|``) and ``sp`` (n, m) (speed)
    of the cubics ``P`` (n, 4, 2) at parameters ``t`` (n, m), or (1, m) for the same
    ``m`` at every cubic, so that ``|curvature| = cross / sp**3`` (left to numpy, whose
    vectorised power is not the C library's); where the speed is not > 0, ``cross`` is
    0 and ``sp`` 1 (curvature 0)."""
    shared = t.shape[0] == 1
    for i in range(P.shape[0]):
        D = np.empty((3, 2))
        for k in range(3):
            for c in range(2):
                D[k, c] = P[i, k + 1, c] - P[i, k, c]
        DD = np.empty((2, 2))
        for k in range(2):
            for c in range(2):
                DD[k, c] = D[k + 1, c] - D[k, c]
        for j in range(t.shape[1]):
            tj = t[0, j] if shared else t[i, j]
            s = 1.0 - tj
            c0, c1, c2 = s * s, 2.0 * s * tj, tj * tj
            v0 = 3.0 * (c0 * D[0, 0] + c1 * D[1, 0] + c2 * D[2, 0])
            v1 = 3.0 * (c0 * D[0, 1] + c1 * D[1, 1] + c2 * D[2, 1])
            w0 = 6.0 * (s * DD[0, 0] + tj * DD[1, 0])
            w1 = 6.0 * (s * DD[0, 1] + tj * DD[1, 1])
            speed = np.hypot(v0, v1)
            if speed > 0.0:
                cross[i, j] = abs(v0 * w1 - v1 * w0)
                sp[i, j] = speed
            else:
                cross[i, j] = 0.0
                sp[i, j] = 1.0


@numba.njit(cache=True, nogil=True)
def spirals(W, a, b, d, g, q, B, E):  # pragma: no cover - compiled
    """Fill ``B`` and ``E`` (n, 4, 2) with the spiral pairs of
    :func:`prfplan.curve.smooth.blend_controls` (``g``/``q``: SPIRAL_G/SPIRAL_Q) at the
    vertices ``W`` (n, 2), unit directions ``a``/``b`` (n, 2), sizes ``d`` (n,)."""
    for i in range(W.shape[0]):
        for c in range(2):
            da = d[i] * a[i, c]
            db = d[i] * b[i, c]
            w = W[i, c]
            B[i, 0, c] = w - da
            B[i, 1, c] = w - (1.0 - g) * da
            B[i, 2, c] = w - q * da
            E[i, 1, c] = w + q * db
            E[i, 2, c] = w + (1.0 - g) * db
            E[i, 3, c] = w + db
            mid = 0.5 * (B[i, 2, c] + E[i, 1, c])
            B[i, 3, c] = mid
            E[i, 0, c] = mid
