"""``prfplan demo`` regenerates every paper figure and a truthful summary."""

from __future__ import annotations

import json

from PIL import Image

from prfplan.cli.main import main
from prfplan.demo import SIMULATION_CASES

FIGURES = ["fig01_bernstein.png", "fig06_grid.png", "fig07_first_path.png",
           "fig08_engine_132.png", "fig09_engine_222.png", "fig11_obprf.png",
           "fig13a_vprf_pages.png", "fig13c_vprf_bar.png", "fig14_bcprf.png"]


def test_demo_writes_all_figures_and_summary(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--no-animations"]) == 0
    err = capsys.readouterr().err
    for name in FIGURES:
        with Image.open(out / name) as image:
            assert image.size[0] > 300 and image.size[1] > 200
        assert name in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["paths"] == 35
    assert summary["first_path"] == {"X1": [0, 0, 0, 0, 1, 2, 3, 4], "Y1": [0, 1, 2, 3, 3, 3, 3, 3]}
    assert summary["case1"]["plan"]["status"] == "ok"
    assert summary["case1"]["feasible_paths"] == summary["case1"]["plan"]["metrics"][
        "feasible_paths"]
    # the paper's simulation cases: every PRF run reaches its goal without collision
    names = [name for name, _what in SIMULATION_CASES]
    assert [row["case"] for row in summary["simulations"]] == names
    for row in summary["simulations"]:
        assert row["prf"]["status"] == "reached" and row["prf"]["collisions"] == 0
        assert (out / f"sim_{row['case']}.png").stat().st_size > 10_000
    assert "PRF vs Bug2" in err



def test_demo_refuses_a_file_as_directory(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("x")
    assert main(["demo", "--out", str(target)]) == 2
    assert "expected a directory" in capsys.readouterr().err
