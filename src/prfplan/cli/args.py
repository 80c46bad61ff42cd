"""Shared pieces of the command line: exit codes, the one-line-error parser, value parsers.

Both :mod:`prfplan.cli.main` (which builds the parser) and :mod:`prfplan.cli.commands`
(which adds each command's arguments) use these, so neither imports the other's internals.
"""

from __future__ import annotations

import argparse
import math
import re

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


_NUMBER = r"-?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?"
#: A negative number or comma list of numbers (``-1.5,-0.5``, ``-2,3,-0.7``): a value, not
#: an option, so ``--start -1.5,-0.5`` works without ``=`` (ROS origins are often negative).
NEGATIVE_VALUE = re.compile(rf"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?(,{_NUMBER})*$")


class OneLineParser(argparse.ArgumentParser):
    """argparse that reports errors in one line with our prefix and exit code 2, and reads
    negative numbers and number lists (:data:`NEGATIVE_VALUE`) as values."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        # argparse decides "is this token an option?" with this matcher; its own accepts
        # only single numbers such as -1.5.
        self._negative_number_matcher = NEGATIVE_VALUE

    def error(self, message: str):  # pragma: no cover - exercised through the CLI tests
        self.exit(EXIT_USAGE, f"prfplan: error: {message} (see '{self.prog} --help')\n")


def fault_node(text: str) -> tuple[int, int]:
    """Parse ``I,J`` into a node ``(i, j)``."""
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"--fault: expected I,J (two integers), found {text!r}")
    try:
        return int(parts[0]), int(parts[1])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--fault: expected I,J (two integers), found {text!r}"
        ) from None


def point(text: str) -> tuple[float, float]:
    """Parse ``X,Y`` (metres) into a point."""
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        return float(parts[0]), float(parts[1])
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y (two numbers, m), found {text!r}") \
            from None


def pose(text: str) -> tuple[float, float] | tuple[float, float, float]:
    """Parse ``X,Y`` (m) or ``X,Y,YAW`` (m, m, rad) into ``(x, y)`` or ``(x, y, yaw)``;
    negative numbers need no ``=`` (``--start -1.5,-0.5,-1.57``)."""
    parts = text.split(",")
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        values = [float(v) for v in parts]
        if not all(math.isfinite(v) for v in values):
            raise ValueError
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected X,Y or X,Y,YAW (finite numbers: m, m, rad), found {text!r}") from None
    if len(values) == 2:
        return values[0], values[1]
    return values[0], values[1], values[2]


def split_pose(value: tuple[float, ...] | None) -> tuple[tuple[float, float] | None,
                                                         float | None]:
    """``(x, y)`` and the yaw (rad or None) of a :func:`pose` value (None: ``(None, None)``)."""
    if value is None:
        return None, None
    return (value[0], value[1]), (value[2] if len(value) == 3 else None)


def non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, found {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, found {value}")
    return value
