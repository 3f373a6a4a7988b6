"""The legend: a swatch and a few words for every mark a frame can show.

In a band under the world, items flow left to right and wrap (one row on a wide frame, two or
three at 480 px); in the side panel of a wide canvas they stack one per row. `legend_size`
lets the layout reserve exactly the space it will use.
"""
from __future__ import annotations

import math

import numpy as np

from .canvas import Canvas
from .style import HUES, MAX_HUE_GROUPS, TTC_BANDS, Style, id_groups

SWATCH = 16
GAP = 14


_last: list = [None, None, None]      # facts, style, items: the facts of a run never change


def hue_items(facts, style: Style) -> list[tuple[str, tuple, str]]:
    """What the hues mean in this run (cached for the run's facts, which never change)."""
    if _last[0] is facts and _last[1] is style:
        return _last[2]
    items = _hue_items(facts, style)
    _last[:] = [facts, style, items]
    return items


def _hue_items(facts, style: Style) -> list[tuple[str, tuple, str]]:
    """Named groups, one robot each, or directions of travel."""
    nr = facts.n_robots
    if nr == 0:
        return []
    names = id_groups(facts.ids[:nr])
    distinct = list(dict.fromkeys(names))
    if 2 <= len(distinct) <= MAX_HUE_GROUPS and len(distinct) < nr:
        ids = facts.ids[:nr]
        return [("disc", style.hue(distinct.index(g)),
                 f"{g}* ({names.count(g)})" if names.count(g) > 1 else ids[names.index(g)])
                for g in distinct]
    if nr <= MAX_HUE_GROUPS:
        return [("disc", HUES[0], "robot (hue per robot)")]
    return [("disc", HUES[0], "robot (hue: direction to goal)")]


def legend_items(frame, layers, style: Style) -> list[tuple[str, tuple, str]]:
    """(swatch kind, colour, text), only for what this run can show."""
    facts = frame.facts
    items = list(hue_items(facts, style))      # a copy: the cached list must not grow
    if len(np.unique(facts.priority)) > 1:
        items += [("rim1", HUES[0], "low priority"), ("rim4", HUES[0], "high priority")]
    if len(facts.ids) > facts.n_robots:
        items.append(("obstacle", style.obstacle, "obstacle"))
    if not np.isnan(facts.goals[:, 0]).all():
        items.append(("cross", style.ink, "goal"))
    if layers.trails:
        items.append(("trail", style.trail_colors(HUES[0])[2], f"last {style.trail_seconds:g} s"))
    if layers.los:
        items += [("dash", color, text) for _, color, text in TTC_BANDS]
    items += [("slow", style.ink, "slowing"), ("fast", style.ink, "faster"),
              ("turn", style.ink, "turning"), ("contact", style.contact, "contact")]
    return items


def _place(canvas: Canvas, items, font: int, width: float, side: bool) -> list[tuple[float, int, tuple]]:
    """(x offset, row, item) for each item within `width`."""
    out: list[tuple[float, int, tuple]] = []
    row, x = 0, 8.0
    for item in items:
        w = SWATCH + 6 + canvas.text_size(item[2], font)[0]
        if side:
            out.append((10.0, len(out), item))
            continue
        if x > 8.0 and x + w > width - 8:
            row, x = row + 1, 8.0
        out.append((x, row, item))
        x += w + GAP
    return out


def row_height(font: int) -> int:
    return font + 8


def legend_size(canvas: Canvas, frame, layers, style: Style, width: float, side: bool) -> tuple[int, int]:
    font = style.font_sizes(canvas.size)["legend"]
    placed = _place(canvas, legend_items(frame, layers, style), font, width, side)
    rows = (max(r for _, r, _ in placed) + 1) if placed else 0
    return int(width), rows * row_height(font) + 8


def draw_legend(canvas: Canvas, frame, layers, style: Style, rect, side: bool) -> None:
    font = style.font_sizes(canvas.size)["legend"]
    x0, top, w, h = rect
    canvas.polygon([(x0, top), (x0 + w, top), (x0 + w, top + h), (x0, top + h)], style.panel)
    if side:
        canvas.line((x0 + 10, top), (x0 + w - 10, top), style.bounds, 1)
        canvas.line((x0, 0), (x0, top + h), style.bounds, 1)
    else:
        canvas.line((x0, top), (x0 + w, top), style.bounds, 1)
    for x, row, (kind, color, text) in _place(canvas, legend_items(frame, layers, style), font, w, side):
        cy = top + 4 + row * row_height(font) + row_height(font) / 2
        draw_swatch(canvas, kind, color, x0 + x, cy, style)
        canvas.text((x0 + x + SWATCH + 6, cy), text, style.ink, font, "midleft")


def draw_swatch(canvas: Canvas, kind: str, color, x: float, cy: float, style: Style) -> None:
    cx, r = x + SWATCH / 2, SWATCH / 2 - 1
    if kind == "disc":
        canvas.circle((cx, cy), r, color)
        canvas.circle((cx, cy), r, style.ink, 1)
    elif kind in ("rim1", "rim4"):
        canvas.circle((cx, cy), r, color)
        canvas.circle((cx, cy), r, style.ink, 1 if kind == "rim1" else 4)
    elif kind == "obstacle":
        canvas.circle((cx, cy), r, color)
        canvas.circle((cx, cy), r, style.obstacle_edge, 2)
    elif kind == "cross":
        canvas.line((cx - 4, cy - 4), (cx + 4, cy + 4), color, 2)
        canvas.line((cx - 4, cy + 4), (cx + 4, cy - 4), color, 2)
    elif kind == "trail":
        canvas.line((x, cy + 3), (x + SWATCH, cy - 3), color, 1)
    elif kind == "dash":
        for a in (0.0, 0.6):
            canvas.line((x + a * SWATCH, cy), (x + (a + 0.4) * SWATCH, cy), color, 3)
    elif kind in ("slow", "fast"):
        s = 5
        if kind == "slow":
            tri = [(cx - s, cy - s * 0.7), (cx + s, cy - s * 0.7), (cx, cy + s * 0.9)]
        else:
            tri = [(cx - s, cy + s * 0.7), (cx + s, cy + s * 0.7), (cx, cy - s * 0.9)]
        canvas.polygon(tri, color)
    elif kind == "turn":
        s = 5
        pts = [(cx + s * math.cos(a), cy + s * math.sin(a)) for a in np.linspace(0.3, 1.75 * math.pi, 10)]
        canvas.polyline(pts, color, 2)
        e = pts[-1]
        canvas.polygon([(e[0] - 3, e[1] - 3), (e[0] + 3, e[1] - 3), (e[0], e[1] + 3)], color)
    elif kind == "contact":
        canvas.circle((cx, cy), r, style.contact_halo(0.0))
        canvas.circle((cx, cy), r, color, 2)
