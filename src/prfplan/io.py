"""Whole-or-nothing file output (write to a temporary sibling, then rename over the target),
safe file input (regular files only, size-limited, never blocking) and the adjustable limits.

Limits are module constants of the modules that use them; an environment variable
``PRFPLAN_<NAME>`` (a positive integer or number) overrides one at call time
(:func:`limit`), e.g. ``PRFPLAN_MAX_CELLS=100000000 prfplan plan big.yaml``.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import signal
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from prfplan.errors import ConfigError, ConfigLimitError, InputError

#: the signals during which a temporary file is created (a handler that raises, as the CLI
#: installs for SIGTERM and Python for SIGINT, then runs inside the writer's cleanup)
_DEFERRED_SIGNALS = {signal.SIGINT, signal.SIGTERM}


def limit(name: str, default: float) -> float:
    """The limit ``name`` (e.g. ``MAX_CELLS``): the environment variable ``PRFPLAN_<name>``
    when set (a finite number > 0), else ``default``; :class:`InputError` naming the
    variable when it is set to anything else."""
    text = os.environ.get(f"PRFPLAN_{name}")
    if text is None or not text.strip():
        return default
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"PRFPLAN_{name}: expected a finite number > 0 (a limit), "
                         f"found {text[:40]!r}")
    return int(value) if isinstance(default, int) and value == int(value) else value


_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
          (stat.S_ISSOCK, "a socket"))


POSE_EXPECTED = "X,Y or X,Y,YAW (finite numbers: m, m, rad)"


def parse_pose(text: str) -> tuple[tuple[float, float], float | None]:
    """``"X,Y"`` (m) or ``"X,Y,YAW"`` (m, m, rad) as ``((x, y), yaw or None)``; a
    ``ValueError`` saying what was expected and found otherwise (callers add the name)."""
    parts = text.split(",")
    try:
        values = [float(v) for v in parts] if len(parts) in (2, 3) else []
    except ValueError:
        values = []
    if not values or not all(math.isfinite(v) for v in values):
        raise ValueError(f"expected {POSE_EXPECTED}, found {text!r}")
    return (values[0], values[1]), (values[2] if len(values) == 3 else None)


def file_kind(mode: int) -> str:
    """What a ``st_mode`` is, in words (``a regular file``, ``a character device``, ...)."""
    for test, words in _KINDS:
        if test(mode):
            return words
    return "a regular file" if stat.S_ISREG(mode) else "a special file"


def _stat_problem(exc: OSError) -> tuple[str, str]:
    """``(expected, found)`` for a failed ``stat``/``open`` of an input file."""
    if exc.errno == errno.ENOENT:
        return "an existing file", "no such file"
    if exc.errno == errno.ELOOP:
        return "a file", "a symbolic link loop"
    if exc.errno == errno.EACCES:
        return "a readable file", "permission denied"
    if exc.errno == errno.ENOTDIR:
        return "an existing file", "a path through something that is not a directory"
    return "a readable file", exc.strerror or type(exc).__name__


def read_regular_file(path: str | os.PathLike, max_bytes: int, *, file: str | None = None,
                      key: str | None = None) -> bytes:
    """The bytes of the regular file ``path``, at most ``max_bytes`` of them.

    Devices (``/dev/zero``), FIFOs, sockets and directories are refused from ``os.stat``
    before opening (and the file is opened non-blocking and checked again, so a FIFO
    swapped in never blocks); a symbolic link loop, a missing or unreadable file or a file
    larger than ``max_bytes`` is a one-line :class:`ConfigError` (``file``: the name used
    in messages, default ``path``; ``key``: the key that named the file)."""
    name = str(path) if file is None else file
    try:
        info = os.stat(path)
        _require_regular(name, key, info, max_bytes)
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
                     | getattr(os, "O_NOCTTY", 0))
    except OSError as exc:
        raise ConfigError(name, key, *_stat_problem(exc)) from None
    try:
        _require_regular(name, key, os.fstat(fd), max_bytes)
        chunks, size = [], 0
        while size <= max_bytes:
            chunk = os.read(fd, min(1 << 20, max_bytes + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise ConfigError(name, key, *_stat_problem(exc)) from None
    finally:
        os.close(fd)
    if size > max_bytes:  # grew while being read
        raise ConfigLimitError(name, key, f"a file of at most {max_bytes} bytes",
                               "a larger file")
    return b"".join(chunks)


def _require_regular(name: str, key: str | None, info: os.stat_result, max_bytes: int) -> None:
    if not stat.S_ISREG(info.st_mode):
        raise ConfigError(name, key, "a regular file", file_kind(info.st_mode))
    if info.st_size > max_bytes:
        raise ConfigLimitError(name, key, f"a file of at most {max_bytes} bytes",
                               f"{info.st_size} bytes")


def check_output_path(path: str | os.PathLike, name: str | None = None) -> Path:
    """``path`` as a :class:`Path` when a file can be written there whole: a new path or an
    existing regular file, in an existing, writable directory.  Anything else (a device such
    as ``/dev/full``, a FIFO, a directory, a symbolic link loop, a missing folder) is a
    one-line :class:`InputError` naming ``name`` (default: the path) -- before any work."""
    target = Path(path)
    label = f"{name}: " if name else ""
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():
        raise InputError(f"{label}{target}: expected an existing directory {directory}, "
                         "found none")
    try:
        info = os.stat(target)
    except FileNotFoundError:
        info = None
    except OSError as exc:
        raise InputError(f"{label}{target}: expected a regular file or a new path, found "
                         f"{_stat_problem(exc)[1]}") from None
    if info is not None and not stat.S_ISREG(info.st_mode):
        raise InputError(f"{label}{target}: expected a regular file or a new path, found "
                         f"{file_kind(info.st_mode)}")
    if not os.access(directory, os.W_OK | os.X_OK):
        raise InputError(f"{label}{target}: expected a writable directory {directory}, found "
                         "no write permission")
    return target


def _hold_signals() -> Any:
    """Block SIGINT/SIGTERM in this thread; returns the mask to restore (None: no masks)."""
    mask = getattr(signal, "pthread_sigmask", None)
    return None if mask is None else mask(signal.SIG_BLOCK, _DEFERRED_SIGNALS)


def _release_signals(old: Any) -> None:
    """Restore the mask of :func:`_hold_signals`; a held signal is delivered now."""
    if old is not None:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextlib.contextmanager
def atomic_writer(path: str | os.PathLike) -> Iterator[BinaryIO]:
    """Open a temporary file beside ``path`` for binary writing; on success it is synced
    and renamed onto ``path`` (readers see the old file or the whole new one); on any
    error, and on SIGINT or SIGTERM in the CLI, it is removed and the target is left
    untouched.  A target that exists and is not a regular file (a device, a FIFO) is
    refused (:func:`check_output_path`), so a device stays a device."""
    target = check_output_path(path)
    directory = target.parent if str(target.parent) else Path(".")
    held = _hold_signals()  # no signal between creating the file and arming the cleanup
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    except BaseException:
        _release_signals(held)
        raise
    try:
        _release_signals(held)
        with os.fdopen(fd, "wb") as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; give a normal file mode
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; on any failure the target is left untouched."""
    with atomic_writer(path) as handle:
        handle.write(data)
    return Path(path)


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | os.PathLike, obj, indent: int | None = 2) -> Path:
    """Serialise ``obj`` to JSON first (so a serialisation error writes nothing), then write it."""
    return atomic_write_text(path, json.dumps(obj, indent=indent) + "\n")


