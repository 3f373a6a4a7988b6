"""draw_frame on the recording canvas: the right shapes, colours and places for a known state."""
import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

from pathlib import Path

import numpy as np
import pytest

from collision_course.render.camera import View, pick
from collision_course.render.canvas import RecordingCanvas
from collision_course.render.draw import Layers, draw_frame
from collision_course.render.scene import Facts, Frame, History, Wall
from collision_course.render.style import HUES, Style, robot_groups
from collision_course.scenario import load_scenario
from collision_course.sim.simulation import Simulation
from collision_course.sim.types import SLOW, TURN

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
STYLE = Style()


def known_frame(**changes) -> Frame:
    """Two robots (a low, b high priority) and one obstacle, a wall, one warning, one contact."""
    facts = Facts("known", ("a", "b", "rock"), 2, np.array([0.5, 0.5, 1.0]), np.array([0.0, 5.0]),
                  np.array([[8.0, 8.0], [np.nan, np.nan]]), (-10.0, -10.0, 10.0, 10.0),
                  (Wall("segment", np.array([[-5.0, -8.0], [5.0, -8.0]]), 0.2),), 0.1)
    fields = dict(facts=facts, t=1.5, step=15, pos=np.array([[0.0, 0.0], [4.0, 3.0], [-6.0, 5.0]]),
                  vel=np.zeros((3, 2)), heading=np.array([0.0, np.pi / 2, 0.0]),
                  flags=np.array([SLOW, 0], np.int8), done=np.array([False, False]),
                  warn_i=np.array([0]), warn_j=np.array([1]), warn_ttc=np.array([0.5]),
                  predictor="cpa", avoidance="priority", contacts=3, wall_contacts=0,
                  trails=None, flashes=[(1.0, 1.0, 0.0)])
    fields.update(changes)
    return Frame(**fields)


def drawn(frame: Frame, layers: Layers | None = None, size=(480, 480)):
    canvas = RecordingCanvas(*size)
    view = draw_frame(canvas, frame, layers=layers)
    return canvas, view


def filled_circles_at(canvas, px, color):
    return [s for s in canvas.of_kind("circle", color)
            if s.width == 0 and np.allclose(s.points[0], px, atol=0.01)]


def rim_at(canvas, px):
    return [s for s in canvas.of_kind("circle", STYLE.ink) if s.width > 0 and np.allclose(s.points[0], px, atol=0.01)]


def test_robots_get_a_hue_each_and_priority_is_the_rim_weight():
    frame = known_frame()
    canvas, view = drawn(frame)
    px = view.to_px(frame.pos)
    assert filled_circles_at(canvas, px[0], HUES[0])        # two robots: a hue each
    assert filled_circles_at(canvas, px[1], HUES[1])
    assert filled_circles_at(canvas, px[2], STYLE.obstacle)
    fills = [s for s in canvas.of_kind("circle", HUES[0]) if s.width == 0]
    assert fills[0].radius == pytest.approx(0.5 * view.scale)        # large enough: true size
    assert rim_at(canvas, px[0])[0].width < rim_at(canvas, px[1])[0].width     # b has the higher priority


