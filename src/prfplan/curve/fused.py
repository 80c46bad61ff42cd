"""BC-PRF certification of a whole leg in one compiled call, for an occupancy checker.

:func:`fit_curve_occupancy` returns exactly what :func:`prfplan.curve.bcprf.fit_curve`
returns for the verdict ``checker.verdict(points, required, deviation)`` and the
rejecter ``checker.collides_at(points, required)`` of an
:class:`~prfplan.curve.occupancy.OccupancyChecker` -- the same pieces, splits, sample
points, clearances and flags, bit for bit -- but the split recursion runs inside one numba
kernel instead of one Python round trip (curve object, sampling, probe, coarse and fine
evaluation, checker query) per piece.  It makes the numbers the Python path makes
(:func:`~prfplan.curve.bcprf._sampling_kernel`, the Bezier evaluation of
:func:`~prfplan.curve.bezier._eval_kernel` -- here two points' sums stepped together,
:func:`_evaluate_pairs`, the same operations in the same order -- and the checker's
segment query), in the same order.  Seven shortcuts skip work whose outcome is already
known, so they change no answer (the tests compare every field):

* a segment or point with no blocked cell near its bounding box (one summed-area lookup,
  :func:`_far`) cannot lower the least distance found so far nor touch the interior, so
  its exact query is skipped, and the other queries search no farther than that distance;
* a piece that is split when rejected stops checking at the first segment that proves a
  collision (its clearance is thrown away);
* only the least clearance of the kept pieces is returned, so a piece's search starts at
  the distance that could still lower it or decide its verdict (:func:`_search_cap`);
* a split fit of a curve that one of the last few unsplit fits rejected does not
  certify that whole curve again (:func:`_rejected_before`);
* a piece that is split when rejected is certified before its coarse points are
  tested, and a certified margin proves them clear (:func:`_coarse_clear`);
* such a piece of many samples tests its segments coarse to fine, and only the two ends
  of each segment of the first round (every 16th) are evaluated before it: a collision
  found there ends the evaluation too; a rejected piece's points are not returned
  (:func:`_verdict_split`);
* a verdict tests every 16th segment first, then the ones halfway between, and so on
  (:func:`_verdict`): the least distance and the interior flag do not depend on the
  order, and a small distance found early lets the summed-area test skip more segments.

It also computes, in the same call, each piece's ``(arc length m, max |curvature| 1/m)``
(:func:`~prfplan.curve.bcprf.piece_metrics`, the same numbers) when every piece was
certified and ``shapes`` is asked: :attr:`CurveFit.shapes`, which the planner's metrics
read instead of recomputing them (a smooth plan, which reads them only when its smooth
curve fails, does not ask).

Before numba is set up in the process (:mod:`prfplan.jit`: small problems run the kernels'
Python bodies) the Python path is used, so the numbers never depend on which ran.
"""

from __future__ import annotations

import math
import weakref

import numba
import numpy as np

from prfplan.curve.bcprf import (
    PROBE_STRIDE,
    CurveFit,
    _compiled,
    _metric_terms,
    _sampling_kernel,
    fit_curve,
)
from prfplan.curve.bezier import (
    _GL_W,
    _GL_X,
    PARALLEL_SAMPLES,
    WINDOW_TOL,
    _eval_kernel,
    _speed_curvature_kernel,
    trusted_curve,
)
from prfplan.curve.occupancy import _TOL, OccupancyChecker, _far_box, _query

__all__ = ["certify_rows_occupancy", "fit_curve_occupancy"]

# --------------------------------------------------------------------------- kernels


@numba.njit(cache=True, nogil=True)
def _unit_grid(samples):  # pragma: no cover - compiled
    """``np.linspace(0, 1, samples)`` (the same numbers: ``k * (1 / (samples - 1))``, the
    last exactly 1)."""
    ts = np.empty(samples)
    if samples == 1:
        ts[0] = 0.0
        return ts
    step = 1.0 / (samples - 1)
    for k in range(samples):
        ts[k] = k * step
    ts[samples - 1] = 1.0
    return ts


@numba.njit(cache=True, nogil=True)
def _ratio_tables(N):  # pragma: no cover - compiled
    """``(up, down)``: ``up[k] = C(N, k+1) / C(N, k)``, ``down[k] = C(N, k-1) / C(N, k)``,
    the ratios of :func:`~prfplan.curve.bezier._eval_kernel` (the same divisions)."""
    up = np.empty(max(N, 1))
    down = np.empty(N + 1)
    for k in range(N):
        up[k] = (N - k) / (k + 1.0)
    for k in range(1, N + 1):
        down[k] = k / (N - k + 1.0)
    return up, down


