"""`collision-course plot DIR`: PNG plots of a run's output folder (also `run --plots`)."""
from __future__ import annotations

import json
from pathlib import Path

from ..errors import UserError
from ..study.recording import MARKER, check_creatable
from .common import with_examples


def add_parser(sub) -> None:
    p = sub.add_parser("plot", help="write PNG plots (trajectories, LOS angles, distances, speeds) of a run")
    p.add_argument("folder", metavar="DIR", help="the --out folder of `collision-course run`")
    p.add_argument("--scenario", metavar="SCENARIO.yaml",
                   help="the run's scenario: adds radii (contact threshold), goals and bounds")
    p.add_argument("--pairs", metavar="A:B[,C:D]", help="pairs for the LOS and distance plots "
                   "(default: pairs that touched, then the most warned)")
    p.add_argument("--out", metavar="PLOTDIR", help="where to write the PNGs (default: DIR/plots)")
    p.add_argument("--force", action="store_true", help="write into a non-empty foreign PLOTDIR")
    with_examples(p, "collision-course plot out/head_on",
                  "collision-course plot out/dense --scenario out/dense/scenario.yaml --pairs e00:n00")
    p.set_defaults(func=main)


def main(args) -> int:
    from ..render.plots import parse_pairs, plot_run  # deferred: matplotlib is slow to import

    pairs = parse_pairs(args.pairs)
    if args.out:
        check_plot_dir(args.out, args.force)
    from ..scenario.shipped import resolve_scenario
    scenario = resolve_scenario(args.scenario) if args.scenario else None     # a shipped name too
    try:
        written = plot_run(args.folder, scenario=scenario, pairs=pairs, out=args.out)
    except (json.JSONDecodeError, ValueError, TypeError, KeyError, AttributeError, IndexError) as exc:
        # a damaged or hand-edited output folder: say which, never a traceback
        raise UserError(f"{args.folder}: cannot read the run's outputs ({type(exc).__name__}: "
                        f"{' '.join(str(exc).split())}); expected the output folder of "
                        f"`collision-course run`") from None
    for path in written:
        print(path)
    return 0


PLOT_NAMES = {"trajectories.png", "los_angle.png", "distance.png", "speed.png"}
RUN_NAMES = {MARKER, "scenario.yaml", "events.jsonl", "trajectory.csv", "metrics.json", "plots"}


def check_plot_dir(out, force: bool) -> None:
    """PLOTDIR may be new or empty, hold our plots (a previous `plot`), or be a run folder of
    ours; anything else in it is someone's (a run folder can hold a user's notes too), and is
    not written beside unless --force."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a directory")
    check_creatable(out, "--out")
    if not out.is_dir() or force:
        return
    ours = PLOT_NAMES | (RUN_NAMES if (out / MARKER).exists() else set())
    foreign = sorted(p.name for p in out.iterdir() if p.name not in ours)
    if foreign:
        raise UserError(f"--out {out}: holds {foreign[0]!r}{f' and {len(foreign) - 1} more' if len(foreign) > 1 else ''}"
                        f", which collision-course did not write (use --force to write the plots "
                        f"beside it anyway)")
