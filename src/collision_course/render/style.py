"""Colours and sizes of a frame, and the fixed palette every GIF frame is quantised to.

Every colour `draw_frame` can produce is listed by `Style.palette()`, so a GIF can use one
shared 256-colour palette from the first frame on: a contact flash that appears only at
frame 900 still has its exact red.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .canvas import Color, rgb

# Priority ramp (ColorBrewer "Blues"-like): light for low priority, dark for high.
PRIORITY_RAMP: tuple[Color, ...] = ((158, 202, 225), (107, 174, 214), (66, 146, 198),
                                    (33, 113, 181), (8, 81, 156), (8, 48, 107))
# Warning lines by time to contact: (upper bound in s, colour, legend text).
TTC_BANDS: tuple[tuple[float, Color, str], ...] = (
    (1.0, (214, 39, 40), "ttc < 1 s"),
    (2.0, (255, 127, 14), "1-2 s"),
    (float("inf"), (188, 189, 34), "> 2 s"),
)
TRAIL_FADE = (0.3, 0.5, 0.7, 0.9)   # oldest to newest quarter of a trail


def blend(a: Color, b: Color, f: float) -> Color:
    """f of colour a over colour b."""
    return rgb([round(f * x + (1 - f) * y) for x, y in zip(a, b)])


@dataclass(frozen=True)
class Style:
    paper: Color = (236, 236, 232)         # outside the world bounds
    ground: Color = (255, 255, 255)        # inside the world bounds
    ink: Color = (30, 30, 30)
    muted: Color = (110, 110, 110)
    panel: Color = (246, 246, 243)
    bounds: Color = (60, 60, 60)
    wall: Color = (125, 125, 125)
    obstacle: Color = (150, 150, 150)
    obstacle_edge: Color = (40, 40, 40)
    slow: Color = (230, 145, 0)
    speed_up: Color = (44, 160, 44)
    turn: Color = (200, 60, 200)
    contact: Color = (235, 0, 0)
    select: Color = (0, 0, 0)
    unknown_ttc: Color = (170, 170, 170)
    trail_seconds: float = 4.0
    flash_seconds: float = 0.5

    def priority_colors(self, priority: np.ndarray) -> list[Color]:
        """Robots' fill colours: rank of each priority among the distinct ones, on the ramp."""
        levels = np.unique(priority)
        if len(levels) <= 1:
            return [PRIORITY_RAMP[2]] * len(priority)
        rank = np.searchsorted(levels, priority) / (len(levels) - 1)
        idx = np.rint(rank * (len(PRIORITY_RAMP) - 1)).astype(int)
        return [PRIORITY_RAMP[k] for k in idx]

    def ttc_color(self, ttc: float) -> Color:
        if not np.isfinite(ttc):
            return self.unknown_ttc
        for upper, color, _ in TTC_BANDS:
            if ttc < upper:
                return color
        return TTC_BANDS[-1][1]

    def trail_colors(self, color: Color) -> list[Color]:
        """A trail is the body's colour a little darker (pale robots leave visible trails), fading."""
        deep = blend(color, self.ink, 0.7)
        return [blend(deep, self.ground, f) for f in TRAIL_FADE]

    def font_sizes(self, size: tuple[int, int]) -> dict[str, int]:
        """Text sizes that stay legible at 480 px and do not shout at 1080 px."""
        base = int(np.clip(min(size) / 30, 15, 26))
        return {"hud": base, "legend": max(13, base - 2), "label": max(12, base - 3)}

    def palette(self) -> list[Color]:
        """Every colour a frame can contain, then a grey ramp for antialiased text edges."""
        named = [v for v in vars(self).values() if isinstance(v, tuple)]
        ramp = list(PRIORITY_RAMP) + [c for r in PRIORITY_RAMP for c in self.trail_colors(r)]
        fades = [c for o in (self.obstacle, self.wall) for c in self.trail_colors(o)]
        ttc = [c for _, c, _ in TTC_BANDS]
        greys = [(g, g, g) for g in range(0, 256, 8)] + [(255, 255, 255)]
        text_edges = [blend(fg, bg, f / 10) for fg in (self.ink, self.muted, self.contact)
                      for bg in (self.ground, self.panel, self.paper) for f in range(1, 10)]
        seen: dict[Color, None] = {}
        for c in named + ramp + fades + ttc + text_edges + greys:
            seen.setdefault(rgb(c), None)
        return list(seen)[:256]
