"""`draw_frame`: the one drawing routine behind the GIF, MP4 and PNG writers and the viewer.

Order matters (later layers cover earlier ones): ground and walls, trails, goals, contact
markers, warning lines, bodies with their rims and maneuver badges, labels, then the HUD and
legend panels. Contact markers and warning lines lie *under* the bodies, so however dense a
run is they can never hide a robot; they are drawn larger than the bodies so they show around
them.

Sizes: the default view fits the run's extent (starts, goals, walls, padded), not the whole
world. A robot smaller than `Style.min_radius_px` on screen is drawn larger, but never so
large that it would touch a neighbour it does not really touch (its enlarged radius stops
short of half the distance to the nearest body); the HUD says when bodies are enlarged.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..sim.types import SLOW, SPEED_UP, TURN
from .camera import Layout, Rect, View
from .canvas import Canvas, Color
from .legend import draw_legend, legend_size
from .scene import Frame
from .style import Style, blend

STYLE = Style()
AUTO_LABELS_UP_TO = 40      # beyond this, ids only on hover or selection, or with `n` (each label is a text render)
SIDE_PANEL_ASPECT = 1.3     # a canvas this much wider than tall puts HUD and legend on the right
DASH, GAP = 7.0, 5.0        # warning lines, pixels


@dataclass
class Layers:
    """What to draw; the viewer's keys flip these."""

    los: bool = True
    trails: bool = True
    labels: bool | None = None      # None: as many as fit, when at most AUTO_LABELS_UP_TO robots
    hud: bool = True
    legend: bool = True
    velocity: bool = False          # an arrow per robot: where it will be in 1 s
    scan: str | None = None         # the robot whose lidar scan and tracks are drawn (lidar sensing)
    selected: int | None = None     # highlighted, described, its goal line drawn
    hovered: int | None = None      # always labelled


def fitted_view(canvas: Canvas, frame: Frame, layers: Layers, style: Style = STYLE) -> View:
    """The default view: the run's extent fitted into the world part of the layout."""
    return View.fit(frame.facts.view_box, world_rect(canvas, frame, layers, style), margin=0.02)


def world_rect(canvas: Canvas, frame: Frame, layers: Layers, style: Style = STYLE) -> Rect:
    return frame_layout(canvas, frame, layers, style).world


def frame_layout(canvas: Canvas, frame: Frame, layers: Layers, style: Style = STYLE) -> Layout:
    """HUD and legend in bands above and below the world, or in a column on its right.

    The column is tried on canvases wider than tall; whichever arrangement draws the run's
    extent at the larger scale wins (a wide corridor keeps its bands, a square world on a
    1280x720 canvas gets the column).
    """
    w, h = canvas.size
    fonts = style.font_sizes(canvas.size)
    if not (layers.hud or layers.legend):
        return Layout((0, 0, 0, 0), (0, 0, w, h), (0, 0, 0, 0), False)
    hud = hud_size(fonts["hud"], False)[1] if layers.hud else 0
    legend = legend_size(canvas, frame, layers, style, w, False)[1] if layers.legend else 0
    world_h = max(1, h - hud - legend)
    bands = Layout((0, 0, w, hud), (0, hud, w, world_h), (0, h - legend, w, legend), False)
    if w < SIDE_PANEL_ASPECT * h:
        return bands
    xmin, ymin, xmax, ymax = frame.facts.view_box
    aspect = (xmax - xmin) / max(ymax - ymin, 1e-9)
    panel = int(np.clip(w - h * aspect, 0.24 * w, 0.4 * w))
    hud = hud_size(fonts["hud"], True)[1] if layers.hud else 0
    side = Layout((w - panel, 0, panel, hud), (0, 0, w - panel, h), (w - panel, hud, panel, h - hud), True)
    box = frame.facts.view_box
    return side if View.fit(box, side.world).scale > View.fit(box, bands.world).scale else bands


