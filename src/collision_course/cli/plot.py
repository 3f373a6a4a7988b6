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
    p.add_argument("--force", action="store_true", help="write into a non-empty foreign PLOTDIR")
    p.set_defaults(func=main)


def main(args) -> int:
    import json

    from ..errors import UserError
    from ..plots import parse_pairs, plot_run
    from ..recording import prepare_out_dir

    pairs = parse_pairs(args.pairs)
    if args.out:
        prepare_out_dir(args.out, args.force)
    try:
        written = plot_run(args.folder, scenario=args.scenario, pairs=pairs, out=args.out)
    except (json.JSONDecodeError, ValueError, TypeError, KeyError, AttributeError, IndexError) as exc:
        # a damaged or hand-edited output folder: say which, never a traceback
        raise UserError(f"{args.folder}: cannot read the run's outputs ({type(exc).__name__}: "
                        f"{' '.join(str(exc).split())}); expected the output folder of "
                        f"`collision-course run`") from None
    for path in written:
        print(path)
    return 0
