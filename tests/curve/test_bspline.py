"""The clamped cubic B-spline over the path's nodes, as exact cubic Bezier pieces."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import BSpline

import prfplan
from prfplan.curve.bspline import bspline_pieces
from prfplan.engine import moves_to_nodes
from prfplan.errors import InputError

EXAMPLES = Path(__file__).resolve().parents[2] / "src" / "prfplan" / "examples"


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 1), min_size=1, max_size=30))
def test_pieces_reproduce_scipy_and_join_smoothly(moves):
    nodes = moves_to_nodes(np.array(moves, np.uint8)).astype(float)
    pieces = bspline_pieces(nodes)
    degree = min(3, len(nodes) - 1)
    inner = np.arange(1, len(nodes) - degree, dtype=float)
    top = len(nodes) - degree
    knots = np.concatenate((np.zeros(degree + 1), inner, np.full(degree + 1, float(top))))
    spline = BSpline(knots, nodes, degree)
    assert len(pieces) == top
    u = np.linspace(0, 1, 9)
    for a, piece in enumerate(pieces):
        np.testing.assert_allclose(piece.evaluate(u), spline(a + u), atol=1e-12)
    np.testing.assert_allclose(pieces[0].start, nodes[0], atol=1e-15)
    np.testing.assert_allclose(pieces[-1].end, nodes[-1], atol=1e-15)
    for left, right in zip(pieces[:-1], pieces[1:], strict=True):  # C1 joins
        np.testing.assert_allclose(left.end, right.start, atol=1e-12)
        np.testing.assert_allclose(left.velocity([1.0]), right.velocity([0.0]), atol=1e-9)


def test_planner_bspline_is_certified_and_compared():
    for name in ("two_obstacles", "fig17_dense_passage", "hidden_obstacle"):
        path = EXAMPLES / f"{name}.yaml"
        bez = prfplan.plan(path)
        spl = prfplan.plan(path, curve="bspline")
        assert spl.status == "ok" and spl.metrics["collision_free"]
        assert spl.metrics["curve"] in ("bspline", "bezier", ["bspline", "bezier"])
        np.testing.assert_allclose(spl.curve[0], bez.curve[0])
        np.testing.assert_allclose(spl.curve[-1], bez.curve[-1])
    with pytest.raises(InputError, match="curve"):
        prfplan.plan(EXAMPLES / "free_4x3.yaml", curve="nurbs")
