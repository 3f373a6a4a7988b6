"""`collision-course view SCENARIO.yaml | OUTDIR`: the subcommand that opens the viewer.

Live for a scenario file, a replay for a run folder. Parses the arguments and hands over; the
window (keys, zoom, timeline, recording) is `render/viewer.py`, its world-to-pixel transform
`render/camera.py`, the recorded run `render/replay.py`.

`--frames N --screenshot F.png` draws without a window (no display needed): N control steps of
a scenario and the state they lead to, or the N-th recorded step of a run folder (the same
picture for the same run), saved as one PNG.
"""
from __future__ import annotations

from pathlib import Path

from ..errors import UserError
from .common import interruptible
from .run import load_with_overrides


def add_parser(sub) -> None:
    p = sub.add_parser("view", help="watch a scenario live, or replay a run folder, in a window (h shows the keys)",
                       description="Live: a scenario file. Replay: the --out folder of `run` (trajectory.csv "
                                   "or .parquet, events.jsonl, scenario.yaml), with a timeline, step back and jumps to "
                                   "contacts and warnings. With --screenshot, no window is opened.")
    p.add_argument("scenario", metavar="SCENARIO.yaml|OUTDIR")
    p.add_argument("--size", default=None, metavar="WxH",
                   help="window or screenshot size (default 900x900; 640x640 for --screenshot)")
    p.add_argument("--seed", type=int, help="replace the scenario's seed (live only)")
    p.add_argument("--predictor", metavar="KIND", help="start with this predictor (live only)")
    p.add_argument("--avoidance", metavar="KIND", help="start with this avoidance policy (live only)")
    p.add_argument("--out-dir", default=".", metavar="DIR", help="where s (screenshot) and g (GIF) write")
    p.add_argument("--paused", action="store_true", help="start paused")
    p.add_argument("--frames", type=int, metavar="N", help="with --screenshot: steps to take before the picture")
    p.add_argument("--screenshot", metavar="F.png", help="draw headless (no window) and save the picture here")
    p.add_argument("--show-scan", metavar="ID", help="draw this robot's lidar scan and tracks (live, sensing: lidar)")
    p.set_defaults(func=main)


def main(args) -> int:
    from ..render.output import parse_size  # deferred: pygame opens SDL on import
    from ..render.replay import Recording
    from ..render.viewer import Viewer

    source = Path(args.scenario)
    if args.frames is not None and args.frames < 0:
        raise UserError(f"--frames {args.frames}: must be 0 or more")
    if args.frames is not None and not args.screenshot:
        raise UserError("--frames needs --screenshot F.png (the picture to save)")
    if args.screenshot and not args.screenshot.lower().endswith(".png"):
        raise UserError(f"--screenshot {args.screenshot}: expected a file name ending in .png")
    if args.screenshot and Path(args.screenshot).is_dir():
        raise UserError(f"--screenshot {args.screenshot}: is a directory, expected a file name")
    from ..study.recording import check_creatable  # one message for a path under a file, as run's
    for flag, value in (("--screenshot", args.screenshot), ("--out-dir", None if args.screenshot else args.out_dir)):
        if value:
            check_creatable(value, flag)
    size = parse_size(args.size or ("640x640" if args.screenshot else "900x900"))
    if source.is_dir():
        if args.seed is not None or args.predictor or args.avoidance or args.show_scan:
            raise UserError(f"{source}: a recorded run is replayed as it was; --seed, --predictor, "
                            f"--avoidance and --show-scan apply to a scenario file")
        recording, scenario = Recording(source), None
    else:
        # overrides go into the document before validation, as for `run`, so a bad
        # --predictor is exit 2 before any window
        recording, scenario = None, load_with_overrides(args)
        from ..render.output import check_show_scan
        check_show_scan(scenario, args.show_scan)
    if args.screenshot:
        viewer = Viewer(scenario, size, recording=recording, headless=True, show_scan=args.show_scan)
        path = viewer.run_headless(args.frames or 0, args.screenshot)
        print(f"view: saved {path} (step {viewer.step_index})")
        return 0
    with interruptible():       # SIGTERM: exit 143; closing the window: a normal exit 0
        viewer = Viewer(scenario, size, out_dir=args.out_dir, paused=args.paused, recording=recording,
                        show_scan=args.show_scan)
        print(f"view: {viewer.scenario.name}{' (replay)' if viewer.replay else ''}; press h for the keys",
              flush=True)
        viewer.run()
    return 0
