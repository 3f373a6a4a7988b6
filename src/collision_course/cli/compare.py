"""`collision-course compare SCENARIO... --policies a,b --seeds N --out DIR`: policies side by side."""
from __future__ import annotations

import sys

from ..errors import UserError
from ..policies import POLICIES
from ..registry import did_you_mean
from ..study.recording import prepare_out_dir
from .common import interruptible, warn_big_step, warn_long_job, with_examples


def add_parser(sub) -> None:
    p = sub.add_parser("compare", help="run scenarios under several policies and tabulate the metrics")
    p.add_argument("scenarios", nargs="+", metavar="SCENARIO.yaml",
                   help="scenario files, or names of shipped examples (`collision-course scenarios`)")
    p.add_argument("--policies", default="none,priority,orca,priority_orca",
                   help="comma-separated avoidance policies (default: %(default)s)")
    p.add_argument("--seeds", type=int, default=1, metavar="N", help="seeds per scenario (default 1)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--force", action="store_true", help="write into a non-empty foreign folder")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    with_examples(p, "collision-course compare head_on dense_crossing --out out/cmp",
                  "collision-course compare scenarios/gen_crossing.yaml --policies none,orca --seeds 5 --out out/cmp5")
    p.set_defaults(func=main)


def parse_policies(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise UserError("--policies: expected at least one policy name")
    for n in names:
        if n not in POLICIES:
            raise UserError(f"--policies: unknown avoidance policy {n!r}{did_you_mean(n, POLICIES.names())}; "
                            f"expected some of: {', '.join(POLICIES.names())}")
    return list(dict.fromkeys(names))


def main(args) -> int:
    from ..study.compare import PARTIAL, Source, compare, write, write_partial  # deferred: scipy.stats, matplotlib
    policies = parse_policies(args.policies)
    if args.seeds < 1 or args.seeds > 10_000:
        raise UserError(f"--seeds: expected 1 to 10000, got {args.seeds}")
    # each seed re-validates the document with that seed, so generated layouts differ per seed
    from .scenarios import resolve_scenario
    scenarios = [Source.from_path(resolve_scenario(path)) for path in args.scenarios]
    warn_long_job("compare", [(s.first, len(policies) * args.seeds) for s in scenarios])
    for s in scenarios:
        warn_big_step(s.first, f"{s.src}: ")
    say = None if args.quiet else (lambda line: print(line, file=sys.stderr, flush=True))
    # the folder is checked before any run, and compare.json is valid (and says complete:
    # false) at every moment until the end, so an interrupt or a failing plug-in keeps the runs
    out = prepare_out_dir(args.out, args.force)
    for name in PARTIAL:
        (out / name).unlink(missing_ok=True)
    total = len(scenarios) * len(policies) * args.seeds
    write_partial(out, [], policies, args.seeds, total)
    with interruptible():
        rows = compare(scenarios, policies, args.seeds, say,
                       on_row=lambda rows: write_partial(out, rows, policies, args.seeds, total),
                       freeze_gc=True)
    write(out, rows, policies, args.seeds, args.force)
    print(f"compare: {len(rows)} runs; {args.out}/compare.md, compare.json, contacts_vs_extra_time.png")
    return 0
