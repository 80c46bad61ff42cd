"""The playground's limits: request size, grid size, time per request, concurrent work.

Every limit is checked before the work it protects: the body size while the body is read,
the grid's node count from the grid spec (or a map's header) before any array exists.
"""

from __future__ import annotations

from dataclasses import dataclass

from prfplan.errors import LimitError, finite_number, integer_at_least


@dataclass(frozen=True)
class Limits:
    """What one request may ask of the server.

    ``max_body_bytes``: request body (JSON, base64 map files included), bytes.
    ``max_nodes``: grid nodes ``(m + 1) * (n + 1)`` of a scenario's grid or cells of a map.
    ``max_seconds``: wall time of one request's work, s (queueing for a worker included).
    ``workers``: plans / simulations computed at the same time (more wait their turn).
    ``max_map_files``: files in one map upload (a ROS map is a YAML and an image).
    ``max_obstacles``: obstacle shapes in one scenario.
    ``max_route_points``: waypoint visits (waypoints x repeat) of one mission.
    """

    max_body_bytes: int = 16 * 1024 * 1024
    max_nodes: int = 4_000_000
    max_seconds: float = 60.0
    workers: int = 4
    max_map_files: int = 4
    max_obstacles: int = 500
    max_route_points: int = 64

    def __post_init__(self) -> None:
        integer_at_least(self.max_body_bytes, "max_body_bytes", 1)
        integer_at_least(self.max_nodes, "max_nodes", 1)
        finite_number(self.max_seconds, "max_seconds", minimum=0.0)
        integer_at_least(self.workers, "workers", 1)
        integer_at_least(self.max_map_files, "max_map_files", 1)
        integer_at_least(self.max_obstacles, "max_obstacles", 0)
        integer_at_least(self.max_route_points, "max_route_points", 2)


def check_nodes(m: int, n: int, limit: int, what: str = "grid") -> None:
    """Refuse a grid of ``(m + 1) * (n + 1)`` nodes above ``limit`` (:class:`LimitError`)."""
    nodes = (m + 1) * (n + 1)
    if nodes > limit:
        raise LimitError(f"{what}: expected at most {limit:,} nodes on this server, found "
                         f"{m + 1:,} x {n + 1:,} = {nodes:,}")


def check_body_size(size: int, limit: int) -> None:
    """Refuse a request body of ``size`` bytes above ``limit`` (:class:`LimitError`)."""
    if size > limit:
        raise LimitError(f"request body: expected at most {limit:,} bytes, found "
                         f"{'more than ' if size == limit + 1 else ''}{size:,}")
