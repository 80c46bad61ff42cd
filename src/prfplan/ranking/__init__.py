"""Stage 5: ranking paths — vertices, V-PRF matrix pages, the sorted optimum-paths vector."""

from prfplan.ranking.vertices import max_vertices, vertex_count, vertex_counts
from prfplan.ranking.vprf import (
    PathValues,
    SortedPaths,
    format_pages,
    iter_path_records,
    pages_from_values,
    paths_json,
    scan_paths,
    sorted_paths,
    vprf_json,
    vprf_pages,
)

__all__ = [
    "vertex_count",
    "vertex_counts",
    "max_vertices",
    "PathValues",
    "SortedPaths",
    "scan_paths",
    "pages_from_values",
    "vprf_pages",
    "sorted_paths",
    "vprf_json",
    "format_pages",
    "iter_path_records",
    "paths_json",
]
