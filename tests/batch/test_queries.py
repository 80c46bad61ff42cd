"""Query files: .scen rows (y-down cells to world points) and CSV rows, and their errors."""

from __future__ import annotations

import pytest

from prfplan.batch.queries import group_by_map, read_queries
from prfplan.errors import ConfigError, InputError

MAP = "type octile\nheight 4\nwidth 6\nmap\n......\n.@@...\n......\n......\n"


def _scen(rows: list[str]) -> str:
    return "version 1\n" + "".join(r + "\n" for r in rows)


@pytest.fixture
def files(tmp_path):
    (tmp_path / "tiny.map").write_text(MAP)
    (tmp_path / "tiny.scen").write_text(_scen([
        "0\ttiny.map\t6\t4\t0\t0\t5\t3\t5.82842712",
        "1\ttiny.map\t6\t4\t4\t1\t0\t3\t4.82842712",
    ]))
    return tmp_path


def test_scen_rows_become_world_points_with_y_up(files):
    queries = read_queries([files / "tiny.scen"])
    assert [q.index for q in queries] == [0, 1]
    q0, q1 = queries
    # MovingAI (x, y-down) -> node (x, H - 1 - y), H = 4, 1 m cells centred on the nodes
    assert q0.start == (0.0, 3.0) and q0.goal == (5.0, 0.0)
    assert q1.start == (4.0, 2.0) and q1.goal == (0.0, 0.0)
    assert q0.optimal == pytest.approx(5.82842712)
    assert q0.map == str((files / "tiny.map").resolve())
    assert q0.source == str((files / "tiny.scen").resolve())
    assert q0.radius is None


def test_scen_map_found_in_maps_dir(tmp_path, files):
    elsewhere = tmp_path / "queries"
    elsewhere.mkdir()
    (elsewhere / "tiny.scen").write_text((files / "tiny.scen").read_text())
    with pytest.raises(ConfigError, match=r"line 2: map.*tiny\.map"):
        read_queries([elsewhere / "tiny.scen"])
    queries = read_queries([elsewhere / "tiny.scen"], maps_dir=files)
    assert queries[0].map == str((files / "tiny.map").resolve())


def test_scen_of_another_size_is_refused(files):
    (files / "bad.scen").write_text(_scen(["0\ttiny.map\t7\t4\t0\t0\t5\t3\t5.0"]))
    with pytest.raises(ConfigError, match=r"bad\.scen: line 2: width x height: expected the "
                       r"map's 6 x 4, found 7 x 4"):
        read_queries([files / "bad.scen"])


def test_csv_rows_with_optional_radius(files):
    (files / "q.csv").write_text("map,sx,sy,gx,gy,radius\n"
                                 "tiny.map,0,0,5,3,\n"
                                 "\n"
                                 "tiny.map,0.5,0.25,4,3,0.2\n")
    queries = read_queries([files / "q.csv"])
    assert [(q.index, q.start, q.goal, q.radius) for q in queries] == [
        (0, (0.0, 0.0), (5.0, 3.0), None), (1, (0.5, 0.25), (4.0, 3.0), 0.2)]
    assert all(q.optimal is None for q in queries)


@pytest.mark.parametrize("text, message", [
    ("map,sx,sy,gx\n", r"line 1: expected the header map,sx,sy,gx,gy\[,radius\], found "
                       r"map,sx,sy,gx"),
    ("map,sx,sy,gx,gy,speed\n", r"found map,sx,sy,gx,gy,speed"),
    ("", r"found an empty file"),
    ("map,sx,sy,gx,gy\ntiny.map,0,zero,1,1\n", r"line 2: sy: expected a finite number \(m\), "
                                               r"found 'zero'"),
    ("map,sx,sy,gx,gy\ntiny.map,0,0,1,inf\n", r"line 2: gy: expected a finite number"),
    ("map,sx,sy,gx,gy,radius\ntiny.map,0,0,1,1,-1\n", r"line 2: radius: expected a finite "
                                                      r"number >= 0"),
    ("map,sx,sy,gx,gy\ntiny.map,0,0,1\n", r"line 2: expected 5 fields, found 4"),
    ("map,sx,sy,gx,gy\nnone.map,0,0,1,1\n", r"line 2: map: expected a map file in .*, found "
                                            r"none\.map"),
])
def test_bad_csv_is_one_line_naming_file_and_key(files, text, message):
    (files / "q.csv").write_text(text)
    with pytest.raises(ConfigError, match=message) as info:
        read_queries([files / "q.csv"])
    assert "\n" not in str(info.value) and "q.csv" in str(info.value)