@numba.njit(cache=True, nogil=True)
def _evaluate_pairs(A, ts, out_a, B, ss, out_b):  # noqa: C901 - pragma: no cover
    """``_eval_kernel(A, ts, WINDOW_TOL, out_a)`` and ``_eval_kernel(B, ss, WINDOW_TOL,
    out_b)`` of two planar curves (``ts``, ``ss`` of one length), a point of each at a time.

    A point's weighted sums are chains of dependent multiplications and additions; two
    points' chains stepped together run in about the time of one.  Each number is made by
    the kernel's operations in its order, so the points are the kernel's, bit for bit.
    The weight indices are unsigned (numba then adds no negative-index wrap-around to
    the loops' array reads)."""
    N = A.shape[0] - 1
    M = B.shape[0] - 1
    aup, adown = _ratio_tables(N)
    bup, bdown = _ratio_tables(M)
    top_a = np.uint64(N)
    top_b = np.uint64(M)
    one = np.uint64(1)
    zero = np.uint64(0)
    for i in range(ts.shape[0]):
        t = ts[i]
        s = ss[i]
        # the ends (and a degree-0 curve) are control points, as in the kernel
        fixed_a = N == 0 or t == 0.0 or t == 1.0
        fixed_b = M == 0 or s == 0.0 or s == 1.0
        qa = qia = qb = qib = 1.0
        ma = N if (N > 0 and t == 1.0) else 0
        mb = M if (M > 0 and s == 1.0) else 0
        if not fixed_a:
            u = 1.0 - t
            qa = t / u
            qia = u / t
            ma = min(int((N + 1) * t), N)
        if not fixed_b:
            u = 1.0 - s
            qb = s / u
            qib = u / s
            mb = min(int((M + 1) * s), M)
        xa = A[ma, 0]
        ya = A[ma, 1]
        xb = B[mb, 0]
        yb = B[mb, 1]
        swa = 1.0
        swb = 1.0
        wa = 1.0
        wb = 1.0
        ka = np.uint64(ma)
        kb = np.uint64(mb)
        run_a = not fixed_a and ka < top_a
        run_b = not fixed_b and kb < top_b
        while run_a and run_b:  # upwards from the modes
            wa *= aup[ka] * qa
            wb *= bup[kb] * qb
            ka += one
            kb += one
            swa += wa
            swb += wb
            xa += wa * A[ka, 0]
            xb += wb * B[kb, 0]
            ya += wa * A[ka, 1]
            yb += wb * B[kb, 1]
            run_a = ka < top_a and not wa < WINDOW_TOL
            run_b = kb < top_b and not wb < WINDOW_TOL
        while run_a:
            wa *= aup[ka] * qa
            ka += one
            swa += wa
            xa += wa * A[ka, 0]
            ya += wa * A[ka, 1]
            run_a = ka < top_a and not wa < WINDOW_TOL
        while run_b:
            wb *= bup[kb] * qb
            kb += one
            swb += wb
            xb += wb * B[kb, 0]
            yb += wb * B[kb, 1]
            run_b = kb < top_b and not wb < WINDOW_TOL
        wa = 1.0
        wb = 1.0
        ka = np.uint64(ma)
        kb = np.uint64(mb)
        run_a = not fixed_a and ka > zero
        run_b = not fixed_b and kb > zero
        while run_a and run_b:  # downwards
            wa *= adown[ka] * qia
            wb *= bdown[kb] * qib
            ka -= one
            kb -= one
            swa += wa
            swb += wb
            xa += wa * A[ka, 0]
            xb += wb * B[kb, 0]
            ya += wa * A[ka, 1]
            yb += wb * B[kb, 1]
            run_a = ka > zero and not wa < WINDOW_TOL
            run_b = kb > zero and not wb < WINDOW_TOL
        while run_a:
            wa *= adown[ka] * qia
            ka -= one
            swa += wa
            xa += wa * A[ka, 0]
            ya += wa * A[ka, 1]
            run_a = ka > zero and not wa < WINDOW_TOL
        while run_b:
            wb *= bdown[kb] * qib
            kb -= one
            swb += wb
            xb += wb * B[kb, 0]
            yb += wb * B[kb, 1]
            run_b = kb > zero and not wb < WINDOW_TOL
        if fixed_a:
            out_a[i, 0] = xa
            out_a[i, 1] = ya
        else:
            out_a[i, 0] = xa / swa
            out_a[i, 1] = ya / swa
        if fixed_b:
            out_b[i, 0] = xb
            out_b[i, 1] = yb
        else:
            out_b[i, 0] = xb / swb
            out_b[i, 1] = yb / swb


@numba.njit(cache=True, nogil=True)
def _evaluate_into(P, ts, out):  # pragma: no cover - compiled
    """``_eval_kernel(P, ts, WINDOW_TOL, out)`` of a planar ``P``: the same points, two
    parameters at a time (:func:`_evaluate_pairs`)."""
    S = ts.shape[0]
    half = S // 2
    if half:
        _evaluate_pairs(P, ts[0:2 * half:2], out[0:2 * half:2], P, ts[1:2 * half:2],
                        out[1:2 * half:2])
    if S % 2:
        _eval_kernel(P, ts[S - 1:], WINDOW_TOL, out[S - 1:])


@numba.njit(cache=True, nogil=True)
def _evaluate(P, ts):  # pragma: no cover - compiled
    """:func:`_evaluate_into` a new ``(len(ts), 2)`` array."""
    out = np.empty((ts.shape[0], 2))
    _evaluate_into(P, ts, out)
    return out


@numba.njit(cache=True, nogil=True)
def _far(ax, ay, bx, by, r, sat, ox, oy, c, outside):  # pragma: no cover - compiled
    """True when no blocked square (nor, ``outside``, the outside region) comes within
    ``r`` (m) of the bounding box of the segment ``a``-``b``
    (:func:`prfplan.curve.occupancy._far_box` of that box): every blocked square is then
    farther than ``r`` from the segment, so its exact query can only give more than
    ``r``."""
    return _far_box(min(ax, bx), min(ay, by), max(ax, bx), max(ay, by), r, sat, ox, oy, c,
                    outside)


