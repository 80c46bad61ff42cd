"""Bezier curves: the paper's matrix form, stable evaluation, collision checks, BC-PRF."""

from prfplan.curve.bcprf import CurveFit, fit_curve, sample_pieces
from prfplan.curve.bezier import MAX_SAMPLES, WINDOW_TOL, BezierCurve, bernstein_basis
from prfplan.curve.bezier_matrix import (
    MATRIX_FORM_HARD_LIMIT,
    MATRIX_FORM_MAX_DEGREE,
    bezier_matrix,
    bezier_matrix_paper,
    binomial_vector,
    evaluate_matrix_form,
    matrix_properties,
)
from prfplan.curve.collision import (
    Checker,
    CollisionReport,
    CombinedChecker,
    GeometryChecker,
    check_polyline,
    obstacles_from_occupancy,
)
from prfplan.curve.occupancy import OccupancyChecker

__all__ = [
    "Checker",
    "CombinedChecker",
    "GeometryChecker",
    "CollisionReport",
    "CurveFit",
    "OccupancyChecker",
    "check_polyline",
    "fit_curve",
    "obstacles_from_occupancy",
    "sample_pieces",
    "MATRIX_FORM_HARD_LIMIT",
    "MATRIX_FORM_MAX_DEGREE",
    "MAX_SAMPLES",
    "WINDOW_TOL",
    "BezierCurve",
    "bernstein_basis",
    "bezier_matrix",
    "bezier_matrix_paper",
    "binomial_vector",
    "evaluate_matrix_form",
    "matrix_properties",
]
