"""Tests of prfplan.plotting.sim: summary-figure artist data, GIF / MP4 animations.

The results are small synthetic stand-ins for ``SimResult`` (docs/SIMULATION.md): only the
duck-typed fields are used.
"""

from __future__ import annotations

import os
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

from prfplan.errors import InputError
from prfplan.plotting import (
    ANIMATION_WRITERS,
    MAX_FRAMES,
    animation_frame_times,
    save_figure,
    simulation_figure,
    write_animation,
)
from prfplan.plotting import animation as panim
from prfplan.world import Camera, Circle, GridSpec, Rectangle, Robot, Scenario


def by_gid(fig, gid: str) -> list:
    return fig.findobj(lambda a: a.get_gid() == gid)


def make_result(duration: float = 2.0, dt: float = 0.02, occupancy=None, scenario=None):
    t = np.arange(0.0, duration + 1e-9, dt)
    s = t / duration
    x = 4.0 * s
    y = 3.0 * s ** 2
    theta = np.arctan2(6.0 * s, 4.0)
    v = np.hypot(4.0, 6.0 * s) / duration
    traj = dict(t=t, x=x, y=y, theta=theta, v=v, omega=np.gradient(theta, t),
                wl=v, wr=v)
    if scenario is None:
        scenario = Scenario(
            name="synthetic", grid=GridSpec((0.0, 0.0), (4.0, 3.0), 1.0), start=(0.0, 0.0),
            goal=(4.0, 3.0),
            robot=Robot(radius=0.15, margin=0.05, camera=Camera(fov_deg=60, range=2.0)),
            obstacles=(
                Circle((1.0, 2.2), 0.3),
                Rectangle((2.5, 0.2), (3.2, 0.8)),
                Circle((3.0, 1.9), 0.2, hidden=True),                   # seen at 1.0 s
                Rectangle((0.5, 1.0), (1.2, 1.5), appear_at=0.5, vanish_at=1.5),
                Circle((3.6, 0.5), 0.2, hidden=True),                   # never seen
            ),
            occupancy=occupancy)
    curve0 = np.column_stack([x, y])
    k = len(t) // 2
    curve1 = np.column_stack([x[k:], y[k:] - 0.1])
    i = 2 * len(t) // 3
    curve2 = np.column_stack([x[i:], y[i:] + 0.05])
    ev = lambda t, kind, **d: SimpleNamespace(t=t, kind=kind, data=d)  # noqa: E731
    events = (ev(0.5, "appeared", obstacle=3), ev(1.0, "detected", obstacle=2),
              ev(float(t[k]), "replan"), ev(float(t[i]), "replan"),
              ev(1.5, "vanished", obstacle=3), ev(duration, "reached"))
    return SimpleNamespace(
        status="reached", trajectory=traj, events=events,
        plans=((0.0, curve0), (float(t[k]), curve1), (float(t[i]), curve2)),
        detections=((1.0, 2, 2.85, 1.8), (1.2, 3, 1.2, 1.3)),
        metrics=dict(time=duration, distance=5.3, replans=2, min_clearance=0.12,
                     cross_track_mean=0.002, cross_track_max=0.0042, collisions=0),
        scenario=scenario)


# ------------------------------------------------------------------------- summary
def test_first_plan_is_never_labelled_a_replan():
    """A replan at t = 0 (something seen at once) follows the first plan at the same
    instant: the first curve is still the plan, the second the replan."""
    res = make_result()
    events = (SimpleNamespace(t=0.0, kind="replan", data={}),) + tuple(res.events)
    res.plans = ((0.0, res.plans[0][1]), (0.0, res.plans[1][1]))
    res.events = events
    labels = [p.get_label() for p in by_gid(simulation_figure(res), "plan_curve")]
    assert labels == ["plan at 0 s", "replan at 0 s"]