@numba.njit(cache=True, nogil=True)
def _collides(pts, occ, sat, ox, oy, c, outside, empty, required):  # pragma: no cover
    """:meth:`OccupancyChecker.collides_at`: is some point closer than ``required`` (for
    ``required == 0``: in the interior of the blocked region)?  A point :func:`_far` from
    every blocked square by more than that (and than the interior test's tolerance) is
    skipped: the checker's own query would find it clear too."""
    if empty:
        return False
    h = required if required > 0 else 0.25 * c
    want_inside = required == 0.0
    r = max(required, 2.0 * _TOL * c)
    for s in range(pts.shape[0]):
        px = pts[s, 0]
        py = pts[s, 1]
        if _far(px, py, px, py, r, sat, ox, oy, c, outside):
            continue
        d, _ci, ins = _query(px, py, px, py, occ, sat, ox, oy, c, h, outside, want_inside,
                             -1.0 if want_inside else required)
        if (ins if want_inside else d < required):
            return True
    return False


@numba.njit(cache=True, nogil=True)
def _search_cap(required, deviation, known, h):  # pragma: no cover - compiled
    """The least distance (m) a piece's verdict has to resolve exactly, given ``known``:
    the least clearance of the pieces already kept (``inf``: none, or every piece's own
    clearance is wanted).

    Its result counts only through ``min(known, clearance)`` and ``clearance >= required``;
    a least distance ``d >= K`` gives ``clearance = d - deviation >= max(known,
    required)`` (the subtraction rounds monotonically, and ``K`` is stepped up until its own
    difference clears both), which decides both.  So the search may start at ``K``
    instead of ``h``: a piece with nothing nearer than ``K`` returns ``K - deviation``
    (a clearance that changes neither answer), any nearer distance is found exactly."""
    if known == math.inf:
        return h
    target = max(known, required)
    k = target + deviation
    while k - deviation < target:
        k = np.nextafter(k, math.inf)
    return min(k, h)


@numba.njit(cache=True, nogil=True)
def _scan(pts, s0, s1, step, best, inside, occ, sat, ox, oy, c, outside, want_inside, stop,
          floor):  # pragma: no cover - compiled
    """Segments ``s0, s0 + step, .. < s1`` of :func:`_verdict`'s loop from its state
    ``(best, inside)``: ``(best, inside, collided)``, ``collided`` when a segment proves a
    collision (``stop >= 0``; the scan stops there)."""
    for s in range(s0, s1, step):
        ax = pts[s, 0]
        ay = pts[s, 1]
        bx = pts[s + 1, 0]
        by = pts[s + 1, 1]
        cap = max(best, floor)
        if _far(ax, ay, bx, by, cap, sat, ox, oy, c, outside):
            continue
        d, _ci, ins = _query(ax, ay, bx, by, occ, sat, ox, oy, c, cap, outside, want_inside,
                             stop)
        if d < best:
            best = d
        inside = inside or ins
        if stop >= 0.0 and (d < stop or (want_inside and ins)):
            return best, inside, True  # a collision: ``ok`` is False whatever follows
    return best, inside, False


@numba.njit(cache=True, nogil=True)
def _verdict_start(deviation, c, horizon, empty, required, decide_only,
                   known):  # pragma: no cover - compiled
    """``(best, stop, floor)``: the starting state of :func:`_verdict`'s loop."""
    h = max(horizon, required + deviation + c)
    stop = required + deviation if decide_only and not empty else -1.0
    best = max(_search_cap(required, deviation, known, h), stop)  # a collision is found
    return best, stop, 2.0 * _TOL * c


@numba.njit(cache=True, nogil=True)
def _verdict_end(best, inside, deviation, empty, required):  # pragma: no cover - compiled
    """``(ok, clearance m)`` of :func:`_verdict`'s loop state after every segment."""
    if empty:
        best = math.inf
    clearance = best - deviation
    ok = clearance >= required and not (required == 0.0 and inside)
    return ok, clearance


@numba.njit(cache=True, nogil=True)
def _verdict(pts, deviation, occ, sat, ox, oy, c, horizon, outside, empty,
             required, decide_only, known=math.inf):  # pragma: no cover - compiled
    """:meth:`OccupancyChecker.verdict`: ``(ok, certified clearance m)``.

    With ``decide_only`` only ``ok`` counts (the caller drops the clearance of a rejected
    piece): the search stops at the first segment that proves a collision, and then
    returns a clearance below ``required`` that is not the least one.  With ``known``
    (see :func:`_search_cap`) only ``ok`` and ``min(known, clearance)`` count.

    The clearance is the least segment distance (each clamped to the horizon ``h``): a
    segment :func:`_far` by more than the least distance found so far (which starts at
    ``h``, or the cap of ``known``) cannot lower it, and (farther than the interior test's
    tolerance too) meets no interior, so its query is skipped; the query of any other
    segment is capped at that distance too (a distance below the cap is found exactly,
    and so is a meeting with the interior) -- the same minimum and verdict.  The
    segments are tested coarse to fine (every ``2**b``-th first, :data:`SCAN_BITS`):
    neither the minimum nor the interior flag depends on the order, and ``ok`` is False
    at any segment that proves a collision, wherever it lies."""
    best, stop, floor = _verdict_start(deviation, c, horizon, empty, required, decide_only,
                                       known)
    n = pts.shape[0] - 1
    bits = _scan_bits(n)
    step = 1 << bits
    inside = False
    collided = False
    for k in range(step):
        first = _reversed_bits(k, bits)
        best, inside, collided = _scan(pts, first, n, step, best, inside, occ, sat, ox, oy,
                                       c, outside, required == 0.0, stop, floor)
        if collided:
            break
    if collided:
        return False, best - deviation
    return _verdict_end(best, inside, deviation, empty, required)


