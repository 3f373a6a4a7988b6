"""`collision-course validate SCENARIO...`: check files without running them.

Every file is checked, and every problem of each is printed (one line each, as the loader
words them), so a batch of files is fixed in one round; the exit status is 2 if any failed.
"""
from __future__ import annotations

import sys

from ..errors import ScenarioError, UserError
from ..scenario import load_scenario
from ..sim.simulation import n_steps
from ..sim.world import substeps_for
from .common import big_step_note, long_run_note, plural, warn, with_examples


def add_parser(sub) -> None:
    p = sub.add_parser("validate", help="check scenario files without running them")
    p.add_argument("scenarios", nargs="+", metavar="SCENARIO.yaml",
                   help="scenario files, or names of shipped examples")
    with_examples(p, "collision-course validate scenarios/*.yaml",
                  "collision-course validate my_scenario.yaml && collision-course run my_scenario.yaml --out out/m")
    p.set_defaults(func=main)


def main(args) -> int:
    from .scenarios import resolve_scenario

    failed = 0
    for path in args.scenarios:
        try:
            sc = load_scenario(resolve_scenario(path))
        except ScenarioError as exc:
            failed += 1
            for problem in exc.problems:
                print(f"collision-course: error: {problem}", file=sys.stderr)
            continue
        except UserError as exc:
            failed += 1
            print(f"collision-course: error: {path}: {exc}", file=sys.stderr)
            continue
        steps = n_steps(sc.world.duration, sc.world.dt)
        print(f"{path}: ok: {sc.name!r}, {plural(len(sc.robots), 'robot')}, "
              f"{plural(len(sc.obstacles), 'obstacle')}, {plural(len(sc.walls), 'wall')}, "
              f"{plural(steps, 'step')} x {plural(substeps_for(sc), 'substep')}, "
              f"predictor {sc.predictor.kind}, avoidance {sc.avoidance.kind}")
        for note in (long_run_note(sc), big_step_note(sc)):
            if note:
                warn(f"{path}: {note}")
    if failed and len(args.scenarios) > 1:
        print(f"collision-course: {failed} of {len(args.scenarios)} files failed", file=sys.stderr)
    return 2 if failed else 0
