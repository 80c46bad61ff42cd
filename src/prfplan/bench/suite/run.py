"""Running one case: every planner on every (sampled) query, one record each."""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from prfplan.bench.peers import PEERS
from prfplan.bench.suite.cases import Case, _components, _sample_rows
from prfplan.bench.suite.geometry import (
    _corners,
    _curve_points,
    _max_turn_deg,
    _OctileReference,
    _polyline_length,
    recheck,
)
from prfplan.bench.timing import time_runs
from prfplan.engine import dp
from prfplan.errors import LimitError
from prfplan.grid.exact import ExactReference
from prfplan.grid.frames import frame_for
from prfplan.grid.lattice import Grid
from prfplan.progress import progress_bar
from prfplan.world.scenario import Robot

RECORD_KEYS = (
    "case", "kind", "map", "width", "height", "density", "seed", "monotone_case",
    "query", "scen_line", "bucket", "start", "goal", "connected", "monotone_exists",
    "planner", "algorithm", "connectivity", "status", "success", "error",
    "repeats", "time_median_s", "time_min_s", "time_first_s", "setup_s", "query_setup_s",
    "plan_seconds", "search_seconds", "legs",
    "path_points", "path_length", "curve_length", "optimal_length", "reference_length",
    "length_ratio", "max_curvature", "max_turn_deg", "min_clearance",
    "collision_free", "recheck_min_distance", "endpoints_ok",
    "exact_length", "exact_note", "length_ratio_exact", "corners", "max_curvature_cells",
    "shorter_than_astar_los",
)

#: Planners whose record is a prfplan curve (length = curve length, curve-quality keys).
CURVE_PLANNERS = tuple(name for name, peer in PEERS.items() if peer.curve)
#: Planners that search the monotone lattice (no ``diagonal`` option).
PRF_PLANNERS = (*CURVE_PLANNERS, "prfplan-dp")
#: Above this many cells the exact reference is skipped (its search is too slow there).
EXACT_MAX_CELLS = 300_000


def _monotone_exists(grid, start, goal) -> bool:
    return dp.max_vertices(frame_for(start, goal).lattice(grid)) is not None


class _Progress:
    """``progress(done, total, label)`` callable, or the terminal progress bar when ``None``
    (:mod:`prfplan.progress`: drawn only on a terminal)."""

    def __init__(self, progress: Callable | None, total: int, enabled: bool = True):
        self.callable = progress
        self.total = total
        self.done = 0
        self._bar = progress_bar("bench", total, enabled=progress is None and enabled)

    def step(self, label: str, n: int = 1) -> None:
        self.done += n
        if self.callable is not None:
            self.callable(self.done, self.total, label)
        else:
            self._bar.update(self.done, description=label[:40])

    def close(self) -> None:
        self._bar.close()


def _queries(case: Case, grid: Grid, occ: np.ndarray, radius: float = 0.0) -> list[dict]:
    """The case's queries with connectivity, the octile reference, the exact optimum (of a
    disc of ``radius`` cells when > 0) and monotone existence."""
    labels = _components(occ)
    ref = _OctileReference(occ) if case.cells <= 400_000 else None
    exact, exact_note = None, None
    if case.cells > EXACT_MAX_CELLS:
        exact_note = f"skipped: {case.cells} cells > {EXACT_MAX_CELLS} (exact search too slow)"
    else:
        exact, exact_note = _exact_reference(occ, radius)
    queries = []
    for k, q in enumerate(case.queries):
        s, g = tuple(q["start"]), tuple(q["goal"])
        connected = bool(labels[s[1], s[0]] != 0 and labels[s[1], s[0]] == labels[g[1], g[0]])
        ref_len = ref.length(s, g) if (ref is not None and connected) else None
        opt = q.get("optimal_length", ref_len)
        ex_len, note = None, exact_note
        if exact is not None and connected:
            ex_len = exact.path(s, g, radius=radius).length
            if not math.isfinite(ex_len):
                ex_len, note = None, "unreachable for the disc robot"
        elif exact is not None:
            note = "not connected"
        queries.append({**q, "query": k, "start": s, "goal": g, "connected": connected,
                        "reference_length": ref_len, "optimal_length": opt,
                        "exact_length": ex_len, "exact_note": note,
                        "monotone_exists": _monotone_exists(grid, s, g)})
    return queries