#: :func:`_verdict` of ``n > 2 * 2**b`` segments (the largest ``b <= SCAN_BITS``) tests
#: every ``2**b``-th segment first, then the ones halfway between, and so on.
SCAN_BITS = 4


@numba.njit(cache=True, nogil=True)
def _scan_bits(n):  # pragma: no cover - compiled
    """``b`` of :data:`SCAN_BITS` for ``n`` segments: the largest ``b <= SCAN_BITS`` with
    ``n > 2 * 2**b`` (0 when there is none)."""
    bits = SCAN_BITS
    while bits and n <= 2 << bits:
        bits -= 1
    return bits


@numba.njit(cache=True, nogil=True)
def _reversed_bits(k, bits):  # pragma: no cover - compiled
    """``k``'s low ``bits`` bits reversed: the offsets ``0 .. 2**bits - 1`` fill the gaps
    between every ``2**bits``-th segment coarse to fine."""
    first = 0
    for b in range(bits):
        first |= ((k >> b) & 1) << (bits - 1 - b)
    return first


@numba.njit(cache=True, nogil=True)
def _evaluate_at(P, ts, points, done, want, count):  # pragma: no cover - compiled
    """Evaluate into ``points`` the ``count`` rows ``want[:count]`` (indices into ``ts``)
    not ``done`` yet (:func:`_evaluate_into` of those parameters: each point's numbers do
    not depend on the others, the same bits), and mark them done."""
    todo = np.empty(count, np.int64)
    fresh = 0
    for q in range(count):
        r = want[q]
        if not done[r]:
            done[r] = True
            todo[fresh] = r
            fresh += 1
    if fresh == 0:
        return
    sub = np.empty((fresh, 2))
    _evaluate_into(P, ts[todo[:fresh]], sub)
    for q in range(fresh):
        points[todo[q], 0] = sub[q, 0]
        points[todo[q], 1] = sub[q, 1]


@numba.njit(cache=True, nogil=True)
def _verdict_split(P, samples, deviation, occ, sat, ox, oy, c, horizon, outside, empty,
                   required, known):  # pragma: no cover - compiled
    """``points = _evaluate(P, _unit_grid(samples))`` and ``_verdict(points, ..., True,
    known)`` (a piece split when rejected): ``(ok, clearance, points)``.

    A piece of at most :data:`LAZY_SAMPLES` samples evaluates its points in one call and
    tests its segments in order.  A longer one tests them in :func:`_verdict`'s
    coarse-to-fine order (its verdict, and when it certifies its clearance: neither
    depends on the order); the two ends of each segment of the first round (every
    ``2**b``-th) are evaluated before it, the other points only when it proves no
    collision (in one call; each point's numbers do not depend on the others: the same
    bits), so a collision found by the first round ends the evaluation too.  The points
    of a rejected piece, whose only use would be the samples of a piece that is then
    split, are not returned (``(0, 2)``); a certified piece returns all of them."""
    ts = _unit_grid(samples)
    points = np.empty((samples, 2))
    best, stop, floor = _verdict_start(deviation, c, horizon, empty, required, True, known)
    want_inside = required == 0.0
    n = samples - 1
    inside = False
    if samples <= LAZY_SAMPLES:
        _evaluate_into(P, ts, points)
        best, inside, collided = _scan(points, 0, n, 1, best, inside, occ, sat, ox, oy, c,
                                       outside, want_inside, stop, floor)
        if collided:
            return False, best - deviation, points[:0]
        ok, clearance = _verdict_end(best, inside, deviation, empty, required)
        return ok, clearance, points
    done = np.zeros(samples, np.bool_)
    want = np.empty(samples, np.int64)
    bits = _scan_bits(n)  # SCAN_BITS: more than 2 * 2**SCAN_BITS segments
    step = 1 << bits
    count = 0
    for s in range(0, n, step):  # the first round's segments' ends
        want[count] = s
        want[count + 1] = s + 1
        count += 2
    _evaluate_at(P, ts, points, done, want, count)
    for k in range(step):
        if k == 1:  # the first round proved no collision: every other point
            for r in range(samples):
                want[r] = r
            _evaluate_at(P, ts, points, done, want, samples)
        first = _reversed_bits(k, bits)
        best, inside, collided = _scan(points, first, n, step, best, inside, occ, sat, ox,
                                       oy, c, outside, want_inside, stop, floor)
        if collided:
            return False, best - deviation, points[:0]
    ok, clearance = _verdict_end(best, inside, deviation, empty, required)
    return ok, clearance, points


