"""Curvature-continuous (G2) curves around a route polyline ("curves that drive well").

What: :func:`smooth_route` turns a route polyline ``(K, 2)`` (rows ``(x, y)``, metres, start
to goal) into a chain of :class:`~prfplan.curve.bezier.BezierCurve` pieces: straight
segments (degree 1) joined at every interior vertex by a symmetric pair of cubic Bezier
spirals (Yang & Sukkarieh's G2 cubic Bezier spiral pair).  Curvature is 0 where a spiral
meets a segment and equal on both sides of the spirals' joint, so the curve is G2.

Method.  At a vertex ``W`` with incoming/outgoing unit directions ``a``/``b`` (turn angle
``phi`` in (0, pi)) and blend size ``d`` (m)::

    B0 = W - d a,  B1 = W - (1 - G) d a,  B2 = W - Q d a,   G = 0.2006, Q = 0.4534
    E0 = W + d b,  E1 = W + (1 - G) d b,  E2 = W + Q d b,   B3 = E3 = (B2 + E2) / 2

with pieces ``[B0 B1 B2 B3]`` and ``[E3 E2 E1 E0]``.  The shape scales with ``d``: max
curvature ``K(phi) / d`` and apex deviation ``|W B3| = E(phi) d`` (towards the inside of
the turn) with ``E = Q sin(phi / 2)`` and ``K`` maximised numerically (see
:func:`blend_factors`).  ``d >= K(phi) R`` honours ``min_turn_radius`` R unless the
adjacent segments are too short (a segment is shared between its two blends; a start or
goal end gives its whole segment); then the largest blend that fits is used and
``radius_met`` is False.  Each interior vertex is pushed outward along its bisector,
``W' = W + p unit(a - b)`` with ``p = E d + slack`` (or, when ``slack`` exceeds the blend's
radius of curvature, the push that puts the curve exactly ``slack`` from ``W``), and the
directions / blends / pushes are iterated to a fixed point, so the curve passes ``slack``
outside every original vertex (an obstacle corner for a taut route).  Start and goal never
move, nor do the route points given as ``fixed`` (no push, no slack, never dropped; a fixed
point that does not turn gets no blend, so the curve runs straight through it, e.g. through
the zero-width pinch between two squares touching at a corner).

Certification and repair.  Every piece is passed to ``certify(piece) -> (ok, clearance m)``
(results cached by control points).  Failing pieces are repaired locally and the curve is
re-certified, at most ``max_repairs`` times: a straight segment whose violation (from the
optional ``locate(points) -> point | None``) is a corner the original route segment only
touched gets that corner as a new vertex; otherwise the vertices next to the failing piece
get more slack (obstacle on the inside of their turn) or a halved blend (outside, or
alternately when there is no ``locate``).  Failure is a value (``ok=False``); misuse
(bad shapes, a U-turn ``phi == pi``) raises :class:`~prfplan.errors.InputError`.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache, partial

import numpy as np

from prfplan import jit
from prfplan.curve import _layout_kernel as _kernel
from prfplan.curve._push_kernel import unit_push
from prfplan.curve.bcprf import piece_curvatures
from prfplan.curve.bezier import _GL_W as _PIECE_GL_W
from prfplan.curve.bezier import _GL_X as _PIECE_GL_X
from prfplan.curve.bezier import BezierCurve, trusted_curve
from prfplan.errors import InputError, non_negative_metres, require
from prfplan.jit import SMALL_WORK, kernel_for

__all__ = [
    "SPIRAL_G",
    "SPIRAL_Q",
    "Certify",
    "CertifyBatch",
    "Locate",
    "PieceControls",
    "SmoothCurve",
    "blend_factors",
    "tabulated_blend_factors",
    "blend_controls",
    "max_piece_curvature",
    "smooth_route",
]

#: ``|B0 B1| / d`` of the spiral pair.
SPIRAL_G = 0.2006
#: ``|W B2| / d`` of the spiral pair.
SPIRAL_Q = 0.4534

#: certify(piece) -> (ok, certified clearance m)
Certify = Callable[[BezierCurve], tuple[bool, float]]
#: certify_batch(controls) -> [(ok, certified clearance m)] of each piece, in order, given
#: the pieces' control points (read-only (K, 2) float64 arrays)
CertifyBatch = Callable[[list[np.ndarray]], list[tuple[bool, float]]]


class PieceControls(list):
    """What :func:`smooth_route` hands ``certify_batch`` when it certifies all of a round's
    pieces: their control points, a list of read-only (K, 2) float64 arrays in travel
    order, that also holds them as rows -- piece ``p`` is ``flat[off[p]:off[p + 1]]``
    (``flat`` (R, 2) float64 C-contiguous, ``off`` (P + 1,) int64; not to be written) --
    so a batch certifier may take those instead of concatenating the list."""

    __slots__ = ("flat", "off")

    def __init__(self, controls: list[np.ndarray], flat: np.ndarray, off: np.ndarray):
        super().__init__(controls)
        self.flat = flat
        self.off = off


#: locate(points (S, 2) of a failing piece) -> the obstacle point (2,) it violates
#: (e.g. the obstacle corner it cuts), or None when unknown
Locate = Callable[[np.ndarray], "np.ndarray | None"]

_COLLINEAR = 1e-9  # turn angles below this (rad) are dropped from the input
_UTURN = 1e-6  # turn angles above pi - this (rad) are a U-turn (closer to pi, the blend
# would be squeezed below coordinate rounding and its tangents would not match)
_GENTLE = 0.02  # a turn (rad) this gentle may change side under its neighbours' pushes


@dataclass(frozen=True, eq=False)
class SmoothCurve:
    """Result of :func:`smooth_route`.

    ``pieces``: Bezier pieces in travel order (each ends exactly where the next starts;
    the first starts at ``route[0]``, the last ends at ``route[-1]``); ``ok``: every piece
    certified; ``min_clearance`` (m): min over pieces of the clearance ``certify``
    reported (when ``ok``, a certified lower bound); ``max_curvature`` (1/m): max
    ``|curvature|`` over all pieces; ``length`` (m): sum of piece arc lengths;
    ``radius_met``: every blend honours ``min_turn_radius``; ``vertices`` ``(V, 2)``: the
    pushed-out vertices used (start and goal included); ``blend_sizes`` ``(V - 2,)`` (m):
    ``d`` at each interior vertex; ``repairs``: re-certification rounds used;
    ``cubics`` ``(n, 4, 2)``: the control points of the cubic pieces in travel order (the
    same numbers as theirs; not to be written, and not flagged read-only either, for
    compiled calls).
    """

    pieces: tuple[BezierCurve, ...]
    ok: bool
    min_clearance: float
    max_curvature: float
    length: float
    radius_met: bool
    vertices: np.ndarray
    blend_sizes: np.ndarray
    repairs: int = 0
    cubics: np.ndarray = field(default_factory=lambda: np.zeros((0, 4, 2)), repr=False)


def max_piece_curvature(curve: SmoothCurve) -> float:
    """``max(piece_curvatures(curve.pieces), default=0.0)`` (1/m): once numba is set up,
    one compiled call over the cubic pieces (:func:`_layout_kernel.gauss_curvature`, the
    same numbers; a straight piece counts 0)."""
    if not jit._compiled_in_use:
        return max(piece_curvatures(curve.pieces), default=0.0)
    return float(_kernel.gauss_curvature(curve.cubics, _PIECE_GL_X, _PIECE_GL_W))


# --------------------------------------------------------------------------- the spiral


def blend_controls(W: np.ndarray, a: np.ndarray, b: np.ndarray,
                   d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Control points ``(n, 4, 2)`` of the two spirals at vertices ``W`` ``(n, 2)``.

    ``a``/``b`` ``(n, 2)``: unit incoming/outgoing directions; ``d`` ``(n,)``: blend sizes
    (m).  Returns ``(first [B0 B1 B2 B3], second [E3 E2 E1 E0])``, both in travel order.
    """
    n = len(d)
    if 8 * n > SMALL_WORK:  # numpy's vectorised form: the same numbers (tests), no set-up
        da, db = d[:, None] * a, d[:, None] * b
        B = np.stack((W - da, W - (1.0 - SPIRAL_G) * da, W - SPIRAL_Q * da, W), axis=1)
        E = np.stack((W, W + SPIRAL_Q * db, W + (1.0 - SPIRAL_G) * db, W + db), axis=1)
        B[:, 3] = E[:, 0] = 0.5 * (B[:, 2] + E[:, 1])
        return B, E
    B, E = np.empty((n, 4, 2)), np.empty((n, 4, 2))
    kernel_for(_kernel.spirals, 8 * n)(
        np.ascontiguousarray(W, dtype=float), np.ascontiguousarray(a, dtype=float),
        np.ascontiguousarray(b, dtype=float), np.ascontiguousarray(d, dtype=float),
        SPIRAL_G, SPIRAL_Q, B, E)
    return B, E


