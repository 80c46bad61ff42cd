"""Benchmark suite: prfplan against its peers on random grids and real maps, in one run.

``run_suite(cases=..., repeats=..., out_dir=..., progress=...) -> dict`` runs every
available planner of :mod:`prfplan.bench.peers` on every case and writes, atomically,
``results.json`` (meta, cases, records, summary), ``results.csv`` (one row per record)
and ``results.png`` (plot) into ``out_dir``.

Cases (:class:`Case`, built by :func:`random_case`, :func:`movingai_cases`,
:func:`ros_cases`, :func:`default_cases`):

* ``random`` -- a seeded ``size x size`` occupancy grid with i.i.d. blocked cells of
  probability ``density``; start cell ``(0, 0)`` and goal cell ``(size-1, size-1)`` are
  free.  ``monotone=True`` guarantees a monotone (Up/Right) path: when the random cells
  leave none, the cells of one seeded random monotone path are cleared
  (:func:`prfplan.bench.dp.random_lattice`).
* ``movingai`` -- a MovingAI ``.map`` with its ``.scen`` rows (an evenly spaced sample of at
  most ``scen_sample`` rows), coordinates converted by
  :func:`prfplan.world.maps.load_movingai_scen` (``(i, j) = (x, H - 1 - y)``); the row's
  ``optimal_length`` is the reference.
* ``ros`` -- a ROS map_server map (unknown = blocked); ``pairs`` seeded start/goal cells in
  the largest 4-connected free component; reference = our own octile Dijkstra.

Every query of every planner gives one **record** (keys: :data:`RECORD_KEYS`).  Lengths,
clearances and curvatures are in **cells** (metres / resolution) so that maps of any
resolution compare.  ``optimal_length`` is the scenario's octile optimum (8-connected,
diagonal sqrt 2, no corner cutting); ``reference_length`` the same recomputed here by
Dijkstra (a check of the coordinate conversion); ``length_ratio`` = the planner's length
(prfplan: its Bezier **curve** length; others: their polyline) / ``optimal_length``.

Independent collision re-check (``collision_free``, ``recheck_min_distance``): every
returned path -- prfplan's curve pieces sampled at most ``1/32`` cell apart, the peers'
polylines as returned -- is checked with :class:`prfplan.curve.collision.GeometryChecker`
against the blocked squares (side 1 cell, centred on their nodes) near the path: a path is
collision-free iff no segment meets a square's interior (point robot,
``docs/ARCHITECTURE.md``) and it stays inside the map.  For prfplan the dense polyline is
checked, not the planner's own certificate; the chord error of the samples is below
``kappa_max / 2048`` cells.

Timing: ``time_median_s`` is the median over up to ``repeats`` runs of the query alone
(adaptive: repeats stop once a query has used ``time_cap`` seconds, at least one run);
per-map setup (``setup_s``: building the peer's grid objects, JIT warm-up done before) and
per-query preparation (``query_setup_s``: prfplan-dp's lattice slice) are recorded apart.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import platform
import statistics
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from prfplan.bench.peers import PEERS, peer_versions
from prfplan.errors import InputError
from prfplan.grid.inflate import grid_from_occupancy_map
from prfplan.io import atomic_write_bytes, to_jsonable

__all__ = [
    "Case",
    "RECORD_KEYS",
    "SUMMARY_KEYS",
    "default_cases",
    "find_maps_dir",
    "movingai_cases",
    "quick_cases",
    "random_case",
    "random_occupancy",
    "recheck",
    "ros_cases",
    "run_suite",
]

RECORD_KEYS = (
    "case", "kind", "map", "width", "height", "density", "seed", "monotone_case",
    "query", "scen_line", "bucket", "start", "goal", "connected", "monotone_exists",
    "planner", "algorithm", "connectivity", "status", "success", "error",
    "repeats", "time_median_s", "time_min_s", "setup_s", "query_setup_s",
    "plan_seconds", "search_seconds", "legs",
    "path_points", "path_length", "curve_length", "optimal_length", "reference_length",
    "length_ratio", "max_curvature", "max_turn_deg", "min_clearance",
    "collision_free", "recheck_min_distance", "endpoints_ok",
)

SUMMARY_KEYS = (
    "case", "kind", "planner", "queries", "solved", "success_rate", "connected",
    "solved_where_connected", "time_median_s", "time_p90_s", "length_ratio_median",
    "length_ratio_max", "collision_free_rate", "speedup_vs_pyastar2d",
)

SQRT2 = math.sqrt(2.0)


# ------------------------------------------------------------------------------ cases
@dataclass(eq=False)
class Case:
    """One benchmark case: a map (``occupied[y, x]``), its queries, how to plan on it.

    ``queries`` are dicts with ``start``, ``goal`` (cells ``(i, j)``) and optionally
    ``optimal_length`` (cells), ``scen_line``, ``bucket``.  ``diagonal``: grid peers search
    8-connected (maps) or 4-connected (random grids, the monotone comparison).
    ``grid``: the prfplan :class:`~prfplan.grid.Grid` (metric for ROS maps); built from
    ``occupied`` when ``None``.
    """

    name: str
    kind: str
    occupied: np.ndarray = field(repr=False)
    queries: list[dict] = field(repr=False)
    diagonal: bool = False
    grid: object = field(default=None, repr=False)
    info: dict = field(default_factory=dict)

    @property
    def cells(self) -> int:
        return int(self.occupied.size)

    def describe(self) -> dict:
        h, w = self.occupied.shape
        return {"case": self.name, "kind": self.kind, "width": w, "height": h,
                "blocked_fraction": float(self.occupied.mean()), "queries": len(self.queries),
                "connectivity": 8 if self.diagonal else 4, **self.info}


def random_occupancy(size: int, density: float, seed: int = 0, monotone: bool = True
                     ) -> np.ndarray:
    """Seeded ``size x size`` occupancy ``[y, x]``; cells (0, 0) and (size-1, size-1) free.

    ``monotone``: a monotone path from (0, 0) to the far corner is guaranteed (cells of one
    seeded random monotone path cleared if the random cells leave none)."""
    if size < 2:
        raise InputError(f"size: expected an integer >= 2, found {size}")
    if monotone:
        from prfplan.bench.dp import random_lattice

        return np.array(random_lattice(size - 1, density, seed).fault, dtype=bool)
    rng = np.random.default_rng(seed)
    occ = rng.random((size, size)) < density
    occ[0, 0] = occ[-1, -1] = False
    return occ


def random_case(size: int, density: float, seed: int = 0, monotone: bool = True) -> Case:
    occ = random_occupancy(size, density, seed, monotone)
    name = f"random-{size}-{round(density * 100)}{'' if monotone else '-any'}"
    q = {"start": (0, 0), "goal": (size - 1, size - 1)}
    return Case(name, "random", occ, [q], diagonal=False,
                info={"density": density, "seed": seed, "monotone_case": monotone})


def find_maps_dir(maps_dir=None) -> Path | None:
    """The shared maps folder: ``maps_dir``, ``$PRFPLAN_MAPS``, ``../shared/maps`` (from the
    current directory or from the repository root)."""
    candidates = []
    if maps_dir is not None:
        candidates.append(Path(maps_dir))
    if os.environ.get("PRFPLAN_MAPS"):
        candidates.append(Path(os.environ["PRFPLAN_MAPS"]))
    candidates.append(Path.cwd().parent / "shared" / "maps")
    candidates.append(Path(__file__).resolve().parents[3].parent / "shared" / "maps")
    for c in candidates:
        if c.is_dir():
            return c
    return None


def _sample_rows(n: int, k: int | None) -> list[int]:
    if k is None or k >= n:
        return list(range(n))
    if k <= 0:
        return []
    return sorted(set(np.linspace(0, n - 1, k).round().astype(int).tolist()))


def movingai_cases(maps_dir=None, scen_sample: int | None = 50, names=None) -> list[Case]:
    """One case per ``.scen`` file of ``maps_dir/movingai`` (with its ``.map``)."""
    from prfplan.world.maps import load_movingai_map, load_movingai_scen

    root = find_maps_dir(maps_dir)
    if root is None or not (root / "movingai").is_dir():
        return []
    cases = []
    for scen in sorted((root / "movingai").glob("*.scen")):
        entries_probe = scen.read_text(errors="replace").splitlines()
        map_name = next((ln.split("\t")[1] for ln in entries_probe[1:] if ln.strip()), None)
        map_path = scen.parent / map_name if map_name else None
        if map_path is None or not map_path.exists():
            continue
        stem = map_path.stem
        if names is not None and stem not in names:
            continue
        omap = load_movingai_map(map_path)
        entries = load_movingai_scen(scen, omap)
        queries = [
            {"start": e.start, "goal": e.goal, "optimal_length": e.optimal_length,
             "scen_line": e.line, "bucket": e.bucket}
            for e in (entries[k] for k in _sample_rows(len(entries), scen_sample))
        ]
        cases.append(Case(f"movingai-{stem}", "movingai", np.array(omap.blocked), queries,
                          diagonal=True, grid=grid_from_occupancy_map(omap),
                          info={"map": map_path.name, "scen": scen.name,
                                "scen_rows": len(entries), "resolution": 1.0}))
    return cases


def _components(occ: np.ndarray) -> np.ndarray:
    from scipy import ndimage

    labels, _ = ndimage.label(~occ)  # 4-connected (= 8-connected without corner cutting)
    return labels


def ros_cases(maps_dir=None, pairs: int = 5, seed: int = 0, names=None) -> list[Case]:
    """One case per ROS map folder of ``maps_dir/ros``: ``pairs`` seeded queries between free
    cells of the largest free component (unknown cells are blocked)."""
    from prfplan.world.maps import load_ros_map

    root = find_maps_dir(maps_dir)
    if root is None or not (root / "ros").is_dir():
        return []
    cases = []
    for folder in sorted(p for p in (root / "ros").iterdir() if p.is_dir()):
        if names is not None and folder.name not in names:
            continue
        yamls = sorted(folder.glob("*.yaml"))
        if not yamls:
            continue
        omap = load_ros_map(yamls[0])
        occ = np.array(omap.blocked)
        labels = _components(occ)
        counts = np.bincount(labels.ravel())
        counts[0] = 0
        if counts.max() < 2:
            continue
        cells = np.argwhere(labels == int(np.argmax(counts)))  # (row, col)
        rng = np.random.default_rng(seed)
        queries = []
        for _ in range(pairs):
            a, b = rng.choice(len(cells), size=2, replace=False)
            (sj, si), (gj, gi) = cells[a], cells[b]
            queries.append({"start": (int(si), int(sj)), "goal": (int(gi), int(gj))})
        cases.append(Case(f"ros-{folder.name}", "ros", occ, queries, diagonal=True,
                          grid=grid_from_occupancy_map(omap),
                          info={"map": f"{folder.name}/{yamls[0].name}",
                                "resolution": omap.resolution,
                                "unknown_fraction": float(omap.unknown.mean())}))
    return cases


DEFAULT_SIZES = (100, 300, 1000, 2000)
DEFAULT_DENSITIES = (0.1, 0.2, 0.3)


def default_cases(sizes=DEFAULT_SIZES, densities=DEFAULT_DENSITIES, seed: int = 0,
                  maps_dir=None, scen_sample: int | None = 50, ros_pairs: int = 5,
                  any_sizes=(100, 300)) -> list[Case]:
    """The issue's suite: monotone random grids of every size x density, unconstrained
    random grids (``-any``, no monotone path guaranteed) of ``any_sizes`` at the highest
    density, every MovingAI scenario file (``scen_sample`` rows each) and every ROS map."""
    cases = [random_case(s, d, seed) for s in sizes for d in densities]
    if densities:
        cases += [random_case(s, max(densities), seed, monotone=False) for s in any_sizes]
    cases += movingai_cases(maps_dir, scen_sample)
    cases += ros_cases(maps_dir, ros_pairs, seed)
    return cases


def quick_cases(maps_dir=None) -> list[Case]:
    """A small suite for smoke runs (seconds)."""
    return (default_cases(sizes=(100, 300), densities=(0.2,), maps_dir=maps_dir, scen_sample=5,
                          ros_pairs=2, any_sizes=(100,)))


# ------------------------------------------------------------------------------ geometry
def _polyline_length(pts: np.ndarray | None) -> float | None:
    if pts is None or len(pts) == 0:
        return None
    return float(np.sum(np.hypot(*np.diff(pts, axis=0).T))) if len(pts) > 1 else 0.0


def _max_turn_deg(pts: np.ndarray | None) -> float | None:
    if pts is None or len(pts) < 3:
        return 0.0 if pts is not None else None
    d = np.diff(pts, axis=0)
    d = d[np.hypot(*d.T) > 1e-12]
    if len(d) < 2:
        return 0.0
    a = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs((np.diff(a) + np.pi) % (2 * np.pi) - np.pi)
    return float(np.degrees(turn.max()))


def _densify(pts: np.ndarray, spacing: float) -> np.ndarray:
    if len(pts) < 2:
        return pts
    seg = np.hypot(*np.diff(pts, axis=0).T)
    k = np.maximum(1, np.ceil(seg / spacing).astype(int))
    out = [pts[:1]]
    for a, b, n in zip(pts[:-1], pts[1:], k, strict=True):
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.vstack(out)


def recheck(occupied: np.ndarray, points, band: int = 3) -> dict:
    """Independent collision check of a polyline ``points`` (cells, ``(K, 2)`` x, y) against
    the blocked unit squares of ``occupied[y, x]``, with
    :class:`prfplan.curve.collision.GeometryChecker` (exact segment geometry).

    Only blocked cells within ``band`` cells of the path take part (every square a segment
    could meet is among them); ``min_distance`` is exact when below ``band`` and ``None``
    (no blocked cell that close) otherwise.  Returns ``{"collision_free", "min_distance",
    "inside"}``."""
    from scipy import ndimage

    from prfplan.curve.collision import GeometryChecker
    from prfplan.grid.lattice import Grid

    occ = np.asarray(occupied, bool)
    pts = np.asarray(points, float).reshape(-1, 2)
    h, w = occ.shape
    inside = bool(np.all((pts[:, 0] >= -0.5) & (pts[:, 0] <= w - 0.5)
                         & (pts[:, 1] >= -0.5) & (pts[:, 1] <= h - 0.5)))
    dense = _densify(pts, 0.25)
    ij = np.clip(np.rint(dense).astype(np.int64), 0, [w - 1, h - 1])
    i0, j0 = np.maximum(ij.min(axis=0) - band, 0)
    i1, j1 = np.minimum(ij.max(axis=0) + band, [w - 1, h - 1])
    mask = np.zeros((j1 - j0 + 1, i1 - i0 + 1), bool)
    mask[ij[:, 1] - j0, ij[:, 0] - i0] = True
    mask = ndimage.binary_dilation(mask, np.ones((3, 3), bool), iterations=band)
    near = occ[j0:j1 + 1, i0:i1 + 1] & mask
    if not near.any():
        return {"collision_free": inside, "min_distance": None, "inside": inside}
    grid = Grid.from_occupancy(near, cell=1.0, origin=(float(i0), float(j0)))
    report = GeometryChecker([grid]).check(pts, 0.0, 0.0)
    dist = float(report.min_distance)
    return {"collision_free": bool(report.ok and inside),
            "min_distance": dist if dist < band else None, "inside": inside}


def _curve_points(plan, cell: float, origin, spacing_cells: float = 1 / 32) -> np.ndarray:
    """prfplan's curve pieces sampled at most ``spacing_cells`` apart, in cells."""
    chunks = []
    for k, piece in enumerate(plan.pieces):
        pts = piece.sample(spacing_cells * cell)
        chunks.append(pts if k == 0 else pts[1:])
    if not chunks:
        pts = np.asarray(plan.curve, float).reshape(-1, 2)
    else:
        pts = np.vstack(chunks)
    return (pts - np.asarray(origin, float)) / cell