def draw_frame(canvas: Canvas, frame: Frame, view: View | None = None, layers: Layers | None = None,
               style: Style = STYLE) -> View:
    """Draw `frame` on `canvas`; returns the view used (fitted to the run's extent unless given)."""
    layers = layers or Layers()
    box = frame_layout(canvas, frame, layers, style)
    view = view or View.fit(frame.facts.view_box, box.world, margin=0.02)
    nr = frame.facts.n_robots
    px = view.to_px(frame.pos)
    true_rad = frame.facts.radius * view.scale
    rad = drawn_radii(px, true_rad, style.min_radius_px(canvas.size))
    colors = body_colors(frame, style)
    canvas.fill(style.paper)
    draw_ground(canvas, frame, view, style)
    if layers.trails and frame.trails is not None:
        draw_trails(canvas, view.to_px(frame.trails), colors, style, line_px(canvas))
    draw_goals(canvas, frame, view, colors, rad)
    draw_contacts(canvas, frame, view, rad, style)
    if layers.los:
        draw_warnings(canvas, frame, px, rad, style, line_px(canvas) + 1)
    sel = layers.selected if layers.selected is not None and layers.selected < len(px) else None
    if sel is not None and sel < nr:
        draw_goal_line(canvas, frame, sel, px, rad, view, colors, style)
    draw_bodies(canvas, frame, px, rad, colors, style)
    draw_scan(canvas, frame, view, px, rad, style)
    draw_drives(canvas, frame, px, rad, view, style)
    if layers.velocity:
        draw_velocities(canvas, frame, px, rad, view, style)
    badges = draw_maneuvers(canvas, frame, px, rad, style)
    forced = [k for k in (sel, layers.hovered) if k is not None and k < len(px)]
    show = layers.labels if layers.labels is not None else nr <= AUTO_LABELS_UP_TO
    draw_labels(canvas, frame, px, rad, style, box.world, show, forced, badges)
    if sel is not None:
        draw_selection(canvas, frame, sel, px, rad, style, box)
    enlarged = float(np.max(rad[:nr] / np.maximum(true_rad[:nr], 1e-9), initial=1.0))
    if layers.hud:
        draw_hud(canvas, frame, style, box, enlarged)
    if layers.legend:
        draw_legend(canvas, frame, layers, style, box.legend, box.side)
    return view


def line_px(canvas: Canvas) -> int:
    """Base line width: 1 px up to about 700 px frames, 2 px on large ones."""
    return max(1, round(min(canvas.size) / 600))


def drawn_radii(px: np.ndarray, true_rad: np.ndarray, min_px: float) -> np.ndarray:
    """Screen radii: true size, or up to `min_px` where that leaves a gap to the nearest body.

    Two bodies drawn as overlapping discs therefore really overlap, however small the scale.
    """
    rad = np.asarray(true_rad, float).copy()
    small = rad < min_px
    if not small.any():
        return rad
    if len(px) > 1:
        from scipy.spatial import cKDTree

        dist, _ = cKDTree(px).query(px[small], k=2)
        room = 0.5 * dist[:, 1] - 1.0
    else:
        room = np.full(int(small.sum()), np.inf)
    rad[small] = np.maximum(rad[small], np.minimum(min_px, room))
    return rad


def body_colors(frame: Frame, style: Style) -> list[Color]:
    """Robots by hue group, then obstacles in their own grey."""
    facts = frame.facts
    n_obstacles = len(facts.ids) - facts.n_robots
    return [style.hue(g) for g in np.asarray(facts.groups).tolist()] + [style.obstacle] * n_obstacles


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


def draw_trails(canvas: Canvas, trails_px: np.ndarray, colors: list, style: Style, width: int) -> None:
    """Each trail in four pieces, thin and paler towards its old end: a fade without alpha."""
    m = len(trails_px)
    if m < 2:
        return
    cuts = np.linspace(0, m - 1, 5).round().astype(int).tolist()
    bands = [(a, b + 1, band) for band, (a, b) in enumerate(zip(cuts, cuts[1:])) if b > a]
    faded = {c: style.trail_colors(c) for c in set(colors)}
    for k, points in enumerate(trails_px.transpose(1, 0, 2).tolist()):     # one list per body
        shades = faded[colors[k]]
        for a, b, band in bands:
            canvas.polyline(points[a:b], shades[band], width)