def _abs_curvature(P: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``|curvature|`` of cubics ``P`` ``(n, 4, 2)`` at ``t`` ``(n, m)`` (or ``(1, m)``,
    the same parameters for every cubic) -> ``(n, m)``; 0 where the speed is 0."""
    n, m = P.shape[0], t.shape[1]
    if n * m > SMALL_WORK:
        # numpy's vectorised form (the same numbers, tests): a big first call, such as the
        # table of _peak_to_joint, must not set numba up for a small plan
        return _abs_curvature_numpy(P, t)
    cross, sp = np.empty((n, m)), np.empty((n, m))
    kernel_for(_kernel.cubic_terms, n * m)(P, t, cross, sp)
    return cross / sp**3  # the kernel set cross 0, speed 1 where the speed is not > 0


def _abs_curvature_numpy(P: np.ndarray, t: np.ndarray) -> np.ndarray:
    """:func:`_abs_curvature` in numpy's vectorised form."""
    D = np.diff(P, axis=1)  # (n, 3, 2)
    DD = np.diff(D, axis=1)  # (n, 2, 2)
    t = np.broadcast_to(t, (P.shape[0], t.shape[1]))
    s = 1.0 - t
    v = 3.0 * ((s * s)[..., None] * D[:, None, 0] + (2.0 * s * t)[..., None] * D[:, None, 1]
               + (t * t)[..., None] * D[:, None, 2])
    w = 6.0 * (s[..., None] * DD[:, None, 0] + t[..., None] * DD[:, None, 1])
    cross = v[..., 0] * w[..., 1] - v[..., 1] * w[..., 0]
    sp = np.hypot(v[..., 0], v[..., 1])
    return np.abs(np.where(sp > 0.0, cross / sp**3, 0.0))


#: :func:`_max_abs_curvature`'s first grid ``(1, 129)``, zoom offsets ``(33,)`` and ends
_CURVATURE_GRID = np.linspace(0.0, 1.0, 129)[None, :]
_ZOOM_OFFSETS = np.linspace(-2.0, 2.0, 33)
_CURVE_ENDS = np.array([[0.0, 1.0]])


def _max_abs_curvature(P: np.ndarray) -> np.ndarray:
    """Max ``|curvature|`` of each cubic ``(n, 4, 2)``: a grid, then 5 zooms on the peak.

    Once numba is set up, one compiled call (:func:`_layout_kernel.curvature_peaks`)
    finds every step's peak (when it is certain to be numpy's; else the steps one by one,
    :func:`_max_abs_curvature_steps`), and numpy's ``cross / speed**3`` (its vectorised
    power) gives the peaks' values.  Above :data:`SMALL_WORK`, until numba is set up,
    numpy's vectorised form (the same numbers; a big first call, such as the table of
    :func:`_peak_to_joint`, must not set numba up for a small plan)."""
    n = P.shape[0]
    if n == 0:
        return np.zeros(0)
    P = np.ascontiguousarray(P, dtype=float)
    work = n * _CURVATURE_GRID.shape[1]
    zoom = kernel_for(_kernel.zoom, min(work, SMALL_WORK))  # the kernel once numba is set up
    if work > SMALL_WORK and zoom is not _kernel.zoom:
        return _max_abs_curvature_numpy(P)
    if zoom is not _kernel.zoom:
        return _max_abs_curvature_steps(P, zoom)
    columns = 5 + _ZOOM_OFFSETS.size
    cross, sp, certain = np.empty((n, columns)), np.empty((n, columns)), np.empty(n, bool)
    uncertain = _kernel.curvature_peaks(P, _CURVATURE_GRID[0], _ZOOM_OFFSETS, 1.0 / 128, 5,
                                        _PEAK_TOL, cross, sp, certain)
    best = (cross / sp**3).max(axis=1)  # finite speeds: the max of the steps' maxima
    if uncertain:  # those cubics step by step (each cubic's steps are its own)
        best[~certain] = _max_abs_curvature_steps(P[~certain], zoom)
    return best


#: relative gap below which :func:`_layout_kernel.curvature_peaks` leaves a peak to
#: numpy's power: about 45 ulp, where the two curvatures differ by at most about 3 (numpy's
#: vectorised power and the C library's are within 1 ulp, measured 0.68 and 0.50, and the
#: divisions are correctly rounded)
_PEAK_TOL = 1e-14


def _max_abs_curvature_steps(P: np.ndarray, zoom) -> np.ndarray:
    """:func:`_max_abs_curvature` step by step: each step's argmax and the next zoom's
    parameters and terms are one call of ``zoom`` (:func:`_layout_kernel.zoom` or its
    Python body), the curvature ``cross / speed**3`` numpy's vectorised power."""
    n = P.shape[0]
    work = n * _CURVATURE_GRID.shape[1]
    cross, sp = np.empty((n, _CURVATURE_GRID.shape[1])), np.empty((n, _CURVATURE_GRID.shape[1]))
    kernel_for(_kernel.cubic_terms, work)(P, _CURVATURE_GRID, cross, sp)
    best, centre = np.full(n, -np.inf), np.empty(n)
    tt = np.empty((n, _ZOOM_OFFSETS.size))
    cross_z, sp_z = np.empty((n, _ZOOM_OFFSETS.size)), np.empty((n, _ZOOM_OFFSETS.size))
    t, h = _CURVATURE_GRID, 1.0 / 128
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        k = cross / sp**3
        for _ in range(5):
            zoom(P, k, t, best, centre, h, _ZOOM_OFFSETS, tt, cross_z, sp_z)
            k = cross_z / sp_z**3
            t, h = tt, h * (4.0 / 32.0)
        zoom(P, k, t, best, centre, 0.0, _ZOOM_OFFSETS, tt, cross_z, sp_z)
    # the ends t = 0 and 1 are grid points, so ``best`` already holds their curvature
    return best


def _max_abs_curvature_numpy(P: np.ndarray) -> np.ndarray:
    """:func:`_max_abs_curvature` in numpy's vectorised form (finite contiguous ``P``)."""
    rows = np.arange(P.shape[0])
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        k = _abs_curvature_numpy(P, _CURVATURE_GRID)
        best = k.max(axis=1)
        centre = _CURVATURE_GRID[0, k.argmax(axis=1)]
        h = 1.0 / 128
        for _ in range(5):
            tt = np.clip(centre[:, None] + h * _ZOOM_OFFSETS[None, :], 0.0, 1.0)
            kk = _abs_curvature(P, tt)
            j = kk.argmax(axis=1)
            centre = tt[rows, j]
            best = np.maximum(best, kk[rows, j])
            h *= 4.0 / 32.0
        ends = _abs_curvature(P, _CURVE_ENDS).max(axis=1)
    return np.maximum(best, ends)


def blend_factors(phi) -> tuple[np.ndarray, np.ndarray]:
    """``(K, E)`` for turn angles ``phi`` (rad, in (0, pi)): a blend of size ``d`` has max
    ``|curvature| = K / d`` and apex deviation ``E d``.

    ``E = Q sin(phi / 2)`` exactly.  ``K`` is the maximum over the first spiral (the
    second is its mirror image), found on a 129-point grid refined five times around the
    peak; it is within ~3e-5 (relative) of the joint value
    ``(2/3) (1 - G - Q) / Q**2 * sin(phi/2) / cos(phi/2)**2`` (the curvature of the
    rounded Yang-Sukkarieh constants peaks just before the joint for small turns).
    """
    phi = np.atleast_1d(np.asarray(phi, dtype=float))
    a = np.tile([1.0, 0.0], (phi.size, 1))
    b = np.column_stack((np.cos(phi), np.sin(phi)))
    B, _ = blend_controls(np.zeros((phi.size, 2)), a, b, np.ones(phi.size))
    return _max_abs_curvature(B), SPIRAL_Q * np.sin(0.5 * phi)


#: turn angles (rad) of the table behind :func:`tabulated_blend_factors`
_TABLE_PHI = np.linspace(0.0, math.pi, 513)
#: relative head-room on the tabulated ``K`` (the interpolation error is about 2e-8)
_TABLE_HEADROOM = 1e-7


def _joint_curvature(phi: np.ndarray) -> np.ndarray:
    """``K`` at the spirals' joint (see :func:`blend_factors`), closed form."""
    half = 0.5 * phi
    return (2.0 / 3.0) * (1.0 - SPIRAL_G - SPIRAL_Q) / SPIRAL_Q**2 * np.sin(half) / np.cos(half)**2


@cache
def _peak_to_joint() -> np.ndarray:
    """``K(phi) / K_joint(phi)`` on :data:`_TABLE_PHI` (between 1 and 1 + 3.4e-5, smooth);
    computed once, on first use."""
    phi = np.clip(_TABLE_PHI, 1e-6, math.pi - 1e-6)
    return blend_factors(phi)[0] / _joint_curvature(phi)


def tabulated_blend_factors(phi) -> tuple[np.ndarray, np.ndarray]:
    """:func:`blend_factors` from the closed-form joint value times a tabulated peak ratio
    (linear interpolation, over-estimating ``K`` by at most ``1e-7`` relative, so blends
    sized by it still honour the radius); about 50 times faster, for the layout loop."""
    phi = np.atleast_1d(np.asarray(phi, dtype=float))
    ratio = np.interp(phi, _TABLE_PHI, _peak_to_joint())
    return (_joint_curvature(phi) * ratio * (1.0 + _TABLE_HEADROOM),
            SPIRAL_Q * np.sin(0.5 * phi))


def _numeric_push(phi: float, slack: float) -> float:
    """Push ``p`` (units of ``d``) with distance(``W' + p n_in``, blend) = ``slack`` (units
    of ``d``), for a slack beyond the blend's radius of curvature (where the apex is no
    longer the nearest point).

    By symmetry only the first spiral and its tangent ray matter; the distance is exact
    (a quintic's roots) and the push its root (compiled, :mod:`prfplan.curve._push_kernel`).
    The spiral is :func:`blend_controls` of the unit blend at the origin written out in
    scalars (the same operations, so the same bits), and the results are cached by
    ``(phi, slack)``: the layout's fixed point asks for the same push again and again."""
    key = (phi, slack)
    push = _PUSHES.get(key)
    if push is None:
        if len(_PUSHES) >= _PUSH_CACHE:
            _PUSHES.clear()
        c, s = math.cos(phi), math.sin(phi)
        P = np.array([[-1.0, 0.0], [-(1.0 - SPIRAL_G), 0.0], [-SPIRAL_Q, 0.0],
                      [0.5 * (-SPIRAL_Q + SPIRAL_Q * c), 0.5 * (0.0 + SPIRAL_Q * s)]])
        push = _PUSHES[key] = unit_push(P, c - 1.0, s, SPIRAL_Q * math.sin(0.5 * phi), slack)
    return push


#: numeric pushes by ``(phi rad, slack / d)`` (cleared when it holds :data:`_PUSH_CACHE`)
_PUSHES: dict[tuple[float, float], float] = {}
_PUSH_CACHE = 4096


# --------------------------------------------------------------------------- layout


@dataclass
class _State:
    """Mutable repair state: original (and inserted) vertices and per-vertex settings."""

    W: np.ndarray  # (K, 2) original vertices (never moved), start and goal included
    sigma: np.ndarray  # (K-2,) +1 left turn / -1 right turn
    slack: np.ndarray  # (K-2,) m
    scale: np.ndarray  # (K-2,) blend size factor (1 = as large as the radius asks)
    tries: np.ndarray  # (K-2,) repairs done at each vertex
    V: np.ndarray  # (K, 2) warm start of the pushed vertices
    fixed: np.ndarray  # (K-2,) bool: never pushed, given slack or dropped


@dataclass(frozen=True)
class _Layout:
    V: np.ndarray  # (K, 2) pushed vertices
    u: np.ndarray  # (K-1, 2) unit segment directions
    d: np.ndarray  # (K-2,) blend sizes
    need: np.ndarray  # (K-2,) blend sizes asked by the radius
    kmax: np.ndarray  # (K-2,) K(phi) of each blend


#: :func:`_layout_kernel.blends` constants: the joint curvature's factor (as
#: :func:`_joint_curvature` evaluates it), Q, the table head-room, the collinear and the
#: U-turn angle limits
_BLEND_CONSTS = np.array([(2.0 / 3.0) * (1.0 - SPIRAL_G - SPIRAL_Q) / SPIRAL_Q**2, SPIRAL_Q,
                          1.0 + _TABLE_HEADROOM, _COLLINEAR, math.pi - _UTURN])


class _Rounds:
    """The rounds of one :func:`_layout` call: work arrays for the polygon (``G``, starting
    from the state's warm start ``st.V``, moved in place), the per-vertex rows of
    :mod:`~prfplan.curve._layout_kernel` (``T``, ``flags``) and the kernels' argument
    lists, bound once.  A round is numpy's ``arctan2`` (see
    :mod:`~prfplan.curve._layout_kernel`) and one compiled call."""

    def __init__(self, st: _State, R: float, tol: float):
        k = len(st.V)
        n = k - 2
        self.st = st
        G = np.zeros((5, k, 2))  # the polygon work array (_layout_kernel.G_V)
        G[_kernel.G_V], G[_kernel.G_W] = st.V, st.W
        self.V, self.u = G[_kernel.G_V], G[_kernel.G_U, :k - 1]
        self.T = T = np.zeros((_kernel.ROWS, n))
        T[_kernel.SIGMA], T[_kernel.SLACK], T[_kernel.SCALE] = st.sigma, st.slack, st.scale
        self.flags = np.zeros((3, n), bool)
        self.flags[_kernel.FIXED] = st.fixed
        self.phi, self._abs_cross, self._dot = T[_kernel.PHI], T[_kernel.ABS_CROSS], T[_kernel.DOT]
        work = 4 * k
        self._step = kernel_for(_kernel.layout_step, work)
        self._advance = kernel_for(_kernel.layout_advance, work)
        params = np.empty(_kernel.P_CONSTS + len(_BLEND_CONSTS))
        params[:_kernel.P_CONSTS] = R, tol, _far(st.W)
        params[_kernel.P_CONSTS:] = _BLEND_CONSTS
        self._step_args = (G, T, self.flags, _blend_table(), params)
        self._advance_args = (G, T, params)
        kernel_for(_kernel.turns, work)(G, T)

    def run(self) -> int:
        """Rounds until the fixed point (at most 200, damped after 30): each is numpy's
        ``arctan2`` of the turns and one compiled call (blends, pushes, the step of the
        interior vertices and the new turns; numeric pushes filled in here), then the
        blends of the final polygon.  Returns the :mod:`~prfplan.curve._layout_kernel`
        status: CONVERGED (also after 200 rounds), FLIPPED (a turn flipped side or
        reversed, :attr:`bad`) or DIVERGED."""
        step, args = self._step, self._step_args
        arctan2, ab, dot, phi = np.arctan2, self._abs_cross, self._dot, self.phi
        numeric, running = _kernel.NUMERIC_PUSH, _kernel.RUNNING
        for it in range(200):
            damped = it >= 30
            arctan2(ab, dot, phi)  # numpy's arctan2, into the row the kernel reads
            status = step(*args, damped, False)
            if status == numeric:
                status = self._numeric(damped)
            if status != running:
                break
        if status == _kernel.CONVERGED or status == running:
            arctan2(ab, dot, phi)
            status = step(*args, False, True)
        return int(status)

    def _numeric(self, damped: bool) -> int:
        """The pushes whose slack is beyond the blend's radius (numeric), then the step."""
        T, phi = self.T, self.phi
        d, slack, p = T[_kernel.SIZE], T[_kernel.SLACK], T[_kernel.PUSH]
        for i, wanted in enumerate(self.flags[_kernel.NUMERIC].tolist()):
            if wanted:  # d > 0 there; plain floats: the same products and quotients
                size = d.item(i)
                p[i] = size * _numeric_push(phi.item(i), slack.item(i) / size)
        return self._advance(*self._advance_args, damped)

    @property
    def bad(self) -> np.ndarray:
        return self.flags[_kernel.BAD]

    @property
    def cross(self) -> np.ndarray:
        return self.T[_kernel.CROSS]

    def layout(self) -> _Layout:
        T = self.T
        return _Layout(self.V, self.u, T[_kernel.SIZE], T[_kernel.NEED], T[_kernel.KF])


def _layout(st: _State, R: float, tol: float) -> _Layout | tuple[np.ndarray, np.ndarray]:
    """Fixed point of directions -> blends -> pushes, or ``(bad, gentle)``: the vertices
    (0-based among the interior ones) where a push reversed the turn or flipped its side,
    and of those, the nearly straight ones (:func:`_gentle_flips`)."""
    rounds = _Rounds(st, R, tol)
    status = rounds.run()
    if status == _kernel.FLIPPED:
        bad = np.flatnonzero(rounds.bad)
        return bad, _gentle_flips(st, bad, rounds.cross)
    if status == _kernel.DIVERGED:
        # diverging pushes (tiny blends between near U-turns): smaller blends and slack
        return np.arange(len(st.slack)), np.zeros(0, int)
    return rounds.layout()


def _far(W: np.ndarray) -> float:
    """How far (m) a pushed vertex may move from its route point: ten times the route's
    extent (a push is at most a few blend sizes, each at most a segment long; numpy's
    ``np.ptp`` of the finite coordinates, in plain floats)."""
    xs, ys = W.T.tolist()
    return 10.0 * max(max(max(xs) - min(xs), max(ys) - min(ys)), 1e-300)


@cache
def _blend_table() -> np.ndarray:
    """The blend factors' table ``(2, 513)`` for the layout kernels: the turn angles
    :data:`_TABLE_PHI` and the peak ratios :func:`_peak_to_joint` (not to be written;
    not flagged read-only either: numba's dispatch takes about 1 us longer over a
    read-only array)."""
    return np.stack((_TABLE_PHI, _peak_to_joint()))


def _gentle_flips(st: _State, bad: np.ndarray, cross: np.ndarray) -> np.ndarray:
    """Those of ``bad`` whose turn flipped side and whose turn in the route as given
    (unpushed) is gentler than :data:`_GENTLE` rad."""
    seg = np.diff(st.W, axis=0)
    a, b = seg[:-1][bad], seg[1:][bad]
    given = np.arctan2(np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]),
                       np.einsum("ij,ij->i", a, b))
    return bad[(st.sigma[bad] * cross[bad] < 0) & (given < _GENTLE)]


