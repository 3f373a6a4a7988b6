"""A PettingZoo `ParallelEnv`: every robot of a scenario is an agent, all acting at once.

    from collision_course.envs.pettingzoo_env import CollisionCourseParallelEnv
    env = CollisionCourseParallelEnv("scenarios/circle_swap_12.yaml")
    observations, infos = env.reset(seed=0)
    while env.agents:
        actions = {agent: env.action_space(agent).sample() for agent in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)

Multi-robot avoidance is learned as a multi-agent problem (CrowdNav-style and navground-style
set-ups): one policy per robot, or one shared policy applied to every robot's own view. So the
agents are the scenario's robots (their ids are the agent names); obstacles move as the
scenario says, and contacts are pymunk's, as everywhere in the project. The env is the ordinary
`Simulation` loop stepped one control step per `step`, with the policy built as
`AgentCommands`, a `PolicyWrapper` that hands every robot the command its agent chose. The
scenario's predictor still runs (its warnings are in the events), and every command still goes
through `Kinematics.limit`, so unicycle limits bind the agents as they bind scripted robots.

Spaces, rewards and termination are those of the single-agent Gymnasium env
(`envs/gym_env.py`), per robot:

- action `Box(-1, 1, (2,))`: `(a0 + 1) / 2` of the robot's top speed; `a1` times its turn-rate
  limit (`max_turn_rate`, else `turn_rate` here, default 180 deg/s) as heading change per s;
- observation `Box` of `3 + 6 K`: goal offset and own speed, then the K nearest bodies by
  surface gap `[present, dx, dy, dvx, dvy, radius_sum]`, all in the robot's own frame; a robot
  without a goal sees a zero goal offset;
- reward: `progress_weight * (distance to goal before - after) - contact_penalty * (new
  contacts of this robot: robots, obstacles, walls) - time_penalty (+ goal_reward on
  arrival)`; `terminated` on the robot's goal_reached event, `truncated` for every agent
  at the scenario's duration (or `max_cycles` steps, when set).

A `diff_drive` or `ackermann` robot's action drives its wheels or its speed and steering instead
(envs/drive_actions.py, docs/kinematics.md); omni and unicycle robots keep the meaning above.

Inside, a step is array work over all robots: actions go into one (n, 2) array, the rewards
are one vector expression (contacts counted with `np.bincount` over the step's contact events),
and the observations come from one (n, bodies) gap matrix with `np.argpartition` per row. The
only per-agent Python is building the dicts PettingZoo wants. The gap matrix is O(n x bodies)
memory per step (8 MB at 1,000 robots).

`reset(seed=s)` rebuilds the simulation with the scenario's seed replaced by `s`: the same seed
gives the same episode, observations and rewards (a `generate:` scenario given as a path is
re-generated for the seed). Rendering is not offered here; `collision-course run --gif` or the
Gymnasium env's `rgb_array` draw the same scene.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from ..policies import PolicyWrapper
from ..registry import POLICIES
from ..scenario import read_yaml, scenario_from_data
from ..scenario.schema import PluginSpec, Scenario
from ..sim.simulation import Listener, Simulation, build_plugin
from ..sim.types import BuildContext, Command
from .drive_actions import DriveActions
from .scan import ScanObserver, check_observation

ROW = 6                         # present, dx, dy, dvx, dvy, radius_sum
HEAD = 3                        # goal dx, goal dy, speed
MAX_SEED = 2**63 - 1


class AgentCommands(PolicyWrapper):
    """Every robot drives the command its agent chose this step (set as two arrays)."""

    def __init__(self, inner, n: int):
        super().__init__(inner)
        self.heading = np.zeros(n)
        self.speed = np.zeros(n)

    def adjust(self, obs, preferred, forecast, ctx):
        return Command(self.heading.copy(), self.speed.copy()), np.zeros(len(self.speed), np.int8)


class CollisionCourseParallelEnv(ParallelEnv):
    """Every robot of a collision-course scenario as a PettingZoo agent (see the module docstring)."""

    metadata: ClassVar[dict[str, Any]] = {"name": "collision_course_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(self, scenario: Scenario | str | Path, neighbours: int = 6, *,
                 progress_weight: float = 1.0, contact_penalty: float = 1.0,
                 time_penalty: float = 0.01, goal_reward: float = 0.0, turn_rate: float = 180.0,
                 max_cycles: int | None = None, listeners: Sequence[Listener] = (), observation: str = "state"):
        self.observation = check_observation(observation)   # scan: each robot's lidar ranges (scan.py)
        if isinstance(scenario, Scenario):
            self._data, self._src, self._node, base = None, "<scenario>", None, scenario
        else:
            self._data, self._node, self._src = read_yaml(scenario)
            base = scenario_from_data(self._data, self._src, self._node)
        if int(neighbours) < 0:
            raise ValueError(f"neighbours {neighbours}: must be 0 or more")
        self._base = base
        self.k = int(neighbours)
        self.progress_weight, self.contact_penalty = float(progress_weight), float(contact_penalty)
        self.time_penalty, self.goal_reward = float(time_penalty), float(goal_reward)
        self._default_turn_rate = float(turn_rate)
        self.max_cycles = max_cycles
        self._listeners = tuple(listeners)
        self.render_mode = None
        self.possible_agents: list[str] = [r.id for r in base.robots]
        self.agents: list[str] = []
        self._index = {a: k for k, a in enumerate(self.possible_agents)}
        self._obs_space = self._space(base)
        self._act_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_spaces = {a: self._obs_space for a in self.possible_agents}
        self.action_spaces = {a: self._act_space for a in self.possible_agents}
        self.state_space = self._state_box(base)
        self.sim: Simulation | None = None
        self._np_random = np.random.default_rng()

    # --- spaces ---------------------------------------------------------------------------
    def observation_space(self, agent: str) -> spaces.Box:
        """The same object on every call (PettingZoo's test checks it), shared by all agents."""
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[agent]

    def _space(self, sc: Scenario) -> spaces.Box:
        """Finite bounds from the scenario, as the Gymnasium env's (observations are clipped)."""
        xmin, ymin, xmax, ymax = sc.world.bounds
        span = math.hypot(xmax - xmin, ymax - ymin)
        vmax = 4.0 * max([r.top_speed for r in sc.robots] + [o.speed for o in sc.obstacles])
        rmax = 2.0 * max(b.radius for b in sc.bodies())
        if self.observation == "scan":
            return ScanObserver.space(sc, [span, span, vmax])
        high = np.array([span, span, vmax] + [1.0, span, span, vmax, vmax, rmax] * self.k, np.float32)
        low = -high
        low[2] = 0.0
        low[HEAD::ROW] = 0.0
        low[HEAD + 5::ROW] = 0.0
        return spaces.Box(low, high, dtype=np.float32)

    def _state_box(self, sc: Scenario) -> spaces.Box:
        """The global state for centralised critics: every body's x, y, vx, vy."""
        xmin, ymin, xmax, ymax = sc.world.bounds
        vmax = 4.0 * max([r.top_speed for r in sc.robots] + [o.speed for o in sc.obstacles])
        m = len(sc.robots) + len(sc.obstacles)
        lo = np.tile([xmin, ymin, -vmax, -vmax], m).astype(np.float32)
        hi = np.tile([xmax, ymax, vmax, vmax], m).astype(np.float32)
        return spaces.Box(lo, hi, dtype=np.float32)

    # --- the PettingZoo API ---------------------------------------------------------------
    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            if not 0 <= int(seed) <= MAX_SEED:
                raise ValueError(f"seed {seed}: must be 0..{MAX_SEED}")
            self._np_random = np.random.default_rng(int(seed))
            episode_seed = int(seed)
        else:
            episode_seed = int(self._np_random.integers(0, 2**31))
        sc = self._scenario(episode_seed)
        n = len(sc.robots)

        def agent_commands(ctx: BuildContext) -> AgentCommands:
            return AgentCommands(build_plugin(POLICIES, PluginSpec(kind="none"), ctx), n)

        self.sim = sim = Simulation(sc, policy=agent_commands, listeners=self._listeners,
                                    keep_events=False)
        self._policy = sim.policy
        self.episode_seed = episode_seed
        tab = sim.table
        self._n = n
        self._top_speed = np.asarray(tab.top_speed[:n], float)
        self._drive_actions = DriveActions(sc, self._top_speed)
        self._turn_rate = np.radians([r.max_turn_rate if r.max_turn_rate is not None
                                      else self._default_turn_rate for r in sc.robots])
        self._has_goal = np.array([r.goal is not None for r in sc.robots])
        self._goal = np.array([r.goal if r.goal is not None else r.position for r in sc.robots], float)
        self._range = sc.sensing.range
        self._scanner = ScanObserver(sc, tab.radius, n) if self.observation == "scan" else None
        self._radius = np.asarray(tab.radius, float)
        self._id_index = {i: k for k, i in enumerate(tab.ids)}
        self._active = np.ones(n, bool)
        self._contacts = np.zeros(n, np.int64)
        pos, vel = sim.world.state()
        self._dist = self._goal_distance(pos)
        self.agents = list(self.possible_agents)
        obs = self._observe(pos, vel)
        return ({a: obs[k] for k, a in enumerate(self.agents)},
                {a: self._info(k) for k, a in enumerate(self.agents)})

    def step(self, actions: dict[str, Any]):
        if self.sim is None:
            raise RuntimeError("call reset() before step()")
        if not self.agents:
            return {}, {}, {}, {}, {}
        sim, n = self.sim, self._n
        live = [self._index[a] for a in self.agents]
        a = np.zeros((n, 2))
        if actions:
            rows = np.fromiter((self._index[name] for name in actions), np.int64, len(actions))
            a[rows] = np.asarray([np.asarray(v, float).reshape(2) for v in actions.values()])
        a = np.clip(np.nan_to_num(a, nan=0.0), -1.0, 1.0)
        given = np.zeros(n, bool)
        if actions:
            given[rows] = True
        speed = np.where(self._active & given, (a[:, 0] + 1.0) / 2.0 * self._top_speed, 0.0)
        heading = sim.heading[:n] + a[:, 1] * self._turn_rate * sim.dt
        self._policy.heading[:] = (heading + math.pi) % (2 * math.pi) - math.pi
        self._policy.speed[:] = speed
        self._drive_actions.direct(sim.kinematics, np.arange(n), a, self._active & given)
        was_done = sim.done.copy()
        record = sim.step()
        pos, vel = sim.world.state()

        contacts = self._contact_counts(record.events)
        self._contacts += contacts
        arrived = sim.done & ~was_done
        dist = self._goal_distance(pos)
        reward = (self.progress_weight * (self._dist - dist) - self.contact_penalty * contacts
                  - self.time_penalty + self.goal_reward * arrived)
        self._dist = dist
        limit = sim.n_steps if self.max_cycles is None else min(sim.n_steps, int(self.max_cycles))
        out_of_time = sim.finished or sim.step_index >= limit
        terminated = arrived | was_done          # a robot that started on its goal ends at once
        obs = self._observe(pos, vel)

        names = self.agents
        observations = {name: obs[k] for name, k in zip(names, live)}
        rewards = {name: float(reward[k]) for name, k in zip(names, live)}
        terminations = {name: bool(terminated[k]) for name, k in zip(names, live)}
        truncations = {name: bool(out_of_time and not terminated[k]) for name, k in zip(names, live)}
        infos = {name: self._info(k) for name, k in zip(names, live)}
        ended = terminated | out_of_time
        self._active &= ~ended
        self.agents = [name for name, k in zip(names, live) if not ended[k]]
        return observations, rewards, terminations, truncations, infos

    @property
    def _live(self) -> Simulation:
        if self.sim is None:
            raise RuntimeError("call reset() first")
        return self.sim

    def state(self) -> np.ndarray:
        pos, vel = self._live.world.state()
        s = np.column_stack((pos, vel)).ravel().astype(np.float32)
        return np.clip(s, self.state_space.low, self.state_space.high)

    def render(self) -> None:
        return None

    def close(self) -> None:
        self.sim = None

    # --- parts ----------------------------------------------------------------------------
    def _scenario(self, seed: int) -> Scenario:
        if self._data is None:
            return self._base.model_copy(update={"seed": seed})
        sc = scenario_from_data(dict(self._data, seed=seed), self._src, self._node)
        if [r.id for r in sc.robots] != self.possible_agents:
            raise ValueError(f"seed {seed} gives other robots than the env was made with")
        return sc

    def _contact_counts(self, events: list[dict]) -> np.ndarray:
        """New contacts per robot this step (robot-robot counts for both, walls and obstacles
        for the robot), from the step's contact events."""
        ends = [(ev["a"], ev["b"]) for ev in events if ev["type"] == "contact"]
        if not ends:
            return np.zeros(self._n, np.int64)
        idx = np.array([self._id_index.get(x, -1) for pair in ends for x in pair], np.int64)
        idx = idx[(idx >= 0) & (idx < self._n)]
        return np.bincount(idx, minlength=self._n)[: self._n]

    def _goal_distance(self, pos: np.ndarray) -> np.ndarray:
        d = np.hypot(*(self._goal - pos[: self._n]).T)
        return np.where(self._has_goal, d, 0.0)

    def _observe(self, pos: np.ndarray, vel: np.ndarray) -> np.ndarray:
        """All robots' observations as one (n, 3 + 6K) array."""
        n, k = self._n, self.k
        heading = self._live.heading[:n]
        c, s = np.cos(heading), np.sin(heading)

        def to_own(v):                      # world -> each robot's frame; v is (n, ..., 2)
            cc = c.reshape((n,) + (1,) * (v.ndim - 2))
            ss = s.reshape((n,) + (1,) * (v.ndim - 2))
            return np.stack((cc * v[..., 0] + ss * v[..., 1], -ss * v[..., 0] + cc * v[..., 1]), -1)

        out = np.zeros((n, HEAD + (self._scanner.beams if self._scanner is not None else ROW * k)))
        out[:, 0:2] = to_own((self._goal - pos[:n]) * self._has_goal[:, None])
        out[:, 2] = np.hypot(vel[:n, 0], vel[:n, 1])
        m = len(pos)
        if self._scanner is not None:
            out[:, HEAD:] = self._scanner.ranges(self._live.t, pos, self._live.heading, np.arange(n))
        elif k and m > 1:
            rel = pos[None, :, :] - pos[:n, None, :]                   # (n, m, 2)
            rvel = vel[None, :, :] - vel[:n, None, :]
            centre = np.hypot(rel[..., 0], rel[..., 1])
            gap = centre - self._radius[None, :] - self._radius[:n, None]
            gap[np.arange(n), np.arange(n)] = np.inf
            if self._range is not None:
                gap[centre > self._range] = np.inf
            kk = min(k, m - 1)
            near = np.argpartition(gap, kk - 1, axis=1)[:, :kk] if kk < m else np.tile(np.arange(m), (n, 1))
            near.sort(axis=1)                                           # ties by body index
            row = np.arange(n)[:, None]
            order = np.argsort(gap[row, near], axis=1, kind="stable")
            near = near[row, order][:, :kk]
            present = np.isfinite(gap[row, near])
            rows = np.zeros((n, k, ROW))
            rows[:, :kk, 0] = present
            rows[:, :kk, 1:3] = to_own(rel[row, near])
            rows[:, :kk, 3:5] = to_own(rvel[row, near])
            rows[:, :kk, 5] = self._radius[near] + self._radius[:n, None]
            rows[:, :kk] *= present[..., None]
            out[:, HEAD:] = rows.reshape(n, k * ROW)
        space = self._obs_space
        return np.clip(out, space.low, space.high).astype(np.float32)

    def _info(self, k: int) -> dict[str, Any]:
        sim = self._live
        return {"t": sim.t, "step": sim.step_index, "contacts": int(self._contacts[k]),
                "distance_to_goal": float(self._dist[k]), "seed": self.episode_seed}


def parallel_env(scenario: Scenario | str | Path, **kwargs) -> CollisionCourseParallelEnv:
    """PettingZoo's customary constructor name."""
    return CollisionCourseParallelEnv(scenario, **kwargs)
