"""``prfplan bench core``: the core speed targets of SPEC section 4, measured in one run.

Each figure is measured here and now, and set beside a baseline measured in the same run
(naive itertools enumeration, the float64 matrix form, a numpy DP); nothing is asserted.
"""

from __future__ import annotations

from collections.abc import Callable

TARGETS = {
    "enumeration_rate": 20e6,  # paths/s, engines + moves, streamed
    "bezier_seconds": 0.020,  # N = 2000, 10 000 samples
    "bezier_rel_error": 1e-12,
    "dp_best_path_ms": 5.0,  # 1000 x 1000, 20 % faults
    "dp_count_seconds": 2.0,
    "plan_1000_ms": 50.0,  # whole plan from an occupancy array, issue 3
    "plan_2000_ms": 200.0,
    "plan_2000_peak_mb": 300.0,
    "plan_geometry_1000_ms": 100.0,  # SPEC section 4: obstacles given as geometry
    "sim_real_time_factor": 100.0,  # camera on, 20 x 20 m world, 50 obstacles, issue 4
    "dynamic_real_time_factor": 100.0,  # 10 moving obstacles, 360-beam lidar, 2 robots (#10)
    "startup_ratio": 2.0,  # `prfplan plan` wall / bare `import numpy, shapely, numba, yaml`
}


