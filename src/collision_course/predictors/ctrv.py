"""`ctrv`: constant turn rate and velocity, for bodies on curved paths.

`cpa` extrapolates every body along a straight line. A robot that is turning (a car on its
arc, a unicycle swinging onto a new heading, a cart going round) leaves that line at once, so
cpa warns about the wrong pairs. This predictor keeps each body's speed and turn rate instead
(the CTRV motion model of tracking): a body at p moving at speed s along theta and turning at W
is at p + (s / W) (sin(theta + W t) - sin(theta), cos(theta) - cos(theta + W t)) after t, and
on the straight line when W = 0.

The turn rate is what the velocity's direction did over the last `window` seconds, as the
observations show it: over one control step, a sensed velocity's noise would be a turn rate
of several rad/s (0.05 m/s of noise at 1 m/s is 0.05 rad a step, 0.7 rad/s at dt 0.1); over
0.5 s it is a fifth of that, and a constant turn is still measured exactly. Bodies slower than `min_speed` do not count as turning (the direction of
a near-zero velocity is noise), and the rate is held to `max_turn_rate`. Each candidate pair
(the broad phase's, within a radius no pair touching within the horizon can exceed: an arc is
never longer than its chord) is checked at sample times `step` apart, over arrays of pairs by
samples. The first sample where the circles overlap gives the time to contact, interpolated
between that sample and the one before.
"""
from __future__ import annotations

from collections import deque

import numpy as np
from pydantic import Field

from ..sim.kinematics import wrap
from ..sim.state import Observation
from ..sim.types import Forecast
from .base import ConstantVelocityPredictor, Options


class CTRVOptions(Options):
    step: float = Field(0.05, gt=0, le=10, description="s between the times each pair is checked at")
    max_turn_rate: float = Field(360.0, gt=0, le=36000, description="deg/s: most turn rate a body "
                                 "is believed to keep (noise on a slow body's heading is not a turn)")
    min_speed: float = Field(0.05, ge=0, description="m/s: slower bodies are taken as not turning")
    window: float = Field(0.5, ge=0, le=60, description="s over which the turn rate is measured "
                          "(0: the last control step)")


class CTRVPredictor(ConstantVelocityPredictor, name="ctrv"):
    Options = CTRVOptions

    def __init__(self, options, table):
        super().__init__(options, table)
        self._past: deque[tuple[float, np.ndarray, np.ndarray]] = deque()   # (t, heading, moving)
        self.turn_rate = np.zeros(table.n)      # rad/s, the latest estimate per body

    def predict(self, obs: Observation) -> Forecast:
        obs = self.velocity(obs)
        self._update_turn_rates(obs)
        i, j, ttc = self.warned_pairs(obs, obs.candidate_radius(self.options.horizon))
        if len(i) == 0:
            return Forecast.empty(self.name)
        return Forecast(self.name, i, j, ttc)

    def _update_turn_rates(self, obs: Observation) -> None:
        speed = np.hypot(obs.vel[:, 0], obs.vel[:, 1])
        heading = np.arctan2(obs.vel[:, 1], obs.vel[:, 0])
        moving = speed > self.options.min_speed
        past = self._past
        while len(past) > 1 and obs.t - past[1][0] >= self.options.window - 1e-9:
            past.popleft()                  # keep the newest observation at least `window` old
        if past and obs.t > past[0][0]:
            t0, h0, m0 = past[0]
            w = wrap(heading - h0) / (obs.t - t0)
            cap = np.radians(self.options.max_turn_rate)
            self.turn_rate = np.where(moving & m0, np.clip(w, -cap, cap), 0.0)
        else:
            self.turn_rate = np.zeros(len(speed))
        past.append((obs.t, heading, moving))

    def judge_pairs(self, obs: Observation, i: np.ndarray, j: np.ndarray):
        """Time to contact of each candidate pair on their CTRV paths (inf if none within
        the horizon): the first sample where they overlap, interpolated."""
        o = self.options
        times = np.arange(0.0, o.horizon + 0.5 * o.step, o.step)
        if times[-1] > o.horizon:
            times[-1] = o.horizon
        path = self._paths(obs, np.union1d(i, j), times)
        R = self.table.radius[i] + self.table.radius[j]
        d = path[j] - path[i]                                   # (pairs, samples, 2)
        gap = np.hypot(d[..., 0], d[..., 1]) - R[:, None]
        inside = gap <= 0
        hit = inside.any(axis=1)
        first = np.argmax(inside, axis=1)
        ttc = np.full(len(i), np.inf)
        at = np.flatnonzero(hit)
        k = first[at]
        later = k > 0
        ttc[at] = 0.0
        a, kk = at[later], k[later]
        g0, g1 = gap[a, kk - 1], gap[a, kk]
        ttc[a] = times[kk - 1] + (times[kk] - times[kk - 1]) * g0 / np.maximum(g0 - g1, 1e-300)
        return hit, ttc

    def _paths(self, obs: Observation, bodies: np.ndarray, times: np.ndarray) -> np.ndarray:
        """(N, samples, 2) positions of `bodies` at `times` on their CTRV paths (other rows 0)."""
        out = np.zeros((len(obs.pos), len(times), 2))
        p, v, w = obs.pos[bodies], obs.vel[bodies], self.turn_rate[bodies]
        s = np.hypot(v[:, 0], v[:, 1])
        th = np.arctan2(v[:, 1], v[:, 0])
        t = times[None, :]
        turning = np.abs(w) > 1e-9
        ws = np.where(turning, w, 1.0)[:, None]
        arc_x = np.where(turning[:, None], (np.sin(th[:, None] + ws * t) - np.sin(th)[:, None]) / ws, np.cos(th)[:, None] * t)
        arc_y = np.where(turning[:, None], (np.cos(th)[:, None] - np.cos(th[:, None] + ws * t)) / ws, np.sin(th)[:, None] * t)
        out[bodies, :, 0] = p[:, 0, None] + s[:, None] * arc_x
        out[bodies, :, 1] = p[:, 1, None] + s[:, None] * arc_y
        return out
