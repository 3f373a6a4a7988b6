"""Colours and sizes of a frame, and the fixed palette every GIF frame is quantised to.

Robots get a hue per group (a flow, or a robot when there are few), from the Okabe-Ito
palette, which stays distinguishable under the common colour-vision deficiencies. Priority is
not a colour: it is the weight of the robot's dark rim, so a run where every robot has the same
priority still shows its flows apart.

Every colour `draw_frame` can produce is listed by `Style.palette()` (with the in-between
shades that anti-aliased edges and fades produce), so a GIF can use one shared 256-colour
palette from the first frame on: a contact marker that appears only at frame 900 still has its
exact red, and edges stay smooth after quantisation.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .canvas import Color, rgb

# Okabe & Ito (2008), without black (the ink) and vermillion (too near the contact red).
HUES: tuple[Color, ...] = ((0, 114, 178), (230, 159, 0), (0, 158, 115), (204, 121, 167),
                           (86, 180, 233), (240, 228, 66), (150, 100, 60))
# Warning lines by time to contact: (upper bound in s, colour, legend text). Dashed, so they
# never read as trails; the reds deepen as contact nears.
# Hue of each direction sector (counter-clockwise from east): neighbouring sectors differ, and
# opposite sectors (the two sides of a swap, the two flows of a corridor) contrast most.
DIRECTION_ORDER = (0, 2, 5, 1, 3, 4, 6)
TTC_BANDS: tuple[tuple[float, Color, str], ...] = (
    (1.0, (200, 0, 30), "warning, ttc < 1 s"),
    (2.0, (235, 110, 0), "ttc 1-2 s"),
    (float("inf"), (95, 95, 95), "ttc > 2 s"),
)
TRAIL_FADE = (0.2, 0.35, 0.52, 0.72)   # oldest to newest quarter of a trail (share of the hue)
EDGE_SHADES = (0.25, 0.5, 0.75)         # anti-aliased edge blends the palette keeps
CONTACT_FADE = (1.0, 0.7, 0.45, 0.25)   # a contact marker's strength as it ages
RIM_WIDTHS = (1, 2, 3, 4)               # low to high priority
MAX_HUE_GROUPS = len(HUES)


@lru_cache(maxsize=4096)
def blend(a: Color, b: Color, f: float) -> Color:
    """f of colour a over colour b (cached: a frame asks for the same few blends again and again)."""
    return rgb([round(f * x + (1 - f) * y) for x, y in zip(a, b)])


def id_groups(ids) -> list[str]:
    """The name of each id without its trailing number: e07 -> "e", west_3 -> "west"."""
    return [re.sub(r"[_\-]?\d+$", "", str(s)) or str(s) for s in ids]


def robot_groups(ids, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """A group number per robot, for its hue.

    Ids that name their flow (e00.., n00..) group by that name when that gives 2 to 7
    groups; otherwise a run of at most 7 robots gets a hue each; otherwise robots group by
    the direction from start to goal in 7 sectors, so opposing flows differ.
    """
    n = len(ids)
    names = id_groups(ids)
    distinct = list(dict.fromkeys(names))
    if 2 <= len(distinct) <= MAX_HUE_GROUPS and len(distinct) < n:
        return np.array([distinct.index(s) for s in names])
    if n <= MAX_HUE_GROUPS:
        return np.arange(n)
    d = np.asarray(goals, float) - np.asarray(starts, float)
    angle = np.arctan2(d[:, 1], d[:, 0])
    sector = np.floor(((angle + math.pi / MAX_HUE_GROUPS) % (2 * math.pi)) / (2 * math.pi) * MAX_HUE_GROUPS)
    sector = np.where(np.isnan(angle), np.arange(n) % MAX_HUE_GROUPS, sector).astype(int)
    return np.asarray(DIRECTION_ORDER)[sector]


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
    contact: Color = (220, 0, 0)
    select: Color = (0, 0, 0)
    unknown_ttc: Color = (170, 170, 170)
    scan_ray: Color = (205, 222, 240)      # a lidar beam (faint)
    scan_hit: Color = (20, 90, 200)        # where a beam came back
    track: Color = (200, 60, 160)          # a robot's track: outline and velocity tick
    trail_seconds: float = 4.0
    flash_seconds: float = 0.6

    def hue(self, group: int) -> Color:
        return HUES[int(group) % len(HUES)]

    def rim_widths(self, priority: np.ndarray) -> np.ndarray:
        """Rim weight of each robot: the rank of its priority among the run's distinct levels."""
        levels = np.unique(priority)
        if len(levels) <= 1:
            return np.full(len(priority), RIM_WIDTHS[0])
        rank = np.searchsorted(levels, priority) / (len(levels) - 1)
        return np.asarray(RIM_WIDTHS)[np.rint(rank * (len(RIM_WIDTHS) - 1)).astype(int)]

    def ttc_color(self, ttc: float) -> Color:
        if not np.isfinite(ttc):
            return self.unknown_ttc
        for upper, color, _ in TTC_BANDS:
            if ttc < upper:
                return color
        return TTC_BANDS[-1][1]

    def trail_colors(self, color: Color) -> list[Color]:
        """A trail is the body's hue, pale and fading into the ground towards its old end."""
        return [blend(color, self.ground, f) for f in TRAIL_FADE]

    def contact_colors(self) -> list[Color]:
        return [blend(self.contact, self.ground, f) for f in CONTACT_FADE]

    def contact_halo(self, age: float) -> Color:
        return blend(self.contact, self.ground, 0.22 * (1 - age) + 0.06)

    def font_sizes(self, size: tuple[int, int]) -> dict[str, int]:
        """Text sizes that follow the frame's area: 16 px at 640x640, 24 px at 1280x720."""
        base = int(np.clip(math.sqrt(size[0] * size[1]) / 40, 12, 30))
        return {"hud": base, "legend": max(11, round(base * 0.85)), "label": max(10, round(base * 0.75))}

    def min_radius_px(self, size: tuple[int, int]) -> float:
        """Smallest disc a robot is drawn as (bodies smaller than this on screen are enlarged)."""
        return max(4.0, min(size) / 110)

    def palette(self) -> list[Color]:
        """Every colour a frame can contain, then blends for anti-aliased edges and text."""
        named = [v for v in vars(self).values() if isinstance(v, tuple)]
        hues = list(HUES) + [c for h in HUES for c in self.trail_colors(h)]
        ttc = [c for _, c, _ in TTC_BANDS]
        contact = self.contact_colors() + [self.contact_halo(a) for a in (0.0, 0.5, 1.0)]
        backs = (self.ground, self.paper, self.panel)
        edges = [blend(fg, bg, f) for fg in list(HUES) + ttc + [self.ink, self.contact, self.wall]
                 for bg in backs[:1] for f in EDGE_SHADES]
        rims = [blend(self.ink, h, f) for h in HUES for f in (0.5,)]
        text_edges = [blend(fg, bg, f / 6) for fg in (self.ink, self.muted)
                      for bg in backs for f in range(1, 6)]
        greys = [(g, g, g) for g in range(0, 256, 16)] + [(255, 255, 255)]
        seen: dict[Color, None] = {}
        for c in named + hues + ttc + contact + edges + rims + text_edges + greys:
            seen.setdefault(rgb(c), None)
        return list(seen)[:256]
