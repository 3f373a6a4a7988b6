"""`observation: scan`: the learning environments' lidar observation (sim/lidar.py's caster).

As gym-collision-avoidance's laser-scan observation: the goal in the robot's frame and its
speed, then the ranges of its beams (metres, beam 0 along its heading, counter-clockwise; no
return within range reads as the range). The beams, field of view, range and noise are the
scenario's lidar settings (`sensing:` with `model: lidar`, or the lidar defaults), and the
scan is cast fresh at every observation from the true state, with its own noise stream seeded
by the episode's seed, so the simulation's own draws are the same with or without it.
"""
from __future__ import annotations

import numpy as np
from gymnasium import spaces

from ..sim.lidar import Lidar
from ..sim.walls import Walls

OBSERVATIONS = ("state", "scan")


def check_observation(observation: str) -> str:
    if observation not in OBSERVATIONS:
        raise ValueError(f"observation {observation!r}: expected one of {', '.join(OBSERVATIONS)}")
    return observation


class ScanObserver:
    """Casts the scans of chosen robots of one episode."""

    def __init__(self, scenario, radius: np.ndarray, n_robots: int):
        from types import SimpleNamespace
        cfg = SimpleNamespace(**scenario.sensing.lidar())
        self.lidar = Lidar(cfg, Walls.from_scenario(scenario, bounds=True), radius, n_robots, scenario.seed)
        self.beams, self.range = self.lidar.beams, self.lidar.max_range

    @staticmethod
    def space(scenario, head_high: list[float]) -> spaces.Box:
        """[goal x, goal y, speed] (bounds `head_high`, speed >= 0) then the beams in [0, range]."""
        cfg = scenario.sensing.lidar()
        high = np.array(list(head_high) + [float(cfg["range"])] * int(cfg["beams"]), np.float32)
        low = np.zeros_like(high)
        low[0:2] = -high[0:2]
        return spaces.Box(low, high, dtype=np.float32)

    def ranges(self, t: float, pos: np.ndarray, heading: np.ndarray, robots: np.ndarray) -> np.ndarray:
        """(len(robots), beams) ranges, the range itself where a beam has no return."""
        scan = self.lidar.scan(t, pos, heading, robots)
        return np.where(np.isfinite(scan.ranges), scan.ranges, self.range)
