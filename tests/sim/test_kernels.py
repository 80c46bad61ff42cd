"""The simulator's compiled kernels (prfplan.sim.kernels): the machine code and its Python
body give the same answers (prfplan.jit hands out either), and they agree with plain
numpy / the obstacles' own geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from prfplan.grid.lattice import Grid
from prfplan.sim.kernels import motion_offsets_kernel, pack_motions, raycast_kernel
from prfplan.sim.predict import Mover, MoverSet, first_conflict, taus
from prfplan.sim.world import DynamicWorld
from prfplan.world.obstacles import Circle, Motion, Polygon, Rectangle


def random_world(seed: int) -> DynamicWorld:
    rng = np.random.default_rng(seed)
    obs = []
    for k in range(12):
        c = rng.uniform(-4, 4, 2)
        motion = None
        if k % 3 == 0:
            motion = Motion(velocity=tuple(rng.uniform(-0.5, 0.5, 2)))
        elif k % 3 == 1:
            wps = (tuple(c), tuple(c + rng.uniform(-2, 2, 2)), tuple(c + rng.uniform(-2, 2, 2)))
            motion = Motion(waypoints=wps, speed=float(rng.uniform(0.1, 0.6)),
                            loop=bool(k % 2))
        timing = {"appear_at": 1.0} if k == 4 else {"vanish_at": 2.0} if k == 5 else {}
        if k % 4 == 0:
            obs.append(Circle(tuple(c), float(rng.uniform(0.1, 0.8)), motion=motion, **timing))
        elif k % 4 == 1:
            w, h = rng.uniform(0.2, 1.5, 2)
            obs.append(Rectangle(tuple(c), (c[0] + w, c[1] + h), motion=motion, **timing))
        elif k % 4 == 2:
            obs.append(Polygon([tuple(c), (c[0] + 1, c[1]), (c[0] + 0.3, c[1] + 0.9)],
                               motion=motion, **timing))
        else:
            obs.append(Circle(tuple(c), 0.3, **timing))
    occ = np.zeros((6, 8), bool)
    occ[1, 2] = occ[4, 6] = occ[3, 3] = True
    return DynamicWorld(obs, Grid.from_occupancy(occ, cell=1.0, origin=(-4.0, -3.0)))


def _cast_both(world: DynamicWorld, origin, angles, R: float, t: float, through: bool):
    """Run the raycast kernel compiled and as Python on the same inputs."""
    out = []
    for fn in (raycast_kernel, raycast_kernel.py_func):
        args = world.raycast_args(origin, angles, R, t, through)
        fn(*args)
        out.append(args[-3:])
    return out


@pytest.mark.parametrize("seed", range(4))
def test_raycast_compiled_equals_python_body(seed):
    world = random_world(seed)
    rng = np.random.default_rng(100 + seed)
    angles = np.linspace(-math.pi, math.pi, 90, endpoint=False) + 0.01
    for t in (0.0, 1.5, 3.0):
        for _ in range(5):
            o = rng.uniform(-4, 4, 2)
            (r1, h1, s1), (r2, h2, s2) = _cast_both(world, o, angles, 5.0, t, True)
            np.testing.assert_array_equal(r1, r2)
            np.testing.assert_array_equal(h1, h2)
            np.testing.assert_array_equal(s1, s2)
            # and the world's answer is that one
            r, h, seen = world.raycast_all(o, angles, 5.0, t)
            np.testing.assert_array_equal(r, r1)
            np.testing.assert_array_equal(h, h1)
            assert seen.tolist() == np.flatnonzero(s1).tolist()


@pytest.mark.parametrize("seed", range(3))
def test_moving_raycast_hits_the_shape_where_it_is(seed):
    world = random_world(seed)
    rng = np.random.default_rng(seed)
    angles = np.linspace(0, 2 * math.pi, 60, endpoint=False) + 0.003
    for t in (0.5, 2.5, 7.0):
        o = rng.uniform(-4, 4, 2)
        r, hit = world.raycast(o, angles, 6.0, t)
        for a, rr, h in zip(angles, r, hit, strict=True):
            if h < 0:
                continue
            p = o + rr * np.array([math.cos(a), math.sin(a)])
            # the hit point lies on (or, from inside, in) obstacle h where it is at t
            assert float(world.shape_at(h, t).distance(p.reshape(1, 2))[0]) < 1e-9


def test_motion_offsets_equal_the_motion_scalar_formula():
    world = random_world(7)
    motions = [(k, o.motion) for k, o in enumerate(world.obstacles) if o.motion is not None]
    ts = np.concatenate([[-1.0, 0.0], np.linspace(0.0, 60.0, 301), [1e4]])
    pack = pack_motions(motions)
    for fn in (motion_offsets_kernel, motion_offsets_kernel.py_func):
        off = np.zeros((len(world.obstacles), len(ts), 2))
        fn(ts, *pack, off)
        for k, m in motions:
            ref = np.array([m._offset_scalar(float(t)) for t in ts])
            np.testing.assert_allclose(off[k], ref, rtol=0, atol=1e-12)


def test_distance_along_matches_each_shape_where_it_is():
    world = random_world(3)
    rng = np.random.default_rng(5)
    pts = rng.uniform(-5, 5, (200, 2))
    ts = rng.uniform(0, 20, 200)
    d, which = world.distance_along(pts, ts)
    for p, t, dd, w in zip(pts, ts, d, which, strict=True):
        ref = [float(world.shape_at(k, t).distance(p.reshape(1, 2))[0])
               if world.obstacles[k].active_at(t) else math.inf
               for k in range(len(world.obstacles))]
        ref.append(float(min(sq.distance(p.reshape(1, 2))[0] for sq in world.squares)))
        assert dd == pytest.approx(min(ref), abs=1e-12)
        k = len(world.obstacles) if w == -2 else w
        assert ref[k] == pytest.approx(dd, abs=1e-12)


def _conflict_reference(xy, tau, movers, required, growth, cap):
    need = required + np.minimum(growth * tau, cap)
    best = None
    for m in movers:
        q = xy - np.asarray(m.offset) - np.outer(tau, m.velocity)
        bad = np.flatnonzero(m.base.distance(q) < need)
        if len(bad) and (best is None or tau[bad[0]] < best[0]):
            best = (float(tau[bad[0]]), m.index)
    return best


def test_first_conflict_matches_a_direct_evaluation():
    rng = np.random.default_rng(11)
    tau = taus(4.0)
    found = 0
    for trial in range(60):
        movers = []
        for k in range(4):
            c = tuple(rng.uniform(-3, 3, 2))
            base = (Circle(c, 0.3), Rectangle(c, (c[0] + 0.4, c[1] + 0.5)),
                    Polygon([c, (c[0] + 0.6, c[1]), (c[0], c[1] + 0.6)]))[k % 3]
            movers.append(Mover(10 * trial + k, base, tuple(rng.uniform(-1, 1, 2)),
                                tuple(rng.uniform(-0.6, 0.6, 2))))
        a, b = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
        xy = a + np.outer(tau / tau[-1], b - a)
        got = first_conflict(xy, tau, movers, 0.25, 0.05, 0.15)
        assert got == _conflict_reference(xy, tau, movers, 0.25, 0.05, 0.15)
        assert first_conflict(xy, tau, MoverSet.of(movers), 0.25, 0.05, 0.15) == got
        found += got is not None
    assert 5 < found < 60  # both outcomes were exercised