def to_jsonable(value: Any) -> Any:
    """``value`` with numpy arrays and scalars turned into Python lists and numbers, tuples
    into lists, dict keys into strings and non-finite floats into ``None`` (JSON has no
    NaN or infinity)."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


#: JSON floats are rounded to this many decimals (1e-9 m) by :func:`compact_json`
JSON_DECIMALS = 9
_INLINE_WIDTH = 100


def _round_floats(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _round_floats(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_round_floats(v) for v in value]
    if isinstance(value, float) and math.isfinite(value):
        return round(value, JSON_DECIMALS) + 0.0  # + 0.0: no "-0.0"
    return value


def _is_flat(value: Any) -> bool:
    """A list of scalars (a point, an engine, a column of numbers)."""
    return isinstance(value, list) and not any(isinstance(v, (list, dict)) for v in value)


def _flat_lines(items: list, indent: str) -> str:
    """A list of scalars, wrapped at about ``_INLINE_WIDTH`` characters."""
    texts = [json.dumps(v) for v in items]
    if sum(len(t) + 2 for t in texts) + len(indent) <= _INLINE_WIDTH:
        return "[" + ", ".join(texts) + "]"
    lines, line = [], ""
    for text in texts:
        if line and len(indent) + 2 + len(line) + len(text) + 3 > _INLINE_WIDTH:
            lines.append(line)
            line = ""
        line += (", " if line else "") + text
    lines.append(line)
    inner = indent + "  "
    return "[\n" + ",\n".join(inner + ln for ln in lines) + "\n" + indent + "]"


def _compact(value: Any, indent: str) -> str:
    inner = indent + "  "
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = [f"{inner}{json.dumps(str(k))}: {_compact(v, inner)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + indent + "}"
    if isinstance(value, list):
        if _is_flat(value):
            return _flat_lines(value, indent)
        return "[\n" + ",\n".join(inner + _compact(v, inner) for v in value) + "\n" + indent + "]"
    return json.dumps(value)


def compact_json(obj: Any) -> str:
    """``obj`` as JSON text without float noise (floats rounded to 1e-9, ``-0.525`` not
    ``-0.5249999999999999``) and compact: objects indented by two spaces, a list of
    numbers (a point) on one line, a list of points one point per line, long lists of
    numbers wrapped at about 100 characters.  Non-finite floats become ``null``
    (:func:`to_jsonable`).  Ends with a newline."""
    return _compact(_round_floats(to_jsonable(obj)), "") + "\n"


def atomic_write_compact_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write :func:`compact_json` of ``obj`` to ``path`` atomically (serialised first, so
    a serialisation error writes nothing)."""
    return atomic_write_text(path, compact_json(obj))