class _OctileReference:
    """Octile distances (8-connected, diagonal sqrt 2, no corner cutting) by Dijkstra."""

    def __init__(self, occ: np.ndarray):
        from scipy.sparse import coo_matrix

        h, w = occ.shape
        free = ~occ
        idx = np.arange(h * w).reshape(h, w)
        rows, cols, vals = [], [], []
        for di, dj, cost in ((1, 0, 1.0), (0, 1, 1.0), (1, 1, SQRT2), (-1, 1, SQRT2)):
            js, jd = slice(0, h - dj), slice(dj, h)
            i_lo, i_hi = max(0, -di), w - max(0, di)
            is_, id_ = slice(i_lo, i_hi), slice(i_lo + di, i_hi + di)
            ok = free[js, is_] & free[jd, id_]
            if di and dj:  # diagonal: no corner cutting
                ok &= free[jd, is_] & free[js, id_]
            rows.append(idx[js, is_][ok])
            cols.append(idx[jd, id_][ok])
            vals.append(np.full(int(ok.sum()), cost))
        r = np.concatenate(rows)
        c = np.concatenate(cols)
        v = np.concatenate(vals)
        self.graph = coo_matrix((np.r_[v, v], (np.r_[r, c], np.r_[c, r])),
                                shape=(h * w, h * w)).tocsr()
        self.w = w
        self._cache: dict[int, np.ndarray] = {}

    def length(self, start, goal) -> float | None:
        from scipy.sparse.csgraph import dijkstra

        s = int(start[1]) * self.w + int(start[0])
        g = int(goal[1]) * self.w + int(goal[0])
        if s not in self._cache:
            if len(self._cache) > 4:
                self._cache.clear()
            self._cache[s] = dijkstra(self.graph, indices=s)
        d = float(self._cache[s][g])
        return d if math.isfinite(d) else None


