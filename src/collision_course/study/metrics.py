"""Run metrics, accumulated step by step so memory stays flat however long the run."""
from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.spatial import cKDTree

from ..sim.state import NeighbourCache
from .avoidance_metrics import AvoidanceMetrics
from .scoring import RunPredictionScore

if TYPE_CHECKING:
    from ..sim.simulation import Simulation, StepRecord

GAP_REACH = 1.0   # m: gaps up to this are found in the shared neighbour list, no tree needed


def min_gap(pos: np.ndarray, radius: np.ndarray, n_robots: int, neighbours=None) -> float:
    """Smallest surface-to-surface gap over pairs involving a robot (negative: overlap).

    With a `NeighbourCache` (the collector keeps its own), the pairs within 2 r_max + GAP_REACH
    come from its list (no KD-tree each step); when the smallest gap among them is within reach,
    no pair outside can be smaller, so the answer is exact. Otherwise it falls back to a tree.
    """
    n = len(pos)
    if n < 2 or n_robots == 0:
        return math.inf
    if neighbours is not None:
        gap = neighbours.smallest_gap(pos, radius, 2.0 * float(radius.max()) + GAP_REACH, n_robots)
        if gap is not None and gap <= GAP_REACH:
            return gap
    tree = cKDTree(pos)
    d, nn = tree.query(pos[:n_robots], k=2)
    upper = float(np.min(d[:, 1] - radius[:n_robots] - radius[nn[:, 1]]))
    pairs = tree.query_pairs(max(upper, 0.0) + 2.0 * float(radius.max()) + 1e-9, output_type="ndarray")
    pairs = pairs[pairs.min(axis=1) < n_robots] if len(pairs) else pairs
    if len(pairs) == 0:
        return upper
    gaps = np.hypot(*(pos[pairs[:, 0]] - pos[pairs[:, 1]]).T) - radius[pairs[:, 0]] - radius[pairs[:, 1]]
    return float(min(upper, gaps.min()))


def finite_or_none(x: float) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


# The metric listeners every run reports besides the counts below, in metrics.json's order.
# Each has on_step, on_finish and metrics(sim) -> dict; a new metric is one module in study/
# and one entry here (or pass `extensions=` to choose per collector). Each is called with
# the run's metric options as keywords (risk_ratio: simulate the passive twin) and takes
# **_ for those it does not use.
DEFAULT_EXTENSIONS: tuple[Callable[..., Any], ...] = (RunPredictionScore, AvoidanceMetrics)


class MetricsCollector:
    """A simulation listener that counts contacts, warnings, maneuvers and goals."""

    def __init__(self, extensions: list | None = None, *, risk_ratio: bool = False):
        self.extensions = ([make(risk_ratio=risk_ratio) for make in DEFAULT_EXTENSIONS]
                           if extensions is None else extensions)
        self.started = time.perf_counter()
        self.contacts = self.robot_robot = self.robot_obstacle = 0
        self.obstacle_obstacle = self.wall_contacts = 0
        self.first_contact_t: float | None = None
        self.min_separation = math.inf
        self.warnings = self.maneuvers = self.goals_reached = 0
        self.steps = 0
        self.t_reached = 0.0
        self.complete = False
        self.extra: dict[str, Any] = {}
        self._index: dict[str, int] | None = None
        # Its own neighbour list at the gap's short reach, with a wide skin: rebuilt about as
        # rarely as the simulation's, but a small fraction of its length to scan (the
        # simulation's list reaches as far as the predictor looks).
        self._gaps = NeighbourCache(skin=1.5)

    def on_step(self, sim: Simulation, record: StepRecord) -> None:
        self.steps += 1
        self.t_reached = sim.t
        for ext in self.extensions:
            ext.on_step(sim, record)
        gap = min_gap(record.pos, sim.table.radius, sim.nr, self._gaps)
        self.min_separation = min(self.min_separation, gap)
        nr = sim.nr
        if self._index is None:                  # ids never change during a run
            self._index = {i: k for k, i in enumerate(sim.table.ids)}
        index = self._index
        for ev in record.events:
            kind = ev["type"]
            if kind == "contact":
                self._count_contact(ev, index, nr)
            elif kind == "warning":
                self.warnings += 1
            elif kind == "maneuver" and ev["action"] != "restore":
                self.maneuvers += 1
            elif kind == "goal_reached":
                self.goals_reached += 1

    def _count_contact(self, ev: dict, index: dict, nr: int) -> None:
        if ev["b"] == "wall":
            self.wall_contacts += 1
            return
        robots = (index[ev["a"]] < nr) + (index[ev["b"]] < nr)
        if robots == 0:
            self.obstacle_obstacle += 1
            return
        self.contacts += 1
        if robots == 2:
            self.robot_robot += 1
        else:
            self.robot_obstacle += 1
        if self.first_contact_t is None:
            self.first_contact_t = ev["t"]

    def on_finish(self, sim: Simulation, complete: bool) -> None:
        self.complete = complete
        for ext in self.extensions:
            ext.on_finish(sim, complete)
        pos = sim.state()["pos"]
        self.min_separation = min(self.min_separation, min_gap(pos, sim.table.radius, sim.nr))

    def summary(self, sim: Simulation) -> dict[str, Any]:
        out = {
            "scenario": sim.scenario.name, "seed": sim.scenario.seed, "complete": self.complete,
            "t_reached": round(self.t_reached, 9), "duration": sim.scenario.world.duration,
            "predictor": sim.predictor_spec.kind, "avoidance": sim.avoidance_spec.kind,
            "robots": sim.nr, "obstacles": sim.table.n - sim.nr, "steps": self.steps,
            "substeps": sim.world.substeps, "contacts": self.contacts,
            "robot_robot_contacts": self.robot_robot, "robot_obstacle_contacts": self.robot_obstacle,
            "obstacle_obstacle_contacts": self.obstacle_obstacle, "wall_contacts": self.wall_contacts,
            "first_contact_t": self.first_contact_t,
            "min_separation": finite_or_none(self.min_separation),
            "warnings": self.warnings, "maneuvers": self.maneuvers,
            "goals_reached": self.goals_reached, "goals": sum(r.goal is not None for r in sim.scenario.robots),
            "wall_time_s": round(time.perf_counter() - self.started, 4),
        }
        out.update(self.extra)
        for ext in self.extensions:
            out.update(ext.metrics(sim))
        return out