def _exact_reference(occ: np.ndarray, radius: float) -> tuple[ExactReference | None,
                                                                 str | None]:
    """The map's exact reference (one per map; for a disc of ``radius`` cells > 0 its
    tangent graph built now), or ``None`` and why when the disc's graph refuses the map
    (more than :data:`~prfplan.grid.exact_disc.MAX_CIRCLES` convex corners)."""
    exact = ExactReference(occ)
    if radius > 0:
        try:
            exact.disc(radius)
        except LimitError as exc:
            return None, f"skipped: {exc}"
    return exact, None


def _chosen_queries(case: Case, queries: list[dict], name: str, max_queries: int | None,
                    peer_limits: bool) -> tuple[list[dict], str | None]:
    """The sampled queries of planner ``name`` and why it is skipped (``None``: it runs)."""
    peer = PEERS[name]
    limit_q = len(queries)
    if max_queries is not None:
        limit_q = min(limit_q, max_queries)
    if peer_limits and peer.max_queries is not None:
        limit_q = min(limit_q, peer.max_queries)
    chosen = [queries[k] for k in _sample_rows(len(queries), limit_q)]
    if peer_limits and peer.max_cells is not None and case.cells > peer.max_cells:
        return queries[:1], f"skipped: {case.cells} cells > {peer.max_cells} (slow peer limit)"
    return chosen, None


def _prepare(name: str, occ: np.ndarray, grid: Grid, diagonal: bool, ompl_budget: float,
             radius: float = 0.0) -> tuple[object, float | None, str | None]:
    """``(solver, setup seconds, None)`` or ``(None, None, why)`` if the setup failed;
    ``radius`` (cells): the prfplan curve planners plan for a disc robot that size."""
    peer = PEERS[name]
    try:
        t0 = time.perf_counter()
        if radius > 0:
            robot = Robot(radius=radius * float(grid.cell), margin=0.0)
            solver = peer.prepare(occ, grid=grid, plan_options={"robot": robot})
        elif name in PRF_PLANNERS:
            solver = peer.prepare(occ, grid=grid)
        elif name == "ompl-rrtstar":
            solver = peer.prepare(occ, budget=ompl_budget)
        else:
            solver = peer.prepare(occ, diagonal=diagonal)
        return solver, time.perf_counter() - t0, None
    except Exception as exc:  # noqa: BLE001 - a peer failing is a result
        return None, None, f"error in setup: {type(exc).__name__}: {exc}"


def _connectivity(name: str, diagonal: bool) -> str | int:
    if name in PRF_PLANNERS:
        return "monotone"
    if name in ("ompl-rrtstar", "pmp-theta", "astar-los"):
        return "continuous"
    return 8 if diagonal else 4


def _record(base: dict, q: dict, name: str, diagonal: bool, setup_s: float | None) -> dict:
    rec = dict.fromkeys(RECORD_KEYS)
    rec.update(base)
    rec.update({
        "query": q["query"], "scen_line": q.get("scen_line"), "bucket": q.get("bucket"),
        "start": list(q["start"]), "goal": list(q["goal"]),
        "connected": q["connected"], "monotone_exists": q["monotone_exists"],
        "optimal_length": q["optimal_length"], "reference_length": q["reference_length"],
        "exact_length": q["exact_length"], "exact_note": q["exact_note"],
        "planner": name, "algorithm": PEERS[name].algorithm,
        "connectivity": _connectivity(name, diagonal),
        "setup_s": setup_s, "success": False,
    })
    return rec


def _run_case(case: Case, planners: list[str], repeats: int, time_cap: float,
              max_queries: int | None, ompl_budget: float, prog: _Progress,
              peer_limits: bool, radius: float = 0.0) -> list[dict]:
    occ = np.ascontiguousarray(case.occupied, dtype=bool)
    h, w = occ.shape
    grid = case.grid if case.grid is not None else Grid.from_occupancy(occ)
    cell, origin = float(grid.cell), tuple(grid.origin)
    queries = _queries(case, grid, occ, radius)
    base = {
        "case": case.name, "kind": case.kind, "map": case.info.get("map"),
        "width": w, "height": h, "density": case.info.get("density"),
        "seed": case.info.get("seed"), "monotone_case": case.info.get("monotone_case"),
    }
    records = []
    for name in planners:
        chosen, skip_reason = _chosen_queries(case, queries, name, max_queries, peer_limits)
        diagonal = case.diagonal if name not in PRF_PLANNERS else False
        solver, setup_s = None, None
        if skip_reason is None and radius > 0 and name not in CURVE_PLANNERS:
            skip_reason = "skipped: a point planner (the robot radius asks for clearance)"
        if skip_reason is None:
            solver, setup_s, skip_reason = _prepare(name, occ, grid, diagonal, ompl_budget,
                                                    radius)
        for q in chosen:
            rec = _record(base, q, name, diagonal, setup_s)
            if skip_reason is not None:
                rec["status"] = "skipped" if skip_reason.startswith("skipped") else "error"
                rec["error"] = skip_reason
                records.append(rec)
                prog.step(f"{case.name} {name}", len(chosen) if q is chosen[0] else 0)
                break
            try:
                _measure(rec, name, PEERS[name], solver, q, occ, cell, origin, repeats,
                         time_cap, radius)
            except Exception as exc:  # noqa: BLE001
                rec["status"], rec["error"] = "error", f"{type(exc).__name__}: {exc}"
                rec["success"] = False
            records.append(rec)
            prog.step(f"{case.name} {name}")
    if radius == 0:  # A* + line of sight is a point robot's path
        _compare_astar_los(records, occ)
    return records


