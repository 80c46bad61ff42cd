"""Tests of prfplan.plotting: artist *data* on Agg (never pixels), and atomic saving."""

from __future__ import annotations

import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.patches import Circle, PathPatch
from PIL import Image
from shapely.geometry import Point, Polygon, box

from prfplan.errors import InputError
from prfplan.plotting import (
    bernstein_figure,
    grid_figure,
    obprf_figure,
    occupancy_extent,
    plan_figure,
    save_figure,
    vprf_bar_figure,
    vprf_pages_figure,
)

# the 4x3 V-PRF pages of the paper (SPEC section 1)
V43 = [
    [[1, 3, 3, 3, 2], [3, 5, 5, 4], [3, 5, 4], [3, 4], [2]],
    [[2, 4, 4, 3], [4, 6, 5], [4, 5], [3]],
    [[2, 4, 3], [4, 5], [3]],
    [[2, 3], [3]],
    [[1]],
]


def nodes_of(moves: str, origin=(0.0, 0.0), cell: float = 1.0) -> np.ndarray:
    p = [(0, 0)]
    for mv in moves:
        x, y = p[-1]
        p.append((x, y + 1) if mv == "0" else (x + 1, y))
    return np.asarray(origin, float) + cell * np.asarray(p, float)


def by_gid(fig_or_ax, gid: str) -> list:
    return fig_or_ax.findobj(lambda a: a.get_gid() == gid)


def only(fig_or_ax, gid: str):
    found = by_gid(fig_or_ax, gid)
    assert len(found) == 1, f"expected one artist {gid!r}, found {len(found)}"
    return found[0]


# --------------------------------------------------------------------------- Fig. 1
@pytest.mark.parametrize("N", [3, 5])
def test_bernstein_lines_partition_unity(N):
    fig = bernstein_figure(N=N, samples=101)
    assert isinstance(fig, Figure)
    lines = by_gid(fig, "bernstein")
    assert len(lines) == N + 1
    t = lines[0].get_xdata()
    np.testing.assert_allclose(t, np.linspace(0, 1, 101))
    total = np.sum([ln.get_ydata() for ln in lines], axis=0)
    np.testing.assert_allclose(total, 1.0, atol=1e-12)
    # endpoints: B_0 = 1 at t=0, B_N = 1 at t=1
    assert lines[0].get_ydata()[0] == pytest.approx(1.0)
    assert lines[-1].get_ydata()[-1] == pytest.approx(1.0)


def test_bernstein_cubic_values_and_labels():
    fig = bernstein_figure()
    lines = by_gid(fig, "bernstein")
    t = np.asarray(lines[1].get_xdata())
    np.testing.assert_allclose(lines[1].get_ydata(), 3 * t * (1 - t) ** 2, atol=1e-14)
    labels = [ln.get_label() for ln in lines]
    assert labels[0] == r"$B_{0,3}(t) = (1-t)^{3}$"
    assert labels[1] == r"$B_{1,3}(t) = 3 t (1-t)^{2}$"
    assert labels[3] == r"$B_{3,3}(t) = t^{3}$"
    assert "Cubic" in fig.axes[0].get_title()


# ------------------------------------------------------------------------ Figs. 6-9
def test_grid_figure_path_faults_and_nodes():
    origin, cell, m, n = (2.0, -1.0), 0.5, 5, 3
    path = nodes_of("10110101"[:m + n], origin, cell)
    faults = np.array([[2.5, 0.0], [4.0, -0.5]])
    fig = grid_figure(m, n, cell, origin, path_nodes=path, faults=faults,
                      title="Fig. 8", label="engine [2 1 2]")
    ax = fig.axes[0]
    line = only(fig, "path")
    np.testing.assert_array_equal(line.get_xdata(), path[:, 0])
    np.testing.assert_array_equal(line.get_ydata(), path[:, 1])
    assert line.get_label() == "engine [2 1 2]"
    fl = only(fig, "faults")
    assert len(fl.get_xdata()) == 2
    np.testing.assert_array_equal(np.c_[fl.get_xdata(), fl.get_ydata()], faults)
    assert fl.get_marker() == "x"
    # one arrow per move
    assert len(only(fig, "path_arrows").get_offsets()) == m + n
    dots = only(fig, "grid_nodes")
    xs, ys = np.asarray(dots.get_xdata()), np.asarray(dots.get_ydata())
    assert len(xs) == (m + 1) * (n + 1)
    assert (xs.min(), xs.max(), ys.min(), ys.max()) == (2.0, 4.5, -1.0, 0.5)
    s, g = only(fig, "start"), only(fig, "goal")
    assert (s.get_xdata()[0], s.get_ydata()[0]) == tuple(path[0])
    assert (g.get_xdata()[0], g.get_ydata()[0]) == tuple(path[-1])
    assert ax.get_title() == "Fig. 8"
    assert "x-axis segments" in ax.get_xlabel() and "y-axis segments" in ax.get_ylabel()
    assert ax.get_aspect() == 1.0
    texts = {t.get_text() for t in ax.texts}
    assert {"S", "G"} <= texts