# ------------------------------------------------------------------------------ running
def _median_times(fn, repeats: int, time_cap: float):
    times = []
    out = None
    spent = 0.0
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t0
        times.append(dt)
        spent += dt
        if spent >= time_cap:
            break
    return out, statistics.median(times), min(times), len(times)


def _monotone_exists(grid, start, goal) -> bool:
    from prfplan.engine import dp
    from prfplan.grid.frames import frame_for

    return dp.max_vertices(frame_for(start, goal).lattice(grid)) is not None


class _Progress:
    """``progress(done, total, label)`` callable, or a rich progress bar when ``None``."""

    def __init__(self, progress: Callable | None, total: int, enabled: bool = True):
        self.callable = progress
        self.total = total
        self.done = 0
        self._rich = None
        if progress is None and enabled:
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
            )

            self._rich = Progress(TextColumn("{task.description:<40}"), BarColumn(),
                                  MofNCompleteColumn(), TimeElapsedColumn(), transient=False)
            self._rich.start()
            self._task = self._rich.add_task("bench", total=total)

    def step(self, label: str, n: int = 1) -> None:
        self.done += n
        if self.callable is not None:
            self.callable(self.done, self.total, label)
        elif self._rich is not None:
            self._rich.update(self._task, advance=n, description=label[:40])

    def close(self) -> None:
        if self._rich is not None:
            self._rich.stop()


