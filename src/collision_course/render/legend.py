"""The legend band under the world: a swatch and a word for every mark a frame can show.

Items flow left to right and wrap, so the band is one row on a wide frame and two or three
at 480 px; `legend_height` lets the layout reserve exactly the rows it will use.
"""
from __future__ import annotations

import numpy as np

from .canvas import Canvas
from .style import PRIORITY_RAMP, TTC_BANDS, Style

SWATCH = 14
GAP = 14


def legend_items(frame, layers, style: Style) -> list[tuple[str, tuple, str]]:
    """(swatch kind, colour, text), only for what this run can show."""
    facts = frame.facts
    items = []
    if len(np.unique(facts.priority)) > 1:
        items += [("disc", PRIORITY_RAMP[0], "low priority"), ("disc", PRIORITY_RAMP[-1], "high priority")]
    else:
        items.append(("disc", PRIORITY_RAMP[2], "robot"))
    if len(facts.ids) > facts.n_robots:
        items.append(("obstacle", style.obstacle, "obstacle"))
    if not np.isnan(facts.goals[:, 0]).all():
        items.append(("cross", style.ink, "goal"))
    if layers.los:
        items += [("line", color, text) for _, color, text in TTC_BANDS]
    items += [("ring", style.slow, "slowing"), ("ring", style.speed_up, "faster"),
              ("ring", style.turn, "turning"), ("flash", style.contact, "contact")]
    return items


def _rows(canvas: Canvas, items, font: int) -> list[list[tuple[float, tuple]]]:
    """Items placed in rows that fit the canvas width: [(x, item), ...] per row."""
    width = canvas.size[0]
    rows: list[list[tuple[float, tuple]]] = []
    row: list[tuple[float, tuple]] = []
    x = 8.0
    for item in items:
        w = SWATCH + 4 + canvas.text_size(item[2], font)[0]
        if row and x + w > width - 8:
            rows.append(row)
            row, x = [], 8.0
        row.append((x, item))
        x += w + GAP
    if row:
        rows.append(row)
    return rows


def legend_height(canvas: Canvas, frame, layers, style: Style) -> int:
    font = style.font_sizes(canvas.size)["legend"]
    return len(_rows(canvas, legend_items(frame, layers, style), font)) * (font + 6) + 8


def draw_legend(canvas: Canvas, frame, layers, style: Style) -> None:
    font = style.font_sizes(canvas.size)["legend"]
    w, h = canvas.size
    top = h - legend_height(canvas, frame, layers, style)
    canvas.polygon([(0, top), (w, top), (w, h), (0, h)], style.panel)
    canvas.line((0, top), (w, top), style.bounds, 1)
    for r, row in enumerate(_rows(canvas, legend_items(frame, layers, style), font)):
        y = top + 4 + r * (font + 6)
        for x, (kind, color, text) in row:
            draw_swatch(canvas, kind, color, x, y + font / 2, style)
            canvas.text((x + SWATCH + 4, y + font / 2), text, style.ink, font, "midleft")


def draw_swatch(canvas: Canvas, kind: str, color, x: float, cy: float, style: Style) -> None:
    cx, r = x + SWATCH / 2, SWATCH / 2 - 1
    if kind == "disc":
        canvas.circle((cx, cy), r, color)
        canvas.circle((cx, cy), r, style.ink, 1)
    elif kind == "obstacle":
        canvas.circle((cx, cy), r, color)
        canvas.circle((cx, cy), r, style.obstacle_edge, 3)
    elif kind == "cross":
        canvas.line((cx - 4, cy - 4), (cx + 4, cy + 4), color, 2)
        canvas.line((cx - 4, cy + 4), (cx + 4, cy - 4), color, 2)
    elif kind == "line":
        canvas.line((x, cy), (x + SWATCH, cy), color, 3)
    elif kind == "ring":
        canvas.circle((cx, cy), r, color, 2)
    elif kind == "flash":
        canvas.circle((cx, cy), r - 1, color, 2)
        canvas.circle((cx, cy), 2, color)
