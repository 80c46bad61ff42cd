"""Animation writers by file suffix (:data:`ANIMATION_WRITERS`): GIF (Pillow), MP4 (ffmpeg).

A writer has ``needs_palette`` and ``append(rgb)``, ``finish(fh)``, ``abort()``; a palette
writer also ``set_palette(samples)`` (and writes to an open file), a streaming one
``open(path, size)``.  Pillow and imageio-ffmpeg are imported when a file is written.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from prfplan.errors import InputError

__all__ = ["ANIMATION_WRITERS", "FfmpegMp4", "PillowGif"]


class PillowGif:
    """GIF via Pillow: frames quantised to ONE palette (no flicker, small deltas)."""

    needs_palette = True

    def __init__(self, fps: float):
        self.duration = max(10, int(round(1000.0 / fps)))  # ms; GIF stores centiseconds
        self.frames: list = []
        self.palette: Any = None

    def set_palette(self, samples: list[np.ndarray]) -> None:
        from PIL import Image

        mosaic = Image.fromarray(np.concatenate(samples, axis=0))
        self.palette = mosaic.quantize(colors=256, method=Image.Quantize.MEDIANCUT)

    def append(self, rgb: np.ndarray) -> None:
        from PIL import Image

        im = Image.fromarray(rgb)
        if self.palette is None:
            self.set_palette([rgb])
        self.frames.append(im.quantize(palette=self.palette, dither=Image.Dither.NONE))

    def finish(self, fh) -> None:
        first, rest = self.frames[0], self.frames[1:]
        first.save(fh, format="GIF", save_all=True, append_images=rest,
                   duration=self.duration, loop=0, optimize=False, disposal=1)

    def abort(self) -> None:
        self.frames.clear()


class FfmpegMp4:
    """H.264 MP4 (yuv420p) via imageio-ffmpeg's bundled ffmpeg, streamed frame by frame."""

    needs_palette = False

    def __init__(self, fps: float):
        self.fps = fps
        self.gen: Any = None

    def open(self, path: str, size: tuple[int, int]) -> None:
        try:
            import imageio_ffmpeg

            imageio_ffmpeg.get_ffmpeg_exe()
        except (ImportError, RuntimeError) as exc:
            raise InputError(f"{path}: writing .mp4 needs the imageio-ffmpeg package and its "
                             f"ffmpeg binary (pip install imageio-ffmpeg); found: {exc}") from None
        self.gen = imageio_ffmpeg.write_frames(
            path, size, fps=self.fps, codec="libx264", pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p", quality=8, macro_block_size=16, ffmpeg_log_level="error",
            output_params=["-f", "mp4", "-movflags", "+faststart"])
        self.gen.send(None)

    def append(self, rgb: np.ndarray) -> None:
        self.gen.send(np.ascontiguousarray(rgb))

    def finish(self, fh) -> None:
        self.gen.close()
        self.gen = None

    def abort(self) -> None:
        if self.gen is not None:
            try:
                self.gen.close()
            except Exception:  # noqa: BLE001 - the original error matters, not this one
                pass
            self.gen = None


#: file suffix -> writer class (``needs_palette``, ``append(rgb)``, ``finish``, ``abort``)
ANIMATION_WRITERS: dict[str, type] = {".gif": PillowGif, ".mp4": FfmpegMp4}

