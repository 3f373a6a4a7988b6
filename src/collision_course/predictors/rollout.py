"""`rollout`: the physics look-ahead reference the kinematic predictors are held against.

Every step it forks the simulation's pymunk world (same bodies, walls, substeps and contact
mode; `World.fork`) at the *observed* state, so sensing noise reaches it as it reaches every
predictor, holds the current commands (each robot's last command; for obstacles the observed
velocity) and steps to the horizon. The
contacts of that look-ahead are its warnings, with their times as time to contact. Unlike
`cpa` it sees pushes, walls and chains of contacts; like any predictor it cannot know what the
bodies will be commanded later (goal arrival, turns, avoidance).

Its cost is a physics run of the horizon per control step, so above `max_robots` it refuses
with a UserError when built, instead of a run that would not finish. It needs the run's world
to fork, so it is built with it (`build(options, ctx)` takes `ctx.world`): the simulation and
`collision-course measure` give it at construction, never a handle on the simulation.
"""
from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from ..errors import UserError
from ..scenario.schema import Scenario
from ..sim.state import BodyTable, Observation
from ..sim.types import BuildContext, Forecast
from ..sim.world import WALL, World
from .base import Options, Predictor, VelocitySource


class RolloutOptions(Options):
    max_robots: int = Field(100, ge=1, le=100_000, description="refuse scenarios with more robots")


class RolloutPredictor(Predictor, name="rollout"):
    Options = RolloutOptions

    @staticmethod
    def _refusal(n_robots: int, options: RolloutOptions) -> str | None:
        if n_robots <= options.max_robots:
            return None
        return (f"predictor rollout: {n_robots} robots is more than its max_robots = {options.max_robots} "
                f"(each step is a physics run of the horizon); raise predictor.max_robots or use cpa or cone")

    @classmethod
    def check_scenario(cls, options: RolloutOptions, scenario: Scenario) -> tuple[str, str] | None:
        """At load time, so `validate` refuses what a run would."""
        message = cls._refusal(len(scenario.robots), options)
        return ("max_robots", message) if message else None

    def __init__(self, options: RolloutOptions, table: BodyTable, world: World) -> None:
        message = self._refusal(table.n_robots, options)
        if message:
            raise UserError(message)
        self.options = options
        self.table = table
        self.velocity = VelocitySource(options.velocity, options.tracking)
        self.world = world              # forked every step, never stepped itself

    @classmethod
    def build(cls, options: RolloutOptions, ctx: BuildContext) -> RolloutPredictor:
        return cls(options, ctx.table, ctx.world)

    def predict(self, obs: Observation) -> Forecast:
        obs = self.velocity(obs)
        first = self._first_contacts(obs)
        if not first:
            return Forecast.empty(self.name)
        keys = np.fromiter(first.keys(), np.int64, len(first))
        t = np.fromiter(first.values(), float, len(first))
        order = np.argsort(keys)
        keys, ttc = keys[order], np.maximum(t[order] - obs.t, 0.0)
        i, j = keys // self.table.n, keys % self.table.n
        keep = (ttc <= self.options.horizon + 1e-9) & (i < self.table.n_robots) & self._in_range(obs, i, j)
        return Forecast(self.name, i[keep], j[keep], ttc[keep])

    def _first_contacts(self, obs: Observation) -> dict[int, float]:
        """Pair key -> time of its first body-body contact in the look-ahead."""
        shadow = self.world.fork(obs.pos, obs.vel)
        command = self._commands(obs)
        dt = shadow.scenario.world.dt
        first: dict[int, float] = {}
        n = self.table.n
        for k in range(math.ceil(self.options.horizon / dt - 1e-9)):
            for c in shadow.step(command, obs.t + k * dt):
                if not c.end and c.b != WALL:
                    first.setdefault(c.a * n + c.b, c.t)
        return first

    def _commands(self, obs: Observation) -> np.ndarray:
        """Robots keep their own last commands (known on board, unlike the push they may be
        feeling); obstacles keep the velocity observed, all a robot can know of their intent."""
        command = obs.vel.copy()
        nr = self.table.n_robots
        command[:nr] = self.world.commands()[:nr]
        return command

    def _in_range(self, obs: Observation, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        """Only bodies the robot can sense now may be warned of (sensing.range)."""
        if obs.sensing_range is None:
            return np.ones(len(i), bool)
        d = obs.pos[j] - obs.pos[i]
        return np.hypot(d[:, 0], d[:, 1]) <= obs.sensing_range