def test_summary_figure_artist_data(tmp_path):
    res = make_result()
    fig = simulation_figure(res)
    assert isinstance(fig, Figure)
    (trace,) = by_gid(fig, "trace")
    np.testing.assert_array_equal(trace.get_xdata(), res.trajectory["x"])
    np.testing.assert_array_equal(trace.get_ydata(), res.trajectory["y"])
    (speed,) = by_gid(fig, "trace_speed")
    segs = speed.get_segments()
    assert len(segs) == len(res.trajectory["x"]) - 1
    np.testing.assert_allclose([s[0][0] for s in segs], res.trajectory["x"][:-1])
    assert speed.get_array().max() == pytest.approx(res.trajectory["v"].max(), rel=0.02)
    plans = by_gid(fig, "plan_curve")
    assert len(plans) == len(res.plans)
    assert plans[0].get_linestyle() == "-"
    assert all(p.get_linestyle() != "-" for p in plans[1:])
    assert [p.get_label() for p in plans] == ["plan at 0 s", "replan at 1 s",
                                              "replan at 1.34 s"]
    for p, (_, c) in zip(plans, res.plans, strict=True):
        np.testing.assert_array_equal(p.get_xdata(), c[:, 0])
    (det,) = by_gid(fig, "detections")
    assert len(det.get_xdata()) == len(res.detections)
    np.testing.assert_array_equal(det.get_xdata(), [d[2] for d in res.detections])
    (rep,) = by_gid(fig, "replans")
    assert len(rep.get_xdata()) == 2
    assert len(by_gid(fig, "obstacle_hidden")) == 2        # seen one and never-seen one
    assert len(by_gid(fig, "obstacle_timed")) == 1
    (robot,) = by_gid(fig, "robot")
    assert robot.center == pytest.approx((4.0, 3.0))
    (box,) = by_gid(fig, "metrics")
    text = box.get_text()
    for word in ("reached", "replans", "2", "min clearance", "0.12 m", "cross-track max",
                 "0.0042 m", "5.3 m"):
        assert word in text
    out = save_figure(fig, tmp_path / "sim.png")
    with Image.open(out) as im:
        assert im.size[0] > 800


def test_summary_duck_typed_scenario_with_occupancy_and_no_trajectory():
    occ = SimpleNamespace(blocked=np.eye(5, dtype=bool), origin=(0.0, 0.0), resolution=0.5)
    sc = SimpleNamespace(name=None, grid=None, obstacles=(), robot=None, occupancy=occ,
                         route=((0.0, 0.0), (2.0, 2.0)))
    res = SimpleNamespace(status="no_path", trajectory=dict(t=[], x=[], y=[], theta=[], v=[]),
                          events=(), plans=(), detections=(), metrics={}, scenario=sc)
    fig = simulation_figure(res, title="nothing to drive")
    assert len(by_gid(fig, "occupancy")) == 1
    assert not by_gid(fig, "plan_curve") and not by_gid(fig, "trace_speed")
    assert "no_path" in by_gid(fig, "metrics")[0].get_text()
    fig.canvas.draw()


def test_gif_of_an_empty_trajectory_is_one_frame(tmp_path):
    sc = SimpleNamespace(name="empty", grid=GridSpec((0.0, 0.0), (2.0, 2.0), 1.0),
                         obstacles=(Circle((1.0, 1.0), 0.3),), robot=Robot(), occupancy=None,
                         route=((0.0, 0.0), (2.0, 2.0)))
    res = SimpleNamespace(status="no_path", trajectory=dict(t=[], x=[], y=[], theta=[], v=[]),
                          events=(), plans=(), detections=(), metrics={}, scenario=sc)
    out = write_animation(res, tmp_path / "empty.gif", progress=False)
    with Image.open(out) as im:
        assert im.n_frames == 1
        assert np.asarray(im.convert("RGB")).std() > 10


def test_rich_progress_bar_on_a_terminal(monkeypatch, tmp_path):
    import io

    class Tty(io.StringIO):
        def isatty(self):
            return True

    fake = Tty()
    monkeypatch.setattr("sys.stderr", fake)
    write_animation(make_result(duration=0.5), tmp_path / "bar.gif", fps=10, dpi=40)
    assert (tmp_path / "bar.gif").exists()


def test_collision_markers():
    res = make_result()
    res.status = "collision"
    res.events = res.events + (SimpleNamespace(t=1.0, kind="collision",
                                               data={"obstacle": 1, "x": 2.0, "y": 0.7}),
                               SimpleNamespace(t=2.0, kind="collision", data={}))
    (cm,) = by_gid(simulation_figure(res), "collisions")
    np.testing.assert_allclose(cm.get_xdata(), [2.0, 4.0])
    np.testing.assert_allclose(cm.get_ydata(), [0.7, 3.0])
    scene = panim.AnimationScene(res, dpi=40, title=None)
    scene.render(0.5)
    assert len(scene.col_marks.get_xdata()) == 0
    scene.render(1.5)
    np.testing.assert_allclose(scene.col_marks.get_xdata(), [2.0])


def test_summary_rejects_ragged_trajectory():
    res = make_result()
    res.trajectory["x"] = res.trajectory["x"][:-1]
    with pytest.raises(InputError, match="equal-length"):
        simulation_figure(res)


