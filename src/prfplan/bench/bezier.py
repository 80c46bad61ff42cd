"""Benchmark of Bezier evaluation: stable windowed Bernstein sum vs the float64 matrix form.

``bench_bezier()`` returns figures (no printing).  Reproduce::

    .venv/bin/python -c "from prfplan.bench.bezier import bench_bezier; import pprint; \
pprint.pprint(bench_bezier())"

Errors are measured against :func:`mpmath_reference` (every Bernstein term summed in
50-digit arithmetic at the exact binary value of each float ``t``).  Control points are
uniform random in [0, 10]^2, as in SPEC "Numerics -- measured".
"""

from __future__ import annotations

import functools
import math

import numpy as np

from prfplan.bench.timing import time_runs
from prfplan.curve.bezier import BezierCurve
from prfplan.curve.bezier_matrix import evaluate_matrix_form

__all__ = ["mpmath_reference", "bench_bezier"]

DEFAULT_MATRIX_DEGREES = (5, 10, 15, 20, 25, 30, 40)


def mpmath_reference(control, t, dps: int = 50) -> np.ndarray:
    """High-precision Bezier points ``(S, 2)``: the full Bernstein sum in mpmath.

    Each float ``t`` is converted exactly, ``1 - t`` is formed in ``dps`` digits, and all
    ``N+1`` terms ``C(N,k) t^k (1-t)^(N-k) P_k`` are summed; the result is rounded to
    float64.  Cost ``O(S N)`` multiprecision operations.
    """
    import mpmath

    P = np.asarray(control, dtype=float)
    ts = np.atleast_1d(np.asarray(t, dtype=float))
    N = P.shape[0] - 1
    out = np.empty((ts.size, P.shape[1]))
    with mpmath.workdps(dps):
        binoms = [mpmath.mpf(math.comb(N, k)) for k in range(N + 1)]
        Pm = [[mpmath.mpf(float(v)) for v in row] for row in P]
        for s, tv in enumerate(ts):
            tt = mpmath.mpf(float(tv))
            uu = 1 - tt
            tp = [mpmath.mpf(1)] * (N + 1)
            up = [mpmath.mpf(1)] * (N + 1)
            for k in range(1, N + 1):
                tp[k] = tp[k - 1] * tt
                up[k] = up[k - 1] * uu
            for c in range(P.shape[1]):
                acc = mpmath.mpf(0)
                for k in range(N + 1):
                    acc += binoms[k] * tp[k] * up[N - k] * Pm[k][c]
                out[s, c] = float(acc)
    return out


def _errors(approx: np.ndarray, ref: np.ndarray) -> tuple[float, float]:
    abs_err = np.hypot(*(approx - ref).T)
    rel_err = abs_err / np.maximum(np.hypot(*ref.T), 1e-300)
    return float(abs_err.max()), float(rel_err.max())


def bench_bezier(
    N: int = 2000,
    samples: int = 10_000,
    repeats: int = 15,
    *,
    reference_points: int = 24,
    matrix_degrees: tuple[int, ...] = DEFAULT_MATRIX_DEGREES,
    matrix_samples: int = 10_000,
    matrix_reference_points: int = 200,
    seed: int = 0,
) -> dict:
    """Time and accuracy of Bezier evaluation.

    Returns a dict with

    * ``stable``: ``{N, samples, repeats, median_seconds, min_seconds,
      reference_points, max_abs_error, max_rel_error}`` -- :meth:`BezierCurve.evaluate`
      on ``samples`` uniform ``t`` in [0, 1]; errors vs :func:`mpmath_reference` on
      ``reference_points`` random ``t`` (plus 0 and 1), relative to ``|B(t)|``.
    * ``matrix_form``: one dict per degree in ``matrix_degrees`` with the float64 matrix
      form's ``median_seconds``, ``max_abs_error``, ``max_rel_error`` and the stable
      method's ``stable_median_seconds``, ``stable_max_abs_error`` at the same degree and
      run, plus ``time_ratio`` (matrix / stable) and ``error_ratio`` (matrix / stable,
      stable error floored at 1e-300).
    """
    rng = np.random.default_rng(seed)
    P = rng.uniform(0.0, 10.0, size=(N + 1, 2))
    curve = BezierCurve(P)
    t_all = np.linspace(0.0, 1.0, samples)
    curve.evaluate(t_all[:4])  # compile / load the numba kernel outside the timing
    med = time_runs(lambda: curve.evaluate(t_all), repeats).median_s
    best = min(time_runs(lambda: curve.evaluate(t_all), 1).median_s for _ in range(3))
    t_ref = np.concatenate(([0.0, 1.0], rng.uniform(0.0, 1.0, reference_points)))
    ref = mpmath_reference(P, t_ref)
    abs_e, rel_e = _errors(curve.evaluate(t_ref), ref)
    stable = {
        "N": N,
        "samples": samples,
        "repeats": repeats,
        "median_seconds": med,
        "min_seconds": min(med, best),
        "reference_points": int(t_ref.size),
        "max_abs_error": abs_e,
        "max_rel_error": rel_e,
    }

    rows = []
    t_m = np.linspace(0.0, 1.0, matrix_samples)
    for n in matrix_degrees:
        Pn = rng.uniform(0.0, 10.0, size=(n + 1, 2))
        cn = BezierCurve(Pn)
        tr = np.concatenate(([0.0, 1.0], rng.uniform(0.0, 1.0, matrix_reference_points)))
        refn = mpmath_reference(Pn, tr)
        m_abs, m_rel = _errors(evaluate_matrix_form(Pn, tr, allow_inaccurate=True), refn)
        s_abs, s_rel = _errors(cn.evaluate(tr), refn)
        m_time = time_runs(
            functools.partial(evaluate_matrix_form, Pn, t_m, allow_inaccurate=True),
            max(3, repeats // 3),
        ).median_s
        s_time = time_runs(functools.partial(cn.evaluate, t_m), max(3, repeats // 3)).median_s
        rows.append(
            {
                "N": n,
                "samples": matrix_samples,
                "median_seconds": m_time,
                "max_abs_error": m_abs,
                "max_rel_error": m_rel,
                "stable_median_seconds": s_time,
                "stable_max_abs_error": s_abs,
                "stable_max_rel_error": s_rel,
                "time_ratio": m_time / s_time if s_time > 0 else math.inf,
                "error_ratio": m_abs / max(s_abs, 1e-300),
            }
        )
    return {"stable": stable, "matrix_form": rows}
