#!/usr/bin/env python3
"""Rendering benchmark: the numbers behind the targets in docs/rendering.md.

    .venv/bin/python tools/bench_render.py            # all three parts, each in a fresh process
    .venv/bin/python tools/bench_render.py speed      # draw + encode frames/s, 100 robots, 640x640
    .venv/bin/python tools/bench_render.py memory     # peak RSS growth over a 3,000-frame GIF
    .venv/bin/python tools/bench_render.py viewer     # uncapped viewer loop with 200 robots

Targets (issue 5): at least 150 frames/s for draw + GIF encode with 100 robots at 640x640;
under 300 MB peak memory growth for 3,000 frames at 640x640; the viewer at 60 fps with 200
robots. Each part runs in its own process so one part's peak memory never hides another's.
"""
from __future__ import annotations

import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

SIZE = (640, 640)
REPEATS = 5     # the machine is shared: report the best (capability) and the median (typical)


def circle_scenario(n: int, duration: float, dt: float = 0.05):
    """n robots on a circle, each bound for the opposite point: crowded, many warnings."""
    from collision_course.scenario.loader import scenario_from_data

    ring = max(4.0, n * 0.7 / (2 * math.pi))
    robots = []
    for k in range(n):
        a = 2 * math.pi * k / n
        x, y = ring * math.cos(a), ring * math.sin(a)
        robots.append({"id": f"r{k:03d}", "position": [round(x, 4), round(y, 4)], "heading": math.degrees(a) + 180,
                       "speed": 1.0, "radius": 0.25, "priority": k % 3, "goal": [round(-x, 4), round(-y, 4)]})
    half = ring + 2
    return scenario_from_data({"name": f"bench_circle_{n}", "world": {"bounds": [-half, -half, half, half],
                               "dt": dt, "duration": duration}, "robots": robots,
                               "predictor": {"kind": "cpa", "horizon": 2.0}, "avoidance": {"kind": "priority"}})


def rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def bench_speed() -> None:
    """Frames/s of History + draw_frame + each writer, over recorded steps of a 100-robot run."""
    from collision_course.render.draw import Layers, fitted_view
    from collision_course.render.gif import GifWriter
    from collision_course.render.mp4 import Mp4Writer
    from collision_course.render.pygame_canvas import PygameCanvas, new_surface
    from collision_course.render.scene import Facts, History
    from collision_course.render.style import Style
    from collision_course.sim.simulation import Simulation

    sim = Simulation(circle_scenario(100, 20.0), keep_events=False)
    records = [sim.step() for _ in range(300)]
    warnings = sum(len(r.forecast) for r in records) / len(records)
    tmp = Path(tempfile.mkdtemp())
    canvas = PygameCanvas(new_surface(SIZE))
    view = fitted_view(canvas, History(Facts.from_sim(sim)).state_frame(sim), Layers())
    for name, make in (("draw only", lambda: None),
                       ("draw + GIF", lambda: GifWriter(tmp / "b.gif", SIZE, 20, Style().palette())),
                       ("draw + MP4", lambda: Mp4Writer(tmp / "b.mp4", SIZE, 20))):
        runs = sorted(_frames_per_second(sim, records, canvas, view, make()) for _ in range(REPEATS))
        print(f"{name:12s}: best {runs[-1]:6.1f}, median {runs[len(runs) // 2]:6.1f} frames/s "
              f"(100 robots, {SIZE[0]}x{SIZE[1]}, {warnings:.0f} warning lines a frame on average)")


def _frames_per_second(sim, records, canvas, view, writer) -> float:
    from collision_course.render.draw import draw_frame
    from collision_course.render.scene import Facts, History

    history = History(Facts.from_sim(sim))
    start = time.perf_counter()
    for rec in records:
        history.observe(rec)
        draw_frame(canvas, history.frame(sim, rec), view)
        if writer:
            writer.add(canvas.surface)
    if writer:
        writer.close()
    return len(records) / (time.perf_counter() - start)


def bench_memory(frames: int = 3000) -> None:
    """Peak RSS growth while a run of `frames` steps streams a GIF at 640x640."""
    import argparse

    from collision_course.render.output import frame_listeners
    from collision_course.sim.simulation import Simulation

    out = Path(tempfile.mkdtemp()) / "long.gif"
    args = argparse.Namespace(gif=str(out), mp4=None, frames=None, fps=None, every=1,
                              size=f"{SIZE[0]}x{SIZE[1]}", plots=False)
    sim = Simulation(circle_scenario(40, frames * 0.05), listeners=frame_listeners(args), keep_events=False)
    sim.run(steps=20)                       # warm up: imports, fonts, text cache, ffmpeg-free
    base = rss_mb()
    start = time.perf_counter()
    sim.run()
    took = time.perf_counter() - start
    print(f"GIF of {sim.step_index + 1} frames at {SIZE[0]}x{SIZE[1]} (40 robots): peak memory growth "
          f"{rss_mb() - base:.1f} MB over a {base:.0f} MB base; {out.stat().st_size / 1e6:.1f} MB file; "
          f"{(sim.step_index - 20) / took:.0f} steps/s including the simulation")
    print(f"  (holding {frames} RGB frames instead would take {frames * SIZE[0] * SIZE[1] * 3 / 1e6:.0f} MB)")


def bench_viewer(n: int = 200, frames: int = 300) -> None:
    """The viewer's loop uncapped (no 60 fps sleep), one control step and one redraw a turn."""
    from collision_course.render.viewer import Viewer

    v = Viewer(circle_scenario(n, 60.0), (900, 900))
    v.fps = 0                               # Clock.tick(0) does not sleep
    for _ in range(10):
        v.frame(real_dt=v.sim.dt)
    start = time.perf_counter()
    for _ in range(frames):
        v.frame(real_dt=v.sim.dt)
    fps = frames / (time.perf_counter() - start)
    print(f"viewer      : {fps:7.1f} frames/s uncapped ({n} robots, 900x900, a step and a redraw each; "
          f"dummy video driver)")
    v.close()


PARTS = {"speed": bench_speed, "memory": bench_memory, "viewer": bench_viewer}


def main(argv: list[str]) -> int:
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1],
                                 epilog="\n".join(__doc__.splitlines()[2:]),
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("part", nargs="?", choices=list(PARTS), help="one part only (default: all, "
                    "each in a fresh process)")
    args = ap.parse_args(argv)
    if args.part:
        PARTS[args.part]()
        return 0
    for part in PARTS:
        subprocess.run([sys.executable, __file__, part], check=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