def _run_case(case: Case, planners: list[str], repeats: int, time_cap: float,
              max_queries: int | None, ompl_budget: float, prog: _Progress,
              peer_limits: bool) -> list[dict]:
    from prfplan.grid.lattice import Grid

    occ = np.ascontiguousarray(case.occupied, dtype=bool)
    h, w = occ.shape
    grid = case.grid if case.grid is not None else Grid.from_occupancy(occ)
    cell, origin = float(grid.cell), tuple(grid.origin)
    labels = _components(occ)
    ref = _OctileReference(occ) if case.cells <= 400_000 else None

    queries = []
    for k, q in enumerate(case.queries):
        s, g = tuple(q["start"]), tuple(q["goal"])
        connected = bool(labels[s[1], s[0]] != 0 and labels[s[1], s[0]] == labels[g[1], g[0]])
        ref_len = ref.length(s, g) if (ref is not None and connected) else None
        opt = q.get("optimal_length", ref_len)
        queries.append({**q, "query": k, "start": s, "goal": g, "connected": connected,
                        "reference_length": ref_len, "optimal_length": opt,
                        "monotone_exists": _monotone_exists(grid, s, g)})

    base = {
        "case": case.name, "kind": case.kind, "map": case.info.get("map"),
        "width": w, "height": h, "density": case.info.get("density"),
        "seed": case.info.get("seed"), "monotone_case": case.info.get("monotone_case"),
    }
    records = []
    for name in planners:
        peer = PEERS[name]
        limit_q = len(queries)
        if max_queries is not None:
            limit_q = min(limit_q, max_queries)
        if peer_limits and peer.max_queries is not None:
            limit_q = min(limit_q, peer.max_queries)
        chosen = [queries[k] for k in _sample_rows(len(queries), limit_q)]
        skip_reason = None
        if peer_limits and peer.max_cells is not None and case.cells > peer.max_cells:
            skip_reason = f"skipped: {case.cells} cells > {peer.max_cells} (slow peer limit)"
            chosen = queries[:1]
        diagonal = case.diagonal if name not in ("prfplan", "prfplan-dp") else False
        solver = None
        setup_s = None
        if skip_reason is None:
            try:
                t0 = time.perf_counter()
                if name in ("prfplan", "prfplan-dp"):
                    solver = peer.prepare(occ, grid=grid)
                elif name == "ompl-rrtstar":
                    solver = peer.prepare(occ, budget=ompl_budget)
                else:
                    solver = peer.prepare(occ, diagonal=diagonal)
                setup_s = time.perf_counter() - t0
            except Exception as exc:  # noqa: BLE001 - a peer failing is a result
                skip_reason = f"error in setup: {type(exc).__name__}: {exc}"
        for q in chosen:
            rec = dict.fromkeys(RECORD_KEYS)
            rec.update(base)
            rec.update({
                "query": q["query"], "scen_line": q.get("scen_line"), "bucket": q.get("bucket"),
                "start": list(q["start"]), "goal": list(q["goal"]),
                "connected": q["connected"], "monotone_exists": q["monotone_exists"],
                "optimal_length": q["optimal_length"], "reference_length": q["reference_length"],
                "planner": name, "algorithm": peer.algorithm,
                "connectivity": ("monotone" if name in ("prfplan", "prfplan-dp") else
                                 "continuous" if name in ("ompl-rrtstar", "pmp-theta") else
                                 8 if diagonal else 4),
                "setup_s": setup_s, "success": False,
            })
            if skip_reason is not None:
                rec["status"] = "skipped" if skip_reason.startswith("skipped") else "error"
                rec["error"] = skip_reason
                records.append(rec)
                prog.step(f"{case.name} {name}", len(chosen) if q is chosen[0] else 0)
                break
            try:
                _measure(rec, name, peer, solver, q, occ, cell, origin, repeats, time_cap)
            except Exception as exc:  # noqa: BLE001
                rec["status"], rec["error"] = "error", f"{type(exc).__name__}: {exc}"
                rec["success"] = False
            records.append(rec)
            prog.step(f"{case.name} {name}")
    return records


