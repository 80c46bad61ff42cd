"""Minimum-time velocity profile: analytic cases and limit properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prfplan.errors import InputError
from prfplan.robot.model import DiffDrive
from prfplan.trajectory import (
    bang_bang_time,
    path_geometry,
    sample_profile,
    traversal_time,
    turn_in_place_time,
    velocity_profile,
)

D = DiffDrive()  # v_max 0.5 m/s, a_max 1 m/s^2, track 0.3 m
# Analytic times hold to ~1e-7: a speed peak closer than 1e-6 (1 + s) m to a sample is
# not inserted (its arc length would lose the digits that keep accelerations exact).


def _arc(R, angle, n):
    th = np.linspace(0.0, angle, n)
    return np.column_stack([R * np.sin(th), R * (1 - np.cos(th))])


def _check_limits(profile, drive, rel=1e-9):
    """Per-entry wheel speeds and per-piece wheel accelerations within the limits."""
    b, r = drive.track, drive.wheel_radius
    s, v, t, k = profile.s, profile.v, profile.t, profile.kappa
    wl = v * (1 - k * b / 2) / r
    wr = v * (1 + k * b / 2) / r
    assert np.all(np.abs(wl) <= drive.max_wheel_speed * (1 + rel))
    assert np.all(np.abs(wr) <= drive.max_wheel_speed * (1 + rel))
    assert np.all(np.diff(s) >= 0) and np.all(np.diff(t) >= 0) and np.all(v >= 0)
    mov = np.diff(s) > 0
    dt = 2 * np.diff(s)[mov] / (v[:-1][mov] + v[1:][mov])  # trapezoidal piece times
    # t is their running sum (and turn-in-place times), up to rounding
    np.testing.assert_allclose(np.diff(t)[mov], dt, rtol=1e-9, atol=1e-13 * (1 + t[-1]))
    # discrete wheel accelerations over each moving piece
    for w in (wl, wr):
        acc = np.abs(np.diff(w)[mov]) / dt
        assert np.all(acc <= drive.max_wheel_accel * (1 + rel) + 1e-12)
    # the continuous bound (includes the dkappa/ds term): |a| g + c u_hi <= r A
    u = v**2
    ds = np.diff(s)[mov]
    g = 1 + b / 2 * np.maximum(np.abs(k[:-1]), np.abs(k[1:]))[mov]
    c = b / 2 * np.abs(np.diff(k))[mov] / ds
    lhs = np.abs(np.diff(u)[mov]) / (2 * ds) * g + c * np.maximum(u[:-1], u[1:])[mov]
    assert np.all(lhs <= drive.a_max * (1 + rel) + 1e-12)


def test_straight_line_trapezoid_and_triangle():
    p = velocity_profile(np.array([[0.0, 0.0], [2.0, 0.0]]), D)
    assert p.total_time == pytest.approx(2 * 0.5 + (2 - 0.25) / 0.5, rel=1e-12)  # 4.5 s
    assert p.v.max() == pytest.approx(0.5)
    p = velocity_profile(np.array([[0.0, 0.0], [0.1, 0.0]]), D)
    assert p.total_time == pytest.approx(2 * math.sqrt(0.1 / 1.0), rel=1e-12)
    assert p.v.max() == pytest.approx(math.sqrt(0.1))


@settings(max_examples=60, deadline=None)
@given(
    st.floats(0.01, 20.0),
    st.integers(2, 60),
    st.floats(0.1, 0.8),
    st.floats(0.02, 0.2),
    st.floats(1.0, 30.0),
    st.floats(1.0, 60.0),
    st.floats(-3.2, 3.2),
)
def test_straight_line_matches_bang_bang(L, n, b, r, wmax, amax, heading):
    d = DiffDrive(track=b, wheel_radius=r, max_wheel_speed=wmax, max_wheel_accel=amax)
    x = np.linspace(0.0, L, n)
    pts = np.column_stack([x * math.cos(heading), x * math.sin(heading)]) + [3.0, -1.0]
    p = velocity_profile(pts, d)
    vmax, a = r * wmax, r * amax
    expect = (L / vmax + vmax / a) if L >= vmax**2 / a else 2 * math.sqrt(L / a)
    assert p.total_time == pytest.approx(expect, rel=1e-7)
    assert bang_bang_time(L, vmax, a) == pytest.approx(expect, rel=1e-12)
    assert p.length == pytest.approx(L, rel=1e-12)
    _check_limits(p, d)


@settings(max_examples=30, deadline=None)
@given(st.floats(0.1, 5.0), st.floats(0.05, 6.0))
def test_circle_speed_is_curvature_limited(R, angle):
    n = max(20, int(R * angle / 0.02))
    p = velocity_profile(_arc(R, angle, n), D)
    cruise = D.v_max / (1 + D.track / (2 * R))
    a = D.a_max / (1 + D.track / (2 * R))
    # cruise, or the top of the triangle (the polyline is a little shorter than the arc)
    assert p.v.max() == pytest.approx(min(cruise, math.sqrt(a * p.length)), rel=1e-6)
    peak = min(cruise, math.sqrt(a * R * angle))
    np.testing.assert_allclose(p.kappa, 1 / R, rtol=1e-6)
    # the same from (s, kappa) arrays
    s = np.linspace(0, R * angle, n)
    q = velocity_profile(s, D, kappa=np.full(n, 1 / R))
    assert q.v.max() == pytest.approx(peak, rel=1e-12)
    assert np.all(q.v <= cruise * (1 + 1e-12))
    assert q.xy is None
    np.testing.assert_allclose(q.heading[-1], angle, rtol=1e-12)
    # accelerating at a_max / (1 + b / (2R)) from and to rest, cruising in between
    assert q.total_time == pytest.approx(bang_bang_time(R * angle, cruise, a), rel=1e-7)
    assert p.total_time == pytest.approx(q.total_time, rel=2e-3)
    _check_limits(p, D)
    _check_limits(q, D)


@st.composite
def wiggly_paths(draw):
    n = draw(st.integers(3, 40))
    steps = draw(st.lists(st.floats(0.01, 0.5), min_size=n - 1, max_size=n - 1))
    turns = draw(st.lists(st.floats(-1.2, 1.2), min_size=n - 1, max_size=n - 1))
    h = np.cumsum(turns)
    d = np.column_stack([np.cos(h), np.sin(h)]) * np.array(steps)[:, None]
    return np.vstack([[0.0, 0.0], np.cumsum(d, axis=0)])


@settings(max_examples=80, deadline=None)
@given(wiggly_paths(), st.floats(0.0, 0.6), st.floats(0.0, 0.6))
def test_limits_hold_on_arbitrary_polylines(pts, v0, v1):
    p = velocity_profile(pts, D, v_start=v0, v_end=v1)
    _check_limits(p, D)
    assert p.v[0] <= min(v0, D.v_max) + 1e-12
    assert p.v[-1] <= min(v1, D.v_max) + 1e-12
    assert p.total_time > 0 and np.isfinite(p.total_time)
    # corners (turn > 45 deg) are stops with a turn in place of the minimum duration
    same = np.flatnonzero(np.diff(p.s) == 0)
    for i in same:
        assert p.v[i] == 0 and p.v[i + 1] == 0
        assert p.t[i + 1] - p.t[i] == pytest.approx(
            turn_in_place_time(p.heading[i + 1] - p.heading[i], D), rel=1e-12)
        assert abs(p.heading[i + 1] - p.heading[i]) > math.pi / 4
    # xy lies on the input polyline, starts and ends at its ends
    np.testing.assert_allclose(p.xy[0], pts[0])
    np.testing.assert_allclose(p.xy[-1], pts[-1])


@settings(max_examples=30, deadline=None)
@given(wiggly_paths())
def test_faster_wheels_never_slower(pts):
    t1 = traversal_time(pts, D)
    t2 = traversal_time(pts, DiffDrive(max_wheel_speed=20.0, max_wheel_accel=40.0))
    assert t2 <= t1 * (1 + 1e-9)


def test_turn_in_place_time_and_corner():
    # pi/2: each wheel turns (pi/2) * 0.3 / 0.1 = 4.712 rad < 10^2/20 -> triangle
    phi = math.pi / 2 * 0.3 / 0.1
    assert turn_in_place_time(math.pi / 2, D) == pytest.approx(2 * math.sqrt(phi / 20))
    # pi: 9.42 rad > 5 rad -> trapezoid
    phi = math.pi * 0.3 / 0.1
    assert turn_in_place_time(-math.pi, D) == pytest.approx(phi / 10 + 10 / 20)
    assert turn_in_place_time(0.0, D) == 0.0
    p = velocity_profile(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), D)
    leg = bang_bang_time(1.0, 0.5, 1.0)
    assert p.total_time == pytest.approx(2 * leg + turn_in_place_time(math.pi / 2, D))
    assert p.turn_time == pytest.approx(turn_in_place_time(math.pi / 2, D))
    k = np.flatnonzero(np.diff(p.s) == 0)
    assert len(k) == 1 and p.s[k[0]] == pytest.approx(1.0) and p.v[k[0]] == 0.0
    assert p.heading[k[0] + 1] - p.heading[k[0]] == pytest.approx(math.pi / 2)


def test_start_heading_adds_turn_and_s_kappa_turns():
    pts = np.array([[0.0, 0.0], [1.0, 0.0]])
    p = velocity_profile(pts, D, start_heading=math.pi / 2)
    assert p.total_time == pytest.approx(turn_in_place_time(math.pi / 2, D) + 2.5)
    assert p.heading[0] == pytest.approx(math.pi / 2) and p.heading[1] == pytest.approx(0.0)
    assert velocity_profile(pts, D, start_heading=0.0).total_time == pytest.approx(2.5)
    q = velocity_profile(np.array([0.0, 1.0, 2.0]), D, kappa=np.zeros(3),
                         turns=[0.0, -math.pi / 2, 0.0])
    assert q.total_time == pytest.approx(5.0 + turn_in_place_time(math.pi / 2, D))


def test_sample_profile_consistent():
    p = velocity_profile(_arc(1.0, 2.0, 200), D)
    t = np.linspace(0, p.total_time, 2001)
    s, v = sample_profile(p, t)
    assert s[0] == 0 and s[-1] == pytest.approx(p.length)
    assert np.all(np.diff(s) >= -1e-15)
    assert np.all(v >= 0) and np.all(v <= D.v_max)
    # ds/dt = v (central differences)
    mid = 0.5 * (v[1:] + v[:-1])
    np.testing.assert_allclose(np.diff(s) / np.diff(t), mid, atol=2e-3)
    # at the entry times it reproduces the entries
    s_e, v_e = sample_profile(p, p.t)
    np.testing.assert_allclose(s_e, p.s, atol=1e-12)
    np.testing.assert_allclose(v_e, p.v, atol=1e-12)
    assert sample_profile(p, -1.0) == (0.0, 0.0)
    assert sample_profile(p, 1e9)[0] == pytest.approx(p.length)


def test_geometry_and_degenerate_inputs():
    g = path_geometry(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [1.0, 1.0]]))
    assert len(g.points) == 3 and g.corner.tolist() == [False, True, False]
    one = velocity_profile(np.array([[2.0, 3.0]]), D)
    assert one.total_time == 0.0 and one.xy.tolist() == [[2.0, 3.0]]
    with pytest.raises(InputError, match="points"):
        velocity_profile(np.zeros((3, 3)), D)
    with pytest.raises(InputError, match="points"):
        velocity_profile(np.array([[0.0, np.nan], [1.0, 0.0]]), D)
    with pytest.raises(InputError, match="v_start"):
        velocity_profile(np.array([[0.0, 0.0], [1.0, 0.0]]), D, v_start=-1.0)
    with pytest.raises(InputError, match="s"):
        velocity_profile(np.array([0.0, 0.0, 1.0]), D, kappa=np.zeros(3))
    with pytest.raises(InputError, match="kappa"):
        velocity_profile(np.array([0.0, 1.0]), D, kappa=np.zeros(3))
    p = velocity_profile(np.array([[0.0, 0.0], [1.0, 0.0]]), D)
    with pytest.raises(ValueError):
        p.v[0] = 1.0  # read-only arrays
    # any robot-like object works as the drive
    assert traversal_time(np.array([[0.0, 0.0], [2.0, 0.0]]), {"max_wheel_speed": 5.0}) == \
        pytest.approx(2 * 0.25 + (2 - 0.0625) / 0.25)