def draw_goals(canvas: Canvas, frame: Frame, view: View, colors: list, rad: np.ndarray) -> None:
    goals = frame.facts.goals
    has = np.flatnonzero(~np.isnan(goals[:, 0]) & ~frame.done)
    for k, (x, y) in zip(has.tolist(), view.to_px(goals[has]).tolist()):
        s = max(3.0, 0.7 * float(rad[k]))
        canvas.line((x - s, y - s), (x + s, y + s), colors[k], 2)
        canvas.line((x - s, y + s), (x + s, y - s), colors[k], 2)


def draw_contacts(canvas: Canvas, frame: Frame, view: View, rad: np.ndarray, style: Style) -> None:
    """A contact as a pale red halo with a red rim under the bodies, shrinking and fading."""
    if not frame.flashes:
        return
    big = float(np.max(rad[: frame.facts.n_robots], initial=4.0)) if len(rad) else 4.0
    rims = style.contact_colors()
    for x, y, age in frame.flashes:
        c = view.to_px((x, y)).tolist()
        r = big * (2.2 - 0.6 * age) + 3
        canvas.circle(c, r, style.contact_halo(age))
        canvas.circle(c, r, rims[min(len(rims) - 1, int(age * len(rims)))], 2)


def dashes(a, b, dash: float = DASH, gap: float = GAP) -> list[tuple[tuple, tuple]]:
    """The dash segments of a dashed line from a to b (pixels), a dash at each end.

    The pattern is stretched a little so a whole number of dashes fits: a warning line always
    touches both rims, whatever its length.
    """
    (x0, y0), (x1, y1) = a, b
    length = math.hypot(x1 - x0, y1 - y0)
    if length < 1e-6:
        return []
    n = max(1, round((length + gap) / (dash + gap)))
    period = (length + gap) / n if n > 1 else length + gap
    d = period - gap if n > 1 else length
    ux, uy = (x1 - x0) / length, (y1 - y0) / length
    out = []
    for k in range(n):
        s, e = k * period, min(length, k * period + d)
        out.append(((x0 + ux * s, y0 + uy * s), (x0 + ux * e, y0 + uy * e)))
    return out


def draw_warnings(canvas: Canvas, frame: Frame, px: np.ndarray, rad: np.ndarray, style: Style,
                  width: int) -> None:
    """Each active warning as a dashed line of sight between the pair, rim to rim, by time to contact."""
    for i, j, ttc in zip(frame.warn_i.tolist(), frame.warn_j.tolist(), frame.warn_ttc.tolist()):
        a, b = px[i], px[j]
        d = b - a
        n = float(np.hypot(*d))
        if n <= rad[i] + rad[j]:
            continue
        u = d / n
        color = style.ttc_color(ttc)
        for p, q in dashes((a + u * rad[i]).tolist(), (b - u * rad[j]).tolist()):
            canvas.line(p, q, color, width)


def draw_goal_line(canvas: Canvas, frame: Frame, k: int, px, rad, view: View, colors, style: Style) -> None:
    goal = frame.facts.goals[k]
    if np.isnan(goal[0]) or frame.done[k]:
        return
    g = view.to_px(goal).tolist()
    color = blend(colors[k], style.ink, 0.75)
    for p, q in dashes(px[k].tolist(), g, 4.0, 4.0):
        canvas.line(p, q, color, 1)
    canvas.circle(g, max(5.0, float(rad[k])), color, 2)