def _measure(rec, name, peer, solver, q, occ, cell, origin, repeats, time_cap) -> None:
    s, g = q["start"], q["goal"]
    hook = getattr(solver, "prepare_query", None)
    if hook is not None:
        t0 = time.perf_counter()
        hook(s, g)
        rec["query_setup_s"] = time.perf_counter() - t0
    reps = 1 if peer.anytime else repeats
    pts, med, mn, n = _median_times(lambda: solver(s, g), reps, time_cap)
    rec.update({"repeats": n, "time_median_s": med, "time_min_s": mn})
    check_pts = None
    if name == "prfplan":
        plan = solver.last_plan
        m = plan.metrics
        rec["status"] = plan.status
        rec["plan_seconds"] = m.get("plan_seconds")
        rec["search_seconds"] = m.get("search_seconds")
        rec["legs"] = m.get("legs")
        if plan.ok:
            rec["curve_length"] = (m["curve_length"] / cell
                                   if m.get("curve_length") is not None else None)
            rec["max_curvature"] = (m["max_curvature"] * cell
                                    if m.get("max_curvature") is not None else None)
            mc = m.get("min_clearance")
            rec["min_clearance"] = mc / cell if mc is not None and math.isfinite(mc) else None
            check_pts = _curve_points(plan, cell, origin)
    else:
        rec["status"] = "ok" if pts is not None else "no_path"
        check_pts = pts
    if pts is None:
        return
    pts = np.asarray(pts, float)
    rec["path_points"] = int(len(pts))
    rec["path_length"] = _polyline_length(pts)
    rec["max_turn_deg"] = _max_turn_deg(pts)
    tol = 0.5 + 1e-9 if name == "ompl-rrtstar" else 1e-6
    rec["endpoints_ok"] = bool(np.hypot(*(pts[0] - s)) <= tol and np.hypot(*(pts[-1] - g)) <= tol)
    if check_pts is not None and len(check_pts):
        if name == "prfplan":
            ends = bool(np.hypot(*(check_pts[0] - s)) <= 1e-6
                        and np.hypot(*(check_pts[-1] - g)) <= 1e-6)
            rec["endpoints_ok"] = bool(rec["endpoints_ok"] and ends)
        rc = recheck(occ, check_pts)
        rec["collision_free"] = rc["collision_free"]
        rec["recheck_min_distance"] = rc["min_distance"]
    length = rec["curve_length"] if name == "prfplan" else rec["path_length"]
    opt = q.get("optimal_length")
    if length is not None and opt:
        rec["length_ratio"] = length / opt
    elif length is not None and opt == 0:
        rec["length_ratio"] = 1.0 if length == 0 else None
    rec["success"] = bool(rec["status"] == "ok" and rec["endpoints_ok"])


