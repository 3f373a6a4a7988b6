"""The pygame-ce backend of the canvas: anti-aliased pygame.draw shapes and TrueType text.

Text is DejaVu Sans, the TrueType face matplotlib (a dependency) ships, found on disk without
importing matplotlib; pygame's bundled freesansbold is the fallback. Both are files installed
with the package, so frames look the same on every machine and nothing is downloaded.

Text is the slow part of a frame, so rendered strings are cached (robot ids and legend words
repeat every frame; only the HUD's numbers change).
"""
from __future__ import annotations

import importlib.util
import math
import os
from collections import OrderedDict
from collections.abc import Sequence
from functools import lru_cache

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
import pygame  # noqa: E402

from .canvas import Color, Point, anchored  # noqa: E402

TEXT_CACHE = 2048
_fonts: dict[int, pygame.font.Font] = {}


@lru_cache(maxsize=1)
def font_path() -> str | None:
    """DejaVu Sans from matplotlib's data folder, or None for pygame's default face."""
    spec = importlib.util.find_spec("matplotlib")
    for root in (spec.submodule_search_locations or []) if spec else []:
        path = os.path.join(root, "mpl-data", "fonts", "ttf", "DejaVuSans.ttf")
        if os.path.isfile(path):
            return path
    return None


def font(size: int) -> pygame.font.Font:
    """The frame's TrueType face at `size` pixels, cached per size."""
    if not pygame.font.get_init():
        pygame.font.init()
    if size not in _fonts:
        _fonts[size] = pygame.font.Font(font_path(), size)
    return _fonts[size]


def new_surface(size: tuple[int, int]) -> pygame.Surface:
    """An off-screen 32-bit frame; needs no display, so it works headless."""
    return pygame.Surface(size, 0, 32)


class PygameCanvas:
    def __init__(self, surface: pygame.Surface):
        self.surface = surface
        self._texts: OrderedDict[tuple, pygame.Surface] = OrderedDict()

    @property
    def size(self) -> tuple[int, int]:
        return self.surface.get_size()

    def fill(self, color: Color) -> None:
        self.surface.fill(color)

    def circle(self, center: Point, radius: float, color: Color, width: int = 0) -> None:
        if radius < 1:
            pygame.draw.circle(self.surface, color, center, max(radius, 0.5), width)
        elif width and width >= radius:
            pygame.draw.aacircle(self.surface, color, center, radius)
        else:
            pygame.draw.aacircle(self.surface, color, center, radius, width)

    def line(self, a: Point, b: Point, color: Color, width: int = 1) -> None:
        if width <= 1:
            pygame.draw.aaline(self.surface, color, a, b)
        else:
            pygame.draw.aaline(self.surface, color, a, b, width)

    def polyline(self, points: Sequence[Point], color: Color, width: int = 1) -> None:
        if len(points) < 2:
            return
        if width <= 1:
            pygame.draw.aalines(self.surface, color, False, points)
        else:
            for a, b in zip(points, points[1:]):
                if math.dist(a, b) > 0.01:
                    pygame.draw.aaline(self.surface, color, a, b, width)

    def polygon(self, points: Sequence[Point], color: Color, width: int = 0) -> None:
        if width == 0:
            pygame.draw.polygon(self.surface, color, points)
            pygame.draw.aalines(self.surface, color, True, points)
        elif width == 1:
            pygame.draw.aalines(self.surface, color, True, points)
        else:
            pygame.draw.polygon(self.surface, color, points, width)

    def text(self, pos: Point, text: str, color: Color, size: int, anchor: str = "topleft") -> None:
        img = self._rendered(text, color, size)
        self.surface.blit(img, anchored(pos, img.get_width(), img.get_height(), anchor))

    def text_size(self, text: str, size: int) -> tuple[int, int]:
        return font(size).size(text)

    def _rendered(self, text: str, color: Color, size: int) -> pygame.Surface:
        key = (text, tuple(color), size)
        img = self._texts.get(key)
        if img is None:
            img = font(size).render(text, True, color)
            self._texts[key] = img
            if len(self._texts) > TEXT_CACHE:
                self._texts.popitem(last=False)
        else:
            self._texts.move_to_end(key)
        return img


def surface_bytes(surface: pygame.Surface) -> tuple[bytes, str]:
    """The frame's pixels and their layout ("BGRX" or "RGBX"), without a per-pixel conversion.

    Reading the buffer directly saves pygame.image.tobytes' conversion pass (NOTES.md).
    """
    w, h = surface.get_size()
    masks = surface.get_masks()[:3]
    if surface.get_bitsize() == 32 and surface.get_pitch() == 4 * w:
        if masks == (0xFF0000, 0xFF00, 0xFF):
            return surface.get_buffer().raw, "BGRX"
        if masks == (0xFF, 0xFF00, 0xFF0000):
            return surface.get_buffer().raw, "RGBX"
    return pygame.image.tobytes(surface, "RGBX"), "RGBX"
