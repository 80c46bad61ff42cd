"""Benchmark cases: seeded random grids, MovingAI scenario files and ROS maps."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import ndimage

from prfplan.bench.dp import random_lattice
from prfplan.errors import InputError
from prfplan.grid.inflate import grid_from_occupancy_map
from prfplan.grid.lattice import Grid
from prfplan.world.maps import load_movingai_map, load_movingai_scen, load_ros_map


# ------------------------------------------------------------------------------ cases
@dataclass(eq=False)
class Case:
    """One benchmark case: a map (``occupied[y, x]``), its queries, how to plan on it.

    ``queries`` are dicts with ``start``, ``goal`` (cells ``(i, j)``) and optionally
    ``optimal_length`` (cells), ``scen_line``, ``bucket``.  ``diagonal``: grid peers search
    8-connected (maps) or 4-connected (random grids, the monotone comparison).
    ``grid``: the prfplan :class:`~prfplan.grid.Grid` (metric for ROS maps); built from
    ``occupied`` when ``None``.
    """

    name: str
    kind: str
    occupied: np.ndarray = field(repr=False)
    queries: list[dict] = field(repr=False)
    diagonal: bool = False
    grid: Grid | None = field(default=None, repr=False)
    info: dict = field(default_factory=dict)

    @property
    def cells(self) -> int:
        return int(self.occupied.size)

    def describe(self) -> dict:
        h, w = self.occupied.shape
        return {"case": self.name, "kind": self.kind, "width": w, "height": h,
                "blocked_fraction": float(self.occupied.mean()), "queries": len(self.queries),
                "connectivity": 8 if self.diagonal else 4, **self.info}


def random_occupancy(size: int, density: float, seed: int = 0, monotone: bool = True
                     ) -> np.ndarray:
    """Seeded ``size x size`` occupancy ``[y, x]``; cells (0, 0) and (size-1, size-1) free.

    ``monotone``: a monotone path from (0, 0) to the far corner is guaranteed (cells of one
    seeded random monotone path cleared if the random cells leave none)."""
    if size < 2:
        raise InputError(f"size: expected an integer >= 2, found {size}")
    if monotone:
        return np.array(random_lattice(size - 1, density, seed).fault, dtype=bool)
    rng = np.random.default_rng(seed)
    occ = rng.random((size, size)) < density
    occ[0, 0] = occ[-1, -1] = False
    return occ


def random_case(size: int, density: float, seed: int = 0, monotone: bool = True,
                diagonal: bool = False) -> Case:
    """Corner to corner on a seeded random grid; ``diagonal``: the grid peers search it
    8-connected (the speed targets' pyastar2d), else 4-connected (the paper's lattice)."""
    occ = random_occupancy(size, density, seed, monotone)
    name = f"random-{size}-{round(density * 100)}{'' if monotone else '-any'}"
    q = {"start": (0, 0), "goal": (size - 1, size - 1)}
    return Case(name, "random", occ, [q], diagonal=diagonal,
                info={"density": density, "seed": seed, "monotone_case": monotone})


def find_maps_dir(maps_dir=None) -> Path | None:
    """The shared maps folder: ``maps_dir``, ``$PRFPLAN_MAPS``, ``../shared/maps`` (from the
    current directory or from the repository root)."""
    candidates = []
    if maps_dir is not None:
        candidates.append(Path(maps_dir))
    if os.environ.get("PRFPLAN_MAPS"):
        candidates.append(Path(os.environ["PRFPLAN_MAPS"]))
    candidates.append(Path.cwd().parent / "shared" / "maps")
    candidates.append(Path(__file__).resolve().parents[4].parent / "shared" / "maps")
    for c in candidates:
        if c.is_dir():
            return c
    return None


def _sample_rows(n: int, k: int | None) -> list[int]:
    if k is None or k >= n:
        return list(range(n))
    if k <= 0:
        return []
    return sorted(set(np.linspace(0, n - 1, k).round().astype(int).tolist()))


def movingai_cases(maps_dir=None, scen_sample: int | None = 50, names=None) -> list[Case]:
    """One case per ``.scen`` file of ``maps_dir/movingai`` (with its ``.map``)."""
    root = find_maps_dir(maps_dir)
    if root is None or not (root / "movingai").is_dir():
        return []
    cases = []
    for scen in sorted((root / "movingai").glob("*.scen")):
        entries_probe = scen.read_text(errors="replace").splitlines()
        map_name = next((ln.split("\t")[1] for ln in entries_probe[1:] if ln.strip()), None)
        map_path = scen.parent / map_name if map_name else None
        if map_path is None or not map_path.exists():
            continue
        stem = map_path.stem
        if names is not None and stem not in names:
            continue
        omap = load_movingai_map(map_path)
        entries = load_movingai_scen(scen, omap)
        queries = [
            {"start": e.start, "goal": e.goal, "optimal_length": e.optimal_length,
             "scen_line": e.line, "bucket": e.bucket}
            for e in (entries[k] for k in _sample_rows(len(entries), scen_sample))
        ]
        cases.append(Case(f"movingai-{stem}", "movingai", np.array(omap.blocked), queries,
                          diagonal=True, grid=grid_from_occupancy_map(omap),
                          info={"map": map_path.name, "scen": scen.name,
                                "scen_rows": len(entries), "resolution": 1.0}))
    return cases


def _components(occ: np.ndarray) -> np.ndarray:
    labels, _ = ndimage.label(~occ)  # 4-connected (= 8-connected without corner cutting)
    return labels


def ros_cases(maps_dir=None, pairs: int = 5, seed: int = 0, names=None) -> list[Case]:
    """One case per ROS map folder of ``maps_dir/ros``: ``pairs`` seeded queries between free
    cells of the largest free component (unknown cells are blocked)."""
    root = find_maps_dir(maps_dir)
    if root is None or not (root / "ros").is_dir():
        return []
    cases = []
    for folder in sorted(p for p in (root / "ros").iterdir() if p.is_dir()):
        if names is not None and folder.name not in names:
            continue
        yamls = sorted(folder.glob("*.yaml"))
        if not yamls:
            continue
        omap = load_ros_map(yamls[0])
        occ = np.array(omap.blocked)
        labels = _components(occ)
        counts = np.bincount(labels.ravel())
        counts[0] = 0
        if counts.max() < 2:
            continue
        cells = np.argwhere(labels == int(np.argmax(counts)))  # (row, col)
        rng = np.random.default_rng(seed)
        queries = []
        for _ in range(pairs):
            a, b = rng.choice(len(cells), size=2, replace=False)
            (sj, si), (gj, gi) = cells[a], cells[b]
            queries.append({"start": (int(si), int(sj)), "goal": (int(gi), int(gj))})
        cases.append(Case(f"ros-{folder.name}", "ros", occ, queries, diagonal=True,
                          grid=grid_from_occupancy_map(omap),
                          info={"map": f"{folder.name}/{yamls[0].name}",
                                "resolution": omap.resolution,
                                "unknown_fraction": float(omap.unknown.mean())}))
    return cases


DEFAULT_SIZES = (100, 300, 1000, 2000)
DEFAULT_DENSITIES = (0.1, 0.2, 0.3)


def default_cases(sizes=DEFAULT_SIZES, densities=DEFAULT_DENSITIES, seed: int = 0,
                  maps_dir=None, scen_sample: int | None = 50, ros_pairs: int = 5,
                  any_sizes=(100, 300), random_diagonal: bool = False) -> list[Case]:
    """The issue's suite: monotone random grids of every size x density, unconstrained
    random grids (``-any``, no monotone path guaranteed) of ``any_sizes`` at the highest
    density, every MovingAI scenario file (``scen_sample`` rows each) and every ROS map.
    ``random_diagonal``: grid peers search the random grids 8-connected."""
    cases = [random_case(s, d, seed, diagonal=random_diagonal) for s in sizes
             for d in densities]
    if densities:
        cases += [random_case(s, max(densities), seed, monotone=False,
                              diagonal=random_diagonal) for s in any_sizes]
    cases += movingai_cases(maps_dir, scen_sample)
    cases += ros_cases(maps_dir, ros_pairs, seed)
    return cases


def quick_cases(maps_dir=None) -> list[Case]:
    """A small suite for smoke runs (seconds)."""
    return (default_cases(sizes=(100, 300), densities=(0.2,), maps_dir=maps_dir, scen_sample=5,
                          ros_pairs=2, any_sizes=(100,)))