def draw_bodies(canvas: Canvas, frame: Frame, px: np.ndarray, rad: np.ndarray, colors: list,
                style: Style) -> None:
    """Discs in their hue with a dark rim whose weight is the priority, and a heading tick."""
    nr = frame.facts.n_robots
    rims = style.rim_widths(frame.facts.priority).tolist()
    centres, radii = px.tolist(), rad.tolist()
    tips = (px + rad[:, None] * np.column_stack((np.cos(frame.heading), -np.sin(frame.heading)))).tolist()
    for k, (c, r) in enumerate(zip(centres, radii)):
        if k < nr:
            rim = min(rims[k], max(1, int(r / 2.5)))
            canvas.circle(c, r, colors[k])
            canvas.circle(c, r, style.ink, rim)
            if r >= 4:
                canvas.line(c, tips[k], style.ink if is_light(colors[k]) else style.ground, 2 if r >= 8 else 1)
        else:
            canvas.circle(c, r, style.obstacle)
            canvas.circle(c, r, style.obstacle_edge, 2)
            if r >= 4:
                canvas.line(c, tips[k], style.obstacle_edge, 1)


def draw_scan(canvas: Canvas, frame: Frame, view: View, px: np.ndarray, rad: np.ndarray, style: Style) -> None:
    """A robot's lidar scan and tracks: beams as faint rays from its rim to where each ended,
    a dot where a beam came back, and each tracked body as an outlined circle with a tick
    from its centre to where its tracked velocity takes it in half a second."""
    s = frame.sensor
    if s is None:
        return
    o = view.to_px(s.origin[None])[0]
    ends = view.to_px(s.ends)
    d = ends - o
    n = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-9)
    r0 = float(rad[s.robot]) if s.robot < len(rad) else 0.0
    starts = o + d / n[:, None] * np.minimum(r0, n)[:, None]
    for a, b in zip(starts.tolist(), ends.tolist()):
        canvas.line(a, b, style.scan_ray, 1)
    dot = max(1.5, line_px(canvas) * 1.2)
    for e in ends[s.hit].tolist():
        canvas.circle(e, dot, style.scan_hit)
    if len(s.track_pos):
        c = view.to_px(s.track_pos)
        tips = view.to_px(s.track_pos + 0.5 * s.track_vel)
        radii = np.maximum(s.track_radius * view.scale + 3.0, 4.0)
        for a, b, r in zip(c.tolist(), tips.tolist(), radii.tolist()):
            canvas.circle(a, r, style.track, 2)
            canvas.line(a, b, style.track, 2)


def draw_drives(canvas: Canvas, frame: Frame, px: np.ndarray, rad: np.ndarray, view: View,
                style: Style) -> None:
    """What a robot's drive looks like over its disc: every driven robot's heading as a tick
    that pokes out of its rim (an omni robot's tick stays inside: it has no front), and a car
    as a rounded rectangle as long as its wheelbase (plus a radius' overhang), along its
    heading. Drawn with the discs, so GIFs, PNGs and the viewer show the same."""
    drive = frame.facts.drive
    if drive is None:
        return
    nr = frame.facts.n_robots
    driven = np.flatnonzero(drive[:nr] > 0)
    if not len(driven):
        return
    h = frame.heading[driven]
    ahead = np.column_stack((np.cos(h), -np.sin(h)))           # screen y points down
    c, r = px[driven], rad[driven]
    width = 2 if float(np.median(r)) >= 8 else 1
    tips = (c + (1.45 * r)[:, None] * ahead).tolist()
    for k, (a, b) in enumerate(zip(c.tolist(), tips)):
        if r[k] >= 3:
            canvas.line(a, b, style.ink, width)
    cars = np.flatnonzero(drive[driven] == 3)
    if not len(cars) or frame.facts.wheelbase is None:
        return
    wheelbase = frame.facts.wheelbase[driven[cars]] * view.scale
    for q, k in enumerate(cars.tolist()):
        if r[k] < 4:
            continue
        half_l = wheelbase[q] / 2 + 0.35 * r[k]
        half_w = 0.62 * r[k]
        canvas.polygon(rounded_rect(c[k], ahead[k], half_l, half_w, 0.35 * half_w), style.ink, width)


