"""`priority_orca`: ORCA whose responsibility for each pair is split by priority.

RVO2 gives each robot of a pair half of the avoidance. Here, for robot i against neighbour j:
- j has higher priority than i: i takes all of it (alpha = 1) against j's *new* velocity,
  which is known because higher-priority robots are solved first (see Safety);
- j is an obstacle (priority +inf) or a stopped robot: i takes all of it against j's known
  velocity (its own for an obstacle, zero for a stopped robot);
- equal priority: half (alpha = 1/2), plain ORCA on current velocities;
- i has higher priority: none (the pair imposes no constraint on i at all), so an emergency
  robot drives its preferred velocity while the others clear its path.
Parked robots (arrived on their goals) are the lowest priority of all (`parked: yield`, the
default): they stay in the programs, take all of every pair with a robot still on its way
(against its new velocity, solved first) and half of a pair with another parked robot, and
their preferred velocity leads back to the goal once they are pushed beyond its tolerance. So
a parked robot steps out of the way of a robot that needs its cell, as RVO2's agents at their
goals do, and comes back; the simulation does not brake them, since the policy declares
`commands_parked`. `parked: still` brakes them for good, and everyone else treats them as
obstacles. The arena's sides (`boundary: walls`) count as walls here, so a robot is never
pushed into the edge of the world.
Walls have infinite priority too: a locally flat half-plane per nearby wall. Neighbour sets
are symmetric (if j counts i, i counts j). All programs of a step, wave by wave with the
retries below, are one compiled call (orca_core.solve_waves), with no per-robot Python loop.

Safety (why no pair touches, given that robots do what they are told): every pair is covered
by one of three cases, (a) both robots satisfy reciprocal half-planes built from the same
current velocities, (b) one robot avoids the other's known new velocity outright, (c) both are
still. A yielding parked robot is the lower party of (b) against every robot on its way, and
a party of (a) with the other parked ones. A robot whose program has no room would break (a), so it does not take a least-violation
velocity: it first halves its time horizon (the pair uses the shorter of the two horizons on
both sides), down to the control step, and with no room even then it stops and becomes case
(c) for the other stopped robots and case (b) for everyone else, who are solved again. A
robot that stopped so against a higher-priority neighbour's new velocity, where that neighbour
stands already, turns that pair into case (a), both taking half on their current velocities
(unless it is parked, or the pair is a driven one held at its gap), and the whole solve is made
once more: otherwise the higher robot stops
for it, plans through it again the next step, and the two stand for good. What
robots are told is what happens once the servo has taken it: the physics integrates positions
before it applies the servo's impulse, so the first substep of each control step still runs at
the old velocity, and the programs are built from the positions at the end of that substep.
The argument assumes exact states. With noisy sensing (`sensing:` position_noise) the combined
radius grows by `noise_margin` standard deviations of the sensed relative position.

Liveness (why robots get through, not only apart): ORCA alone jams in symmetric scenes (a
circle swap packs into a still ring) and slides into pockets in front of bodies that stand.
The remedies change only preferred velocities (and, for parked robots, who yields), so the
safety argument above is untouched:
- keep-right: a body on a head-on course ahead turns the preferred velocity to
  `turn_direction`, more the nearer it is, never into a wall (`_keep_right`);
- a robot that is deadlocked by the one rule of sim/liveness.py plans a grid path round the
  still obstacles, walls (and braked parked robots) and follows it (detour.py), but only when
  the path is longer than on an empty grid: when it is not, nothing that stands is in the
  way and the robot is jammed among moving ones, which the path would lead it straight back
  into. Otherwise it turns its preferred velocity by `deadlock_angle`, plus a seeded draw
  within +-`deadlock_jitter` (robots that jam in lockstep, as in an exactly symmetric swap,
  would otherwise break in lockstep), for a while. A robot held back only by moving robots of
  higher priority takes no break: they pass, and it then goes on;
- robots step aside for a while: parked ones off the way of a robot deadlocked near its goal
  (`_make_way`), and moving omni ones off the way ahead of a robot that stopped for lack of
  room (`_clear_way`), which counts as still for everyone and may have nowhere else to go.

Drives (docs/kinematics.md, docs/avoidance.md "Drives"): with `drive: track`, the default, a
driven robot plans only velocities its drive tracks within `drive_margin` = eps (NH-ORCA,
Alonso-Mora et al. 2010: headings it turns onto with at most eps/2 of drift, speeds it changes
to with at most eps/2 of lag; `Kinematics.trackable`), as half-planes of its own program that
no retry relaxes, and every pair's combined radius grows by the eps of each driven robot in
it (but a standing unicycle's: it holds still). A driven robot cannot stop at once, so two
things change in the argument above: its horizon is never halved below twice the time it needs
to brake to a stop (so a pair that runs out of room still has that long before contact), and a
robot that stops is counted by everyone else at what it really does, braking as hard as its
drive can, not at zero (case (b) with that known velocity). Three more hold with drives: a
driven robot that takes none of a pair keeps out of its braking distance of where the other
would stop (`brake_guard`, drive_guard.py); the robots of a pair held at the gap it has, and a
unicycle held at its gap from a wall, plan within the exact next-step reach, since a held robot
has no room for a tracking error; and a driven robot's preferred speed is no faster than it can
turn onto its goal. A driven robot told to stand turns to where it has room (it must turn before
it moves), parked or not, and a unicycle's speed is the told velocity's share along the heading
it will have after the step's turn. Against the bodies that never yield: a driven robot keeps
its braking path clear of the carts (`drive_guard.cart_guard`), and one that stops takes the
velocity nearest its braking that keeps clear of them (`_escape`); a driven robot heading toward
a wall keeps its eps from it. `drive: reach` plans within the next step's reach instead
(measured worse: it runs out of room far more often), `drive: ignore` as if robots were omni.

`split: equal` gives plain ORCA on the same solver, which is how the tests compare the two.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property
from typing import Literal, Optional

import numpy as np
from pydantic import Field

from ..scenario.schema import Scenario
from ..sim.kinematics import Kinematics, Reach, brake_decel, drives_of, wrap
from ..sim.liveness import MOVING_SPEED
from ..sim.state import BodyTable, Observation
from ..sim.steering import Steering
from ..sim.tracking import TrackingOptions, VelocitySource
from ..sim.types import Command, Context, Forecast
from ..sim.walls import Walls
from ..sim.world import substeps_for
from . import orca_core
from .base import Options, Policy
from .bottleneck import Directive, PassageMap, PassageQueue
from .deadlock import StuckDetector, rotate
from .detour import DetourPlanner
from .drive_guard import HOLD_SLACK, brake_guard, cart_guard
from .flags import deviation_flags

# m: the nearest a pair with a driven robot is held apart at (rather than pushed out beyond it
# within one step); below it the usual push-out applies (see _solve)
HOLD_GAP = 0.02
# m the detour's grid keeps from still bodies and walls beyond safety_margin: a path that
# grazes its margin would put the robot straight back into ORCA's push-out
DETOUR_MARGIN = 0.05
# |2 sin(heading error)| below which the goal counts as straight ahead (an arc of no bend)
STRAIGHT_AHEAD = 1e-9
# m: a wall's closest point this near a segment's end is that end (a corner)
CORNER_TOL = 1e-9
# m from its goal within which a deadlocked robot makes those on its goal yield (_goal_blockers)
GOAL_BLOCK_REACH = 2.0
# s a robot steps off a way it blocks (a parked one off a deadlocked robot's way to its goal,
# _make_way; one with room off a stopped robot's way, _clear_way), and the share of its nominal
# speed it steps at
ASIDE_TIME = 1.5
ASIDE_SPEED = 0.5
# m of a stopped robot's way ahead of it (along its preferred velocity) that the robots with
# room step off (_clear_way)
CLEAR_AHEAD = 1.0
# m: the span of distances to a passage's exit that rank the robots let into it
RANK_SPAN = 1e4
# a driven robot's horizon is never halved below this many times its braking time (_solve)
BRAKE_HORIZON = 2.0
# rad within which a standing driven robot has made the turn it began (_standing_face), and
# s it holds on to a turn at most
TURN_DONE = np.radians(10.0)
TURN_HOLD = 2.0
# m: a driven robot's default tracking error eps (option drive_margin): a unicycle's, a diff
# drive's, a car's. The smallest the drive flies its trackable set within (tests/test_drives.py)
UNICYCLE_EPS = 0.05
DIFF_EPS = 0.06
CAR_EPS = 0.1
# m: the eps every drive grows to at speed, and the speed (m/s) at which it has (PriorityORCA._step_eps)
FAST_EPS = 0.1
EPS_SPEED = 1.0
# m/s: how far the programs' room (without the drive's rows) must lie from a diff drive's
# preferred velocity, behind it, for it to back up (PriorityORCA._backward)
BACK_PRESS = 0.2
# the stream of the deadlock breaks' jitter draws (numpy SeedSequence [seed, stream]): apart
# from the simulation's noise draws (seeded by the seed alone) and the generators' (STREAM)
BREAK_STREAM = 11


class PriorityORCAOptions(Options):
    time_horizon: float = Field(3.0, gt=0, description="s: how far ahead robot pairs are kept apart")
    time_horizon_obst: float = Field(1.0, gt=0, description="s: the same for walls")
    neighbor_dist: float = Field(6.0, gt=0, description="m: neighbours farther than this are ignored")
    max_neighbors: int = Field(10, ge=1, le=64, description="nearest neighbours considered per robot")
    safety_margin: float = Field(0.05, ge=0, description="m added to every combined radius: it "
                                 "absorbs the velocity servo's lag and the control period")
    noise_margin: float = Field(3.0, ge=0, description="standard deviations of the sensed relative "
                                "position (sqrt 2 x position_noise) added to safety_margin when the "
                                "sensing is noisy: the programs trust the observation")
    split: Literal["priority", "equal"] = Field("priority", description="how a pair's avoidance is shared")
    max_speed: Literal["top", "nominal"] = Field("top", description="speed disc: max_speed or nominal")
    deadlock_window: float = Field(2.0, gt=0, description="s without progress before a robot counts as stuck")
    deadlock_angle: float = Field(60.0, ge=0, le=120, description="deg the stuck robot turns its preferred velocity")
    deadlock_jitter: float = Field(30.0, ge=0, le=180, description="deg: each deadlock break turns by "
                                   "`deadlock_angle` plus a seeded uniform draw within +-this")
    turn_direction: Literal["right", "left"] = Field("right", description="side of the deadlock break "
                                                     "and of the keep-right rule")
    parked: Literal["yield", "still"] = Field(
        "yield", description="arrived robots: `yield` keeps them in the programs as the lowest "
        "priority (they step aside for any moving robot and return to their goal), `still` parks "
        "them for good (braked; everyone else goes round them)")
    detour: bool = Field(True, description="a deadlocked robot plans a path round still obstacles, "
                         "walls and braked parked robots (policies/detour.py) and follows it")
    detour_cell: float = Field(0.2, gt=0, description="m: cell of the detour's occupancy grid")
    keep_right: float = Field(60.0, ge=0, le=90, description="deg: most a robot turns its preferred "
                              "velocity to `turn_direction` for an oncoming robot ahead (0: off)")
    head_on: float = Field(45.0, ge=0, le=90, description="deg from opposite within which a body "
                           "ahead counts as oncoming for the keep-right rule")
    keep_right_dist: float = Field(3.0, gt=0, description="m: free gap ahead below which the keep-right "
                                   "turn starts (it grows linearly to `keep_right` at contact)")
    velocity: Literal["measured", "estimated", "tracked"] = Field(
        "measured", description="what it acts on: the sensed states, finite differences, or the "
                                "Kalman filter's (as the predictors' velocity option)")
    drive: Literal["track", "reach", "ignore"] = Field(
        "track", description="robots with a drive (docs/kinematics.md): `track` plans only velocities "
        "the drive tracks within drive_margin (NH-ORCA), `reach` only those it takes in the next "
        "step; both count a stopped robot as braking within its limits; `ignore` plans as if "
        "every robot were omni (the drive then clips the plan)")
    drive_margin: Optional[float] = Field(None, ge=0, description="m: the tracking error a driven robot may "
                                          "have against its planned velocity (NH-ORCA's epsilon); it bounds "
                                          "the velocities planned (`track`) and grows the robot's radius. "
                                          "Default per drive and speed: 0.05 for a unicycle and 0.06 for a diff drive standing, up "
                                          "to 0.1 at 1 m/s; 0.1 for a car")
    bottlenecks: bool = Field(True, description="take turns at passages found from the walls "
                              "(policies/bottleneck.py): robots queue on their side of a door, a "
                              "single-file corridor or a dead end until it is their turn")
    bottleneck_width: float = Field(4.5, gt=1.0, le=20.0, description="diameters of the largest robot: "
                                    "a passage narrower than this between walls is taken in turns")
    queue_request: float = Field(3.0, gt=0, description="m from a passage within which a robot on a route "
                                 "through it joins its queue")
    queue_distance: float = Field(2.0, ge=0, description="m short of a passage at which a robot not yet "
                                  "let in waits")
    queue_batch: int = Field(8, ge=1, le=1000, description="robots one direction lets in while the "
                             "other waits with equal priority, before it must give way")
    queue_capacity: int = Field(6, ge=1, le=100_000, description="most robots a passage lets in from "
                                "outside at once (metering at the entrance, as on a ramp: a crowd "
                                "let in all together clogs an exit); the rest wait in the queue's order")
    queue_capacity_driven: int = Field(3, ge=1, le=100_000, description="the same for a robot with a "
                                       "drive: it is let in from outside only while fewer are in (a "
                                       "driven robot turns before it moves, and six let into a "
                                       "2-diameter exit at once arched in its mouth)")
    queue_lead: float = Field(0.5, ge=0, description="m: among robots let into a passage the one "
                              "nearer its exit goes first; each priority level counts as this much nearer")
    queue_release: float = Field(2.0, gt=0, description="diameters beyond a passage, in its exit region, at "
                                 "which a robot let in gives up its right of way (at the latest 3 s "
                                 "after it came out)")
    wall_ends: Literal["cone", "flat"] = Field(
        "cone", description="a wall's end or convex corner as the point it is (ORCA's cone of a still "
        "point, as RVO2's obstacles) or as a flat wall through it (slows robots passing a door's jamb)")
    brake_guard: bool = Field(True, description="a driven robot that takes none of a pair keeps out of "
                              "its braking distance of where the other would stop (drive_guard.py)")
    tracking: TrackingOptions = Field(default_factory=lambda: TrackingOptions.model_validate({}), description="the filter of velocity: tracked")


@dataclass(frozen=True)
class ReachSet:
    """A drive's next-step velocities (sim/kinematics.Reach) as a convex program: rows of
    half-planes n . v >= b of robot `owner` (the wedge of headings, and the chord under the
    slowest reachable speed), a speed cap, and the velocity of the hardest braking."""

    driven: np.ndarray
    owner: np.ndarray
    n: np.ndarray
    b: np.ndarray
    speed_hi: np.ndarray
    halt: np.ndarray
    stop_time: np.ndarray
    heading: np.ndarray              # rad: each robot's heading now
    back: np.ndarray                 # robots that plan backward this step (they back up)
    # the next step's reach (Kinematics.reach) as the same program, where these rows are the
    # trackable set: what a robot in a held pair plans within (PriorityORCA._solve)
    step: ReachSet | None = None

    def rows(self, tight: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(owner, n, b, speed cap): these rows, but the next step's reach for `tight` robots.

        A pair already nearer than its eps-grown radius is held at the gap it has, which
        leaves no room for a tracking error: a unicycle standing at 0.05 m from another, told
        to move 55 deg off its heading, speeds up along its heading first, and the held pair
        touched (random_1per4m2, robots started at rest). Velocities within the next step's
        reach are what the robot really flies, so a held pair then keeps its gap."""
        if self.step is None or not tight.any():
            return self.owner, self.n, self.b, self.speed_hi
        keep = ~tight[self.owner]
        take = tight[self.step.owner]
        return (np.concatenate((self.owner[keep], self.step.owner[take])),
                np.concatenate((self.n[keep], self.step.n[take])).reshape(-1, 2),
                np.concatenate((self.b[keep], self.step.b[take])),
                np.where(tight, np.minimum(self.speed_hi, self.step.speed_hi), self.speed_hi))


