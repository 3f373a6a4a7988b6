"""A listener of one's own: the closest approach of every robot pair over a run.

A listener is any object with `on_step(sim, record)` and `on_finish(sim, complete)`; it gets
each step's state and events and does no I/O in the loop. This one keeps, per pair, the
smallest surface gap seen (numpy over the pairs each step, no Python pair loop).

    .venv/bin/python examples/custom_listener.py [SCENARIO]
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from collision_course import Simulation, load_scenario

ROOT = Path(__file__).resolve().parent.parent


class ClosestApproach:
    def __init__(self) -> None:
        self.gap: np.ndarray | None = None
        self.ids: list[str] = []

    def on_step(self, sim, record) -> None:
        n = sim.table.n_robots
        pos, radius = record.pos[:n], sim.table.radius[:n]
        i, j = np.triu_indices(n, 1)
        gap = np.hypot(*(pos[i] - pos[j]).T) - radius[i] - radius[j]
        self.gap = gap if self.gap is None else np.minimum(self.gap, gap)
        self.i, self.j, self.ids = i, j, list(sim.table.ids[:n])

    def on_finish(self, sim, complete: bool) -> None:
        pass

    def closest(self, k: int = 3) -> list[tuple[str, str, float]]:
        if self.gap is None:
            return []
        order = np.argsort(self.gap, kind="stable")[:k]
        return [(self.ids[self.i[o]], self.ids[self.j[o]], float(self.gap[o])) for o in order]


def main(scenario: str = str(ROOT / "scenarios" / "circle_swap_12.yaml")) -> list[tuple[str, str, float]]:
    listener = ClosestApproach()
    Simulation(load_scenario(scenario), listeners=[listener]).run()
    for a, b, gap in listener.closest():
        print(f"{a} - {b}: closest surface gap {gap:.3f} m")
    return listener.closest()


if __name__ == "__main__":
    main(*sys.argv[1:2])
