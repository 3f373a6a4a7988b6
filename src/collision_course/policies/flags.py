"""Maneuver flags for velocity-based policies, from the deviation from the preferred velocity.

ORCA-style policies change velocity continuously, so a flag is raised when the command departs
from the preferred velocity by more than an "on" threshold and lowered only when it comes back
within a smaller "off" threshold (a Schmitt trigger): without the gap, a command that hovers
at one threshold would emit a maneuver and a restore every step.

Thresholds: SLOW when speed < (1 - 0.10) x preferred (off again above 1 - 0.05); SPEED_UP when
speed > 1.10 x preferred (off below 1.05); TURN when the heading differs by more than 10 deg
(off below 5 deg), judged only while both speeds exceed MOVING_SPEED (sim/liveness.py; a parked heading means nothing).
"""
from __future__ import annotations

import numpy as np

from ..sim.liveness import MOVING_SPEED as MOVING
from ..sim.types import SLOW, SPEED_UP, TURN, Command

SPEED_ON, SPEED_OFF = 0.10, 0.05
TURN_ON, TURN_OFF = np.radians(10.0), np.radians(5.0)
SPEED_FLOOR = 1e-9    # m/s: divides the speed ratio of a robot whose preferred speed is zero


def deviation_flags(cmd: Command, pref: Command, previous: np.ndarray, done: np.ndarray) -> np.ndarray:
    """Flags (n_robots,) int8 with hysteresis against the previous step's flags. A negative
    speed (a robot backing up) is judged as the velocity it is: that speed, the other way."""
    speed = np.abs(cmd.speed)
    heading = np.where(cmd.speed < 0, cmd.heading + np.pi, cmd.heading)
    ratio = speed / np.maximum(pref.speed, SPEED_FLOOR)
    had = previous.astype(np.int16)
    slow = np.where(had & SLOW, ratio < 1 - SPEED_OFF, ratio < 1 - SPEED_ON) & (pref.speed > MOVING)
    fast = np.where(had & SPEED_UP, ratio > 1 + SPEED_OFF, ratio > 1 + SPEED_ON) & (pref.speed > MOVING)
    dh = np.abs((heading - pref.heading + np.pi) % (2 * np.pi) - np.pi)
    moving = (speed > MOVING) & (pref.speed > MOVING)
    turn = np.where(had & TURN, dh > TURN_OFF, dh > TURN_ON) & moving
    flags = slow * SLOW | fast * SPEED_UP | turn * TURN
    return np.where(done, 0, flags).astype(np.int8)
