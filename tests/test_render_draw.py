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
from collision_course.render.style import PRIORITY_RAMP, Style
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


def test_robots_are_filled_circles_coloured_by_priority_at_their_pixels():
    frame = known_frame()
    canvas, view = drawn(frame)
    px = view.to_px(frame.pos)
    assert filled_circles_at(canvas, px[0], PRIORITY_RAMP[0])        # a: lowest priority
    assert filled_circles_at(canvas, px[1], PRIORITY_RAMP[-1])       # b: highest priority
    assert filled_circles_at(canvas, px[2], STYLE.obstacle)
    fills = [s for s in canvas.of_kind("circle", PRIORITY_RAMP[0]) if s.width == 0]
    assert fills[0].radius == pytest.approx(0.5 * view.scale)


def test_world_fits_with_margin_and_y_axis_points_up():
    frame = known_frame()
    canvas, view = drawn(frame)
    px = view.to_px(frame.pos)
    assert px[1, 1] < px[0, 1]            # b is higher in the world, so nearer the top
    assert px[1, 0] > px[0, 0]
    corners = view.to_px([(-10, -10), (10, 10)])
    assert corners[0, 1] > corners[1, 1]
    assert (corners >= 8).all() and (corners <= 472).all()


def test_warning_is_a_line_of_sight_coloured_by_time_to_contact():
    frame = known_frame()
    canvas, view = drawn(frame)
    px = view.to_px(frame.pos)
    red = STYLE.ttc_color(0.5)
    los = [s for s in canvas.of_kind("line", red) if np.allclose(s.points, px[:2], atol=0.01)]
    assert len(los) == 1
    assert STYLE.ttc_color(1.5) != red and STYLE.ttc_color(float("inf")) == STYLE.unknown_ttc
    hidden, _ = drawn(frame, Layers(los=False))
    assert not [s for s in hidden.of_kind("line", red) if np.allclose(s.points, px[:2], atol=0.01)]


def test_maneuvers_ring_the_robot_and_contacts_flash_red():
    frame = known_frame(flags=np.array([SLOW | TURN, 0], np.int8))
    canvas, view = drawn(frame)
    px = view.to_px(frame.pos)
    for color in (STYLE.slow, STYLE.turn):
        rings = [s for s in canvas.of_kind("circle", color) if s.width > 0 and np.allclose(s.points[0], px[0])]
        assert len(rings) == 1 and rings[0].radius > 0.5 * view.scale
    flash = canvas.of_kind("circle", STYLE.contact)
    assert flash and np.allclose(flash[0].points[0], view.to_px((1.0, 1.0)))


def test_hud_legend_labels_goal_and_wall():
    canvas, view = drawn(known_frame())
    texts = canvas.texts()
    assert "t 1.50 s   step 15" in texts
    assert any("contacts 3" in t and "warnings 1" in t for t in texts)
    assert "predictor cpa" in texts and "avoidance priority" in texts
    assert {"a", "b", "rock"} <= set(texts)
    assert {"low priority", "high priority", "obstacle", "goal", "ttc < 1 s", "slowing", "contact"} <= set(texts)
    goal = view.to_px((8.0, 8.0))
    assert [s for s in canvas.of_kind("line", PRIORITY_RAMP[0]) if np.allclose(np.mean(s.points, axis=0), goal)]
    wall = [s for s in canvas.of_kind("line", STYLE.wall)]
    assert wall and np.allclose(wall[0].points, view.to_px([(-5, -8), (5, -8)]))


def test_labels_off_by_layer_and_selection_describes_the_robot():
    canvas, _ = drawn(known_frame(), Layers(labels=False, selected=0))
    texts = canvas.texts()
    assert "a" not in texts and "rock" not in texts
    assert "a (robot)" in texts and "priority 0" in texts and "maneuver: slowing" in texts
    assert "warning b: ttc 0.50 s" in texts


def test_trails_fade_from_pale_to_strong():
    trail = np.stack([np.array([[x, 0.0], [4.0, 3.0], [-6.0, 5.0]]) for x in np.linspace(-4, 0, 9)])
    canvas, _ = drawn(known_frame(trails=trail))
    shades = STYLE.trail_colors(PRIORITY_RAMP[0])
    pieces = [s for s in canvas.of_kind("polyline") if s.color in shades]
    assert [shades.index(p.color) for p in pieces] == [0, 1, 2, 3]
    assert pieces[0].points[0][0] < pieces[-1].points[-1][0]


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
    assert filled_circles_at(canvas, view.to_px(record.pos[0]), PRIORITY_RAMP[-1])   # r1, priority 10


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
    assert tuple(canvas.surface.get_at((int(x), int(y))))[:3] == PRIORITY_RAMP[-1]