def rounded_rect(centre, ahead, half_l: float, half_w: float, corner: float) -> list[tuple[float, float]]:
    """The outline of a rectangle with rounded corners, centred at `centre` with its long side
    along the unit vector `ahead` (screen pixels)."""
    ax, ay = float(ahead[0]), float(ahead[1])
    sx, sy = -ay, ax
    pts = []
    for cx, cy, start in ((1, 1, 0.0), (-1, 1, 90.0), (-1, -1, 180.0), (1, -1, 270.0)):
        ox, oy = cx * (half_l - corner), cy * (half_w - corner)
        for deg in np.linspace(start, start + 90.0, 4):
            t = math.radians(deg)
            u, v = ox + corner * math.cos(t), oy + corner * math.sin(t)
            pts.append((float(centre[0]) + u * ax + v * sx, float(centre[1]) + u * ay + v * sy))
    return pts


def is_light(color) -> bool:
    """Whether dark ink reads on this fill (Rec. 601 luma)."""
    r, g, b = color
    return 0.299 * r + 0.587 * g + 0.114 * b > 140


def draw_velocities(canvas: Canvas, frame: Frame, px: np.ndarray, rad: np.ndarray, view: View,
                    style: Style) -> None:
    """An arrow from each robot's rim to where it will be in one second at its velocity."""
    nr = frame.facts.n_robots
    for k in range(nr):
        v = frame.vel[k]
        speed = float(np.hypot(*v))
        if speed * view.scale < 2:
            continue
        u = np.array([v[0], -v[1]]) / speed
        a = px[k] + u * rad[k]
        b = px[k] + u * (rad[k] + speed * view.scale)
        arrow(canvas, a.tolist(), b.tolist(), style.muted)


def arrow(canvas: Canvas, a, b, color: Color, head: float = 6.0) -> None:
    canvas.line(a, b, color, 2)
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = math.hypot(dx, dy) or 1.0
    ux, uy = dx / n, dy / n
    h = min(head, 0.6 * n)
    canvas.polygon([b, (b[0] - ux * h - uy * h * 0.55, b[1] - uy * h + ux * h * 0.55),
                    (b[0] - ux * h + uy * h * 0.55, b[1] - uy * h - ux * h * 0.55)], color)


def badge_size(r: float) -> float:
    return max(4.0, min(8.0, 0.6 * r))


def draw_maneuvers(canvas: Canvas, frame: Frame, px: np.ndarray, rad: np.ndarray, style: Style) -> dict:
    """A small badge outside the rim: down triangle slowing, up triangle faster, curl turning.

    Shapes, not colours, so they never clash with the robots' hues. Returns their boxes by
    robot, so labels avoid them.
    """
    boxes: dict[int, list] = {}
    for k in np.flatnonzero(frame.flags).tolist():
        x, y = px[k].tolist()
        r = float(rad[k])
        s = badge_size(r)
        f = int(frame.flags[k])
        if f & (SLOW | SPEED_UP):
            cx, cy = x + 0.71 * r + s, y - 0.71 * r - s
            if f & SLOW:
                tri = [(cx - s, cy - s * 0.7), (cx + s, cy - s * 0.7), (cx, cy + s * 0.9)]
            else:
                tri = [(cx - s, cy + s * 0.7), (cx + s, cy + s * 0.7), (cx, cy - s * 0.9)]
            canvas.polygon(tri, style.ground)
            canvas.polygon(tri, style.ink)
            boxes.setdefault(k, []).append((cx - s, cy - s, 2 * s, 2 * s))
        if f & TURN:
            cx, cy = x - 0.71 * r - s, y - 0.71 * r - s
            pts = [(cx + s * math.cos(a), cy + s * math.sin(a)) for a in np.linspace(0.3, 1.75 * math.pi, 10)]
            canvas.polyline(pts, style.ink, 2)
            end = pts[-1]
            canvas.polygon([(end[0] - 3, end[1] - 3), (end[0] + 3, end[1] - 3), (end[0], end[1] + 3)], style.ink)
            boxes.setdefault(k, []).append((cx - s, cy - s, 2 * s, 2 * s))
    return boxes


