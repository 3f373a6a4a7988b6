"""One scenario run from Python: the same folder `collision-course run` writes, then its numbers.

    .venv/bin/python examples/run_scenario.py [SCENARIO] [OUT]
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from collision_course import load_scenario, run_to_folder

ROOT = Path(__file__).resolve().parent.parent


def main(scenario: str = str(ROOT / "scenarios" / "thesis_two_robots.yaml"), out: str = "out/example-run") -> dict:
    run_to_folder(load_scenario(scenario), out, force=True)      # events.jsonl, trajectory.csv, metrics.json
    metrics = json.loads((Path(out) / "metrics.json").read_text())
    print(f"{metrics['scenario']}: {metrics['contacts']} contacts, {metrics['warnings']} warnings, "
          f"min separation {metrics['min_separation']:.3f} m; outputs in {out}")
    return metrics


if __name__ == "__main__":
    main(*sys.argv[1:3])