# ------------------------------------------------------------------------------ summary
def _median(values):
    vals = [v for v in values if v is not None]
    return statistics.median(vals) if vals else None


def _summarize(records: list[dict]) -> list[dict]:
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in records:
        groups.setdefault((r["case"], r["planner"]), []).append(r)
    astar_times = {c: _median(x["time_median_s"] for x in rs)
                   for (c, p), rs in groups.items() if p == "pyastar2d"}
    out = []
    for (case, planner), rs in groups.items():
        ran = [r for r in rs if r["status"] not in ("skipped", "error")]
        solved = [r for r in ran if r["success"]]
        conn = [r for r in ran if r["connected"]]
        times = sorted(r["time_median_s"] for r in ran if r["time_median_s"] is not None)
        ratios = [r["length_ratio"] for r in solved if r["length_ratio"] is not None]
        free = [r["collision_free"] for r in solved if r["collision_free"] is not None]
        t_med = statistics.median(times) if times else None
        speed = None
        if (planner in ("prfplan-dp", "prfplan") and rs[0]["kind"] == "random"
                and astar_times.get(case) and t_med):
            speed = astar_times[case] / t_med
        out.append({
            "case": case, "kind": rs[0]["kind"], "planner": planner, "queries": len(ran),
            "solved": len(solved),
            "success_rate": len(solved) / len(ran) if ran else None,
            "connected": len(conn),
            "solved_where_connected": (sum(r["success"] for r in conn) / len(conn)
                                       if conn else None),
            "time_median_s": t_med,
            "time_p90_s": times[min(len(times) - 1, int(0.9 * len(times)))] if times else None,
            "length_ratio_median": statistics.median(ratios) if ratios else None,
            "length_ratio_max": max(ratios) if ratios else None,
            "collision_free_rate": sum(free) / len(free) if free else None,
            "speedup_vs_pyastar2d": speed,
            "status": (None if ran else rs[0]["status"]),
        })
    return out


