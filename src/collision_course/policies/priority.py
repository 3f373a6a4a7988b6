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
  the robots it yields to (or to a wall, over `wall_horizon`) still comes within `clearance`,
  factor^2, then a stop; the first that clears, else the one that passes farthest.
- Closed loop: a turn is checked before it is taken. turn_angle to turn_direction first, then
  its multiples (`turn_steps`), then the other side (`other_side`), then the same slower, then
  a stop: the first that keeps `clearance` from every nearby body over the horizon and from
  the walls over `wall_horizon` (policies/clearance.py). A turn never leads into a wall.
- Hysteresis: a conflict stays latched for `hold` seconds after its last warning, so a
  predictor that flickers (LOS at long range does) no longer makes commands chatter between
  slow and restore; after that it is released only once going back to the preferred
  velocities would keep the pair `release_clearance` apart over the horizon (constant velocity).
  Restore happens once no latched conflict remains.
- Deadlocks: a robot that wants to move but has not progressed for `deadlock_window` seconds
  turns its course by `deadlock_angle` to `turn_direction` at nominal speed for a while
  (policies/deadlock.py): equal-priority pairs that keep yielding into each other, or a robot
  stuck behind one parked on its goal, get out of it.

Drives (a robot's `drive`, docs/kinematics.md) are the robot's own and apply to every policy's
commands (sim/kinematics.py). This policy plans as if robots were omni and lets the drive clip
what it says (it warns once, DriveWarning): its clearances assume turns and stops the drive may
not make. priority_orca is the policy that plans within the drives.

The thesis's MATLAB turned by 30 *radians* and reset robot 5 to robot 1's heading; here the
angle is in degrees and every robot is restored to its own goal heading.
"""
from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from ..scenario.schema import Scenario
from ..sim.state import BodyTable, NeighbourCache, Observation
from ..sim.tolerances import NO_DIRECTION
from ..sim.tracking import TrackingOptions, VelocitySource
from ..sim.types import SLOW, SPEED_UP, TURN, Command, Context, Forecast
from ..sim.variant import ThesisVariant
from ..sim.walls import Walls
from .base import Options, Policy, warn_if_driven
from .clearance import body_margin, first_clear, first_clear_against, pair_closest_gap, wall_margin
from .deadlock import StuckDetector
from .latch import Latch
from .priority_thesis import Fix, ThesisPriority

# rad: a turn of exactly pi (a multiple of turn_angle summed in floating point) is a candidate
ANGLE_TOL = 1e-9
# s a deadlock break of this policy lasts: the value it was tuned with, longer than
# deadlock.BREAK_HOLD (priority_orca's); unifying the two changes this policy's results
BREAK_HOLD = 2.0


class PriorityOptions(Options, ThesisVariant):
    mode: Literal["slow", "speed_up"] = Field("slow", description="who changes speed")
    factor: float = Field(0.5, gt=0, lt=1, description="speed multiplier for the yielding robot")
    turn_angle: float = Field(30.0, gt=0, le=180, description="heading change at equal priority, deg")
    turn_direction: Literal["right", "left"] = "right"
    velocity: Literal["measured", "estimated", "tracked"] = Field(
        "measured", description="what it acts on: the sensed states, finite differences, or the "
                                "Kalman filter's (as the predictors' velocity option)")
    tracking: TrackingOptions = Field(default_factory=lambda: TrackingOptions.model_validate({}), description="the filter of velocity: tracked")
    hold: float = Field(0.5, ge=0, description="s a conflict stays latched after its last warning")
    release_clearance: float = Field(0.25, ge=0, description="m of gap the preferred velocities must "
                                     "keep before a latched conflict is released (hysteresis)")
    clearance: float = Field(0.1, ge=0, description="m of gap the chosen slow-down must leave")
    horizon: float = Field(3.0, gt=0, description="s over which that gap is checked")
    deadlock_window: float = Field(3.0, gt=0, description="s without progress that counts as stuck")
    deadlock_angle: float = Field(90.0, gt=0, le=180, description="deg a stuck robot turns to break free")
    turn_steps: int = Field(3, ge=1, le=6, description="multiples of turn_angle tried per side when "
                            "the first turn would not clear (closed loop); 1: only turn_angle")
    other_side: bool = Field(True, description="if no turn to turn_direction clears, try the other side "
                             "before slowing")
    partner: Literal["none", "slow", "turn"] = Field(
        "none", description="when the equal-priority turner finds no turn that clears at its speed, "
                            "its partner (the higher id) also turns, or slows, or does nothing")
    wall_horizon: float = Field(1.5, gt=0, description="s over which a command must keep `clearance` "
                                "from the walls (re-checked every step)")
    fix: list[Fix] = Field([], description="variant thesis only: bugs to fix one at a time")


def conflict_flags(i: np.ndarray, j: np.ndarray, table: BodyTable, mode: str) -> np.ndarray:
    """Per-robot flags from the warned pairs, combined over all conflicts of each robot.

    Each bit is set by a fancy-indexed `|=`: a robot listed twice gets the same constant bit
    twice, so repeats need no `np.bitwise_or.at` (an unbuffered ufunc, docs/performance.md)."""
    flags = np.zeros(table.n_robots, dtype=np.int8)
    if len(i) == 0:
        return flags
    pi, pj = table.priority[i], table.priority[j]
    unequal = pi != pj
    i_yields = pi < pj
    if mode == "slow":
        lower = np.where(i_yields, i, j)[unequal]        # who yields
        flags[lower[lower < table.n_robots]] |= SLOW
    else:
        robot_j = j < table.n_robots
        flags[np.where(i_yields, j, i)[unequal & robot_j]] |= SPEED_UP
        flags[np.where(i_yields, i, j)[unequal & ~robot_j]] |= SLOW   # nobody yields for an obstacle
    equal = ~unequal
    flags[np.where(table.id_rank[i] < table.id_rank[j], i, j)[equal]] |= TURN
    flags[(flags & SLOW) != 0] &= ~np.int8(SPEED_UP)   # slowing is the more restrictive change
    return flags


class PriorityAvoidance(Policy, name="priority"):
    Options = PriorityOptions

    def __init__(self, options: PriorityOptions, table: BodyTable, scenario: Scenario) -> None:
        warn_if_driven("priority", scenario)
        self.options = options
        self.table = table
        self._thesis = ThesisPriority(options, table, scenario) if options.variant == "thesis" else None
        sign = -1.0 if options.turn_direction == "right" else 1.0
        self._turn = sign * np.radians(options.turn_angle)
        self._break = sign * np.radians(options.deadlock_angle)
        self.walls = Walls.from_scenario(scenario)
        self.neighbours = NeighbourCache()   # at this policy's reach, not the predictor's
        self.pairs = Latch(options.hold)
        self.velocity = VelocitySource(options.velocity, options.tracking)
        self.wall_pairs = Latch(options.hold)
        nr = table.n_robots
        self.stuck = StuckDetector(nr, scenario.world.dt, table.nominal_speed[:nr],
                                   window=options.deadlock_window, hold=BREAK_HOLD)

    def adjust(self, obs: Observation, preferred: Command, forecast: Forecast,
               ctx: Context) -> tuple[Command, np.ndarray]:
        obs = self.velocity(obs)
        if self._thesis is not None:
            return self._thesis.adjust(obs, preferred, forecast, ctx)
        n, nr = self.table.n, self.table.n_robots
        unsafe = lambda a, b: self._unsafe_release(a, b, obs, preferred)  # noqa: E731
        i, j = self.pairs.update(forecast.i * n + forecast.j, obs.t, n, unsafe)
        nw = max(len(self.walls), 1)
        wi, ww = self.wall_pairs.update(forecast.wall_i * nw + forecast.wall, obs.t, nw)
        flags = conflict_flags(i, j, self.table, self.options.mode)
        flags[wi] |= SLOW | TURN
        cmd = preferred.copy()
        fast = (flags & SPEED_UP) != 0
        top = self.table.top_speed[:nr]
        cmd.speed[fast] = np.minimum(top[fast], cmd.speed[fast] / self.options.factor)
        self._slow(cmd, flags, i, j, obs, ctx.done)
        turn = (flags & TURN) != 0
        if turn.any():
            away = self._wall_side(obs, wi, nr)
            blocked = self._turn_closed_loop(cmd, flags, turn, away, obs, ctx.done)
            if self.options.partner != "none":
                self._partners_yield(cmd, flags, i, j, blocked, obs, ctx.done, away)
        self._break_deadlocks(cmd, flags, obs, preferred, ctx.done)
        flags[ctx.done] = 0
        cmd.speed[ctx.done] = preferred.speed[ctx.done]
        cmd.heading[ctx.done] = preferred.heading[ctx.done]
        return cmd, flags

    def _velocities(self, obs: Observation, done: np.ndarray) -> np.ndarray:
        """What the checks assume the other bodies do: keep their velocity; parked robots stand."""
        v = obs.vel.copy()
        v[:self.table.n_robots][done] = 0.0
        return v

    def _candidates(self, heading: np.ndarray, speed: np.ndarray,
                    first_side: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Candidate (heading, speed) per robot, in the order the rules prefer them.

        turn_angle to the first side, then its multiples up to turn_steps, then (other_side)
        the same to the other side, all at each robot's speed; then all of that again at factor
        and factor^2 of it; last a stop on the first turn's heading.
        """
        o = self.options
        steps = np.radians(o.turn_angle) * np.arange(1, o.turn_steps + 1)
        steps = steps[steps <= np.pi + ANGLE_TOL]
        sides = (1.0, -1.0) if o.other_side else (1.0,)
        offs = np.concatenate([s * steps for s in sides])                  # (K,)
        levels = np.array([1.0, o.factor, o.factor ** 2])
        d_head = (first_side[:, None] * offs[None, :])                      # (m, K)
        shape = (len(heading), len(levels), len(offs))
        H = np.broadcast_to(heading[:, None, None] + d_head[:, None, :], shape)
        S = np.broadcast_to(speed[:, None, None] * levels[None, :, None], shape)
        H = np.concatenate((H.reshape(len(heading), -1), heading[:, None] + d_head[:, :1]), axis=1)
        S = np.concatenate((S.reshape(len(heading), -1), np.zeros((len(heading), 1))), axis=1)
        return H, S

    def _candidate_velocities(self, H: np.ndarray, S: np.ndarray) -> np.ndarray:
        """S[..., None] * (cos H, sin H), (m, C, 2), with the cosines and sines of the distinct
        headings only: `_candidates` repeats its K turned headings at every speed level and
        once more for the stop, so cos and sin run over (m, K), not (m, C) (the same values)."""
        K = (H.shape[1] - 1) // 3
        unit = np.stack((np.cos(H[:, :K]), np.sin(H[:, :K])), axis=-1)      # (m, K, 2)
        unit = np.concatenate((unit, unit, unit, unit[:, :1]), axis=1)       # levels, then the stop
        return S[..., None] * unit

    def _turn_closed_loop(self, cmd: Command, flags: np.ndarray, turn: np.ndarray, away: np.ndarray,
                         obs: Observation, done: np.ndarray) -> np.ndarray:
        """Each turning robot takes the first candidate that keeps clear of bodies and walls;
        returns the robots (n_robots,) that could only slow down or found no clear candidate."""
        o, t = self.options, self.table
        me = np.flatnonzero(turn)
        first_side = np.where(away[me] != 0, away[me], np.sign(self._turn))
        H, S = self._candidates(cmd.heading[me], cmd.speed[me], first_side)
        V = self._candidate_velocities(H, S)                                 # (m, C, 2)
        vel = self._velocities(obs, done)
        vmax = float(np.sqrt((vel ** 2).sum(axis=1).max())) if t.n else 0.0
        reach = (float(S.max()) + vmax) * o.horizon + 2 * float(t.radius.max()) + o.clearance
        adjacency = self.neighbours.adjacency(obs.pos, reach, t.n_robots)
        wall = self._wall_margin(obs, me, V, o.wall_horizon)
        # the thesis's turn first, then the others in order, the first that clears; one pass
        pick, none_clear = first_clear_against(obs.pos, vel, t.radius, me, adjacency, reach, V, o.horizon,
                                               o.clearance, o.wall_horizon, wall)
        k = np.arange(len(me))
        cmd.heading[me] = H[k, pick]
        slower = S[k, pick] < cmd.speed[me] - NO_DIRECTION
        cmd.speed[me] = S[k, pick]
        flags[me[slower]] = (flags[me[slower]] | SLOW) & ~np.int8(SPEED_UP)
        blocked = np.zeros(t.n_robots, bool)
        blocked[me[slower | none_clear]] = True
        return blocked

    def _margin(self, obs: Observation, vel: np.ndarray, me: np.ndarray, rows: np.ndarray, other: np.ndarray,
                V: np.ndarray, static_horizon: float | None = None) -> np.ndarray:
        """(len(me), C) clearance margins of candidate velocities V against bodies and walls:
        the smaller of the two, the one place every closed-loop check takes it from (the
        turn's pick takes the same minimum inside its compiled pass)."""
        o, t = self.options, self.table
        margin = body_margin(obs.pos, vel, t.radius, me, rows, other, V, o.horizon, o.clearance, len(me),
                             static_horizon=static_horizon)
        return np.minimum(margin, self._wall_margin(obs, me, V, o.wall_horizon)) if len(self.walls) else margin

    def _wall_margin(self, obs: Observation, me: np.ndarray, V: np.ndarray, horizon: float) -> np.ndarray:
        """(len(me), C) margins of V from the walls; +inf without walls."""
        if not len(self.walls):
            return np.full(V.shape[:2], np.inf)
        return wall_margin(self.walls, obs.pos[me], self.table.radius[me], V, horizon, self.options.clearance)

    def _partners_yield(self, cmd: Command, flags: np.ndarray, i: np.ndarray, j: np.ndarray, blocked: np.ndarray,
                        obs: Observation, done: np.ndarray, away: np.ndarray) -> None:
        """A turner with no clear turn: its equal-priority partner slows for it (rule 1 for the pair).

        The partner's levels (factor, factor^2, stop) are checked against the turner's new
        command and the walls; only partners that had no maneuver of their own are asked.
        """
        if not blocked.any() or len(i) == 0:
            return
        t, o = self.table, self.options
        nr = t.n_robots
        robots = (i < nr) & (j < nr)
        i, j = i[robots], j[robots]
        equal = t.priority[i] == t.priority[j]
        i, j = i[equal], j[equal]
        turner_is_i = t.id_rank[i] < t.id_rank[j]
        turner = np.where(turner_is_i, i, j)
        partner = np.where(turner_is_i, j, i)
        keep = blocked[turner] & (flags[partner] == 0) & ~done[partner]
        turner, partner = turner[keep], partner[keep]
        if len(partner) == 0:
            return
        me = np.unique(partner)
        if o.partner == "turn":
            turn = np.zeros(nr, bool)
            turn[me] = True
            flags[me] |= TURN
            self._turn_closed_loop(cmd, flags, turn, away, obs, done)
            return
        row = np.full(nr, -1)
        row[me] = np.arange(len(me))
        vel = self._velocities(obs, done)
        vel[:nr] = np.where(blocked[:, None], cmd.velocity, vel[:nr])
        levels = np.array([o.factor, o.factor ** 2, 0.0])
        dirs = np.column_stack((np.cos(cmd.heading[me]), np.sin(cmd.heading[me])))
        V = (cmd.speed[me][:, None, None] * levels[None, :, None]) * dirs[:, None, :]
        margin = self._margin(obs, vel, me, row[partner], turner, V)
        cmd.speed[me] *= levels[first_clear(margin)]
        flags[me] |= SLOW

    def _unsafe_release(self, a: np.ndarray, b: np.ndarray, obs: Observation, preferred: Command) -> np.ndarray:
        """Would the pair come within `clearance` if its robots went back to their preferred velocities?

        Only the pairs' own bodies are gathered (both ends at once): a robot's preferred velocity
        is taken from its heading and speed, element by element as `Command.velocity` gives it."""
        R = self.table.radius[a] + self.table.radius[b]
        v = self._preferred_or_sensed(np.concatenate((a, b)), obs, preferred)
        dv = v[len(a):] - v[:len(a)]
        return pair_closest_gap(obs.pos, a, b, dv, R, self.options.horizon) < self.options.release_clearance

    @staticmethod
    def _preferred_or_sensed(k: np.ndarray, obs: Observation, preferred: Command) -> np.ndarray:
        """(len(k), 2): robots' preferred velocities, other bodies' sensed ones."""
        robot = k < len(preferred.speed)
        everyone = bool(robot.all())
        r = k if everyone else np.where(robot, k, 0)
        speed, heading = preferred.speed[r], preferred.heading[r]
        v = np.empty((len(k), 2))
        v[:, 0] = speed * np.cos(heading)
        v[:, 1] = speed * np.sin(heading)
        if not everyone:
            v[~robot] = obs.vel[k[~robot]]
        return v

    def _slow(self, cmd: Command, flags: np.ndarray, i: np.ndarray, j: np.ndarray, obs: Observation,
              done: np.ndarray) -> None:
        """Slow each yielding robot by the mildest of factor, factor^2, stop that clears.

        Checked against the robots it yields to and the walls. A robot that also turns takes its
        speed from the turn's candidates instead, where the turned heading is checked.
        """
        slow = (flags & SLOW) != 0
        if not slow.any():
            return
        o = self.options
        levels = np.array([o.factor, o.factor ** 2, 0.0])
        plain = slow & ((flags & TURN) == 0)
        cmd.speed[slow & ~plain] *= o.factor        # the turn's candidates refine this
        if not plain.any():
            return
        me = np.flatnonzero(plain)
        row = np.full(self.table.n_robots, -1)
        row[me] = np.arange(len(me))
        who, other = self._yield_pairs(i, j, plain)
        dirs = np.column_stack((np.cos(cmd.heading[me]), np.sin(cmd.heading[me])))
        V = (cmd.speed[me][:, None, None] * levels[None, :, None]) * dirs[:, None, :]
        vel = self._velocities(obs, done)
        margin = self._margin(obs, vel, me, row[who], other, V)
        cmd.speed[me] *= levels[first_clear(margin)]

    def _yield_pairs(self, i: np.ndarray, j: np.ndarray, slow: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(robot, other) for each latched conflict in which a slowing robot gives way."""
        t = self.table
        pi, pj = t.priority[i], t.priority[j]
        me = np.concatenate((i[pi < pj], j[pj < pi]))
        other = np.concatenate((j[pi < pj], i[pj < pi]))
        keep = (me < t.n_robots) & slow[np.minimum(me, t.n_robots - 1)]
        return me[keep], other[keep]

    def _wall_side(self, obs: Observation, wi: np.ndarray, nr: int) -> np.ndarray:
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

    def _break_deadlocks(self, cmd: Command, flags: np.ndarray, obs: Observation, preferred: Command,
                         done: np.ndarray) -> None:
        """Stuck robots turn by deadlock_angle to turn_direction; never into a wall.

        Walls only are checked (the jam itself is what the break must get out of): the break's
        angle to its side, then half of it, then the same to the other side; else the one that
        keeps farthest from the walls.
        """
        nr, o = self.table.n_robots, self.options
        breaking = self.stuck.update_positions(obs.pos[:nr], preferred.speed, done)
        if not breaking.any():
            return
        me = np.flatnonzero(breaking)
        heading = preferred.heading[me] + self._break
        if len(self.walls):
            offs = np.array([self._break, self._break / 2, -self._break, -self._break / 2])
            H = preferred.heading[me][:, None] + offs[None, :]
            V = preferred.speed[me][:, None, None] * np.stack((np.cos(H), np.sin(H)), axis=-1)
            margin = wall_margin(self.walls, obs.pos[me], self.table.radius[me], V,
                                 o.wall_horizon, o.clearance)
            heading = H[np.arange(len(me)), first_clear(margin)]
        cmd.speed[me] = preferred.speed[me]
        cmd.heading[me] = heading
        flags[me] = (flags[me] & ~np.int8(SLOW | SPEED_UP)) | TURN
