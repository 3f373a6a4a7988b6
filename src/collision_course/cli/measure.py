"""`collision-course measure SCENARIO --out DIR`: score predictors against real contacts."""
from __future__ import annotations

from ..errors import UserError
from ..scenario import load_scenario
from ..study.measure import DEFAULT_HORIZONS, default_entries, measure, parse_horizons, parse_predictors, parse_sensings
from ..study.recording import prepare_out_dir, write_atomic, write_json
from .common import Bar, interruptible, progress_wanted, warn_big_step, warn_long_job, with_examples


def add_parser(sub) -> None:
    p = sub.add_parser("measure", help="score predictors and horizons against the contacts of a passive run")
    p.add_argument("scenario", metavar="SCENARIO.yaml")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--predictors", metavar="LIST",
                   help="comma-separated kinds, each optionally with a velocity source "
                        "(:measured, :estimated or :tracked) and options (:option=value, "
                        "e.g. cpa:tracked:hold=2,los); default: los,cpa,cone,rollout (rollout "
                        "only up to its max_robots)")
    p.add_argument("--horizons", default=DEFAULT_HORIZONS, metavar="LIST", help="seconds (default 1,2,3,5)")
    p.add_argument("--seeds", type=int, default=1, metavar="N", help="seeds: the scenario's seed + 0..N-1")
    p.add_argument("--min-lead", type=float, default=None, metavar="S",
                   help="least warning lead that counts as caught (default: one control step)")
    p.add_argument("--sensing", metavar="LIST", help="ideal,lidar: score every predictor on both pictures of "
                   "the same run (default: the scenario's own sensing)")
    p.add_argument("--force", action="store_true", help="write into a non-empty foreign folder")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    with_examples(p, "collision-course measure thesis_two_robots --out out/measure",
                  "collision-course measure gen_crossing_noisy --out out/noisy "
                  "--predictors cpa:measured,cpa:estimated --seeds 5")
    p.set_defaults(func=main)


def main(args) -> int:
    if args.seeds < 1 or args.seeds > 10_000:
        raise UserError(f"--seeds: expected 1 to 10000, got {args.seeds}")
    if args.min_lead is not None and not (0 <= args.min_lead < 1e6):
        raise UserError(f"--min-lead: expected a non-negative number of seconds, got {args.min_lead}")
    from .scenarios import resolve_scenario
    scenario = resolve_scenario(args.scenario)
    horizons = parse_horizons(args.horizons)
    sensings = parse_sensings(args.sensing)
    if args.predictors:
        entries, notes = parse_predictors(args.predictors), list[str]()
    else:
        entries, notes = default_entries(scenario)
    # a bad file is reported before --out is touched; every seed is one run of the scenario
    first = load_scenario(scenario)
    warn_long_job("measure", [(first, args.seeds)])
    warn_big_step(first)
    out = prepare_out_dir(args.out, args.force)
    # measure.json is valid at every moment: incomplete at first, then after each seed the
    # report so far, and the whole report at the end (an interrupt keeps the last of these)
    write_json(out / "measure.json", {"complete": False, "source": str(scenario),
                                      "seeds_requested": args.seeds, "results": []})
    (out / "measure.md").unlink(missing_ok=True)     # a previous run's report is not this one

    bar = Bar("measure", "seeds") if progress_wanted() else None
    done = [0]

    def partial(report):
        write_json(out / "measure.json", {"complete": False, "seeds_requested": args.seeds, **report})
        done[0] += 1
        if bar is not None:
            bar(done[0], args.seeds)

    if bar is not None:
        bar(0, args.seeds)
    try:
        with interruptible():
            report, runs = measure(scenario, entries, horizons, args.seeds, args.min_lead, on_seed=partial,
                                   freeze_gc=True, sensings=sensings)
    finally:
        if bar is not None:
            bar.stop()
    plots = []
    if not args.no_plots:
        from ..study.measure_report import write_plots
        plots = write_plots(report, runs, out)
    from ..study.measure_report import markdown, markdown_table
    report["plots"] = [p.rsplit("/", 1)[-1] for p in plots]
    write_json(out / "measure.json", {"complete": True, "seeds_requested": args.seeds, **report})
    write_atomic(out / "measure.md", markdown(report, plots))
    for note in notes:
        print(note)
    print(f"{report['scenario']}: {sum(report['contacts_per_seed'])} contacts over {len(runs)} seed(s)")
    print(markdown_table(report), end="")
    print(f"outputs in {out}")
    return 0
