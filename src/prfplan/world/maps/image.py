"""Image maps: PGM (parsed here, header checked before allocation), anything else via Pillow,
map_server's channel-average shade, and :func:`load_image_map` (dark = occupied)."""

from __future__ import annotations

import re
from io import BytesIO
from pathlib import Path

import numpy as np

from prfplan.errors import ConfigError
from prfplan.world.maps.occupancy import (
    OccupancyMap,
    _check_size,
    _one_line,
    _read_bytes,
)

_PGM_TOKEN = re.compile(rb"(?:\s|#[^\n\r]*)*([^\s#]+)")


def _parse_pgm(path: Path, data: bytes, max_cells: int | None) -> tuple[np.ndarray, int]:
    """Decode a PGM (``P5`` binary 8/16-bit or ``P2`` ASCII) -> ``(array [H, W] top row
    first, maxval)``.  The header is validated (and the size limit checked) first."""
    file = str(path)
    magic = data[:2]
    if magic not in (b"P5", b"P2"):
        raise ConfigError(
            file, "magic number", "a PGM header 'P5' (binary) or 'P2' (ASCII)", repr(magic)
        )
    pos = 2
    header = []
    for name in ("width", "height", "maxval"):
        m = _PGM_TOKEN.match(data, pos)
        if m is None:
            raise ConfigError(
                file, f"PGM header {name}", "an integer", "end of file (truncated header)"
            )
        token = m.group(1)
        if not token.isdigit():
            raise ConfigError(file, f"PGM header {name}", "an integer", repr(token[:20]))
        header.append(int(token))
        pos = m.end()
    width, height, maxval = header
    if not 1 <= maxval <= 65535:
        raise ConfigError(file, "PGM header maxval", "an integer in 1..65535", maxval)
    _check_size(file, "PGM header width x height", width, height, max_cells)
    count = width * height
    if magic == b"P5":
        if pos >= len(data) or data[pos : pos + 1] not in b" \t\r\n":
            raise ConfigError(
                file,
                "PGM header",
                "one whitespace byte before the pixels",
                "end of file" if pos >= len(data) else repr(data[pos : pos + 1]),
            )
        pos += 1
        dtype = np.dtype(np.uint8) if maxval < 256 else np.dtype(">u2")
        need = count * dtype.itemsize
        have = len(data) - pos
        if have < need:
            raise ConfigError(
                file,
                "PGM pixels",
                f"{need} bytes for {width} x {height} pixels",
                f"{have} bytes (truncated file)",
            )
        pixels = np.frombuffer(data, dtype=dtype, count=count, offset=pos)
    else:
        body = re.sub(rb"#[^\n\r]*", b" ", data[pos:])
        tokens = body.split()
        if len(tokens) < count:
            raise ConfigError(
                file,
                "PGM pixels",
                f"{count} values for {width} x {height} pixels",
                f"{len(tokens)} values (truncated file)",
            )
        try:
            pixels = np.array([int(t) for t in tokens[:count]], dtype=np.int64)
        except ValueError:
            raise ConfigError(
                file, "PGM pixels", "decimal integers", "a non-integer value"
            ) from None
    if int(pixels.max()) > maxval:
        raise ConfigError(file, "PGM pixels", f"values <= maxval {maxval}", int(pixels.max()))
    return pixels.reshape(height, width), maxval


def _load_image(path: Path, max_cells: int | None) -> tuple[np.ndarray, np.ndarray | None, int]:
    """``(colour [H, W, C] top row first, alpha [H, W] or None, maxval)`` of an image file.

    PGM is parsed here (header checked before allocation); anything else goes through Pillow
    (``Image.open`` reads only the header, so the size is checked before decoding)."""
    file = str(path)
    data = _read_bytes(file, None, path)  # a regular file of at most MAX_MAP_BYTES
    if path.suffix.lower() == ".pgm" or data[:2] in (b"P2", b"P5"):
        pixels, maxval = _parse_pgm(path, data, max_cells)
        return pixels[:, :, None], None, maxval

    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(BytesIO(data)) as im:
            width, height = im.size
            _check_size(file, "image width x height", width, height, max_cells)
            im.load()
            mode = im.mode
            image: Image.Image = im
            if mode == "P" or mode == "PA":
                image = im.convert("RGBA" if ("transparency" in im.info or mode == "PA") else "RGB")
            elif mode in ("1", "CMYK", "YCbCr", "LAB", "HSV"):
                image = im.convert("RGB" if mode != "1" else "L")
            mode = image.mode
            arr = np.asarray(image)
    except ConfigError:
        raise
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError) as exc:
        raise ConfigError(
            file, "image", "an image Pillow can decode (PNG, PGM, JPEG, ...)", _one_line(exc)
        ) from None
    if mode in ("I;16", "I;16B", "I;16L", "I"):
        return arr.astype(np.int64)[:, :, None], None, 65535
    if mode == "F":
        return np.clip(arr, 0.0, 255.0)[:, :, None], None, 255
    if arr.ndim == 2:
        return arr[:, :, None], None, 255
    if mode in ("LA", "RGBA"):
        return arr[:, :, :-1], arr[:, :, -1], 255
    return arr, None, 255


def _shade(
    colour: np.ndarray, alpha: np.ndarray | None, maxval: int, with_alpha: bool
) -> np.ndarray:
    """map_server's channel average on the 0..255 scale, float64 [H, W]."""
    if colour.shape[2] == 1 and (alpha is None or not with_alpha):
        v = colour[:, :, 0].astype(np.float64)
    else:
        total = colour.sum(axis=2, dtype=np.float64)
        n = colour.shape[2]
        if alpha is not None and with_alpha:
            total += alpha
            n += 1
        v = total / n
    if maxval != 255:
        v *= 255.0 / maxval
    return v


def load_image_map(
    path,
    resolution: float = 1.0,
    origin=(0.0, 0.0),
    threshold: float = 0.5,
    *,
    negate: bool = False,
    max_cells: int | None = None,
) -> OccupancyMap:
    """A plain image as a map: **dark = occupied**.

    A pixel is occupied iff ``(255 - v) / 255 > threshold`` (``v`` = mean of its colour
    channels, alpha ignored; ``negate`` flips dark/light).  No unknown cells.  The top image
    row becomes the highest row.  ``origin`` is the world position of the **centre** of the
    lower-left pixel (our node convention, not ROS's corner).
    """
    p = Path(path)
    file = str(p)
    try:
        threshold = float(threshold)
    except (TypeError, ValueError):
        raise ConfigError(file, "threshold", "a number in [0, 1]", threshold) from None
    if not 0.0 <= threshold <= 1.0:
        raise ConfigError(file, "threshold", "a number in [0, 1]", threshold)
    colour, alpha, maxval = _load_image(p, max_cells)
    v = _shade(colour, alpha, maxval, with_alpha=False)
    darkness = v / 255.0 if negate else (255.0 - v) / 255.0
    occupied = (darkness > threshold)[::-1]
    return OccupancyMap(
        occupied=occupied,
        resolution=resolution,
        origin=origin,
        unknown=np.zeros_like(occupied),
        source=file,
        kind="image",
    )
