"""The viewer's event handling, headless: post pygame events, run one loop turn, check the effect."""
import os

os.environ["SDL_VIDEODRIVER"] = "dummy"
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from collision_course.cli.main import main as cli
from collision_course.policies import POLICIES
from collision_course.predictors import PREDICTORS
from collision_course.render.replay import Recording
from collision_course.render.scene import Facts, History
from collision_course.render.viewer import Viewer, pygame
from collision_course.scenario import load_scenario
from collision_course.sim.simulation import Simulation
from collision_course.study.runner import run_to_folder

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


# --- replay of a recorded run ---------------------------------------------------------------
HEAD_ON = SCENARIOS / "head_on.yaml"


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A short run with contacts and warnings: head_on without avoidance."""
    out = tmp_path_factory.mktemp("rec") / "run"
    from collision_course.scenario.schema import PluginSpec

    sc = load_scenario(HEAD_ON).model_copy(update={"avoidance": PluginSpec(kind="none")})
    run_to_folder(sc, out)
    return out


def test_replay_frames_match_the_live_frames(recorded):
    rec = Recording(recorded)
    sc = rec.scenario
    sim = Simulation(sc, keep_events=False)
    history = History(Facts.from_sim(sim))
    checked = 0
    for m in range(len(rec) - 1):
        record = sim.step()
        history.observe(record)
        live, replay = history.frame(sim, record), rec.frame(m)
        assert replay.t == pytest.approx(live.t) and replay.step == live.step
        assert np.allclose(replay.pos, live.pos, atol=1e-5)
        assert (replay.contacts, replay.wall_contacts) == (live.contacts, live.wall_contacts)
        assert sorted(zip(replay.warn_i.tolist(), replay.warn_j.tolist())) == \
            sorted(zip(live.warn_i.tolist(), live.warn_j.tolist()))
        assert len(replay.flashes) == len(live.flashes)
        assert (replay.done == live.done).all()
        checked += 1
    assert checked > 20 and rec.frame(len(rec) - 1).contacts >= 1


def test_replay_jumps_to_contacts_and_warnings_and_steps_both_ways(recorded, tmp_path):
    rec = Recording(recorded)
    v = Viewer(recording=rec, size=(480, 480), out_dir=tmp_path)
    try:
        assert v.frame(real_dt=0.0) and v.index == 0
        key(v, pygame.K_w, "w")
        first_warning = v.index
        assert v.paused and len(v.current_frame().warn_i) >= 1
        assert len(rec.frame(first_warning - 1).warn_i) == 0 if first_warning else True
        key(v, pygame.K_c, "c")
        hit = v.index
        assert hit > first_warning and v.current_frame().contacts == 1 and rec.frame(hit - 1).contacts == 0
        assert v.current_frame().flashes
        key(v, pygame.K_LEFT)
        assert v.index == hit - 1
        key(v, pygame.K_RIGHT)
        key(v, pygame.K_RIGHT)
        assert v.index == hit + 1
        pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=pygame.K_c, unicode="C", mod=pygame.KMOD_SHIFT))
        v.frame(real_dt=0.0)
        assert v.index == hit                    # back to the contact
        key(v, pygame.K_HOME)
        assert v.index == 0
        key(v, pygame.K_END)
        assert v.index == len(rec) - 1 and v.finished
    finally:
        v.close()


def test_replay_plays_at_speed_and_the_timeline_scrubs(recorded, tmp_path):
    rec = Recording(recorded)
    v = Viewer(recording=rec, size=(480, 480), out_dir=tmp_path)
    try:
        v.frame(real_dt=0.0)
        v.frame(real_dt=5 * rec.dt)
        assert v.index == 5
        key(v, pygame.K_PLUS, "+")
        v.frame(real_dt=5 * rec.dt)
        assert v.index == 15
        x, y, w, h = v.timeline_rect()
        click(v, (int(x + w / 2), int(y + h / 2)))
        assert abs(rec.times[v.index] - (rec.times[0] + rec.times[-1]) / 2) <= rec.dt
        assert v.layers.selected is None          # a click on the timeline selects nobody
        key(v, pygame.K_h, "h")                   # the help lists the replay keys
        assert v.show_help
    finally:
        v.close()


def test_hover_labels_a_body(tmp_path):
    v = Viewer(load_scenario(SCENARIOS / "circle_swap_12.yaml"), (480, 480), out_dir=tmp_path)
    try:
        v.frame(real_dt=0.0)
        at = tuple(v.view.to_px(v.current_frame().pos[3]).round().astype(int).tolist())
        pygame.event.post(pygame.event.Event(pygame.MOUSEMOTION, pos=at, rel=(0, 0), buttons=(0, 0, 0)))
        v.frame(real_dt=0.0)
        assert v.layers.hovered == 3
    finally:
        v.close()


def test_headless_screenshot_of_a_scenario_and_of_a_run_folder(recorded, tmp_path, capsys):
    shot = tmp_path / "live.png"
    assert cli(["view", str(HEAD_ON), "--frames", "12", "--screenshot", str(shot), "--size", "320x240"]) == 0
    assert Image.open(shot).size == (320, 240)
    assert "step 12" in capsys.readouterr().out      # what the replay below shows (issue 26 item 10)
    shot2 = tmp_path / "sub" / "replay.png"
    assert cli(["view", str(recorded), "--frames", "12", "--screenshot", str(shot2)]) == 0
    img = Image.open(shot2)
    assert img.size == (640, 640) and len(img.getcolors(1 << 16)) > 20     # a real picture
    assert "step 12" in capsys.readouterr().out
    assert sorted(p.name for p in shot2.parent.iterdir()) == ["replay.png"]    # no temporary left


def test_view_bad_input_is_one_line_and_exit_2(recorded, tmp_path, capsys):
    assert cli(["view", str(tmp_path), "--screenshot", str(tmp_path / "a.png")]) == 2
    assert "no trajectory.csv" in capsys.readouterr().err
    assert cli(["view", str(HEAD_ON), "--frames", "3"]) == 2
    assert cli(["view", str(HEAD_ON), "--frames", "3", "--screenshot", str(tmp_path / "a.jpg")]) == 2
    assert cli(["view", str(recorded), "--seed", "3", "--screenshot", str(tmp_path / "a.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 3 and "Traceback" not in err


def view_process(args, env_changes):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER")}
    env.update(env_changes)
    return subprocess.Popen([sys.executable, "-m", "collision_course.cli.main", "view", *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="X11/Wayland display variables")
def test_no_display_is_exit_2_with_a_hint():
    p = view_process([HEAD_ON], {})
    _, err = p.communicate(timeout=60)
    assert p.returncode == 2
    assert "cannot open a window" in err and "use run --gif or view --screenshot" in err
    assert "Traceback" not in err


def test_sigterm_exits_143_and_closing_the_window_exits_0(tmp_path):
    p = view_process([HEAD_ON], {"SDL_VIDEODRIVER": "dummy"})
    assert "press h for the keys" in p.stdout.readline()
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 143 and "SIGTERM" in err
    v = Viewer(load_scenario(HEAD_ON), (320, 240), out_dir=tmp_path)
    pygame.event.post(pygame.event.Event(pygame.QUIT))
    v.run()                                  # returns: the loop ends normally, nothing raised
