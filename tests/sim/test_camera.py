"""Camera: field of view, range, occlusion; Knowledge update semantics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from prfplan.errors import InputError
from prfplan.sim.camera import Camera, Knowledge, Observation, observe
from prfplan.sim.world import DynamicWorld
from prfplan.world.obstacles import Circle, Rectangle
from prfplan.world.scenario import Robot


def test_camera_rays_span_the_field_of_view():
    cam = Camera(60, 2.0)
    assert cam.rays == 61
    assert cam.offsets[0] == pytest.approx(-math.pi / 6)
    assert cam.offsets[-1] == pytest.approx(math.pi / 6)
    full = Camera(360, 1.0, rays=8)
    assert np.allclose(np.diff(full.offsets), math.pi / 4) and len(full.offsets) == 8
    assert Camera.from_config(Robot()).range == 2.0
    with pytest.raises(InputError):
        Camera(0, 1.0)
    with pytest.raises(InputError):
        Camera(60, -1.0)


def test_occluded_obstacle_is_not_visible():
    w = DynamicWorld([Circle((1.5, 0), 0.4), Circle((3.0, 0), 0.2)])
    obs = observe(Camera(20, 5.0), (0, 0, 0), w, 0.0)
    assert obs.visible == {0}
    # moved aside, the far one is in the clear
    obs = observe(Camera(20, 5.0), (0, 1.0, -math.atan2(1.0, 3.0)), w, 0.0)
    assert 1 in obs.visible


def test_field_of_view_and_range_limits():
    w = DynamicWorld([Circle((0, 1.5), 0.2), Circle((1.5, 0), 0.2), Circle((4, 0), 0.2)])
    obs = observe(Camera(60, 2.0), (0, 0, 0), w, 0.0)
    assert obs.visible == {1}  # 0 is at 90 deg (outside 60 deg), 2 beyond 2 m
    assert observe(Camera(60, 2.0), (0, 0, math.pi / 2), w, 0.0).visible == {0}
    assert observe(Camera(60, 4.0), (0, 0, 0), w, 0.0).visible == {1}  # 2 behind 1
    assert observe(Camera(360, 2.0), (0, 0, 0), w, 0.0).visible == {0, 1}
    assert Camera(60, 2.0).contains((0, 0, 0), (1.5, 0.5))
    assert not Camera(60, 2.0).contains((0, 0, 0), (0.0, 1.5))


def test_observation_scan_and_hit_point():
    w = DynamicWorld([Rectangle((1, -1), (2, 1))])
    obs = observe(Camera(30, 3.0), (0, 0, 0), w, 0.0)
    assert obs.visible == {0}
    assert obs.hit_point(0) == pytest.approx((1.0, 0.0))
    assert np.all(obs.points()[:, 0] == pytest.approx(1.0))
    with pytest.raises(InputError):
        obs.hit_point(5)


def test_knowledge_initial_excludes_hidden_and_future_obstacles():
    obs = [Circle((0, 0), 1), Circle((3, 0), 1, hidden=True), Circle((6, 0), 1, appear_at=2),
           Circle((9, 0), 1, vanish_at=3)]
    assert Knowledge.initial(DynamicWorld(obs)).known == {0, 3}
    assert Knowledge.initial(obs, t=2.5).known == {0, 2, 3}


def test_knowledge_update_semantics():
    k = Knowledge(frozenset({0, 3}))
    k2, detected, forgotten = k.update(Observation(frozenset({0, 1}), frozenset()))
    assert k2.known == {0, 1, 3} and detected == {1} and forgotten == frozenset()
    k3, detected, forgotten = k2.update(Observation(frozenset(), frozenset({3, 7})))
    assert k3.known == {0, 1} and forgotten == {3} and detected == frozenset()
    same, d, f = k3.update(Observation(frozenset({0}), frozenset()))
    assert same is k3 and not d and not f


def test_vanished_obstacle_forgotten_only_once_seen_free():
    w = DynamicWorld([Circle((1.5, 0), 0.3, vanish_at=1.0), Circle((0, -1.5), 0.3, vanish_at=1.0)])
    k = Knowledge.initial(w)
    assert k.known == {0, 1}
    cam = Camera(60, 2.0)
    k, _, forgotten = k.update(observe(cam, (0, 0, 0), w, 2.0))
    assert forgotten == {0} and k.known == {1}  # 1 vanished too, but was never looked at
    k, _, forgotten = k.update(observe(cam, (0, 0, -math.pi / 2), w, 2.0))
    assert forgotten == {1} and k.known == frozenset()


def test_hidden_obstacle_detected_only_when_seen():
    w = DynamicWorld([Circle((1.5, 0), 0.3, hidden=True)])
    k = Knowledge.initial(w)
    assert 0 not in k
    k, detected, _ = k.update(observe(Camera(60, 2.0), (0, 0, math.pi), w, 0.0))
    assert not detected
    k, detected, _ = k.update(observe(Camera(60, 2.0), (0, 0, 0.0), w, 0.0))
    assert detected == {0} and 0 in k
