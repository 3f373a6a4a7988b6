"""`priority_orca`: ORCA whose responsibility for each pair is split by priority.

RVO2 gives each robot of a pair half of the avoidance. Here, for robot i against neighbour j:
- j has higher priority than i, or j is an obstacle (priority +inf) or a parked robot: i takes
  all of it (alpha = 1), assuming j keeps its current velocity;
- equal priority: half (alpha = 1/2), plain ORCA;
- i has higher priority: none (the pair imposes no constraint on i at all), so an emergency
  robot drives its preferred velocity while the others clear its path.
Walls have infinite priority too: a locally flat half-plane per nearby wall, never relaxed
unless nothing else is possible. The program is solved for all robots at once (orca_core).

`split: equal` gives plain ORCA on the same solver, which is how the tests compare the two.
"""
from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from ..walls import Walls
from . import orca_core
from .base import POLICIES, Command, Options
from .deadlock import StuckDetector, rotate
from .flags import deviation_flags


class PriorityORCAOptions(Options):
    time_horizon: float = Field(3.0, gt=0, description="s: how far ahead robot pairs are kept apart")
    time_horizon_obst: float = Field(1.0, gt=0, description="s: the same for walls")
    neighbor_dist: float = Field(6.0, gt=0, description="m: neighbours farther than this are ignored")
    max_neighbors: int = Field(10, ge=1, le=64, description="nearest neighbours considered per robot")
    safety_margin: float = Field(0.05, ge=0, description="m added to every combined radius: it "
                                 "absorbs the velocity servo's lag and the control period")
    split: Literal["priority", "equal"] = Field("priority", description="how a pair's avoidance is shared")
    max_speed: Literal["top", "nominal"] = Field("top", description="speed disc: max_speed or nominal")
    deadlock_window: float = Field(2.0, gt=0, description="s without progress before a robot counts as stuck")
    deadlock_angle: float = Field(60.0, ge=0, le=120, description="deg the stuck robot turns its preferred velocity")
    turn_direction: Literal["right", "left"] = Field("right", description="side of the deadlock break")


def responsibility(pi, pj, j_free: np.ndarray, split: str) -> np.ndarray:
    """Share of the pair's avoidance that robot i takes; j_free marks neighbours that never yield."""
    if split == "equal":
        share = np.full(len(pi), 0.5)
    else:
        share = np.where(pi > pj, 0.0, np.where(pi < pj, 1.0, 0.5))
    return np.where(j_free, 1.0, share)


@POLICIES.register("priority_orca")
class PriorityORCA:
    Options = PriorityORCAOptions

    def __init__(self, options, table, scenario):
        self.options = options
        self.table = table
        self.walls = Walls.from_scenario(scenario)
        self._flags = np.zeros(table.n_robots, np.int8)
        self.stuck = StuckDetector(table.n_robots, scenario.world.dt, table.nominal_speed[: table.n_robots],
                                   window=options.deadlock_window)
        sign = -1.0 if options.turn_direction == "right" else 1.0
        self._break = sign * np.radians(options.deadlock_angle)

    def adjust(self, obs, preferred, forecast, ctx):
        nr, o = self.table.n_robots, self.options
        vmax = (self.table.top_speed if o.max_speed == "top" else self.table.nominal_speed)[:nr].copy()
        vmax = np.maximum(vmax, preferred.speed)
        owner, n, b, w = self._robot_constraints(obs, ctx.done, ctx.dt)
        wo, wn, wb, ww = self._wall_constraints(obs, ctx.dt)
        owner, n, b, w = (np.concatenate(x) for x in ((owner, wo), (n, wn), (b, wb), (w, ww)))
        order = np.argsort(owner, kind="stable")
        N, B, W, mask = orca_core.pack(owner[order], n[order], b[order], w[order], nr, o.max_neighbors)
        breaking = self.stuck.update(obs.pos[:nr], preferred.speed, ctx.done)
        vpref = preferred.velocity
        vpref[breaking] = rotate(vpref[breaking], np.full(int(breaking.sum()), self._break))
        sol = orca_core.solve(vpref, vmax, N, B, W, mask)
        cmd = Command.from_velocity(sol.velocity, preferred.heading)
        cmd.speed[ctx.done] = 0.0
        cmd.heading[ctx.done] = preferred.heading[ctx.done]
        self._flags = deviation_flags(cmd, preferred, self._flags, ctx.done)
        return cmd, self._flags

    def _neighbours(self, obs, done):
        """(i, j) for each active robot i and its nearest bodies within neighbor_dist."""
        nr, o = self.table.n_robots, self.options
        reach = o.neighbor_dist if obs.sensing_range is None else min(o.neighbor_dist, obs.sensing_range)
        k = min(o.max_neighbors + 1, self.table.n)
        if k < 2:
            return np.empty(0, np.int64), np.empty(0, np.int64)
        _, idx = obs.tree.query(obs.pos[:nr], k=k, distance_upper_bound=reach)
        i = np.repeat(np.arange(nr), k)
        j = idx.reshape(-1)
        keep = (j < self.table.n) & (j != i) & ~done[i]
        return i[keep], j[keep].astype(np.int64)

    def _robot_constraints(self, obs, done, dt):
        i, j = self._neighbours(obs, done)
        t, o = self.table, self.options
        free = (j >= t.n_robots) | done[np.minimum(j, t.n_robots - 1)] & (j < t.n_robots)
        alpha = responsibility(t.priority[i], t.priority[j], free, o.split)
        keep = alpha > 0
        i, j, alpha = i[keep], j[keep], alpha[keep]
        R = t.radius[i] + t.radius[j] + o.safety_margin
        n, b = orca_core.pair_halfplanes(obs.pos[j] - obs.pos[i], obs.vel[i] - obs.vel[j], R,
                                         obs.vel[i], alpha, o.time_horizon, dt)
        return i, n, b, np.ones(len(i))

    def _wall_constraints(self, obs, dt):
        o, nr = self.options, self.table.n_robots
        reach = float(self.table.top_speed[:nr].max()) * o.time_horizon_obst + o.safety_margin
        i, _, gap, normal, _ = self.walls.nearest(obs.pos, self.table.radius, reach, nr)
        n, b = orca_core.wall_halfplanes(gap - o.safety_margin, normal, o.time_horizon_obst, dt)
        return i, n, b, np.zeros(len(i))
