"""`collision-course run SCENARIO --out DIR`: one scenario headless, to files (and a GIF)."""
from __future__ import annotations

import argparse

from ..study.runner import run_to_folder
from ..scenario import read_yaml, scenario_from_data
from .common import interruptible


def add_parser(sub) -> None:
    p = sub.add_parser("run", help="run a scenario headless and write events, trajectory, metrics")
    p.add_argument("scenario", metavar="SCENARIO.yaml")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--force", action="store_true", help="write into a non-empty foreign folder")
    p.add_argument("--seed", type=int, help="replace the scenario's seed")
    p.add_argument("--predictor", metavar="KIND", help="replace the scenario's predictor kind")
    p.add_argument("--avoidance", metavar="KIND", help="replace the scenario's avoidance kind")
    p.add_argument("--trajectory-every", type=int, default=1, metavar="K",
                   help="write every K-th control step to trajectory.csv")
    p.add_argument("--risk-ratio", action="store_true",
                   help="also simulate the passive twin (no avoidance) for metrics.json's risk_ratio")
    add_render_arguments(p)
    p.set_defaults(func=main)


def add_render_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("rendering")
    g.add_argument("--gif", metavar="FILE", help="write an animated GIF")
    g.add_argument("--mp4", metavar="FILE", help="write an MP4 video")
    g.add_argument("--frames", metavar="DIR", help="write a PNG per drawn frame")
    g.add_argument("--fps", type=float, default=None, help="frames per second (default: real time)")
    g.add_argument("--every", type=int, default=1, metavar="K", help="draw every K-th control step")
    g.add_argument("--size", default="640x640", metavar="WxH", help="frame size in pixels")
    g.add_argument("--plots", action="store_true", help="also write PNG plots")


def apply_overrides(data, args):
    """Command-line replacements, applied to the document before generators and validation,
    so a new --seed also re-draws generated robots and a bad --predictor is reported like a
    bad file."""
    if not isinstance(data, dict):
        return data
    data = dict(data)
    if args.seed is not None:
        data["seed"] = args.seed
    if args.predictor:
        old = data.get("predictor") if isinstance(data.get("predictor"), dict) else {}
        data["predictor"] = {"kind": args.predictor, **({"horizon": old["horizon"]} if "horizon" in old else {})}
    if args.avoidance:
        data["avoidance"] = {"kind": args.avoidance}
    return data


def load_with_overrides(args):
    data, node, src = read_yaml(args.scenario)
    return scenario_from_data(apply_overrides(data, args), src, node)


def render_listeners(args) -> list:
    if not (args.gif or args.mp4 or args.frames):
        return []
    from ..render.output import frame_listeners
    return frame_listeners(args)


def main(args) -> int:
    sc = load_with_overrides(args)
    listeners = render_listeners(args)
    with interruptible():
        summary = run_to_folder(sc, args.out, force=args.force, listeners=listeners,
                                trajectory_every=args.trajectory_every, risk_ratio=args.risk_ratio)
    if args.plots:
        from ..render.plots import plot_run
        plot_run(args.out)
    print(describe(summary))
    return 0


def describe(m: dict) -> str:
    first = f", first at t={m['first_contact_t']:g} s" if m["first_contact_t"] is not None else ""
    sep = m["min_separation"]
    return (f"{m['scenario']}: {m['robots']} robots, {m['steps']} steps ({m['t_reached']:g} s simulated "
            f"in {m['wall_time_s']:.2f} s), predictor {m['predictor']}, avoidance {m['avoidance']}\n"
            f"  contacts {m['contacts']}{first}; wall contacts {m['wall_contacts']}; "
            f"min separation {'n/a' if sep is None else f'{sep:.3f} m'}\n"
            f"  warnings {m['warnings']}, maneuvers {m['maneuvers']}, goals {m['goals_reached']}/{m['goals']}\n"
            f"  outputs in {m['out']}")