#: :func:`_verdict_split` of more samples than this evaluates them lazily (see there).
LAZY_SAMPLES = 64


@numba.njit(cache=True, nogil=True)
def _coarse_clear(P, clearance, required, c):  # pragma: no cover - compiled
    """True when a certified ``clearance`` (m) of the curve over ``P`` leaves no point of
    the curve, as evaluated, closer than ``required`` to the blocked region nor within the
    interior test's tolerance of it: every curve point lies within the deviation bound of
    the certified polyline, whose segments are at least ``clearance + deviation`` away;
    the margin ``1e-5`` cell (ten times that tolerance) plus ``1e-9`` of the largest
    coordinate covers the rounding of the evaluation and of the distances."""
    size = 0.0
    for k in range(P.shape[0]):
        size = max(size, abs(P[k, 0]), abs(P[k, 1]))
    return clearance >= required + 1e-5 * c + 1e-9 * size


@numba.njit(cache=True, nogil=True)
def _certify(P, tolerance, max_spacing, reject, occ, sat, ox, oy, c, horizon, outside,
             empty, required, decide_only, known):  # pragma: no cover - compiled
    """:func:`prfplan.curve.bcprf.certify_piece` (with the compiled probe):
    ``(ok, clearance m or -inf, sample points)``; ``decide_only``, ``known``: see
    :func:`_verdict` (for a piece that is split when rejected; the least clearance of the
    pieces kept so far).

    A piece that is split when rejected (``decide_only``) is certified before its coarse
    points are tested: a rejection is only split, whichever test made it, and a verdict
    with room to spare (:func:`_coarse_clear`) proves that no coarse point collides, so
    the coarse test is run only when the margin is thin -- the same answer either way."""
    samples, deviation = _sampling_kernel(P, tolerance, max_spacing)
    degree = P.shape[0] - 1
    if reject and samples > 64:
        coarse_n = min(samples, 32 + degree)
        ts = _unit_grid(coarse_n)
        if coarse_n < PARALLEL_SAMPLES and coarse_n >= 4 * PROBE_STRIDE:
            probe = _evaluate(P, ts[::PROBE_STRIDE].copy())
            if _collides(probe, occ, sat, ox, oy, c, outside, empty, required):
                return False, -math.inf, probe
        if decide_only:
            ok, clearance, points = _verdict_split(P, samples, deviation, occ, sat, ox, oy,
                                                   c, horizon, outside, empty, required,
                                                   known)
            if not ok or _coarse_clear(P, clearance, required, c):
                return ok, clearance, points
            coarse = _evaluate(P, ts)
            if _collides(coarse, occ, sat, ox, oy, c, outside, empty, required):
                return False, -math.inf, coarse
            return ok, clearance, points
        coarse = _evaluate(P, ts)
        if _collides(coarse, occ, sat, ox, oy, c, outside, empty, required):
            return False, -math.inf, coarse
    if decide_only:
        return _verdict_split(P, samples, deviation, occ, sat, ox, oy, c, horizon, outside,
                              empty, required, known)
    points = _evaluate(P, _unit_grid(samples))
    ok, clearance = _verdict(points, deviation, occ, sat, ox, oy, c, horizon, outside,
                             empty, required, False, known)
    return ok, clearance, points


@numba.njit(cache=True, nogil=True)
def _split_edge_kernel(P):  # pragma: no cover - compiled
    """:func:`prfplan.curve.bcprf._split_edge`."""
    edges = P.shape[0] - 1
    if edges == 2:
        a = np.hypot(P[1, 0] - P[0, 0], P[1, 1] - P[0, 1])
        b = np.hypot(P[2, 0] - P[1, 0], P[2, 1] - P[1, 1])
        return 1 if b > a else 0
    return edges // 2


@numba.njit(cache=True, nogil=True)
def _allclose(a0, a1, b0, b1):  # pragma: no cover - compiled
    """``np.allclose(a, b)`` of two finite points (rtol 1e-5, atol 1e-8)."""
    return abs(a0 - b0) <= 1e-8 + 1e-5 * abs(b0) and abs(a1 - b1) <= 1e-8 + 1e-5 * abs(b1)


@numba.njit(cache=True, nogil=True)
def _halves(P, e):  # pragma: no cover - compiled
    """The control polygon cut at the midpoint of edge ``e``: ``(left, right)``."""
    k = P.shape[0]
    left = np.empty((e + 2, 2))
    right = np.empty((k - e, 2))
    for r in range(e + 1):
        left[r, 0] = P[r, 0]
        left[r, 1] = P[r, 1]
    mx = 0.5 * (P[e, 0] + P[e + 1, 0])
    my = 0.5 * (P[e, 1] + P[e + 1, 1])
    left[e + 1, 0] = mx
    left[e + 1, 1] = my
    right[0, 0] = mx
    right[0, 1] = my
    for r in range(e + 1, k):
        right[r - e, 0] = P[r, 0]
        right[r - e, 1] = P[r, 1]
    return left, right


@numba.njit(cache=True, nogil=True)
def _round_half_even(v):  # pragma: no cover - compiled
    """``np.round(v)`` of a finite float below 2**52: the nearest integer, ties to even."""
    f = math.floor(v)
    rest = v - f  # exact
    if rest > 0.5 or (rest == 0.5 and f % 2.0 == 1.0):
        return int(f) + 1
    return int(f)