def test_hue_groups_follow_named_flows_else_directions_of_travel():
    assert robot_groups(["e00", "e01", "n00", "n01"], np.zeros((4, 2)), np.ones((4, 2))).tolist() == [0, 0, 1, 1]
    n = 12
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    starts = np.column_stack((np.cos(a), np.sin(a))) * 4
    groups = robot_groups([f"r{k:02d}" for k in range(n)], starts, -starts)
    assert groups[0] != groups[n // 2]          # opposite sides of a swap travel opposite ways
    assert len(set(groups.tolist())) >= 6


def test_world_fits_with_margin_and_y_axis_points_up():
    frame = known_frame()
    canvas, view = drawn(frame)
    px = view.to_px(frame.pos)
    assert px[1, 1] < px[0, 1]            # b is higher in the world, so nearer the top
    assert px[1, 0] > px[0, 0]
    corners = view.to_px([(-10, -10), (10, 10)])
    assert corners[0, 1] > corners[1, 1]
    assert (corners >= 0).all() and (corners <= 480).all()
    assert np.ptp(corners[:, 0]) > 0.9 * 480 or np.ptp(corners[:, 1]) > 0.7 * 480   # fills the frame


def on_segment(p, a, b, tol=0.5):
    a, b, p = map(np.asarray, (a, b, p))
    t = np.dot(p - a, b - a) / np.dot(b - a, b - a)
    return -1e-6 <= t <= 1 + 1e-6 and np.linalg.norm(a + t * (b - a) - p) < tol


def test_warning_is_a_dashed_line_of_sight_rim_to_rim_coloured_by_time_to_contact():
    frame = known_frame()
    canvas, view = drawn(frame)
    px = view.to_px(frame.pos)
    red = STYLE.ttc_color(0.5)
    dashes = [s for s in canvas.of_kind("line", red) if all(on_segment(p, px[0], px[1]) for p in s.points)]
    assert len(dashes) > 3                                       # dashed, not one solid line
    r = 0.5 * view.scale
    ends = np.array([p for s in dashes for p in s.points])
    gap = np.linalg.norm(px[1] - px[0])
    assert np.linalg.norm(ends - px[0], axis=1).min() == pytest.approx(r, abs=0.5)     # from a's rim
    assert np.linalg.norm(ends - px[0], axis=1).max() == pytest.approx(gap - r, abs=0.5)  # to b's rim
    assert STYLE.ttc_color(1.5) != red and STYLE.ttc_color(float("inf")) == STYLE.unknown_ttc
    hidden, _ = drawn(frame, Layers(los=False))
    assert not hidden.of_kind("line", red)


def test_maneuvers_are_badges_and_contacts_lie_under_the_bodies():
    frame = known_frame(flags=np.array([SLOW | TURN, 0], np.int8))
    canvas, view = drawn(frame)
    px = view.to_px(frame.pos)
    ink = [s for s in canvas.of_kind("polygon", STYLE.ink) if len(s.points) == 3]
    turn = [s for s in canvas.of_kind("polyline", STYLE.ink)]
    assert ink and turn
    tri = np.mean(ink[0].points, axis=0)
    assert tri[0] > px[0][0] and tri[1] < px[0][1]              # slowing: upper right of a
    assert np.linalg.norm(tri - px[0]) > 0.5 * view.scale       # outside the disc
    halo = [k for k, s in enumerate(canvas.shapes) if s.kind == "circle" and s.color == STYLE.contact_halo(0.0)]
    body = [k for k, s in enumerate(canvas.shapes) if s in filled_circles_at(canvas, px[0], HUES[0])]
    assert halo and np.allclose(canvas.shapes[halo[0]].points[0], view.to_px((1.0, 1.0)))
    assert halo[0] < body[0]                                    # drawn first: never covers a body
    assert canvas.shapes[halo[0]].radius > 0.5 * view.scale     # and larger, so it shows around them


def test_hud_legend_labels_goal_and_wall():
    canvas, view = drawn(known_frame())
    texts = canvas.texts()
    assert "t 1.50 s   step 15" in texts
    assert "contacts 3   " in texts and "warnings 1" in texts
    assert "predictor cpa, avoidance priority" in texts
    assert {"a", "b", "rock"} <= set(texts)
    assert {"low priority", "high priority", "obstacle", "goal", "warning, ttc < 1 s", "slowing", "contact"} <= set(texts)
    goal = view.to_px((8.0, 8.0))
    assert [s for s in canvas.of_kind("line", HUES[0]) if np.allclose(np.mean(s.points, axis=0), goal)]
    wall = [s for s in canvas.of_kind("line", STYLE.wall)]
    assert wall and np.allclose(wall[0].points, view.to_px([(-5, -8), (5, -8)]))


def test_labels_off_by_layer_and_selection_describes_the_robot():
    canvas, _ = drawn(known_frame(), Layers(labels=False, selected=0))
    texts = canvas.texts()
    assert "rock" not in texts and "b" not in texts       # the selected robot keeps its label
    assert "a (robot)" in texts and "priority 0" in texts and "maneuver: slowing" in texts
    assert "warning b: ttc 0.50 s" in texts


def test_hovered_and_selected_bodies_are_labelled_even_with_labels_off():
    canvas, _ = drawn(known_frame(), Layers(labels=False, hovered=2))
    assert "rock" in canvas.texts() and "a" not in canvas.texts()


def test_selected_robot_shows_its_goal_line_and_velocity_arrows_are_optional():
    frame = known_frame(vel=np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 0.0]]))
    canvas, view = drawn(frame, Layers(selected=0, velocity=True))
    px, goal = view.to_px(frame.pos), view.to_px((8.0, 8.0))
    goal_dashes = [s for s in canvas.shapes if s.kind == "line" and all(on_segment(p, px[0], goal) for p in s.points)]
    assert len(goal_dashes) > 3
    arrow = [s for s in canvas.of_kind("line", STYLE.muted) if s.width == 2]
    assert arrow and arrow[0].points[1][0] - arrow[0].points[0][0] == pytest.approx(view.scale, abs=0.5)
    plain, _ = drawn(frame)
    assert not [s for s in plain.of_kind("line", STYLE.muted) if s.width == 2]


