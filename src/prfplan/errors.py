"""One small exception hierarchy for misuse (bad arguments, bad files).

Failures of planning itself are *values* (``Plan.status``), never exceptions.
Every message names what was wrong, what was expected and what was found.
"""

from __future__ import annotations

import math

import numpy as np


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


class ConfigLimitError(ConfigError, LimitError):
    """A file, or a value in it, beyond a documented limit (size, nesting, cells, legs ...)."""


def _show(value: object) -> str:
    text = value if isinstance(value, str) else repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def require(condition: bool, name: str, expected: str, found: object) -> None:
    """Raise :class:`InputError` naming argument ``name`` unless ``condition`` holds."""
    if not condition:
        raise InputError(f"{name}: expected {expected}, found {_show(found)}")


def non_negative_metres(value: object, name: str) -> float:
    """``value`` (a number, or anything with a ``.clearance`` such as a ``Robot``) as a
    finite float >= 0 (m); :class:`InputError` naming ``name`` otherwise."""
    raw = getattr(value, "clearance", value)
    try:
        v = float(raw)  # type: ignore[arg-type]  # anything float() takes
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a number >= 0 (m), found {_show(value)}") from None
    if not (v == v and abs(v) != float("inf") and v >= 0):
        raise InputError(f"{name}: expected a finite number >= 0 (m), found {_show(value)}")
    return v


def finite_number(
    value: object,
    name: str,
    *,
    minimum: float | None = None,
    open_min: bool = True,
    maximum: float | None = None,
) -> float:
    """``value`` (a real number, not a bool) as a finite float within the bounds (``> minimum``
    if ``open_min`` else ``>= minimum``; ``<= maximum``); :class:`InputError` naming ``name``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise InputError(f"{name}: expected a number, found {value!r}")
    v = float(value)
    bad = not math.isfinite(v)
    if minimum is not None:
        bad |= v <= minimum if open_min else v < minimum
    if maximum is not None:
        bad |= v > maximum
    if bad:
        rel = "" if minimum is None else (f" > {minimum:g}" if open_min else f" >= {minimum:g}")
        top = "" if maximum is None else f" <= {maximum:g}"
        raise InputError(f"{name}: expected a finite number{rel}{top}, found {value!r}")
    return v


def positive_metres(value: object, name: str) -> float:
    """``value`` (a real number, not a bool) as a finite float > 0 (m); :class:`InputError`
    naming ``name`` otherwise."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise InputError(f"{name}: expected a number > 0 (m), found {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{name}: expected a finite number > 0 (m), found {value!r}")
    return v


def finite_point(value: object, name: str) -> tuple[float, float]:
    """``value`` (a pair of real numbers, not bools) as a point ``(x, y)`` of finite floats
    (m); :class:`InputError` naming ``name`` otherwise."""
    try:
        x, y = value  # type: ignore[misc]
        return (finite_number(x, name), finite_number(y, name))  # type: ignore[has-type]
    except (TypeError, ValueError):  # InputError is a ValueError
        raise InputError(
            f"{name}: expected two finite numbers [x, y] (m), found {value!r}"
        ) from None


def integer_at_least(value: object, name: str, minimum: int = 0) -> int:
    """``value`` (an ``int`` or numpy integer, not a bool) as a Python ``int`` >= ``minimum``;
    :class:`InputError` naming ``name`` otherwise."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{name}: expected an integer >= {minimum}, found {value!r}")
    number = int(value)
    if number < minimum:
        raise InputError(f"{name}: expected an integer >= {minimum}, found {number}")
    return number