@numba.njit(cache=True, nogil=True)
def _push_chunks(P, edges, stack, depth_stack):  # pragma: no cover - compiled
    """Push :func:`prfplan.curve.bcprf._chunks` of ``P`` at depth 1, the first on top."""
    total = P.shape[0] - 1
    count = int(math.ceil(total / edges))
    step = total / count  # np.linspace(0, total, count + 1)[i] == i * step for i < count
    cuts = np.empty(max(count - 1, 0), np.int64)
    for i in range(1, count):
        cuts[i - 1] = _round_half_even(i * step)
    chunks = []
    first = P[0].copy()
    nxt = 1
    for k in cuts:
        mid = 0.5 * (P[k] + P[k + 1])
        piece = np.empty((k + 1 - nxt + 2, 2))
        piece[0] = first
        piece[1:-1] = P[nxt:k + 1]
        piece[-1] = mid
        chunks.append(piece)
        first = mid
        nxt = k + 1
    last = np.empty((P.shape[0] - nxt + 1, 2))
    last[0] = first
    last[1:] = P[nxt:]
    chunks.append(last)
    for r in range(len(chunks) - 1, -1, -1):
        stack.append(chunks[r])
        depth_stack.append(1)


@numba.njit(cache=True, nogil=True)
def _fit_kernel(P, occ, sat, ox, oy, c, horizon, outside, empty, required, tolerance,
                max_spacing, max_depth, split, reject, chunk_edges,
                glx, glw, whole_rejected, shapes):  # noqa: C901 - one compiled loop; pragma: no cover
    """The loop of :func:`prfplan.curve.bcprf.fit_curve` over the control polygon ``P``
    (``chunk_edges`` 0: None); ``whole_rejected``: the curve over all of ``P`` is known
    not to certify (:func:`_rejected_before`), so its certification is skipped when its
    outcome would only be split (more than 2 control points).

    Returns ``(controls, samples, offsets, values, shaped)``: the accepted pieces' control
    points and certified samples, concatenated, with their offsets (rows 0 and 1 of
    ``offsets`` ``(2, pieces + 1)``); per piece (a column of ``values`` ``(5, pieces)``)
    its verdict (1.0 / 0.0), clearance, whether it is a fallback segment (1.0 / 0.0) and
    its :func:`piece_metrics` (length, kappa) -- ``shaped``: how many pieces have them,
    all when every piece was certified and ``shapes`` is True, else 0.
    """
    stack = [P.copy()]
    depth_stack = [0]
    pieces = [P[:0].copy()]
    samples = [P[:0].copy()]
    oks = [True]
    clearances = [0.0]
    fallback = [False]
    for out in (pieces, samples):
        out.pop()
    oks.pop()
    clearances.pop()
    fallback.pop()
    all_ok = True
    known = math.inf  # the least clearance kept so far: only the least one is returned
    while len(stack):
        P = stack.pop()
        depth = depth_stack.pop()
        if whole_rejected and depth == 0 and split and P.shape[0] > 2:
            whole_rejected = False
            ok, clearance, pts = False, -math.inf, P[:0].copy()  # split below, dropped
        else:
            ok, clearance, pts = _certify(P, tolerance, max_spacing, reject, occ, sat, ox,
                                          oy, c, horizon, outside, empty, required,
                                          split and P.shape[0] > 2, known)
        if ok or P.shape[0] <= 2 or not split:
            pieces.append(P)
            samples.append(pts)
            oks.append(ok)
            clearances.append(clearance)
            fallback.append(False)
            all_ok = all_ok and ok
            known = min(known, clearance)
            continue
        if depth >= max_depth:
            for r in range(P.shape[0] - 1):
                if _allclose(P[r, 0], P[r, 1], P[r + 1, 0], P[r + 1, 1]):
                    continue
                segment = P[r:r + 2].copy()
                seg_ok, seg_clearance, seg_pts = _certify(
                    segment, tolerance, max_spacing, False, occ, sat, ox, oy, c, horizon,
                    outside, empty, required, False, known)
                pieces.append(segment)
                samples.append(seg_pts)
                oks.append(seg_ok)
                clearances.append(seg_clearance)
                fallback.append(True)
                all_ok = all_ok and seg_ok
                known = min(known, seg_clearance)
            continue
        if chunk_edges > 0 and depth == 0 and P.shape[0] - 1 > 2 * chunk_edges:
            _push_chunks(P, chunk_edges, stack, depth_stack)
            continue
        left, right = _halves(P, _split_edge_kernel(P))
        stack.append(right)
        depth_stack.append(depth + 1)
        stack.append(left)
        depth_stack.append(depth + 1)
    count = len(pieces) if all_ok and shapes else 0
    lengths = np.empty(count)
    kappas = np.empty(count)
    for k in range(count):
        lengths[k], kappas[k] = _shape(pieces[k], glx, glw)
    control_flat, control_off = _concatenate(pieces)
    sample_flat, sample_off = _concatenate(samples)
    offsets = np.empty((2, control_off.shape[0]), np.int64)
    offsets[0] = control_off
    offsets[1] = sample_off
    values = np.empty((5, len(oks)))  # one array returned: each one costs a boxing
    for k in range(len(oks)):
        values[0, k] = 1.0 if oks[k] else 0.0
        values[1, k] = clearances[k]
        values[2, k] = 1.0 if fallback[k] else 0.0
        values[3, k] = lengths[k] if k < count else 0.0
        values[4, k] = kappas[k] if k < count else 0.0
    return control_flat, sample_flat, offsets, values, count


