"""MP4 through the ffmpeg binary that imageio-ffmpeg ships (no system ffmpeg needed).

imageio-ffmpeg is the optional `video` extra (its binary is most of an install's size), so it
is imported only here, and `require_video()` turns its absence into one line before a run.

Frames are piped to ffmpeg as they are drawn, so memory stays at one frame. The file is
written under a temporary name and renamed on close, so a half-written video never carries
the final name.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from ..errors import UserError
from .pygame_canvas import surface_bytes

PIX_FMT = {"BGRX": "bgr0", "RGBX": "rgb0"}
INSTALL_HINT = "pip install 'collision-course[video]'"


def require_video() -> Any:
    """imageio_ffmpeg, or a UserError naming the extra that brings it."""
    try:
        import imageio_ffmpeg
    except ImportError:
        raise UserError(f"--mp4 needs the optional video support, which is not installed: {INSTALL_HINT}") from None
    return imageio_ffmpeg


class Mp4Writer:
    def __init__(self, path: str | Path, size: tuple[int, int], fps: float):
        if size[0] % 2 or size[1] % 2:
            raise UserError(f"--mp4 needs an even width and height, got --size {size[0]}x{size[1]}")
        self.path = Path(path)
        self.size, self.fps = size, fps
        self.frames = 0
        self._tmp = self.path.with_name(f".{self.path.stem}.part{self.path.suffix or '.mp4'}")
        self._gen: Any = None         # imageio-ffmpeg's frame generator, started by the first frame
        self._layout: str | None = None

    def _start(self, layout: str) -> None:
        self._layout = layout
        self._gen = require_video().write_frames(
            str(self._tmp), self.size, fps=self.fps, pix_fmt_in=PIX_FMT[layout], pix_fmt_out="yuv420p",
            codec="libx264", macro_block_size=1, ffmpeg_log_level="error", quality=7,
            output_params=["-preset", "veryfast"])   # 2-3x the default preset's speed, same look
        self._gen.send(None)

    def add(self, surface) -> None:
        raw, layout = surface_bytes(surface)
        if self._gen is None:
            self._start(layout)
        elif layout != self._layout:
            raise ValueError("frames changed pixel layout mid-video")
        self._gen.send(raw)
        self.frames += 1

    def close(self) -> None:
        if self._gen is None:
            return
        gen, self._gen = self._gen, None
        gen.close()
        os.replace(self._tmp, self.path)
