"""The ``prfplan`` subcommands: each a small spec (name, help, arguments, handler).

Handlers import the library lazily so ``prfplan --help`` stays fast; they print results
to stdout, progress and notes to stderr, and write output files whole or not at all.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from prfplan.cli import serve
from prfplan.cli.args import (
    EXIT_FAILED,
    EXIT_OK,
    MAX_BEZIER_ORDER,
    MAX_CANDIDATES,
    MAX_DT,
    MAX_FPS,
    MAX_LATTICE_SEGMENTS,
    MAX_RADIUS,
    MAX_SIM_STEPS,
    MAX_SPEEDUP,
    MAX_T_MAX,
    MIN_DT,
    fault_node,
    int_in,
    non_negative_int,
    number_in,
    point,
    pose,
    positive_int,
    record_output,
    split_pose,
)
from prfplan.cli.batch import batch_arguments, run_batch_command, run_bench_batch


@dataclass(frozen=True)
class Command:
    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


def _note(text: str) -> None:
    print(text, file=sys.stderr)


def _wrote(path: Path, existed: bool) -> None:
    record_output(path, existed)  # removed again if a later output fails
    _note(f"wrote {path}" + (" (replaced the existing file)" if existed else ""))


def _write_json(path_text: str, document) -> None:
    from prfplan.io import atomic_write_compact_json, compact_json

    if path_text == "-":
        sys.stdout.write(compact_json(document))
        return
    path = Path(path_text)
    existed = path.exists()
    atomic_write_compact_json(path, document)
    _wrote(path, existed)


def _save_figure(fig, path_text: str) -> None:
    from prfplan.plotting import save_figure

    path = Path(path_text)
    existed = path.exists()
    save_figure(fig, path)
    _wrote(path, existed)


# ---------------------------------------------------------------------- paths / vprf
def _lattice_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("m", type=non_negative_int, metavar="M", help="x-axis segments")
    p.add_argument("n", type=non_negative_int, metavar="N", help="y-axis segments")
    p.add_argument("--fault", type=fault_node, action="append", default=[], metavar="I,J",
                   help="fault node (i, j); repeat for several")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.add_argument("--limit", type=non_negative_int, default=None, metavar="L",
                   help="refuse to enumerate more than L paths (default 10,000,000)")


def _lattice(args):
    from prfplan.errors import LimitError
    from prfplan.grid import Lattice
    from prfplan.io import limit
    from prfplan.world.maps import MAX_CELLS

    cells = limit("MAX_CELLS", MAX_CELLS)
    if args.m + args.n > MAX_LATTICE_SEGMENTS or (args.m + 1) * (args.n + 1) > cells:
        raise LimitError(f"M N: expected M + N <= {MAX_LATTICE_SEGMENTS} and (M+1)(N+1) <= "
                         f"{cells:.0f} nodes (PRFPLAN_MAX_CELLS), found {args.m} {args.n}")

    return Lattice.with_faults(args.m, args.n, args.fault)


def _limit(args) -> int:
    from prfplan.engine import DEFAULT_MAX_PATHS

    return DEFAULT_MAX_PATHS if args.limit is None else args.limit


def run_paths(args) -> int:
    from prfplan.engine import check_enumeration_limit
    from prfplan.ranking import iter_path_records

    lattice = _lattice(args)
    check_enumeration_limit(lattice.m, lattice.n, _limit(args))
    out = sys.stdout
    records = iter_path_records(lattice)
    if args.json:
        out.write("[")
        for k, record in enumerate(records):
            out.write((",\n " if k else "\n ") + json.dumps(record))
        out.write("\n]\n")
        return EXIT_OK
    width = lattice.m + lattice.n
    out.write(f"{'index':>7}  {'moves':<{max(width, 5)}}  {'engine':<{3 * lattice.n + 2}}"
              f"  vertices  feasible\n")
    for r in records:
        engine = "[" + " ".join(str(v) for v in r["engine"]) + "]"
        out.write(f"{r['index']:>7}  {r['moves']:<{max(width, 5)}}  {engine:<{3 * lattice.n + 2}}"
                  f"  {r['vertices']:>8}  {'yes' if r['feasible'] else 'X':>8}\n")
    return EXIT_OK


def run_vprf(args) -> int:
    from prfplan.ranking import format_pages, vprf_json

    lattice = _lattice(args)
    document = vprf_json(lattice, max_paths=_limit(args))
    if args.json:
        json.dump(document, sys.stdout)
        sys.stdout.write("\n")
        return EXIT_OK
    print(f"V-PRF matrix of the [{args.m}x{args.n}] grid (rows i2, columns i1, pages by the "
          "outer engines; X = infeasible)")
    print(format_pages(document["pages"]))
    print()
    print(f"sorted optimum-paths vector ({len(document['sorted'])} feasible paths, most "
          "vertices first, ties by index):")
    print(f"{'rank':>6}  {'index':>7}  {'vertices':>8}  engine")
    for k, entry in enumerate(document["sorted"], start=1):
        engine = "[" + " ".join(str(v) for v in entry["engine"]) + "]"
        print(f"{k:>6}  {entry['index']:>7}  {entry['vertices']:>8}  {engine}")
    return EXIT_OK


# ---------------------------------------------------------------------- bezier-matrix
def _bezier_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("order", type=non_negative_int, metavar="N", help="curve order (degree)")
    p.add_argument("--json", action="store_true", help='print {"N": N, "matrix": [[...]]}')


def run_bezier_matrix(args) -> int:
    from prfplan.curve.bezier_matrix import bezier_matrix, bezier_matrix_paper
    from prfplan.errors import LimitError

    if args.order > MAX_BEZIER_ORDER:
        raise LimitError(f"N: expected an order <= {MAX_BEZIER_ORDER} (exact integers grow as "
                         f"N^2 digits), found {args.order}")

    matrix = bezier_matrix_paper(args.order)
    if matrix != bezier_matrix(args.order):  # pragma: no cover - proven equal in the tests
        raise AssertionError("paper construction differs from the closed form")
    if args.json:
        json.dump({"N": args.order, "matrix": matrix}, sys.stdout)
        sys.stdout.write("\n")
        return EXIT_OK
    width = max(len(str(v)) for row in matrix for v in row)
    print(f"M_{args.order}: B(t) = [1 t ... t^{args.order}] * M * P  (paper's construction, "
          "exact integers)")
    for row in matrix:
        print(" ".join(str(v).rjust(width) for v in row))
    return EXIT_OK


# ---------------------------------------------------------------------- plan
def _plan_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", metavar="SCENARIO.yaml",
                   help="scenario YAML (name, grid or map, start/goal or mission, robot, "
                   "obstacles; see the examples folder), or a map (ROS map_server YAML, "
                   "MovingAI .map, image) with --start and --goal (or --scen and --index)")
    p.add_argument("--start", type=pose, default=None, metavar="X,Y[,YAW]",
                   help="start (m) anywhere in free space, optional heading YAW (rad); "
                   "overrides the scenario's, required for a map")
    p.add_argument("--goal", type=pose, default=None, metavar="X,Y[,YAW]",
                   help="goal (m) anywhere in free space, optional arrival heading YAW "
                   "(rad); overrides the scenario's, required for a map")
    p.add_argument("--radius", type=number_in(0.0, MAX_RADIUS, "m", low_open=False),
                   default=None, metavar="M",
                   help="robot radius + margin (m) for a map (default: a point robot)")
    p.add_argument("--unknown-free", action="store_true",
                   help="ROS maps: treat unknown cells as free (default: blocked)")
    p.add_argument("--json", metavar="OUT", default=None, help="write the plan JSON ('-': stdout)")
    p.add_argument("--plot", metavar="OUT.png", default=None, help="write a picture of the plan")
    p.add_argument("--method", choices=["auto", "enumerate", "dp"], default="auto",
                   help="candidate search: enumeration (paper), dynamic programming, or auto")
    p.add_argument("--max-candidates", type=int_in(1, MAX_CANDIDATES),
                   default=None, metavar="K",
                   help="sorted paths tried as one curve before splitting (default 8 when "
                   "enumerating, 2 with DP)")
    p.add_argument("--objective", default="vertices", metavar="NAME",
                   help="vertices (paper, default), clearance, length, time or genetic")
    p.add_argument("--moves", default="binomial", choices=["binomial", "multinomial"],
                   help="binomial: Up/Right (the paper, default); multinomial: also diagonal")
    p.add_argument("--curve", default="auto", choices=["auto", "bezier", "bspline", "smooth"],
                   help="auto (default: smooth on grids up to 300,000 nodes, else bezier), "
                   "bezier (BC-PRF, the paper), bspline (cubic B-spline) or smooth (relaxed "
                   "control points, G2 spiral blends)")
    p.add_argument("--legs", default="auto", choices=["auto", "manhattan", "optimal"],
                   help="auto (default: optimal on maps up to 300,000 nodes, else "
                   "manhattan), manhattan (monotone legs along a 4-connected shortest route, "
                   "the paper) or optimal (along the exact Euclidean optimum)")
    p.add_argument("--paper", action="store_true",
                   help="the paper's own pipeline: --curve bezier --legs manhattan")
    _scen_arguments(p)
    _export_arguments(p, nav_help="the curve as ROS 2 nav_msgs/msg/Path YAML",
                      mcap_help="ROS 2 messages: /plan (nav_msgs/msg/Path)")
    p.add_argument("--trajectory", action="store_true",
                   help="time the curve with the robot's wheel limits: adds trajectory "
                   "{t, x, y, yaw, v, omega} to the JSON, and --csv writes t,x,y,yaw,v,omega")


# ---------------------------------------------------------------------- exports (SPEC 6)
_EXPORT_FLAGS = (("--csv", "csv"), ("--nav-path", "nav_path"), ("--mcap", "mcap"))


def _export_arguments(p: argparse.ArgumentParser, nav_help: str, mcap_help: str) -> None:
    p.add_argument("--csv", metavar="OUT.csv", default=None,
                   help="write a CSV: x,y,yaw,s,curvature (plan) or t,x,y,yaw,v,omega "
                   "(simulate, plan --trajectory); metres, radians, seconds")
    p.add_argument("--nav-path", metavar="OUT.yaml", default=None, help=f"write {nav_help}")
    p.add_argument("--mcap", metavar="OUT.mcap", default=None,
                   help=f"write an MCAP file (Foxglove, ros2 bag) of {mcap_help}")


def _check_output_paths(args, flags: tuple[tuple[str, str], ...]) -> None:
    """Refuse, before any work, every output that could not be written whole: a missing or
    read-only folder, an existing target that is not a regular file (``/dev/full``, a FIFO,
    a directory), a picture or animation format that cannot be written, two outputs at one
    path, an output over the input."""
    from prfplan.errors import InputError
    from prfplan.io import check_output_path

    inputs = {os.path.realpath(p) for p in (getattr(args, "scenario", None),
                                            getattr(args, "scen", None)) if p}
    seen: dict[str, str] = {}
    for flag, attr in flags:
        path = getattr(args, attr, None)
        if not path or path == "-":
            continue
        check_output_path(path, flag)
        where = os.path.realpath(path)
        if where in inputs:
            raise InputError(f"{flag}: expected an output path other than the input file, "
                             f"found {path}")
        if where in seen:
            raise InputError(f"{flag}: expected a path other than the one of {seen[where]}, "
                             f"found {path}")
        seen[where] = flag
        _check_format(flag, path)


def _check_format(flag: str, path: str) -> None:
    """The picture (``--plot``: a format matplotlib writes) or animation (``--gif``: .gif,
    ``--mp4``: .mp4 with imageio-ffmpeg installed) format of an output, before any work."""
    from prfplan.errors import InputError

    suffix = Path(path).suffix.lower()
    if flag in ("--gif", "--mp4") and suffix != "." + flag[2:]:
        raise InputError(f"{flag}: expected a file ending in .{flag[2:]}, found {path}")
    if flag == "--mp4":
        import importlib.util

        if importlib.util.find_spec("imageio_ffmpeg") is None:
            raise InputError("--mp4: expected imageio-ffmpeg installed (it bundles ffmpeg), "
                             "found it missing")
    if flag == "--plot":
        from matplotlib.backend_bases import FigureCanvasBase

        formats = FigureCanvasBase.get_supported_filetypes()
        if suffix[1:] not in formats:
            raise InputError(f"--plot: expected a picture file ending in one of "
                             f"{', '.join('.' + k for k in sorted(formats))}, found {path}")


def _step_guard(dt: float, progress: Callable[..., object]) -> Callable[[float, float], None]:
    """``progress`` for :func:`prfplan.sim.simulate` that first refuses a run of more than
    :data:`~prfplan.cli.args.MAX_SIM_STEPS` control steps (``t_max / dt``, env
    ``PRFPLAN_MAX_SIM_STEPS``), before the loop does any work."""
    from prfplan.errors import LimitError
    from prfplan.io import limit

    most = limit("MAX_SIM_STEPS", MAX_SIM_STEPS)

    def report(t: float, t_max: float) -> None:
        if t_max / dt > most:
            raise LimitError(f"--dt: expected at most {most:.0f} control steps (t_max / dt, "
                             f"PRFPLAN_MAX_SIM_STEPS), found {t_max:g} s / {dt:g} s = "
                             f"{t_max / dt:.0f}")
        progress(t, t_max)

    return report


def _write_exports(args, result, trajectory=None) -> None:
    """Write ``--csv`` / ``--nav-path`` / ``--mcap`` of a plan or a simulation result."""
    for _flag, attr in _EXPORT_FLAGS:
        path_text = getattr(args, attr, None)
        if not path_text:
            continue
        path = Path(path_text)
        existed = path.exists()
        if attr == "csv":
            if trajectory is None:
                result.to_csv(path)
            else:
                result.to_csv(path, trajectory=trajectory)
        elif attr == "nav_path":
            result.to_nav_path(path)
        elif trajectory is None:
            result.to_mcap(path)
        else:
            result.to_mcap(path, trajectory=trajectory)
        _wrote(path, existed)


def _describe_failure(plan) -> str:
    detail = {
        "invalid_start": "the start lies in an obstacle (grown by the robot radius + margin)",
        "invalid_goal": "the goal lies in an obstacle (grown by the robot radius + margin)",
        "no_path": "no collision-free route joins start and goal",
    }.get(plan.status, "planning failed")
    return f"plan failed: status {plan.status}: {detail}"


def _warm_kernels() -> float:
    """On a cold numba cache, say so once on stderr and compile the kernels before
    planning, so that ``plan_seconds`` holds no one-off compile time; returns the seconds
    spent (0 on a warm cache, where the plan's first call only loads its kernels from the
    cache: milliseconds each, counted in ``plan_seconds``)."""
    import numpy as np

    from prfplan.engine.warmup import COLD_COMPILE_SECONDS, kernel_cache_is_cold, warm_up
    from prfplan.grid.lattice import Grid
    from prfplan.planner import plan

    if not kernel_cache_is_cold():
        return 0.0
    _note(f"prfplan: compiling the numba kernels (first run only, about "
          f"{COLD_COMPILE_SECONDS:.0f}-80 s; cached for later runs) ...")
    seconds = warm_up()
    tiny = Grid.from_occupancy(np.zeros((3, 3), bool))
    t0 = time.perf_counter()
    plan(tiny, (0.0, 0.0), (2.0, 2.0))  # the grid, curve and checker kernels
    return seconds + time.perf_counter() - t0


def _pipeline(args) -> tuple[str, str]:
    """``(curve, legs)`` from ``--curve`` / ``--legs`` / ``--paper``."""
    from prfplan.errors import InputError
    from prfplan.planner import PAPER_PIPELINE

    if not args.paper:
        return args.curve, args.legs
    if (args.curve, args.legs) != ("auto", "auto"):
        raise InputError(f"--paper: expected alone (it means --curve "
                         f"{PAPER_PIPELINE['curve']} --legs {PAPER_PIPELINE['legs']}), found "
                         f"with --curve {args.curve} --legs {args.legs}")
    return PAPER_PIPELINE["curve"], PAPER_PIPELINE["legs"]


def run_plan(args) -> int:
    from prfplan.engine.codes import short_engine
    from prfplan.engine.count import short_count
    from prfplan.planner import is_map_path, plan
    from prfplan.world.scenario import Robot, load_scenario

    _check_output_paths(args, _EXPORT_FLAGS + (("--json", "json"), ("--plot", "plot")))
    curve, legs = _pipeline(args)
    options = dict(method=args.method, max_candidates=args.max_candidates,
                   objective=args.objective, curve=curve, moves=args.moves, legs=legs)
    _apply_scen(args)  # --scen/--index set --start/--goal
    (start, start_heading), (goal, goal_heading) = split_pose(args.start), split_pose(args.goal)
    if start_heading is not None:
        options["start_heading"] = start_heading
    if goal_heading is not None:
        options["goal_heading"] = goal_heading
    source: object  # the Grid or Scenario planned on (for the picture)
    if is_map_path(args.scenario):
        from prfplan.grid.inflate import grid_from_occupancy_map
        from prfplan.world.maps import load_map

        if args.start is None or args.goal is None:
            from prfplan.errors import InputError

            raise InputError(f"{args.scenario}: --start/--goal: expected both for a map "
                             "(world x,y in metres), found "
                             f"start={args.start}, goal={args.goal}")
        ros = Path(args.scenario).suffix.lower() in (".yaml", ".yml")
        options_map = {"unknown_is_blocked": False} if args.unknown_free and ros else {}
        map_grid = grid_from_occupancy_map(load_map(args.scenario, **options_map))
        robot = None if args.radius is None else Robot(radius=args.radius, margin=0.0)
        _warm_kernels()
        result = plan(map_grid, start, goal, robot=robot, **options)
        name, source = args.scenario, map_grid
    else:
        scenario = load_scenario(args.scenario)
        _warm_kernels()
        result = plan(scenario, start, goal, **options)
        name, source = scenario.name or args.scenario, scenario
    _write_plan_outputs(args, result, source)
    if args.plot:
        from prfplan.plotting import plan_view

        _save_figure(plan_view(result, source, start=start, goal=goal), args.plot)
    if not result.ok:
        _note(f"prfplan: {_describe_failure(result)}")
        return EXIT_FAILED
    if not args.json or args.json != "-":
        m = result.metrics
        print(f"{name}: ok  engine {short_engine(result.engine)}  "
              f"legs {m['legs']} ({m['legs_from']})  vertices {m['vertices']}  "
              f"feasible paths {short_count(m['feasible_paths'])}  "
              f"{m['curve']} curve, {m['pieces']} pieces  "
              f"length {m['curve_length']:.3f} m  min clearance {_fmt(m['min_clearance'])}  "
              f"({m['plan_seconds'] * 1e3:.1f} ms)")
    return EXIT_OK


def _write_plan_outputs(args, result, source) -> None:
    """``--json`` (with ``trajectory`` for ``--trajectory``) and the exports of a plan
    (skipped, with a note, for a failed plan)."""
    trajectory = None
    if result.ok and args.trajectory:
        trajectory = result.trajectory(getattr(source, "robot", None))
    if args.json:
        document = result.to_json()
        if trajectory is not None:
            document["trajectory"] = trajectory.to_json()
        _write_json(args.json, document)
    if result.ok:
        _write_exports(args, result, trajectory)
    elif any(getattr(args, attr) for _flag, attr in _EXPORT_FLAGS):
        _note("prfplan: the plan failed: --csv/--nav-path/--mcap not written")


def _fmt(value) -> str:
    return "inf" if value is None or value == float("inf") else f"{value:.3f} m"


# ---------------------------------------------------------------------- simulate
def _simulate_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", metavar="SCENARIO.yaml",
                   help="scenario YAML (name, grid or map, start/goal or mission, robot, "
                   "obstacles; see the examples folder), or a map (ROS map_server YAML, "
                   "MovingAI .map, image) with --start and --goal")
    p.add_argument("--json", metavar="OUT", default=None,
                   help="write the simulation JSON ('-': stdout)")
    p.add_argument("--plot", metavar="OUT.png", default=None,
                   help="write the summary picture (map, plans, driven trace, detections)")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--gif", metavar="OUT.gif", default=None, help="write an animated GIF")
    group.add_argument("--mp4", metavar="OUT.mp4", default=None, help="write an MP4 video")
    p.add_argument("--fps", type=number_in(0.0, MAX_FPS, "frames/s"), default=20.0,
                   help=f"animation frames per second, in (0, {MAX_FPS:g}] (default 20)")
    p.add_argument("--speedup", type=number_in(0.0, MAX_SPEEDUP, "s per s"), default=1.0,
                   help=f"simulated seconds per animation second, in (0, {MAX_SPEEDUP:g}] "
                   "(default 1)")
    p.add_argument("--dt", type=number_in(MIN_DT, MAX_DT, "s", low_open=False), default=0.02,
                   help=f"control period (s) in [{MIN_DT:g}, {MAX_DT:g}] (default 0.02; at "
                   f"most {MAX_SIM_STEPS} steps, PRFPLAN_MAX_SIM_STEPS)")
    p.add_argument("--t-max", type=number_in(0.0, MAX_T_MAX, "s"), default=None, metavar="S",
                   help="time limit (s of simulated time; default 5 x the planned time + 30; "
                   f"at most {MAX_T_MAX:g})")
    p.add_argument("--controller", default="kanayama", metavar="NAME",
                   help="tracking controller: kanayama (default) or pure_pursuit")
    p.add_argument("--no-camera", action="store_true",
                   help="turn the camera off (hidden obstacles stay unknown unless the "
                   "robot has a lidar)")
    p.add_argument("--bug2", action="store_true",
                   help="drive the Bug2 baseline (sensor-based) instead of PRF")
    _export_arguments(p, nav_help="the driven path as ROS 2 nav_msgs/msg/Path YAML (poses "
                      "stamped with sim time)",
                      mcap_help="ROS 2 messages: /plan, /odom (one per trajectory sample at "
                      "sim time), /obstacles, /events")
    _simulate_map_arguments(p)


def run_simulate(args) -> int:
    _check_output_paths(args, _EXPORT_FLAGS + (("--json", "json"), ("--plot", "plot"),
                                               ("--gif", "gif"), ("--mp4", "mp4")))
    scenario = _simulate_scenario(args)
    from prfplan.progress import progress_bar

    result: Any
    with progress_bar("simulating", enabled=not args.bug2) as bar:
        if args.bug2:
            from prfplan.sim.bug2 import simulate_bug2

            result = simulate_bug2(scenario, dt=args.dt, t_max=args.t_max,
                                   progress=_step_guard(args.dt, lambda t, t_max: None))
        else:
            from prfplan.sim import simulate

            result = simulate(scenario, dt=args.dt, controller=args.controller,
                              camera=not args.no_camera,
                              progress=_step_guard(args.dt, bar.update), t_max=args.t_max)
    if args.json:
        _write_json(args.json, result.to_json())
    _write_exports(args, result)
    if args.plot:
        from prfplan.plotting import simulation_figure

        _save_figure(simulation_figure(result), args.plot)
    movie = args.gif or args.mp4
    if movie:
        from prfplan.plotting import write_animation

        path = Path(movie)
        existed = path.exists()
        write_animation(result, path, fps=args.fps, speedup=args.speedup)
        _wrote(path, existed)
    m = result.metrics
    line = (f"{scenario.name}: {result.status}  time {m['time']:.2f} s  distance "
            f"{m['distance']:.2f} m  replans {m.get('replans', 0)}  min clearance "
            f"{_fmt(m['min_clearance'])}  collisions {m['collisions']}  "
            f"({m['real_time_factor']:.0f}x real time)")
    if result.status != "reached":
        _note(f"prfplan: simulation ended: {line}")
        return EXIT_FAILED
    if args.json != "-":
        print(line)
    return EXIT_OK


# ---------------------------------------------------------------------- plan --scen
def _scen_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scen", metavar="FILE.scen", default=None,
                   help="MovingAI scenario file of the .map given: plan its query row --index "
                   "(its y-down cells are turned into world points, y up)")
    p.add_argument("--index", type=non_negative_int, default=None, metavar="K",
                   help="with --scen: the query to plan, 0-based (0 = the first row after "
                   "the 'version 1' line)")


def _apply_scen(args) -> None:
    """``--scen FILE --index K``: set ``args.start`` / ``args.goal`` to the world points
    (m; a MovingAI map has 1 m cells, cell (0, 0)'s centre at the origin) of row K, after
    flipping its y-down cells as :func:`~prfplan.world.maps.load_movingai_scen` does."""
    from prfplan.errors import InputError

    scen, index = getattr(args, "scen", None), getattr(args, "index", None)
    if scen is None:
        if index is not None:
            raise InputError(f"--index: expected together with --scen FILE.scen, found "
                             f"--index {index} alone")
        return
    if index is None:
        raise InputError("--index: expected the 0-based row K of --scen, found nothing")
    if args.start is not None or args.goal is not None:
        raise InputError("--scen: expected either --scen/--index or --start/--goal, found both")
    if Path(args.scenario).suffix.lower() != ".map":
        raise InputError(f"--scen: expected a MovingAI .map as the map, found {args.scenario}")
    from prfplan.world.maps import load_movingai_map, load_movingai_scen

    omap = load_movingai_map(args.scenario)
    rows = load_movingai_scen(scen, omap)  # a row of another size: one-line ConfigError
    if index >= len(rows):
        raise InputError(f"--index: expected 0 <= K < {len(rows)} (the rows of {scen}), "
                         f"found {index}")
    row = rows[index]
    if Path(row.map_name).name != Path(args.scenario).name:
        raise InputError(f"--scen: expected rows for {Path(args.scenario).name}, found "
                         f"{row.map_name} ({scen} line {row.line})")
    start, goal = (tuple(float(v) for v in omap.cell_xy([c])[0]) for c in (row.start, row.goal))
    args.start, args.goal = start, goal
    _note(f"{scen} row {index} (line {row.line}): start cell {list(row.start_movingai)} -> "
          f"{list(start)}, goal cell {list(row.goal_movingai)} -> {list(goal)} (MovingAI "
          f"x, y-down -> world x, y-up, m); .scen optimal length {row.optimal_length:g}")


# ---------------------------------------------------------------------- simulate on a map
def _simulate_map_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--start", type=point, default=None, metavar="X,Y",
                   help="start (m); overrides the scenario's, required for a map")
    p.add_argument("--goal", type=point, default=None, metavar="X,Y",
                   help="goal (m); overrides the scenario's, required for a map")
    p.add_argument("--radius", type=number_in(0.0, MAX_RADIUS, "m", low_open=False),
                   default=None, metavar="M",
                   help="robot radius + margin (m) for a map (default: a point robot)")


def _simulate_scenario(args):
    """The scenario to drive: the scenario file (``--start`` / ``--goal`` overriding its
    route), or for a map a scenario on that map (``map:``) with ``--start``, ``--goal``
    (snapped to their cell centres, m) and a robot of radius ``--radius`` (m, margin 0)."""
    from dataclasses import replace

    from prfplan.errors import InputError
    from prfplan.world.maps import is_map_path
    from prfplan.world.scenario import load_scenario, scenario_from_dict

    given = {"start": args.start, "goal": args.goal}
    if not is_map_path(args.scenario):
        scenario = load_scenario(args.scenario)
        if args.start is None and args.goal is None:
            return scenario
        if args.start is None or args.goal is None:
            raise InputError("--start/--goal: expected both or neither for a scenario, found "
                             f"start={args.start}, goal={args.goal}")
        return replace(scenario, start=args.start, goal=args.goal, mission=None)
    if args.start is None or args.goal is None:
        raise InputError(f"{args.scenario}: --start/--goal: expected both for a map (world "
                         f"x,y in metres), found start={args.start}, goal={args.goal}")
    from prfplan.grid.inflate import grid_from_occupancy_map
    from prfplan.world.maps import load_map

    grid = grid_from_occupancy_map(load_map(args.scenario))
    route = {flag: grid.snap(p, f"--{flag}") for flag, p in given.items()}
    for flag, p in given.items():
        if tuple(p) != route[flag]:
            _note(f"{flag} {list(p)} snapped to its cell centre {list(route[flag])} "
                  "(the simulator starts and ends on cell centres)")
    radius = 0.0 if args.radius is None else args.radius
    data = {"name": Path(args.scenario).stem, "map": str(Path(args.scenario).resolve()),
            "start": list(route["start"]), "goal": list(route["goal"]),
            "robot": {"radius": radius, "margin": 0.0}}
    return scenario_from_dict(data, base_dir=Path.cwd())


# ---------------------------------------------------------------------- demo
def _demo_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="demo-output", metavar="DIR",
                   help="directory for the figures (created if missing; default demo-output)")
    p.add_argument("--no-animations", action="store_true",
                   help="skip the GIF animations of the simulation cases (faster)")


def run_demo(args) -> int:
    from prfplan.demo import run_demo as demo

    demo(Path(args.out), log=_note, animations=not args.no_animations)
    return EXIT_OK


# ---------------------------------------------------------------------- bench
def _bench_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("suite", choices=["core", "suite", "batch"],
                   help="core: the package's speed and accuracy targets, measured now; "
                   "suite: prfplan vs A*, Theta*, RRT* on random grids and the shared maps "
                   "(needs the [bench] extra); batch: prfplan batch queries/s on 1 and 2 "
                   "workers (--maps, --scen-sample rows per .scen, --repeats)")
    p.add_argument("--json", metavar="OUT", default=None, help="core: write the figures as JSON")
    p.add_argument("--quick", action="store_true", help="fewer cases and repeats")
    p.add_argument("--out", default="bench-output", metavar="DIR",
                   help="suite: directory for results.json/.csv/.png (default bench-output)")
    p.add_argument("--sizes", default="100,300,1000,2000", metavar="LIST",
                   help="suite: random grid sizes (default 100,300,1000,2000)")
    p.add_argument("--densities", default="0.1,0.2,0.3", metavar="LIST",
                   help="suite: obstacle densities (default 0.1,0.2,0.3)")
    p.add_argument("--maps", default=None, metavar="DIR",
                   help="suite: map folder (default ../shared/maps if present)")
    p.add_argument("--scen-sample", type=positive_int, default=50, metavar="K",
                   help="suite: .scen rows per MovingAI map (default 50)")
    p.add_argument("--kinds", default=None, metavar="LIST",
                   help="suite: case kinds to run, from random,movingai,ros (default all)")
    p.add_argument("--planners", default=None, metavar="LIST",
                   help="suite: planners to run (default: every installed peer)")
    p.add_argument("--repeats", type=positive_int, default=5, metavar="R",
                   help="suite: repeats (median)")
    p.add_argument("--seed", type=int, default=0, help="suite: random-grid seed")
    p.add_argument("--any-sizes", default="100,300", metavar="LIST",
                   help="suite: sizes of the unconstrained random grids ('-any', no monotone "
                   "path guaranteed), at the highest density (default 100,300)")
    p.add_argument("--random-connectivity", type=int, choices=(4, 8), default=4,
                   help="suite: the grid peers search the random grids 4-connected (the "
                   "paper's lattice, default) or 8-connected (the speed targets)")
    p.add_argument("--robot-radius", type=number_in(0.0, 100.0, "cells", low_open=False),
                   default=0.0, metavar="R",
                   help="suite: a disc robot of R cells for the prfplan curve planners, "
                   "compared with the disc's exact optimum (R < 0.5) and re-checked at that "
                   "clearance; the point planners are skipped (default 0: a point robot)")


#: ``bench suite --sizes`` / ``--any-sizes``: a random grid is at most this many cells a side
MAX_BENCH_SIZE = 5000


def _number_list(text: str, name: str, kind):
    from prfplan.errors import InputError

    try:
        return tuple(kind(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise InputError(f"{name}: expected a comma-separated list of numbers, found {text!r}") \
            from None


def _suite_cases(args) -> list:
    """The suite's cases from ``--quick`` / ``--sizes`` / ``--densities`` / ``--seed`` /
    ``--maps`` / ``--scen-sample``, kept to the ``--kinds`` asked for."""
    from prfplan.bench.suite import default_cases, quick_cases
    from prfplan.errors import InputError

    if args.quick:
        cases = quick_cases(args.maps)
    else:
        sizes = _number_list(args.sizes, "--sizes", int)
        any_sizes = _number_list(args.any_sizes, "--any-sizes", int)
        densities = _number_list(args.densities, "--densities", float)
        for flag, values in (("--sizes", sizes), ("--any-sizes", any_sizes)):
            if not all(2 <= v <= MAX_BENCH_SIZE for v in values):
                raise InputError(f"{flag}: expected sizes in [2, {MAX_BENCH_SIZE}], found "
                                 f"{','.join(map(str, values))}")
        if not all(0.0 <= d < 1.0 for d in densities):
            raise InputError(f"--densities: expected densities in [0, 1), found "
                             f"{','.join(map(str, densities))}")
        cases = default_cases(sizes, densities, args.seed, args.maps, args.scen_sample,
                              any_sizes=any_sizes,
                              random_diagonal=args.random_connectivity == 8)
    if args.kinds is not None:
        kinds = {k.strip() for k in args.kinds.split(",") if k.strip()}
        if not kinds <= {"random", "movingai", "ros"}:
            raise InputError(f"--kinds: expected names from random,movingai,ros, found "
                             f"{args.kinds!r}")
        cases = [c for c in cases if c.kind in kinds]
    return cases


def run_bench(args) -> int:
    if args.suite == "batch":
        return run_bench_batch(args)
    if args.suite == "core":
        from prfplan.bench.core import run_core

        _check_output_paths(args, (("--json", "json"),))

        figures = run_core(quick=args.quick, log=_note)
        if args.json:
            _write_json(args.json, figures)
        return EXIT_OK
    from prfplan.bench.suite import run_suite

    cases = _suite_cases(args)
    planners = None if args.planners is None else [p for p in args.planners.split(",") if p]
    doc = run_suite(cases, repeats=args.repeats, out_dir=args.out, planners=planners,
                    quick=args.quick, maps_dir=args.maps, radius=args.robot_radius)
    from prfplan.bench.suite import format_summary

    missing = doc.get("meta", {}).get("missing", {})
    print(format_summary(doc.get("summary", []), doc.get("overall", []), hide=missing))
    for name, why in missing.items():
        _note(f"skipped peer {name}: {why}")
    _note(f"wrote {args.out}/results.json, results.csv, results.png "
          f"({len(doc.get('records', []))} records)")
    return EXIT_OK


COMMANDS = (
    Command("paths", "every path of an M x N grid in PRF order (index, moves, engine, vertices, "
            "feasible)", _lattice_arguments, run_paths),
    Command("vprf", "the V-PRF matrix and the sorted optimum-paths vector of an M x N grid",
            _lattice_arguments, run_vprf),
    Command("bezier-matrix", "the N-order Bezier matrix M_N (exact integers)", _bezier_arguments,
            run_bezier_matrix),
    Command("plan", "plan one scenario with BC-PRF", _plan_arguments, run_plan),
    Command("simulate", "drive the robot through a scenario (camera, dynamic obstacles, "
            "replanning)", _simulate_arguments, run_simulate),
    Command("demo", "regenerate the paper's figures into a directory", _demo_arguments, run_demo),
    Command("bench", "speed and quality benchmarks", _bench_arguments, run_bench),
    Command("serve", "the browser playground and its JSON API", serve.serve_arguments,
            serve.run_serve),
    Command("batch", "plan many queries (.scen / CSV) on Dask into a Parquet store",
            batch_arguments, run_batch_command),
)
