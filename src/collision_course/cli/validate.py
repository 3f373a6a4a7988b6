"""`collision-course validate SCENARIO...`: check files without running them."""
from __future__ import annotations

from ..scenario import load_scenario
from ..sim.simulation import n_steps
from ..sim.world import substeps_for


def add_parser(sub) -> None:
    p = sub.add_parser("validate", help="check scenario files without running them")
    p.add_argument("scenarios", nargs="+", metavar="SCENARIO.yaml")
    p.set_defaults(func=main)


def main(args) -> int:
    for path in args.scenarios:
        sc = load_scenario(path)
        print(f"{path}: ok: {sc.name!r}, {len(sc.robots)} robots, {len(sc.obstacles)} obstacles, "
              f"{len(sc.walls)} walls, {n_steps(sc.world.duration, sc.world.dt)} steps x "
              f"{substeps_for(sc)} substeps, predictor {sc.predictor.kind}, avoidance {sc.avoidance.kind}")
    return 0
