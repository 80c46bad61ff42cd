"""Clamped cubic B-spline over the path's nodes (the paper's future work: "Utilize B-Spline
instead of Bezier curve and examine the difference between them").

The path's nodes are the control points of a clamped (open uniform) cubic B-spline
(:class:`scipy.interpolate.BSpline`): it starts and ends at the end nodes, tangent to the
first and last edge.  Each knot span is exactly a cubic polynomial, i.e. a cubic Bezier
curve, so the spline is returned as Bezier pieces and reuses the certified checks,
sampling and metrics of BC-PRF.  A span depends on four
consecutive nodes only (local control) and lies in their convex hull, so the spline keeps
far closer to the lattice path than one high-degree Bezier curve; it is C2 (curvature
continuous) where the Bezier pieces of BC-PRF are joined G1.
"""

from __future__ import annotations

import numpy as np

from prfplan.curve.bcprf import CurveFit, Rejecter, Verdict, certify_piece
from prfplan.curve.bezier import BezierCurve

#: Values of the cubic Bernstein basis at u = 0, 1/3, 2/3, 1 (rows) -- inverted below to
#: turn four points of a cubic span into its Bezier control points.
_U = np.array([0.0, 1 / 3, 2 / 3, 1.0])
_FROM_VALUES = np.linalg.inv(np.stack([[1, 3, 3, 1][k] * _U**k * (1 - _U) ** (3 - k)
                                       for k in range(4)], axis=1))


def bspline_pieces(control: np.ndarray) -> tuple[BezierCurve, ...]:
    """Cubic Bezier pieces ``(4, 2)`` of the clamped cubic B-spline over ``control``
    (degree ``min(3, K - 1)`` for fewer than four nodes)."""
    from scipy.interpolate import BSpline  # heavy (~0.5 s): only for curve='bspline'

    pts = np.asarray(control, dtype=float)
    if len(pts) < 2:
        return ()
    degree = min(3, len(pts) - 1)
    inner = np.arange(1, len(pts) - degree, dtype=float)
    top = float(len(pts) - degree)
    knots = np.concatenate((np.zeros(degree + 1), inner, np.full(degree + 1, top)))
    spline = BSpline(knots, pts, degree)
    pieces = []
    for a in range(int(top)):
        values = spline(a + _U)
        bez = _FROM_VALUES @ values
        bez[0], bez[-1] = values[0], values[-1]  # exact joins
        pieces.append(BezierCurve(bez))
    return tuple(pieces)


def fit_bspline(control: np.ndarray, checker: Verdict, tolerance: float,
                max_spacing: float = np.inf, reject: Rejecter | None = None) -> CurveFit:
    """Certify every span of the B-spline over ``control``; ``ok`` when all pass."""
    pieces = bspline_pieces(control)
    clearances, samples, ok = [], [], True
    for piece in pieces:
        piece_ok, clearance, points = certify_piece(piece, checker, tolerance, max_spacing,
                                                    reject)
        ok = ok and piece_ok
        clearances.append(clearance)
        samples.append(points)
        if not ok:
            break
    return CurveFit(pieces, ok, float(min(clearances, default=np.inf)), (), tuple(samples),
                    "bspline")