def test_grid_figure_free_grid_defaults():
    fig = grid_figure(4, 3)
    assert not by_gid(fig, "path") and not by_gid(fig, "faults")
    g = only(fig, "goal")
    assert (g.get_xdata()[0], g.get_ydata()[0]) == (4.0, 3.0)
    assert fig.axes[0].get_title() == "[4x3] grid map"


@pytest.mark.parametrize("bad", [np.zeros((3, 3)), np.zeros(4), [[0, np.nan]]])
def test_grid_figure_rejects_bad_points(bad):
    with pytest.raises(InputError):
        grid_figure(4, 3, path_nodes=bad)


def test_grid_figure_rejects_bad_grid():
    with pytest.raises(InputError):
        grid_figure(-1, 3)
    with pytest.raises(InputError):
        grid_figure(4, 3, cell=0.0)


# ------------------------------------------------------------------------ Fig. 11
def test_obprf_figure_one_line_per_feasible_path():
    circle = SimpleNamespace(center=(1.1, 2.0), radius=0.3)
    rect = SimpleNamespace(geometry=box(2.7, 0.8, 3.2, 1.2))
    paths = [nodes_of(mv) for mv in ("0001111", "1111000", "0100111", "1001101")]
    faults = [(1, 2), (3, 1)]
    blocked = [((1.0, 1.0), (2.0, 1.0)), ((2.0, 2.0), (2.0, 3.0))]
    fig = obprf_figure(4, 3, 1.0, (0, 0), [circle, rect], inflated=0.2,
                       feasible_paths=paths, faults=faults, blocked_edges=blocked)
    ax_a, ax_b = fig.axes
    lines = by_gid(ax_b, "feasible_path")
    assert len(lines) == len(paths)
    for ln, p in zip(lines, paths, strict=True):
        np.testing.assert_array_equal(np.c_[ln.get_xdata(), ln.get_ydata()], p)
        assert ln.get_alpha() < 1.0
    assert len({tuple(np.round(ln.get_color(), 6)) if not isinstance(ln.get_color(), str)
                else ln.get_color() for ln in lines}) == len(paths)
    assert not by_gid(ax_a, "feasible_path")
    # the circle is a true Circle patch, grown by the clearance for the outline
    circles = [p for p in by_gid(ax_a, "obstacle") if isinstance(p, Circle)]
    assert len(circles) == 1
    assert circles[0].center == (1.1, 2.0) and circles[0].radius == 0.3
    grown = [p for p in by_gid(ax_a, "inflated") if isinstance(p, Circle)]
    assert len(grown) == 1 and grown[0].radius == pytest.approx(0.5)
    assert grown[0].get_linestyle() != "-"
    assert len([p for p in by_gid(ax_a, "obstacle") if isinstance(p, PathPatch)]) == 1
    assert len(only(ax_a, "faults").get_xdata()) == 2
    assert len(only(ax_a, "blocked_edges").get_segments()) == 2
    assert ax_a.get_title().startswith("(a)") and ax_b.get_title().startswith("(b)")


def test_obstacle_geometry_kinds():
    ring = Polygon([(0, 0), (3, 0), (3, 3), (0, 3)], [[(1, 1), (2, 1), (2, 2), (1, 2)]])
    multi = Point(4, 1).buffer(0.3).union(Point(4, 2.5).buffer(0.3))
    fig = obprf_figure(5, 3, obstacles=[ring, multi], inflated=[ring.buffer(0.1)],
                       feasible_paths=[])
    ax_a = fig.axes[0]
    patches = by_gid(ax_a, "obstacle")
    assert len(patches) == 3  # polygon with hole + two parts of the multipolygon
    hole = patches[0].get_path()
    assert (hole.codes == hole.MOVETO).sum() == 2  # exterior + one interior ring
    # nonzero fill leaves the hole empty: exterior counter-clockwise, hole clockwise
    ext, inner = hole.vertices[:4], hole.vertices[5:9]

    def signed_area(xy):
        x, y = xy[:, 0], xy[:, 1]
        return 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)

    assert signed_area(ext) > 0 > signed_area(inner)
    assert len(by_gid(ax_a, "inflated")) == 1
    with pytest.raises(InputError):
        obprf_figure(4, 3, obstacles=[object()])


