"""`priority`: the thesis's rules 1-3 (Pancholi 2011, section 2), made to hold up in crowds.

1-2. On collision course the lower-priority robot slows (or, with `mode: speed_up`, the
     higher one speeds up by 1/factor within its max_speed).
3.   At equal priority the robot with the lower id turns by `turn_angle` degrees to
     `turn_direction`. Obstacles and walls have infinite priority: the robot always yields to
     them, and turns away from a wall as well.

What the thesis left open, decided here:
- Many conflicts at once: every conflict assigns its roles, and each robot takes the most
  restrictive combination (it slows if any conflict says so, turns if any says so, never
  speeds up while it also slows; the turn is one `turn_angle`, never accumulated).
- How much to slow: the thesis's `factor` first; if the constant-velocity closest approach to
  the robots it yields to still comes within `clearance` inside the horizon, factor^2, then a
  stop; the first that clears, else the one that passes farthest.
- Hysteresis: a conflict stays latched for `hold` seconds after its last warning, so a
  predictor that flickers (LOS at long range does) no longer makes commands chatter between
  slow and restore; after that it is released only once going back to the preferred
  velocities would keep the pair `release_clearance` apart over the horizon (constant velocity).
  Restore happens once no latched conflict remains.
- Deadlocks: a robot that wants to move but has not progressed for `deadlock_window` seconds
  turns its course by `deadlock_angle` to `turn_direction` at nominal speed for a while
  (policies/deadlock.py): equal-priority pairs that keep yielding into each other, or a robot
  stuck behind one parked on its goal, get out of it.

Speed and turn-rate limits (unicycle kinematics) are the robot's own (`max_turn_rate`,
`max_accel` in the scenario) and apply to every policy's commands (kinematics.py).

The thesis's MATLAB turned by 30 *radians* and reset robot 5 to robot 1's heading; here the
angle is in degrees and every robot is restored to its own goal heading.
"""
from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from ..predictors.base import pair_difference
from ..walls import Walls
from .base import POLICIES, SLOW, SPEED_UP, TURN, Options
from .deadlock import StuckDetector
from .latch import Latch


class PriorityOptions(Options):
    mode: Literal["slow", "speed_up"] = Field("slow", description="who changes speed")
    factor: float = Field(0.5, gt=0, lt=1, description="speed multiplier for the yielding robot")
    turn_angle: float = Field(30.0, gt=0, le=180, description="heading change at equal priority, deg")
    turn_direction: Literal["right", "left"] = "right"
    hold: float = Field(0.5, ge=0, description="s a conflict stays latched after its last warning")
    release_clearance: float = Field(0.25, ge=0, description="m of gap the preferred velocities must "
                                     "keep before a latched conflict is released (hysteresis)")
    clearance: float = Field(0.1, ge=0, description="m of gap the chosen slow-down must leave")
    horizon: float = Field(3.0, gt=0, description="s over which that gap is checked")
    deadlock_window: float = Field(3.0, gt=0, description="s without progress that counts as stuck")
    deadlock_angle: float = Field(90.0, gt=0, le=180, description="deg a stuck robot turns to break free")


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


def closest_gap(dp: np.ndarray, dv: np.ndarray, R: np.ndarray, horizon: float) -> np.ndarray:
    """Smallest surface gap of constant-velocity pairs over [0, horizon]."""
    dpx, dpy, dvx, dvy = dp[..., 0], dp[..., 1], dv[..., 0], dv[..., 1]
    vv = dvx * dvx + dvy * dvy
    t = np.clip(-(dpx * dvx + dpy * dvy) / np.maximum(vv, 1e-300), 0.0, horizon)
    return np.hypot(dpx + dvx * t, dpy + dvy * t) - R


