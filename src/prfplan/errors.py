"""One small exception hierarchy for misuse (bad arguments, bad files).

Failures of planning itself are *values* (``Plan.status``), never exceptions.
Every message names what was wrong, what was expected and what was found.
"""

from __future__ import annotations


class PrfError(Exception):
    """Base class of every error prfplan raises on purpose."""


class InputError(PrfError, ValueError):
    """A bad argument to a function or command (wrong type, range or shape)."""


class LimitError(InputError):
    """A request too large to honour (e.g. enumerating more paths than the limit)."""


class ConfigError(InputError):
    """A bad scenario, map or configuration file.

    The message has the form ``FILE: KEY: expected EXPECTED, found FOUND``.
    """

    def __init__(self, file: str | None, key: str | None, expected: str, found: object):
        self.file = file
        self.key = key
        self.expected = expected
        self.found = found
        where = ": ".join(p for p in (file, key) if p)
        prefix = f"{where}: " if where else ""
        super().__init__(f"{prefix}expected {expected}, found {_show(found)}")


def _show(value: object) -> str:
    text = value if isinstance(value, str) else repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def require(condition: bool, name: str, expected: str, found: object) -> None:
    """Raise :class:`InputError` naming argument ``name`` unless ``condition`` holds."""
    if not condition:
        raise InputError(f"{name}: expected {expected}, found {_show(found)}")


def non_negative_metres(value, name: str) -> float:
    """``value`` (a number, or anything with a ``.clearance`` such as a ``Robot``) as a
    finite float >= 0 (m); :class:`InputError` naming ``name`` otherwise."""
    v = getattr(value, "clearance", value)
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a number >= 0 (m), found {_show(value)}") from None
    if not (v == v and abs(v) != float("inf") and v >= 0):
        raise InputError(f"{name}: expected a finite number >= 0 (m), found {_show(value)}")
    return v