def test_trails_fade_from_pale_to_strong():
    trail = np.stack([np.array([[x, 0.0], [4.0, 3.0], [-6.0, 5.0]]) for x in np.linspace(-4, 0, 9)])
    canvas, _ = drawn(known_frame(trails=trail))
    shades = STYLE.trail_colors(HUES[0])
    pieces = [s for s in canvas.of_kind("polyline") if s.color in shades]
    assert [shades.index(p.color) for p in pieces] == [0, 1, 2, 3]
    assert pieces[0].points[0][0] < pieces[-1].points[-1][0]
    assert all(p.width == 1 for p in pieces)            # thinner than warning lines (2 px)


def test_frames_of_a_real_run_follow_the_simulation():
    sim = Simulation(load_scenario(SCENARIOS / "thesis_two_robots.yaml"))
    history = History(Facts.from_sim(sim))
    for _ in range(12):
        record = sim.step()
        history.observe(record)
    frame = history.frame(sim, record)
    canvas, view = drawn(frame)
    assert frame.step == 11 and len(frame.warn_i) == len(record.forecast)
    assert frame.trails.shape[1] == 2 and len(frame.trails) >= 2
    assert filled_circles_at(canvas, view.to_px(record.pos[0]), HUES[0])


def test_view_round_trip_zoom_and_pick():
    view = View.fit((-1, -2, 3, 2), (0, 40, 400, 400), margin=0.1)
    pts = np.array([[0.5, 0.5], [-1.0, 2.0]])
    assert np.allclose(view.to_world(view.to_px(pts)), pts)
    anchor = view.to_px((1.0, 1.0))
    view.zoom_at(anchor, 2.0)
    assert np.allclose(view.to_px((1.0, 1.0)), anchor)
    radius = np.array([0.2, 0.2])
    assert pick(view, view.to_px(pts[1]) + 2, pts, radius) == 1
    assert pick(view, view.to_px((2.5, -1.5)), pts, radius) is None


def test_pygame_backend_paints_the_robot_colour():
    from collision_course.render.pygame_canvas import PygameCanvas, new_surface

    frame = known_frame()
    canvas = PygameCanvas(new_surface((480, 480)))
    view = draw_frame(canvas, frame, layers=Layers(labels=False))
    x, y = view.to_px(frame.pos[1]).round().astype(int) + np.array([-3, 3])   # off the heading mark
    assert tuple(canvas.surface.get_at((int(x), int(y))))[:3] == HUES[1]


def pair_frame(gap_m: float, half_world: float, radius: float = 0.2) -> Frame:
    facts = Facts("pair", ("p", "q"), 2, np.array([radius, radius]), np.array([0.0, 0.0]),
                  np.full((2, 2), np.nan), (-half_world, -half_world, half_world, half_world), (), 0.1)
    return Frame(facts, 0.0, 0, np.array([[0.0, 0.0], [gap_m, 0.0]]), np.zeros((2, 2)), np.zeros(2),
                 np.zeros(2, np.int8), np.zeros(2, bool), np.empty(0, int), np.empty(0, int), np.empty(0),
                 "cpa", "none")


def blobs_between(frame: Frame, size=(640, 640)) -> int:
    """Connected non-background blobs in a window around the pair, on real pixels."""
    from scipy import ndimage

    from collision_course.render.pygame_canvas import PygameCanvas, new_surface, pygame

    canvas = PygameCanvas(new_surface(size))
    view = draw_frame(canvas, frame, layers=Layers(labels=False))
    rgb = pygame.surfarray.array3d(canvas.surface).transpose(1, 0, 2).astype(int)
    (x0, y0), (x1, _) = view.to_px(frame.pos).round().astype(int)
    pad = int(max(frame.facts.radius) * view.scale) + 12
    window = rgb[y0 - pad: y0 + pad, x0 - pad: x1 + pad]
    ink = np.abs(window - np.array(STYLE.ground)).sum(axis=2) > 120
    return ndimage.label(ink)[1]


@pytest.mark.parametrize("half_world", [5.0, 30.0, 60.0])
def test_two_robots_one_metre_apart_are_two_blobs_at_the_default_size(half_world):
    """Small bodies are drawn enlarged, but never so much that neighbours merge into one blob."""
    assert blobs_between(pair_frame(1.0, half_world)) == 2