# --- labels -------------------------------------------------------------------------------
# (sign x, sign y, anchor) of the eight places around a disc, in order of preference
PLACES = ((1, -1, "bottomleft"), (1, 1, "topleft"), (-1, -1, "bottomright"), (-1, 1, "topright"),
          (1, 0, "midleft"), (-1, 0, "midright"), (0, -1, "midbottom"), (0, 1, "midtop"))


def label_candidates(c, r: float, w: float, h: float) -> list[tuple[float, float, float, float]]:
    """Boxes x, y, w, h of a w x h label at the eight places around a disc, best first."""
    out = []
    for sx, sy, _ in PLACES:
        d = r * (0.75 if sx and sy else 1.0) + 2
        ax, ay = c[0] + sx * d, c[1] + sy * d
        out.append((ax if sx > 0 else ax - w if sx < 0 else ax - w / 2,
                    ay if sy > 0 else ay - h if sy < 0 else ay - h / 2, w, h))
    return out


def _hits(a, boxes) -> bool:
    x, y, w, h = a
    for bx, by, bw, bh in boxes:
        if bx < x + w and x < bx + bw and by < y + h and y < by + bh:
            return True
    return False


def draw_labels(canvas: Canvas, frame: Frame, px: np.ndarray, rad: np.ndarray, style: Style,
                world: Rect, show: bool, forced: list[int], badges: dict) -> list[Rect]:
    """Ids where they fit: each label takes the first free place around its body, else is left out.

    A place is free when it misses every label already placed, every other body and badge, and
    stays in the world area. `forced` bodies (hovered, selected) are labelled first and always.
    Greedy, in id order. Only boxes of nearby bodies can collide (a k-d tree finds them once),
    and the few comparisons are plain Python, which beats numpy at this size. Returns the
    boxes drawn.
    """
    size = style.font_sizes(canvas.size)["label"]
    nr = frame.facts.n_robots
    order = list(dict.fromkeys(forced + (list(range(len(px))) if show else [])))
    if not order:
        return []
    ids = frame.facts.ids
    sizes = {k: canvas.text_size(ids[k], size) for k in order}
    reach = 2 * (max(w for w, _ in sizes.values()) + 2 * float(rad.max()) + 4)
    from scipy.spatial import cKDTree

    neighbours = cKDTree(px).query_ball_point(px[order], reach)
    cs, rs = px.tolist(), rad.tolist()
    bodies = [(x - r, y - r, 2 * r, 2 * r) for (x, y), r in zip(cs, rs)]
    wx, wy, ww, wh = world
    placed: dict[int, tuple] = {}
    drawn: list[Rect] = []
    for k, near in zip(order, neighbours):
        c = cs[k]
        if not (wx <= c[0] <= wx + ww and wy <= c[1] <= wy + wh):
            continue
        w, h = sizes[k]
        taken = [bodies[m] for m in near if m != k] + [placed[m] for m in near if m in placed]
        taken += [b for m in near for b in badges.get(m, ())]
        cands = label_candidates(c, rs[k], w, h)
        choice = next((n for n, (x, y, _, _) in enumerate(cands)
                       if wx <= x and x + w <= wx + ww and wy <= y and y + h <= wy + wh
                       and not _hits(cands[n], taken)), None)
        if choice is None and k in forced:
            choice = 0
            canvas.polygon(_corners(cands[0]), style.ground)
        if choice is None:
            continue
        sx, sy, anchor = PLACES[choice]
        d = rs[k] * (0.75 if sx and sy else 1.0) + 2
        canvas.text((c[0] + sx * d, c[1] + sy * d), ids[k], style.ink if k < nr else style.muted, size, anchor)
        placed[k] = cands[choice]
        drawn.append(cands[choice])
    return drawn


