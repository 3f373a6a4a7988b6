"""`collision-course sweep SPEC.yaml --out DIR`: every run of a spec, in parallel, to one table."""
from __future__ import annotations

import os
import sys
from pathlib import Path

from ..errors import UserError
from ..study.sweep import CONNECT_TIMEOUT
from .common import Bar, big_step_note, interruptible, warn, warn_long_job, with_examples


def add_parser(sub) -> None:
    p = sub.add_parser("sweep", help="run scenarios x seeds x a parameter grid; results.csv and a summary")
    p.add_argument("spec", metavar="SPEC.yaml")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help=f"local worker processes (default: the number of cores, {os.cpu_count()})")
    p.add_argument("--scheduler", metavar="tcp://HOST:8786", help="run on this Dask distributed scheduler")
    p.add_argument("--connect-timeout", type=float, default=CONNECT_TIMEOUT, metavar="S",
                   help="seconds to wait for the --scheduler to answer (default %(default)g)")
    p.add_argument("--resume", action="store_true", help="keep results already in DIR, run the rest")
    p.add_argument("--keep-outputs", action="store_true",
                   help="also write each run's events, trajectory and metrics under DIR/runs/")
    p.add_argument("--force", action="store_true", help="write into a non-empty foreign folder")
    with_examples(p, "collision-course sweep spec.yaml --out out/sweep --workers 2",
                  "collision-course sweep spec.yaml --out out/big --scheduler tcp://10.0.0.5:8786 --resume")
    p.set_defaults(func=main)


def main(args) -> int:
    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers {args.workers}: expected at least 1")
    if not (0 < args.connect_timeout <= 3600):
        raise UserError(f"--connect-timeout {args.connect_timeout:g}: expected 0 < S <= 3600 seconds")
    from ..study.sweep import sweep
    from ..study.sweep_report import summarise

    bar = Bar("sweep", "runs")

    def estimate(runs) -> None:
        """The long-job warning, from one validated run per scenario file and grid point (a
        grid over world.dt changes the cost; seeds do not). A --resume was warned when the
        sweep first started."""
        from ..scenario import scenario_from_data
        if args.resume:
            return
        count: dict[str, int] = {}
        first: dict[str, dict] = {}
        label: dict[str, str] = {}
        for t in runs:
            key = f"{t.scenario} {sorted(t.params.items())}"
            count[key] = count.get(key, 0) + 1
            first.setdefault(key, t.data)
            label.setdefault(key, t.scenario + "".join(f", {k}={v!r}" for k, v in t.params.items()))
        jobs = [(scenario_from_data(first[k], k), n) for k, n in count.items()]
        workers = 1 if args.scheduler else (args.workers or os.cpu_count() or 1)
        warn_long_job("sweep", jobs, workers)
        for key, (sc, _) in zip(count, jobs):     # one line for the sweep: the first such run
            note = big_step_note(sc)
            if note:
                warn(f"{label[key]}: {note}")
                break

    try:
        with interruptible():
            rows = sweep(args.spec, args.out, workers=args.workers, scheduler=args.scheduler,
                         resume=args.resume, keep_outputs=args.keep_outputs, progress=bar,
                         force=args.force, connect_timeout=args.connect_timeout, on_plan=estimate)
    finally:
        bar.stop()
    grid = sorted({k[6:] for r in rows for k in r if k.startswith("param.")})
    print_summary(rows, summarise(rows, grid), args.out)
    return 0


def print_summary(rows, summary, out) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{len(rows)} runs, {sum(1 for r in rows if r.get('error'))} failed")
    cols = [c for c in (summary[0] if summary else {}) if not c.endswith("_sd")]
    for c in cols:
        table.add_column(c.removesuffix("_mean").removeprefix("param."),
                         justify="left" if c == "scenario" else "right")
    for s in summary:
        cells = dict(s, scenario=Path(s["scenario"]).stem)
        table.add_row(*("" if cells[c] is None else f"{cells[c]:.4g}" if isinstance(cells[c], float)
                        else str(cells[c]) for c in cols))
    console = Console(file=sys.stdout, width=max(160, Console().width))
    console.print(table)
    console.print(f"results in {out}/results.csv, summary in {out}/summary.md and summary.png")
