"""`collision-course plot DIR`: PNG plots of a run's output folder (also `run --plots`)."""
from __future__ import annotations


def add_parser(sub) -> None:
    p = sub.add_parser("plot", help="write PNG plots (trajectories, LOS angles, distances, speeds) of a run")
    p.add_argument("folder", metavar="DIR", help="the --out folder of `collision-course run`")
    p.add_argument("--scenario", metavar="SCENARIO.yaml",
                   help="the run's scenario: adds radii (contact threshold), goals and bounds")
    p.add_argument("--pairs", metavar="A:B[,C:D]", help="pairs for the LOS and distance plots "
                   "(default: pairs that touched, then the most warned)")
    p.add_argument("--out", metavar="PLOTDIR", help="where to write the PNGs (default: DIR/plots)")
    p.set_defaults(func=main)


def main(args) -> int:
    from ..plots import parse_pairs, plot_run

    for path in plot_run(args.folder, scenario=args.scenario, pairs=parse_pairs(args.pairs), out=args.out):
        print(path)
    return 0
