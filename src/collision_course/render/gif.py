"""A GIF written frame by frame: memory stays at one frame however long the run.

Pillow's `save(save_all=True)` keeps every frame until the end (3,000 frames at 640x640
would be 1.2 GB even as palette images), so this writer emits the GIF89a blocks itself and
lets Pillow's GIF encoder compress each frame (`GifImagePlugin.getdata`). Every frame is
quantised to the one palette of `Style.palette()`, and only the rectangle that changed since
the previous frame is stored.
"""
from __future__ import annotations

import os
import struct
from pathlib import Path

import numpy as np
from PIL import GifImagePlugin, Image

from .canvas import Color
from .pygame_canvas import surface_bytes

MIN_DELAY_CS = 2        # browsers play shorter delays as 10 cs


def palette_image(colors: list[Color]) -> Image.Image:
    flat = [c for rgb in colors for c in rgb]
    flat += flat[-3:] * (256 - len(colors))
    img = Image.new("P", (1, 1))
    img.putpalette(flat)
    return img


class GifWriter:
    def __init__(self, path: str | Path, size: tuple[int, int], fps: float, palette: list[Color],
                 loop: int = 0, hold_last_ms: int = 1500):
        self.path = Path(path)
        self.size = size
        self.frame_ms = 1000.0 / fps
        self.hold_last_ms = hold_last_ms
        self.frames = 0
        self._palette = palette_image(palette)
        self._tmp = self.path.with_name(f".{self.path.name}.part")
        self._fh = open(self._tmp, "wb")
        self._fh.write(self._header(loop))
        self._prev: np.ndarray | None = None
        self._pending: tuple[Image.Image, tuple[int, int]] | None = None
        self._ideal_ms = 0.0
        self._written_cs = 0

    def _header(self, loop: int) -> bytes:
        w, h = self.size
        flat = (self._palette.getpalette() or [])[: 768]
        flat += [0] * (768 - len(flat))
        screen = b"GIF89a" + struct.pack("<HHBBB", w, h, 0xF7, 0, 0)   # 256-colour global table
        netscape = b"!\xff\x0bNETSCAPE2.0\x03\x01" + struct.pack("<H", loop) + b"\x00"
        return screen + bytes(flat) + netscape

    def add(self, surface, previous_ms: float | None = None) -> None:
        """Quantise and queue one frame; the queued one before it is written now.

        `previous_ms` is how long the previous frame was on screen (the viewer records real
        time); by default every frame lasts 1/fps.
        """
        if surface.get_size() != self.size:
            raise ValueError(f"frame size {surface.get_size()} differs from the GIF's {self.size}")
        raw, mode = surface_bytes(surface)
        rgb = Image.frombuffer("RGB", self.size, raw, "raw", mode, 0, 1)
        indexed = rgb.quantize(palette=self._palette, dither=Image.Dither.NONE)
        if self._pending is not None:
            self._flush_pending(self._next_delay_cs(previous_ms))
        self._pending = self._changed_part(indexed)
        self.frames += 1

    def _changed_part(self, indexed: Image.Image) -> tuple[Image.Image, tuple[int, int]]:
        cur = np.asarray(indexed)
        prev, self._prev = self._prev, cur
        if prev is None:
            return indexed, (0, 0)
        diff = cur != prev
        rows, cols = np.flatnonzero(diff.any(axis=1)), np.flatnonzero(diff.any(axis=0))
        if len(rows) == 0:
            return indexed.crop((0, 0, 1, 1)), (0, 0)
        box = (int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1)
        return indexed.crop(box), box[:2]

    def _next_delay_cs(self, ms: float | None = None) -> int:
        """Delays in whole centiseconds whose sum tracks the ideal time (no drift at 30 fps)."""
        self._ideal_ms += self.frame_ms if ms is None else ms
        return max(MIN_DELAY_CS, int(round(self._ideal_ms / 10)) - self._written_cs)

    def _flush_pending(self, delay_cs: int) -> None:
        assert self._pending is not None
        img, offset = self._pending
        for chunk in GifImagePlugin.getdata(img, offset, duration=delay_cs * 10):
            self._fh.write(chunk)
        self._written_cs += delay_cs
        self._pending = None

    def close(self) -> None:
        """Write the last frame (held a little so a looping GIF shows where it ended)."""
        if self._fh.closed:
            return
        if self._pending is not None:
            self._flush_pending(max(self._next_delay_cs(), int(round(self.hold_last_ms / 10))))
        self._fh.write(b";")
        self._fh.close()
        os.replace(self._tmp, self.path)
