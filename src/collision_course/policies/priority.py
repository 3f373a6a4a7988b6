"""`priority`: the thesis's rules 1-3 (Pancholi 2011, section 2), for every warned pair.

1-2. On collision course the lower-priority robot slows by `factor` (or, with
     `mode: speed_up`, the higher one speeds up by 1/factor within its max_speed).
3.   At equal priority the robot with the lower id turns by `turn_angle` degrees.
A robot in several conflicts takes the most restrictive change (it slows if any conflict says
so, turns if any says so); once no conflict remains it returns to nominal speed and to its goal
heading. Obstacles and walls have infinite priority: the robot always yields to them.

The thesis's MATLAB turned by 30 *radians* and reset robot 5 to robot 1's heading; here the
angle is in degrees and every robot is restored to its own goal heading.
"""
from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from .base import POLICIES, SLOW, SPEED_UP, TURN, Options


class PriorityOptions(Options):
    mode: Literal["slow", "speed_up"] = Field("slow", description="who changes speed")
    factor: float = Field(0.5, gt=0, lt=1, description="speed multiplier for the yielding robot")
    turn_angle: float = Field(30.0, gt=0, le=180, description="heading change at equal priority, deg")
    turn_direction: Literal["right", "left"] = "right"


def conflict_flags(i, j, table, mode: str) -> np.ndarray:
    """Per-robot flags from the warned pairs, combined over all conflicts of each robot."""
    flags = np.zeros(table.n_robots, dtype=np.int8)
    if len(i) == 0:
        return flags
    pi, pj = table.priority[i], table.priority[j]
    robot_j = j < table.n_robots
    lower = np.where(pi < pj, i, j)       # who yields
    higher = np.where(pi < pj, j, i)
    unequal = pi != pj
    if mode == "slow":
        np.bitwise_or.at(flags, lower[unequal & (lower < table.n_robots)], SLOW)
    else:
        against_robot = unequal & robot_j
        np.bitwise_or.at(flags, higher[against_robot], SPEED_UP)
        np.bitwise_or.at(flags, lower[unequal & ~robot_j], SLOW)   # nobody yields for an obstacle
    equal = ~unequal
    turner = np.where(table.id_rank[i] < table.id_rank[j], i, j)[equal]
    np.bitwise_or.at(flags, turner, TURN)
    flags[(flags & SLOW) != 0] &= ~np.int8(SPEED_UP)   # slowing is the more restrictive change
    return flags


@POLICIES.register("priority")
class PriorityAvoidance:
    Options = PriorityOptions

    def __init__(self, options, table, scenario):
        self.options = options
        self.table = table
        sign = -1.0 if options.turn_direction == "right" else 1.0
        self._turn = sign * np.radians(options.turn_angle)

    def adjust(self, obs, preferred, forecast, ctx):
        flags = conflict_flags(forecast.i, forecast.j, self.table, self.options.mode)
        flags[ctx.done] = 0
        cmd = preferred.copy()
        slow = (flags & SLOW) != 0
        fast = (flags & SPEED_UP) != 0
        cmd.speed[slow] *= self.options.factor
        top = self.table.top_speed[: self.table.n_robots]
        cmd.speed[fast] = np.minimum(top[fast], cmd.speed[fast] / self.options.factor)
        turn = (flags & TURN) != 0
        cmd.heading[turn] += self._turn
        return cmd, flags
