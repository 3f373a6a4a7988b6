"""`draw_frame`: the one drawing routine behind the GIF, MP4 and PNG writers and the viewer.

Order matters (later layers cover earlier ones): ground and walls, trails, goals, warning
lines, bodies with their maneuver rings, contact flashes, labels, then the HUD and legend bands,
which sit outside the fitted world so they never hide a robot.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..sim.types import SLOW, SPEED_UP, TURN
from .camera import View, layout
from .canvas import Canvas
from .legend import draw_legend, legend_height
from .scene import Frame
from .style import Style

STYLE = Style()
SPOKES = [(math.cos(a), math.sin(a)) for a in np.radians(np.arange(0, 360, 60))]
AUTO_LABELS_UP_TO = 40      # robot ids are drawn by default only when they can be read


@dataclass
class Layers:
    """What to draw; the viewer's keys flip these."""

    los: bool = True
    trails: bool = True
    labels: bool | None = None      # None: only when there are at most AUTO_LABELS_UP_TO robots
    hud: bool = True
    legend: bool = True
    selected: int | None = None


def fitted_view(canvas: Canvas, frame: Frame, layers: Layers, style: Style = STYLE) -> View:
    """The default view: the world bounds fitted into the band between HUD and legend."""
    return View.fit(frame.facts.bounds, world_rect(canvas, frame, layers, style))


def world_rect(canvas: Canvas, frame: Frame, layers: Layers, style: Style = STYLE):
    fonts = style.font_sizes(canvas.size)
    hud = hud_height(fonts["hud"]) if layers.hud else 0
    legend = legend_height(canvas, frame, layers, style) if layers.legend else 0
    return layout(canvas.size, hud, legend).world


def draw_frame(canvas: Canvas, frame: Frame, view: View | None = None, layers: Layers | None = None,
               style: Style = STYLE) -> View:
    """Draw `frame` on `canvas`; returns the view used (fitted to the bounds unless given)."""
    layers = layers or Layers()
    view = view or fitted_view(canvas, frame, layers, style)
    px = view.to_px(frame.pos)
    rad = np.maximum(frame.facts.radius * view.scale, 2.0)
    colors = robot_colors(frame, style)
    canvas.fill(style.paper)
    draw_ground(canvas, frame, view, style)
    if layers.trails and frame.trails is not None:
        draw_trails(canvas, view.to_px(frame.trails), colors, frame, style)
    draw_goals(canvas, frame, view, colors)
    if layers.los:
        draw_warnings(canvas, frame, px, style)
    draw_bodies(canvas, frame, px, rad, colors, style)
    draw_flashes(canvas, frame, view, style)
    if layers.labels if layers.labels is not None else frame.facts.n_robots <= AUTO_LABELS_UP_TO:
        draw_labels(canvas, frame, px, rad, style)
    if layers.selected is not None and layers.selected < len(frame.pos):
        draw_selection(canvas, frame, layers.selected, px, rad, style)
    if layers.hud:
        draw_hud(canvas, frame, style)
    if layers.legend:
        draw_legend(canvas, frame, layers, style)
    return view


def robot_colors(frame: Frame, style: Style) -> list:
    """Robots by priority, then obstacles in their own grey."""
    n_obstacles = len(frame.facts.ids) - frame.facts.n_robots
    return style.priority_colors(frame.facts.priority) + [style.obstacle] * n_obstacles


def draw_ground(canvas: Canvas, frame: Frame, view: View, style: Style) -> None:
    xmin, ymin, xmax, ymax = frame.facts.bounds
    corners = view.to_px([(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)]).tolist()
    canvas.polygon(corners, style.ground)
    canvas.polygon(corners, style.bounds, 2)
    for wall in frame.facts.walls:
        pts = view.to_px(wall.points).tolist()
        width = max(2, int(round(wall.thickness * view.scale)))
        if wall.kind == "segment":
            canvas.line(pts[0], pts[1], style.wall, width)
            for p in pts:      # round caps, as pymunk's segment shape has
                canvas.circle(p, width / 2, style.wall)
        else:
            canvas.polygon(pts, style.wall)
            canvas.polygon(pts, style.wall, width)