# ------------------------------------------------------------------------ Fig. 13
def test_vprf_bar_heights_and_marks():
    vertices = np.array([1, 3, 3, 2, 2, 4, 3, 2, 3, 1])  # Table II, 3x2
    feasible = np.array([1, 1, 0, 1, 0, 0, 1, 1, 1, 1], bool)
    fig = vprf_bar_figure(vertices, feasible)
    bars = by_gid(fig, "vprf_bar") + by_gid(fig, "best_bar")
    bars.sort(key=lambda b: b.get_x())
    assert [b.get_height() for b in bars] == vertices.tolist()
    centres = [b.get_x() + b.get_width() / 2 for b in bars]
    np.testing.assert_allclose(centres, np.arange(1, 11))  # 1-based PRF index
    assert [bool(b.get_hatch()) for b in bars] == (~feasible).tolist()
    xm = only(fig, "infeasible_marks")
    np.testing.assert_array_equal(xm.get_xdata(), np.flatnonzero(~feasible) + 1)
    # default best: most vertices among feasible, ties by lowest index -> #2 (3 vertices)
    best = only(fig, "best_bar")
    assert best.get_x() + best.get_width() / 2 == pytest.approx(2)


def test_vprf_bar_explicit_best_and_errors():
    fig = vprf_bar_figure([1, 3, 3, 1], [True] * 4, best_index=3)
    best = only(fig, "best_bar")
    assert best.get_x() + best.get_width() / 2 == pytest.approx(3)
    with pytest.raises(InputError):
        vprf_bar_figure([1, 2], [True], best_index=1)
    with pytest.raises(InputError):
        vprf_bar_figure([1, 2], [True, True], best_index=3)


def test_vprf_pages_tables():
    pages = [[[None if (r, c) == (0, 1) else x for c, x in enumerate(row)]
              for r, row in enumerate(pg)] for pg in V43]
    fig = vprf_pages_figure(pages)
    assert [ax.get_title() for ax in fig.axes] == [f"V(:,:,{k})" for k in range(1, 6)]
    for ax, page in zip(fig.axes, pages, strict=True):
        texts = [t.get_text() for t in by_gid(ax, "vprf_cell")]
        expected = ["X" if x is None else str(x) for row in page for x in row]
        assert texts == expected
    all_texts = [t.get_text() for t in by_gid(fig, "vprf_cell")]
    assert len(all_texts) == 35 and all_texts.count("X") == 4


def test_vprf_pages_rejects_bad_entries():
    with pytest.raises(InputError):
        vprf_pages_figure([[[1, "a"]]])
    with pytest.raises(InputError):
        vprf_pages_figure([])


# ------------------------------------------------------------------------ Fig. 14
def test_plan_figure_curve_polygon_and_splits():
    nodes = nodes_of("1010101")
    t = np.linspace(0, 1, 50)[:, None]
    p1 = (1 - t) * nodes[0] + t * np.array([1.5, 1.0])
    p2 = (1 - t) * np.array([1.5, 1.0]) + t * nodes[-1]
    curve = np.concatenate([p1, p2[1:]])
    metrics = {"status": "ok", "length_m": 5.61234, "plan_seconds": 1.2e-4}
    fig = plan_figure(4, 3, 1.0, (0, 0), [SimpleNamespace(center=(1.1, 2), radius=0.3)],
                      inflated=0.2, nodes=nodes, curve=curve, pieces=[p1, p2],
                      title="Fig. 14", metrics=metrics)
    ax = fig.axes[0]
    cl = only(fig, "curve")
    np.testing.assert_array_equal(np.c_[cl.get_xdata(), cl.get_ydata()], curve)
    assert cl.get_linewidth() >= 2.5
    cp = only(fig, "control_polygon")
    np.testing.assert_array_equal(np.c_[cp.get_xdata(), cp.get_ydata()], nodes)
    assert cp.get_linestyle() == "--" and cp.get_marker() == "o"
    sp = only(fig, "split_points")
    np.testing.assert_array_equal(np.c_[sp.get_xdata(), sp.get_ydata()], [[1.5, 1.0]])
    assert ax.get_aspect() == 1.0 and ax.get_title() == "Fig. 14"
    box_text = only(fig, "metrics").get_text()
    assert "status: ok" in box_text and "length_m: 5.612" in box_text
    assert any(isinstance(p, Circle) for p in by_gid(ax, "obstacle"))


