"""What a learning agent's action means for its robot's drive (docs/kinematics.md).

Every action is a `Box(-1, 1, (2,))`, whatever the drive; what the two numbers drive follows the robot's
drive. An omni or unicycle robot keeps the meaning the envs give it (speed and turn rate). A
`diff_drive` robot's action is its two wheel speeds, left and right, as fractions of
max_wheel_speed (a wheel may run backwards); an `ackermann` robot's is a speed, as a fraction
of its top speed ((a + 1) / 2, forward only; a, either way, for a car that may `reverse`), and
a steering angle, as a fraction of max_steer. They reach the drive as its own inputs
(`Kinematics.drive_directly`), so its wheel, steering and acceleration limits bind the agent as
they bind every scripted robot.
"""
from __future__ import annotations

import numpy as np

from ..sim.kinematics import MODELS, drives_of


class DriveActions:
    """The robots whose actions are their drive's own inputs, and the scale of each input."""

    def __init__(self, scenario, top_speed: np.ndarray):
        drives = drives_of(scenario)
        model = np.array([MODELS.index(d.model) for d in drives], np.int8)
        self.robots = np.flatnonzero(model >= 2)
        self.model = model
        scale = np.ones((len(drives), 2))
        self.reverse = np.zeros(len(drives), bool)
        for k in self.robots.tolist():
            d = drives[k]
            if d.model == "diff_drive":
                scale[k] = d.max_wheel_speed
            else:
                scale[k] = (top_speed[k], np.radians(d.max_steer))
                self.reverse[k] = d.reverse
        self.scale = scale

    def direct(self, kinematics, robots: np.ndarray, actions: np.ndarray, given: np.ndarray | None = None) -> None:
        """Hand the drive-input robots among `robots` their actions (m, 2) in [-1, 1] for the
        next step; `given` (m,) marks robots that acted (others stand: zero input)."""
        if not len(self.robots):
            return
        robots = np.asarray(robots, np.int64)
        mine = np.isin(robots, self.robots)
        if not mine.any():
            return
        k, a = robots[mine], np.asarray(actions, float).reshape(-1, 2)[mine]
        first = np.where(self.model[k] == 3, np.where(self.reverse[k], a[:, 0], (a[:, 0] + 1) / 2), a[:, 0])
        inputs = np.column_stack((first, a[:, 1])) * self.scale[k]
        if given is not None:
            stand = ~np.asarray(given, bool)[mine]
            inputs[stand] = 0.0
        order = np.argsort(k)
        kinematics.drive_directly(k[order], inputs[order])