def _settle(st: _State, R: float, tol: float) -> _Layout | None:
    """:func:`_layout` until no push flips or reverses a turn.  A nearly straight vertex
    whose turn the pushes flipped takes the other side, and if that flips too it is
    dropped (it wraps nothing that the slack would not clear; certification still checks
    the curve, and a repair puts back a corner the curve cuts); otherwise blend and slack
    are halved around the offending vertices (near U-turns between close vertices)."""
    sided: set[int] = set()
    for _ in range(40):
        lay = _layout(st, R, tol)
        if isinstance(lay, _Layout):
            return lay
        bad, flipped = lay
        gentle = [int(v) for v in flipped]
        if gentle and len(gentle) == len(bad):
            again = [v for v in gentle if v in sided]
            if again:
                _drop_vertices(st, again)
                sided = {v - sum(w < v for w in again) for v in sided if v not in again}
            else:
                st.sigma[gentle] *= -1
                sided.update(gentle)
        else:
            near = np.unique(np.clip(np.concatenate((bad - 1, bad, bad + 1)), 0,
                                     len(st.slack) - 1))
            st.scale[near] *= 0.5
            st.slack[near] *= 0.5  # a fixed vertex's slack stays 0
        st.V = st.W.copy()
    return None


def _drop_vertices(st: _State, interior: list[int]) -> None:
    """Remove interior vertices (0-based among the interior ones) from the state."""
    st.W = np.delete(st.W, [v + 1 for v in interior], axis=0)
    for name in ("sigma", "slack", "scale", "tries", "fixed"):
        setattr(st, name, np.delete(getattr(st, name), interior))