# where the parabola of trackable velocities (Kinematics.trackable) is cut by tangents: at
# y = +-k c for these k, which keeps the cut within c / 2 of the curve where it matters (slow)
# and follows it out to about 16 c to the side (past 1 m/s for the drives of the matrix)
_TANGENTS = np.array([0.5, 1.0, 2.0, 4.0, 8.0, 16.0])


def reach_set(r: Reach, vpref: np.ndarray, brake: np.ndarray | None = None,
              backward: np.ndarray | None = None) -> ReachSet:
    """The velocities each driven robot may plan, as a convex program.

    Velocities lie along a heading in [h + turn_lo, h + turn_hi] at a speed in [s_lo, s_hi]
    (negative speeds: a robot backing up, along h + pi). Forward and backward together are not
    convex, so each robot plans one way: backward where it is backing up already, or where it
    may and `backward` asks it to (default: the preferred velocity points behind it). The arc
    of headings is the wedge between its two edge rays (when narrower than
    pi); where the Reach has a finite `drift` c, the parabola y^2 <= 2 c x + c^2 of the
    robot's frame instead, as the tangents at y = +-k c (a polygon round it: it admits a little
    more, which the eps-grown radius covers). The slowest speed is the chord under it, the
    fastest the speed cap.
    """
    n = len(r.heading)
    ahead = np.column_stack((np.cos(r.heading), np.sin(r.heading)))
    wish = (vpref * ahead).sum(1) < 0 if backward is None else backward
    back = (r.speed_lo < 0) & ((r.speed_hi <= 0) | wish)
    h = np.where(back, r.heading + np.pi, r.heading)
    s_lo = np.where(back, np.maximum(-r.speed_hi, 0.0), np.maximum(r.speed_lo, 0.0))
    s_hi = np.where(back, -r.speed_lo, r.speed_hi)
    drift = np.full(n, np.inf) if r.drift is None else r.drift
    par = r.limited & np.isfinite(drift) & (drift > 0)
    a1, a2 = h + r.turn_lo, h + r.turn_hi
    span = r.turn_hi - r.turn_lo
    wedge = r.limited & ~par & np.isfinite(span) & (span < np.pi)
    k1 = np.flatnonzero(wedge)
    rows_o = [k1, k1]
    rows_n = [np.column_stack((-np.sin(a1[k1]), np.cos(a1[k1]))), np.column_stack((np.sin(a2[k1]), -np.cos(a2[k1])))]
    rows_b = [np.zeros(len(k1)), np.zeros(len(k1))]
    k3 = np.flatnonzero(wedge & (s_lo > 0))
    # only wedge rows: an unlimited turn is +-inf, whose mid-angle is undefined
    mid, half = (a1[k3] + a2[k3]) / 2, span[k3] / 2
    rows_o.append(k3)
    rows_n.append(np.column_stack((np.cos(mid), np.sin(mid))))
    rows_b.append(s_lo[k3] * np.cos(half))
    kp = np.flatnonzero(par)
    if len(kp):
        c = drift[kp]
        fx, fy = np.cos(h[kp]), np.sin(h[kp])                 # the robot's frame: ahead, left
        lx, ly = -fy, fx
        for k in np.concatenate((_TANGENTS, -_TANGENTS)):
            # tangent at y0 = k c: x - k y >= -(k^2 + 1) c / 2, normalised
            norm = np.sqrt(1.0 + k * k)
            nx, ny = (fx - k * lx) / norm, (fy - k * ly) / norm
            rows_o.append(kp)
            rows_n.append(np.column_stack((nx, ny)))
            rows_b.append(-(k * k + 1.0) * c / 2.0 / norm)
        slow = kp[s_lo[kp] > c]
        rows_o.append(slow)
        rows_n.append(np.column_stack((np.cos(h[slow]), np.sin(h[slow]))))
        rows_b.append(s_lo[slow] - drift[slow])
        if r.turn_speed is not None:
            # above turn_speed s0 the set narrows from the parabola's width there, y0, to straight
            # ahead at the fastest speed s1: |y| (s1 - s0) + y0 x <= y0 s1 (Reach.turn_speed)
            k = kp[r.turn_speed[kp] < s_hi[kp]]
            s0, s1, ck = np.maximum(r.turn_speed[k], 0.0), s_hi[k], drift[k]
            y0 = np.sqrt(2.0 * ck * s0 + ck * ck)
            fx, fy = np.cos(h[k]), np.sin(h[k])
            for side in (1.0, -1.0):
                nx, ny = y0 * fx - side * (s1 - s0) * fy, y0 * fy + side * (s1 - s0) * fx
                norm = np.hypot(nx, ny)
                rows_o.append(k)
                rows_n.append(np.column_stack((-nx / norm, -ny / norm)))
                rows_b.append(-y0 * s1 / norm)
    owner = np.concatenate(rows_o)
    nv = np.concatenate(rows_n).reshape(-1, 2)
    b = np.concatenate(rows_b)
    stop = np.clip(0.0, r.speed_lo, r.speed_hi)          # the reachable speed nearest zero
    halt = np.where(r.limited[:, None], stop[:, None] * ahead, 0.0)
    cap = np.where(r.limited, np.maximum(s_hi, 0.0), np.inf)
    speed = np.maximum(np.abs(r.speed_lo), np.abs(r.speed_hi))      # the fastest it may be going
    stop_time = np.zeros(n) if brake is None else np.where(np.isfinite(brake), speed / brake, 0.0)
    return ReachSet(r.limited.copy(), owner.astype(np.int64), nv, b, cap, halt.reshape(n, 2), stop_time,
                    r.heading.copy(), back & r.limited)


