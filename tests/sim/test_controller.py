"""Closed-loop tracking: limits in the log, time vs the profile, cross-track error, stop."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.special import comb

from prfplan.errors import InputError
from prfplan.sim import CONTROLLERS, DiffDrive, Pose, Reference, cross_track_error, track
from prfplan.trajectory import velocity_profile

D = DiffDrive()  # track 0.30, wheel radius 0.05, 10 rad/s, 20 rad/s^2, radius 0.15
DT = 0.02
NAMES = sorted(CONTROLLERS)


def bezier(control, n=4000):
    P = np.asarray(control, dtype=float)
    N = len(P) - 1
    t = np.linspace(0.0, 1.0, n)[:, None]
    return sum(comb(N, k) * t**k * (1 - t) ** (N - k) * P[k] for k in range(N + 1))


def resample(pts, ds=0.05):
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    q = np.linspace(0.0, s[-1], int(np.ceil(s[-1] / ds)) + 1)
    return np.column_stack([np.interp(q, s, pts[:, 0]), np.interp(q, s, pts[:, 1])])


def sine(length_x=8.0, amp=0.5, wave=4.0):
    x = np.linspace(0.0, length_x, 4000)
    return resample(np.column_stack([x, amp * np.sin(2 * np.pi * x / wave)]))


CURVES = {
    "quintic": resample(bezier([[0, 0], [1, 0], [1, 2], [3, 2], [3, 0], [4, 1]])),
    "sine": sine(),
    "circle": resample(np.column_stack([np.cos(np.linspace(0, 2 * np.pi, 800)),
                                        np.sin(np.linspace(0, 2 * np.pi, 800))])),
}


def check_log(log, drive=D, dt=DT, time_floor=0.05):
    """The tracking properties the issue asks for."""
    wmax, amax = drive.max_wheel_speed, drive.max_wheel_accel
    assert np.all(np.abs(log.wl) <= wmax + 1e-9)
    assert np.all(np.abs(log.wr) <= wmax + 1e-9)
    for w in (log.wl, log.wr):
        acc = np.abs(np.diff(np.concatenate([[0.0], w]))) / dt  # starts at rest
        assert np.all(acc <= amax * (1 + 1e-9) + 1e-9)
    T = log.profile.total_time
    assert log.reached
    assert log.arrival_time <= 1.10 * T
    assert log.arrival_time >= T - time_floor
    assert log.max_cross_track <= 0.5 * drive.radius
    gx, gy = log.profile.xy[-1]
    end = log.final_pose
    assert math.hypot(end.x - gx, end.y - gy) <= 0.02
    assert log.v[-1] == 0.0 and log.omega[-1] == 0.0
    assert log.wl[-1] == 0.0 and log.wr[-1] == 0.0


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("curve", sorted(CURVES))
def test_tracks_smooth_curves(name, curve):
    log = track(CURVES[curve], D, name, DT)
    check_log(log)
    # on these curves both controllers are well inside the requirements
    assert log.max_cross_track <= 0.02
    assert log.arrival_time <= 1.02 * log.profile.total_time


@st.composite
def lattice_paths(draw):
    """PRF-like control polygons: monotone staircases on a grid (cell 0.5..1.5 m)."""
    m = draw(st.integers(2, 5))
    n = draw(st.integers(1, 4))
    moves = draw(st.permutations([0] * n + [1] * m))
    cell = draw(st.floats(0.5, 1.5))
    p = [(0.0, 0.0)]
    for mv in moves:
        x, y = p[-1]
        p.append((x + cell, y) if mv else (x, y + cell))
    return np.array(p)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(lattice_paths(), st.sampled_from(NAMES))
def test_tracks_bc_prf_curves(control, name):
    """Bezier curves over lattice-path nodes (BC-PRF curves), sampled 5 cm apart."""
    log = track(resample(bezier(control)), D, name, DT)
    check_log(log)


@pytest.mark.parametrize("name", NAMES)
def test_corners_turn_in_place(name):
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 1.0], [2.0, 0.0]])
    log = track(pts, D, name, DT)
    # pure pursuit stops within 3 mm of each corner, which saves up to ~0.08 s per stop
    check_log(log, time_floor=0.05 if name == "kanayama" else 0.3)
    # the robot really turned on the spot at (1, 0): it was there while its heading swept
    near = np.hypot(log.x - 1.0, log.y - 0.0) < 0.02
    assert np.ptp(np.unwrap(log.theta)[near]) > 0.9 * math.pi / 2
    assert log.max_cross_track <= 0.03


@pytest.mark.parametrize("name", NAMES)
def test_stays_at_rest_after_arrival(name):
    log = track(CURVES["quintic"], D, name, DT, hold=2.0)
    i = int(np.searchsorted(log.t, log.arrival_time))
    assert log.t[-1] >= log.arrival_time + 2.0 - 1e-9
    assert np.all(log.v[i:] == 0.0) and np.all(log.omega[i:] == 0.0)
    for a in (log.x, log.y, log.theta):
        assert np.all(a[i:] == a[i])
    # and it had come to rest smoothly: speeds fall monotonically over the last 0.5 s
    j = int(np.searchsorted(log.t, log.arrival_time - 0.5))
    assert np.all(np.diff(np.abs(log.v[j:i + 1])) <= 1e-12)


def test_start_off_the_path_heading_turns_first():
    pts = CURVES["sine"]
    log = track(pts, D, "kanayama", DT, start=Pose(0.0, 0.0, math.pi))
    assert log.profile.turn_time > 0
    check_log(log)


def test_reference_follows_the_profile():
    prof = velocity_profile(CURVES["quintic"], D)
    ref = Reference(prof)
    t = np.linspace(0.0, prof.total_time, 3001)
    r = ref.sample(t)
    np.testing.assert_allclose(r[0, :3], [*prof.xy[0], prof.heading[0]], atol=1e-12)
    np.testing.assert_allclose(r[-1, :3], [*prof.xy[-1], prof.heading[-1]], atol=1e-12)
    assert np.max(cross_track_error(r[:, :2], prof.xy)) < 1e-12
    # positions advance by the reference speed
    step = np.hypot(*np.diff(r[:, :2], axis=0).T)
    np.testing.assert_allclose(step, 0.5 * (r[1:, 3] + r[:-1, 3]) * np.diff(t), atol=1e-4)
    assert ref.at(-1.0)[3:] == (0.0, 0.0) and ref.at(1e6)[3:] == (0.0, 0.0)


def test_cross_track_error_and_registry():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    q = np.array([[0.5, 0.2], [1.3, 0.5], [2.0, 2.0], [-1.0, 0.0]])
    np.testing.assert_allclose(cross_track_error(q, path), [0.2, 0.3, math.sqrt(2), 1.0])
    assert {"kanayama", "pure_pursuit"} <= set(CONTROLLERS)
    with pytest.raises(InputError, match="controller"):
        track(path, D, "bang")
    with pytest.raises(InputError, match="dt"):
        track(path, D, "kanayama", dt=0.0)


def test_custom_robot_limits_hold():
    d = DiffDrive(track=0.5, wheel_radius=0.08, max_wheel_speed=6.0, max_wheel_accel=5.0,
                  radius=0.3)
    for name in NAMES:
        check_log(track(CURVES["sine"], d, name, 0.01), drive=d, dt=0.01)
