"""World metres to frame pixels: fit the bounds with a margin, y axis up, zoom and pan.

Screens count y downwards; the world counts it upwards, so every conversion flips y here and
nowhere else. The viewer's zoom and pan are just changes of this transform.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

Rect = tuple[float, float, float, float]   # x, y, width, height in pixels


@dataclass
class View:
    scale: float            # pixels per metre
    ox: float               # pixel x of world x = 0
    oy: float               # pixel y of world y = 0

    @classmethod
    def fit(cls, bounds, rect: Rect, margin: float = 0.04) -> View:
        """Centre `bounds` (xmin, ymin, xmax, ymax) in `rect`, leaving `margin` of it free."""
        xmin, ymin, xmax, ymax = (float(b) for b in bounds)
        rx, ry, rw, rh = rect
        usable_w, usable_h = rw * (1 - 2 * margin), rh * (1 - 2 * margin)
        scale = min(usable_w / max(xmax - xmin, 1e-9), usable_h / max(ymax - ymin, 1e-9))
        cx, cy = (xmin + xmax) / 2, (ymin + ymax) / 2
        return cls(scale, rx + rw / 2 - cx * scale, ry + rh / 2 + cy * scale)

    def to_px(self, xy) -> np.ndarray:
        """(..., 2) world points to pixel points."""
        xy = np.asarray(xy, dtype=float)
        out = np.empty_like(xy)
        out[..., 0] = self.ox + xy[..., 0] * self.scale
        out[..., 1] = self.oy - xy[..., 1] * self.scale
        return out

    def to_world(self, px) -> np.ndarray:
        px = np.asarray(px, dtype=float)
        out = np.empty_like(px)
        out[..., 0] = (px[..., 0] - self.ox) / self.scale
        out[..., 1] = (self.oy - px[..., 1]) / self.scale
        return out

    def zoom_at(self, px, factor: float) -> None:
        """Zoom by `factor` keeping the world point under pixel `px` where it is."""
        wx, wy = self.to_world(px)
        self.scale *= factor
        self.ox = px[0] - wx * self.scale
        self.oy = px[1] + wy * self.scale

    def pan(self, dx: float, dy: float) -> None:
        self.ox += dx
        self.oy += dy


@dataclass(frozen=True)
class Layout:
    """Where the HUD, the world and the legend go in a frame (apart, so text never hides robots)."""

    hud: Rect
    world: Rect
    legend: Rect
    side: bool = False      # HUD and legend in a column on the right instead of bands


def pick(view: View, px, pos: np.ndarray, radius: np.ndarray, slack_px: float = 4.0) -> int | None:
    """Index of the body under pixel `px` (nearest centre within its radius plus slack), or None."""
    if len(pos) == 0:
        return None
    w = view.to_world(np.asarray(px, dtype=float))
    d = np.hypot(pos[:, 0] - w[0], pos[:, 1] - w[1]) - radius
    k = int(np.argmin(d))
    return k if d[k] <= slack_px / view.scale else None
