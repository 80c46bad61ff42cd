"""Shared pieces of the command line: exit codes, the one-line-error parser, value parsers.

Both :mod:`prfplan.cli.main` (which builds the parser) and :mod:`prfplan.cli.commands`
(which adds each command's arguments) use these, so neither imports the other's internals.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import re
from collections.abc import Iterator
from pathlib import Path

from prfplan.io import parse_pose

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2

# Ranges of the numeric options (docs/scenarios.md, "Limits and safety").
#: s: ``simulate --dt`` in [MIN_DT, MAX_DT]
MIN_DT, MAX_DT = 1e-4, 0.1
#: frames per second of an animation, (0, MAX_FPS]
MAX_FPS = 120.0
#: simulated seconds per animation second, (0, MAX_SPEEDUP]
MAX_SPEEDUP = 1000.0
#: m: ``--radius`` in [0, MAX_RADIUS]
MAX_RADIUS = 1000.0
#: ``plan --max-candidates`` in [1, MAX_CANDIDATES]
MAX_CANDIDATES = 1000
#: ``paths`` / ``vprf``: M + N at most this (the lattice's node count is also capped by
#: ``PRFPLAN_MAX_CELLS``)
MAX_LATTICE_SEGMENTS = 10_000
#: ``bezier-matrix N``: N at most this (exact integers: N = 400 is ~12 MB of JSON)
MAX_BEZIER_ORDER = 400
#: ``simulate``: control steps (t_max / dt) at most this (env ``PRFPLAN_MAX_SIM_STEPS``)
MAX_SIM_STEPS = 2_000_000
#: s: ``simulate --t-max`` in (0, MAX_T_MAX] (the steps t_max / dt are capped as well)
MAX_T_MAX = 1e6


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
    """Parse ``X,Y`` (metres, finite) into a point."""
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        x, y = float(parts[0]), float(parts[1])
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError
        return x, y
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y (two finite numbers, m), found "
                                         f"{text[:60]!r}") from None


def pose(text: str) -> tuple[float, float] | tuple[float, float, float]:
    """Parse ``X,Y`` (m) or ``X,Y,YAW`` (m, m, rad) into ``(x, y)`` or ``(x, y, yaw)``;
    negative numbers need no ``=`` (``--start -1.5,-0.5,-1.57``)."""
    try:
        (x, y), yaw = parse_pose(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return (x, y) if yaw is None else (x, y, yaw)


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


def positive_int(text: str) -> int:
    """An integer >= 1 (counts: candidates, repeats, samples)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, found {text[:40]!r}") \
            from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, found {value}")
    return value


def int_in(low: int, high: int):
    """A parser of an integer in ``[low, high]`` (the range is in the error message)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = low - 1
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected an integer in [{low}, {high}], found "
                                             f"{text[:40]!r}")
        return value

    parse.__name__ = f"integer in [{low}, {high}]"
    return parse


def number_in(low: float, high: float, unit: str, *, low_open: bool = True):
    """A parser of a finite number in ``(low, high]`` (``[low, high]`` if not ``low_open``),
    for options such as ``--fps`` or ``--dt``; the range is part of the error message."""
    left = "(" if low_open else "["
    expected = f"a finite number in {left}{low:g}, {high:g}] ({unit})"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        inside = (value > low if low_open else value >= low) and value <= high
        if not (math.isfinite(value) and inside):
            raise argparse.ArgumentTypeError(f"expected {expected}, found {text[:40]!r}")
        return value

    parse.__name__ = f"number in {left}{low:g}, {high:g}]"
    return parse


# ---------------------------------------------------------------- whole or nothing on disk
_RUN_OUTPUTS: list[list[Path]] = []


def record_output(path: Path, existed: bool) -> None:
    """Note a file written by the running command (removed again if the command then fails
    with an exception, when it did not exist before; see :func:`outputs_whole_or_none`)."""
    if _RUN_OUTPUTS and not existed:
        _RUN_OUTPUTS[-1].append(path)


@contextlib.contextmanager
def outputs_whole_or_none() -> Iterator[None]:
    """Run a command so that an exception (a bad later output, SIGTERM, Ctrl-C) also removes
    the files it created before: exit 2 leaves no new output behind.  Files that existed
    before were replaced whole (atomically) and stay replaced."""
    _RUN_OUTPUTS.append([])
    try:
        yield
    except BaseException:
        for path in _RUN_OUTPUTS[-1]:
            with contextlib.suppress(OSError):
                os.unlink(path)
        raise
    finally:
        _RUN_OUTPUTS.pop()
