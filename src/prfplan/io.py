"""Whole-or-nothing file output: write to a temporary sibling, then rename over the target."""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from prfplan.errors import InputError


@contextlib.contextmanager
def atomic_writer(path: str | os.PathLike) -> Iterator[BinaryIO]:
    """Open a temporary file beside ``path`` for binary writing; on success it is synced
    and renamed onto ``path`` (readers see the old file or the whole new one); on any
    error it is removed and the target is left untouched."""
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():
        raise InputError(f"{target}: expected an existing directory {directory}, found none")
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    try:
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
