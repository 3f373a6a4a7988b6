"""Score predictors against the true contacts over seeds, from Python (what `measure` summarises).

Each run is passive (avoidance none), so every contact happens, and the run's own predictor is
scored against them: recall and lead time, per predictor and horizon.

    .venv/bin/python examples/measure_loop.py [SCENARIO] [SEEDS]
"""
from __future__ import annotations

import sys
from pathlib import Path
from statistics import mean

import yaml

from collision_course import MetricsCollector, Simulation, scenario_from_data
from collision_course.scenario import PluginSpec

ROOT = Path(__file__).resolve().parent.parent


def main(scenario: str = str(ROOT / "scenarios" / "gen_random.yaml"), seeds: int = 2) -> dict:
    # the document, re-read with each seed, so a generated crowd is generated anew per seed
    document = yaml.safe_load(Path(scenario).read_text())
    table = {}
    for kind in ("cpa", "los"):
        for horizon in (1.0, 3.0):
            recalls, leads = [], []
            for seed in range(int(seeds)):
                metrics = MetricsCollector()
                sim = Simulation(scenario_from_data(dict(document, seed=seed), scenario), listeners=[metrics],
                                 predictor=PluginSpec(kind=kind, horizon=horizon), policy=PluginSpec(kind="none"))
                sim.run()
                scored = metrics.summary(sim)["prediction"]
                if scored["contacts"]:
                    recalls.append(scored["recall"])
                    leads.append(scored["lead_time"]["median"] or 0.0)
            table[(kind, horizon)] = (mean(recalls) if recalls else None, mean(leads) if leads else None)
            recall, lead = table[(kind, horizon)]
            print(f"{kind:4s} horizon {horizon:.0f} s: recall {recall if recall is None else round(recall, 3)}, "
                  f"median lead {lead if lead is None else round(lead, 2)} s")
    return table


if __name__ == "__main__":
    main(*sys.argv[1:3])