def test_plan_figure_occupancy_extent_non_square_origin():
    m, n, cell, origin = 5, 3, 0.5, (2.0, -1.0)
    occ = np.zeros((n + 1, m + 1), bool)
    occ[1, 4] = True  # node (i=4, j=1) at (4.0, -0.5)
    fig = plan_figure(m, n, cell, origin, occupied=occ)
    im = only(fig, "occupancy")
    assert im.origin == "lower"
    left, right, bottom, top = im.get_extent()
    assert (left, right, bottom, top) == (1.75, 4.75, -1.25, 0.75)
    assert occupancy_extent(occ.shape, cell, origin) == (1.75, 4.75, -1.25, 0.75)
    np.testing.assert_array_equal(np.asarray(im.get_array()), occ.astype(np.uint8))
    # the blocked cell's square is centred on its node
    j, i = np.argwhere(np.asarray(im.get_array()))[0]
    cx = left + (i + 0.5) * (right - left) / occ.shape[1]
    cy = bottom + (j + 0.5) * (top - bottom) / occ.shape[0]
    assert (cx, cy) == (origin[0] + i * cell, origin[1] + j * cell) == (4.0, -0.5)
    assert not by_gid(fig, "curve") and not by_gid(fig, "metrics")


def test_plan_figure_large_map_is_fast_and_light():
    m, n = 400, 250
    occ = np.zeros((n + 1, m + 1), bool)
    occ[100:150, 100:120] = True
    nodes = np.array([(i, min(n, i * n // m)) for i in range(m + 1)], float)
    fig = plan_figure(m, n, 0.05, (0, 0), occupied=occ, nodes=nodes, curve=nodes)
    assert by_gid(fig, "control_polygon")[0].get_marker() in (None, "None", "none", "")
    assert not by_gid(fig, "grid_nodes")
    fig.canvas.draw()


# ------------------------------------------------------------------------ saving
def test_save_figure_png_atomic(tmp_path):
    fig = bernstein_figure()
    out = save_figure(fig, tmp_path / "fig1.png", dpi=50)
    assert out == tmp_path / "fig1.png"
    with Image.open(out) as img:
        assert img.format == "PNG"
        w, h = fig.get_size_inches() * 50
        assert img.size == (round(w), round(h))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig1.png"]
    assert os.stat(out).st_mode & 0o044  # not left at mkstemp's 0600


def test_save_figure_missing_directory_leaves_nothing(tmp_path):
    target = tmp_path / "missing" / "fig.png"
    with pytest.raises(FileNotFoundError):
        save_figure(bernstein_figure(), target)
    assert not target.exists() and list(tmp_path.iterdir()) == []


def test_save_figure_failure_keeps_old_file(tmp_path):
    target = tmp_path / "fig.png"
    target.write_bytes(b"old")
    with pytest.raises(ValueError):
        save_figure(bernstein_figure(), target, format="no-such-format")
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig.png"]
    with pytest.raises(InputError):
        save_figure("not a figure", target)


# ------------------------------------------------------------------------ hygiene
def test_no_pyplot_and_threads():
    code = ("import sys, prfplan.plotting as p; f = p.grid_figure(3, 2); "
            "f.canvas.draw(); assert 'matplotlib.pyplot' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)
    with ThreadPoolExecutor(4) as pool:
        figs = list(pool.map(lambda k: grid_figure(3 + k, 2, path_nodes=nodes_of("1" * (3 + k)
                                                                            + "00")),
                             range(4)))
    for f in figs:
        f.canvas.draw()


@pytest.mark.parametrize("curve, label, joints", [
    ("bezier", "Bezier curve", "split points"),
    ("smooth", "smooth curve (G2 blends)", "piece joins"),
])
def test_plan_view_names_the_curve_type(curve, label, joints):
    import prfplan
    from prfplan.plotting import plan_view

    occ = np.zeros((8, 12), bool)
    occ[2:6, 4:7] = True
    grid = prfplan.Grid.from_occupancy(occ)
    result = prfplan.plan(grid, (0.0, 0.0), (11.0, 7.0), curve=curve)
    assert result.status == "ok" and result.metrics["curve"] == curve
    ax = plan_view(result, grid).axes[0]
    (line,) = [ln for ln in ax.get_lines() if ln.get_gid() == "curve"]
    assert line.get_label() == label
    assert np.allclose(line.get_xydata(), result.curve)
    split = [ln for ln in ax.get_lines() if ln.get_gid() == "split_points"]
    if len(result.pieces) > 1:
        assert split[0].get_label() == f"{joints} ({len(result.pieces) - 1})"
    assert ax.get_title().endswith(": ok")