# ------------------------------------------------------------------------- frames
def test_frame_times():
    t = animation_frame_times(2.0, fps=10)
    assert len(t) == 21 and t[0] == 0 and t[-1] == pytest.approx(2.0)
    t = animation_frame_times(2.05, fps=10)
    assert len(t) == 22 and t[-1] == pytest.approx(2.05)
    assert len(animation_frame_times(2.0, fps=10, speedup=2.0)) == 11
    capped = animation_frame_times(1000.0, fps=20)
    assert len(capped) == MAX_FRAMES and capped[-1] == pytest.approx(1000.0)
    assert len(animation_frame_times(0.0)) == 1
    with pytest.raises(InputError, match="fps"):
        animation_frame_times(1.0, fps=0)
    with pytest.raises(InputError, match="max_frames"):
        animation_frame_times(1.0, max_frames=0)


def test_scene_obstacle_states():
    scene = panim.AnimationScene(make_result(), dpi=60, title=None)
    arts = scene.obstacle_artists
    scene.render(0.0)
    assert not arts[3][0].get_visible()                     # appears at 0.5 s
    assert arts[2][0].get_hatch() == "///"                  # hidden, not yet seen
    assert arts[0][0].get_hatch() is None                   # known from the start
    scene.render(0.6)
    assert arts[3][0].get_edgecolor()[:3] == pytest.approx((0.902, 0.494, 0.133), abs=0.01)
    scene.render(1.1)
    assert arts[3][0].get_visible() and arts[3][0].get_hatch() == "///"  # not yet seen
    assert arts[3][0].get_edgecolor()[:3] != pytest.approx((0.902, 0.494, 0.133), abs=0.01)
    assert arts[2][0].get_hatch() is None                   # detected at 1.0 s
    scene.render(1.3)
    assert arts[3][0].get_hatch() is None                   # detected at 1.2 s
    scene.render(1.6)
    assert arts[3][0].get_visible() and arts[3][0].get_facecolor()[3] == 0  # ghost outline
    assert arts[3][0].get_linestyle() == "--"
    scene.render(2.0)
    assert arts[3][0].get_visible()                         # ghost for 0.6 s after 1.5 s
    scene.render(2.2)
    assert not arts[3][0].get_visible()
    assert arts[4][0].get_visible() and arts[4][0].get_hatch() == "///"  # never seen
    assert scene.body.center == pytest.approx((4.0, 3.0))
    np.testing.assert_allclose(scene.cone.center, (4.0, 3.0))


# ------------------------------------------------------------------------- GIF
def test_gif_frames_size_and_content(tmp_path):
    res = make_result(duration=2.0)
    calls = []
    out = write_animation(res, tmp_path / "run.gif", fps=10,
                          progress=lambda d, n: calls.append((d, n)))
    assert out == tmp_path / "run.gif"
    assert calls[-1] == (21, 21) and len(calls) == 21
    assert sorted(os.listdir(tmp_path)) == ["run.gif"]       # no temporary left over
    with Image.open(out) as im:
        assert im.format == "GIF"
        assert im.n_frames == 21
        w, h = im.size
        assert w % 16 == 0 and h % 16 == 0 and 560 <= w <= 720
        assert im.info["duration"] == 100
        im.seek(10)
        mid = np.asarray(im.convert("RGB"))
        im.seek(20)
        last = np.asarray(im.convert("RGB"))
    assert mid.shape == (h, w, 3)
    assert mid.std() > 20                                   # not blank
    assert (mid.min(axis=2) > 245).mean() > 0.3             # mostly white background
    trace = np.array([0xE4, 0x57, 0x2E])                    # the driven trace colour
    assert (np.abs(mid.astype(int) - trace).sum(axis=2) < 40).sum() > 100
    assert np.any(mid != last)                              # the robot moved


def test_gif_speedup_and_cap(tmp_path):
    res = make_result(duration=2.0)
    out = write_animation(res, tmp_path / "fast.gif", fps=10, speedup=4.0, dpi=50,
                          progress=False)
    with Image.open(out) as im:
        assert im.n_frames == 6
        assert im.size[0] % 16 == 0 and im.size[0] < 400
    out = write_animation(res, tmp_path / "cap.gif", fps=10, dpi=40, progress=False,
                          max_frames=4)
    with Image.open(out) as im:
        assert im.n_frames == 4


# ------------------------------------------------------------------------- MP4
def _ffmpeg():
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    try:
        imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError as exc:  # pragma: no cover - depends on the machine
        pytest.skip(f"no ffmpeg binary: {exc}")
    return imageio_ffmpeg


