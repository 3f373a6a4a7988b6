"""The values that flow through one control step, shared by the loop and every plug-in.

They live here, below `predictors/` and `policies/`, because the loop, steering, kinematics,
walls and rendering all read them: a plug-in package is the wrong home for a type its callers
need too.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..scenario.schema import Scenario
from .state import BodyTable
from .tolerances import NO_DIRECTION
from .world import World

# Maneuver flags per robot; the simulation turns their changes into maneuver events.
SLOW, SPEED_UP, TURN = 1, 2, 4
ACTIONS = ((SLOW, "slow"), (SPEED_UP, "speed_up"), (TURN, "turn"))


@dataclass(frozen=True)
class Forecast:
    """Pairs (i < j) on collision course with their estimated time to contact (s)."""

    predictor: str
    i: np.ndarray
    j: np.ndarray
    ttc: np.ndarray
    # Robots on course for a static wall (optional, empty by default; see walls.py):
    # robot index, wall index (into the scenario's walls) and time to contact.
    wall_i: np.ndarray = field(default_factory=lambda: np.empty(0, np.int64))
    wall: np.ndarray = field(default_factory=lambda: np.empty(0, np.int64))
    wall_ttc: np.ndarray = field(default_factory=lambda: np.empty(0, float))

    @classmethod
    def empty(cls, predictor: str) -> Forecast:
        z = np.empty(0, np.int64)
        return cls(predictor, z, z, np.empty(0, float))

    def __len__(self) -> int:
        return len(self.i)

    def keys(self, n: int) -> np.ndarray:
        return self.i * n + self.j


@dataclass
class Command:
    """Heading (rad) and speed (m/s) for each robot."""

    heading: np.ndarray
    speed: np.ndarray

    @property
    def velocity(self) -> np.ndarray:
        return self.speed[:, None] * np.column_stack((np.cos(self.heading), np.sin(self.heading)))

    @classmethod
    def from_velocity(cls, v: np.ndarray, fallback_heading: np.ndarray) -> Command:
        speed = np.hypot(v[:, 0], v[:, 1])
        heading = np.where(speed > NO_DIRECTION, np.arctan2(v[:, 1], v[:, 0]), fallback_heading)
        return cls(heading, speed)

    def copy(self) -> Command:
        return Command(self.heading.copy(), self.speed.copy())


@dataclass
class Context:
    """What a policy may know besides the observation: who is done, what each robot wants."""

    table: BodyTable
    done: np.ndarray            # (n_robots,) bool: arrived robots are parked
    dt: float
    # the robots' drives and their state now (sim/kinematics.py): `drive.reach(dt)` is what
    # each robot can fly next step; read-only for policies
    drive: Any = None


@dataclass(frozen=True)
class BuildContext:
    """What a plug-in may be built from: the body table, the scenario and the physics world.

    The simulation hands it to `build(options, ctx)` once, before the first step. The world is
    there for the look-ahead predictors that fork it (rollout); nothing may step it but the
    simulation.
    """

    table: BodyTable
    scenario: Scenario
    world: World
