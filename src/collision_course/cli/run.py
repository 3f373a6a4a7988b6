"""`collision-course run SCENARIO --out DIR`: one scenario headless, to files (and a GIF)."""
from __future__ import annotations

import argparse

from ..errors import UserError
from ..registry import UnknownName
from ..scenario import read_yaml, scenario_from_data
from ..study.runner import run_to_folder
from .common import Bar, SignalCheck, StepBar, interruptible, progress_wanted, with_examples


def add_parser(sub) -> None:
    from ..policies import POLICIES
    from ..predictors import PREDICTORS

    p = sub.add_parser("run", help="run a scenario headless and write events, trajectory, metrics")
    p.add_argument("scenario", metavar="SCENARIO.yaml",
                   help="a scenario file, or the name of a shipped example (`collision-course scenarios`)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--force", action="store_true", help="write into a non-empty foreign folder")
    p.add_argument("--seed", type=int, help="replace the scenario's seed")
    p.add_argument("--predictor", metavar="KIND",
                   help=f"replace the scenario's predictor kind: {', '.join(PREDICTORS.names())}")
    p.add_argument("--avoidance", metavar="KIND",
                   help=f"replace the scenario's avoidance kind: {', '.join(POLICIES.names())}")
    p.add_argument("--trajectory-every", type=int, default=1, metavar="K",
                   help="write every K-th control step to the trajectory (default 1: every step)")
    p.add_argument("--trajectory-format", choices=("csv", "parquet"), default="csv",
                   help="trajectory.csv (default) or trajectory.parquet: float32, zstd, about a fifth "
                        "of the size, for big runs (needs pip install 'collision-course[parquet]')")
    p.add_argument("--risk-ratio", action="store_true",
                   help="also simulate the passive twin (no avoidance) for metrics.json's risk_ratio")
    add_render_arguments(p)
    with_examples(p, "collision-course run head_on --out out/head_on --gif out/head_on/run.gif",
                  "collision-course run dense_crossing --out out/dense "
                  "--avoidance orca --trajectory-every 10 --plots",
                  "collision-course run big.yaml --out out/big --trajectory-format parquet")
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
    g.add_argument("--show-scan", metavar="ID", help="draw this robot's lidar scan and tracks (sensing: lidar)")
    g.add_argument("--pairs", metavar="A:B[,C:D]", help="with --plots: pairs for the LOS and distance "
                   "plots (default: pairs that touched, then the most warned)")


def check_kinds(args) -> None:
    """A mistyped --predictor/--avoidance is the flag's fault, not a line of the file."""
    from ..policies import POLICIES
    from ..predictors import PREDICTORS

    for flag, value, registry in (("--predictor", getattr(args, "predictor", None), PREDICTORS),
                                  ("--avoidance", getattr(args, "avoidance", None), POLICIES)):
        if value and value not in registry:
            raise UserError(f"{flag} {value}: {UnknownName(registry.kind, value, registry.names())}")


def apply_overrides(data, args):
    """Command-line replacements, applied to the document before generators and validation,
    so a new --seed also re-draws generated robots and a bad --predictor is reported like a
    bad file."""
    from ..scenario.overrides import replace_kind

    if not isinstance(data, dict):
        return data
    data = dict(data)
    if args.seed is not None:
        data["seed"] = args.seed
    if args.predictor:
        data = replace_kind(data, "predictor", args.predictor)
    if args.avoidance:
        data = replace_kind(data, "avoidance", args.avoidance)
    return data


def load_with_overrides(args):
    from .scenarios import resolve_scenario

    check_kinds(args)
    data, node, src = read_yaml(resolve_scenario(args.scenario))
    return scenario_from_data(apply_overrides(data, args), src, node)


def check_paths(args) -> None:
    """Every path flag checked before any work: a parent that is a file is one line, exit 2."""
    from ..study.recording import check_creatable

    for flag in ("out", "gif", "mp4", "frames"):
        value = getattr(args, flag, None)
        if value:
            check_creatable(value, f"--{flag}")


def render_listeners(args) -> list:
    if not (args.gif or args.mp4 or args.frames):
        return []
    from ..render.output import frame_listeners
    return frame_listeners(args)


def main(args) -> int:
    from ..render.plots import parse_pairs
    from ..sim.simulation import n_steps
    from .common import warn_big_outputs, warn_big_step, warn_long_run

    if args.trajectory_every < 1:
        raise UserError(f"--trajectory-every {args.trajectory_every}: must be at least 1")
    from ..study.trajectory import check_format
    check_format(args.trajectory_format)     # pyarrow missing: one line, before any work
    check_paths(args)
    plot_pairs = parse_pairs(getattr(args, "pairs", None))
    sc = load_with_overrides(args)
    if getattr(args, "show_scan", None):
        from ..render.output import check_show_scan
        check_show_scan(sc, args.show_scan)
    warn_long_run(sc)
    warn_big_step(sc)
    warn_big_outputs(sc, args.trajectory_every, args.trajectory_format)
    listeners = [*render_listeners(args), SignalCheck()]
    steps = n_steps(sc.world.duration, sc.world.dt)
    bar = Bar("run", "steps") if progress_wanted() else None
    if bar is not None:
        listeners = [*listeners, StepBar(bar, steps)]
    try:
        with interruptible():
            summary = run_to_folder(sc, args.out, force=args.force, listeners=listeners,
                                    trajectory_every=args.trajectory_every, freeze_gc=True,
                                    risk_ratio=args.risk_ratio, trajectory_format=args.trajectory_format)
    finally:
        if bar is not None:
            bar.stop()
    if args.plots:
        from ..render.plots import plot_run
        plot_run(args.out, pairs=plot_pairs)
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