@dataclass(frozen=True)
class _Pieces:
    """One round's pieces: control points ``flat[off[p]:off[p + 1]]`` (read-only) of
    piece ``p`` in travel order (``controls``: those views), the owners ``(P, 2)``:
    ``(0, segment i)`` or ``(1, vertex j)``, the cubic pieces' control points
    ``cubics`` ``(n, 4, 2)`` in travel order, and ``rows``: ``flat`` not flagged
    read-only, for compiled calls (numba's dispatch takes about 1 us longer over a
    read-only array; nothing writes it)."""

    flat: np.ndarray
    off: np.ndarray
    owners: np.ndarray
    controls: list[np.ndarray]
    cubics: np.ndarray
    rows: np.ndarray

    def curve(self, p: int) -> BezierCurve:
        """Piece ``p`` as a curve (sharing the read-only control points)."""
        return trusted_curve(self.controls[p], copy=False)


def _build(lay: _Layout, eps: float) -> _Pieces:
    """Piece controls in travel order and their owners (see :class:`_Pieces`), in one
    compiled call (:func:`_layout_kernel.build`)."""
    V, u, d = lay.V, lay.u, lay.d
    k = len(V)
    n = k - 2
    flat = np.empty((2 * (k - 1) + 8 * n + 2, 2))
    off = np.empty(k + 2 * n + 1, np.int64)
    owners = np.empty((k + 2 * n, 2), np.int64)
    cubics = np.empty((2 * n, 4, 2))
    count, nc = kernel_for(_kernel.build, 8 * k)(
        V, u, np.ascontiguousarray(d), eps, SPIRAL_G, SPIRAL_Q, np.empty((n, 4, 2)),
        np.empty((n, 4, 2)), flat, off, owners, cubics)
    off = off[:count + 1]
    rows = flat[:int(off[-1])]
    flat = rows.view()
    flat.setflags(write=False)
    bounds = off.tolist()
    return _Pieces(flat, off, owners[:count],
                   [flat[i:j] for i, j in zip(bounds[:-1], bounds[1:], strict=True)],
                   cubics[:nc], rows)


