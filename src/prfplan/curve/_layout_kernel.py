"""Compiled steps of the smooth curve (:mod:`prfplan.curve.smooth`).

One round of the layout's fixed point (directions -> blends -> pushes) is a handful of
arithmetic operations per vertex, which numpy spreads over some forty small-array calls.
These kernels do the same operations vertex by vertex, in the same order, so they give
the same bits as the vectorised formulation they replace:

* :func:`geometry`: segment lengths and unit directions of the pushed polygon, and the
  cross and dot products of consecutive directions;
* :func:`blends`: blend factors ``K``/``E`` from the turn angles (closed-form joint value
  times the tabulated peak ratio, interpolated exactly as ``np.interp`` does), blend
  sizes, and the turns a push flipped or reversed;
* :func:`push`: the pushed-out vertex offsets, flagging the vertices whose slack exceeds
  the blend's radius of curvature (their push is the numeric root of
  :mod:`prfplan.curve._push_kernel`, filled in by the caller);
* :func:`advance`: the damped step towards the pushed vertices, with the divergence and
  convergence tests;
* :func:`layout_step` (with :func:`turns` and :func:`layout_advance`): a whole round,
  blends, pushes, step and the new turns, in one call on the per-vertex rows ``T`` and
  the polygon work array ``G`` (few arguments: numba's dispatch costs per argument);
* :func:`build`: the pieces of a layout (spirals and segments) into one array;
* :func:`curvature_peaks`: the curvature's grid-and-zoom maximum, every step's peak in
  one call (:func:`zoom`: one step, for the peaks it cannot be sure of);
  :func:`line_and_cubic_sums`: the sums of the arc length; :func:`route_terms` and
  :func:`route_checks`: the cleaning of a route.

The turn angles themselves (``np.arctan2``) and the curvature's ``speed**3`` stay with
numpy, between the calls: its vectorised ``arctan2`` and power differ from the C
library's in the last bit for a few percent of inputs.  (A peak needs only the order of
the curvatures: :func:`curvature_peaks` chooses it from estimates when no other value
comes within 1e-14 of it, and numpy's power gives the chosen values.)  ``np.hypot`` is
the C library's ``hypot`` in both numpy and numba (Python's ``math.hypot`` is not).  The
minimum/maximum follow numpy's rules (NaN propagates; of equal values the second).  The
bodies are :func:`~numba.extending.register_jitable` functions, compiled into each kernel
that calls them; the Python bodies (``kernel.py_func``) run while numba is not set up
(:func:`prfplan.jit.kernel_for`).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba.extending import register_jitable

from prfplan.curve.fused import _planar_metrics

__all__ = ["CONVERGED", "DIVERGED", "FLIPPED", "G_L", "G_NVEC", "G_U", "G_V", "G_W",
           "NUMERIC_PUSH", "P_CONSTS", "P_FAR", "P_R", "P_TOL", "RUNNING", "advance", "blends",
           "build", "cubic_terms", "curvature_peaks", "gauss_curvature", "geometry",
           "layout_advance", "layout_step", "line_and_cubic_sums", "push", "route_checks",
           "route_terms", "sides", "spirals", "turns", "zoom"]

#: :func:`advance` results
RUNNING, CONVERGED, DIVERGED = 0, 1, 2


@register_jitable
def _geometry(V, u, L, cross, dot):  # pragma: no cover - compiled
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


@register_jitable
def _blends(phi, L, cross, sigma, scale, fixed, R, consts, tphi, tratio, K, E, need, d,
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


@register_jitable
def _push(u, K, E, d, sigma, slack, fixed, p, nvec, numeric):  # pragma: no cover - compiled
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


@register_jitable
def _advance(V, W, p, nvec, damped, tol, far):  # pragma: no cover - compiled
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


@register_jitable
def _cubic_terms(P, t, cross, sp):  # pragma: no cover - compiled
    """Fill ``cross`` (n, m) (``|velocity x acceleration|``) and ``sp`` (n, m) (speed)
    of the cubics ``P`` (n, 4, 2) at parameters ``t`` (n, m), or (1, m) for the same
    ``m`` at every cubic, so that ``|curvature| = cross / sp**3`` (left to numpy, whose
    vectorised power is not the C library's); where the speed is not > 0, ``cross`` is
    0 and ``sp`` 1 (curvature 0)."""
    shared = t.shape[0] == 1
    for i in range(P.shape[0]):
        _cubic_row(P, i, t[0] if shared else t[i], cross[i], sp[i])


@register_jitable
def _cubic_row(P, i, t, cross, sp):  # pragma: no cover - compiled
    """:func:`cubic_terms` of the cubic ``P[i]`` at the parameters ``t`` (m,), into
    ``cross`` and ``sp`` (m,)."""
    D, DD = _differences(P, i)
    for j in range(t.shape[0]):
        cross[j], sp[j] = _terms_at(D, DD, t[j])


@register_jitable
def _differences(P, i):  # pragma: no cover - compiled
    """The first (3, 2) and second (2, 2) differences of the control points of ``P[i]``."""
    D = np.empty((3, 2))
    for k in range(3):
        for c in range(2):
            D[k, c] = P[i, k + 1, c] - P[i, k, c]
    DD = np.empty((2, 2))
    for k in range(2):
        for c in range(2):
            DD[k, c] = D[k + 1, c] - D[k, c]
    return D, DD


@register_jitable
def _hodographs(D, DD, tj):  # pragma: no cover - compiled
    """Velocity ``(v0, v1)`` and acceleration ``(w0, w1)`` of the cubic with differences
    ``D``/``DD`` (:func:`_differences`) at the parameter ``tj``."""
    s = 1.0 - tj
    c0, c1, c2 = s * s, 2.0 * s * tj, tj * tj
    v0 = 3.0 * (c0 * D[0, 0] + c1 * D[1, 0] + c2 * D[2, 0])
    v1 = 3.0 * (c0 * D[0, 1] + c1 * D[1, 1] + c2 * D[2, 1])
    w0 = 6.0 * (s * DD[0, 0] + tj * DD[1, 0])
    w1 = 6.0 * (s * DD[0, 1] + tj * DD[1, 1])
    return v0, v1, w0, w1


@register_jitable
def _terms_at(D, DD, tj):  # pragma: no cover - compiled
    """``(cross, speed)`` of :func:`cubic_terms` at the parameter ``tj`` (0 and 1 where
    the speed is not > 0)."""
    v0, v1, w0, w1 = _hodographs(D, DD, tj)
    speed = np.hypot(v0, v1)
    if speed > 0.0:
        return abs(v0 * w1 - v1 * w0), speed
    return 0.0, 1.0


@register_jitable
def _spirals(W, a, b, d, g, q, B, E):  # pragma: no cover - compiled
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


# --------------------------------------------------------------------------- whole rounds

#: rows of the per-vertex work array ``T`` (rows, K-2) of :func:`layout_step`: turn angle
#: rad, cross / |cross| / dot of consecutive directions, blend factors, blend sizes asked
#: and used m, push m, and the state's side, slack m and blend scale
PHI, CROSS, ABS_CROSS, DOT, KF, EF, NEED, SIZE, PUSH, SIGMA, SLACK, SCALE = range(12)
ROWS = 12
#: rows of the per-vertex flags ``flags`` (3, K-2): fixed, bad (flipped or reversed),
#: numeric push wanted
FIXED, BAD, NUMERIC = range(3)
#: :func:`layout_step` results besides RUNNING, CONVERGED, DIVERGED
FLIPPED, NUMERIC_PUSH = 3, 4


#: planes of the polygon work array ``G`` (5, K, 2) of :func:`layout_step`: the pushed
#: vertices ``V`` (moved in place), the route points ``W``, the unit directions ``u``
#: (first K-1 rows), the push directions (first K-2 rows), the segment lengths (first
#: K-1 rows, column 0)
G_V, G_W, G_U, G_NVEC, G_L = range(5)
#: entries of ``params`` (8,) of :func:`layout_step`: the radius ``R`` m, the tolerance
#: and the far limit m of :func:`advance`, then the five constants of :func:`blends`
P_R, P_TOL, P_FAR, P_CONSTS = 0, 1, 2, 3


@register_jitable
def _views(G):  # pragma: no cover - compiled
    """``(V, W, u, L, nvec)`` of the polygon work array ``G`` (see :data:`G_V`)."""
    k = G.shape[1]
    return G[G_V], G[G_W], G[G_U, :k - 1], G[G_L, :k - 1, 0], G[G_NVEC, :k - 2]


@register_jitable
def _turns_of(V, u, L, T):  # pragma: no cover - compiled
    """:func:`geometry` of ``V`` into ``u``, ``L`` and ``T``'s CROSS and DOT rows, and
    ``|cross|`` into ABS_CROSS (the caller's ``np.arctan2`` reads it)."""
    _geometry(V, u, L, T[CROSS], T[DOT])
    for i in range(T.shape[1]):
        T[ABS_CROSS, i] = abs(T[CROSS, i])


@register_jitable
def _turns(G, T):  # pragma: no cover - compiled
    """:func:`_turns_of` the polygon of the work array ``G``."""
    V, _W, u, L, _nvec = _views(G)
    _turns_of(V, u, L, T)


@register_jitable
def _advance_turns(V, W, u, L, nvec, T, damped, tol, far):  # pragma: no cover - compiled
    """:func:`advance`, then (unless it diverged) :func:`_turns_of` of the moved polygon."""
    status = _advance(V, W, T[PUSH], nvec, damped, tol, far)
    if status != DIVERGED:
        _turns_of(V, u, L, T)
    return status


@register_jitable
def _layout_step(G, T, flags, table, params, damped, finish):  # pragma: no cover - compiled
    """One round of the layout's fixed point from the turn angles in ``T[PHI]``:
    :func:`blends` (:data:`FLIPPED` when a turn flipped or reversed), then unless
    ``finish`` (:data:`CONVERGED` at once) :func:`push` (:data:`NUMERIC_PUSH` when some
    push is the caller's to fill in, see :func:`layout_advance`) and
    :func:`layout_advance`.  ``G``: the polygon work array (:data:`G_V`); ``table``
    (2, m): the turn angles and peak ratios of the blend factors' table; ``params``: see
    :data:`P_R` (a few arrays, not a dozen: each argument costs the call some time)."""
    V, W, u, L, nvec = _views(G)
    nbad = _blends(T[PHI], L, T[CROSS], T[SIGMA], T[SCALE], flags[FIXED], params[P_R],
                   params[P_CONSTS:], table[0], table[1], T[KF], T[EF], T[NEED], T[SIZE],
                   flags[BAD])
    if nbad > 0:
        return FLIPPED
    if finish:
        return CONVERGED
    if _push(u, T[KF], T[EF], T[SIZE], T[SIGMA], T[SLACK], flags[FIXED], T[PUSH], nvec,
             flags[NUMERIC]) > 0:
        return NUMERIC_PUSH
    return _advance_turns(V, W, u, L, nvec, T, damped, params[P_TOL], params[P_FAR])


@register_jitable
def _layout_advance(G, T, params, damped):  # pragma: no cover - compiled
    """The rest of :func:`layout_step` after :data:`NUMERIC_PUSH` (the caller filled in
    those pushes): :func:`advance` and the moved polygon's turns."""
    V, W, u, L, nvec = _views(G)
    return _advance_turns(V, W, u, L, nvec, T, damped, params[P_TOL], params[P_FAR])


@register_jitable
def _argmax(row):  # pragma: no cover - compiled
    """``np.argmax`` of a float row: the first maximum, or the first NaN."""
    j = 0
    best = row[0]
    if best != best:
        return 0
    for q in range(1, row.shape[0]):
        v = row[q]
        if not v <= best:
            best = v
            j = q
            if best != best:
                break
    return j


@register_jitable
def _zoom(P, k, t, best, centre, h, offsets, tt, cross, sp):  # pragma: no cover - compiled
    """One step of :func:`prfplan.curve.smooth._max_abs_curvature`: for each cubic ``i``,
    ``best[i] = np.maximum(best[i], k[i, j])`` and ``centre[i] = t[i, j]`` (``t`` (n, m),
    or (1, m) shared) at ``j = argmax(k[i])``; then, when ``h > 0``, the next parameters
    ``tt[i] = clip(centre[i] + h * offsets, 0, 1)`` and their :func:`cubic_terms`
    (``tt`` may be ``t``: a row is read before it is written)."""
    shared = t.shape[0] == 1
    for i in range(P.shape[0]):
        j = _argmax(k[i])
        best[i] = _nmax(best[i], k[i, j])
        centre[i] = t[0, j] if shared else t[i, j]
        if h > 0.0:
            for q in range(offsets.shape[0]):
                tt[i, q] = _nmin(_nmax(centre[i] + h * offsets[q], 0.0), 1.0)
            _cubic_row(P, i, tt[i], cross[i], sp[i])


@register_jitable
def _estimates(D, DD, t, m, est):  # pragma: no cover - compiled
    """``est[:m]``: the curvature ``|v x w| / |v|**3`` of the cubic with differences
    ``D``/``DD`` at the parameters ``t[:m]``, cheaply (the square root of the squared
    speed, one division: within about 5 ulp of the exact value, as numpy's
    ``cross / hypot**3`` is within about 4); -1 where the speed is outside [1e-100,
    1e100] or the estimate above 1e300 or NaN (no estimate: numpy's division might
    overflow).  A loop without branches (the
    compiler vectorises it), then the checks."""
    d00, d01, d10, d11, d20, d21 = D[0, 0], D[0, 1], D[1, 0], D[1, 1], D[2, 0], D[2, 1]
    e00, e01, e10, e11 = DD[0, 0], DD[0, 1], DD[1, 0], DD[1, 1]
    for q in range(m):
        tj = t[q]
        s = 1.0 - tj
        c0, c1, c2 = s * s, 2.0 * s * tj, tj * tj
        v0 = 3.0 * (c0 * d00 + c1 * d10 + c2 * d20)
        v1 = 3.0 * (c0 * d01 + c1 * d11 + c2 * d21)
        w0 = 6.0 * (s * e00 + tj * e10)
        w1 = 6.0 * (s * e01 + tj * e11)
        s2 = v0 * v0 + v1 * v1
        den = s2 * math.sqrt(s2)
        est[q] = abs(v0 * w1 - v1 * w0) / (den if den > 0.0 else 1.0)
        est[m + q] = s2
    for q in range(m):
        if not (1e-200 <= est[m + q] <= 1e200 and est[q] <= 1e300):  # NaN fails too
            est[q] = -1.0


@register_jitable
def _peak(est, t, m, tol):  # pragma: no cover - compiled
    """The index of numpy's ``argmax(cross / sp**3)`` over the ``m`` parameters ``t``,
    from the estimates ``est`` (:func:`_estimates`): their first maximum, when the value
    at every other parameter is below it by more than the relative ``tol`` (far beyond
    the few ulp either may be off), else -1 (also when some estimate is missing).  Equal
    parameters (clipped to an end) give equal values: numpy's first is the first."""
    j = 0
    top = -1.0
    for q in range(m):
        if est[q] < 0.0:
            return -1
        if est[q] > top:
            top = est[q]
            j = q
    if top == 0.0:  # every value is 0: numpy's first
        return 0
    floor = top * (1.0 - tol)
    for q in range(m):
        if q != j and est[q] >= floor and t[q] != t[j]:
            return -1
    return j


@register_jitable
def _curvature_peaks(P, grid, offsets, h, zooms, tol, cross_at, sp_at,
                     certain):  # pragma: no cover - compiled
    """All the steps of :func:`zoom` for every cubic ``P[i]`` (n, 4, 2): the grid ``grid``
    (m0,), then ``zooms`` zooms of ``offsets`` (m,) around the peak, the first of half-width
    ``2 h``, each next one 8 times narrower.  Into ``cross_at``/``sp_at`` (n, zooms + m):
    the :func:`cubic_terms` of the peaks (:func:`_peak`) of the grid and of every zoom
    but the last, then those of all the last zoom's parameters (only its maximum counts),
    for numpy's ``cross / sp**3``; ``certain[i]`` False (the caller takes the
    step-by-step zooms for that cubic, and its row is 0 curvature) when one of its peaks
    is not certain.  Returns how many are not."""
    m0, m = grid.shape[0], offsets.shape[0]
    est = np.empty(2 * max(m0, m))  # the estimates, then the squared speeds
    tt = np.empty(m)
    uncertain = 0
    for i in range(P.shape[0]):
        D, DD = _differences(P, i)
        _estimates(D, DD, grid, m0, est)
        j = _peak(est, grid, m0, tol)
        centre = grid[j]
        step = h
        for z in range(zooms):
            if j < 0:
                break
            cross_at[i, z], sp_at[i, z] = _terms_at(D, DD, centre)
            for q in range(m):
                tt[q] = _nmin(_nmax(centre + step * offsets[q], 0.0), 1.0)
            if z + 1 < zooms:
                _estimates(D, DD, tt, m, est)
                j = _peak(est, tt, m, tol)
                centre = tt[j]
                step = step * (4.0 / 32.0)
        certain[i] = j >= 0
        if certain[i]:
            for q in range(m):
                cross, sp = _terms_at(D, DD, tt[q])
                cross_at[i, zooms + q], sp_at[i, zooms + q] = cross, sp
                if not (1e-100 <= sp <= 1e100 and cross / (sp * sp * sp) <= 1e300):
                    certain[i] = False
        if not certain[i]:
            uncertain += 1
            for q in range(zooms + m):
                cross_at[i, q], sp_at[i, q] = 0.0, 1.0
    return uncertain


@register_jitable
def _line_and_cubic_sums(flat, off, c0, c1, c2, columns):  # pragma: no cover - compiled
    """Arc-length sums of the pieces ``flat[off[p]:off[p + 1]]`` of
    :func:`prfplan.curve.smooth._lengths`: returns the segments' lengths summed in
    order (as Python's ``sum`` adds them), and sets ``columns`` to the cubics' speeds at the
    Gauss-Legendre nodes (``c0``/``c1``/``c2``: the hodograph's Bernstein weights at them)
    summed cubic after cubic (as numpy's sum over the first axis adds the rows); returns
    ``(line sum m, number of cubics)``."""
    total = 0.0
    cubics = 0
    for p in range(off.shape[0] - 1):
        a = off[p]
        if off[p + 1] - a == 2:
            total += np.hypot(flat[a + 1, 0] - flat[a, 0], flat[a + 1, 1] - flat[a, 1])
        else:
            d0x, d0y = 3.0 * (flat[a + 1, 0] - flat[a, 0]), 3.0 * (flat[a + 1, 1] - flat[a, 1])
            d1x, d1y = (3.0 * (flat[a + 2, 0] - flat[a + 1, 0]),
                        3.0 * (flat[a + 2, 1] - flat[a + 1, 1]))
            d2x, d2y = (3.0 * (flat[a + 3, 0] - flat[a + 2, 0]),
                        3.0 * (flat[a + 3, 1] - flat[a + 2, 1]))
            for j in range(columns.shape[0]):
                vx = c0[j] * d0x + c1[j] * d1x + c2[j] * d2x
                vy = c0[j] * d0y + c1[j] * d1y + c2[j] * d2y
                speed = np.hypot(vx, vy)
                columns[j] = speed if cubics == 0 else columns[j] + speed
            cubics += 1
    return total, cubics


@register_jitable
def _route_terms(P, eps, length, abs_cross, dot):  # pragma: no cover - compiled
    """For :func:`prfplan.curve.smooth._clean`: the segment lengths ``length`` (K-1,) of
    the route ``P`` (K, 2), and ``|cross|``/``dot`` (K-2,) of consecutive unit
    directions (``seg / length``, as numpy divides); returns whether every segment is
    longer than ``eps`` (the directions of the others are not used)."""
    apart = True
    for i in range(P.shape[0] - 1):
        sx = P[i + 1, 0] - P[i, 0]
        sy = P[i + 1, 1] - P[i, 1]
        L = np.hypot(sx, sy)
        length[i] = L
        if not L > eps:
            apart = False
    for i in range(P.shape[0] - 2):
        den0 = length[i] if length[i] > 0.0 else 1.0
        den1 = length[i + 1] if length[i + 1] > 0.0 else 1.0
        ax, ay = (P[i + 1, 0] - P[i, 0]) / den0, (P[i + 1, 1] - P[i, 1]) / den0
        bx, by = (P[i + 2, 0] - P[i + 1, 0]) / den1, (P[i + 2, 1] - P[i + 1, 1]) / den1
        abs_cross[i] = abs(ax * by - ay * bx)
        dot[i] = ax * bx + ay * by
    return apart


@register_jitable
def _sides(W, sigma):  # pragma: no cover - compiled
    """``sigma`` (K-2,) = ``np.sign`` of the cross products of consecutive segments of
    ``W`` (K, 2): +1 left turn, -1 right turn (0 straight, NaN propagates)."""
    for i in range(W.shape[0] - 2):
        x = ((W[i + 1, 0] - W[i, 0]) * (W[i + 2, 1] - W[i + 1, 1])
             - (W[i + 1, 1] - W[i, 1]) * (W[i + 2, 0] - W[i + 1, 0]))
        sigma[i] = 1.0 if x > 0.0 else (-1.0 if x < 0.0 else (0.0 if x == 0.0 else x))


@register_jitable
def _route_checks(phi, fixed, collinear, uturn):  # pragma: no cover - compiled
    """``(first turn above uturn, first turn below collinear at a point not fixed)``
    among the turn angles ``phi`` (K-2,) rad of a route with flags ``fixed`` (K,), each
    -1 when there is none (0-based among the interior points)."""
    for i in range(phi.shape[0]):
        if phi[i] > uturn:
            return i, -1
    for i in range(phi.shape[0]):
        if phi[i] < collinear and not fixed[i + 1]:
            return -1, i
    return -1, -1


@register_jitable
def _copy_rows(src, dst, m):  # pragma: no cover - compiled
    """Copy the rows of ``src`` (r, 2) into ``dst`` from row ``m``; returns ``m + r``."""
    for r in range(src.shape[0]):
        dst[m + r, 0] = src[r, 0]
        dst[m + r, 1] = src[r, 1]
    return m + src.shape[0]


@register_jitable
def _build(V, u, d, eps, g, q, B, E, flat, off, owners, cubics):  # pragma: no cover
    """The pieces of :func:`prfplan.curve.smooth._build` for the pushed polygon ``V``
    (K, 2) with directions ``u`` and blend sizes ``d``: the spirals (:func:`spirals`,
    into ``B``/``E`` (K-2, 4, 2)), then piece ``p``'s control points into
    ``flat[off[p]:off[p + 1]]`` and its owner ``(0, segment)``/``(1, vertex)`` into
    ``owners[p]``, and the cubic pieces' control points, in order, also into ``cubics``
    (2 (K-2), 4, 2); returns the numbers of pieces and of cubics."""
    k = V.shape[0]
    _spirals(V[1:-1], u[:-1], u[1:], d, g, q, B, E)
    m = 0
    count = 0
    nc = 0
    off[0] = 0
    sx, sy = V[0, 0], V[0, 1]
    for i in range(k - 1):
        blend = i + 1 < k - 1 and d[i] > 0
        ex, ey = (B[i, 0, 0], B[i, 0, 1]) if blend else (V[i + 1, 0], V[i + 1, 1])
        apart = np.hypot(ex - sx, ey - sy) > eps
        if apart:
            flat[m, 0], flat[m, 1], flat[m + 1, 0], flat[m + 1, 1] = sx, sy, ex, ey
            m += 2
            owners[count, 0], owners[count, 1] = 0, i
            count += 1
            off[count] = m
        elif blend:
            B[i, 0, 0], B[i, 0, 1] = sx, sy  # the segment vanished: join exactly
        if blend:
            for piece in (B[i], E[i]):
                m = _copy_rows(piece, flat, m)
                _copy_rows(piece, cubics[nc], 0)
                nc += 1
                owners[count, 0], owners[count, 1] = 1, i + 1
                count += 1
                off[count] = m
            sx, sy = E[i, 3, 0], E[i, 3, 1]
        elif apart:  # a vertex without a blend (a fixed one)
            sx, sy = ex, ey
    if count > 0 and owners[count - 1, 0] == 1:
        flat[m - 1, 0], flat[m - 1, 1] = V[k - 1, 0], V[k - 1, 1]
        cubics[nc - 1, 3, 0], cubics[nc - 1, 3, 1] = V[k - 1, 0], V[k - 1, 1]
    if count == 0:  # start == goal to within eps cannot happen after cleaning
        flat[0, 0], flat[0, 1], flat[1, 0], flat[1, 1] = V[0, 0], V[0, 1], V[k - 1, 0], V[k - 1, 1]
        owners[0, 0], owners[0, 1] = 0, 0
        count, off[1] = 1, 2
    return count, nc


@numba.njit(cache=True, nogil=True)
def gauss_curvature(cubics, glx, glw):  # pragma: no cover - compiled
    """The greatest :func:`prfplan.curve.bcprf.piece_metrics` curvature (1/m) of the cubics
    ``cubics`` (n, 4, 2), 0.0 for none: each one's from
    :func:`prfplan.curve.fused._planar_metrics` (the same nodes, weights, hodographs and
    sums, so the same number) on ``max(4, (3 + 1) // 2)`` panels of the Gauss-Legendre
    rule ``glx``/``glw``; none is negative or NaN."""
    best = 0.0
    for k in range(cubics.shape[0]):
        kappa = _planar_metrics(cubics[k], 4, glx, glw)[1]
        if kappa > best:
            best = kappa
    return best


_jit = numba.njit(cache=True, nogil=True)
geometry = _jit(_geometry)
blends = _jit(_blends)
push = _jit(_push)
advance = _jit(_advance)
cubic_terms = _jit(_cubic_terms)
spirals = _jit(_spirals)
turns = _jit(_turns)
layout_step = _jit(_layout_step)
layout_advance = _jit(_layout_advance)
zoom = _jit(_zoom)
# numpy's error model: a division by zero is not checked, so the estimates' loop vectorises
curvature_peaks = numba.njit(cache=True, nogil=True, error_model="numpy")(_curvature_peaks)
line_and_cubic_sums = _jit(_line_and_cubic_sums)
build = _jit(_build)
route_terms = _jit(_route_terms)
route_checks = _jit(_route_checks)
sides = _jit(_sides)
