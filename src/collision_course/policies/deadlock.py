"""Deadlock detection and breaking, shared by the policies that need it.

A robot is stuck when it wants to move (preferred speed above 0.05 m/s) but has covered less
than `fraction` of the distance its nominal speed would cover over the last `window` seconds.
Symmetric jams (a circle swap with reciprocal avoidance, an equal-priority pair that keeps
yielding into each other) do not dissolve by themselves. The break is a convention every robot
shares, as traffic rules are: a stuck robot turns its preferred velocity by `angle` to the
chosen side for `hold` seconds, so the jam turns into a roundabout.
"""
from __future__ import annotations

import numpy as np


class StuckDetector:
    def __init__(self, n: int, dt: float, nominal: np.ndarray, window: float = 2.0,
                 fraction: float = 0.2, hold: float = 1.5):
        self.size = max(2, int(round(window / dt)) + 1)
        self.history = np.full((self.size, n, 2), np.nan)
        self.k = 0
        self.need = fraction * nominal * window
        self.hold_steps = max(1, int(round(hold / dt)))
        self.until = np.zeros(n, np.int64)
        self.step = 0

    def update(self, pos: np.ndarray, pref_speed: np.ndarray, done: np.ndarray) -> np.ndarray:
        """Record this step's positions; return the robots whose break is active now."""
        self.history[self.k % self.size] = pos
        oldest = self.history[(self.k + 1) % self.size]
        self.k += 1
        self.step += 1
        moved = np.hypot(*(pos - oldest).T)
        stuck = (moved < self.need) & (pref_speed > 0.05) & ~done & ~np.isnan(moved)
        start = stuck & (self.until <= self.step)
        self.until = np.where(start, self.step + self.hold_steps, self.until)
        self.history[:, start] = pos[start]            # a fresh window after each break
        return (self.until > self.step) & ~done


def rotate(v: np.ndarray, angle: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.column_stack((c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]))
