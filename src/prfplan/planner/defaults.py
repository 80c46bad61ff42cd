"""The planner's constants and default values (at the bottom of the planner package)."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

#: Grids with at most this many monotone paths are enumerated (the paper's method);
#: larger ones are searched by dynamic programming (same answers, never all paths).
ENUMERATION_THRESHOLD = 200_000
#: Exact big-integer feasible-path counts are computed up to this many lattice nodes by
#: default (above it the plan reports ``feasible_paths_log10`` only).
EXACT_COUNT_MAX_NODES = 250_000

METHODS = ("auto", "enumerate", "dp")
CURVE_TYPES = ("auto", "bezier", "bspline", "smooth")
MOVE_SETS = ("binomial", "multinomial")
LEG_SOURCES = ("auto", "manhattan", "optimal")
#: The paper's own pipeline (one monotone leg where one exists, the V-PRF choice, one
#: Bezier per leg split only to clear obstacles): the options that select it.
PAPER_PIPELINE: Mapping[str, str] = MappingProxyType({"curve": "bezier", "legs": "manhattan"})
#: ``legs="optimal"`` computes the exact Euclidean optimum (:class:`prfplan.grid.exact.
#: ExactReference`) only on grids of at most this many nodes (fast up to 256 x 256, very
#: slow on 1000 x 1000 random grids); larger grids plan Manhattan legs
#: (``metrics.legs_from == "manhattan"``).
EXACT_LEGS_MAX_NODES = 300_000
#: ``curve="auto"`` / ``legs="auto"`` (the defaults) mean ``smooth`` curves on grids of at
#: most this many nodes, on ``optimal`` legs (where the exact optimum is used) when the
#: grid's squares are the whole geometry, and the paper's ``bezier`` / ``manhattan`` above.
AUTO_MAX_NODES = EXACT_LEGS_MAX_NODES
#: Half-width (cells) of the corridor around an optimal leg's segment; doubled while the
#: corridor holds no monotone path, up to ``CORRIDOR_MAX_CELLS``, then the full box.
CORRIDOR_CELLS = 2.0
CORRIDOR_MAX_CELLS = 8.0
#: A rejected curve longer than twice this many edges is cut straight into pieces of about
#: this many edges before halving (see :func:`prfplan.curve.bcprf.fit_curve`).
CHUNK_EDGES = 32
#: Default ``max_candidates`` on an enumerated lattice (method ``enumerate``).
ENUMERATED_CANDIDATES = 8
#: Default ``max_candidates`` on a DP-searched lattice, where one high-degree curve rarely
#: clears a dense map and each try costs a full check.
DP_CANDIDATES = 2
#: Default chord tolerance: ``min(cell / TOLERANCE_CELL_FRACTION, MAX_DEFAULT_TOLERANCE)``.
TOLERANCE_CELL_FRACTION = 20.0
MAX_DEFAULT_TOLERANCE = 0.01  # m
#: Default sample spacing of the returned curve: ``cell / SPACING_CELL_FRACTION``.
SPACING_CELL_FRACTION = 4.0


def default_tolerance(cell: float) -> float:
    """The default chord-error tolerance (m) on a grid of ``cell`` m: ``min(cell/20, 0.01)``."""
    return min(cell / TOLERANCE_CELL_FRACTION, MAX_DEFAULT_TOLERANCE)


def default_spacing(cell: float) -> float:
    """The default spacing (m) of the returned curve points: ``cell / 4``."""
    return cell / SPACING_CELL_FRACTION
