"""Atomic figure saving: a failed save never leaves a partial (or temporary) file."""

from __future__ import annotations

import os
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from prfplan.errors import InputError
from prfplan.io import atomic_writer
from prfplan.plotting.style import DPI


def save_figure(fig: Figure, path, dpi: int = DPI, **savefig_kwargs) -> Path:
    """Write ``fig`` to ``path`` atomically; the format follows the file suffix.

    The image is written to a temporary file in the same directory and moved into
    place with :func:`os.replace`, so readers see the old file or the whole new one.
    On any error the temporary file is removed and the error propagates (a missing
    directory raises :class:`FileNotFoundError`).  Returns the path written.
    """
    if not isinstance(fig, Figure):
        raise InputError(f"fig: expected a matplotlib Figure, found {type(fig).__name__}")
    target = Path(os.fspath(path))
    fmt = savefig_kwargs.pop("format", None) or (target.suffix[1:].lower() or "png")
    if fig.canvas is None or type(fig.canvas).__name__ == "FigureCanvasBase":
        FigureCanvasAgg(fig)
    if not (target.parent if str(target.parent) else Path(".")).is_dir():
        raise FileNotFoundError(f"{target}: the directory {target.parent} does not exist")
    with atomic_writer(target) as fh:
        fig.savefig(fh, format=fmt, dpi=dpi, **savefig_kwargs)
    return target
