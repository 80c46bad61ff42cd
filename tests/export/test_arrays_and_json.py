"""The array-level exports and the compact JSON of prfplan.io."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from prfplan.errors import InputError
from prfplan.export import RosLog, path_table, write_mcap, yaw_quaternion
from prfplan.io import compact_json


def test_compact_json_rounds_noise_and_keeps_structure():
    doc = {"curve": [[-0.5249999999999999, 1.0000000000000002], [2.0, 3.0]],
           "engine": [3, 2, 2], "metrics": {"min_clearance": math.inf, "name": "x",
                                             "tiny": -1e-12, "big": 10**30}}
    text = compact_json(doc)
    assert "-0.525" in text and "0.5249999" not in text and "-0.0" not in text
    back = json.loads(text)
    assert back["curve"] == [[-0.525, 1.0], [2.0, 3.0]]
    assert back["metrics"] == {"min_clearance": None, "name": "x", "tiny": 0.0, "big": 10**30}
    lines = text.splitlines()
    assert '    [-0.525, 1.0],' in lines and '  "engine": [3, 2, 2],' in lines
    long = {"t": [0.05 * k for k in range(1000)]}
    wrapped = compact_json(long)
    assert all(len(line) <= 100 for line in wrapped.splitlines())
    assert np.allclose(json.loads(wrapped)["t"], long["t"], atol=1e-9, rtol=0)


def test_path_table_without_pieces_uses_chord_headings():
    theta = np.linspace(0.0, math.pi / 2, 200)
    points = np.column_stack([np.cos(theta), np.sin(theta)])  # unit circle, counter-clockwise
    table = path_table(points)
    assert np.allclose(table.yaw[1:-1], theta[1:-1] + math.pi / 2, atol=1e-4)
    assert np.all(table.curvature == 0.0)
    assert table.s[-1] == pytest.approx(math.pi / 2, rel=1e-4)
    one = path_table([[1.0, 2.0]])
    assert len(one) == 1 and one.yaw[0] == 0.0 and one.s[0] == 0.0


def test_yaw_quaternion_is_unit_and_pure_yaw():
    yaw = np.linspace(-math.pi, math.pi, 17)
    q = yaw_quaternion(yaw)
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0) and np.all(q[:, :2] == 0.0)
    assert np.allclose(np.cos(2 * np.arctan2(q[:, 2], q[:, 3]) - yaw), 1.0)


def test_bad_points_and_failed_mcap_write_nothing(tmp_path):
    with pytest.raises(InputError, match="points"):
        path_table([[0.0, math.nan]])
    out = tmp_path / "bad.mcap"
    bad = RosLog(plans=[(-1.0, np.zeros((2, 2)), np.zeros(2))])
    with pytest.raises(InputError, match="time"):
        write_mcap(out, bad)
    assert list(tmp_path.iterdir()) == []
