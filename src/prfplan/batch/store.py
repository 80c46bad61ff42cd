"""The results store: a Parquet dataset directory written one whole part file at a time.

``--out RESULTS.parquet`` is a directory of part files ``part-*.parquet``, one per finished
chunk, each written to a hidden temporary sibling and renamed into place
(:func:`prfplan.io.atomic_writer`), so an interrupted run leaves only whole parts (a
leftover ``.part-*.tmp`` is ignored by every Parquet reader and removed by the next run).
A part's name is a hash of the identities of its queries (:func:`part_name`): a chunk
written twice (a worker that wrote its part and died before it could say so, its chunk
then planned again elsewhere) replaces its own part instead of adding a second copy.
pyarrow, pandas, polars and DuckDB read the directory as one table
(``pyarrow.parquet.read_table("RESULTS.parquet")``).  Queries already stored, by their
identity ``(source, index)``, are skipped on the next run: no query is lost or repeated.
The run's settings are kept in ``_batch.json`` beside the parts; resuming with other
settings is refused (the rows would not be comparable).  ``_batch.id`` holds a random
identity of the store: a worker writes parts into the directory only if it finds the same
identity there (:meth:`ResultStore.writable_by_worker`), so a worker on another machine
never writes into a different directory that merely has the same path.
"""

from __future__ import annotations

import hashlib
import json
import os
import uuid
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from prfplan.errors import ConfigError, InputError
from prfplan.io import atomic_write_text, atomic_writer

__all__ = ["COLUMNS", "ResultStore", "part_name"]

#: (name, pyarrow type name) of every column, in order; the SPEC columns come first
COLUMNS: tuple[tuple[str, str], ...] = (
    ("map", "string"), ("index", "int64"),
    ("sx", "float64"), ("sy", "float64"), ("gx", "float64"), ("gy", "float64"),
    ("status", "string"), ("curve_length", "float64"), ("optimal", "float64"),
    ("plan_seconds", "float64"), ("legs", "int64"), ("error", "string"),
    ("exact", "float64"), ("radius", "float64"), ("source", "string"),
    ("map_path", "string"), ("worker", "string"),
)
SETTINGS_FILE = "_batch.json"
ID_FILE = "_batch.id"
PART_GLOB = "part-*.parquet"


def part_name(keys: Iterable[tuple[str, int]]) -> str:
    """The part file name of the chunk of queries ``keys`` (``(source, index)``): the same
    for the same queries in any order, whichever process writes it."""
    digest = hashlib.sha256()
    for source, index in sorted(keys):
        digest.update(f"{index}\0{source}\n".encode())
    return f"part-{digest.hexdigest()[:32]}.parquet"


def _schema() -> Any:
    import pyarrow as pa  # type: ignore[import-untyped]

    return pa.schema([(name, getattr(pa, kind)()) for name, kind in COLUMNS])


class ResultStore:
    """The dataset directory ``path`` (created on :meth:`open`)."""

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)

    def parts(self) -> list[Path]:
        return sorted(self.path.glob(PART_GLOB)) if self.path.is_dir() else []

    def open(self, settings: dict[str, Any]) -> None:
        """Create the directory (its parent must exist), or check that an existing one is
        a results store of the same ``settings``; remove leftover temporary files."""
        if self.path.exists() and not self.path.is_dir():
            raise InputError(f"--out: expected a results directory (a Parquet dataset), "
                             f"found the file {self.path}")
        if not self.path.parent.resolve().is_dir():
            raise InputError(f"--out: expected a path in an existing directory, found "
                             f"{self.path}")
        self.path.mkdir(exist_ok=True)
        settings_path = self.path / SETTINGS_FILE
        if settings_path.is_file():
            stored = self._stored_settings(settings_path)
            if stored != settings:
                changed = sorted(k for k in set(stored) | set(settings)
                                 if stored.get(k) != settings.get(k))
                raise InputError(
                    f"--out {self.path}: expected the settings of the stored results to "
                    f"resume, found other values of {', '.join(changed)} (stored: "
                    + ", ".join(f"{k}={stored.get(k)!r}" for k in changed)
                    + "); use another --out")
        elif self.parts():
            raise InputError(f"--out {self.path}: expected a prfplan batch directory, found "
                             f"part files without {SETTINGS_FILE}")
        else:
            atomic_write_text(settings_path, json.dumps(settings, indent=2) + "\n")
        if not (self.path / ID_FILE).is_file():  # new, or a store of an older version
            atomic_write_text(self.path / ID_FILE, uuid.uuid4().hex + "\n")
        for tmp in self.path.glob(".part-*.tmp"):
            tmp.unlink(missing_ok=True)

    def identity(self) -> str:
        """The random identity of this store (``_batch.id``; after :meth:`open`)."""
        return (self.path / ID_FILE).read_text(encoding="utf-8").strip()

    def writable_by_worker(self, identity: str) -> bool:
        """True if this process sees the store of ``identity`` at this path (a worker on
        the same or a shared file system) and can write parts there."""
        try:
            found = (self.path / ID_FILE).read_text(encoding="utf-8").strip()
        except (OSError, UnicodeError):
            return False
        return found == identity and os.access(self.path, os.W_OK)

    @staticmethod
    def _stored_settings(path: Path) -> dict[str, Any]:
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ConfigError(str(path), "file", "the JSON settings of a batch run",
                              str(exc)) from None
        if not isinstance(doc, dict):
            raise ConfigError(str(path), "file", "a JSON object", type(doc).__name__)
        return doc

    def read(self, columns: Sequence[str] | None = None) -> Any:
        """Every stored row as one ``pyarrow.Table`` (``columns`` only, when given)."""
        import pyarrow as pa
        import pyarrow.parquet as pq  # type: ignore[import-untyped]

        schema = _schema()
        if columns is not None:
            schema = pa.schema([schema.field(c) for c in columns])
        tables = []
        for part in self.parts():
            try:
                tables.append(pq.read_table(part, columns=list(schema.names), schema=schema))
            except (OSError, ValueError, pa.ArrowException) as exc:
                raise ConfigError(str(part), "file", "a Parquet part of a batch run",
                                  " ".join(str(exc).split())) from None
        return pa.concat_tables(tables) if tables else schema.empty_table()

    def done_keys(self) -> set[tuple[str, int]]:
        """The identities ``(source, index)`` of the stored rows."""
        table = self.read(["source", "index"])
        return set(zip(table.column("source").to_pylist(), table.column("index").to_pylist(),
                       strict=True))

    def write_part(self, rows: Sequence[dict[str, Any]]) -> Path:
        """Write ``rows`` as the part of their queries (:func:`part_name`), whole or not at
        all; a part of the same queries is replaced."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pylist(list(rows), schema=_schema())
        target = self.path / part_name((r["source"], r["index"]) for r in rows)
        with atomic_writer(target) as handle:
            pq.write_table(table, handle)
        return target
