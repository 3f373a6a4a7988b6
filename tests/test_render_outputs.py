"""GIF, MP4 and PNG outputs of `run`: frame counts, sizes, durations, readable files."""
import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import argparse
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from collision_course.cli.main import main as cli
from collision_course.errors import UserError
from collision_course.render.output import frame_listeners, parse_size
from collision_course.scenario import load_scenario
from collision_course.study.runner import run_to_folder

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
THESIS = SCENARIOS / "thesis_two_robots.yaml"     # dt 0.1 s, 80 steps


def render_args(**kw) -> argparse.Namespace:
    base = dict(gif=None, mp4=None, frames=None, fps=None, every=1, size="160x120", plots=False)
    base.update(kw)
    return argparse.Namespace(**base)


def run_with(tmp_path, **kw):
    listeners = frame_listeners(render_args(**kw))
    run_to_folder(load_scenario(THESIS), tmp_path / "out", listeners=listeners)


def gif_durations(path):
    with Image.open(path) as im:
        out = []
        for k in range(im.n_frames):
            im.seek(k)
            out.append(im.info["duration"])
        return im.size, out


def test_gif_has_one_frame_per_drawn_step_plus_the_end_at_real_time(tmp_path):
    run_with(tmp_path, gif=str(tmp_path / "a.gif"), every=2)
    size, durations = gif_durations(tmp_path / "a.gif")
    assert size == (160, 120)
    assert len(durations) == 80 // 2 + 1
    assert durations[:-1] == [200] * 40            # 1 / (dt * every) = 5 frames/s
    assert durations[-1] == 1500                   # the end is held before the loop restarts


def test_gif_frame_rate_option_and_no_partial_file_left(tmp_path):
    run_with(tmp_path, gif=str(tmp_path / "b.gif"), fps=25, every=4)
    _, durations = gif_durations(tmp_path / "b.gif")
    assert len(durations) == 21 and set(durations[:-1]) == {40}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.gif", "out"]


def test_gif_delays_do_not_drift_at_thirty_frames_a_second(tmp_path):
    run_with(tmp_path, gif=str(tmp_path / "c.gif"), fps=30)
    _, durations = gif_durations(tmp_path / "c.gif")
    assert set(durations[:-1]) == {30, 40}
    assert sum(durations[:-1]) == pytest.approx(80 * 1000 / 30, abs=10)


def test_mp4_is_written_and_readable(tmp_path):
    import imageio_ffmpeg

    run_with(tmp_path, mp4=str(tmp_path / "v.mp4"), every=4)
    reader = imageio_ffmpeg.read_frames(str(tmp_path / "v.mp4"))
    meta = reader.__next__()
    frames = list(reader)
    assert tuple(meta["size"]) == (160, 120)
    assert meta["fps"] == pytest.approx(2.5)
    assert len(frames) == 21 and len(frames[0]) == 160 * 120 * 3


def test_png_frames_and_all_three_writers_share_one_drawing(tmp_path):
    frames = tmp_path / "frames"
    run_with(tmp_path, gif=str(tmp_path / "d.gif"), frames=str(frames), every=10)
    pngs = sorted(frames.glob("frame_*.png"))
    assert len(pngs) == 9
    first = np.asarray(Image.open(pngs[0]).convert("RGB"), dtype=int)
    assert first.shape == (120, 160, 3)
    with Image.open(tmp_path / "d.gif") as gif:
        quantised = np.asarray(gif.convert("RGB"), dtype=int)
    off = np.abs(first - quantised).max(axis=2)
    assert (off == 0).mean() > 0.9 and (off <= 16).mean() > 0.99   # text edges snap to palette greys


def test_run_command_writes_a_gif_without_a_display(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "SDL_VIDEODRIVER")}
    gif = tmp_path / "run.gif"
    done = subprocess.run([sys.executable, "-m", "collision_course.cli.main", "run", str(THESIS), "--out",
                           str(tmp_path / "o"), "--gif", str(gif), "--size", "200x200", "--every", "8"],
                          env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert Image.open(gif).n_frames == 11


@pytest.mark.parametrize("argv, message", [
    (["--size", "640"], "expected WIDTHxHEIGHT"),
    (["--size", "10x10"], "must be 64 to 8192"),
    (["--every", "0"], "--every 0"),
    (["--fps", "-1"], "--fps -1"),
])
def test_bad_render_options_are_user_errors(tmp_path, capsys, argv, message):
    code = cli(["run", str(THESIS), "--out", str(tmp_path / "o"), "--gif", str(tmp_path / "x.gif"), *argv])
    assert code == 2
    assert message in capsys.readouterr().err


def test_mp4_needs_even_sides():
    with pytest.raises(UserError, match="even"):
        frame_listeners(render_args(mp4="x.mp4", size="161x120"))
    assert parse_size(" 320X200 ") == (320, 200)
    assert frame_listeners(render_args()) == []


def test_mp4_without_the_video_extra_names_it_before_the_run(tmp_path, capsys, monkeypatch):
    """imageio-ffmpeg is the `video` extra: without it --mp4 is one line with the pip command,
    and nothing is simulated or written."""
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)        # import raises ImportError
    out = tmp_path / "o"
    code = cli(["run", str(THESIS), "--out", str(out), "--mp4", str(tmp_path / "v.mp4")])
    err = capsys.readouterr().err
    assert code == 2 and "pip install 'collision-course[video]'" in err and "Traceback" not in err
    assert not (tmp_path / "v.mp4").exists() and not (out / "trajectory.csv").exists()
    assert cli(["run", str(THESIS), "--out", str(out), "--gif", str(tmp_path / "a.gif")]) == 0   # GIFs need no extra


def test_the_core_never_imports_pygame():
    code = ("import sys, collision_course.sim.simulation, collision_course.study.runner, collision_course.render.plots, "
            "collision_course.render.draw, collision_course.cli.main as m; m.build_parser(); "
            "print('pygame' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "False", out.stderr