def test_mp4_frames_and_size(tmp_path):
    imageio_ffmpeg = _ffmpeg()
    res = make_result(duration=2.0)
    out = write_animation(res, tmp_path / "run.mp4", fps=10, progress=False)
    assert sorted(os.listdir(tmp_path)) == ["run.mp4"]
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    w, h = meta["size"]
    frames = [np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in reader]
    assert len(frames) == 21
    assert w % 16 == 0 and h % 16 == 0 and 560 <= w <= 720
    assert meta["fps"] == pytest.approx(10)
    assert frames[10].std() > 20 and np.any(frames[10] != frames[20])
    # the same frame size as the GIF writer
    gif = write_animation(res, tmp_path / "run.gif", fps=10, progress=False, max_frames=2)
    with Image.open(gif) as im:
        assert im.size == (w, h)


# ------------------------------------------------------------------------- failures
def test_missing_directory_leaves_no_file(tmp_path):
    for name in ("run.gif", "run.mp4"):
        target = tmp_path / "nope" / name
        with pytest.raises(InputError, match="existing directory"):
            write_animation(make_result(duration=0.5), target, fps=10, progress=False)
    assert not target.exists() and not (tmp_path / "nope").exists()


def test_failed_write_keeps_old_file_and_no_temp(tmp_path, monkeypatch):
    target = tmp_path / "run.gif"
    target.write_bytes(b"old")
    calls = []

    def boom(done, total):
        calls.append(done)
        if done == 3:
            raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        write_animation(make_result(duration=1.0), target, fps=10, dpi=40, progress=boom)
    assert target.read_bytes() == b"old"
    assert sorted(os.listdir(tmp_path)) == ["run.gif"]


def test_failed_mp4_write_leaves_nothing(tmp_path):
    _ffmpeg()

    def boom(done, total):
        if done == 3:
            raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        write_animation(make_result(duration=1.0), tmp_path / "run.mp4", fps=10, dpi=40,
                        progress=boom)
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("name", ["run.avi", "run", "run.GIFF"])
def test_unknown_suffix(tmp_path, name):
    target = tmp_path / name
    with pytest.raises(InputError) as err:
        write_animation(make_result(duration=0.5), target)
    msg = str(err.value)
    assert str(target) in msg and ".gif" in msg and ".mp4" in msg
    assert not target.exists()


def test_bad_arguments(tmp_path):
    res = make_result(duration=0.5)
    with pytest.raises(InputError, match="fps"):
        write_animation(res, tmp_path / "a.gif", fps=-1)
    with pytest.raises(InputError, match="dpi"):
        write_animation(res, tmp_path / "a.gif", dpi=0)
    with pytest.raises(InputError, match="progress"):
        write_animation(res, tmp_path / "a.gif", progress="yes")
    assert os.listdir(tmp_path) == []


def test_registry():
    assert set(ANIMATION_WRITERS) == {".gif", ".mp4"}


# ------------------------------------------------------------------------- issue 10
def _moving_result():
    from prfplan.sim import simulate
    from prfplan.world import Motion

    grid = GridSpec((0.0, 0.0), (4.0, 2.0), 0.5)
    walker = Circle((3.0, -1.0), 0.2, motion=Motion(velocity=(0.0, 0.25)))
    return simulate(Scenario("walker", grid, (0.0, 1.0), (4.0, 1.0), Robot(), (walker,)))


def test_scene_moves_a_moving_obstacle_to_where_it_is():
    result = _moving_result()
    scene = panim.AnimationScene(result, dpi=60, title=None)
    patch = scene.obstacle_artists[0][0]
    for t in (0.0, 4.0):
        scene.render(t)
        # the patch's centre in data coordinates is the true centre at t
        to_data = scene.ax.transData.inverted()
        outline = to_data.transform(patch.get_transform().transform(
            patch.get_path().vertices))
        lo, hi = outline.min(axis=0), outline.max(axis=0)
        assert (lo + hi) / 2 == pytest.approx((3.0, -1.0 + 0.25 * t), abs=1e-6)


