"""Independent readers and reference geometry for the export tests (no prfplan code)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np


def bernstein_points(control: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Points of the Bezier curve with ``control`` (N+1, 2) at ``t`` (plain Bernstein sum)."""
    n = len(control) - 1
    basis = np.array([math.comb(n, k) * t**k * (1 - t) ** (n - k) for k in range(n + 1)])
    return basis.T @ control


def reference_tangents(controls: list[np.ndarray], points: np.ndarray,
                       grid: int = 40001) -> tuple[np.ndarray, np.ndarray]:
    """For each point: yaw (rad) and curvature (1/m) of the nearest point on a dense
    sampling of the curve pieces (derivatives by the hodograph, computed here)."""
    best = np.full(len(points), np.inf)
    yaw = np.zeros(len(points))
    kappa = np.zeros(len(points))
    t = np.linspace(0.0, 1.0, grid)
    for control in controls:
        c = np.asarray(control, float)
        n = len(c) - 1
        xy = bernstein_points(c, t)
        d1 = bernstein_points(n * np.diff(c, axis=0), t) if n >= 1 else np.zeros_like(xy)
        d2 = bernstein_points(n * (n - 1) * np.diff(c, 2, axis=0), t) if n >= 2 \
            else np.zeros_like(xy)
        for i, p in enumerate(points):
            dist = np.hypot(*(xy - p).T)
            j = int(np.argmin(dist))
            if dist[j] < best[i] - 1e-12:
                best[i] = dist[j]
                yaw[i] = math.atan2(d1[j, 1], d1[j, 0])
                sp = math.hypot(*d1[j])
                kappa[i] = (d1[j, 0] * d2[j, 1] - d1[j, 1] * d2[j, 0]) / sp**3
    assert np.max(best) < 1e-3, "a sample is not on the curve"
    return yaw, kappa


def angle_gap(a, b) -> np.ndarray:
    """|a - b| wrapped to [0, pi]."""
    d = (np.asarray(a, float) - np.asarray(b, float) + math.pi) % (2 * math.pi) - math.pi
    return np.abs(d)


def read_csv(path: Path) -> tuple[list[str], dict[str, np.ndarray]]:
    with open(path, newline="") as handle:
        reader = csv.reader(handle)
        header = next(reader)
        rows = [[float(v) for v in row] for row in reader]
    data = np.array(rows, float)
    return header, {name: data[:, k] for k, name in enumerate(header)}


def read_mcap(path: Path) -> list[tuple[str, str, int, object]]:
    """``(topic, schema name, log_time ns, decoded message)`` of every message, in
    log-time order, with the mcap reader and the mcap_ros2 decoder."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        return [(channel.topic, schema.name, message.log_time, decoded)
                for schema, channel, message, decoded
                in reader.iter_decoded_messages(log_time_order=True)]


def quaternion_yaw(q: dict | object) -> float:
    get = (lambda k: q[k]) if isinstance(q, dict) else (lambda k: getattr(q, k))
    return 2.0 * math.atan2(get("z"), get("w"))