def _compare_astar_los(records: list[dict], occ: np.ndarray) -> None:
    """``shorter_than_astar_los`` of the curve records: against the astar-los record of the
    same query, or (astar-los not run) against its length computed here."""
    los = {r["query"]: r["path_length"] for r in records
           if r["planner"] == "astar-los" and r["success"]}
    ran = {r["query"] for r in records if r["planner"] == "astar-los"}
    solver = None
    for r in records:
        if r["planner"] not in CURVE_PLANNERS or not r["success"] or r["curve_length"] is None:
            continue
        q = r["query"]
        if q not in ran and PEERS["astar-los"].available:
            solver = solver or PEERS["astar-los"].prepare(occ)
            pts = solver(r["start"], r["goal"])
            los[q] = _polyline_length(np.asarray(pts)) if pts is not None else None
            ran.add(q)
        if los.get(q) is not None:
            r["shorter_than_astar_los"] = bool(r["curve_length"] < los[q] - 1e-9)


def _measure(rec, name, peer, solver, q, occ, cell, origin, repeats, time_cap,
             radius: float = 0.0) -> None:
    s, g = q["start"], q["goal"]
    hook = getattr(solver, "prepare_query", None)
    if hook is not None:
        t0 = time.perf_counter()
        hook(s, g)
        rec["query_setup_s"] = time.perf_counter() - t0
    reps = 1 if peer.anytime else repeats
    timing = time_runs(lambda: solver(s, g), reps, time_cap)
    pts = timing.result
    rec.update({"repeats": timing.runs, "time_median_s": timing.median_s,
                "time_min_s": timing.min_s, "time_first_s": timing.first_s})
    check_pts = None
    curve = name in CURVE_PLANNERS
    if curve:
        check_pts = _curve_record(rec, solver.last_plan, cell, origin)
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
        if curve:
            ends = bool(np.hypot(*(check_pts[0] - s)) <= 1e-6
                        and np.hypot(*(check_pts[-1] - g)) <= 1e-6)
            rec["endpoints_ok"] = bool(rec["endpoints_ok"] and ends)
        rc = recheck(occ, check_pts, band=3 + int(math.ceil(radius)))
        near = rc["min_distance"] is not None and rc["min_distance"] < radius - 1e-6
        rec["collision_free"] = bool(rc["collision_free"] and not near)
        rec["recheck_min_distance"] = rc["min_distance"]
    length = rec["curve_length"] if curve else rec["path_length"]
    rec["length_ratio"] = _ratio(length, q.get("optimal_length"))
    rec["length_ratio_exact"] = _ratio(length, q.get("exact_length"))
    rec["success"] = bool(rec["status"] == "ok" and rec["endpoints_ok"])


def _ratio(length: float | None, ref: float | None) -> float | None:
    if length is None or ref is None:
        return None
    if ref == 0:
        return 1.0 if length == 0 else None
    return length / ref


def _curve_record(rec: dict, plan, cell: float, origin) -> np.ndarray | None:
    """The plan's metrics into ``rec`` (cells); returns the dense curve samples (or None)."""
    m = plan.metrics
    rec["status"] = plan.status
    rec["plan_seconds"] = m.get("plan_seconds")
    rec["search_seconds"] = m.get("search_seconds")
    rec["legs"] = m.get("legs")
    if not plan.ok:
        return None
    rec["curve_length"] = (m["curve_length"] / cell
                           if m.get("curve_length") is not None else None)
    rec["max_curvature"] = (m["max_curvature"] * cell
                            if m.get("max_curvature") is not None else None)
    rec["max_curvature_cells"] = rec["max_curvature"]
    mc = m.get("min_clearance")
    rec["min_clearance"] = mc / cell if mc is not None and math.isfinite(mc) else None
    pts = _curve_points(plan, cell, origin)
    rec["corners"] = _corners(pts)
    return pts

