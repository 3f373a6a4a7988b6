"""Deadlock breaking, shared by the policies that need it.

What counts as deadlocked is written once, in sim/liveness.py (the metrics count the same
rule). Symmetric jams (a circle swap with reciprocal avoidance, an equal-priority pair that
keeps yielding into each other) do not dissolve by themselves. The break is a convention every
robot shares, as traffic rules are: a stuck robot changes its preferred velocity for `hold`
seconds (what it changes to is the policy's choice), and its window starts afresh after it.
"""
from __future__ import annotations

import numpy as np

from ..sim.liveness import DEADLOCK_FRACTION, DEADLOCK_WINDOW, MOVING_SPEED, ProgressWindow

BREAK_HOLD = 1.5    # s a deadlock break lasts unless the policy says otherwise


class StuckDetector:
    """Who is deadlocked (sim/liveness.py's rule) and whose break is active this step."""

    def __init__(self, n: int, dt: float, nominal: np.ndarray, window: float = DEADLOCK_WINDOW,
                 fraction: float = DEADLOCK_FRACTION, hold: float = BREAK_HOLD, forget: bool = False) -> None:
        # forget: after a break the robot is judged again only once a whole window has passed
        # (a robot that a break has turned away from its goal is otherwise stuck at once)
        self.forget = forget
        self.window = ProgressWindow(n, dt, nominal, window, fraction)
        self.hold_steps = max(1, int(round(hold / dt)))
        self.until = np.zeros(n, np.int64)
        self.step = 0
        self.stuck = np.zeros(n, bool)
        self.started = np.zeros(n, bool)        # whose break starts this step

    def update_positions(self, pos: np.ndarray, pref_speed: np.ndarray, done: np.ndarray) -> np.ndarray:
        """Record this step's positions (N, 2), progress being the distance come over the
        window (robots without a goal); return the robots whose break is active now."""
        if np.ndim(pos) != 2:
            raise ValueError(f"positions must be (N, 2), got shape {np.shape(pos)}")
        return self._record(pos, pref_speed, done)

    def update_distances(self, dist: np.ndarray, pref_speed: np.ndarray, done: np.ndarray) -> np.ndarray:
        """Record this step's distances to the goal (N,), progress being how much nearer the
        goal has come over the window; return the robots whose break is active now."""
        if np.ndim(dist) != 1:
            raise ValueError(f"distances must be (N,), got shape {np.shape(dist)}")
        return self._record(dist, pref_speed, done)

    def _record(self, progress_of: np.ndarray, pref_speed: np.ndarray, done: np.ndarray) -> np.ndarray:
        self.step += 1
        self.stuck = self.window.update(progress_of, (pref_speed > MOVING_SPEED) & ~done)
        start = self.stuck & (self.until <= self.step)
        self.started = start
        self.until = np.where(start, self.step + self.hold_steps, self.until)
        self.window.restart(np.flatnonzero(start), self.forget)   # a fresh window after each break
        return (self.until > self.step) & ~done


def rotate(v: np.ndarray, angle: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.column_stack((c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]))