def _corners(rect: Rect) -> list[tuple[float, float]]:
    x, y, w, h = rect
    return [(x, y), (x + w, y), (x + w, y + h), (x, y + h)]


# --- HUD, selection, help ------------------------------------------------------------------
def hud_lines(frame: Frame, enlarged: float) -> tuple[list[str], list[str]]:
    walls = f" (+{frame.wall_contacts} wall)" if frame.wall_contacts else ""
    left = [f"t {frame.t:.2f} s   step {frame.step}",
            f"contacts {frame.contacts}{walls}   warnings {len(frame.warn_i)}"]
    note = f"bodies drawn up to {enlarged:.1f}x size" if enlarged > 1.05 else ""
    right = [f"predictor {frame.predictor}, avoidance {frame.avoidance}", note]
    return left, right


def hud_size(font: int, side: bool) -> tuple[int, int]:
    rows = 4 if side else 2
    return 0, rows * (font + 6) + 8


def draw_hud(canvas: Canvas, frame: Frame, style: Style, box: Layout, enlarged: float) -> None:
    """Time, step, contacts so far, active warnings, predictor and avoidance, and the size note."""
    font = style.font_sizes(canvas.size)["hud"]
    x, y, w, h = box.hud
    canvas.polygon(_corners((x, y, w, h)), style.panel)
    left, right = hud_lines(frame, enlarged)
    if box.side:
        canvas.line((x, 0), (x, canvas.size[1]), style.bounds, 1)
        for row, text in enumerate(left + right):
            pos = (x + 10, y + 6 + row * (font + 6))
            if row == 1:
                hud_counts(canvas, frame, pos, font, style)
            else:
                canvas.text(pos, text, style.muted if row == 3 else style.ink, font if row < 3 else round(font * 0.8))
        return
    canvas.line((0, h - 1), (w, h - 1), style.bounds, 1)
    for row, (a, b) in enumerate(zip(left, right)):
        yy = 5 + row * (font + 6)
        if row == 1:
            hud_counts(canvas, frame, (8, yy), font, style)
        else:
            canvas.text((8, yy), a, style.ink, font)
        if b:
            canvas.text((w - 8, yy), b, style.muted if row == 1 else style.ink,
                        font if row == 0 else round(font * 0.85), "topright")


def hud_counts(canvas: Canvas, frame: Frame, pos, font: int, style: Style) -> None:
    """"contacts N" (red once there is one) then "warnings M" in ink."""
    walls = f" (+{frame.wall_contacts} wall)" if frame.wall_contacts else ""
    first = f"contacts {frame.contacts}{walls}   "
    canvas.text(pos, first, style.contact if frame.contacts else style.ink, font)
    canvas.text((pos[0] + canvas.text_size(first, font)[0], pos[1]), f"warnings {len(frame.warn_i)}", style.ink, font)


def draw_selection(canvas: Canvas, frame: Frame, k: int, px: np.ndarray, rad: np.ndarray,
                   style: Style, box: Layout) -> None:
    """Highlight one body and list its state, priority, warnings and times to contact."""
    canvas.circle(px[k].tolist(), float(rad[k]) + 6, style.select, 2)
    lines = describe_body(frame, k)
    font = style.font_sizes(canvas.size)["legend"]
    width = max(canvas.text_size(s, font)[0] for s in lines) + 12
    wx, wy, _, _ = box.world
    left, top = wx + 6, wy + 6
    height = len(lines) * (font + 3) + 8
    rect = _corners((left, top, width, height))
    canvas.polygon(rect, style.panel)
    canvas.polygon(rect, style.ink, 1)
    for row, s in enumerate(lines):
        canvas.text((left + 6, top + 4 + row * (font + 3)), s, style.ink, font)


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
