"""Preferred commands: head for the goal at nominal speed, or keep the initial course.

Speed is capped at distance/dt near the goal so a robot stops on its goal instead of
overshooting and circling it, and, for a drive that brakes at a bounded rate, at
sqrt(2 a distance): the speed from which it can still stop on the goal. A car whose goal
lies inside the circle it would turn on goes straight until it no longer does (else it would
circle its goal for ever).
"""
from __future__ import annotations

import numpy as np

from ..scenario.schema import Scenario
from .kinematics import brake_decel, turn_radius, wrap
from .tolerances import NO_DIRECTION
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
        decel = brake_decel(scenario)
        self.decel = decel if np.isfinite(decel).any() else None
        radius = turn_radius(scenario)
        self.turn_radius = radius if radius.any() else None

    def preferred(self, pos: np.ndarray, done: np.ndarray, facing: np.ndarray | None = None) -> Command:
        """Heading and speed toward each goal; `facing` (the drives' headings) lets a car whose
        goal is inside its turning circle drive straight on first."""
        heading = self.course.copy()
        speed = self.nominal.copy()
        to_goal = self.goal - pos
        dist = np.hypot(to_goal[:, 0], to_goal[:, 1])
        seek = self.has_goal & (dist > NO_DIRECTION)
        heading[seek] = np.arctan2(to_goal[seek, 1], to_goal[seek, 0])
        speed[self.has_goal] = np.minimum(speed[self.has_goal], dist[self.has_goal] / self.dt)
        if self.decel is not None:
            speed[self.has_goal] = np.minimum(speed[self.has_goal],
                                              np.sqrt(2.0 * self.decel[self.has_goal] * dist[self.has_goal]))
        if self.turn_radius is not None and facing is not None:
            r = self.turn_radius
            side = np.sign(wrap(heading - facing))                   # +1: the goal is to the left
            centre = pos + (side * r)[:, None] * np.column_stack((-np.sin(facing), np.cos(facing)))
            inside = seek & (r > 0) & (np.hypot(*(self.goal - centre).T) < r)
            heading[inside] = facing[inside]
        speed[done] = 0.0
        return Command(heading, speed)

    def arrived(self, pos: np.ndarray) -> np.ndarray:
        dist = np.hypot(*(self.goal - pos).T)
        return self.has_goal & (dist <= self.tolerance)
