"""`collision-course sweep SPEC.yaml --out DIR`: every run of a spec, in parallel, to one table."""
from __future__ import annotations

import os
import sys
from pathlib import Path

from .common import interruptible


def add_parser(sub) -> None:
    p = sub.add_parser("sweep", help="run scenarios x seeds x a parameter grid; results.csv and a summary")
    p.add_argument("spec", metavar="SPEC.yaml")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help=f"local worker processes (default: the number of cores, {os.cpu_count()})")
    p.add_argument("--scheduler", metavar="tcp://HOST:8786", help="run on this Dask distributed scheduler")
    p.add_argument("--resume", action="store_true", help="keep results already in DIR, run the rest")
    p.add_argument("--keep-outputs", action="store_true",
                   help="also write each run's events, trajectory and metrics under DIR/runs/")
    p.add_argument("--force", action="store_true", help="write into a non-empty foreign folder")
    p.set_defaults(func=main)


class Bar:
    """A rich progress bar with ETA on a terminal; one line at the end otherwise."""

    def __init__(self):
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )
        self.console = Console(stderr=True)
        self.progress = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(),
                                 TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                                 console=self.console, disable=not self.console.is_terminal)
        self.task = None

    def __call__(self, done: int, total: int) -> None:
        if self.task is None:
            self.progress.start()
            self.task = self.progress.add_task("runs", total=total, completed=done)
        self.progress.update(self.task, completed=done)

    def stop(self) -> None:
        self.progress.stop()


def main(args) -> int:
    if args.workers is not None and args.workers < 1:
        from ..errors import UserError
        raise UserError(f"--workers {args.workers}: expected at least 1")
    from ..study.sweep import sweep
    from ..study.sweep_report import summarise

    bar = Bar()
    try:
        with interruptible():
            rows = sweep(args.spec, args.out, workers=args.workers, scheduler=args.scheduler,
                         resume=args.resume, keep_outputs=args.keep_outputs, progress=bar,
                         force=args.force)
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