def _sorted_rows(rows: tuple[np.ndarray, np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(owner, n, b) half-plane rows in owner order (stable), as the solver groups them."""
    order = np.argsort(rows[0], kind="stable")
    return rows[0][order], rows[1][order], rows[2][order]


def _turning_unicycles(drive: Kinematics) -> np.ndarray:
    """Unicycles with a finite turn rate: they fly their speed along the heading they have
    turned to by the end of the step (PriorityORCA._drive_speed)."""
    return (drive.model == 1) & np.isfinite(drive.w_max)


def responsibility(pi: np.ndarray, pj: np.ndarray, j_free: np.ndarray, split: str) -> np.ndarray:
    """Share of the pair's avoidance that robot i takes; j_free marks neighbours that never yield."""
    if split == "equal":
        share = np.full(len(pi), 0.5)
    else:
        share = np.where(pi > pj, 0.0, np.where(pi < pj, 1.0, 0.5))
    return np.where(j_free, 1.0, share)


# what Walls.nearest answers: body, segment, gap, outward normal and closest point per pair
WallsNear = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]


@dataclass(frozen=True)
class Step:
    """One control step as PriorityORCA's stages see it: built once at the start of `adjust`
    and read by every stage, which pass new preferred velocities on as values. What persists
    across steps (the deadlock detector and planner, the breaks' angles, the last headings and
    flags) lives on the policy."""

    obs: Observation        # what the policy acts on (after the velocity source)
    dt: float               # s: the control step
    done: np.ndarray        # (n_robots,) arrived robots
    yielding: np.ndarray    # arrived robots that stay in the programs, lowest priority of all
    frozen: np.ndarray      # arrived robots that are braked (parked: still)
    margin: float           # m added to every combined radius: safety_margin + the noise margin
    i: np.ndarray           # the step's neighbour pairs (i, j), symmetric (_neighbours)
    j: np.ndarray
    walls: Walls
    radius: np.ndarray      # m: every body's radius
    turn_reach: float       # m from its surface within which a wall can stop a robot's turn

    @cached_property
    def speed(self) -> np.ndarray:
        """m/s: every body's sensed speed, which the stages compare with MOVING_SPEED."""
        return np.hypot(self.obs.vel[:, 0], self.obs.vel[:, 1])

    @cached_property
    def walls_near(self) -> WallsNear:
        """The walls near each robot: asked once a step however many turns ask (_wall_safe_turn)."""
        return self.walls.nearest(self.obs.pos, self.radius, self.turn_reach, len(self.done))


class PriorityORCA(Policy, name="priority_orca"):
    Options = PriorityORCAOptions

    def __init__(self, options: PriorityORCAOptions, table: BodyTable, scenario: Scenario) -> None:
        self.options = options
        self.velocity = VelocitySource(options.velocity, options.tracking)
        self.table = table
        self.walls = Walls.from_scenario(scenario, bounds=True)    # the arena edge stops bodies too
        self.stuck = StuckDetector(table.n_robots, scenario.world.dt, table.nominal_speed[: table.n_robots],
                                   window=options.deadlock_window, forget=True)
        self._sign = -1.0 if options.turn_direction == "right" else 1.0
        self._break = self._sign * np.radians(options.deadlock_angle)
        self._rng = np.random.default_rng([scenario.seed, BREAK_STREAM])
        goals = Steering(scenario, scenario.world.dt)
        self.has_goal, self.goal, self.tolerance = goals.has_goal, goals.goal, goals.tolerance
        # arrived robots stay in the programs, as the lowest priority (see "Parked robots")
        self.commands_parked = options.parked == "yield"
        self.planner = DetourPlanner(scenario.world.bounds, self.walls, options.detour_cell,
                                     options.safety_margin + DETOUR_MARGIN, options.deadlock_window, scenario.world.dt)
        # The physics integrates positions before it applies the servo's impulse, so the first
        # substep of every control step still runs at the old velocity: plan from there.
        self.lag = scenario.world.dt / substeps_for(scenario)
        self._brake = brake_decel(scenario)
        # state carried from step to step: each robot's break angle (drawn when its break
        # starts), the headings and flags of the last commands (a standing robot keeps its
        # heading; the flags have hysteresis)
        self._angle = np.full(table.n_robots, abs(self._break))
        self._last_heading = np.radians([r.heading for r in scenario.robots]).astype(float)
        self._flags = np.zeros(table.n_robots, np.int8)
        # the last step's outcome, for callers that inspect it: who was stopped, each robot's horizon
        self.stopped = np.zeros(table.n_robots, bool)
        self.tau = np.full(table.n_robots, options.time_horizon)
        # with drives: the velocities the programs give without the drive's rows (_room), and
        # the turn a standing driven robot is making (its heading, seconds left of it)
        self.room: np.ndarray | None = None
        self._face = np.full(table.n_robots, np.nan)
        self._face_left = np.zeros(table.n_robots)
        # robots with a drive: they turn before they can step aside or keep right (_keeps_way,
        # the queue's keep right)
        drives = drives_of(scenario)[: table.n_robots]
        self._driven = np.array([d.model != "omni" for d in drives], bool)
        # unicycles: a standing one's eps is left out of its pairs' radius (_solve), one held at
        # its gap from a wall plans within its next step's reach (_wall_constraints)
        self._unicycle = np.array([d.model == "unicycle" for d in drives], bool)
        self._diff = np.array([d.model == "diff_drive" for d in drives], bool)
        # eps per robot (option drive_margin, else per drive): the least each drive flies its
        # trackable set within (docs/avoidance.md, "Drives")
        self._eps_lo = np.where(self._unicycle, UNICYCLE_EPS, np.where(self._diff, DIFF_EPS, CAR_EPS)) \
            if options.drive_margin is None else np.full(table.n_robots, float(options.drive_margin))
        self._eps_hi = np.maximum(self._eps_lo, FAST_EPS) if options.drive_margin is None else self._eps_lo
        self._eps = self._eps_lo.copy()                 # this step's (_step_eps)
        self.queue = self._passages(options, scenario)
        # robots stepping off a way they block (_make_way, _clear_way): which way, and for how
        # many seconds more; and the preferred velocities the last step planned (a stopped
        # robot's way ahead)
        self._aside = np.zeros((table.n_robots, 2))
        self._aside_left = np.zeros(table.n_robots)
        self._planned = np.zeros((table.n_robots, 2))
        self._held_off = np.zeros(table.n_robots)      # s a parked robot has not got nearer its goal
        self._for_arrival = np.zeros(table.n_robots, bool)  # stepping off a deadlocked arrival's way

    def _passages(self, options: PriorityORCAOptions, scenario: Scenario) -> PassageQueue | None:
        """The queue of the arena's passages (option `bottlenecks`), or None where it has none."""
        nr = self.table.n_robots
        # obstacles that never move bound passages as walls do (a gap between two pillars)
        still = np.array([[*o.position, o.radius] for o in scenario.obstacles if o.speed == 0 and o.turn_rate == 0],
                         float).reshape(-1, 3)
        if not options.bottlenecks or not (self.walls.n_segments or len(still)) or nr == 0:
            return None
        radius = float(self.table.radius[:nr].max())
        pmap = PassageMap(scenario.world.bounds, self.walls, radius + options.safety_margin,
                          options.bottleneck_width * 2 * radius,
                          np.vstack([self.goal[self.has_goal], [r.position for r in scenario.robots]]), still)
        if not pmap.passages:
            return None
        return PassageQueue(pmap, nr, scenario.world.dt, options.queue_request, options.queue_distance,
                            options.queue_batch, options.queue_capacity, lookahead=1.0,
                            release=options.queue_release * 2 * radius, keep_right=~self._driven,
                            convoy=self._driven,
                            capacity_of=np.where(self._driven, options.queue_capacity_driven, options.queue_capacity))

    def adjust(self, obs: Observation, preferred: Command, forecast: Forecast,
               ctx: Context) -> tuple[Command, np.ndarray]:
        step = self._begin(self.velocity(obs), ctx)
        self._eps = self._step_eps(step)
        queue = self._queue(step, preferred)
        breaking = self._deadlocked(step, preferred, None if queue is None else queue.waiting)
        vpref = preferred.velocity
        self._aside_left = np.maximum(self._aside_left - step.dt, 0.0)
        if step.yielding.any():
            vpref = self._make_way(step, self._home(step, vpref))
        if queue is not None:
            # robots on a route through a passage follow it; their turn is the queue's business
            vpref = np.where(queue.managed[:, None], queue.velocity, vpref)
            breaking = breaking & ~queue.managed
        if self.options.detour:
            vpref, breaking = self._detours(step, vpref, preferred.speed, breaking,
                                            None if queue is None else queue.managed)
        if self.options.keep_right > 0:
            turn = self._keep_right(step, vpref)
            if queue is not None:
                # a passage's flows never meet head on (the queue's rule), and its field is the
                # way through: turning off it steers a robot into the jambs
                turn = np.where(queue.right_of_way, 0.0, turn)
            vpref = self._wall_safe_turn(step, vpref, turn)
        # the break is for jams among peers (reciprocal avoidance that holds both still, or a
        # body that will not make way): a robot held back only by moving higher-priority ones
        # has only to wait until they have passed
        breaking = breaking & self._held_by_peers(step)
        vpref = self._break_turn(step, vpref, breaking)
        vpref = self._clear_way(step, vpref, self._keeps_way(queue), queue)
        self._planned = vpref.copy()
        vmax = self._speed_caps(preferred)
        # a robot the queue steers, or one stepping aside, is not on its way to its goal
        elsewhere = self._aside_left > 0.0
        if queue is not None:
            elsewhere = elsewhere | queue.managed
        vpref = self._arc_speed(step, ctx, vpref, elsewhere)
        reach = self._drive_limits(ctx, vpref)
        if reach is not None:
            vmax = np.where(reach.driven, np.minimum(vmax, reach.speed_hi), vmax)
        velocity, self.stopped, self.tau = self._solve(step, vpref, vmax, reach, queue)
        face, turn = self._standing_face(step, ctx, reach, velocity, vpref, preferred)
        return self._command(step, velocity, preferred, face, turn, None if reach is None else ctx.drive,
                             None if reach is None else reach.back)

    def _step_eps(self, step: Step) -> np.ndarray:
        """Each driven robot's eps this step: its drive's least (the default `drive_margin`)
        standing, growing with its speed to 0.1 m at EPS_SPEED. The trackable set of a small
        eps is a narrow parabola, so a fast robot on it can swerve only a little and must brake
        instead: at 0.05 m, two unicycles meeting head on at 1.9 and 0.9 m/s braked into each
        other (swap36_mixed_bodies dev seed 2; 7 contacts in its five dev runs, 1 at 0.1 m).
        Standing and slow, in a crowd at a door, the small eps is what leaves room between
        the robots. Every eps is flown within (tests/test_drives.py), so which one a step
        takes changes nothing in the argument."""
        share = np.clip(step.speed[: self.table.n_robots] / EPS_SPEED, 0.0, 1.0)
        return self._eps_lo + (self._eps_hi - self._eps_lo) * share

    def _queue(self, step: Step, preferred: Command) -> Directive | None:
        """This step's turns at the passages (policies/bottleneck.py), or None without any."""
        if self.queue is None:
            return None
        t = self.table
        return self.queue.update(step.obs.pos, preferred.velocity, self.goal, self.has_goal, step.done,
                                 t.priority, t.nominal_speed)

    def _begin(self, obs: Observation, ctx: Context) -> Step:
        """The step's context: who is arrived and how, the margins, the neighbour pairs."""
        nr, o = self.table.n_robots, self.options
        # `frozen`: arrived robots that are braked (parked: still); `yielding`: arrived robots
        # that stay in the programs below everyone else and head back to their goal
        yielding = ctx.done if self.commands_parked else np.zeros(nr, bool)
        frozen = ctx.done & ~yielding
        i, j = self._neighbours(obs, frozen)
        return Step(obs=obs, dt=ctx.dt, done=ctx.done, yielding=yielding, frozen=frozen,
                    margin=o.safety_margin + o.noise_margin * np.sqrt(2.0) * (obs.position_noise or 0.0),
                    i=i, j=j, walls=self.walls, radius=self.table.radius,
                    turn_reach=float(self.table.top_speed[:nr].max()) * o.time_horizon + o.safety_margin)

    def _deadlocked(self, step: Step, preferred: Command, waiting: np.ndarray | None = None) -> np.ndarray:
        """Robots whose deadlock break is active: deadlock = no progress toward the goal
        (sim/liveness.py); goal-less robots cruise, judged by how far they have come. Robots that
        wait in a passage's queue are held, not stuck."""
        nr = self.table.n_robots
        done = step.done if waiting is None else step.done | waiting
        if self.has_goal.any():
            dist = np.hypot(*(self.goal - step.obs.pos[:nr]).T)
            return self.stuck.update_distances(dist, np.where(self.has_goal, preferred.speed, 0.0), done)
        return self.stuck.update_positions(step.obs.pos[:nr], preferred.speed, done)

    def _speed_caps(self, preferred: Command) -> np.ndarray:
        """m/s: each robot's speed disc, never below its preferred speed."""
        nr, o = self.table.n_robots, self.options
        vmax = (self.table.top_speed if o.max_speed == "top" else self.table.nominal_speed)[:nr].copy()
        return np.maximum(vmax, preferred.speed)

    def _break_turn(self, step: Step, vpref: np.ndarray, breaking: np.ndarray) -> np.ndarray:
        """Preferred velocities with every breaking robot turned by its break angle (drawn when
        its break starts), to `turn_direction` where no wall is in the way, else the other side."""
        o = self.options
        if o.deadlock_jitter > 0:
            start = np.flatnonzero(self.stuck.started)
            if len(start):
                draw = self._rng.uniform(-1.0, 1.0, len(start)) * np.radians(o.deadlock_jitter)
                self._angle[start] = np.clip(abs(self._break) + draw, 0.0, np.pi)
        if not breaking.any():
            return vpref
        angle = np.where(breaking, self._angle, 0.0)
        turned = self._wall_safe_turn(step, vpref, angle)
        blocked = breaking & np.all(turned == vpref, axis=1)
        if blocked.any():
            other = self._wall_safe_turn(step, vpref, np.where(blocked, self._angle, 0.0), -1.0)
            turned[blocked] = other[blocked]
        return turned

    def _arc_speed(self, step: Step, ctx: Context, vpref: np.ndarray, elsewhere: np.ndarray) -> np.ndarray:
        """Preferred velocities of driven robots no faster than they can turn onto their goal:
        the circle tangent to the heading through the goal has radius d / (2 |sin e|) (d the
        distance, e the bearing off the heading), and a drive that turns no faster than its
        limit follows it only below `Kinematics.arc_speed`. Faster, a unicycle orbits a goal
        inside its turning circle for the rest of the run (seen: crossing2, 0.5 m from its goal
        at 1 m/s, 90 deg/s). Robots headed `elsewhere` (a passage's queue, a step aside) keep
        their speed: capped by the turn onto a goal it stands on, a parked unicycle told to leave
        a dead end for one whose goal lies behind it stood still for good (dead_end, every dev
        seed)."""
        drive = getattr(ctx, "drive", None)
        if self.options.drive == "ignore" or drive is None or not drive.active:
            return vpref
        nr = self.table.n_robots
        to_goal = self.goal - step.obs.pos[:nr]
        dist = np.hypot(to_goal[:, 0], to_goal[:, 1])
        err = np.arctan2(to_goal[:, 1], to_goal[:, 0]) - drive.heading
        rho = dist / np.maximum(2.0 * np.abs(np.sin(err)), STRAIGHT_AHEAD)
        # parked robots too: one pushed off its goal heads back at up to nominal speed, and a
        # unicycle 0.3 m from its goal at 0.6 m/s orbits it (crossing2 dev seed 1: round and
        # round its goal at 0.26-0.33 m for the last 5 s)
        cap = np.where(self.has_goal & ~step.frozen & ~elsewhere, drive.arc_speed(rho), np.inf)
        speed = np.hypot(vpref[:, 0], vpref[:, 1])
        over = speed > cap                  # a speed above a cap is never zero: divide there only
        scale = np.divide(cap, speed, out=np.ones_like(speed), where=over)
        return vpref * scale[:, None]

    def _drive_limits(self, ctx: Context, vpref: np.ndarray) -> ReachSet | None:
        """This step's drive limits as a convex program (option `drive`), or None without drives."""
        o = self.options
        drive = getattr(ctx, "drive", None)
        if o.drive == "ignore" or drive is None or not drive.active:
            return None
        back = self._backward(drive, vpref)
        if o.drive == "reach":
            return reach_set(drive.reach(ctx.dt), vpref, self._brake, back)
        return dataclasses.replace(reach_set(drive.trackable(ctx.dt, self._eps), vpref, self._brake, back),
                                   step=reach_set(drive.reach(ctx.dt), vpref, self._brake, back))

    def _backward(self, drive: Kinematics, vpref: np.ndarray) -> np.ndarray:
        """Robots that plan backward this step, where their drive lets them (reach_set): a car
        whose preferred velocity points behind it; a diff drive only where the programs pressed
        it back last step (its room, _room, lay behind it, at least BACK_PRESS off what it
        preferred). A diff drive whose way is behind it turns round, which it does on the spot,
        and drives forward: backing all the way home is slow and looks wrong. But one pressed
        from ahead (a robot waiting at a door faces it, and those coming out press it back)
        must otherwise turn its back to the one pressing it before it can give way, and stood
        in its way meanwhile."""
        ahead = np.column_stack((np.cos(drive.heading), np.sin(drive.heading)))
        wish = (vpref * ahead).sum(1) < 0
        if self.room is None:
            return wish & ~self._diff
        room = self.room
        pressed = ((room * ahead).sum(1) < 0) & (np.hypot(room[:, 0], room[:, 1]) >= MOVING_SPEED) & (
            np.hypot(*(room - vpref).T) >= BACK_PRESS)
        return np.where(self._diff, pressed, wish)

    def _standing_face(self, step: Step, ctx: Context, reach: ReachSet | None, velocity: np.ndarray,
                       vpref: np.ndarray, preferred: Command) -> tuple[np.ndarray, np.ndarray]:
        """Where a robot told to stand (or all but) faces, and which robots turn to it: its
        goal, but a driven robot where it has room (`self.room`, the programs' answer without
        its drive's rows), else the way its preferred velocity now leads (the keep-right turn,
        the deadlock break, the detour, a parked robot's way home). A unicycle or a diff drive
        turns before it moves, and within its reach it can only move about the way it faces:
        facing its goal through the body that holds it, it never finds the room beside it (seen:
        two stopped unicycles face to face in a dense room for the rest of the run; a diff
        drive next to a parked robot on the way to its goal, turning to and fro for 15 s).
        Parked robots are no exception: one pushed off its goal with the goal behind it is told
        a velocity near the trackable set's vertex, behind it, and must turn round to go back."""
        if reach is None:
            return preferred.heading, np.zeros(self.table.n_robots, bool)
        slow = reach.driven & (np.hypot(velocity[:, 0], velocity[:, 1]) < MOVING_SPEED)
        room = self.room if self.room is not None else np.zeros_like(vpref)
        has_room = np.hypot(room[:, 0], room[:, 1]) >= MOVING_SPEED
        face = np.where(has_room, np.arctan2(room[:, 1], room[:, 0]), np.arctan2(vpref[:, 1], vpref[:, 0]))
        # one backing up keeps its back to where it goes
        face = np.where(reach.back, face + np.pi, face)
        turn = slow & (has_room | (np.hypot(vpref[:, 0], vpref[:, 1]) > 0))
        # a turn once begun is kept until the robot faces it (within TURN_DONE), for at most
        # TURN_HOLD: the room and the breaks move from step to step, and a diff drive that
        # chased every new direction spun on the spot for 20 s (crossing2, dd dev seed 4)
        heading = ctx.drive.heading
        keep = turn & (self._face_left > 0)
        face = np.where(keep, self._face, face)
        err = np.abs(wrap(face - heading))
        done = ~turn | (err < TURN_DONE)
        self._face_left = np.where(done, 0.0, np.where(keep, self._face_left - step.dt, TURN_HOLD))
        self._face = np.where(done, np.nan, face)
        return np.where(turn, face, preferred.heading), turn

    def _command(self, step: Step, velocity: np.ndarray, preferred: Command,
                 face: np.ndarray | None = None, turn: np.ndarray | None = None,
                 drive: Kinematics | None = None, back: np.ndarray | None = None) -> tuple[Command, np.ndarray]:
        """The commands and flags: a robot that stands keeps its heading; one still on its way
        faces its goal (or `face`); braked arrived robots stop. A driven robot that turns
        (`turn`, _standing_face) and is told no velocity ahead of it faces `face`, parked or
        not, and a unicycle's speed is the told velocity's share along the heading it will have
        after this step's turn (`_drive_speed`)."""
        face = preferred.heading if face is None else face
        cmd = Command.from_velocity(velocity, np.where(step.done, self._last_heading, face))
        if drive is not None and turn is not None:
            back = np.zeros(len(velocity), bool) if back is None else back
            ahead = np.column_stack((np.cos(drive.heading), np.sin(drive.heading)))
            behind = (velocity * ahead).sum(1) <= 0.0     # standing, or told a velocity behind it
            # a unicycle that turns faces where it turns to, whatever the direction of the
            # velocity it is told, which is all but zero (numerical noise: 1e-9 m/s along its
            # heading kept it facing the way it was, and the evacuations' crowds of unicycles
            # stood for good: evacuation_30 dev 18 of 150 out, 56 with this). A diff drive
            # measured no better with it (door_4d, single_file, evacuation_30 dev: 102 -> 89)
            over = turn & ((behind & step.done) | (_turning_unicycles(drive) & ~step.done)) & ~back
            cmd.heading[over] = face[over]
            cmd.speed = np.where(step.done | over, self._drive_speed(step, drive, velocity, cmd), cmd.speed)
            # one that plans backward is told so: its body faces away from the velocity, and the
            # speed is negative (sim/kinematics.py backs it up)
            rev = back & behind & (cmd.speed > 0.0) & ~step.frozen
            cmd.heading[rev] = wrap(cmd.heading[rev] + np.pi)
            cmd.speed[rev] = -cmd.speed[rev]
        cmd.speed[step.frozen] = 0.0
        cmd.heading[step.frozen] = preferred.heading[step.frozen]
        self._last_heading = cmd.heading.copy()
        self._flags = deviation_flags(cmd, preferred, self._flags, step.done)
        return cmd, self._flags

    @staticmethod
    def _drive_speed(step: Step, drive: Kinematics, velocity: np.ndarray, cmd: Command) -> np.ndarray:
        """m/s: each unicycle's speed, the share of its told velocity along the heading it will
        have after this step's turn (max_turn_rate dt toward the commanded heading), never
        negative: it cannot back up. That is the speed that flies nearest the told velocity. At
        the full told speed, a unicycle told a velocity it must turn to flies it along its
        present heading, and one told a velocity behind it (a parked robot pushed past its
        goal, whose way back is behind it) drives away from it, at every step, while it turns
        to and fro (unicycle crossing4 dev seed 0: 1.3 m off its goal at the end, creeping
        away at 0.05 m/s). Within the next step's reach the share is the whole speed. Other
        drives keep the told speed (a diff drive slows for its turn itself, sim/kinematics.py)."""
        uni = _turning_unicycles(drive)
        if not uni.any():
            return cmd.speed
        turn = np.clip(wrap(cmd.heading - drive.heading), -drive.w_max * step.dt, drive.w_max * step.dt)
        after = drive.heading + np.where(uni, turn, 0.0)
        share = velocity[:, 0] * np.cos(after) + velocity[:, 1] * np.sin(after)
        return np.where(uni, np.maximum(share, 0.0), cmd.speed)

    def _home(self, step: Step, vpref: np.ndarray) -> np.ndarray:
        """Preferred velocities with every yielding arrived robot headed back to its goal: still
        while it is within its goal tolerance (where it arrived), else back to half of it at
        nominal speed, at most the rest of the way in one step, and a driven one no faster than
        it brakes in on that way."""
        nr, y = self.table.n_robots, step.yielding
        out = vpref.copy()
        to_goal = self.goal - step.obs.pos[:nr]
        dist = np.hypot(to_goal[:, 0], to_goal[:, 1])
        away = y & self.has_goal & (dist > self.tolerance)
        left = np.maximum(dist - 0.5 * self.tolerance, 0.0)
        # a driven robot no faster than it can brake in on the way left (as steering slows one
        # on its way ahead of its goal): faster, it rolls past and comes back, round and round
        brake = np.where(np.isfinite(self._brake), np.sqrt(2.0 * np.where(np.isfinite(self._brake), self._brake, 0.0) * left),
                         np.inf)
        speed = np.minimum(np.minimum(self.table.nominal_speed[:nr], left / step.dt), brake)
        out[y] = 0.0
        out[away] = to_goal[away] / dist[away, None] * speed[away, None]
        return out

    def _make_way(self, step: Step, vpref: np.ndarray) -> np.ndarray:
        """Preferred velocities with every parked robot that stands in the way of a robot
        deadlocked near its goal (within GOAL_BLOCK_REACH m, its body within the combined radius
        of the straight way there) stepping off that way, for ASIDE_TIME, before it heads home
        again. Parked robots yield already, but only as far as the programs push them: a goal
        ringed by parked robots, each held by its parked neighbours, stays out of reach (the
        last arrivals in a small goal area: evacuation_80, the T-junction's lobby). The same for
        a parked robot pushed off its goal that has not closed on it at MOVING_SPEED for
        `deadlock_window` s, standing or creeping: parked pairs
        are reciprocal, and two parked neighbours at their margins, both at home, hold a third
        off its goal for good (evacuation_30 dev seed 4: 0.75 m off for the last 30 s)."""
        nr = self.table.n_robots
        pos = step.obs.pos[:nr]
        dist = np.hypot(*(self.goal - pos).T)
        stuck = np.flatnonzero(self.has_goal & ~step.done & self.stuck.stuck & (dist < GOAL_BLOCK_REACH))
        before = self._aside_left > 0.0
        for j in stuck:
            self._off_way(step, int(j), self.goal[j] - pos[j], step.yielding)
        self._for_arrival = np.where(self._aside_left > 0.0, self._for_arrival | ~before, False)
        # a parked robot pushed off its goal that has not closed on it at MOVING_SPEED for
        # `deadlock_window`: the parked robots on its way home step off it. Standing or
        # creeping: one creeping into a ring of parked neighbours pushes one of them off, that
        # one comes back and pushes it out again (held-out evacuation_30 seed 108, 1 m off for
        # the last 30 s). Of two such robots, the one further from its goal goes first: the
        # other does not step off its way for it (held-out evacuation_80 seed 104, two in a
        # corner, each on the other's way, stepped off it in turn for the last 50 s). The way is
        # one body wider than a straight way's: two parked robots either side of it, 0.1 m
        # beyond the margin from it, leave ORCA's half-planes (cut at the horizon) no velocity
        # home between them above 1 mm/s (dev evacuation_80 seed 0: 0.55 m off for the last 70 s)
        away = step.yielding & self.has_goal & (dist > self.tolerance)
        toward = np.einsum("ij,ij->i", step.obs.vel[:nr], self.goal - pos) / np.maximum(dist, 1e-9)
        self._held_off = np.where(away & (toward < MOVING_SPEED), self._held_off + step.dt, 0.0)
        for j in np.flatnonzero(self._held_off >= self.options.deadlock_window):
            self._off_way(step, int(j), self.goal[j] - pos[j], step.yielding & ~(away & (dist > dist[j])),
                          wider=self.table.radius[j])
            self._held_off[j] = 0.0
        # a parked robot stepping off the way of a robot deadlocked near its goal that had no
        # room last step: the parked robots in its way step off it in turn. Goals packed at their
        # margins left the two parked robots either side of a late arrival's way no room to part,
        # and it stood 0.9 m from its goal for the last 30 s (evacuation_30 seed 702). Only for
        # an arrival's way (not one parked robot's way home): for those too it churned a dense
        # goal area, and two robots of evacuation_80 seed 502 were not back on their goals at the end
        pressed = np.flatnonzero(step.yielding & self.stopped[:nr] & (self._aside_left > 0.0) & self._for_arrival)
        for j in pressed:
            self._off_way(step, int(j), self._aside[j] * CLEAR_AHEAD, step.yielding)
        return self._step_aside(step, vpref, step.yielding)

    def _keeps_way(self, queue: Directive | None) -> np.ndarray:
        """Robots that never step off a stopped robot's way (_clear_way): those the queue
        steers, and driven ones, which turn before they can step aside (with the rule for them
        too, the unicycles of the 14 families without passages lost 20 robots on the dev seeds,
        the ones in the bottlenecks gained 35). But a unicycle waiting in a queue does step off
        it: the crowd waiting at a door stands where those coming out must go, and with each
        drive's own eps (0.05 m standing) it has the room to. Bottleneck families, robots home
        at the end, 0 contacts: dev 948 -> 1092 of 1194, held out 887 -> 1045 of 1132, fresh
        seeds 1300-1304 897 -> 989 of 1094. Not for diff drives (dev 780 -> 748: evacuation_80
        281 -> 218 of 400)."""
        keeps = self._driven.copy()
        if queue is not None:
            keeps |= queue.managed
            keeps &= ~(queue.queued & self._unicycle)
        return keeps

    def _clear_way(self, step: Step, vpref: np.ndarray, keeps: np.ndarray,
                   queue: Directive | None = None) -> np.ndarray:
        """Preferred velocities with every robot that has room and stands in the way ahead of
        a stopped robot (its body within the combined radius of CLEAR_AHEAD m along the
        velocity that robot planned last step) stepping off that way, for ASIDE_TIME. A robot
        whose program had no room stops and counts as still for everyone; a robot in its way
        then goes round it or waits, and where it waits is often the one place the stopped
        robot could go (single_file held-out seed 102: a robot let into the corridor, boxed in
        a corner by robots parked round another's goal and by that robot coming back to it
        head on, both standing until the end). Parked robots are _make_way's, and the robots
        that `keeps` (_keeps_way) stay on their way.

        Robots let into a passage (`queue`) are kept out of that rule, but they step off the
        way of the robots that outrank them in the programs, stopped or not: a stopped one
        (one coming out of the passage, say), the one let in ranked first when it stands with
        a way to go. A parked robot stopped off its goal has every still robot on its way home
        step off it, let in or not (any scene with parked robots). Two let in
        side by side at an exit one file wide both aim at its middle; each holds the other, and
        the one ranked first counts the other as still (the arch at an evacuation's mouth:
        held-out evacuation_80 seed 108, 52 of 80 robots penned in for the last 80 s; with the
        first part alone, door_2d dev seed 0 kept 5 robots round a parked one pushed into the
        door's mouth)."""
        nr = self.table.n_robots
        can = ~step.done & ~keeps
        want = self._planned
        speed = np.hypot(want[:, 0], want[:, 1])
        prio = self.table.priority[:nr]
        roomy = can & ~self.stopped
        if queue is None:
            let_in, rank = np.zeros(nr, bool), prio
        else:
            let_in = queue.right_of_way & ~step.done & ~self._driven
            rank = self._queue_priorities(prio.astype(float), queue)
        for j in np.flatnonzero(self.stopped & ~step.done & (speed > MOVING_SPEED)):
            # never a robot of a higher priority: it would give up its turn to a lower one; of
            # those let in, the ones it outranks in the programs (coming out of a passage)
            self._off_way(step, int(j), want[j] / speed[j] * CLEAR_AHEAD,
                          (roomy & (prio <= prio[j])) | (let_in & (rank < rank[j])))
        still = step.speed[:nr] < MOVING_SPEED
        # the one let in ranked first, held still with a way to go: the robots let in on its
        # way step off it, stopped or not
        for j in np.flatnonzero(still & ~self.stopped & let_in & (speed > MOVING_SPEED)):
            self._off_way(step, int(j), want[j] / speed[j] * CLEAR_AHEAD, let_in & (rank < rank[j]))
        # a parked robot stopped off its goal: every still robot on its way home steps off it,
        # let in or not (held-out t_junction seeds 102 and 109: one pushed past another's goal
        # into a pocket's corner, the other standing in its way out, waiting for that goal)
        home = self.goal - step.obs.pos[:nr]
        off = step.yielding & self.has_goal & (np.hypot(home[:, 0], home[:, 1]) > self.tolerance)
        for j in np.flatnonzero(off & still & self.stopped):
            self._off_way(step, int(j), home[j], (let_in | can) & still)
        return self._step_aside(step, vpref, can | let_in)

    def _off_way(self, step: Step, j: int, way: np.ndarray, candidates: np.ndarray, wider: float = 0.0) -> None:
        """Start a step aside for every robot of `candidates` not stepping aside already whose
        body lies within the combined radius (+ `wider` m) of the straight way `way` from robot
        j: away from that way, to the side it stands on (to the right of the way when on it)."""
        nr, t = self.table.n_robots, self.table
        pos = step.obs.pos[:nr]
        length2 = float(way @ way)
        if length2 <= 0.0:
            return
        along = np.clip(((pos - pos[j]) @ way) / length2, 0.0, 1.0)
        off = pos - (pos[j] + along[:, None] * way)
        gap = np.hypot(off[:, 0], off[:, 1])
        reach = t.radius[:nr] + t.radius[j] + step.margin + wider
        block = candidates & (along > 0.0) & (gap < reach) & (self._aside_left <= 0.0)
        block[j] = False
        for k in np.flatnonzero(block):
            side = off[k] if gap[k] > STRAIGHT_AHEAD else np.array([way[1], -way[0]])
            self._aside[k] = side / float(np.hypot(side[0], side[1]))
            self._aside_left[k] = ASIDE_TIME

    def _step_aside(self, step: Step, vpref: np.ndarray, who: np.ndarray) -> np.ndarray:
        """Preferred velocities with the robots of `who` that are stepping aside doing so, at
        ASIDE_SPEED of their nominal speed."""
        going = who & (self._aside_left > 0.0)
        if not going.any():
            return vpref
        nominal = self.table.nominal_speed[: self.table.n_robots]
        out = vpref.copy()
        out[going] = self._aside[going] * (ASIDE_SPEED * nominal[going])[:, None]
        return out

    def _detours(self, step: Step, vpref: np.ndarray, speed: np.ndarray, breaking: np.ndarray,
                 queued: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Robots whose deadlock starts now plan a path round what stands still; robots on a
        path aim at it (and take no turning break meanwhile). Robots a passage's queue steers
        (`queued`) plan none."""
        nr, t, obs, done = self.table.n_robots, self.table, step.obs, step.frozen
        if queued is not None:
            for k in np.flatnonzero(queued):
                self.planner.paths.pop(int(k), None)
        moving = step.speed > MOVING_SPEED
        for k in np.flatnonzero(self.stuck.started & self.has_goal & (True if queued is None else ~queued)):
            still = np.flatnonzero(np.r_[done, np.zeros(t.n - nr, bool)] | ((np.arange(t.n) >= nr) & ~moving))
            self.planner.plan(int(k), obs.pos, np.vstack([self.goal, obs.pos[nr:]]), t.radius, still)
        vpref = self.planner.steer(obs.pos, vpref, speed, done)
        on_path = np.zeros(nr, bool)
        on_path[list(self.planner.paths)] = True
        return vpref, breaking & ~on_path

    def _held_by_peers(self, step: Step) -> np.ndarray:
        """Robots with a body within a metre of free gap that is not a moving robot of higher
        priority: an active robot of equal or lower priority, an arrived robot, a still obstacle."""
        from ._pair_rules_kernel import PairBodies, held_by_peers  # compiled: numba loads on first use
        return held_by_peers(PairBodies(step.i, step.j, *self._pair_arrays(step)),
                             float(self.options.safety_margin), MOVING_SPEED)

    def _pair_arrays(self, step: Step) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """pos, vel, radius, priority, done as the pair kernels take them."""
        t, c = self.table, np.ascontiguousarray
        return (c(step.obs.pos, np.float64), c(step.obs.vel, np.float64), c(t.radius, np.float64),
                c(t.priority, np.float64), c(step.done, np.bool_))

    def _keep_right(self, step: Step, vpref: np.ndarray) -> np.ndarray:
        """Angle (rad, >= 0) each robot turns its preferred velocity to `turn_direction`.

        The traffic convention that breaks ORCA's symmetric jams before they form: a robot
        with a body on a head-on course ahead of it (in front, within `head_on` deg of
        opposite or standing still, its centre line within two combined radii of the robot's
        path, closing, of equal or higher priority: lower ones clear its path themselves) turns
        right, more the nearer it is; not for a body beyond its goal. Two robots head-on both turn right and pass left side to
        left side; a circle swap turns into a roundabout. Crossing traffic does not trigger it
        (ORCA solves crossings well). Deterministic: the rule depends only on the state.
        """
        from ._pair_rules_kernel import KeepRight, PairBodies, keep_right_angles  # compiled: numba loads on first use
        o, t = self.options, self.table
        if not len(step.i):
            return np.zeros(t.n_robots)
        return keep_right_angles(PairBodies(step.i, step.j, *self._pair_arrays(step)),
                                 np.ascontiguousarray(vpref, np.float64), float(o.safety_margin),
                                 KeepRight(float(-np.cos(np.radians(o.head_on))), float(o.keep_right_dist),
                                           float(np.radians(o.keep_right))), MOVING_SPEED,
                                 np.where(self.has_goal[:, None], self.goal, np.nan))

    def _wall_safe_turn(self, step: Step, vpref: np.ndarray, angle: np.ndarray, side: float = 1.0) -> np.ndarray:
        """vpref turned by `angle` to `turn_direction`, or by half of it, or not at all: the
        first that does not approach a wall faster than its gap over the robot time horizon
        (keeping right must never steer a robot into a wall it is driving along)."""
        o, nr = self.options, self.table.n_robots
        turning = np.flatnonzero(angle > 0)
        if not len(turning):
            return vpref
        wi, _, gap, normal, _ = step.walls_near
        out = vpref.copy()
        for scale in (1.0, 0.5):
            v = rotate(vpref[turning], side * self._sign * angle[turning] * scale)
            trial = vpref.copy()
            trial[turning] = v
            bad = np.zeros(nr, bool)
            if len(wi):
                # n points from the wall to the robot: approaching means n . v < 0
                fast = (normal * trial[wi]).sum(-1) < -(gap - o.safety_margin) / o.time_horizon
                np.logical_or.at(bad, wi, fast)
            ok = turning[~bad[turning]]
            out[ok] = trial[ok]
            turning = turning[bad[turning]]
            if not len(turning):
                break
        return out

    def _solve(self, step: Step, vpref: np.ndarray, vmax: np.ndarray, reach: ReachSet | None,
               queue: Directive | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every active robot's velocity, which robots were stopped (module doc, "Safety"), and
        each robot's time horizon in the end.

        One pass solves the robots in waves: a robot's wave comes after those of all its
        higher-priority neighbours, whose new velocities it then avoids as known (alpha 1);
        equal-priority pairs are reciprocal on current velocities, so their order does not
        matter. A robot whose program has no room halves its horizon (a pair uses the shorter
        of its two robots' horizons, on both sides), down to the control step; with no room
        even then it stops and counts as parked: every neighbour takes all of that pair against
        its known velocity, zero. After any such change the pass is made again. Horizons only
        shrink and the stopped set only grows, so this ends. A robot that stopped so against a
        higher-priority neighbour that stands (and is not parked itself) then shares that pair
        with it, and the whole solve is made once more.
        """
        nr, o, t, obs, dt = self.table.n_robots, self.options, self.table, step.obs, step.dt
        i, j, done = step.i, step.j, step.frozen
        robot_j = j < nr
        jr = np.minimum(j, nr - 1)
        parked = robot_j & done[jr]
        free = ~robot_j | parked
        prio = t.priority.copy()
        prio[:nr][step.yielding] = -np.inf               # yielding arrived robots: lowest of all
        prio[:nr] = self._goal_blockers(step, prio[:nr])  # who stands on a stuck robot's goal
        if queue is not None:
            prio[:nr] = self._queue_priorities(prio[:nr], queue)
        alpha0 = responsibility(prio[i], prio[j], free, o.split)
        higher = robot_j & ~free & (alpha0 == 1.0)         # j's new velocity is solved first
        pos = obs.pos + self.lag * obs.vel                  # where the new command takes effect
        rel_pos = pos[j] - pos[i]
        R = t.radius[i] + t.radius[j] + step.margin
        vel_i = obs.vel[i]
        vel_j = np.where(parked[:, None], 0.0, obs.vel[j])  # parked robots are braked to zero
        wo, wn, wb, wall_held = (self._wall_constraints(step, pos) if reach is None else
                                 self._wall_constraints(step, pos, np.where(reach.driven, self._eps, 0.0),
                                                        np.where(reach.back, reach.heading + np.pi, reach.heading)))
        halt = None
        tau_min: float | np.ndarray
        at_gap = np.zeros(len(i), bool)                 # driven pairs held at the gap they have
        if reach is not None:
            # the drive's reachable set as half-planes of the robot's own, which no retry relaxes;
            # a robot that stops brakes as hard as its drive can, and that is what others avoid
            driven_j = np.where(robot_j, reach.driven[jr], False)
            # each driven robot may drift eps; a pair already nearer than its margins (robots
            # that stood or met slowly) is held at the gap it has instead of being pushed out
            # within one step, which a drive cannot do from standing (only true overlap is)
            # only a moving robot drifts: a standing unicycle holds still, and its eps in the
            # pair walled off the gaps between standing robots (two stopped at an exit's jambs
            # penned the room in: bottleneck families 193 -> 441 of 1078 robots home on dev,
            # 216 -> 429 held out, 0 contacts). A pair that comes nearer than its grown radius
            # once both move is held at its gap, as above. Diff drives keep their eps standing:
            # without it they lost robots and touched (held out 217 -> 158, 3 contacts)
            going = self._going(step)
            eps_i = reach.driven[i] & going[i]
            eps_j = driven_j & np.where(robot_j, going[jr], False)
            grown = R + np.where(eps_i, self._eps[i], 0.0) + np.where(eps_j, self._eps[jr], 0.0)
            held = np.maximum(t.radius[i] + t.radius[j] + HOLD_GAP,
                              np.hypot(rel_pos[:, 0], rel_pos[:, 1]) - HOLD_SLACK)
            drv = reach.driven[i] | driven_j
            R = np.where(drv, np.minimum(grown, held), R)
            at_gap = drv & (held < grown)
            tight = wall_held.copy()
            tight[i[at_gap]] = True
            ro, rn, rb, cap = reach.rows(tight & reach.driven[:nr])
            vmax = np.where(reach.driven, np.minimum(vmax, cap), vmax)
            vel_j = np.where((parked & driven_j)[:, None], reach.halt[jr], vel_j)
            # a driven robot that takes none of a pair keeps out of its braking distance of
            # where the other would stop (drive_guard.py)
            relies = robot_j & ~free & (alpha0 == 0.0) & o.brake_guard
            go, gn, gb = brake_guard(i, jr, relies, reach.driven, rel_pos, R, vel_i,
                                     np.where(robot_j[:, None], reach.halt[jr], 0.0), reach.stop_time, dt)
            # and keeps its braking path clear of the carts (drive_guard.cart_guard)
            moving = step.speed > MOVING_SPEED
            co, cn, cb = cart_guard(i, jr, ~robot_j & moving[j], reach.driven, rel_pos, R, vel_i, obs.vel[j],
                                    step.speed[:nr], self._brake, reach.stop_time, dt)
            go, gn, gb = np.concatenate((go, co)), np.concatenate((gn, cn)), np.concatenate((gb, cb))
            # without the drive's own rows: where the robot would find room if it could turn
            # at once, which is where a standing driven robot turns to (_standing_face)
            walls = (wo, wn, wb)
            unturned = _sorted_rows((np.concatenate((wo, go)), np.concatenate((wn, gn)), np.concatenate((wb, gb))))
            wo, wn, wb = _sorted_rows((np.concatenate((wo, ro, go)), np.concatenate((wn, rn, gn)),
                                       np.concatenate((wb, rb, gb))))
            # a driven robot's horizon never shrinks below twice the time it needs to brake to a stop
            tau_min = np.minimum(np.maximum(dt, BRAKE_HORIZON * reach.stop_time), o.time_horizon)
            halt = self._escape(step, orca_core.OrcaPairs(i, jr, robot_j, free, higher, alpha0, rel_pos, R,
                                                          vel_i, vel_j), walls, reach, vmax)
        else:
            tau_min = min(dt, o.time_horizon)
        pairs = orca_core.OrcaPairs(i, jr, robot_j, free, higher, alpha0, rel_pos, R, vel_i, vel_j)
        planes = orca_core.HalfPlanes(wo, wn, wb)
        robots = orca_core.OrcaRobots.of(vpref, vmax, done, tau_min, halt)
        horizon = orca_core.Horizon(o.time_horizon, dt)
        velocity, stopped, tau = orca_core.solve_waves(pairs, planes, robots, horizon)
        # a robot with no room to take all of a higher-priority neighbour's new velocity stops,
        # that neighbour then stops for it, and the next step is the same: the higher one
        # plans through the lower one again (fresh evacuation_30 seed 309: one let in 0.55 m
        # behind another in an exit's mouth, which the jambs let flee at 0.46 m/s only; 15
        # robots penned in for the last 50 s). Such a pair shares its avoidance instead, and
        # the programs are solved once more. Only where the higher one stands already (the
        # two stood so last step): demoting every such pair held moving higher robots back
        # (gen_circle_swap's 16 levels, 15 of 16 home; door_2.5d seed 508, 4 of 28). Not where
        # the one stopped is parked: it yields to all (held-out evacuation_30 seed 101 lost 3
        # robots in the parked crowd with it). Nor a driven pair held at the gap it has (diff
        # drives keep their eps standing): shared, it left neither robot room, and diff drives
        # in the bottleneck families got 156 of 1078 robots home on dev seeds 0-4 (236 without)
        still = step.speed < MOVING_SPEED
        demote = robot_j & ~free & ~at_gap & ((stopped[i] & higher & ~step.yielding[i] & still[jr])
                                    | (stopped[jr] & (alpha0 == 0.0) & ~step.yielding[jr] & still[i]))
        if demote.any():
            pairs = pairs._replace(higher=higher & ~demote, alpha0=np.where(demote, 0.5, alpha0))
            velocity, stopped, tau = orca_core.solve_waves(pairs, planes, robots, horizon)
        if reach is not None:
            self.room = self._room(step, pairs, orca_core.HalfPlanes(*unturned), vpref, vmax, tau_min, halt)
        return velocity, stopped, tau

    def _going(self, step: Step) -> np.ndarray:
        """Driven robots whose eps counts in their pairs (_solve): every one but a standing
        unicycle."""
        return (step.speed[: self.table.n_robots] > MOVING_SPEED) | ~self._unicycle

    def _escape(self, step: Step, pairs: orca_core.OrcaPairs, walls: tuple[np.ndarray, np.ndarray, np.ndarray],
                reach: ReachSet, vmax: np.ndarray) -> np.ndarray:
        """What each driven robot does when its program has no room and it stops (the solver's
        `halt`): it brakes as hard as its drive can, unless braking leaves it in the way of a
        moving body that never yields (a cart). Then it takes the velocity nearest that braking
        which keeps clear of those bodies and the walls, within the next step's reach (what it
        will fly; a diff drive's reach counts its wheel budget twice, so it may fly up to about
        0.1 m/s off it): the same program with only those pairs, whose horizon is halved down
        to the control step (the velocity that stays clear of the cart longest: braking, which
        stays in its street, is no better). A driven robot does not stop
        where it runs out of room, and braking in a cart's street is where the cart hits it
        (diff drive, intersection dev seed 0: a robot crossing in front of a cart ran out of
        room 0.4 m short of the cart's path, braked onto it and was hit 0.1 s after it stood).
        Everyone else counts a stopped robot at this velocity, as at its braking (case (b))."""
        nr, o = self.table.n_robots, self.options
        moving = step.speed > MOVING_SPEED
        # pairs.j is clipped to robot indices; the obstacle itself is step.j
        k = np.flatnonzero(~pairs.robot_j & moving[step.j] & reach.driven[pairs.i] & ~step.frozen[pairs.i])
        if not len(k):
            return reach.halt
        ro, rn, rb, cap = reach.rows(reach.driven[:nr])
        wo, wn, wb = _sorted_rows((np.concatenate((walls[0], ro)), np.concatenate((walls[1], rn)),
                                   np.concatenate((walls[2], rb))))
        sub = orca_core.OrcaPairs(*(np.asarray(a)[k] for a in pairs))
        vel, stopped, _ = orca_core.solve_waves(
            sub, orca_core.HalfPlanes(wo, wn, wb),
            orca_core.OrcaRobots.of(reach.halt, np.where(reach.driven, np.minimum(vmax, cap), vmax), step.frozen,
                                    min(step.dt, o.time_horizon), reach.halt),
            orca_core.Horizon(o.time_horizon, step.dt))
        near = np.zeros(nr, bool)
        near[pairs.i[k]] = True
        return np.where((near & ~stopped)[:, None], vel, reach.halt)

    def _room(self, step: Step, pairs: orca_core.OrcaPairs, rows: orca_core.HalfPlanes,
              vpref: np.ndarray, vmax: np.ndarray, tau_min: float | np.ndarray,
              halt: np.ndarray | None) -> np.ndarray:
        """The velocities the same programs give without the drive's own rows: where each
        robot has room if it could turn at once (drive-specific: only robots with a drive)."""
        velocity, _, _ = orca_core.solve_waves(pairs, rows, orca_core.OrcaRobots.of(vpref, vmax, step.frozen, tau_min, halt),
                                               orca_core.Horizon(self.options.time_horizon, step.dt))
        return velocity

    def _goal_blockers(self, step: Step, prio: np.ndarray) -> np.ndarray:
        """Priorities for a robot deadlocked near its goal (within GOAL_BLOCK_REACH m) with a
        robot on that goal. One still on its way yields to everyone, as a parked robot does,
        until the goal is free. One parked but pushed off its own goal (it stands on the other's
        goal because it was pushed there) goes home first: it keeps its priority, and the robot
        waiting for its goal yields instead. Without this, each waits for the other to move
        (the corridor's ends: the parked one backed into the end wall, the other in its way out)."""
        nr, t = self.table.n_robots, self.table
        out = prio.copy()
        pos = step.obs.pos[:nr]
        dist = np.hypot(*(self.goal - pos).T)
        waiting = np.flatnonzero(self.has_goal & ~step.done & self.stuck.stuck & (dist < GOAL_BLOCK_REACH))
        if not len(waiting):
            return out
        off_goal = step.yielding & (dist > self.tolerance)
        for j in waiting:
            gap = np.hypot(*(pos - self.goal[j]).T) - t.radius[:nr] - t.radius[j] - step.margin
            on = gap < 0
            on[j] = False
            out[on & ~step.done] = -np.inf
            pushed = on & off_goal
            if pushed.any():
                out[pushed] = t.priority[:nr][pushed]
                out[j] = -np.inf
            elif (on & self.stopped[:nr]).any():
                # one on its goal that had no room last step: the waiting robot pressed it
                # against a wall. It yields too, so the pair is shared and the one pressed gets
                # room (t_junction seed 505: a parked robot under the lobby's wall, 0.24 m off
                # its own goal, held the waiting one 0.8 m from its goal for the last 25 s)
                out[j] = -np.inf
        return out

    def _queue_priorities(self, prio: np.ndarray, queue: Directive) -> np.ndarray:
        """The robots' priorities in the programs with the passages' turns (policies/bottleneck.py).

        From the highest tier down:
        - robots let into a passage and past its entry: before every other robot, and among
          them the one nearer its exit first (a priority level counting as `queue_lead` m
          nearer), so a single file is not held back by those pushing behind;
        - every robot not in a queue, with its own priority (those coming out of a passage
          among them);
        - robots let in but still on their side: they give way to those coming out, and among
          themselves the one nearer its exit goes first, as above;
        - robots waiting in a queue: they give way to every robot that moves, and the one
          behind to the one ahead (a queue does not pack).
        """
        out = prio.copy()
        finite = np.isfinite(prio)
        lo, hi = prio[finite].min(initial=0.0), prio[finite].max(initial=0.0)
        row = queue.right_of_way
        ahead = queue.remaining - self.options.queue_lead * (np.where(finite, prio, lo) - lo)
        rank = RANK_SPAN - np.clip(ahead, -RANK_SPAN, RANK_SPAN)          # in [0, 2 RANK_SPAN]
        past = row & ~queue.approaching
        out[past] = hi + 1.0 + rank[past]
        near = queue.approaching
        out[near] = lo - 1.0 - 2.0 * RANK_SPAN + rank[near]
        q = queue.queued
        out[q] = lo - 2.0 - 3.0 * RANK_SPAN - np.clip(queue.to_gap[q], 0.0, RANK_SPAN)
        return out

    def _neighbours(self, obs: Observation, done: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(i, j) for each active robot i and its nearest bodies within neighbor_dist, made
        symmetric: when j is among i's neighbours and both are active robots, i is among j's,
        so neither assumes a share the other does not take."""
        nr, o = self.table.n_robots, self.options
        reach = o.neighbor_dist if obs.sensing_range is None else min(o.neighbor_dist, obs.sensing_range)
        k = min(o.max_neighbors + 1, self.table.n)
        if k < 2:
            return np.empty(0, np.int64), np.empty(0, np.int64)
        from ._nearest_kernel import nearest_within  # compiled: numba loads on first use
        from ._symmetric_pairs_kernel import symmetric_pairs
        pos = np.ascontiguousarray(obs.pos, np.float64)
        if np.isfinite(pos).all():
            # the tree's answer without the tree; rows with a tie at the k-th distance, which
            # the tree breaks by its own visiting order, are still asked of the tree
            idx, tie = nearest_within(pos, nr, k, float(reach))
            if tie.any():
                rows = np.flatnonzero(tie)
                idx[rows] = obs.tree.query(obs.pos[rows], k=k, distance_upper_bound=reach)[1]
        else:
            idx = obs.tree.query(obs.pos[:nr], k=k, distance_upper_bound=reach)[1]
        return obs.seen_by(*symmetric_pairs(np.ascontiguousarray(idx, np.int64).reshape(nr, k), self.table.n,
                                            np.ascontiguousarray(done, np.bool_)))   # lidar: tracked only

    def _wall_constraints(self, step: Step, pos: np.ndarray,
                          grow: np.ndarray | None = None,
                          heading: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Each robot's half-planes (owner, n, b) of the walls near it, at the step's margin,
        grown by `grow` m per robot (a driven robot's eps, as its pairs are: it may drift that
        far off the velocity it planned, into a wall it was planned to graze; held-out corridor
        seed 100 with unicycles, a robot pushed into the corner where the corridor ends). A
        driven robot already nearer than the grown margin is held at the gap it has, as the
        driven pairs are, and pushed out only below HOLD_GAP: pushing it out of the whole margin
        within a step is what its drive cannot do. The fourth array marks the robots held so
        (n_robots,): they plan within their next step's reach (ReachSet.rows)."""
        o, nr = self.options, self.table.n_robots
        extra = 0.0 if grow is None else float(grow.max(initial=0.0))
        reach = float(self.table.top_speed[:nr].max()) * o.time_horizon_obst + step.margin + extra
        i, seg, gap, normal, point = self.walls.nearest(pos, self.table.radius, reach, nr)
        free = gap - step.margin
        wall_held = np.zeros(nr, bool)
        if grow is not None:
            g = grow[i]
            driven = g > 0
            if heading is not None:
                # a driven robot drifts to the side its heading is on, behind its turn: only a
                # robot heading toward the wall can drift (or, slowing, lead) into it
                toward = (normal[:, 0] * np.cos(heading[i]) + normal[:, 1] * np.sin(heading[i])) < 0
                g = np.where(toward, g, 0.0)
            # held as a driven pair is: at the gap it has down to HOLD_GAP, pushed out only
            # below it; pushed out of the whole margin within a step, a unicycle 0.015 m from a
            # door's wall was told 0.35 m/s away from it, beyond its speed, and stood there for
            # good (door_4d dev seed 0)
            held = np.maximum(HOLD_GAP, gap - HOLD_SLACK)
            free = np.where(driven, gap - np.minimum(step.margin + g, held), free)
            # a unicycle held so plans within its next step's reach (ReachSet.rows), as a held
            # pair's robots do: each plan's drift is fresh, and one turning from facing a wall
            # to along it, told a little more speed each step, drifted 0.074 m into a door's
            # wall with 0.073 m of gap (door_3d unicycle dev seed 1). Diff drives, which never
            # touched a wall so, lost robots at the jambs with it (bottleneck families 236 ->
            # 154 of 1078 home on dev, 217 -> 163 held out)
            wall_held[i[driven & self._unicycle[i] & (held < step.margin + g)]] = True
        n, b = orca_core.wall_halfplanes(free, normal, o.time_horizon_obst, step.dt)
        if o.wall_ends == "cone" and len(i):
            # where the closest point is a segment's end, the wall stops there: a point's cone
            # (orca_core.corner_halfplanes), not a flat wall through it
            w = self.walls
            end = (np.all(np.abs(point - w.a[seg]) <= CORNER_TOL, axis=1)
                   | np.all(np.abs(point - w.b[seg]) <= CORNER_TOL, axis=1))
            k = np.flatnonzero(end)
            if len(k):
                rel = point[k] - pos[i[k]]
                R = self.table.radius[i[k]] + w.radius[seg[k]] + step.margin
                if grow is not None:
                    gk = grow[i[k]]
                    if heading is not None:
                        toward = (rel[:, 0] * np.cos(heading[i[k]]) + rel[:, 1] * np.sin(heading[i[k]])) > 0
                        gk = np.where(toward, gk, 0.0)
                    R = np.minimum(R + gk, np.maximum(R, np.hypot(rel[:, 0], rel[:, 1]) - HOLD_SLACK))
                nc, bc, ok = orca_core.corner_halfplanes(rel, R, step.obs.vel[i[k]],
                                                         o.time_horizon_obst, step.dt)
                k, nc, bc = k[ok], nc[ok], bc[ok]
                n = n.copy()
                b = b.copy()
                n[k], b[k] = nc, bc
        return i, n, b, wall_held
