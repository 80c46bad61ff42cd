"""Issue 9 plot fixes, on artist data: S/G at the requested points of a failed map plan,
units in the plan metrics box, a speed colour range that starts at 0, V-PRF page titles
inside the figure."""

from __future__ import annotations

import numpy as np

import prfplan
from prfplan.grid.lattice import Grid
from prfplan.plotting import plan_view, simulation_figure, vprf_pages_figure
from prfplan.plotting.figures import PLAN_METRIC_UNITS

from .test_sim import make_result


def by_gid(fig, gid: str) -> list:
    return fig.findobj(lambda a: a.get_gid() == gid)


def marker_xy(fig, gid: str) -> tuple[float, float]:
    (line,) = by_gid(fig, gid)
    return float(line.get_xdata()[0]), float(line.get_ydata()[0])


def walled_grid() -> Grid:
    occ = np.zeros((21, 31), bool)  # cells [y, x], 0.1 m, origin (-1, -0.5)
    occ[:, 15] = True  # a wall from bottom to top: no route from left to right
    return Grid.from_occupancy(occ, cell=0.1, origin=(-1.0, -0.5))


def test_failed_map_plan_draws_s_and_g_at_the_requested_points():
    grid = walled_grid()
    start, goal = (-0.8, 0.3), (1.6, 1.2)
    result = prfplan.plan(grid, start=start, goal=goal)
    assert result.status == "no_path" and len(result.curve) == 0
    fig = plan_view(result, grid, start=start, goal=goal)
    assert marker_xy(fig, "start") == start and marker_xy(fig, "goal") == goal
    # without them, never at the grid corners: at a node the plan reports, or not at all
    fig = plan_view(result, grid)
    corners = {(-1.0, -0.5), (2.0, 1.5)}
    for gid in ("start", "goal"):
        assert all(marker_xy(fig, gid) not in corners for _ in by_gid(fig, gid))
    if result.metrics.get("start_node") is None:
        assert not by_gid(fig, "start") and not by_gid(fig, "goal")


def test_cli_failed_plan_plot_uses_the_given_points(tmp_path, monkeypatch):
    from prfplan.cli import commands

    seen = {}

    def capture(fig, path):
        seen["start"], seen["goal"] = marker_xy(fig, "start"), marker_xy(fig, "goal")

    monkeypatch.setattr(commands, "_save_figure", capture)
    lab = commands.Path(__file__).resolve().parents[2] / "examples" / "maps" / "small_lab.yaml"
    from prfplan.cli.main import main

    code = main(["plan", str(lab), "--start", "1.075,0.025", "--goal", "3.325,1.675",
                 "--radius", "0.2", "--plot", str(tmp_path / "p.png")])
    assert code == 1  # the start is inside the inner wall
    assert seen == {"start": (1.075, 0.025), "goal": (3.325, 1.675)}


def test_plan_metrics_box_has_units():
    occ = np.zeros((11, 21), bool)
    grid = Grid.from_occupancy(occ, cell=0.1)
    result = prfplan.plan(grid, start=(0.0, 0.0), goal=(2.0, 1.0))
    assert result.ok
    (box,) = by_gid(plan_view(result, grid), "metrics")
    lines = dict(line.split(": ", 1) for line in box.get_text().splitlines())
    assert lines["curve_length"].endswith(" m")
    assert lines["max_curvature"].endswith(" 1/m")
    assert lines["min_clearance"].endswith(" m")
    assert lines["plan_seconds"].endswith(" s")
    assert not lines["vertices"].endswith((" m", " s"))  # a count has no unit
    assert float(lines["curve_length"][:-2]) == round(result.metrics["curve_length"], 3)
    assert PLAN_METRIC_UNITS["max_curvature"] == "1/m"


def test_speed_colour_bar_starts_at_zero_even_when_backing_up():
    result = make_result()
    v = result.trajectory["v"].copy()
    v[5:15] = -0.4  # the controller backs up for a moment
    result.trajectory["v"] = v
    fig = simulation_figure(result)
    (cax,) = by_gid(fig, "speed_colorbar")
    lo, hi = cax.get_ylim()
    assert lo == 0.0 and hi >= float(np.abs(v).max()) - 1e-12
    (trace,) = by_gid(fig, "trace_speed")
    assert trace.norm.vmin == 0.0 and np.all(np.asarray(trace.get_array()) >= 0)


def test_vprf_page_titles_inside_the_figure():
    pages = [[[1, 3, 3, 3, 2], [3, 5, 5, 4], [3, 5, 4], [3, 4], [2]],
             [[2, 4, 4, 3], [4, 6, 5], [4, 5], [3]], [[2, 4, 3], [4, 5], [3]],
             [[2, 3], [3]], [[1]]]
    for per_row in (5, 2):
        fig = vprf_pages_figure(pages, title="Fig. 13(a)", max_per_row=per_row)
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        frame = fig.bbox
        titles = [ax.title for ax in fig.axes]
        assert [t.get_text() for t in titles] == [f"V(:,:,{k})" for k in range(1, 6)]
        for t in [*titles, fig._suptitle]:
            box = t.get_window_extent(renderer)
            assert frame.x0 <= box.x0 and box.x1 <= frame.x1, (t.get_text(), box, frame)
            assert frame.y0 <= box.y0 and box.y1 <= frame.y1, (t.get_text(), box, frame)
