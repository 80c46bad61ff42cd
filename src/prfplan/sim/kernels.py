"""Compiled inner loops of the simulator's true world (issue 10: speed).

Numba kernels (``cache=True``) for the three queries a dynamic run asks at every frame,
each the same arithmetic as the vectorised numpy it replaced, one ray / point at a time:

* :func:`raycast_kernel` -- the first hit of each ray against circles (analytic
  ray-circle) and edge shapes (rectangles, polygons, the map's blocked squares: analytic
  ray-segment, a ray along an edge meets its nearer end), slots shifted by their offsets;
  ties go to the lower slot; an origin inside a shape hits it at 0.  With ``seen`` it
  also marks the inactive obstacles some ray reaches before its first hit.
* :func:`nearest_kernel` -- the exact distance from each point, at its own time, to the
  nearest active circle / rectangle (each moved by its offset at that time), folded into
  a distance already known (the map, polygons); ties go to what came first.
* :func:`conflict_kernel` -- the earliest sample at which the robot, at ``xy[k]`` at
  ``tau[k]``, comes closer than ``need[k]`` to a circle / rectangle moving at constant
  velocity (:func:`prfplan.sim.predict.first_conflict`).
* :func:`progress_kernel` -- the path segment nearest to the robot, searched forward
  over a window (:func:`prfplan.sim.simulate.path_progress`).
* :func:`motion_offsets_kernel` -- the shift at given times of every obstacle moving by
  a :class:`prfplan.world.obstacles.Motion` (constant velocity, or along waypoints at a
  speed, looping or stopping), packed by :func:`pack_motions`; the formula of
  ``Motion.offset`` for one time (:func:`motion_velocities_kernel`: ``Motion.velocity_at``).

The callers (:mod:`prfplan.sim.world`) choose the Python body for small work through
:func:`prfplan.jit.kernel_for`.  Lengths m, times s, angles rad.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

__all__ = [
    "KIND_CIRCLE",
    "KIND_EDGES",
    "KIND_OTHER",
    "conflict_kernel",
    "motion_offsets_kernel",
    "motion_velocities_kernel",
    "nearest_kernel",
    "pack_motions",
    "progress_kernel",
    "raycast_kernel",
]

#: slot kinds: a circle (``geom`` = cx, cy, r), edges (rectangles, polygons, squares:
#: ``geom`` = their bounding box), anything else (evaluated in Python)
KIND_CIRCLE = 0
KIND_EDGES = 1
KIND_OTHER = 2


@numba.njit(cache=True, nogil=True, boundscheck=False)
def raycast_kernel(ox, oy, cosa, sina, R, active, through, kind, geom, bbox,  # noqa: C901
                   is_rect, inside, e0, e1, edges, off, slot_hit, out_r, out_hit,
                   seen):  # pragma: no cover - numba hot loop, one body (see below)
    """Rays ``(cosa[k], sina[k])`` from ``(ox, oy)``, ``0 <= r <= R``, against the slots
    (shifted by ``off``) whose box ``bbox`` comes within ``R``: ``out_r[k]`` the first hit
    among the ``active`` ones (``R``: none), ``out_hit[k]`` its ``slot_hit`` (-1 none);
    with ``through``, ``seen[s]`` set for inactive slots some ray reaches before its first
    hit (before ``R`` when there is none).  The origin inside a rectangle hits it at 0
    (``inside[s]`` says so for the other edge shapes).  One body (no nested kernel), so
    that its Python version runs without numba."""
    inf = np.inf
    S = len(kind)
    cand = np.empty(S, np.int64)
    nc = 0
    for s in range(S):
        if not (active[s] or through):
            continue
        x0 = bbox[s, 0] + off[s, 0]
        x1 = bbox[s, 2] + off[s, 0]
        y0 = bbox[s, 1] + off[s, 1]
        y1 = bbox[s, 3] + off[s, 1]
        if x0 <= ox + R and x1 >= ox - R and y0 <= oy + R and y1 >= oy - R:
            cand[nc] = s
            nc += 1
            if is_rect[s] and x0 < ox and ox < x1 and y0 < oy and oy < y1:
                inside[s] = True
    cand = cand[:nc]
    for k in range(len(cosa)):
        dx = cosa[k]
        dy = sina[k]
        best = inf
        bs = -1
        lim = R
        for rnd in range(2):  # 0: the active slots' first hit; 1: inactive ones before it
            for q in range(len(cand)):
                s = cand[q]
                if (rnd == 0) != active[s] or (rnd == 1 and seen[s]):
                    continue
                sx = off[s, 0]
                sy = off[s, 1]
                r = inf
                if kind[s] == KIND_CIRCLE:
                    fx = ox - (geom[s, 0] + sx)
                    fy = oy - (geom[s, 1] + sy)
                    cc = fx * fx + fy * fy - geom[s, 2] * geom[s, 2]
                    b = dx * fx + dy * fy
                    disc = b * b - cc
                    if cc <= 0.0:  # the origin inside
                        r = 0.0
                    elif disc >= 0.0:
                        rr = -b - math.sqrt(disc)
                        if rr >= 0.0 and rr <= R:
                            r = rr
                elif inside[s]:
                    r = 0.0
                else:
                    for e in range(e0[s], e1[s]):
                        x0 = edges[e, 0] + sx
                        y0 = edges[e, 1] + sy
                        ax = x0 - ox
                        ay = y0 - oy
                        ex = (edges[e, 2] + sx) - x0
                        ey = (edges[e, 3] + sy) - y0
                        denom = dx * ey - dy * ex
                        wxd = ax * dy - ay * dx
                        if denom != 0.0:
                            rr = (ax * ey - ay * ex) / denom
                            u = wxd / denom
                            if rr >= 0.0 and u >= 0.0 and u <= 1.0 and rr <= R and rr < r:
                                r = rr
                        elif wxd == 0.0:  # along the edge: its nearer end, or 0 on it
                            ta = ax * dx + ay * dy
                            tb = (ax + ex) * dx + (ay + ey) * dy
                            rc = min(ta, tb)
                            if rc <= 0.0:
                                rc = 0.0 if max(ta, tb) >= 0.0 else inf
                            if rc <= R and rc < r:
                                r = rc
                if rnd == 0:
                    if r < best:
                        best = r
                        bs = s
                elif r < lim:
                    seen[s] = True
            if rnd == 0:
                out_r[k] = best if best < inf else R
                out_hit[k] = slot_hit[bs] if bs >= 0 else -1
                if best < inf:
                    lim = best
                if not through:
                    break


@numba.njit(cache=True, nogil=True, boundscheck=False)
def nearest_kernel(px, py, ts, appear, vanish, kind, geom, off, best, arg):  # pragma: no cover
    """For each point ``(px[n], py[n])`` at time ``ts[n]``: the distance to each obstacle
    ``j`` active then (``appear[j] <= ts[n] < vanish[j]``), a circle or rectangle shifted
    by ``off[j, n]``, replaces ``best[n]`` / ``arg[n]`` (its index) when smaller."""
    for n in range(len(px)):
        x = px[n]
        y = py[n]
        t = ts[n]
        b = best[n]
        a = arg[n]
        for j in range(len(kind)):
            if not (appear[j] <= t and t < vanish[j]):
                continue
            sx = off[j, n, 0]
            sy = off[j, n, 1]
            if kind[j] == KIND_CIRCLE:
                d = max(math.hypot(x - (geom[j, 0] + sx), y - (geom[j, 1] + sy)) - geom[j, 2],
                        0.0)
            elif kind[j] == KIND_EDGES:
                ddx = max(max(geom[j, 0] + sx - x, x - (geom[j, 2] + sx)), 0.0)
                ddy = max(max(geom[j, 1] + sy - y, y - (geom[j, 3] + sy)), 0.0)
                d = math.hypot(ddx, ddy)
            else:
                continue
            if d < b:
                b = d
                a = j
        best[n] = b
        arg[n] = a


@numba.njit(cache=True, nogil=True, boundscheck=False)
def conflict_kernel(xy, tau, need, reach, kind, geom, off, vel,
                    first):  # pragma: no cover - compiled
    """``first[m]``: the first sample ``k`` at which the robot at ``xy[k]`` comes closer
    than ``need[k]`` to mover ``m`` -- its shape ``geom[m]`` (a circle or a rectangle, as
    :data:`KIND_CIRCLE` / :data:`KIND_EDGES`) shifted by ``off[m] + vel[m] * tau[k]`` --
    or -1; movers whose box swept over the horizon misses the path's box grown by
    ``reach`` (the largest need) are skipped, as are other kinds."""
    T = tau[len(tau) - 1] if len(tau) else 0.0
    lo_x = np.inf
    lo_y = np.inf
    hi_x = -np.inf
    hi_y = -np.inf
    for k in range(len(xy)):
        lo_x = min(lo_x, xy[k, 0])
        lo_y = min(lo_y, xy[k, 1])
        hi_x = max(hi_x, xy[k, 0])
        hi_y = max(hi_y, xy[k, 1])
    lo_x -= reach
    lo_y -= reach
    hi_x += reach
    hi_y += reach
    for m in range(len(kind)):
        first[m] = -1
        if kind[m] == KIND_OTHER:
            continue
        ox = off[m, 0]
        oy = off[m, 1]
        vx = vel[m, 0]
        vy = vel[m, 1]
        if kind[m] == KIND_CIRCLE:
            bx0 = geom[m, 0] - geom[m, 2]
            by0 = geom[m, 1] - geom[m, 2]
            bx1 = geom[m, 0] + geom[m, 2]
            by1 = geom[m, 1] + geom[m, 2]
        else:
            bx0 = geom[m, 0]
            by0 = geom[m, 1]
            bx1 = geom[m, 2]
            by1 = geom[m, 3]
        x0 = bx0 + ox + min(0.0, vx * T)
        x1 = bx1 + ox + max(0.0, vx * T)
        y0 = by0 + oy + min(0.0, vy * T)
        y1 = by1 + oy + max(0.0, vy * T)
        if x0 > hi_x or x1 < lo_x or y0 > hi_y or y1 < lo_y:
            continue
        for k in range(len(tau)):
            qx = xy[k, 0] - ox - vx * tau[k]
            qy = xy[k, 1] - oy - vy * tau[k]
            if kind[m] == KIND_CIRCLE:
                d = max(math.hypot(qx - geom[m, 0], qy - geom[m, 1]) - geom[m, 2], 0.0)
            else:
                ddx = max(max(geom[m, 0] - qx, qx - geom[m, 2]), 0.0)
                ddy = max(max(geom[m, 1] - qy, qy - geom[m, 3]), 0.0)
                d = math.hypot(ddx, ddy)
            if d < need[k]:
                first[m] = k
                break


@numba.njit(cache=True, nogil=True, boundscheck=False)
def progress_kernel(path, lo, hi, x, y):  # pragma: no cover - compiled
    """The index ``k`` in ``[lo, hi)`` of the segment ``path[k]``-``path[k + 1]`` nearest
    to ``(x, y)`` (the first of equals)."""
    best = np.inf
    arg = lo
    for k in range(lo, hi):
        ax = path[k, 0]
        ay = path[k, 1]
        dx = path[k + 1, 0] - ax
        dy = path[k + 1, 1] - ay
        L2 = dx * dx + dy * dy
        f = ((x - ax) * dx + (y - ay) * dy) / (L2 if L2 > 0.0 else 1.0)
        f = min(max(f, 0.0), 1.0)
        e = math.hypot(ax + f * dx - x, ay + f * dy - y)
        if e < best:
            best = e
            arg = k
    return arg


@numba.njit(cache=True, nogil=True, boundscheck=False)
def motion_offsets_kernel(ts, rows, mkind, mpar, l0, l1, legs, off):  # pragma: no cover
    """``off[rows[q], n]`` = the shift at ``ts[n]`` of the obstacle packed as motion ``q``
    (:func:`pack_motions`): ``v t`` (kind 0) or along its legs (kind 1)."""
    for q in range(len(rows)):
        j = rows[q]
        for n in range(len(ts)):
            t = ts[n]
            if mkind[q] == 0:
                off[j, n, 0] = mpar[q, 0] * t
                off[j, n, 1] = mpar[q, 1] * t
                continue
            speed = mpar[q, 2]
            total = mpar[q, 4]
            s = max(t, 0.0) * speed
            if mpar[q, 3] != 0.0:
                s = s % total
            else:
                s = min(s, total)
            k = l0[q]
            for i in range(l0[q] + 1, l1[q]):  # the last leg starting at or before s
                if legs[i, 0] <= s:
                    k = i
                else:
                    break
            f = (s - legs[k, 0]) / legs[k, 1]
            off[j, n, 0] = legs[k, 2] + f * (legs[k, 4] - legs[k, 2])
            off[j, n, 1] = legs[k, 3] + f * (legs[k, 5] - legs[k, 3])


@numba.njit(cache=True, nogil=True, boundscheck=False)
def motion_velocities_kernel(t, rows, mkind, mpar, l0, l1, legs, vel):  # pragma: no cover
    """``vel[rows[q]]`` = the velocity (m/s) at ``t`` of the obstacle packed as motion
    ``q``: ``v`` (kind 0), along its current leg at its speed, or 0 once a patrol that
    does not loop has stopped (``Motion.velocity_at``)."""
    for q in range(len(rows)):
        j = rows[q]
        if mkind[q] == 0:
            vel[j, 0] = mpar[q, 0]
            vel[j, 1] = mpar[q, 1]
            continue
        speed = mpar[q, 2]
        total = mpar[q, 4]
        s = max(t, 0.0) * speed
        if mpar[q, 3] == 0.0 and s >= total:
            vel[j, 0] = 0.0
            vel[j, 1] = 0.0
            continue
        if mpar[q, 3] != 0.0:
            s = s % total
        k = l0[q]
        for i in range(l0[q] + 1, l1[q]):
            if legs[i, 0] <= s:
                k = i
            else:
                break
        f = speed / legs[k, 1]
        vel[j, 0] = (legs[k, 4] - legs[k, 2]) * f
        vel[j, 1] = (legs[k, 5] - legs[k, 3]) * f


def pack_motions(motions: list[tuple[int, Any]]) -> tuple[np.ndarray, ...]:
    """``(rows, mkind, mpar, l0, l1, legs)`` for :func:`motion_offsets_kernel` from
    ``(index, Motion)`` pairs: per motion its kind, ``(vx, vy, speed, loop, length)`` and
    its range of legs ``(start arc length, length, ax, ay, bx, by)`` (the legs' own table,
    so that the shift is the one ``Motion.offset`` gives)."""
    rows = np.array([j for j, _ in motions], np.int64)
    mkind = np.zeros(len(motions), np.int64)
    mpar = np.zeros((len(motions), 5))
    l0 = np.zeros(len(motions), np.int64)
    l1 = np.zeros(len(motions), np.int64)
    legs: list[tuple[float, ...]] = []
    for q, (_, m) in enumerate(motions):
        if m.velocity is not None:
            mpar[q, :2] = m.velocity
            continue
        mkind[q] = 1
        mpar[q, 2:] = (float(m.speed), 1.0 if m.loop else 0.0, float(m.length))
        l0[q] = len(legs)
        legs += m._leg_list  # noqa: SLF001 - the motion's own leg table (exact shifts)
        l1[q] = len(legs)
    table = np.array(legs, float).reshape(-1, 6)
    return rows, mkind, mpar, l0, l1, table