def test_bad_arguments(files):
    with pytest.raises(InputError, match=r"expected a query file ending in .csv or .scen, "
                       r"found '.txt'"):
        read_queries([files / "q.txt"])
    with pytest.raises(InputError, match="expected an existing query file"):
        read_queries([files / "missing.scen"])
    with pytest.raises(InputError, match="--maps: expected an existing directory"):
        read_queries([files / "tiny.scen"], maps_dir=files / "nowhere")


def test_limit_and_duplicate_files(files):
    assert len(read_queries([files / "tiny.scen", files / "tiny.scen"])) == 2
    assert [q.index for q in read_queries([files / "tiny.scen"], limit=1)] == [0]


def test_chunks_hold_one_map_each(files):
    (files / "other.map").write_text(MAP)
    (files / "q.csv").write_text("map,sx,sy,gx,gy\n" + "".join(
        f"{'tiny' if k % 2 else 'other'}.map,0,0,{k % 6},3\n" for k in range(7)))
    queries = read_queries([files / "q.csv"])
    chunks = group_by_map(queries, 2)
    assert all(len({q.map for q in chunk}) == 1 and len(chunk) <= 2 for chunk in chunks)
    flat = [q for chunk in chunks for q in chunk]
    assert sorted(q.index for q in flat) == list(range(7))
    assert len(chunks) == 4  # 4 queries on other.map -> 2 chunks, 3 on tiny.map -> 2
    with pytest.raises(InputError, match="--chunk-size"):
        group_by_map(queries, 0)


def test_chunks_shrink_towards_the_end_for_several_workers(files):
    """Guided self-scheduling: full chunks while there is much left, then at most
    ceil(remaining / (2 * workers)), down to single queries; still one map per chunk and
    every query exactly once, in order."""
    (files / "other.map").write_text(MAP)
    (files / "q.csv").write_text("map,sx,sy,gx,gy\n" + "".join(
        f"{'other' if k < 30 else 'tiny'}.map,0,0,{k % 6},3\n" for k in range(50)))
    queries = read_queries([files / "q.csv"])
    chunks = group_by_map(queries, 10, workers=2)
    sizes = [len(c) for c in chunks]
    # queries left -> chunk: 50 -> 10 (the cap), 40 -> 10, 30 -> 8, 22 -> the 2 left on
    # other.map; tiny.map: 20 -> 5, 15 -> 4, 11 -> 3, 8 -> 2, 6 -> 2, then single queries
    assert sizes == [10, 10, 8, 2, 5, 4, 3, 2, 2, 1, 1, 1, 1]
    assert all(len({q.map for q in chunk}) == 1 for chunk in chunks)
    assert [q.index for chunk in chunks for q in chunk] == list(range(50))
    assert [len(c) for c in group_by_map(queries, 10)] == [10, 10, 10, 10, 10]
    with pytest.raises(InputError, match="--workers"):
        group_by_map(queries, 10, workers=0)


def test_importing_the_package_loads_neither_dask_nor_pyarrow():
    import subprocess
    import sys

    code = ("import sys, prfplan.batch, prfplan.cli.batch; "
            "print(sorted(m for m in ('distributed', 'dask', 'pyarrow', 'matplotlib') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"