# --------------------------------------------------------------------------- input


def _clean(route, fixed=None) -> tuple[np.ndarray, np.ndarray]:
    """Validated route with repeated and collinear points dropped (a fixed point is kept
    and passes its flag to the point it repeats); U-turns raise.  Returns the points and
    their ``fixed`` flags ``(K,)`` (start and goal False)."""
    try:
        P = np.array(route, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"route: expected a (K, 2) array of floats, found {route!r}") from exc
    require(P.ndim == 2 and P.shape[1:] == (2,) and P.shape[0] >= 2, "route",
            "shape (K, 2) with K >= 2", getattr(P, "shape", P))
    require(bool(np.isfinite(P).all()), "route", "finite values", "NaN or inf")
    F = _fixed_flags(fixed, len(P))
    eps = 1e-12 * max(1.0, float(np.abs(P).max()))
    terms = kernel_for(_kernel.route_terms, 4 * len(P))
    checks = kernel_for(_kernel.route_checks, 4 * len(P))
    while True:
        k = len(P)
        length, abs_cross, dot = np.empty(k - 1), np.empty(k - 2), np.empty(k - 2)
        if terms(P, eps, length, abs_cross, dot):  # no repeats (_drop_repeats keeps all)
            F = F.copy()
            F[0] = F[-1] = False
        else:
            P, F = _drop_repeats(P, F, eps)
            k = len(P)
            length, abs_cross, dot = np.empty(k - 1), np.empty(k - 2), np.empty(k - 2)
            terms(P, eps, length, abs_cross, dot)
        if k == 2:
            return P, F
        phi = np.arctan2(abs_cross, dot)  # numpy's (see _layout_kernel)
        uturn, flat = checks(phi, F, _COLLINEAR, math.pi - _UTURN)
        if uturn >= 0:
            raise InputError(f"route: expected no U-turns, found one at point {uturn + 1} "
                             f"{P[uturn + 1].tolist()}")
        if flat < 0:
            return P, F
        P, F = np.delete(P, flat + 1, axis=0), np.delete(F, flat + 1)