# ------------------------------------------------------------------------------ output
def _atomic_write(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, data)


def _csv_bytes(records: list[dict]) -> bytes:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(RECORD_KEYS), extrasaction="ignore")
    writer.writeheader()
    for r in records:
        row = {}
        for k in RECORD_KEYS:
            v = r.get(k)
            if isinstance(v, (list, tuple)):
                v = " ".join(str(x) for x in v)
            elif isinstance(v, float):
                v = "" if not math.isfinite(v) else repr(v)
            elif v is None:
                v = ""
            row[k] = v
        writer.writerow(row)
    return buf.getvalue().encode()


def _plot_bytes(records: list[dict], summary: list[dict]) -> bytes:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(16, 5.2), layout="constrained")
    ax1, ax2, ax3 = fig.subplots(1, 3)
    planners = list(dict.fromkeys(r["planner"] for r in records))
    # 1: random monotone grids, time vs size per planner (median over densities' medians)
    rnd = [s for s in summary if s["kind"] == "random" and s["time_median_s"]
           and s["solved"] and not s["case"].endswith("-any")]  # solved runs only
    for p in planners:
        by_size: dict[int, list[float]] = {}
        for s in rnd:
            if s["planner"] == p:
                size = int(s["case"].split("-")[1])
                by_size.setdefault(size, []).append(s["time_median_s"])
        if by_size:
            xs = sorted(by_size)
            ax1.plot(xs, [statistics.median(by_size[x]) * 1e3 for x in xs], "o-", label=p)
    ax1.set_xscale("log")
    ax1.set_yscale("log")
    ax1.set_xlabel("random grid side (cells)")
    ax1.set_ylabel("query time, median (ms)")
    ax1.set_title("Random grids with a monotone path (10-30 %)")
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8)
    # 2: length ratio to the optimum on maps
    data, names = [], []
    for p in planners:
        vals = [r["length_ratio"] for r in records
                if r["planner"] == p and r["kind"] in ("movingai", "ros") and r["success"]
                and r["length_ratio"] is not None]
        if vals:
            data.append(vals)
            names.append(f"{p}\n(n={len(vals)})")
    if data:
        ax2.boxplot(data)
        ax2.set_xticks(range(1, len(names) + 1), names, rotation=30, fontsize=7)
        ax2.axhline(1.05, color="r", ls="--", lw=0.8, label="1.05 x optimum")
        ax2.legend(fontsize=8)
    ax2.set_ylabel("length / octile optimum")
    ax2.set_title("Path length on map queries (solved ones)")
    ax2.grid(True, alpha=0.3)
    # 3: success rate per map case and planner
    cases = list(dict.fromkeys(s["case"] for s in summary if s["kind"] in ("movingai", "ros")))
    if cases:
        width = 0.8 / max(1, len(planners))
        for k, p in enumerate(planners):
            ys = []
            for c in cases:
                row = next((s for s in summary if s["case"] == c and s["planner"] == p), None)
                ys.append(row["success_rate"] if row and row["success_rate"] is not None
                          else 0.0)
            ax3.bar(np.arange(len(cases)) + k * width, ys, width, label=p)
        ax3.set_xticks(np.arange(len(cases)) + 0.4 - width / 2,
                       [c.replace("movingai-", "").replace("ros-", "ros:") for c in cases],
                       rotation=35, fontsize=7, ha="right")
        ax3.set_ylim(0, 1.05)
        ax3.legend(fontsize=7)
    ax3.set_ylabel("solved fraction")
    ax3.set_title("Success on map queries")
    buf = io.BytesIO()
    FigureCanvasAgg(fig).print_png(buf)
    return buf.getvalue()