def draw_trails(canvas: Canvas, trails_px: np.ndarray, colors: list, frame: Frame, style: Style) -> None:
    """Each trail in four pieces, older pieces paler: a fade without alpha (GIF-friendly)."""
    m = len(trails_px)
    if m < 2:
        return
    cuts = np.linspace(0, m - 1, 5).round().astype(int).tolist()
    bands = [(a, b + 1, band) for band, (a, b) in enumerate(zip(cuts, cuts[1:])) if b > a]
    faded = {c: style.trail_colors(c) for c in set(colors)}
    for k, points in enumerate(trails_px.transpose(1, 0, 2).tolist()):     # one list per body
        shades = faded[colors[k]]
        for a, b, band in bands:
            canvas.polyline(points[a:b], shades[band], 2)


def draw_goals(canvas: Canvas, frame: Frame, view: View, colors: list) -> None:
    goals = frame.facts.goals
    has = np.flatnonzero(~np.isnan(goals[:, 0]) & ~frame.done)
    s = 5
    for k, (x, y) in zip(has.tolist(), view.to_px(goals[has]).tolist()):
        canvas.line((x - s, y - s), (x + s, y + s), colors[k], 2)
        canvas.line((x - s, y + s), (x + s, y - s), colors[k], 2)


def draw_warnings(canvas: Canvas, frame: Frame, px: np.ndarray, style: Style) -> None:
    """Each active warning as the line of sight between the pair, coloured by time to contact."""
    for i, j, ttc in zip(frame.warn_i.tolist(), frame.warn_j.tolist(), frame.warn_ttc.tolist()):
        canvas.line(px[i].tolist(), px[j].tolist(), style.ttc_color(ttc), 2)


def draw_bodies(canvas: Canvas, frame: Frame, px: np.ndarray, rad: np.ndarray, colors: list,
                style: Style) -> None:
    nr = frame.facts.n_robots
    centres, radii = px.tolist(), rad.tolist()
    tips = px + rad[:, None] * np.column_stack((np.cos(frame.heading), -np.sin(frame.heading)))
    tips = tips.tolist()
    for k, (c, r) in enumerate(zip(centres, radii)):
        if k < nr:
            canvas.circle(c, r, colors[k])
            canvas.circle(c, r, style.ink, 1)
            canvas.line(c, tips[k], style.ink if is_light(colors[k]) else style.ground, 2)
        else:
            canvas.circle(c, r, style.obstacle)
            canvas.circle(c, r, style.obstacle_edge, 3)
            canvas.line(c, tips[k], style.obstacle_edge, 1)
    draw_maneuvers(canvas, frame, centres, radii, style)


def is_light(color) -> bool:
    """Whether dark ink reads on this fill (Rec. 601 luma)."""
    r, g, b = color
    return 0.299 * r + 0.587 * g + 0.114 * b > 140


def draw_maneuvers(canvas: Canvas, frame: Frame, centres: list, radii: list, style: Style) -> None:
    """A ring per active maneuver around the robot: slowing, speeding up, turning."""
    rings = ((SLOW, style.slow), (SPEED_UP, style.speed_up), (TURN, style.turn))
    for k in np.flatnonzero(frame.flags).tolist():
        gap = 3
        for bit, color in rings:
            if frame.flags[k] & bit:
                canvas.circle(centres[k], radii[k] + gap + 1, color, 2)
                gap += 3


def draw_flashes(canvas: Canvas, frame: Frame, view: View, style: Style) -> None:
    """A contact as a red burst that shrinks over `flash_seconds`."""
    for x, y, age in frame.flashes:
        c = view.to_px((x, y)).tolist()
        r = 4 + 7 * (1 - age)
        canvas.circle(c, r, style.contact, 2)
        canvas.circle(c, 2, style.contact)
        for u, v in SPOKES:
            canvas.line((c[0] + u * r, c[1] + v * r), (c[0] + u * (r + 4), c[1] + v * (r + 4)), style.contact, 2)


def draw_labels(canvas: Canvas, frame: Frame, px: np.ndarray, rad: np.ndarray, style: Style) -> None:
    size = style.font_sizes(canvas.size)["label"]
    nr = frame.facts.n_robots
    for k, (name, c, r) in enumerate(zip(frame.facts.ids, px.tolist(), rad.tolist())):
        color = style.ink if k < nr else style.muted
        canvas.text((c[0] + 0.75 * r + 2, c[1] - 0.75 * r - 1), name, color, size, "bottomleft")


def hud_height(font: int) -> int:
    return 2 * (font + 4) + 8


