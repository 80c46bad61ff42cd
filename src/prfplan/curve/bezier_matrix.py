"""The N-order Bezier matrix of Khalil & Kazem (2009), section II.C, with exact integers.

Convention (SPEC §1)::

    B(t) = [1  t  t^2 ... t^N] . M_N . P,      M_N[i][k] = C(N,k) . C(N-k, i-k) . (-1)^(i-k)

``M_N`` is ``(N+1) x (N+1)`` and lower-triangular; column ``k`` holds the power-basis
coefficients of the Bernstein polynomial ``C(N,k) t^k (1-t)^(N-k)`` that weighs control
point ``P_k``; row ``i`` holds the coefficients of ``t^i``.

Our reading of the paper's construction (steps 6-8 with property 4)
--------------------------------------------------------------------
The "binomial vector of order n" is the *signed* coefficient vector of ``(1-t)^n`` in
ascending powers of ``t``::

    b_n = [C(n,0), -C(n,1), C(n,2), ..., (-1)^n C(n,n)]      e.g. b_5 = [1 -5 10 -10 5 -1]

Property 4 (reflexivity) is exactly the symmetry of this vector: entries whose indices add
up to ``n`` satisfy ``b_n[n-j] = (-1)^n b_n[j]``, i.e. ``B(N-j) = B(j)`` for even order
(eq. 5) and ``B(N-j) = -B(j)`` for odd order (eq. 6).  So the paper computes
``b_n[0..floor(n/2)]`` only and completes the vector by reflection.  (For odd ``n`` the
"nearest integer of n/2" may be read as ``floor`` or ``ceil``: both give the same vector,
since the extra entry is itself the reflection of the last computed one.)  Note the rule
is applied with the order ``n`` of *each* vector, not with the order ``N`` of the matrix.

Step 7 produces the ``N+1`` vectors ``b_N, b_(N-1), ..., b_0`` (decreasing order).  Step 8
scales ``b_(N-k)`` by ``|b_N[k]| = C(N,k)`` (the element of the N-th vector with the same
index ``k`` as the subdivision) and this scaled vector, shifted down by ``k`` rows (the
factor ``t^k``), is column ``k`` of ``M_N`` -- exactly the expansions the paper writes
out in II.D, e.g. for N = 5, ``10 t^2 (1-t)^3 = 10 t^2 - 30 t^3 + 30 t^4 - 10 t^5`` is
column 2: ``[0, 0, 10, -30, 30, -10]``.

The matrix form in float64 (:func:`evaluate_matrix_form`) is for exposition and small
orders only; use :class:`prfplan.curve.BezierCurve` for real evaluation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from prfplan.curve.bezier import _check_t
from prfplan.errors import InputError, LimitError, require

__all__ = [
    "MATRIX_FORM_MAX_DEGREE",
    "MATRIX_FORM_HARD_LIMIT",
    "binomial_vector",
    "bezier_matrix",
    "bezier_matrix_paper",
    "matrix_properties",
    "evaluate_matrix_form",
]

#: Highest order :func:`evaluate_matrix_form` accepts without ``allow_inaccurate=True``.
#: Measured (``prfplan.bench.bezier.bench_bezier()``, seed 0, random control points in
#: [0, 10]^2, max abs error vs an mpmath reference over 202 values of t):
#: N=5 3e-14, N=10 2e-12, N=15 1e-9, N=20 2e-7, N=25 1e-4, N=30 2e-2, N=40 7e+2.
#: At N = 20 the error is already ~2e-7 m, the largest we accept by default.
MATRIX_FORM_MAX_DEGREE = 20

#: Above this order the float64 matrix entries overflow (they grow like 3^N), so even
#: ``allow_inaccurate=True`` is refused with :class:`LimitError`.
MATRIX_FORM_HARD_LIMIT = 600


def _check_order(N) -> int:
    require(
        isinstance(N, (int, np.integer)) and not isinstance(N, bool) and bool(N >= 0),
        "N",
        "an integer order >= 0",
        N,
    )
    return int(N)


def binomial_vector(n: int) -> list[int]:
    """Signed binomial vector of order ``n`` built the paper's way (property 4).

    The coefficients of ``(1-t)^n`` in ascending powers of ``t`` are computed only for
    indices ``0..floor(n/2)`` (multiplicative Pascal recurrence, exact integers) and the
    rest is filled in by reflexivity: ``B(n-j) = B(j)`` if ``n`` is even, ``-B(j)`` if odd.
    """
    n = _check_order(n)
    half = n // 2
    vec = [0] * (n + 1)
    c = 1
    for j in range(half + 1):
        vec[j] = c if j % 2 == 0 else -c
        c = c * (n - j) // (j + 1)  # C(n, j+1), exact
    sign = 1 if n % 2 == 0 else -1
    for j in range(half + 1):
        vec[n - j] = sign * vec[j]  # eq. (5) / eq. (6)
    return vec


def bezier_matrix_paper(N: int) -> list[list[int]]:
    """``M_N`` by the paper's own procedure (II.C steps 6-8), exact Python ints.

    Step 6/7: binomial vectors ``b_N, b_(N-1), ..., b_0`` via :func:`binomial_vector`
    (half computed, half reflected).  Step 8: ``b_(N-k)`` is scaled by ``|b_N[k]|`` and
    placed, shifted by ``k``, in column ``k``.  Returns a list of ``N+1`` rows.
    """
    N = _check_order(N)
    top = binomial_vector(N)
    M = [[0] * (N + 1) for _ in range(N + 1)]
    for k in range(N + 1):
        scale = abs(top[k])
        for j, b in enumerate(binomial_vector(N - k)):
            M[k + j][k] = scale * b
    return M


def bezier_matrix(N: int) -> list[list[int]]:
    """``M_N`` from the closed form ``M[i][k] = C(N,k) C(N-k,i-k) (-1)^(i-k)`` (exact ints)."""
    N = _check_order(N)
    return [
        [
            math.comb(N, k) * math.comb(N - k, i - k) * (-1 if (i - k) % 2 else 1) if k <= i else 0
            for k in range(N + 1)
        ]
        for i in range(N + 1)
    ]


def _as_int_rows(M) -> list[list[int]]:
    rows = [list(r) for r in (M.tolist() if isinstance(M, np.ndarray) else M)]
    size = len(rows)
    require(size >= 1, "M", "a non-empty square matrix", f"{size} rows")
    for r in rows:
        require(len(r) == size, "M", f"a square matrix ({size} columns per row)", f"{len(r)}")
        for v in r:
            require(
                isinstance(v, (int, np.integer)) and not isinstance(v, bool),
                "M",
                "integer entries",
                type(v).__name__,
            )
    return [[int(v) for v in r] for r in rows]


def matrix_properties(M: Sequence[Sequence[int]] | np.ndarray) -> dict[str, bool]:
    """Check the paper's properties 1-5 (II.C) on an integer matrix ``M`` of order ``N``.

    Keys (all ``bool``):

    * ``square`` -- property 1, ``(N+1) x (N+1)``.
    * ``lower_triangular`` -- property 2, elements on/under the major diagonal only.
    * ``row_sums`` -- 2a: first row sums to 1, every other row to 0.
    * ``column_sums`` -- 2b: last column sums to 1, every other column to 0.
    * ``minor_diagonal_mirror`` -- 3: the last row is the first column reflected in the
      minor diagonal, ``M[N][N-i] == M[i][0]``.
    * ``reflexive`` -- 4: in every column ``k`` the vector ``v = M[k:, k]`` of order
      ``n = N-k`` satisfies ``v[n-j] == (-1)^n v[j]``.
    * ``first_column_abs_sum`` -- 5: ``sum |M[i][0]| == 2^N``.

    Entries must be exact integers (lists of ints or an integer/object numpy array).
    """
    if isinstance(M, np.ndarray) and M.ndim != 2:
        raise InputError(f"M: expected a 2-D matrix, found ndim={M.ndim}")
    rows = _as_int_rows(M)
    N = len(rows) - 1
    lower = all(rows[i][k] == 0 for i in range(N + 1) for k in range(i + 1, N + 1))
    row_sums = all(sum(rows[i]) == (1 if i == 0 else 0) for i in range(N + 1))
    col_sums = all(
        sum(rows[i][k] for i in range(N + 1)) == (1 if k == N else 0) for k in range(N + 1)
    )
    mirror = all(rows[N][N - i] == rows[i][0] for i in range(N + 1))
    reflexive = True
    for k in range(N + 1):
        n = N - k
        v = [rows[k + j][k] for j in range(n + 1)]
        sign = 1 if n % 2 == 0 else -1
        if any(v[n - j] != sign * v[j] for j in range(n + 1)):
            reflexive = False
            break
    abs_sum = sum(abs(rows[i][0]) for i in range(N + 1)) == 2**N
    return {
        "square": True,  # enforced by _as_int_rows
        "lower_triangular": lower,
        "row_sums": row_sums,
        "column_sums": col_sums,
        "minor_diagonal_mirror": mirror,
        "reflexive": reflexive,
        "first_column_abs_sum": abs_sum,
    }


def evaluate_matrix_form(control_points, t, *, allow_inaccurate: bool = False) -> np.ndarray:
    """Evaluate ``[1 t ... t^N] . M_N . P`` in float64 (the paper's matrix form).

    ``control_points``: ``(N+1, 2)`` finite floats; ``t``: scalar or 1-D array in [0, 1].
    Returns ``(S, 2)``.  The coefficients ``A = M_N . P`` are formed in float64 and the
    power series is summed by Horner's rule.

    **Accuracy limit.**  The power-basis coefficients grow like ``3^N`` with alternating
    signs, so the sum cancels catastrophically.  Measured max abs error against an
    mpmath reference, random control points in [0, 10]^2, 202 values of t (our run,
    ``prfplan.bench.bezier.bench_bezier()``, seed 0):

    ====  =========  ============
    N     max abs    max relative
    ====  =========  ============
    5     3.1e-14    3.6e-15
    10    2.2e-12    3.2e-13
    15    1.1e-09    1.3e-10
    20    2.3e-07    2.6e-08
    25    1.2e-04    1.9e-05
    30    1.8e-02    1.8e-03
    40    6.5e+02    2.9e+02
    ====  =========  ============

    (SPEC: N=5 4e-14 ... N=30 6e-3, N=40 655.)  The stable
    :class:`~prfplan.curve.BezierCurve` stays below 1e-14 abs (1e-15 rel) at every N.

    Orders above :data:`MATRIX_FORM_MAX_DEGREE` raise :class:`InputError` unless
    ``allow_inaccurate=True``; above :data:`MATRIX_FORM_HARD_LIMIT` (float64 overflow)
    they raise :class:`LimitError` always.
    """
    P = np.asarray(control_points, dtype=float)
    if P.ndim != 2 or P.shape[0] < 1 or P.shape[1] != 2:
        raise InputError(f"control_points: expected shape (N+1, 2), found {P.shape}")
    if not np.all(np.isfinite(P)):
        raise InputError("control_points: expected finite values, found NaN or inf")
    N = P.shape[0] - 1
    if N > MATRIX_FORM_HARD_LIMIT:
        raise LimitError(
            f"control_points: expected order N <= {MATRIX_FORM_HARD_LIMIT} for the float64 "
            f"matrix form (entries overflow), found N={N}"
        )
    if N > MATRIX_FORM_MAX_DEGREE and not allow_inaccurate:
        raise InputError(
            f"control_points: expected order N <= {MATRIX_FORM_MAX_DEGREE} for the float64 "
            f"matrix form (it loses accuracy fast; pass allow_inaccurate=True or use "
            f"BezierCurve), found N={N}"
        )
    ts = _check_t(t)
    M = np.array(bezier_matrix(N), dtype=float)
    A = M @ P  # (N+1, 2) power-basis coefficients
    out = np.empty((ts.size, 2))
    out[:] = A[N]
    for i in range(N - 1, -1, -1):
        out *= ts[:, None]
        out += A[i]
    return out