def test_summary_draws_a_moving_obstacle_course_and_a_fleet_of_robots(tmp_path):
    from prfplan.demo import example_path
    from prfplan.sim import simulate

    fig = simulation_figure(_moving_result())
    (course,) = by_gid(fig, "obstacle_course")
    ys = course.get_ydata()
    assert ys[0] == pytest.approx(-1.0) and ys[-1] > 0.0
    fleet = simulate(example_path("dyn_swap_ends"))
    fig = simulation_figure(fleet)
    assert by_gid(fig, "trace_r2") and by_gid(fig, "robot_r2")
    end = fleet.robots["r2"].trajectory
    assert by_gid(fig, "robot_r2")[0].center == pytest.approx((end["x"][-1], end["y"][-1]))
    # the metrics box and the legend agree, robot by robot: each robot's own replans
    # (the legend's markers) and its cross-track max (not "-")
    (box,) = by_gid(fig, "metrics")
    lines = box.get_text().splitlines()
    row = {ln.split("  ")[0].strip(): ln.split()[-2:] for ln in lines[3:]}
    names = list(fleet.robots)
    assert lines[3].split() == names
    assert row["replans"] == [str(fleet.robots[n].metrics["replans"]) for n in names]
    assert row["status"] == [fleet.robots[n].status.value for n in names]
    xt = [float(v) for v in row["x-track max m"]]
    assert xt == pytest.approx([fleet.robots[n].metrics["cross_track_max"] for n in names],
                               rel=5e-3)
    assert lines[0].split() == ["fleet", fleet.status.value]
    legend = [t.get_text() for t in fig.axes[-1].get_legend().get_texts()]
    r1, r2 = (fleet.robots[n].metrics["replans"] for n in names)
    assert f"replan r1 ({r1})" in legend and f"robot r2 ({r2} replans)" in legend
    assert len(by_gid(fig, "replans")[0].get_xdata()) == r1
    assert len(by_gid(fig, "replans_r2")[0].get_xdata()) == r2
    scene = panim.AnimationScene(fleet, dpi=60, title=None)
    scene.render(5.0)
    (body,) = [b for _, _, b in scene.other_artists]
    x, y, _ = panim.interp_pose(panim.read_trajectory(fleet.robots["r2"]), 5.0)
    assert body.center == pytest.approx((x, y))
    out = write_animation(fleet, tmp_path / "fleet.gif", fps=4, speedup=4, progress=False)
    assert Image.open(out).n_frames > 2


def test_summary_notes_deferred_appearances_and_the_clock_counts_waypoints():
    from prfplan.demo import example_path
    from prfplan.sim import simulate

    run = simulate(example_path("spec_example"))
    fig = simulation_figure(run)
    labels = [t.get_text() for t in by_gid(fig, "obstacle_label")]
    appeared = run.events_of("appeared")[0].t
    assert any(f"appeared {appeared:.3g} s (deferred from 5 s)" in x for x in labels)
    mission = simulate(example_path("mission_store"))
    scene = panim.AnimationScene(mission, dpi=60, title=None)
    legs = len(mission.scenario.route) - 1
    first = mission.events_of("waypoint")[0].t
    scene.render(first - 0.5)
    assert f"waypoint 0/{legs}" in scene.clock.get_text()
    scene.render(first + 0.01)
    assert f"waypoint 1/{legs}" in scene.clock.get_text()


def test_lidar_scan_is_drawn_in_the_summary_and_every_frame():
    from prfplan.demo import example_path
    from prfplan.sim import simulate
    from prfplan.world.scenario import load_scenario

    res = simulate(load_scenario(example_path("dyn_lidar_hidden")))
    fig = simulation_figure(res)
    (hits,) = by_gid(fig, "lidar_hits")
    (seen,) = by_gid(fig, "lidar_seen")
    xs, ys = hits.get_data()
    assert len(xs) > 10
    # the hit points lie on obstacles where they are at the end of the run
    world = panim.LidarView(res).world
    t_end = float(res.trajectory["t"][-1])
    d = world.distance(np.column_stack([xs, ys]), t_end)
    assert np.all(d < 1e-6)
    assert len(seen.get_xy()) >= 360
    scene = panim.AnimationScene(res, 60, None)
    counts = []
    for t in (1.0, 6.0, 12.0):
        scene.render(t)
        fx, fy = scene.lidar_hits.get_data()
        counts.append(len(fx))
        if len(fx):
            x, y, _ = panim.interp_pose(scene.tr, t)
            reach = np.hypot(np.asarray(fx) - x, np.asarray(fy) - y)
            assert np.all(reach <= scene.lidar.sensor.range + 1e-9)
    assert max(counts) > 0 and len(set(counts)) > 1  # the scan follows the robot
    # a robot without a lidar draws none
    assert not by_gid(simulation_figure(simulate(load_scenario(
        example_path("hidden_obstacle")))), "lidar_hits")