def draw_hud(canvas: Canvas, frame: Frame, style: Style) -> None:
    """Time, step, contacts so far, active warnings, and which predictor and policy run."""
    w, _ = canvas.size
    font = style.font_sizes(canvas.size)["hud"]
    h = hud_height(font)
    canvas.polygon([(0, 0), (w, 0), (w, h), (0, h)], style.panel)
    canvas.line((0, h - 1), (w, h - 1), style.bounds, 1)
    walls = f" (+{frame.wall_contacts} wall)" if frame.wall_contacts else ""
    left = [f"t {frame.t:.2f} s   step {frame.step}",
            f"contacts {frame.contacts}{walls}   warnings {len(frame.warn_i)}"]
    right = [f"predictor {frame.predictor}", f"avoidance {frame.avoidance}"]
    for row, (a, b) in enumerate(zip(left, right)):
        y = 4 + row * (font + 4)
        canvas.text((6, y), a, style.contact if row == 1 and frame.contacts else style.ink, font)
        canvas.text((w - 6, y), b, style.ink, font, "topright")


def draw_selection(canvas: Canvas, frame: Frame, k: int, px: np.ndarray, rad: np.ndarray,
                   style: Style) -> None:
    """Highlight one body and list its state, priority, warnings and times to contact."""
    canvas.circle(px[k].tolist(), float(rad[k]) + 10, style.select, 2)
    lines = describe_body(frame, k)
    font = style.font_sizes(canvas.size)["legend"]
    width = max(canvas.text_size(s, font)[0] for s in lines) + 12
    top = hud_height(style.font_sizes(canvas.size)["hud"]) + 6
    height = len(lines) * (font + 3) + 8
    box = [(6, top), (6 + width, top), (6 + width, top + height), (6, top + height)]
    canvas.polygon(box, style.panel)
    canvas.polygon(box, style.ink, 1)
    for row, s in enumerate(lines):
        canvas.text((12, top + 4 + row * (font + 3)), s, style.ink, font)


def describe_body(frame: Frame, k: int) -> list[str]:
    facts = frame.facts
    speed = float(np.hypot(*frame.vel[k]))
    heading = math.degrees(float(frame.heading[k]))
    kind = "robot" if k < facts.n_robots else "obstacle"
    lines = [f"{facts.ids[k]} ({kind})",
             f"at ({frame.pos[k, 0]:.2f}, {frame.pos[k, 1]:.2f}) m",
             f"speed {speed:.2f} m/s, heading {(heading + 180) % 360 - 180:.0f} deg"]
    if k < facts.n_robots:
        lines.append(f"priority {facts.priority[k]:g}" + ("   at goal" if frame.done[k] else ""))
        lines.append("maneuver: " + maneuver_words(int(frame.flags[k])))
    mine = np.flatnonzero((frame.warn_i == k) | (frame.warn_j == k))
    for m in mine[:6].tolist():
        other = int(frame.warn_j[m] if frame.warn_i[m] == k else frame.warn_i[m])
        ttc = float(frame.warn_ttc[m])
        lines.append(f"warning {facts.ids[other]}: ttc " + (f"{ttc:.2f} s" if math.isfinite(ttc) else "?"))
    if not len(mine):
        lines.append("no active warning")
    return lines


def maneuver_words(flags: int) -> str:
    words = [w for bit, w in ((SLOW, "slowing"), (SPEED_UP, "speeding up"), (TURN, "turning")) if flags & bit]
    return ", ".join(words) or "none"


def draw_key_table(canvas: Canvas, rows: list[tuple[str, str]], style: Style = STYLE) -> None:
    """A centred two-column box (key, what it does): the viewer's key help."""
    w, h = canvas.size
    font = style.font_sizes(canvas.size)["legend"]
    key_w = max(canvas.text_size(k, font)[0] for k, _ in rows) + 16
    width = key_w + max(canvas.text_size(d, font)[0] for _, d in rows) + 24
    height = len(rows) * (font + 4) + 16
    x0, y0 = (w - width) / 2, (h - height) / 2
    box = [(x0, y0), (x0 + width, y0), (x0 + width, y0 + height), (x0, y0 + height)]
    canvas.polygon(box, style.panel)
    canvas.polygon(box, style.ink, 2)
    for row, (k, d) in enumerate(rows):
        y = y0 + 8 + row * (font + 4)
        canvas.text((x0 + 12, y), k, style.ink, font)
        canvas.text((x0 + 12 + key_w, y), d, style.ink, font)