def run_core(quick: bool = False, log: Callable[[str], None] = print) -> dict:
    """Run the enumeration, Bezier and DP benchmarks; log a table; return all figures."""
    from prfplan.bench.bezier import bench_bezier
    from prfplan.bench.dp import bench_dp
    from prfplan.bench.enumeration import bench_enumeration
    from prfplan.bench.plan import bench_geometry_plan, bench_whole_plan
    from prfplan.bench.sim import bench_dynamic, bench_sim
    from prfplan.bench.startup import bench_startup

    log("enumeration (16x16, streamed chunks) ...")
    enum = bench_enumeration(16, 16, repeats=1 if quick else 3,
                             paths=2_000_000 if quick else 20_000_000)
    log("Bezier evaluation (N = 2000, 10 000 samples, mpmath reference) ...")
    bez = bench_bezier(repeats=3 if quick else 15,
                       matrix_degrees=(5, 20, 40) if quick else (5, 10, 15, 20, 25, 30, 40))
    log("dynamic programming (1000 x 1000, 20 % faults) ...")
    dp = bench_dp(size=300 if quick else 1000, repeats=5 if quick else 21,
                  baseline_repeats=1 if quick else 3)
    log("whole plan from an occupancy array (1000^2 and 2000^2, 20 % blocked) ...")
    sizes = (300, 600) if quick else (1000, 2000)
    plans = [bench_whole_plan(size, repeats=3 if quick else 7) for size in sizes]
    # the same with a robot of radius 0.02 m (0.4 cell): inflation runs, the curve must keep
    # the clearance, so more pieces are needed
    grown = bench_whole_plan(sizes[0], repeats=3 if quick else 7, clearance=0.02)
    geometry = bench_geometry_plan(sizes[0], repeats=3 if quick else 5)
    log("simulation (20 x 20 m, 50 obstacles, camera on / off) ...")
    sim = bench_sim(repeats=1 if quick else 3)
    on, off = sim["camera_on"], sim["camera_off"]
    log("dynamic simulation (10 moving obstacles, 360-beam lidar, two robots) ...")
    dyn = bench_dynamic(repeats=1 if quick else 3)
    log("start-up: `prfplan plan examples/two_obstacles.yaml` vs bare imports ...")
    startup = bench_startup(repeats=3 if quick else 5, cold=not quick)
    rows = [
        ("enumeration, paths/s", enum["paths_per_second"], f">= {TARGETS['enumeration_rate']:.0e}",
         enum["paths_per_second"] >= TARGETS["enumeration_rate"],
         f"{enum['speedup']:.0f}x naive itertools"),
        ("Bezier N=2000, 10k samples, s", bez["stable"]["median_seconds"],
         f"<= {TARGETS['bezier_seconds']}", bez["stable"]["median_seconds"]
         <= TARGETS["bezier_seconds"], ""),
        ("Bezier max relative error", bez["stable"]["max_rel_error"],
         f"<= {TARGETS['bezier_rel_error']:.0e}",
         bez["stable"]["max_rel_error"] <= TARGETS["bezier_rel_error"], "vs mpmath, 50 digits"),
        (f"DP best path {dp['size']}^2, ms", dp["best_path_ms_median"],
         f"<= {TARGETS['dp_best_path_ms']}", dp["best_path_ms_median"]
         <= TARGETS["dp_best_path_ms"], f"{dp['best_path_speedup']:.0f}x numpy DP"),
        (f"DP exact count {dp['size']}^2, s", dp["count_s"], f"<= {TARGETS['dp_count_seconds']}",
         dp["count_s"] <= TARGETS["dp_count_seconds"],
         f"{dp['count_decimal_digits']} digits"),
    ]
    small, large = plans
    rows += [
        (f"whole plan {small['size']}^2, ms", small["median_ms"],
         f"<= {TARGETS['plan_1000_ms']}", small["median_ms"] <= TARGETS["plan_1000_ms"],
         f"DP {small['search_ms']:.1f} ms, {small['pieces']} pieces"),
        (f"whole plan {large['size']}^2, ms", large["median_ms"],
         f"<= {TARGETS['plan_2000_ms']}", large["median_ms"] <= TARGETS["plan_2000_ms"],
         f"DP {large['search_ms']:.1f} ms, {large['pieces']} pieces"),
        (f"whole plan {grown['size']}^2, robot r=0.02 m, ms", grown["median_ms"], "-", None,
         f"{grown['pieces']} pieces, {grown['status']}"),
        (f"whole plan {geometry['size']}^2, 50 shapes as geometry, ms", geometry["median_ms"],
         f"<= {TARGETS['plan_geometry_1000_ms']:.0f}",
         geometry["median_ms"] <= TARGETS["plan_geometry_1000_ms"],
         f"{geometry['pieces']} pieces, {geometry['status']}"),
        (f"whole plan {large['size']}^2 peak traced MB", large["peak_traced_mb"],
         f"<= {TARGETS['plan_2000_peak_mb']}",
         large["peak_traced_mb"] <= TARGETS["plan_2000_peak_mb"], "tracemalloc"),
    ]
    rows.append(("simulation real-time factor, camera on", on["real_time_factor"],
                 f">= {TARGETS['sim_real_time_factor']:.0f}",
                 on["real_time_factor"] >= TARGETS["sim_real_time_factor"],
                 f"{on['status']}, {on['replans']} replans; camera off "
                 f"{off['real_time_factor']:.0f}x"))
    rows.append(("dynamic sim real-time factor, warm", dyn["real_time_factor"],
                 f">= {TARGETS['dynamic_real_time_factor']:.0f}",
                 dyn["real_time_factor"] >= TARGETS["dynamic_real_time_factor"],
                 f"{dyn['status']}, {dyn['sim_seconds']:.0f} s simulated, 2 robots"))
    cold = startup["cold_seconds"]
    rows.append(("start-up `prfplan plan`, warm cache, s", startup["plan_seconds"],
                 f"<= {TARGETS['startup_ratio']:.0f}x imports",
                 startup["ratio"] <= TARGETS["startup_ratio"],
                 f"imports {startup['imports_seconds']:.2f} s, ratio {startup['ratio']:.1f}x; "
                 + ("cold cache not measured" if cold is None else f"cold cache {cold:.1f} s")))
    for row in bez["matrix_form"]:
        rows.append((f"matrix form N={row['N']} max abs error", row["max_abs_error"], "-", None,
                     f"stable: {row['stable_max_abs_error']:.1e}"))
    _log_table(rows, log, quick)
    return {"quick": quick, "enumeration": enum, "bezier": bez, "dp": dp,
            "plan": plans + [grown], "geometry_plan": geometry, "sim": sim, "dynamic": dyn,
            "startup": startup,
            "targets": TARGETS,
            "met": {name: ok for name, _v, _t, ok, _b in rows if ok is not None}}


def _log_table(rows, log, quick: bool) -> None:
    from io import StringIO

    from rich.console import Console
    from rich.table import Table

    table = Table(title="prfplan bench core" + (" (quick)" if quick else ""))
    for col in ("measure", "value", "target", "met", "baseline / note"):
        table.add_column(col)
    for name, value, target, ok, note in rows:
        met = "-" if ok is None else ("yes" if ok else "NO")
        table.add_row(name, f"{value:.4g}", target, met, note)
    buffer = StringIO()
    Console(file=buffer, width=110, color_system=None).print(table)
    log(buffer.getvalue().rstrip())
