"""The viewer's event handling, headless: post pygame events, run one loop turn, check the effect."""
import os

os.environ["SDL_VIDEODRIVER"] = "dummy"
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

from pathlib import Path

import pytest
from PIL import Image

from collision_course.policies import POLICIES
from collision_course.predictors import PREDICTORS
from collision_course.render.viewer import Viewer, pygame
from collision_course.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


@pytest.fixture
def viewer(tmp_path):
    v = Viewer(load_scenario(SCENARIOS / "circle_swap_12.yaml"), (480, 480), out_dir=tmp_path)   # dt 0.05
    assert v.frame(real_dt=0.0) and v.sim.step_index == 0      # the first picture, no time yet
    yield v
    v.close()


def key(v, k, unicode=""):
    pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=k, unicode=unicode, mod=0))
    return v.frame(real_dt=0.0)


def click(v, px, to=None):
    pygame.event.post(pygame.event.Event(pygame.MOUSEBUTTONDOWN, button=1, pos=px))
    if to is not None:
        pygame.event.post(pygame.event.Event(pygame.MOUSEMOTION, pos=to, rel=(to[0] - px[0], to[1] - px[1]),
                                             buttons=(1, 0, 0)))
    pygame.event.post(pygame.event.Event(pygame.MOUSEBUTTONUP, button=1, pos=to or px))
    v.frame(real_dt=0.0)


def test_time_runs_in_whole_steps_at_real_time_times_speed(viewer):
    viewer.frame(real_dt=0.1)
    assert viewer.sim.step_index == 2
    key(viewer, pygame.K_PLUS, "+")
    assert viewer.speed == 2.0
    viewer.frame(real_dt=0.1)
    assert viewer.sim.step_index == 6
    key(viewer, pygame.K_MINUS, "-")
    key(viewer, pygame.K_MINUS, "-")
    assert viewer.speed == 0.5


def test_pause_really_stops_time_and_right_takes_exactly_one_step(viewer):
    viewer.frame(real_dt=0.05)
    key(viewer, pygame.K_SPACE, " ")
    assert viewer.paused
    before, t = viewer.sim.step_index, viewer.sim.t
    for _ in range(5):
        viewer.frame(real_dt=1.0)
    assert (viewer.sim.step_index, viewer.sim.t) == (before, t)
    key(viewer, pygame.K_RIGHT)
    assert viewer.sim.step_index == before + 1 and viewer.paused
    assert viewer.current_frame().step == before
    key(viewer, pygame.K_SPACE, " ")
    viewer.frame(real_dt=0.05)
    assert viewer.sim.step_index == before + 2


def test_click_selects_the_robot_under_the_mouse(viewer):
    frame = viewer.current_frame()
    for k in (0, 5):
        click(viewer, tuple(viewer.view.to_px(frame.pos[k]).round().astype(int).tolist()))
        assert viewer.layers.selected == k
    click(viewer, (240, 250))             # the empty centre of the circle
    assert viewer.layers.selected is None


def test_drag_pans_without_selecting_and_wheel_zooms(viewer):
    ox, oy, scale = viewer.view.ox, viewer.view.oy, viewer.view.scale
    start = tuple(viewer.view.to_px(viewer.current_frame().pos[0]).round().astype(int).tolist())
    click(viewer, start, to=(start[0] + 30, start[1] - 20))
    assert viewer.layers.selected is None
    assert (viewer.view.ox - ox, viewer.view.oy - oy) == pytest.approx((30, -20))
    pygame.event.post(pygame.event.Event(pygame.MOUSEWHEEL, x=0, y=1, flipped=False))
    viewer.frame(real_dt=0.0)
    assert viewer.view.scale == pytest.approx(1.2 * scale)
    key(viewer, pygame.K_f, "f")
    assert viewer.view.scale == pytest.approx(scale)


def test_layer_toggles_and_help(viewer):
    key(viewer, pygame.K_l, "l")
    key(viewer, pygame.K_t, "t")
    key(viewer, pygame.K_n, "n")
    key(viewer, pygame.K_h, "h")
    assert (viewer.layers.los, viewer.layers.trails, viewer.layers.labels, viewer.show_help) == (False, False, False, True)


def test_p_and_a_switch_plugins_live_and_r_restarts_with_them(viewer):
    viewer.frame(real_dt=0.5)
    assert viewer.sim.predictor_spec.kind == "cpa"
    names = PREDICTORS.names()
    key(viewer, pygame.K_p, "p")
    expected = names[(names.index("cpa") + 1) % len(names)]
    assert viewer.sim.predictor_spec.kind == expected and viewer.sim.step_index == 10
    policies = POLICIES.names()
    key(viewer, pygame.K_a, "a")
    assert viewer.sim.avoidance_spec.kind == policies[(policies.index("priority") + 1) % len(policies)]
    key(viewer, pygame.K_r, "r")
    assert viewer.sim.step_index == 0 and viewer.sim.predictor_spec.kind == expected


def test_screenshot_and_gif_recording(viewer, tmp_path):
    key(viewer, pygame.K_s, "s")
    shots = list(tmp_path.glob("*.png"))
    assert len(shots) == 1 and Image.open(shots[0]).size == (480, 480)
    key(viewer, pygame.K_g, "g")
    for _ in range(4):
        viewer.frame(real_dt=0.05)
    key(viewer, pygame.K_g, "g")
    gifs = list(tmp_path.glob("*.gif"))
    assert len(gifs) == 1
    with Image.open(gifs[0]) as gif:
        assert gif.n_frames == 4 and gif.size == (480, 480)


def test_quit_ends_the_loop(viewer):
    assert key(viewer, pygame.K_q, "q") is False
    pygame.event.post(pygame.event.Event(pygame.QUIT))
    assert viewer.frame(real_dt=0.0) is False
