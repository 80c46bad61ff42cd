"""Safe input: the one YAML loader (scenarios and ROS map YAML alike) and the world's limits.

Every YAML file prfplan reads goes through :func:`load_yaml`: a regular file only (no
device, FIFO or directory; :func:`prfplan.io.read_regular_file`), at most
:data:`MAX_YAML_BYTES`, UTF-8, parsed by a safe loader (no Python tags) that rejects
duplicate keys, reads ``1e-3`` as a float (YAML 1.2), and stops at :data:`MAX_YAML_DEPTH`
levels of nesting and :data:`MAX_YAML_NODES` nodes *with aliases expanded* (a
"billion laughs" document is refused after reading a few hundred bytes of it, before
anything walks it).  Problems are one-line :class:`prfplan.errors.ConfigError` s naming
the file and the line; they never quote the file's text.

Each limit is a module constant; the environment variable ``PRFPLAN_<NAME>`` overrides it
at call time (:func:`prfplan.io.limit`).  The limits on what a scenario may ask for live
here too (:data:`MAX_COORDINATE`, :data:`MIN_CELL`, :data:`MAX_MISSION_LEGS`,
:data:`MAX_OBSTACLES`, :data:`MAX_VERTICES`); the cell limit of grids and maps is
:data:`prfplan.world.maps.MAX_CELLS`.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import yaml

from prfplan.errors import ConfigError, ConfigLimitError
from prfplan.io import limit, read_regular_file

#: bytes: the largest YAML file read (scenario or ROS map YAML)
MAX_YAML_BYTES = 4 * 1024 * 1024
#: levels of nested lists/mappings in a YAML document
MAX_YAML_DEPTH = 64
#: nodes of a YAML document, every alias counted as the whole node it names
MAX_YAML_NODES = 200_000
#: m: the largest |x| or |y| of a grid or map (beyond it, 1e-9 m is below float resolution)
MAX_COORDINATE = 1e7
#: m: the smallest grid cell or map resolution
MIN_CELL = 1e-6
#: legs of a mission (waypoints x repeat)
MAX_MISSION_LEGS = 1000
#: obstacles in a scenario
MAX_OBSTACLES = 5000
#: polygon vertices in a scenario, all polygons together
MAX_VERTICES = 20_000


def current(name: str) -> float:
    """The limit ``name`` of this module (e.g. ``"MAX_YAML_DEPTH"``) as it applies now:
    ``PRFPLAN_<name>`` from the environment when set, else the module constant."""
    return limit(name, globals()[name])


class _Duplicate(Exception):
    def __init__(self, key, line, first):
        self.key, self.line, self.first = key, line, first


class _TooMuch(Exception):
    """A document beyond a limit: expected / found, at 0-based ``line``."""

    def __init__(self, expected: str, found: str, line: int):
        self.expected, self.found, self.line = expected, found, line


class _Resolver(yaml.resolver.Resolver):
    """YAML 1.1 implicit tags, plus ``1e-3`` (no dot) read as a float as in YAML 1.2."""


_Resolver.yaml_implicit_resolvers = {
    k: list(v) for k, v in yaml.resolver.Resolver.yaml_implicit_resolvers.items()
}
_Resolver.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


class _Constructor(yaml.constructor.SafeConstructor):
    """The safe constructor (plain data only, no Python tags) that rejects duplicate keys."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: dict = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=deep)
                try:
                    if key in seen:
                        raise _Duplicate(key, key_node.start_mark.line + 1, seen[key])
                    seen[key] = key_node.start_mark.line + 1
                except TypeError:  # unhashable key: let yaml complain
                    pass
        return super().construct_mapping(node, deep=deep)


_Constructor.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,  # type: ignore[type-var]
                             _Constructor.construct_mapping)

# libyaml's parser (C) when PyYAML was built with it, else PyYAML's own (pure Python)
_Parser: Any = None
try:
    from yaml._yaml import CParser

    _Parser = CParser
except ImportError:  # pragma: no cover
    pass

if _Parser is not None:
    class _FastLoader(_Parser, _Constructor, _Resolver):
        """libyaml parses and composes; :class:`_Constructor` builds the data."""

        def __init__(self, stream):
            _Parser.__init__(self, stream)
            _Constructor.__init__(self)
            _Resolver.__init__(self)
else:  # pragma: no cover - PyYAML without libyaml
    class _FastLoader(yaml.reader.Reader, yaml.scanner.Scanner,  # type: ignore[no-redef]
                      yaml.parser.Parser, yaml.composer.Composer, _Constructor, _Resolver):
        """PyYAML's pure-Python parser and composer with :class:`_Constructor`."""

        def __init__(self, stream):
            yaml.reader.Reader.__init__(self, stream)
            yaml.scanner.Scanner.__init__(self)
            yaml.parser.Parser.__init__(self)
            yaml.composer.Composer.__init__(self)
            _Constructor.__init__(self)
            _Resolver.__init__(self)


def _line(event) -> int:
    return event.start_mark.line if event.start_mark is not None else 0


def _events(text: str):
    """The parse events of ``text`` (libyaml when present; the parser is not recursive)."""
    parser = _Parser(text) if _Parser is not None else yaml.SafeLoader(text)
    try:
        while True:
            event = parser.get_event()
            if event is None or isinstance(event, yaml.StreamEndEvent):
                return
            yield event
    finally:
        if hasattr(parser, "dispose"):
            parser.dispose()