def _fixed_flags(fixed, k: int) -> np.ndarray:
    """``(k,)`` bool flags from the indices ``fixed`` of interior route points."""
    F = np.zeros(k, bool)
    if fixed is None:
        return F
    idx = np.asarray(fixed)
    require(idx.ndim == 1 and (idx.size == 0 or idx.dtype.kind in "iu"),  # integers
            "fixed", "a sequence of route indices", fixed)
    if not ((idx > 0) & (idx < k - 1)).all():
        require(False, "fixed", f"interior route indices (1 to {k - 2})", idx.tolist())
    F[idx] = True
    return F


def _drop_repeats(P: np.ndarray, F: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """``P`` without points repeating their predecessor (the goal and fixed points kept)."""
    keep = np.ones(len(P), bool)
    flags = F.copy()
    last = 0
    for k in range(1, len(P)):
        if np.hypot(*(P[k] - P[last])) > eps:
            last = k
            continue
        if k == len(P) - 1 or (flags[k] and last > 0):  # keep the later one
            keep[last] = False
            flags[k] = flags[k] or flags[last]
            last = k
        else:
            keep[k] = False
            flags[last] = flags[last] or flags[k]
    if keep.sum() < 2 or not keep[0]:
        raise InputError("route: expected distinct start and goal, found one point")
    flags[0] = flags[-1] = False
    return P[keep], flags[keep]


# --------------------------------------------------------------------------- repair


def _seg_distance(C: np.ndarray, A: np.ndarray, B: np.ndarray) -> tuple[float, float]:
    """``(distance from C to segment AB, parameter of the nearest point in [0, 1])``."""
    D = B - A
    t = float(np.clip(np.dot(C - A, D) / max(float(np.dot(D, D)), 1e-300), 0.0, 1.0))
    return float(np.hypot(*(A + t * D - C))), t


def _insertion(C: np.ndarray | None, i: int, st: _State, lay: _Layout,
               tol: float) -> tuple[int, np.ndarray, float] | None:
    """``(segment, corner, side)`` when segment ``i`` fails at a corner the original
    segment only touched (within ``tol``, away from its ends), else None."""
    if C is None:
        return None
    A, B = st.W[i], st.W[i + 1]
    dist, t = _seg_distance(C, A, B)
    length = float(np.hypot(*(B - A)))
    if dist > tol or min(t, 1.0 - t) * length <= tol:
        return None
    P, Q = lay.V[i], lay.V[i + 1]
    side = float(np.sign((C[0] - P[0]) * (Q[1] - C[1]) - (C[1] - P[1]) * (Q[0] - C[0])))
    return None if side == 0.0 else (i, C, side)


def _adjust_vertex(v: int, inside: bool | None, st: _State, base: float) -> None:
    """More slack (obstacle inside the turn) or a halved blend at interior vertex ``v``;
    without a location the two alternate."""
    k = v - 1
    if inside is None:
        inside = st.tries[k] % 2 == 0
    if inside and not st.fixed[k]:
        st.slack[k] = 2.0 * st.slack[k] + base
    else:
        st.scale[k] *= 0.5
    st.tries[k] += 1


def _inside(C: np.ndarray | None, kind: int, idx: int, v: int, st: _State) -> bool | None:
    """Is ``C`` on the inner side of the turn at vertex ``v`` of the *original* route (the
    pushed curve may already have crossed the obstacle)?  Near a blend (``kind`` 1) the
    original vertex's bisector decides, along segment ``idx`` (``kind`` 0) the side of the
    original segment's line; on the line counts as inside (a touching obstacle)."""
    if C is None:
        return None
    W = st.W
    if kind == 1:
        a, b = W[v] - W[v - 1], W[v + 1] - W[v]
        n_in = b / np.hypot(*b) - a / np.hypot(*a)
        return float(np.dot(C - W[v], n_in)) >= 0.0
    u, r = W[idx + 1] - W[idx], C - W[idx]
    return float(st.sigma[v - 1] * (u[0] * r[1] - u[1] * r[0])) >= 0.0


def _repair(failed: list[int], pieces: _Pieces, st: _State, lay: _Layout,
            locate: Locate | None, base: float) -> _State:
    """A new state with local repairs for the failing pieces."""
    st = _State(st.W.copy(), st.sigma.copy(), st.slack.copy(), st.scale.copy(),
                st.tries.copy(), lay.V.copy(), st.fixed.copy())
    inserts: dict[int, tuple[int, np.ndarray, float]] = {}
    adjusted: set[int] = set()
    K = len(st.W)
    owners = pieces.owners.tolist()
    for f in failed:
        kind, idx = owners[f]
        if kind == 1 and idx in adjusted:  # the other spiral of an adjusted blend
            continue
        C = None
        if locate is not None:
            found = locate(pieces.curve(f).evaluate_unchecked(_LOCATE_T))  # trusted t
            C = None if found is None else np.asarray(found, dtype=float).reshape(2)
        ins = _insertion(C, idx, st, lay, max(base, 1e-9)) if kind == 0 else None
        if ins is not None and idx not in inserts:
            inserts[idx] = ins
            continue
        ends = (idx,) if kind == 1 else (idx, idx + 1)
        for v in ends:
            if 0 < v < K - 1 and v not in adjusted:
                adjusted.add(v)
                _adjust_vertex(v, _inside(C, kind, idx, v, st), st, base)
    for i in sorted(inserts, reverse=True):
        _, C, side = inserts[i]
        st.W = np.insert(st.W, i + 1, C, axis=0)
        st.V = np.insert(st.V, i + 1, C, axis=0)
        st.sigma = np.insert(st.sigma, i, side)
        st.slack = np.insert(st.slack, i, base)
        st.scale = np.insert(st.scale, i, 1.0)
        st.tries = np.insert(st.tries, i, 0)
        st.fixed = np.insert(st.fixed, i, False)
    return st


# --------------------------------------------------------------------------- main


#: parameters at which a failing piece is sampled for ``locate``
_LOCATE_T = np.linspace(0.0, 1.0, 65)


#: ``_lengths``' 8 panels x 16-point Gauss-Legendre rule on [0, 1]: parameters ``(128,)``,
#: Bernstein weights of the hodograph ``(128,)`` each, and the node weights ``(128,)``
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_LEN_T = ((np.arange(8)[:, None] + 0.5 * (_GL_X[None, :] + 1.0)) / 8.0).reshape(-1)
_LEN_S = 1.0 - _LEN_T
_LEN_C0 = _LEN_S * _LEN_S
_LEN_C1 = 2 * _LEN_S * _LEN_T
_LEN_C2 = _LEN_T * _LEN_T
_LEN_W = np.tile(_GL_W, 8)


def _lengths(pieces: _Pieces) -> float:
    """Sum of arc lengths: exact for segments, 8 x 16-point Gauss-Legendre for cubics (the
    speeds summed in one compiled call, the weighted sum numpy's dot product)."""
    columns = np.empty(_LEN_W.size)
    total, cubics = kernel_for(_kernel.line_and_cubic_sums, 8 * len(pieces.flat))(
        pieces.rows, pieces.off, _LEN_C0, _LEN_C1, _LEN_C2, columns)
    total = float(total)
    if cubics:
        total += float(columns @ _LEN_W) / 16.0
    return total


def _result(pieces: _Pieces, verdicts: list[tuple[bool, float]], lay: _Layout,
            repairs: int) -> SmoothCurve:
    cubics = pieces.cubics
    kmax = float(_max_abs_curvature(cubics).max()) * (1.0 + 1e-9) if cubics.size else 0.0
    met = bool(np.all(lay.d >= lay.need * (1.0 - 1e-9)))
    clearance = min(map(_SECOND, verdicts), default=-math.inf)
    V = lay.V.copy()
    V.setflags(write=False)
    d = lay.d.copy()
    d.setflags(write=False)
    return SmoothCurve(tuple(map(_TRUSTED_VIEW, pieces.controls)),
                       all(map(_FIRST, verdicts)), float(clearance), kmax,
                       _lengths(pieces), met, V, d, repairs, cubics)


_FIRST, _SECOND = operator.itemgetter(0), operator.itemgetter(1)
#: a piece's curve over its read-only control points, shared
_TRUSTED_VIEW = partial(trusted_curve, copy=False)


def _certify_round(pieces: _Pieces, cache: dict[bytes, tuple[bool, float]],
                   certify: Certify, certify_batch: CertifyBatch | None
                   ) -> list[tuple[bool, float]]:
    """The verdicts of one round's pieces, in order: each piece not in ``cache`` (by
    control points) is certified once, first occurrence first -- by ``certify`` piece by
    piece or, given ``certify_batch``, all of them in one call (the same pieces in the same
    order, so the same verdicts).  Control points that are not finite raise
    :class:`InputError` (from :class:`BezierCurve`)."""
    if not np.isfinite(pieces.flat).all():
        for c in pieces.controls:
            BezierCurve(c)
    keys = list(map(np.ndarray.tobytes, pieces.controls))
    if certify_batch is not None:
        todo: dict[bytes, np.ndarray] = {}
        for key, c in zip(keys, pieces.controls, strict=True):
            if key not in cache and key not in todo:
                todo[key] = c
        if todo:
            found = certify_batch(
                PieceControls(pieces.controls, pieces.rows, pieces.off)  # all, in order
                if len(todo) == len(keys) else list(todo.values()))
            for key, (ok, clr) in zip(todo, found, strict=True):  # strict: one per piece
                cache[key] = (bool(ok), float(clr))
        return [cache[key] for key in keys]
    verdicts = []
    for p, key in enumerate(keys):
        if key not in cache:
            ok, clr = certify(pieces.curve(p))
            cache[key] = (bool(ok), float(clr))
        verdicts.append(cache[key])
    return verdicts


def _unsettled(W: np.ndarray, max_repairs: int) -> SmoothCurve:
    """No layout at all: the route itself, uncertified."""
    n = len(W) - 2
    lay = _Layout(W.copy(), np.zeros((len(W) - 1, 2)), np.zeros(n), np.full(n, np.inf),
                  np.zeros(n))
    flat = np.repeat(W, 2, axis=0)[1:-1].copy()
    flat.setflags(write=False)
    off = np.arange(0, len(flat) + 1, 2)
    bounds = off.tolist()
    pieces = _Pieces(flat, off, np.column_stack((np.zeros(n + 1, np.int64), np.arange(n + 1))),
                     [flat[i:j] for i, j in zip(bounds[:-1], bounds[1:], strict=True)],
                     np.zeros((0, 4, 2)), flat)
    return _result(pieces, [(False, -math.inf)] * len(pieces.controls), lay, max_repairs)


def smooth_route(route, certify: Certify, *, min_turn_radius: float, slack: float,
                 max_repairs: int = 8, locate: Locate | None = None,
                 fixed=None, certify_batch: CertifyBatch | None = None) -> SmoothCurve:
    """G2 curve from ``route[0]`` to ``route[-1]`` around the route polyline (see module).

    ``route`` ``(K, 2)`` (m, K >= 2); ``certify(piece) -> (ok, clearance m)``;
    ``min_turn_radius`` (m) asked of every blend; ``slack`` (m) the curve keeps outside
    each original interior vertex; ``max_repairs``: re-certification rounds after the
    first; ``locate(points (S, 2)) -> obstacle point (2,) or None`` (optional) says where
    a failing piece collides, to choose the repair.  ``fixed`` (optional): indices of
    interior route points that stay where they are (never pushed, given slack or
    dropped; their blends may only shrink), e.g. to make the curve run straight along a
    given line: between two fixed points, and along collinear fixed points, it is a
    straight segment.  Repeated and collinear route points are dropped; a U-turn raises
    :class:`InputError`.  Failure (no certified curve) is a
    result with ``ok=False``.  ``certify_batch(controls) -> [(ok, clearance m)]``
    (optional) certifies a round's uncertified pieces, given by their control points
    (read-only ``(K, 2)`` arrays; a :class:`PieceControls` when they are all the
    round's pieces), in one call, in travel order, with the verdicts ``certify`` would
    give them one by one (it is then used instead).
    """
    R = non_negative_metres(min_turn_radius, "min_turn_radius")
    s = non_negative_metres(slack, "slack")
    require(isinstance(max_repairs, (int, np.integer)) and not isinstance(max_repairs, bool)
            and max_repairs >= 0, "max_repairs", "an integer >= 0", max_repairs)
    W, F = _clean(route, fixed)
    scale = max(1.0, float(np.abs(W).max()))
    n = len(W) - 2
    sigma = np.empty(n)
    kernel_for(_kernel.sides, 4 * len(W))(W, sigma)
    st = _State(W, sigma, np.where(F[1:-1], 0.0, s), np.ones(n), np.zeros(n, int), W.copy(),
                F[1:-1].copy())
    cache: dict[bytes, tuple[bool, float]] = {}
    base = max(s, 1e-6 * scale)
    last: tuple | None = None  # the latest round's (pieces, verdicts, layout, round)
    for rnd in range(int(max_repairs) + 1):
        lay = _settle(st, R, 1e-10 * scale)
        if lay is None:
            break
        pieces = _build(lay, 1e-12 * scale)
        verdicts = _certify_round(pieces, cache, certify, certify_batch)
        last = (pieces, verdicts, lay, rnd)
        if all(map(_FIRST, verdicts)):
            break
        failed = [k for k, (ok, _) in enumerate(verdicts) if not ok]
        st = _repair(failed, pieces, st, lay, locate, base)
    if last is None:
        return _unsettled(W, int(max_repairs))
    return _result(*last)  # the metrics of the returned round only
