"""`orca`: the peer baseline, RVO2's ORCA through `pyrvo`, driving our world.

Each step pyrvo is told what the robots observe (every body's position and velocity, the
robots' preferred velocities, obstacles' own velocities as theirs) and computes new velocities
with `do_step`; only those velocities are used: pymunk carries and judges them, and the next
step starts again from the observed state. Walls are RVO2 obstacles (a segment is a two-vertex
obstacle, or a rectangle when thick; polygons counter-clockwise, grown by half their thickness).

RVO2 assumes every agent takes half of each avoidance, moving obstacles included: it cannot
know they never yield. That is the baseline's documented weakness, not a bug of this wrapper.
pyrvo has no bulk get/set, so the per-agent calls below are its cost, measured as such.
RVO2 agents are holonomic: with robots on a drive (docs/kinematics.md) the drive clips the
velocities planned here, so the half-planes hold for commands the robots may not fly; the
policy warns once (DriveWarning) and does nothing else about it, as RVO2 itself would not.
"""
from __future__ import annotations

import numpy as np
import pyrvo
from pydantic import Field

from ..scenario.schema import Scenario
from ..sim.state import BodyTable, Observation
from ..sim.types import Command, Context, Forecast
from ..sim.walls import counterclockwise
from .base import Options, Policy, warn_if_driven
from .flags import deviation_flags
from .tolerances import DIV_GUARD

MIN_AGENT_SPEED = 1e-6    # m/s: the speed cap given to an RVO2 agent whose body cannot move


class ORCAOptions(Options):
    time_horizon: float = Field(3.0, gt=0, description="s, RVO2 timeHorizon")
    time_horizon_obst: float = Field(1.0, gt=0, description="s, RVO2 timeHorizonObst")
    neighbor_dist: float = Field(6.0, gt=0, description="m, RVO2 neighborDist")
    max_neighbors: int = Field(10, ge=1, le=64, description="RVO2 maxNeighbors")
    safety_margin: float = Field(0.05, ge=0, description="m added to every combined radius")
    perturb: float = Field(0.01, ge=0, description="m/s: random nudge of each preferred velocity, "
                           "RVO2's own remedy against deadlocks of perfect symmetry (its Blocks example)")


def wall_polygons(scenario: Scenario) -> list[np.ndarray]:
    """RVO2 obstacle outlines for the scenario's walls."""
    out = []
    for w in scenario.walls:
        pts = np.array(w.points, float)
        h = w.thickness / 2
        if w.kind == "segment":
            if h == 0:
                out.append(pts)
                continue
            d = pts[1] - pts[0]
            d = d / max(float(np.hypot(*d)), DIV_GUARD) * h
            nrm = np.array([-d[1], d[0]])
            pts = np.array([pts[0] - d - nrm, pts[1] + d - nrm, pts[1] + d + nrm, pts[0] - d + nrm])
            out.append(counterclockwise(pts))
            continue
        out.append(_grow(counterclockwise(pts), h))
    return out


def _grow(poly: np.ndarray, h: float) -> np.ndarray:
    """Offset a convex CCW polygon outward by h (mitred corners: a little more than h there)."""
    if h == 0:
        return poly
    e_in = poly - np.roll(poly, 1, axis=0)
    e_out = np.roll(poly, -1, axis=0) - poly
    def out_normal(e: np.ndarray) -> np.ndarray:
        e = e / np.hypot(e[:, 0], e[:, 1])[:, None]
        return np.column_stack((e[:, 1], -e[:, 0]))
    n1, n2 = out_normal(e_in), out_normal(e_out)
    bis = n1 + n2
    bis /= np.hypot(bis[:, 0], bis[:, 1])[:, None]
    cos_half = np.maximum((bis * n1).sum(1), 0.2)
    return poly + bis * (h / cos_half)[:, None]


class ORCAPolicy(Policy, name="orca"):
    Options = ORCAOptions

    def __init__(self, options: ORCAOptions, table: BodyTable, scenario: Scenario) -> None:
        warn_if_driven("orca", scenario)
        self.options = options
        self.table = table
        o = options
        self.sim = pyrvo.RVOSimulator(scenario.world.dt, o.neighbor_dist, o.max_neighbors,
                                      o.time_horizon, o.time_horizon_obst, 0.5, 1.0)
        speeds = np.concatenate([table.top_speed[: table.n_robots], table.nominal_speed[table.n_robots:]])
        for k, body in enumerate(scenario.bodies()):
            a = self.sim.add_agent(list(body.position))
            self.sim.set_agent_radius(a, float(table.radius[k] + o.safety_margin / 2))
            self.sim.set_agent_max_speed(a, float(max(speeds[k], MIN_AGENT_SPEED)))
        for poly in wall_polygons(scenario):
            self.sim.add_obstacle([list(map(float, p)) for p in poly])
        self.sim.process_obstacles()
        self._flags = np.zeros(table.n_robots, np.int8)
        self.rng = np.random.default_rng(scenario.seed)

    def adjust(self, obs: Observation, preferred: Command, forecast: Forecast,
               ctx: Context) -> tuple[Command, np.ndarray]:
        nr = self.table.n_robots
        pref = np.vstack([self._nudged(preferred.velocity), obs.vel[nr:]])
        # pyrvo has only per-agent calls: convert each array to lists once and bind the
        # methods once, so the loop is the calls themselves
        sim = self.sim
        put_pos, put_vel, put_pref = sim.set_agent_position, sim.set_agent_velocity, sim.set_agent_pref_velocity
        for k, p, u, w in zip(range(self.table.n), obs.pos.tolist(), obs.vel.tolist(), pref.tolist()):
            put_pos(k, p)
            put_vel(k, u)
            put_pref(k, w)
        sim.do_step()
        get = sim.get_agent_velocity
        v = np.array([get(k).to_tuple() for k in range(nr)], float)
        cmd = Command.from_velocity(v, preferred.heading)
        cmd.speed[ctx.done] = 0.0
        cmd.heading[ctx.done] = preferred.heading[ctx.done]
        self._flags = deviation_flags(cmd, preferred, self._flags, ctx.done)
        return cmd, self._flags

    def _nudged(self, v: np.ndarray) -> np.ndarray:
        angle = self.rng.uniform(0.0, 2 * np.pi, len(v))
        size = self.rng.uniform(0.0, self.options.perturb, len(v))
        return v + size[:, None] * np.column_stack((np.cos(angle), np.sin(angle)))
