"""Map loaders: ROS map_server YAML + PGM/PNG, MovingAI .map/.scen, plain images."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from prfplan.errors import ConfigError, LimitError
from prfplan.grid.inflate import grid_from_occupancy_map
from prfplan.world.maps import (
    MAP_LOADERS,
    MapSizeError,
    OccupancyMap,
    ScenEntry,
    load_image_map,
    load_map,
    load_movingai_map,
    load_movingai_scen,
    load_ros_map,
)

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from oracles import octile_length  # noqa: E402

MAPS = Path(__file__).resolve().parents[2] / ".." / "shared" / "maps"


def shared(rel: str) -> Path:
    p = MAPS / rel
    if not p.exists():
        pytest.skip(f"shared map {rel} not available")
    return p


# ------------------------------------------------------------------------------ writers
def write_pgm(path: Path, rows, maxval: int = 255, magic: str = "P5") -> Path:
    """``rows``: image rows, TOP row first (file order)."""
    a = np.asarray(rows)
    h, w = a.shape
    header = f"{magic}\n# written by test\n{w} {h}\n{maxval}\n".encode()
    if magic == "P5":
        body = a.astype(np.uint8 if maxval < 256 else ">u2").tobytes()
    else:
        body = "\n".join(" ".join(str(int(v)) for v in row) for row in a).encode() + b"\n"
    path.write_bytes(header + body)
    return path


def write_yaml(
    path: Path,
    image="m.pgm",
    resolution=0.5,
    origin="[1.0, 2.0, 0.0]",
    negate=0,
    occupied_thresh=0.65,
    free_thresh=0.196,
    mode=None,
    drop=(),
) -> Path:
    keys = {
        "image": image,
        "resolution": resolution,
        "origin": origin,
        "negate": negate,
        "occupied_thresh": occupied_thresh,
        "free_thresh": free_thresh,
    }
    if mode is not None:
        keys["mode"] = mode
    text = "".join(f"{k}: {v}\n" for k, v in keys.items() if k not in drop)
    path.write_text(text)
    return path


def one_line_naming(exc: pytest.ExceptionInfo, file: Path) -> str:
    msg = str(exc.value)
    assert "\n" not in msg
    assert str(file) in msg, msg
    return msg


# ------------------------------------------------------------------------------ ROS maps
def test_ros_orientation_and_origin(tmp_path):
    # 4 wide x 3 tall image; occupied pixel at the image's TOP-LEFT, unknown at BOTTOM-RIGHT.
    img = [[0, 254, 254, 254], [254, 254, 254, 254], [254, 254, 254, 205]]
    write_pgm(tmp_path / "m.pgm", img)
    y = write_yaml(tmp_path / "m.yaml", resolution=0.5, origin="[1.0, 2.0, 0.0]")
    m = load_ros_map(y)
    assert m.kind == "ros" and m.source == str(y)
    assert m.shape == (3, 4) and (m.width, m.height) == (4, 3)
    assert m.resolution == 0.5
    # ROS origin = lower-left CORNER; ours = centre of the lower-left cell.
    assert m.origin == (1.25, 2.25)
    assert m.corner == (1.0, 2.0)
    assert m.extent == (1.0, 3.0, 2.0, 3.5)
    assert np.argwhere(m.occupied).tolist() == [[2, 0]]  # top row = row H-1, x = 0
    assert np.argwhere(m.unknown).tolist() == [[0, 3]]  # bottom row = row 0, x = 3
    # The occupied pixel covers world x in [1.0, 1.5], y in [3.0, 3.5]: centre (1.25, 3.25).
    assert m.cell_xy([(0, 2)]).tolist() == [[1.25, 3.25]]
    assert m.cell_of((1.4, 3.4)) == (0, 2)
    assert m.cell_of((1.0, 2.0)) == (0, 0)
    grid = grid_from_occupancy_map(m)
    assert (grid.m, grid.n, grid.cell, grid.origin) == (3, 2, 0.5, (1.25, 2.25))
    assert grid.node_of((1.25, 3.25)) == (0, 2)
    assert grid.fault[2, 0] and grid.fault[0, 3]  # unknown is blocked by default
    assert grid.fault.sum() == 2
    assert grid.occupied[2, 0] and grid.clearance == 0.0
    m2 = load_ros_map(y, unknown_is_blocked=False)
    assert grid_from_occupancy_map(m2).fault.sum() == 1
    assert m2.values.tolist() == [[0, 0, 0, -1], [0, 0, 0, 0], [100, 0, 0, 0]]


def test_ros_trinary_thresholds_and_negate(tmp_path):
    # p = (255 - v) / 255 ; occupied p > 0.65 (v < 89.25), free p < 0.196 (v > 205.02).
    row = [0, 89, 90, 205, 206, 255]
    write_pgm(tmp_path / "m.pgm", [row])
    m = load_ros_map(write_yaml(tmp_path / "m.yaml", mode="trinary"))
    assert m.occupied[0].tolist() == [True, True, False, False, False, False]
    assert m.unknown[0].tolist() == [False, False, True, True, False, False]
    assert m.values[0].tolist() == [100, 100, -1, -1, 0, 0]
    # negate: p = v / 255 -> occupied v > 165.75, free v < 49.98
    row = [0, 49, 50, 165, 166, 255]
    write_pgm(tmp_path / "n.pgm", [row])
    m = load_ros_map(write_yaml(tmp_path / "n.yaml", image="n.pgm", negate=1))
    assert m.occupied[0].tolist() == [False, False, False, False, True, True]
    assert m.unknown[0].tolist() == [False, False, True, True, False, False]
    # other thresholds (nav2 depot style)
    row = [63, 64, 191, 192]  # p = 0.7529, 0.749, 0.2509, 0.2470
    write_pgm(tmp_path / "t.pgm", [row])
    m = load_ros_map(
        write_yaml(tmp_path / "t.yaml", image="t.pgm", occupied_thresh=0.75, free_thresh=0.25)
    )
    assert m.occupied[0].tolist() == [True, False, False, False]
    assert m.free[0].tolist() == [False, False, False, True]


def test_ros_scale_and_raw_modes(tmp_path):
    write_pgm(tmp_path / "m.pgm", [[0, 128, 255]])
    m = load_ros_map(
        write_yaml(tmp_path / "m.yaml", mode="scale", occupied_thresh=0.9, free_thresh=0.1)
    )
    p_mid = (255 - 128) / 255
    assert m.occupied[0].tolist() == [True, False, False]
    assert not m.unknown.any()
    assert m.values[0].tolist() == [100, round((p_mid - 0.1) / 0.8 * 100), 0]
    write_pgm(tmp_path / "r.pgm", [[0, 50, 100, 101, 255]])
    m = load_ros_map(write_yaml(tmp_path / "r.yaml", image="r.pgm", mode="raw"))
    assert m.values[0].tolist() == [0, 50, 100, -1, -1]
    assert m.unknown[0].tolist() == [False, False, False, True, True]
    assert m.occupied[0].tolist() == [False, False, True, False, False]


def test_ros_ascii_pgm_16bit_and_png(tmp_path):
    from PIL import Image

    img = [[0, 255, 255], [255, 255, 205]]
    write_pgm(tmp_path / "a.pgm", img, magic="P2")
    a = load_ros_map(write_yaml(tmp_path / "a.yaml", image="a.pgm"))
    write_pgm(tmp_path / "w.pgm", (np.asarray(img) * 257).tolist(), maxval=65535)
    w = load_ros_map(write_yaml(tmp_path / "w.yaml", image="w.pgm"))
    Image.fromarray(np.asarray(img, np.uint8), "L").save(tmp_path / "g.png")
    g = load_ros_map(write_yaml(tmp_path / "g.yaml", image="g.png"))
    rgb = np.stack([np.asarray(img, np.uint8)] * 3, axis=-1)
    Image.fromarray(rgb, "RGB").save(tmp_path / "c.png")
    c = load_ros_map(write_yaml(tmp_path / "c.yaml", image="c.png"))
    for m in (a, w, g, c):
        assert m.occupied.tolist() == [[False, False, False], [True, False, False]]
        assert m.unknown.tolist() == [[False, False, True], [False, False, False]]
    # RGB is averaged over channels like map_server: (255 + 0 + 0) / 3 = 85 -> p = 0.667
    Image.fromarray(np.array([[[255, 0, 0], [255, 255, 0]]], np.uint8), "RGB").save(
        tmp_path / "red.png"
    )
    red = load_ros_map(write_yaml(tmp_path / "red.yaml", image="red.png"))
    assert red.occupied.tolist() == [[True, False]] and red.unknown.tolist() == [[False, True]]
    # trinary averages alpha in (map_server quirk): white, alpha 0 -> (765 + 0)/4 -> unknown
    rgba = np.array([[[255, 255, 255, 255], [255, 255, 255, 0]]], np.uint8)
    Image.fromarray(rgba, "RGBA").save(tmp_path / "al.png")
    al = load_ros_map(write_yaml(tmp_path / "al.yaml", image="al.png"))
    assert al.free.tolist() == [[True, False]] and al.unknown.tolist() == [[False, True]]


@pytest.mark.parametrize(
    "name, occupied, free, unknown, shape, origin",
    [
        ("turtlebot3_world/tb3_sandbox.yaml", 0.6, 5.4, 94.1, (384, 384), (-10.0, -10.0)),
        ("nav2_depot/depot.yaml", 3.2, 96.8, 0.0, (307, 604), (0.0, 0.0)),
        ("aws_bookstore/map.yaml", 3.4, 42.0, 54.7, (384, 384), (-10.0, -10.0)),
    ],
)
def test_shared_ros_maps(name, occupied, free, unknown, shape, origin):
    m = load_map(shared("ros/" + name))
    assert m.kind == "ros" and m.shape == shape and m.resolution == 0.05
    assert m.corner == pytest.approx(origin)
    assert m.origin == pytest.approx((origin[0] + 0.025, origin[1] + 0.025))
    f = m.fractions()
    assert f["occupied"] * 100 == pytest.approx(occupied, abs=0.05)
    assert f["free"] * 100 == pytest.approx(free, abs=0.05)
    assert f["unknown"] * 100 == pytest.approx(unknown, abs=0.05)
    grid = grid_from_occupancy_map(m, 0.1)
    assert grid.shape == shape and grid.clearance == 0.1
    assert grid.fault.sum() >= m.blocked.sum()
    assert (grid.occupied == m.blocked).all()


# --------------------------------------------------------------------------- ROS errors
def test_ros_errors_name_file_and_key(tmp_path):
    write_pgm(tmp_path / "m.pgm", [[0, 255]])
    cases = {
        "missing key": (dict(drop=("free_thresh",)), "free_thresh"),
        "NaN origin": (dict(origin="[.nan, 0.0, 0.0]"), "origin"),
        "inf origin": (dict(origin="[.inf, 0.0, 0.0]"), "origin"),
        "short origin": (dict(origin="[1.0]"), "origin"),
        "text origin": (dict(origin="[a, 0, 0]"), "origin"),
        "yaw": (dict(origin="[0.0, 0.0, 0.5]"), "origin"),
        "zero resolution": (dict(resolution=0), "resolution"),
        "negative resolution": (dict(resolution=-0.05), "resolution"),
        "NaN resolution": (dict(resolution=".nan"), "resolution"),
        "threshold > 1": (dict(occupied_thresh=1.5), "occupied_thresh"),
        "threshold < 0": (dict(free_thresh=-0.1), "free_thresh"),
        "free >= occupied": (dict(free_thresh=0.7), "free_thresh"),
        "bad negate": (dict(negate=2), "negate"),
        "bad mode": (dict(mode="ternary"), "mode"),
        "missing image": (dict(image="nope.pgm"), "image"),
    }
    for label, (kwargs, key) in cases.items():
        y = write_yaml(tmp_path / "bad.yaml", **kwargs)
        with pytest.raises(ConfigError) as exc:
            load_ros_map(y)
        msg = one_line_naming(exc, y)
        assert f": {key}: expected" in msg, (label, msg)
    (tmp_path / "junk.yaml").write_text("image: [unclosed\n")
    with pytest.raises(ConfigError) as exc:
        load_ros_map(tmp_path / "junk.yaml")
    one_line_naming(exc, tmp_path / "junk.yaml")
    with pytest.raises(ConfigError) as exc:
        load_ros_map(tmp_path / "absent.yaml")
    one_line_naming(exc, tmp_path / "absent.yaml")


def test_bad_images(tmp_path):
    y = write_yaml(tmp_path / "m.yaml")
    img = tmp_path / "m.pgm"
    bodies = {
        "truncated": b"P5\n4 3\n255\n" + bytes(5),
        "wrong magic": b"P6\n4 3\n255\n" + bytes(36),
        "not an image": b"hello world",
        "truncated header": b"P5\n4",
        "bad maxval": b"P5\n4 3\n0\n" + bytes(12),
        "ascii truncated": b"P2\n4 3\n255\n0 0 0\n",
        "value > maxval": b"P2\n2 1\n15\n0 16\n",
    }
    for label, body in bodies.items():
        img.write_bytes(body)
        with pytest.raises(ConfigError) as exc:
            load_ros_map(y)
        msg = one_line_naming(exc, img)
        assert not isinstance(exc.value, MapSizeError), label
        if label == "truncated":
            assert "truncated" in msg and "12 bytes" in msg
    write_yaml(tmp_path / "p.yaml", image="p.png")
    (tmp_path / "p.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"garbage" * 5)
    with pytest.raises(ConfigError) as exc:
        load_ros_map(tmp_path / "p.yaml")
    one_line_naming(exc, tmp_path / "p.png")


def test_huge_dimensions_rejected_before_allocation(tmp_path):
    img = tmp_path / "m.pgm"
    img.write_bytes(b"P5\n100000 100000\n255\n" + bytes(16))  # claims 1e10 pixels
    y = write_yaml(tmp_path / "m.yaml")
    with pytest.raises(MapSizeError) as exc:
        load_ros_map(y)
    assert isinstance(exc.value, ConfigError) and isinstance(exc.value, LimitError)
    assert "100000 x 100000" in one_line_naming(exc, img)
    # configurable limit
    write_pgm(img, np.full((10, 10), 255))
    assert load_ros_map(y, max_cells=100).shape == (10, 10)
    with pytest.raises(MapSizeError):
        load_ros_map(y, max_cells=99)
    from PIL import Image

    Image.fromarray(np.full((10, 20), 255, np.uint8)).save(tmp_path / "big.png")
    with pytest.raises(MapSizeError) as exc:
        load_image_map(tmp_path / "big.png", max_cells=199)
    one_line_naming(exc, tmp_path / "big.png")
    mp = tmp_path / "big.map"
    mp.write_text("type octile\nheight 100000\nwidth 100000\nmap\n....\n")
    with pytest.raises(MapSizeError) as exc:
        load_movingai_map(mp)
    one_line_naming(exc, mp)


# ------------------------------------------------------------------------------ MovingAI
MOVINGAI_TEXT = """type octile
height 3
width 5
map
@....
.T..G
...OW
"""


def test_movingai_orientation(tmp_path):
    p = tmp_path / "tiny.map"
    p.write_text(MOVINGAI_TEXT)
    m = load_movingai_map(p)
    assert m.kind == "movingai" and m.shape == (3, 5)
    assert m.resolution == 1.0 and m.origin == (0.0, 0.0)
    # file's first row is the top: '@' at file (x=0, y=0) -> node (0, 2)
    bottom, middle, top = (
        [0, 0, 0, 1, 1],
        [0, 1, 0, 0, 0],
        [1, 0, 0, 0, 0],
    )  # "...OW" ".T..G" "@...."
    expected = np.array([bottom, middle, top], bool)
    assert (m.occupied == expected).all()
    assert not m.unknown.any()
    assert load_map(p).occupied.tolist() == m.occupied.tolist()
    # CRLF line endings and trailing blank lines are fine
    (tmp_path / "crlf.map").write_bytes(MOVINGAI_TEXT.replace("\n", "\r\n").encode() + b"\r\n")
    assert (load_movingai_map(tmp_path / "crlf.map").occupied == expected).all()


def test_movingai_map_errors(tmp_path):
    good = MOVINGAI_TEXT.splitlines()
    cases = {
        "wrong type": ["type grid"] + good[1:],
        "no map line": good[:3] + good[4:],
        "bad height": ["type octile", "height x"] + good[2:],
        "too few rows": good[:-1],
        "too many rows": good + ["....."],
        "short row": good[:-1] + ["...O"],
        "unknown char": good[:-1] + ["..X.W"],
        "garbage header": ["hello"] + good,
    }
    for label, lines in cases.items():
        p = tmp_path / "bad.map"
        p.write_text("\n".join(lines) + "\n")
        with pytest.raises(ConfigError) as exc:
            load_movingai_map(p)
        msg = one_line_naming(exc, p)
        if label == "unknown char":
            assert "line 7 column 3" in msg and "'X'" in msg


SCEN_TEXT = (
    "version 1\n0\ttiny.map\t5\t3\t1\t0\t4\t1\t4.41421356\n1\ttiny.map\t5\t3\t2\t2\t2\t2\t0\n"
)


def test_movingai_scen_conversion(tmp_path):
    (tmp_path / "tiny.map").write_text(MOVINGAI_TEXT)
    s = tmp_path / "tiny.scen"
    s.write_text(SCEN_TEXT)
    entries = load_movingai_scen(s, map=tmp_path / "tiny.map")
    assert entries[0] == ScenEntry(
        bucket=0,
        map_name="tiny.map",
        width=5,
        height=3,
        start=(1, 2),
        goal=(4, 1),
        optimal_length=4.41421356,
        line=2,
    )
    assert entries[0].start_movingai == (1, 0) and entries[0].goal_movingai == (4, 1)
    assert entries[1].start == entries[1].goal == (2, 0)  # start == goal allowed
    m = load_movingai_map(tmp_path / "tiny.map")
    # goal 'G' at file (4, 1) is free; node (4, 1)
    assert not m.occupied[1, 4]
    assert load_movingai_scen(s) == entries


def test_movingai_scen_errors(tmp_path):
    (tmp_path / "tiny.map").write_text(MOVINGAI_TEXT)
    m = load_movingai_map(tmp_path / "tiny.map")
    cases = {
        "width mismatch": (SCEN_TEXT.replace("\t5\t3\t1", "\t6\t3\t1"), "line 2"),
        "version": (SCEN_TEXT.replace("version 1", "version 2"), "line 1"),
        "fields": (SCEN_TEXT.replace("\t4.41421356", ""), "line 2"),
        "not int": (SCEN_TEXT.replace("\t1\t0\t4", "\tx\t0\t4"), "line 2"),
        "out of bounds": (SCEN_TEXT.replace("\t2\t2\t2\t2\t", "\t2\t3\t2\t2\t"), "line 3"),
        "empty": ("", "version"),
    }
    for label, (text, key) in cases.items():
        s = tmp_path / "bad.scen"
        s.write_text(text)
        with pytest.raises(ConfigError) as exc:
            load_movingai_scen(s, m)
        msg = one_line_naming(exc, s)
        assert f": {key}" in msg, (label, msg)
    s.write_text(cases["width mismatch"][0])
    assert len(load_movingai_scen(s)) == 2  # no map given: only the row's own bounds


MOVINGAI_MANIFEST = [
    # map, scen, W, H, passable %, scen rows, buckets
    ("random-32-32-20", "random-32-32-20-random-1", 32, 32, 80.0, 409, 11),
    ("room-32-32-4", "room-32-32-4-even-10", 32, 32, 66.6, 130, 12),
    ("maze-32-32-2", "maze-32-32-2-even-10", 32, 32, 65.0, 260, 25),
    ("warehouse-10-20-10-2-1", "warehouse-10-20-10-2-1-even-10", 161, 63, 56.2, 450, 44),
    ("Berlin_1_256", "Berlin_1_256-even-10", 256, 256, 72.5, 950, 94),
    ("den312d", "den312d-even-10", 65, 81, 46.4, 270, 26),
]


@pytest.mark.parametrize("name, scen, W, H, passable, rows, buckets", MOVINGAI_MANIFEST)
def test_shared_movingai(name, scen, W, H, passable, rows, buckets):
    m = load_map(shared(f"movingai/{name}.map"))
    assert (m.width, m.height) == (W, H)
    assert m.fractions()["free"] * 100 == pytest.approx(passable, abs=0.05)
    entries = load_movingai_scen(shared(f"movingai/{scen}.scen"), m)
    assert len(entries) == rows
    assert max(e.bucket for e in entries) == buckets
    assert all(e.map_name == f"{name}.map" for e in entries)
    for e in entries:
        assert not m.occupied[e.start[1], e.start[0]], e
        assert not m.occupied[e.goal[1], e.goal[0]], e
    if W * H <= 32 * 32:  # recompute a few optimal lengths on our (flipped) frame
        for e in entries[:: max(1, len(entries) // 6)]:
            assert octile_length(m.occupied, e.start, e.goal) == pytest.approx(
                e.optimal_length, abs=1e-3)


def test_shared_t_cells_are_blocked():
    text = shared("movingai/random-32-32-20.map").read_text().splitlines()[4:]
    ((y, x),) = [(r, c) for r, row in enumerate(text) for c, ch in enumerate(row) if ch == "T"]
    m = load_movingai_map(shared("movingai/random-32-32-20.map"))
    assert m.occupied[31 - y, x]


# --------------------------------------------------------------------- images & dispatch
def test_image_map(tmp_path):
    from PIL import Image

    img = np.full((3, 4), 255, np.uint8)
    img[0, 0] = 0  # top-left dark
    img[2, 3] = 100  # bottom-right darkish: darkness 0.61
    Image.fromarray(img, "L").save(tmp_path / "i.png")
    m = load_image_map(tmp_path / "i.png", resolution=0.25, origin=(5.0, -1.0))
    assert m.kind == "image" and m.origin == (5.0, -1.0) and m.resolution == 0.25
    assert np.argwhere(m.occupied).tolist() == [[0, 3], [2, 0]]
    assert m.cell_xy([(0, 2)]).tolist() == [[5.0, -0.5]]
    assert load_image_map(tmp_path / "i.png", threshold=0.7).occupied.sum() == 1
    assert load_image_map(tmp_path / "i.png", negate=True).occupied.sum() == 10
    write_pgm(tmp_path / "i.pgm", img)
    assert (load_map(tmp_path / "i.pgm").occupied == m.occupied).all()
    Image.fromarray(img, "L").save(tmp_path / "i.jpg", quality=100)
    assert (load_map(tmp_path / "i.jpg").occupied == m.occupied).all()
    with pytest.raises(ConfigError):
        load_image_map(tmp_path / "i.png", threshold=2.0)


def test_load_map_dispatch(tmp_path):
    assert MAP_LOADERS[".yaml"] is load_ros_map and MAP_LOADERS[".map"] is load_movingai_map
    assert MAP_LOADERS[".png"] is load_image_map
    write_pgm(tmp_path / "m.pgm", [[0, 255]])
    write_yaml(tmp_path / "m.yml")
    assert load_map(tmp_path / "m.yml").kind == "ros"
    assert load_map(tmp_path / "m.yml", unknown_is_blocked=False).unknown_is_blocked is False
    with pytest.raises(ConfigError) as exc:
        load_map(tmp_path / "m.txt")
    one_line_naming(exc, tmp_path / "m.txt")


def test_occupancy_map_is_frozen():
    m = OccupancyMap(occupied=[[True, False]], resolution=2, origin=(1, 1), unknown=None)
    assert m.unknown.tolist() == [[False, False]] and m.resolution == 2.0
    with pytest.raises(ValueError):
        m.occupied[0, 0] = False
    with pytest.raises(AttributeError):
        m.resolution = 1.0  # type: ignore[misc]
    with pytest.raises(ConfigError):
        OccupancyMap(occupied=[[True]], resolution=0, origin=(0, 0), unknown=None)