def _check_limits(text: str) -> None:
    """Refuse, from the parse events alone (nothing is built), nesting deeper than
    :data:`MAX_YAML_DEPTH`, more than :data:`MAX_YAML_NODES` nodes with every alias counted
    as the node it names, and an alias inside the node it names."""
    max_depth, max_nodes = int(current("MAX_YAML_DEPTH")), int(current("MAX_YAML_NODES"))
    nodes = 0
    sizes: dict[str, int] = {}
    stack: list[tuple[str | None, int]] = []  # open collections: (anchor, nodes before)
    for event in _events(text):
        if isinstance(event, yaml.CollectionStartEvent):
            stack.append((event.anchor, nodes))
            nodes += 1
            if len(stack) > max_depth:
                raise _TooMuch(f"at most {max_depth} levels of nesting (PRFPLAN_MAX_YAML_DEPTH)",
                               "deeper nesting", _line(event))
        elif isinstance(event, yaml.CollectionEndEvent):
            anchor, before = stack.pop()
            if anchor is not None:
                sizes[anchor] = nodes - before
        elif isinstance(event, yaml.ScalarEvent):
            nodes += 1
            if event.anchor is not None:
                sizes[event.anchor] = 1
        elif isinstance(event, yaml.AliasEvent):
            if event.anchor not in sizes and any(a == event.anchor for a, _ in stack):
                raise _TooMuch("no alias inside the node it names", "a recursive alias",
                               _line(event))
            nodes += sizes.get(event.anchor or "", 1)  # undefined: the composer reports it
        if nodes > max_nodes:
            raise _TooMuch(f"at most {max_nodes} YAML nodes with aliases expanded "
                           "(PRFPLAN_MAX_YAML_NODES)", "more (an alias bomb or a huge document)",
                           _line(event))


def _short(text: object, width: int = 80) -> str:
    one = " ".join(str(text).split())
    return one if len(one) <= width else one[: width - 3] + "..."


def parse_yaml(text: str, file: str | None = None) -> object:
    """The data of one YAML document ``text`` (read from ``file``, for messages), loaded
    safely within the limits of this module; one-line :class:`ConfigError` otherwise."""
    loader = None
    try:
        _check_limits(text)
        loader = _FastLoader(text)
        return loader.get_single_data()
    except _Duplicate as dup:
        raise ConfigError(file, f"line {dup.line}", "unique keys in each mapping",
                          f"duplicate key {_short(repr(dup.key), 40)} (first at line "
                          f"{dup.first})") from None
    except _TooMuch as big:
        raise ConfigLimitError(file, f"line {big.line + 1}", big.expected, big.found) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else None
        problem = exc.problem or exc.context or "unparsable text"
        raise ConfigError(file, where, "valid YAML", _short(problem)) from None
    except yaml.YAMLError as exc:
        raise ConfigError(file, None, "valid YAML", _short(exc)) from None
    except RecursionError:  # pragma: no cover - MAX_YAML_DEPTH stops it first
        raise ConfigLimitError(file, None, "less deeply nested YAML", "too deep") from None
    except (ValueError, OverflowError) as exc:  # e.g. an integer of 5000 digits
        raise ConfigError(file, None, "valid YAML values", _short(exc)) from None
    finally:
        if loader is not None:
            loader.dispose()


def read_text_file(path: str | os.PathLike, max_bytes: int, *, file: str | None = None,
                   key: str | None = None) -> str:
    """The UTF-8 text of the regular file ``path`` (at most ``max_bytes``; see
    :func:`prfplan.io.read_regular_file`); undecodable bytes are a one-line
    :class:`ConfigError` naming the byte offset."""
    name = str(path) if file is None else file
    data = read_regular_file(path, max_bytes, file=name, key=key)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(name, key, "a UTF-8 text file",
                          f"undecodable bytes ({exc.reason} at byte {exc.start})") from None


def has_top_level_keys(path: str | os.PathLike, keys: tuple[str, ...]) -> bool:
    """Whether the YAML file ``path`` is a mapping with every one of ``keys`` at its top
    level, read from the parse events only (nothing is built: fast even for a large
    scenario); False for anything unreadable or beyond the limits."""
    try:
        text = read_text_file(path, int(current("MAX_YAML_BYTES")))
        _check_limits(text)
        wanted = set(keys)
        stack: list[list[bool]] = []  # open collections: [is a mapping, next node is a key]
        for event in _events(text):
            parent = stack[-1] if stack else None
            is_key = parent is not None and parent[0] and parent[1]
            if isinstance(event, (yaml.ScalarEvent, yaml.AliasEvent,
                                  yaml.CollectionStartEvent)) and parent is not None \
                    and parent[0]:
                parent[1] = not parent[1]
            if is_key and len(stack) == 1 and isinstance(event, yaml.ScalarEvent):
                wanted.discard(event.value)
                if not wanted:
                    return True
            if isinstance(event, yaml.CollectionStartEvent):
                stack.append([isinstance(event, yaml.MappingStartEvent), True])
            elif isinstance(event, yaml.CollectionEndEvent):
                stack.pop()
    except (ConfigError, _TooMuch, yaml.YAMLError):
        return False
    return False


def load_yaml(path: str | os.PathLike, *, file: str | None = None) -> object:
    """The data of the YAML file ``path`` (at most :data:`MAX_YAML_BYTES`), loaded by
    :func:`parse_yaml`; ``file`` names it in messages (default ``path``)."""
    name = str(Path(path)) if file is None else file
    text = read_text_file(path, int(current("MAX_YAML_BYTES")), file=name)
    return parse_yaml(text, name)