def test_bodies_that_really_overlap_are_drawn_overlapping():
    assert blobs_between(pair_frame(0.3, 30.0)) == 1


def test_enlarged_bodies_are_noted_in_the_hud():
    canvas, view = drawn(pair_frame(1.0, 60.0), size=(640, 640))
    assert 0.2 * view.scale < STYLE.min_radius_px((640, 640))
    assert any(t.startswith("bodies drawn up to") for t in canvas.texts())
    canvas, _ = drawn(pair_frame(1.0, 5.0), size=(640, 640))
    assert not any(t.startswith("bodies drawn up to") for t in canvas.texts())


def text_rect(canvas, s):
    from collision_course.render.canvas import anchored

    w, h = canvas.text_size(s.text, s.size)
    x, y = anchored(s.points[0], w, h, s.anchor)
    return (x, y, w, h)


def crowded_frame(n_side: int = 7, spacing: float = 0.7) -> Frame:
    xs, ys = np.meshgrid(np.arange(n_side) * spacing, np.arange(n_side) * spacing)
    pos = np.column_stack((xs.ravel(), ys.ravel()))
    n = len(pos)
    ids = tuple(f"robot{k:02d}" for k in range(n))
    facts = Facts("crowd", ids, n, np.full(n, 0.25), np.zeros(n), np.full((n, 2), np.nan),
                  (-4.0, -4.0, n_side * spacing + 3, n_side * spacing + 3), (), 0.1)
    return Frame(facts, 0.0, 0, pos, np.zeros((n, 2)), np.zeros(n), np.zeros(n, np.int8), np.zeros(n, bool),
                 np.empty(0, int), np.empty(0, int), np.empty(0), "cpa", "none")


@pytest.mark.parametrize("size", [(480, 480), (640, 640), (1280, 720)])
def test_labels_in_a_crowded_frame_never_overlap_each_other_or_other_bodies(size):
    frame = crowded_frame()
    canvas, view = drawn(frame, Layers(labels=True), size=size)      # 49 robots: more than shown by default
    ids = set(frame.facts.ids)
    labels = [s for s in canvas.of_kind("text") if s.text in ids]
    assert 5 <= len(labels) < len(ids)                  # some fit, the rest are left out
    rects = [text_rect(canvas, s) for s in labels]
    for k, (x, y, w, h) in enumerate(rects):
        for (x2, y2, w2, h2) in rects[k + 1:]:
            assert x + w <= x2 or x2 + w2 <= x or y + h <= y2 or y2 + h2 <= y
    px, r = view.to_px(frame.pos), 0.25 * view.scale
    for s, (x, y, w, h) in zip(labels, rects):
        own = frame.facts.ids.index(s.text)
        for k, (cx, cy) in enumerate(px.tolist()):
            if k != own:
                assert x + w <= cx - r or cx + r <= x or y + h <= cy - r or cy + r <= y


def test_a_car_is_a_rounded_rectangle_its_wheelbase_long_and_driven_robots_show_their_front():
    import dataclasses
    base = known_frame()
    facts = dataclasses.replace(base.facts, drive=np.array([3, 2], np.int8), wheelbase=np.array([1.2, 0.0]))
    canvas, view = drawn(known_frame(facts=facts))
    cars = [s for s in canvas.of_kind("polygon", STYLE.ink) if s.width > 0]
    assert len(cars) == 1                                     # robot a only: b is a diff drive
    pts = np.array(cars[0].points)
    centre = view.to_px(np.array([[0.0, 0.0]]))[0]
    assert np.allclose(pts.mean(axis=0), centre, atol=1.0)
    along = np.ptp(pts[:, 0])                                 # heading 0: the long side is along x
    assert along == pytest.approx((1.2 + 0.7 * 0.5) * view.scale, rel=0.05)
    assert np.ptp(pts[:, 1]) < along
    # both driven robots get a tick that reaches out of the disc, along the heading
    r = 0.5 * view.scale
    for k, heading in ((0, 0.0), (1, np.pi / 2)):
        c = view.to_px(base.pos[k:k + 1])[0]
        tip = c + 1.45 * r * np.array([np.cos(heading), -np.sin(heading)])
        assert any(np.allclose(s.points[1], tip, atol=1.0) for s in canvas.of_kind("line", STYLE.ink))


def test_omni_robots_get_no_drive_marks():
    canvas, _ = drawn(known_frame())
    assert not [s for s in canvas.of_kind("polygon", STYLE.ink) if s.width > 0]
