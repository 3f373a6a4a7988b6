"""`collision-course view SCENARIO.yaml`: the subcommand that opens the viewer window.

Parses the arguments and hands over; the window (keys, zoom, recording) is
`render/viewer.py`, its world-to-pixel transform `render/camera.py`.
"""
from __future__ import annotations


def add_parser(sub) -> None:
    p = sub.add_parser("view", help="watch a scenario live in a window (h shows the keys)")
    p.add_argument("scenario", metavar="SCENARIO.yaml")
    p.add_argument("--size", default="900x900", metavar="WxH", help="initial window size")
    p.add_argument("--seed", type=int, help="replace the scenario's seed")
    p.add_argument("--predictor", metavar="KIND", help="start with this predictor")
    p.add_argument("--avoidance", metavar="KIND", help="start with this avoidance policy")
    p.add_argument("--out-dir", default=".", metavar="DIR", help="where s (screenshot) and g (GIF) write")
    p.add_argument("--paused", action="store_true", help="start paused")
    p.set_defaults(func=main)


def main(args) -> int:
    from ..render.output import parse_size
    from ..render.viewer import Viewer
    from .run import load_with_overrides

    # overrides go into the document before validation, as for `run` (applied to the loaded
    # Scenario they were silently ignored), so a bad --predictor is exit 2 before any window
    scenario = load_with_overrides(args)
    size = parse_size(args.size)
    Viewer(scenario, size, out_dir=args.out_dir, paused=args.paused).run()
    return 0
