"""Preferred commands: head for the goal at nominal speed, or keep the initial course.

Speed is capped at distance/dt near the goal so a robot stops on its goal instead of
overshooting and circling it.
"""
from __future__ import annotations

import numpy as np

from ..scenario.schema import Scenario
from .types import Command


class Steering:
    def __init__(self, scenario: Scenario, dt: float):
        robots = scenario.robots
        self.dt = dt
        self.has_goal = np.array([r.goal is not None for r in robots])
        self.goal = np.array([r.goal if r.goal is not None else r.position for r in robots], dtype=float)
        self.tolerance = np.array([r.goal_tolerance or r.radius for r in robots], dtype=float)
        self.nominal = np.array([r.speed for r in robots], dtype=float)
        self.course = np.radians([r.heading for r in robots])

    def preferred(self, pos: np.ndarray, done: np.ndarray) -> Command:
        heading = self.course.copy()
        speed = self.nominal.copy()
        to_goal = self.goal - pos
        dist = np.hypot(to_goal[:, 0], to_goal[:, 1])
        seek = self.has_goal & (dist > 1e-12)
        heading[seek] = np.arctan2(to_goal[seek, 1], to_goal[seek, 0])
        speed[self.has_goal] = np.minimum(speed[self.has_goal], dist[self.has_goal] / self.dt)
        speed[done] = 0.0
        return Command(heading, speed)

    def arrived(self, pos: np.ndarray) -> np.ndarray:
        dist = np.hypot(*(self.goal - pos).T)
        return self.has_goal & (dist <= self.tolerance)