@numba.njit(cache=True, nogil=True)
def _concatenate(arrays):  # pragma: no cover - compiled
    """``(rows of all arrays (R, 2), offsets (len + 1,))``."""
    off = np.zeros(len(arrays) + 1, np.int64)
    for k in range(len(arrays)):
        off[k + 1] = off[k] + arrays[k].shape[0]
    out = np.empty((off[-1], 2))
    for k in range(len(arrays)):
        out[off[k]:off[k + 1]] = arrays[k]
    return out, off


@numba.njit(cache=True, nogil=True)
def _certify_many(controls, control_off, occ, sat, ox, oy, c, horizon, outside, empty,
                  required, tolerance, max_spacing):  # pragma: no cover - compiled
    """:func:`_certify` (no rejecter, full clearance) of every piece ``controls[off[k]:
    off[k + 1]]``, in order: ``(ok, clearance, samples, sample offsets)``.  That is, per
    piece, the sampling (:func:`~prfplan.curve.bcprf._sampling_kernel`), the points
    evaluated (:func:`_evaluate_into`) straight into the rows of the returned samples,
    and their :func:`_verdict`: all the sample counts first, so that the points need no
    array of their own, nor the pieces a copy."""
    n = control_off.shape[0] - 1
    oks = np.empty(n, np.bool_)
    clearances = np.empty(n)
    deviations = np.empty(n)
    off = np.empty(n + 1, np.int64)
    off[0] = 0
    for k in range(n):
        samples, deviations[k] = _sampling_kernel(controls[control_off[k]:control_off[k + 1]],
                                                  tolerance, max_spacing)
        off[k + 1] = off[k] + samples
    flat = np.empty((off[n], 2))
    for k in range(n):
        points = flat[off[k]:off[k + 1]]
        _evaluate_into(controls[control_off[k]:control_off[k + 1]],
                       _unit_grid(off[k + 1] - off[k]), points)
        oks[k], clearances[k] = _verdict(points, deviations[k], occ, sat, ox, oy, c, horizon,
                                         outside, empty, required, False, math.inf)
    return oks, clearances, flat, off


