"""Differential-drive model: wheel <-> body maps, saturation, acceleration limit, exact step."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prfplan.errors import InputError
from prfplan.robot.model import DEFAULT_ROBOT, DiffDrive, Pose, step, unicycle_step

D = DiffDrive()
speeds = st.floats(-30.0, 30.0, allow_nan=False)
body_v = st.floats(-2.0, 2.0, allow_nan=False)
body_w = st.floats(-20.0, 20.0, allow_nan=False)


def test_defaults_and_derived_limits():
    assert (D.track, D.wheel_radius, D.max_wheel_speed, D.max_wheel_accel, D.radius) == (
        0.30, 0.05, 10.0, 20.0, 0.15)
    assert D.v_max == pytest.approx(0.5)
    assert D.a_max == pytest.approx(1.0)
    assert D.omega_max == pytest.approx(2 * 0.05 * 10 / 0.3)
    assert D.alpha_max == pytest.approx(2 * 0.05 * 20 / 0.3)


def test_from_robot_object_mapping_and_errors():
    obj = SimpleNamespace(track=0.4, wheel_radius=0.1, max_wheel_speed=5, max_wheel_accel=8,
                          radius=0.25, margin=0.05)
    d = DiffDrive.from_robot(obj)
    assert (d.track, d.wheel_radius, d.max_wheel_speed, d.max_wheel_accel, d.radius) == (
        0.4, 0.1, 5.0, 8.0, 0.25)
    assert DiffDrive.from_robot({"track": 0.5}) == DiffDrive(track=0.5)
    assert DiffDrive.from_robot({}) == DiffDrive(**DEFAULT_ROBOT)
    assert DiffDrive.from_robot(d) is d
    with pytest.raises(InputError, match="wheel_radius"):
        DiffDrive.from_robot(SimpleNamespace(track=0.3, max_wheel_speed=1, max_wheel_accel=1,
                                             radius=0.1))
    for key, bad in [("track", -0.3), ("wheel_radius", 0.0), ("max_wheel_speed", math.nan),
                     ("max_wheel_accel", math.inf), ("radius", "big"), ("radius", -0.1),
                     ("track", True)]:
        with pytest.raises(InputError, match=key):
            DiffDrive(**{key: bad})
        with pytest.raises(InputError, match=key):
            DiffDrive.from_robot({key: bad})
    assert DiffDrive(radius=0.0).radius == 0.0  # a point robot has a drive too


@given(speeds, speeds)
def test_wheels_body_round_trip(wl, wr):
    v, w = D.wheels_to_body(wl, wr)
    wl2, wr2 = D.body_to_wheels(v, w)
    assert wl2 == pytest.approx(wl, abs=1e-9)
    assert wr2 == pytest.approx(wr, abs=1e-9)


def test_wheels_body_known_values_and_arrays():
    assert D.wheels_to_body(10.0, 10.0) == pytest.approx((0.5, 0.0))
    assert D.wheels_to_body(-10.0, 10.0) == pytest.approx((0.0, D.omega_max))
    wl = np.array([1.0, -2.0, 3.0])
    wr = np.array([4.0, 5.0, -6.0])
    v, w = D.wheels_to_body(wl, wr)
    back = D.body_to_wheels(v, w)
    np.testing.assert_allclose(back[0], wl)
    np.testing.assert_allclose(back[1], wr)


def _rk4(state, v, w, dt, n=2000):
    def f(s):
        return np.array([v * math.cos(s[2]), v * math.sin(s[2]), w])

    s = np.array(state, dtype=float)
    h = dt / n
    for _ in range(n):
        k1 = f(s)
        k2 = f(s + 0.5 * h * k1)
        k3 = f(s + 0.5 * h * k2)
        k4 = f(s + h * k3)
        s = s + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return s


@settings(max_examples=40, deadline=None)
@given(st.floats(-5, 5), st.floats(-5, 5), st.floats(-7, 7), body_v,
       st.one_of(st.just(0.0), st.floats(-1e-7, 1e-7), body_w), st.floats(0.001, 1.0))
def test_step_matches_rk4(x, y, th, v, w, dt):
    exact = unicycle_step(np.array([x, y, th]), v, w, dt)
    np.testing.assert_allclose(exact, _rk4([x, y, th], v, w, dt), atol=1e-9)


def test_step_exact_arc_and_straight():
    # quarter circle of radius 1: v = 1, omega = 1 for pi/2 s from (1, 0) heading +y
    end = unicycle_step(np.array([1.0, 0.0, math.pi / 2]), 1.0, 1.0, math.pi / 2)
    np.testing.assert_allclose(end, [0.0, 1.0, math.pi], atol=1e-12)
    end = unicycle_step(np.array([0.0, 0.0, 0.0]), 0.5, 0.0, 2.0)
    np.testing.assert_allclose(end, [1.0, 0.0, 0.0], atol=1e-15)


def test_step_pose_scalar_and_vectorised_agree():
    rng = np.random.default_rng(1)
    states = rng.uniform(-3, 3, size=(50, 3))
    wl = rng.uniform(-10, 10, size=50)
    wr = rng.uniform(-10, 10, size=50)
    batch = step(D, states, wl, wr, 0.05)
    for i in range(50):
        p = D.step(Pose.from_array(states[i]), wl[i], wr[i], 0.05)
        assert isinstance(p, Pose)
        np.testing.assert_allclose(p.as_array(), batch[i], atol=1e-12)
    # pure: the input is untouched, zero wheel speeds keep the pose exactly
    before = states.copy()
    np.testing.assert_array_equal(step(D, states, 0.0, 0.0, 0.3), before)
    np.testing.assert_array_equal(states, before)
    with pytest.raises(InputError):
        unicycle_step(np.zeros(2), 1.0, 0.0, 0.1)


@given(body_v, body_w)
def test_saturate_keeps_curvature_and_limits(v, w):
    vs, ws = D.saturate(v, w)
    wl, wr = D.body_to_wheels(vs, ws)
    assert max(abs(wl), abs(wr)) <= D.max_wheel_speed * (1 + 1e-12)
    # one factor k in (0, 1] on both: same direction, same curvature
    assert vs * w == pytest.approx(ws * v, abs=1e-12)
    assert vs * v >= 0 and ws * w >= 0
    assert abs(vs) <= abs(v) + 1e-15 and abs(ws) <= abs(w) + 1e-15
    wl0, wr0 = D.body_to_wheels(v, w)
    if max(abs(wl0), abs(wr0)) <= D.max_wheel_speed:
        assert (vs, ws) == (v, w)
    else:
        assert max(abs(wl), abs(wr)) == pytest.approx(D.max_wheel_speed)


def test_saturate_arrays():
    v = np.array([0.1, 1.0, -2.0, 0.0])
    w = np.array([0.0, 1.0, 3.0, 50.0])
    vs, ws = D.saturate(v, w)
    wl, wr = D.body_to_wheels(vs, ws)
    assert np.all(np.maximum(abs(wl), abs(wr)) <= D.max_wheel_speed * (1 + 1e-12))
    np.testing.assert_allclose(vs * w, ws * v, atol=1e-12)
    assert (vs[0], ws[0]) == (0.1, 0.0)


@settings(max_examples=200)
@given(body_v, body_w, body_v, body_w, st.floats(0.001, 0.1))
def test_accel_limit_respects_limits(v, w, vp, wp, dt):
    v, w = D.saturate(v, w)
    vp, wp = D.saturate(vp, wp)
    vo, wo = D.accel_limit(v, w, vp, wp, dt)
    l0, r0 = D.body_to_wheels(vp, wp)
    l1, r1 = D.body_to_wheels(vo, wo)
    tol = 1e-9
    assert abs(l1 - l0) <= D.max_wheel_accel * dt + tol
    assert abs(r1 - r0) <= D.max_wheel_accel * dt + tol
    assert max(abs(l1), abs(r1)) <= D.max_wheel_speed + tol
    ld, rd = D.body_to_wheels(v, w)
    if abs(ld - l0) <= D.max_wheel_accel * dt and abs(rd - r0) <= D.max_wheel_accel * dt:
        assert (vo, wo) == (v, w)


def test_accel_limit_keeps_curvature_when_it_can():
    dt = 0.02
    # accelerating on an arc: the arc's curvature is kept, speed grows by one step's worth
    vo, wo = D.accel_limit(0.5, 1.0, 0.1, 0.2, dt)
    assert wo / vo == pytest.approx(2.0)
    l0, r0 = D.body_to_wheels(0.1, 0.2)
    l1, r1 = D.body_to_wheels(vo, wo)
    assert max(abs(l1 - l0), abs(r1 - r0)) == pytest.approx(D.max_wheel_accel * dt)
    # stopping from a crawl: exactly zero in one step
    assert D.accel_limit(0.0, 0.0, 0.01, 0.0, dt) == (0.0, 0.0)
    # from a turn in place to a straight line: no common factor, wheels ramp together
    vo, wo = D.accel_limit(0.5, 0.0, 0.0, 3.0, dt)
    l1, r1 = D.body_to_wheels(vo, wo)
    l0, r0 = D.body_to_wheels(0.0, 3.0)
    assert max(abs(l1 - l0), abs(r1 - r0)) == pytest.approx(D.max_wheel_accel * dt)
