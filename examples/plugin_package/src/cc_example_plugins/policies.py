"""`yield_by_rank`: in each warned pair, the robot that ranks lower stops until the warning ends."""
from __future__ import annotations

import numpy as np

from collision_course.policies import SLOW, Command, Context, Options, Policy
from collision_course.scenario import Scenario
from collision_course.sim.state import BodyTable, Observation
from collision_course.sim.types import Forecast


class YieldByRank(Policy, name="yield_by_rank"):
    """Rank is (priority, earlier in the scenario): the lower-ranked robot of a warned pair stops.

    A pair with an obstacle (which never yields) stops the robot. The rank is a strict order,
    so no two robots wait for each other; a robot can still wait behind a chain of higher ones."""

    Options = Options

    def __init__(self, options: Options, table: BodyTable, scenario: Scenario) -> None:
        super().__init__(options, table, scenario)
        n = table.n_robots
        # higher rank = higher priority, then earlier in the list (index order breaks ties)
        self.rank = np.lexsort((-np.arange(n), table.priority[:n])).argsort()
        self.n = n

    def adjust(self, obs: Observation, preferred: Command, forecast: Forecast,
               ctx: Context) -> tuple[Command, np.ndarray]:
        cmd = preferred.copy()
        flags = np.zeros(self.n, np.int8)
        i, j = forecast.i, forecast.j
        robots = (i < self.n) & (j < self.n)
        ri, rj = i[robots], j[robots]
        losers = np.where(self.rank[ri] < self.rank[rj], ri, rj)
        against_obstacle = np.concatenate([i[~robots & (i < self.n)], j[~robots & (j < self.n)]])
        stop = np.unique(np.concatenate([losers, against_obstacle]))
        cmd.speed[stop] = 0.0
        flags[stop] = SLOW
        return cmd, flags