@numba.njit(cache=True, nogil=True)
def _shape(P, glx, glw):  # pragma: no cover - compiled
    """:func:`prfplan.curve.bcprf.piece_metrics` of control points ``P``."""
    N = P.shape[0] - 1
    if N <= 1:
        return np.hypot(P[N, 0] - P[0, 0], P[N, 1] - P[0, 1]), 0.0
    return _planar_metrics(P, max(4, (N + 1) // 2), glx, glw)


@numba.njit(cache=True, nogil=True)
def _planar_metrics(P, panels, glx, glw):  # pragma: no cover - compiled
    """:func:`~prfplan.curve.bcprf._piece_metrics_kernel` of a planar piece of degree >= 2:
    the same nodes, weights, hodographs and sums; the two hodographs are evaluated
    together (:func:`_evaluate_pairs`, the same points)."""
    nodes, weights, d1, d2 = _metric_terms(P, panels, glx, glw)
    v1 = np.empty((nodes.shape[0], 2))
    v2 = np.empty((nodes.shape[0], 2))
    _evaluate_pairs(d1, nodes, v1, d2, nodes, v2)
    return _speed_curvature_kernel(v1, v2, weights)


# --------------------------------------------------------------------------- API


def fit_curve_occupancy(control: np.ndarray, checker: OccupancyChecker, required: float,
                        tolerance: float, max_depth: int = 40, split: bool = True,
                        max_spacing: float = np.inf, chunk_edges: int | None = None,
                        reject: bool = True, shapes: bool = True) -> CurveFit:
    """:func:`prfplan.curve.bcprf.fit_curve` of ``control`` (K >= 2, 2) finite node
    coordinates with ``checker.verdict(.., required, ..)`` and (``reject``)
    ``checker.collides_at(.., required)``, certified in one compiled call; with ``shapes``
    it also fills :attr:`CurveFit.shapes` when every piece was certified (without, the
    fit leaves them to :func:`~prfplan.curve.bcprf.piece_metrics`, the same numbers).
    Trusted input: ``required``, ``tolerance`` (> 0) and ``max_spacing`` finite or inf,
    in m."""
    P = np.array(control, dtype=float, order="C", copy=True)
    if not _compiled() or P.ndim != 2 or P.shape[0] < 2 or P.shape[1] != 2:
        return fit_curve(P, lambda pts, dev: checker.verdict(pts, required, dev), tolerance,
                         max_depth, split, max_spacing, chunk_edges,
                         (lambda pts: checker.collides_at(pts, required)) if reject else None)
    split = bool(split)
    terms = (float(required), float(tolerance), float(max_spacing), bool(reject))
    origin = checker.origin
    controls, points, offsets, values, shaped = \
        _fit_kernel(P, checker.occupied, checker._sat, origin[0], origin[1],
                    checker.cell, checker.horizon, checker.outside_blocked, checker.empty,
                    terms[0], terms[1], terms[2], int(max_depth), split, terms[3],
                    int(chunk_edges or 0), _GL_X, _GL_W,
                    split and _rejected_before(P, checker, terms), bool(shapes))
    oks, clearances, fallback, lengths, kappas = values.tolist()
    if not split and not oks[0]:
        _remember_rejected(P, checker, terms)
    bounds, cuts = offsets.tolist()
    return _curve_fit(controls, bounds, points, cuts, oks, clearances, fallback,
                      lengths[:shaped], kappas[:shaped])


def _curve_fit(controls: np.ndarray, bounds: list[int], points: np.ndarray, cuts: list[int],
               oks: list[float], clearances: list[float], fallback: list[float],
               lengths: list[float], kappas: list[float]) -> CurveFit:
    """The :class:`CurveFit` of :func:`_fit_kernel`'s outputs (offsets and per-piece
    values as Python lists: numpy's calls cost more on so few pieces; verdicts and
    fallback flags as 1.0 / 0.0)."""
    controls.setflags(write=False)
    if len(bounds) == 2:  # one piece: no slicing loops
        curves: tuple = (trusted_curve(controls, copy=False),)
        samples: tuple = (points,)
    else:
        curves = tuple([trusted_curve(controls[a:b], copy=False)
                        for a, b in zip(bounds[:-1], bounds[1:], strict=True)])
        samples = tuple([points[a:b] for a, b in zip(cuts[:-1], cuts[1:], strict=True)])
    polyline = tuple([k for k, used in enumerate(fallback) if used])
    return CurveFit(curves, all(oks), float(min(clearances)), polyline, samples,
                    shapes=tuple(zip(lengths, kappas, strict=True)))


#: How many whole curves that unsplit fits did not certify are remembered.
REJECTED_KEPT = 8
#: ``(checker, (required, tolerance, max_spacing, reject), control)`` of the last
#: :data:`REJECTED_KEPT` whole curves that an unsplit fit did not certify, oldest first
#: (``checker`` weakly referenced; the tuple is replaced, never changed in place).
_recent_rejected: tuple = ()


def _remember_rejected(P: np.ndarray, checker: OccupancyChecker, terms: tuple) -> None:
    global _recent_rejected
    _recent_rejected = (*_recent_rejected[1 - REJECTED_KEPT:],
                        (weakref.ref(checker), terms, P))


def _rejected_before(P: np.ndarray, checker: OccupancyChecker, terms: tuple) -> bool:
    """True when the whole curve over ``P`` was fitted unsplit with the same checker and
    terms, not certified, among the last :data:`REJECTED_KEPT` such fits: a split fit's
    first step (that same curve, whose verdict the split mode's early stops do not
    change) is then known to fail.  The planner tries a leg's best candidates unsplit
    and then splits the first, so this skips a doomed whole-curve certification (of
    degree ~2000 per big leg)."""
    data = None
    for ref, known_terms, known in reversed(_recent_rejected):
        if ref() is checker and known_terms == terms and known.shape == P.shape:
            data = P.tobytes() if data is None else data
            # the same bytes: the same numbers (a -0.0 for 0.0 only misses the shortcut)
            if known.tobytes() == data:
                return True
    return False


def certify_rows_occupancy(controls: list[np.ndarray], checker: OccupancyChecker,
                           required: float, tolerance: float, max_spacing: float = np.inf
                           ) -> tuple[list[bool], list[float], np.ndarray, list[int]] | None:
    """:func:`prfplan.curve.bcprf.certify_piece` (no rejecter) of every piece with control
    points ``controls[k]`` (K >= 2, 2) finite, with ``checker.verdict(.., required, ..)``,
    in one compiled call, the same bits, as rows: ``(oks, clearances m, points (S, 2),
    cuts)``, piece ``k``'s sample points ``points[cuts[k]:cuts[k + 1]]`` (the verdicts and
    offsets as Python lists).  ``None`` before numba is set up in the process (the caller
    certifies piece by piece then, so the numbers never depend on which ran).  When
    ``controls`` also holds them as rows (``controls.flat`` (R, 2) float64 C-contiguous,
    piece ``k`` in ``flat[controls.off[k]:controls.off[k + 1]]``, such as
    :class:`prfplan.curve.smooth.PieceControls`), those are used as they are.  Trusted
    input: ``required``, ``tolerance`` (> 0) and ``max_spacing`` finite or inf, in m."""
    if not _compiled():
        return None
    if not controls:
        return [], [], np.empty((0, 2)), [0]
    flat, off = getattr(controls, "flat", None), getattr(controls, "off", None)
    if flat is None or off is None:
        flat = np.ascontiguousarray(np.concatenate(controls), dtype=float)
        ends = [0]
        for p in controls:
            ends.append(ends[-1] + len(p))
        off = np.array(ends, np.int64)
    origin = checker.origin
    oks, clearances, points, point_off = _certify_many(
        flat, off, checker.occupied, checker._sat, origin[0], origin[1],
        checker.cell, checker.horizon, checker.outside_blocked, checker.empty,
        float(required), float(tolerance), float(max_spacing))
    return oks.tolist(), clearances.tolist(), points, point_off.tolist()
