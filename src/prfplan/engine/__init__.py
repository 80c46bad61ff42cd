"""Stage 4: the PRF engine — counts, engine <-> moves <-> nodes, rank/unrank, enumeration.

Conventions (``docs/ARCHITECTURE.md``): moves ``0`` = Up, ``1`` = Right; engine
``[i_n ... i_1]`` outermost first (``i_k - 1`` Rights before the ``k``-th Up); PRF order =
lexicographic order of engines = of move strings (``0 < 1``); ranks are 0-based, the
paper's index is ``rank + 1``.
"""

from prfplan.engine.codes import (
    MOVE_RIGHT,
    MOVE_UP,
    engine_to_moves,
    engines_from_moves,
    moves_from_engines,
    moves_to_engine,
    moves_to_nodes,
    moves_to_str,
    node_vectors,
    parse_moves,
    up_positions,
)
from prfplan.engine.count import path_count
from prfplan.engine.enumerate import (
    DEFAULT_CHUNK_SIZE,
    DEFAULT_MAX_PATHS,
    ENGINE_DTYPE,
    FeasibilityChecker,
    PathChunk,
    check_enumeration_limit,
    feasible_mask,
    iter_path_chunks,
)
from prfplan.engine.rank import (
    engine_of_rank,
    moves_of_rank,
    rank_of_engine,
    rank_of_moves,
    ups_of_rank,
)
from prfplan.engine.warmup import kernel_cache_is_cold, warm_up

__all__ = [
    "MOVE_UP",
    "MOVE_RIGHT",
    "path_count",
    "engine_to_moves",
    "moves_to_engine",
    "moves_to_nodes",
    "node_vectors",
    "parse_moves",
    "moves_to_str",
    "up_positions",
    "engines_from_moves",
    "moves_from_engines",
    "rank_of_moves",
    "moves_of_rank",
    "rank_of_engine",
    "engine_of_rank",
    "ups_of_rank",
    "ENGINE_DTYPE",
    "DEFAULT_CHUNK_SIZE",
    "DEFAULT_MAX_PATHS",
    "PathChunk",
    "iter_path_chunks",
    "check_enumeration_limit",
    "feasible_mask",
    "FeasibilityChecker",
    "kernel_cache_is_cold",
    "warm_up",
]
