"""`priority` with `variant: thesis`: the appendix MATLAB's avoidance as printed, bugs included.

Top.M, per pair (a, b) of its five, every iteration, after the robots moved and before the
collision test:

1. restore: `if (velocity1_changed == 1) new_v1 = v1; elseif ... elseif (theta1_changed == 1)
   new_theta1 = theta1; ...`: whatever was changed at the previous iteration is undone,
   unconditionally, whether or not the pair is still on collision course;
2. for the third pair the restore line reads `new_theta5 = theta1;`: robot 5 takes robot 1's
   heading, not its own (both start at -90 deg in Top.M, so it shows only when they differ);
3. on collision: `if (priority1 > priority2) new_v2 = new_v2/2;` (the lower one halves its
   speed; rules 1-2 of section 2), `elseif (priority2 > priority1) new_v1 = new_v1/2;`, else
   `new_theta1 = new_theta1 - 30;`: the pair's first robot turns by 30 *radians* (1718.87 deg,
   so robot 7 at -90 deg heads -8.87 deg), not degrees; only that one robot turns, although
   section 2 says "either robot" and Figure 11 "both robots".

A change therefore lasts one iteration and is taken again at the next one if the pair is still
warned; the flags (slow, turn) say which. What the MATLAB could not meet, decided here and kept
as close to it as the code allows:
- the restore chain is per pair and the MATLAB's pairs are disjoint, so at most one change per
  pair is ever pending; here every robot's pending change is restored (the same for disjoint
  pairs). A robot warned in several pairs halves (or turns) once per warned pair, as successive
  `new_v = new_v/2` lines would;
- "v1" and "theta1" (what a restore returns to) are the steering's preferred speed and heading:
  Top.M's robots have no goals, so those are their constant starting values;
- "robot 5" and "robot 1" are the fifth and first robots of the scenario's list;
- Top.M has no walls and no obstacles: wall warnings are ignored; an obstacle (priority inf)
  makes its robot halve its speed.

`fix:` turns single bugs off for measuring: `degrees` (turn by 30 deg), `robot5` (restore the
robot's own heading).
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Literal, Protocol

import numpy as np

from ..scenario.schema import Scenario
from ..sim.state import BodyTable, Observation
from ..sim.types import SLOW, TURN, Command, Context, Forecast

MATLAB_TURN = 30.0      # Top.M: new_theta1 = new_theta1 - 30;  (radians)
MATLAB_FACTOR = 0.5     # Top.M: new_v2 = new_v2/2;
ROBOT_5, ROBOT_1 = 4, 0  # Top.M: new_theta5 = theta1;  (list positions)

Fix = Literal["degrees", "robot5"]


class ThesisOptions(Protocol):
    """What the thesis rules read of their policy's options (priority's `fix`)."""

    @property
    def fix(self) -> Sequence[Fix]: ...


class ThesisPriority:
    def __init__(self, options: ThesisOptions, table: BodyTable, scenario: Scenario) -> None:
        self.table = table
        fix = frozenset(options.fix)
        self.turn = np.radians(MATLAB_TURN) if "degrees" in fix else MATLAB_TURN
        self.robot5_bug = "robot5" not in fix
        nr = table.n_robots
        self.turned = np.zeros(nr, bool)          # theta_k_changed
        self.heading_from = np.arange(nr)         # whose "theta" a robot's heading is restored to

    def adjust(self, obs: Observation, preferred: Command, forecast: Forecast,
               ctx: Context) -> tuple[Command, np.ndarray]:
        t, nr = self.table, self.table.n_robots
        # 1-2: restore what the previous iteration changed (robot 5 from robot 1's theta)
        if self.robot5_bug and nr > ROBOT_5 and self.turned[ROBOT_5]:
            self.heading_from[ROBOT_5] = ROBOT_1
        heading = preferred.heading[self.heading_from].copy()
        speed = preferred.speed.copy()
        # 3: the collision branch, per warned pair
        i, j = forecast.i, forecast.j
        pi, pj = t.priority[i], t.priority[j]
        halve = np.zeros(nr, np.int64)
        turns = np.zeros(nr, np.int64)
        slow_j = (pi > pj) & (j < nr)
        np.add.at(halve, j[slow_j], 1)
        np.add.at(halve, i[pj > pi], 1)
        np.add.at(turns, i[pi == pj], 1)
        busy = (halve + turns > 0) & ~ctx.done
        speed = np.where(busy, speed * MATLAB_FACTOR ** halve, speed)
        heading = np.where(busy, heading - self.turn * turns, heading)
        self.turned = busy & (turns > 0)
        flags = np.where(busy & (halve > 0), SLOW, 0) | np.where(self.turned, TURN, 0)
        return Command(heading, speed), flags.astype(np.int8)
