#!/usr/bin/env python3
"""Measure the thesis's +/- E window against the collision cone across sampling intervals.

The thesis (Pancholi 2011, section 3.1) warns when the LOS angle of the next sample lies within
lambda +/- E of the current one, E = asin(R / D). The collision cone (`cone`, equal to `cpa`
without a horizon) warns when the relative velocity lies within E of the LOS. They are not the
same test: the window compares the LOS *change per sample*, about |lambda_dot| dt = v_perp dt / D,
with R / D, so it fires when the lateral relative motion per sample is under R, whatever the
miss distance. This tool shows it by running the simulator, not by argument.

Two robots (radius 0.2 each, R = 0.4 m) cross at right angles at equal speed v, timed to reach
the crossing together after 1.5 s (first seen close) or 4 s (first seen far), robot 2 offset so
the miss distance (DCPA) is a given multiple of R. Ghost contacts, no avoidance; both predictors with a 10 s horizon so only their geometric
tests decide. Each cell: for a pair that touches, the lead of the first warning before the
contact ("late" if none came at least one step ahead); for a pair that misses, "FALSE ALARM"
if the predictor warned, "quiet" if not.

    .venv/bin/python tools/los_dt_table.py > table.md
"""
from __future__ import annotations

import math
import sys

from collision_course.scenario import scenario_from_data
from collision_course.sim.simulation import Simulation

DTS = (0.02, 0.05, 0.1, 0.2, 0.5, 1.0)
SPEEDS = (1.0, 3.0)
# (DCPA / R, seconds to the crossing at first sight): hits seen late (close), then seen early (far)
CASES = ((0.5, 1.5), (0.9, 1.5), (0.9, 4.0), (2.0, 1.5), (2.0, 4.0), (5.0, 4.0), (10.0, 4.0))
R_EACH, HORIZON = 0.2, 10.0


def encounter(v: float, miss: float, t_meet: float, dt: float, predictor: str) -> dict:
    """Two robots: r1 eastward, r2 northward, offset so that DCPA = miss * R."""
    d = v * t_meet
    off = math.sqrt(2.0) * miss * 2 * R_EACH        # DCPA = offset / sqrt(2) for this geometry
    return {"name": "los_dt", "world": {"bounds": [-50, -50, 50, 50], "dt": dt, "duration": t_meet + 3.0,
                                        "contact": "ghost"},
            "robots": [{"id": "r1", "position": [-d, 0.0], "heading": 0, "speed": v, "radius": R_EACH},
                       {"id": "r2", "position": [off, -d], "heading": 90, "speed": v, "radius": R_EACH}],
            "predictor": {"kind": predictor, "horizon": HORIZON}, "avoidance": {"kind": "none"}}


def outcome(v: float, case: tuple[float, float], dt: float, predictor: str) -> str:
    sim = Simulation(scenario_from_data(encounter(v, *case, dt, predictor))).run()
    contact = next((e["t"] for e in sim.events if e["type"] == "contact" and e["b"] != "wall"), None)
    warned = [e["t"] for e in sim.events if e["type"] == "warning"]
    if contact is None:
        return "FALSE ALARM" if warned else "quiet"
    early = [t for t in warned if t <= contact - dt + 1e-9]
    return f"{contact - min(early):.2f} s" if early else "late"


def label(v: float, case: tuple[float, float]) -> str:
    miss, t_meet = case
    kind = "hit" if miss < 1 else "miss"
    return f"{kind}, DCPA {miss:g}R, from {v * t_meet * math.sqrt(2):.1f} m"


def table(v: float) -> str:
    head = "| predictor, dt | " + " | ".join(label(v, c) for c in CASES) + " |"
    rows = [head, "|" + "---|" * (len(CASES) + 1)]
    rows.append("| cone, dt = 0.05 s | " + " | ".join(outcome(v, c, 0.05, "cone") for c in CASES) + " |")
    for dt in DTS:
        rows.append(f"| los, dt = {dt:g} s | " + " | ".join(outcome(v, c, dt, "los") for c in CASES) + " |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    import argparse
    argparse.ArgumentParser(description=__doc__.splitlines()[1],
                            epilog="Prints a Markdown table on stdout; writes no file.").parse_args(argv)
    out = []
    for v in SPEEDS:
        out.append(f"**Both robots at {v:g} m/s** (relative speed {v * math.sqrt(2):.2f} m/s); "
                   f"columns: outcome, miss distance, range at first sight\n")
        out.append(table(v) + "\n")
    sys.stdout.write("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
