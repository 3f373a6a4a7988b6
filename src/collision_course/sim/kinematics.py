"""Unicycle limits on the commands: the thesis's equation (1), x' = v cos(theta),
y' = v sin(theta), theta' = W, with |W| <= max_turn_rate and |v'| <= max_accel.

Policies say where each robot should head and how fast; this turns that into what a robot with
a bounded turn rate and acceleration can do in one control step, whichever policy spoke. A
robot without the limits (the default) gets its command unchanged. A robot that arrives on its
goal is parked at once (a brake, not a deceleration), as the steering has always done, unless
the policy declares that it commands arrived robots (`Policy.commands_parked`): then the
simulation passes none as braked and the policy's command for them is limited like any other.
"""
from __future__ import annotations

import numpy as np

from .types import Command


class Kinematics:
    def __init__(self, scenario):
        robots = scenario.robots
        self.w_max = np.radians([np.inf if r.max_turn_rate is None else r.max_turn_rate for r in robots])
        self.a_max = np.array([np.inf if r.max_accel is None else r.max_accel for r in robots], float)
        self.top = np.array([r.top_speed for r in robots], float)
        self.active = bool(np.isfinite(self.w_max).any() or np.isfinite(self.a_max).any())
        # the robot starts as the scenario places it: its own heading and nominal speed
        self.heading = np.radians([r.heading for r in robots]).astype(float)
        self.speed = np.array([r.speed for r in robots], float)

    def limit(self, cmd: Command, braked: np.ndarray, dt: float) -> Command:
        """The reachable command nearest `cmd` from the previous one, per robot; `braked`
        robots (arrived ones, unless the policy commands them) are stopped at once."""
        if not self.active:
            if braked.any() and cmd.speed[braked].any():
                cmd = cmd.copy()
                cmd.speed[braked] = 0.0
            return cmd
        turn = (cmd.heading - self.heading + np.pi) % (2 * np.pi) - np.pi
        max_turn = self.w_max * dt
        heading = np.where(np.isfinite(max_turn), self.heading + np.clip(turn, -max_turn, max_turn), cmd.heading)
        dv = self.a_max * dt
        speed = np.clip(cmd.speed, self.speed - dv, self.speed + dv)
        speed = np.clip(np.where(np.isfinite(dv), speed, cmd.speed), 0.0, self.top)
        speed = np.where(braked, 0.0, speed)
        self.heading, self.speed = heading, speed
        return Command(heading.copy(), speed.copy())
