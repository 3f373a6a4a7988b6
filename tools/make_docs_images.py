#!/usr/bin/env python3
"""Regenerate the documentation's pictures from the shipped scenarios, so they never go stale.

    .venv/bin/python tools/make_docs_images.py                 # demo.gif and the gallery -> docs/
    .venv/bin/python tools/make_docs_images.py --out /tmp/d    # the same, somewhere else
    .venv/bin/python tools/make_docs_images.py --jobs all      # also avoidance_compare.png and docs/thesis/

Jobs (comma-separated with --jobs; default demo,gallery):
  demo     OUT/demo.gif: circle_swap_12, 480x480, every 2nd step (the README's animation).
  gallery  OUT/gallery/*.png, 640x640 stills: the thesis pair, a dense crossing with warnings,
           priority_orca in a circle swap, the intersection with walls. Each still is the
           recorded frame with the most warnings on screen (closest approach on ties), drawn
           by the same draw_frame as every GIF and the viewer.
  compare  OUT/avoidance_compare.png: `compare` on the five scenarios of docs/avoidance.md,
           3 seeds (several minutes on 2 cores).
  thesis   OUT/thesis/*.png and OUT/thesis.md's tables: tools/reproduce_thesis.py --docs.

Writes only under --out (runs go to a temporary folder that is removed); every file is
written under a temporary name and renamed, so a stopped run leaves the old picture whole.
Prints what it wrote with the contacts it saw, so a changed picture is explained.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
JOBS = ("demo", "gallery", "compare", "thesis")
DEFAULT_JOBS = "demo,gallery"
STILL_SIZE = (640, 640)
# (file name, scenario, avoidance override or None, caption for the README)
GALLERY = [
    ("thesis_pair.png", "thesis_two_robots.yaml", None, "the thesis pair: a warning, and the lower priority gives way"),
    ("dense_crossing.png", "dense_crossing.yaml", None, "dense crossing: 24 robots, two flows, warnings by time to contact"),
    ("swap_priority_orca.png", "circle_swap_12.yaml", "priority_orca", "priority_orca in a 12-robot swap"),
    ("intersection.png", "intersection.yaml", None, "intersection with walls and two carts"),
]
COMPARE_SCENARIOS = ["dense_crossing", "circle_swap_50", "corridor_flows", "intersection", "mixed_priorities"]


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                epilog="jobs: " + ", ".join(JOBS) + "; 'all' runs every one",
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default=str(ROOT / "docs"), metavar="DIR",
                   help="folder to write into (default: the repository's docs/)")
    p.add_argument("--jobs", default=DEFAULT_JOBS, metavar="A,B",
                   help=f"which pictures to make (default: {DEFAULT_JOBS})")
    args = p.parse_args(argv)
    jobs = list(JOBS) if args.jobs.strip() == "all" else [j.strip() for j in args.jobs.split(",") if j.strip()]
    unknown = [j for j in jobs if j not in JOBS]
    if unknown or not jobs:
        p.error(f"--jobs {args.jobs!r}: expected some of {', '.join(JOBS)} or 'all'")
    args.jobs = jobs
    return args


def load(name: str, avoidance: str | None = None):
    from collision_course.scenario import load_scenario
    from collision_course.scenario.schema import PluginSpec

    sc = load_scenario(SCENARIOS / name)
    return sc.model_copy(update={"avoidance": PluginSpec(kind=avoidance)}) if avoidance else sc


def make_demo(out: Path, work: Path) -> str:
    import argparse as ap

    from collision_course.render.output import frame_listeners
    from collision_course.study.runner import run_to_folder

    target = out / "demo.gif"
    args = ap.Namespace(gif=str(target), mp4=None, frames=None, fps=None, every=2, size="480x480", plots=False)
    summary = run_to_folder(load("circle_swap_12.yaml"), work / "demo", listeners=frame_listeners(args))
    return f"{target}: circle_swap_12, {summary['steps']} steps, {summary['contacts']} contacts"


def action_frame(rec) -> int:
    """The frame with the most active warnings; among equals, the closest approach of two robots.

    Warnings are what the stills are about; the closest approach among those frames is where
    avoidance (or its failure) shows best.
    """
    from scipy.spatial import cKDTree

    nr = rec.facts.n_robots
    best, key = 0, None
    for m in range(len(rec)):
        pos = rec.pos[m, :nr]
        d, _ = cKDTree(pos).query(pos, k=2)
        score = (len(rec.frame(m).warn_i), -float(d[:, 1].min()))
        if key is None or score > key:
            best, key = m, score
    return best


def still_view(canvas, frame):
    """A view of what this frame shows (bodies, trails, open goals, walls), a little padded."""
    import numpy as np

    from collision_course.render.camera import View
    from collision_course.render.draw import Layers, frame_layout
    from collision_course.render.scene import padded_extent

    facts = frame.facts
    goals = facts.goals[~frame.done]
    pts = [frame.pos, frame.trails.reshape(-1, 2), goals] + [w.points for w in facts.walls]
    box = padded_extent(np.concatenate(pts), facts.bounds, 1.0 + 3 * float(facts.radius.max()))
    return View.fit(box, frame_layout(canvas, frame, Layers()).world, margin=0.02)


def save_png(surface, path: Path) -> None:
    from collision_course.render.pygame_canvas import pygame

    tmp = path.with_name(f".{path.stem}.part.png")
    pygame.image.save(surface, str(tmp))
    os.replace(tmp, path)


def make_gallery(out: Path, work: Path) -> list[str]:
    from collision_course.render.draw import draw_frame
    from collision_course.render.pygame_canvas import PygameCanvas, new_surface
    from collision_course.render.replay import Recording
    from collision_course.study.runner import run_to_folder

    folder = out / "gallery"
    folder.mkdir(parents=True, exist_ok=True)
    lines = []
    for name, scenario, avoidance, _ in GALLERY:
        run = work / Path(name).stem
        summary = run_to_folder(load(scenario, avoidance), run)
        rec = Recording(run)
        m = action_frame(rec)
        frame = rec.frame(m)
        canvas = PygameCanvas(new_surface(STILL_SIZE))
        draw_frame(canvas, frame, still_view(canvas, frame))
        save_png(canvas.surface, folder / name)
        lines.append(f"{folder / name}: {scenario} ({summary['avoidance']}), t {frame.t:.1f} s, "
                     f"{len(frame.warn_i)} warnings on screen, {summary['contacts']} contacts in the run")
    return lines


def make_compare(out: Path, work: Path) -> str:
    from collision_course.cli.main import main as cli

    target = work / "compare"
    paths = [str(SCENARIOS / f"{s}.yaml") for s in COMPARE_SCENARIOS]
    code = cli(["compare", *paths, "--seeds", "3", "--out", str(target), "--quiet"])
    if code:
        raise SystemExit(f"make_docs_images: compare failed (exit {code})")
    tmp = out / ".avoidance_compare.part.png"
    shutil.copyfile(target / "contacts_vs_extra_time.png", tmp)
    os.replace(tmp, out / "avoidance_compare.png")
    return f"{out / 'avoidance_compare.png'}: compare of {', '.join(COMPARE_SCENARIOS)}, 3 seeds"


def make_thesis(out: Path, work: Path) -> str:
    doc = out / "thesis.md"
    if not doc.is_file():
        raise SystemExit(f"make_docs_images: --jobs thesis needs {doc} (its tables are rewritten in place)")
    cmd = [sys.executable, str(ROOT / "tools" / "reproduce_thesis.py"), "--out", str(work / "thesis"),
           "--docs", str(doc)]
    subprocess.run(cmd, check=True)
    return f"{out / 'thesis'}: tools/reproduce_thesis.py --docs {doc}"


def main(argv=None) -> int:
    args = parse_args(argv)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise SystemExit(f"make_docs_images: --out {out}: exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="docs-images-"))
    try:
        for job in args.jobs:
            result = {"demo": make_demo, "gallery": make_gallery, "compare": make_compare,
                      "thesis": make_thesis}[job](out, work)
            for line in result if isinstance(result, list) else [result]:
                print(f"make_docs_images: {line}", flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