# ------------------------------------------------------------------------------ entry
def run_suite(cases: Iterable[Case] | None = None, repeats: int = 5, out_dir="bench-results",
              progress: Callable[[int, int, str], None] | None = None, *,
              planners: Iterable[str] | None = None, time_cap: float = 1.0,
              max_queries: int | None = None, ompl_budget: float = 0.5,
              peer_limits: bool = True, show_progress: bool = True, plot: bool = True,
              quick: bool = False, maps_dir=None) -> dict:
    """Run the benchmark; write ``results.json``, ``results.csv``, ``results.png`` into
    ``out_dir`` (atomically) and return the JSON document as a dict.

    ``cases``: :class:`Case` objects (default :func:`default_cases`, or
    :func:`quick_cases` with ``quick=True``).  ``repeats``: runs per query (median; adaptive,
    see ``time_cap`` s).  ``progress(done, total, label)``: called after every query; when
    ``None`` a rich progress bar is shown (``show_progress=False``: nothing).
    ``planners``: peer names (default: every available peer; missing ones are recorded as
    skipped).  ``max_queries``: per case and planner.  ``ompl_budget`` (s): RRT* time.
    ``peer_limits``: apply the slow peers' ``max_cells`` / ``max_queries``.
    """
    t_start = time.time()
    if cases is None:
        cases = quick_cases(maps_dir) if quick else default_cases(maps_dir=maps_dir)
    cases = list(cases)
    wanted = list(PEERS) if planners is None else list(planners)
    unknown = [p for p in wanted if p not in PEERS]
    if unknown:
        raise InputError(f"planners: unknown {unknown}; expected names from {list(PEERS)}")
    runnable = [p for p in wanted if PEERS[p].available]
    missing = {p: PEERS[p].reason for p in wanted if not PEERS[p].available}

    def n_queries(case: Case, name: str) -> int:
        k = len(case.queries)
        if max_queries is not None:
            k = min(k, max_queries)
        peer = PEERS[name]
        if peer_limits and peer.max_cells is not None and case.cells > peer.max_cells:
            return 1
        if peer_limits and peer.max_queries is not None:
            k = min(k, peer.max_queries)
        return len(_sample_rows(len(case.queries), k))

    total = sum(n_queries(c, p) for c in cases for p in runnable)
    prog = _Progress(progress, total, enabled=show_progress)
    records: list[dict] = []
    try:
        for case in cases:
            records += _run_case(case, runnable, repeats, time_cap, max_queries, ompl_budget,
                                 prog, peer_limits)
            for name, why in missing.items():
                rec = dict.fromkeys(RECORD_KEYS)
                h, w = case.occupied.shape
                rec.update({"case": case.name, "kind": case.kind, "width": w, "height": h,
                            "planner": name, "algorithm": PEERS[name].algorithm,
                            "status": "skipped", "success": False,
                            "error": f"not installed: {why}"})
                records.append(rec)
    finally:
        prog.close()
    summary = _summarize(records)
    doc = {
        "meta": {
            "suite": "prfplan.bench.suite",
            "started": time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(t_start)),
            "seconds": time.time() - t_start,
            "python": platform.python_version(),
            "platform": platform.platform(),
            "cpu_count": os.cpu_count(),
            "numpy": np.__version__,
            "versions": peer_versions(),
            "missing": missing,
            "repeats": repeats, "time_cap_s": time_cap, "ompl_budget_s": ompl_budget,
            "max_queries": max_queries, "peer_limits": peer_limits,
            "units": "lengths, clearances in cells; curvature in 1/cell; times in s",
        },
        "cases": [c.describe() for c in cases],
        "record_keys": list(RECORD_KEYS),
        "summary_keys": list(SUMMARY_KEYS),
        "records": records,
        "summary": summary,
    }
    doc = to_jsonable(doc)
    out = Path(out_dir)
    _atomic_write(out / "results.json", json.dumps(doc, indent=1).encode())
    _atomic_write(out / "results.csv", _csv_bytes(doc["records"]))
    if plot:
        _atomic_write(out / "results.png", _plot_bytes(doc["records"], doc["summary"]))
    doc["files"] = {k: str(out / f"results.{k}") for k in (("json", "csv", "png") if plot
                                                            else ("json", "csv"))}
    return doc
