#!/usr/bin/env python3
"""Step time of the PettingZoo env next to the bare Simulation (docs/api.md's numbers).

    .venv/bin/python tools/bench_pettingzoo.py              # three shipped scenarios, best of 3
    .venv/bin/python tools/bench_pettingzoo.py --steps 300

The env runs the same Simulation step (the scenario's predictor, agents' commands as the
policy) plus its own work: actions in, observations, rewards and the PettingZoo dicts out.
The difference between the two columns is that work. Prints only; writes no file.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from collision_course import Simulation, load_scenario
from collision_course.envs.pettingzoo_env import CollisionCourseParallelEnv
from collision_course.scenario.schema import PluginSpec

ROOT = __import__("pathlib").Path(__file__).resolve().parent.parent
SCENARIOS = ["circle_swap_12", "dense_crossing", "circle_swap_50"]


def one(name: str, steps: int) -> tuple[float, float, int]:
    path = ROOT / "scenarios" / f"{name}.yaml"
    env = CollisionCourseParallelEnv(path, max_cycles=steps)
    env.reset(seed=0)
    zero = np.zeros(2, np.float32)
    n, start = 0, time.perf_counter()
    while env.agents:
        env.step({a: zero for a in env.agents})
        n += 1
    env_ms = (time.perf_counter() - start) / n * 1e3
    sim = Simulation(load_scenario(path), keep_events=False, policy=PluginSpec(kind="none"))
    start = time.perf_counter()
    sim.run(n)
    return env_ms, (time.perf_counter() - start) / n * 1e3, n


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=150, help="steps per timed episode (default 150)")
    ap.add_argument("--repeats", type=int, default=3, help="best of this many (default 3)")
    args = ap.parse_args(argv)
    print("| scenario | agents | env ms/step | Simulation ms/step | env overhead ms/step |")
    print("|---|---|---|---|---|")
    for name in SCENARIOS:
        best = min(one(name, args.steps) for _ in range(args.repeats))
        agents = len(load_scenario(ROOT / "scenarios" / f"{name}.yaml").robots)
        print(f"| {name} | {agents} | {best[0]:.2f} | {best[1]:.2f} | {best[0] - best[1]:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