@POLICIES.register("priority")
class PriorityAvoidance:
    Options = PriorityOptions

    def __init__(self, options, table, scenario):
        self.options = options
        self.table = table
        sign = -1.0 if options.turn_direction == "right" else 1.0
        self._turn = sign * np.radians(options.turn_angle)
        self._break = sign * np.radians(options.deadlock_angle)
        self.walls = Walls.from_scenario(scenario)
        self.pairs = Latch(options.hold)
        self.wall_pairs = Latch(options.hold)
        nr = table.n_robots
        self.stuck = StuckDetector(nr, scenario.world.dt, table.nominal_speed[:nr],
                                   window=options.deadlock_window, hold=2.0)

    def adjust(self, obs, preferred, forecast, ctx):
        n, nr = self.table.n, self.table.n_robots
        unsafe = lambda a, b: self._unsafe_release(a, b, obs, preferred)  # noqa: E731
        i, j = self.pairs.update(forecast.i * n + forecast.j, obs.t, n, unsafe)
        nw = max(len(self.walls), 1)
        wi, ww = self.wall_pairs.update(forecast.wall_i * nw + forecast.wall, obs.t, nw)
        flags = conflict_flags(i, j, self.table, self.options.mode)
        np.bitwise_or.at(flags, wi, SLOW | TURN)
        cmd = preferred.copy()
        self._slow(cmd, flags, i, j, obs)
        fast = (flags & SPEED_UP) != 0
        top = self.table.top_speed[:nr]
        cmd.speed[fast] = np.minimum(top[fast], cmd.speed[fast] / self.options.factor)
        turn = (flags & TURN) != 0
        away = self._wall_side(obs, wi, nr)
        cmd.heading[turn] += np.where(away[turn] != 0, away[turn] * abs(self._turn), self._turn)
        self._break_deadlocks(cmd, flags, obs, preferred, ctx.done)
        flags[ctx.done] = 0
        cmd.speed[ctx.done] = preferred.speed[ctx.done]
        cmd.heading[ctx.done] = preferred.heading[ctx.done]
        return cmd, flags

    def _unsafe_release(self, a, b, obs, preferred) -> np.ndarray:
        """Would the pair come within `clearance` if its robots went back to their preferred velocities?"""
        nr = self.table.n_robots
        v = obs.vel.copy()
        v[:nr] = preferred.velocity
        R = self.table.radius[a] + self.table.radius[b]
        gap = closest_gap(pair_difference(obs.pos, a, b), pair_difference(v, a, b), R, self.options.horizon)
        return gap < self.options.release_clearance

    def _slow(self, cmd, flags, i, j, obs) -> None:
        """Slow each yielding robot by the mildest of factor, factor^2, stop that clears."""
        slow = (flags & SLOW) != 0
        if not slow.any():
            return
        levels = np.array([self.options.factor, self.options.factor ** 2, 0.0])
        me, other = self._yield_pairs(i, j, slow)
        nr = self.table.n_robots
        score = np.full((nr, len(levels)), np.inf)
        if len(me):
            dir_me = np.column_stack((np.cos(cmd.heading[me]), np.sin(cmd.heading[me])))
            v_me = (cmd.speed[me][:, None, None] * levels[None, :, None]) * dir_me[:, None, :]
            dv = obs.vel[other][:, None, :] - v_me
            dp = pair_difference(obs.pos, me, other)[:, None, :]
            R = (self.table.radius[me] + self.table.radius[other])[:, None]
            gap = closest_gap(np.broadcast_to(dp, dv.shape), dv, R, self.options.horizon)
            np.minimum.at(score, me, gap)
        ok = score >= self.options.clearance
        pick = np.where(ok.any(axis=1), ok.argmax(axis=1), score.argmax(axis=1))
        cmd.speed[slow] *= levels[pick[slow]]

    def _yield_pairs(self, i, j, slow):
        """(robot, other) for each latched conflict in which a slowing robot gives way."""
        t = self.table
        pi, pj = t.priority[i], t.priority[j]
        me = np.concatenate((i[pi < pj], j[pj < pi]))
        other = np.concatenate((j[pi < pj], i[pj < pi]))
        keep = (me < t.n_robots) & slow[np.minimum(me, t.n_robots - 1)]
        return me[keep], other[keep]

    def _wall_side(self, obs, wi, nr) -> np.ndarray:
        """+1 / -1: the turn that takes each robot's course away from its nearest latched wall."""
        side = np.zeros(nr)
        if len(wi) == 0:
            return side
        reach = float(self.table.top_speed[:nr].max()) * self.options.horizon
        r, _, _, normal, _ = self.walls.nearest(obs.pos, self.table.radius, reach, nr)
        v = obs.vel[r]
        # the wall pushes along its normal: turn toward the side the normal lies on
        cross = v[:, 0] * normal[:, 1] - v[:, 1] * normal[:, 0]
        side[r] = np.where(cross >= 0, 1.0, -1.0)
        return side

    def _break_deadlocks(self, cmd, flags, obs, preferred, done) -> None:
        nr = self.table.n_robots
        breaking = self.stuck.update(obs.pos[:nr], preferred.speed, done)
        if breaking.any():
            cmd.speed[breaking] = preferred.speed[breaking]
            cmd.heading[breaking] = preferred.heading[breaking] + self._break
            flags[breaking] = (flags[breaking] & ~np.int8(SLOW | SPEED_UP)) | TURN
