"""The named thresholds of liveness, written once: what "moving" and "deadlocked" mean.

Policies (policies/deadlock.py, flags.py, clearance.py) and the metrics
(study/avoidance_metrics.py) import these, so the deadlocks a policy breaks and the deadlocks a
report counts are the same events.

- MOVING_SPEED: a robot whose preferred (or commanded) speed is at most this wants to stand
  still; its heading means nothing and it cannot be stuck.
- Deadlock: a robot that has a goal, has not arrived and wants to move is deadlocked while,
  over the last DEADLOCK_WINDOW seconds, it came less than DEADLOCK_FRACTION of what its nominal
  speed would cover in that time closer to its goal (2 s and 20%: 0.4 m at 1 m/s). Progress
  toward the goal, not distance travelled, so a robot that circles without getting anywhere
  counts too. Without a goal (a robot that only cruises) the displacement is judged instead.
  One deadlock episode is the onset of such a stretch; it ends when the robot makes progress
  again (or arrives).
"""
from __future__ import annotations

import numpy as np

MOVING_SPEED = 0.05        # m/s
DEADLOCK_WINDOW = 2.0      # s
DEADLOCK_FRACTION = 0.2    # of nominal speed x window


def deadlock_rule_text(window: float = DEADLOCK_WINDOW, fraction: float = DEADLOCK_FRACTION) -> str:
    return (f"less than {fraction:g} x nominal speed x {window:g} s closer to the goal over the "
            f"last {window:g} s while wanting to move (preferred speed > {MOVING_SPEED:g} m/s)")


class ProgressWindow:
    """The deadlock rule over a sliding window, one robot per column.

    `update` takes, per robot, the scalar whose decrease is progress (the distance to the goal)
    or positions (N, 2) whose displacement is (no goal), and returns who is deadlocked now.
    """

    def __init__(self, n: int, dt: float, nominal: np.ndarray, window: float = DEADLOCK_WINDOW,
                 fraction: float = DEADLOCK_FRACTION):
        self.size = max(2, int(round(window / dt)) + 1)
        self.history: np.ndarray | None = None
        self.k = 0
        self.need = fraction * np.asarray(nominal, float) * window
        self.n = n

    def update(self, value: np.ndarray, wants: np.ndarray) -> np.ndarray:
        """Record this step's value ((N,) distance to goal or (N, 2) position); who is stuck."""
        value = np.asarray(value, float)
        if self.history is None:
            self.history = np.full((self.size,) + value.shape, np.nan)
        self.history[self.k % self.size] = value
        oldest = self.history[(self.k + 1) % self.size]
        self.k += 1
        if value.ndim == 1:
            progress = oldest - value
        else:
            progress = np.hypot(*(value - oldest).T)
        return (progress < self.need) & wants & ~np.isnan(progress)

    def restart(self, rows: np.ndarray, forget: bool = False) -> None:
        """A fresh window for these robots (after a deadlock break has been started): progress
        counted from now on, or (`forget`) no judgement at all until a whole window has passed."""
        if self.history is not None:
            self.history[:, rows] = np.nan if forget else self.history[(self.k - 1) % self.size, rows]
