"""A Gymnasium environment: one robot (the ego) driven by an agent, the rest by the scenario.

    import gymnasium as gym
    import collision_course.envs.gym_env  # registers CollisionCourse-v0
    env = gym.make("CollisionCourse-v0", scenario="scenarios/head_on.yaml", render_mode="rgb_array")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

The ego is one robot of the scenario. Every other robot keeps the scenario's predictor and
avoidance policy, obstacles move as they always do, and contacts are pymunk's (the project's
ground truth): the environment is the ordinary `Simulation` loop, stepped one control step per
`env.step`. The core loop is not changed. The ego is driven by building the Simulation with
`EgoOverride` as its policy: a `PolicyWrapper` (as Gymnasium's Wrapper is for envs) around the
scenario's policy, which calls it and then overwrites the ego's row of the `Command` with the
action (and its maneuver flag with 0). What the policy returns still goes
through `Kinematics.limit`, so a scenario's unicycle limits (max_turn_rate, max_accel) bind the
agent exactly as they bind every other robot.

Action, `Box(-1, 1, (2,), float32)`, clipped (a NaN counts as 0):

- `action[0]`: forward speed. `(a + 1) / 2` of the ego's top speed (the scenario's `max_speed`,
  default twice its nominal speed): -1 stops, +1 is full speed. Never backwards: a unicycle.
- `action[1]`: heading change rate, as a fraction of the ego's turn-rate limit (its
  `max_turn_rate`, or `turn_rate` given here, default 180 deg/s when the scenario sets none):
  the new heading is the previous commanded heading + `a * turn_rate * dt`. +1 turns left
  (counter-clockwise). A rate rather than an absolute heading because that is what a unicycle
  can do (the thesis's theta' = W with |W| <= max_turn_rate), and the kinematic limit then never
  has to cut the action.

A `diff_drive` or `ackermann` ego's action drives its wheels or its speed and steering instead
(envs/drive_actions.py, docs/kinematics.md); omni and unicycle egos keep the meaning above.

Observation, `Box(float32)` of length `3 + 6 K` (K = `neighbours`), in the ego frame (x along the
ego's commanded heading, y to its left), metres and m/s:

    [0:2]   goal - ego position
    [2]     ego speed (magnitude of its true velocity)
    then K rows of 6, nearest first (by surface gap, centre distance minus the radius sum):
    [present, dx, dy, dvx, dvy, radius_sum]
            present 1 for a body, 0 for padding (the row is then all zeros);
            dx, dy  its position relative to the ego; dvx, dvy its velocity relative to the ego;
            radius_sum  its radius + the ego's.

The box is finite (offsets within the world's diagonal, speeds within 4x the fastest body's top
speed) and observations are clipped to it; Gymnasium's checker warns on infinite bounds.

Neighbours are robots and obstacles (walls are not bodies: their contacts are penalised and
reported, but they are not observed). The state is the true one read from pymunk; a scenario's
`sensing.range` limits which bodies are seen (noise is not applied: wrap the env for that).
The K nearest come from one vectorised row of gaps and `np.argpartition`, O(N): the broad phase
answers all-pairs questions, and one query point needs no tree.

Reward per step: `progress_weight * (previous distance to goal - distance now)`
`- contact_penalty * (new contact events involving the ego: robots, obstacles and walls)`
`- time_penalty` (+ `goal_reward` on the step the goal is reached; 0 by default).
`terminated` when the ego's goal_reached event comes; `truncated` at the scenario's duration.

`reset(seed=s)` rebuilds the Simulation with the scenario's seed replaced by `s`, so the same
seed gives the same episode, observations and rewards. A scenario given as a path is
re-validated from its document with the new seed, as sweeps do, so a `generate:` scenario gets
a new layout for each seed; a `Scenario` object keeps its layout (`model_copy` with the seed).
`reset()` without a seed draws the scenario seed from the env's `np_random`.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..policies import Policy, PolicyWrapper
from ..registry import POLICIES
from ..scenario import read_yaml, scenario_from_data
from ..scenario.schema import Scenario
from ..sim.simulation import Listener, Simulation, StepRecord, build_plugin
from ..sim.types import BuildContext, Command, Context
from .drive_actions import DriveActions
from .scan import ScanObserver, check_observation

if TYPE_CHECKING:                  # drawing is imported on first render: pygame is heavy
    from ..render.pygame_canvas import PygameCanvas
    from ..render.scene import History

ENV_ID = "CollisionCourse-v0"
ROW = 6                         # present, dx, dy, dvx, dvy, radius_sum
HEAD = 3                        # goal dx, goal dy, speed
MAX_SEED = 2**63 - 1            # the schema's limit on `seed`


class EgoOverride(PolicyWrapper):
    """The scenario's policy for everyone, then the agent's command for the ego.

    The ego's preferred command is replaced by the agent's before the inner policy runs, so a
    policy that reasons about what each robot wants sees what the ego really wants. The inner
    policy still sees the ego as a body in its observation, so the other robots avoid it (a
    reciprocal policy such as ORCA assumes the ego takes half the avoidance; it does not).
    """

    def __init__(self, inner: Policy, ego: int):
        super().__init__(inner)
        self.ego = ego
        self.command: tuple[float, float] | None = None     # (heading rad, speed m/s) of this step

    def adjust(self, obs, preferred: Command, forecast, ctx: Context):
        if self.command is not None:
            preferred = preferred.copy()
            preferred.heading[self.ego], preferred.speed[self.ego] = self.command
        command, flags = self.policy.adjust(obs, preferred, forecast, ctx)
        command = command.copy()
        flags = np.array(flags, dtype=np.int8, copy=True)
        if self.command is not None:
            command.heading[self.ego], command.speed[self.ego] = self.command
        flags[self.ego] = 0
        return command, flags


class CollisionCourseEnv(gym.Env):
    """One robot of a collision-course scenario as a Gymnasium agent (see the module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, scenario: Scenario | str | Path, ego: str | int = 0, neighbours: int = 6,
                 render_mode: str | None = None, *, progress_weight: float = 1.0,
                 contact_penalty: float = 1.0, time_penalty: float = 0.01, goal_reward: float = 0.0,
                 turn_rate: float = 180.0, render_size: tuple[int, int] = (480, 480),
                 listeners: Sequence[Listener] = (), observation: str = "state"):
        """`listeners` are handed to every episode's Simulation (each sees all StepRecords);
        `observation: scan` observes the ego's lidar ranges instead of its neighbours (scan.py)."""
        self._listeners = tuple(listeners)
        self.observation = check_observation(observation)
        if isinstance(scenario, Scenario):
            self._data, self._src, self._node, base = None, "<scenario>", None, scenario
        else:
            self._data, self._node, self._src = read_yaml(scenario)
            base = scenario_from_data(self._data, self._src, self._node)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r}: expected None or one of "
                             f"{self.metadata['render_modes']}")
        if int(neighbours) < 0:
            raise ValueError(f"neighbours {neighbours}: must be 0 or more")
        self._base = base
        self.ego_index = self._ego_index(base, ego)
        self.ego_id = base.robots[self.ego_index].id
        self._check_ego(base)
        self.k = int(neighbours)
        self.render_mode = render_mode
        self.render_size = (int(render_size[0]), int(render_size[1]))
        self.progress_weight, self.contact_penalty = float(progress_weight), float(contact_penalty)
        self.time_penalty, self.goal_reward = float(time_penalty), float(goal_reward)
        self._default_turn_rate = float(turn_rate)
        self.metadata = {**self.metadata, "render_fps": 1.0 / base.world.dt}
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = self._space(base)
        self.sim: Simulation | None = None
        self._canvas: PygameCanvas | None = None
        self._history: History | None = None
        self._view: Any = None

    # --- set-up ---------------------------------------------------------------------------
    @staticmethod
    def _ego_index(sc: Scenario, ego: str | int) -> int:
        ids = [r.id for r in sc.robots]
        if isinstance(ego, str):
            if ego not in ids:
                raise ValueError(f"ego {ego!r}: no such robot (robots: {', '.join(ids)})")
            return ids.index(ego)
        k = int(ego)
        if not 0 <= k < len(ids):
            raise ValueError(f"ego {ego}: expected a robot index 0..{len(ids) - 1} or a robot id")
        return k

    def _space(self, sc: Scenario) -> spaces.Box:
        """Finite bounds (Gymnasium's checker warns on infinite ones), from the scenario.

        Offsets stay within the world's diagonal; speeds within 4x the fastest body's top speed
        (twice the largest closing speed: headroom for a push in a physical contact).
        Observations are clipped to the box, so the bound is a promise, not a hope.
        """
        xmin, ymin, xmax, ymax = sc.world.bounds
        span = math.hypot(xmax - xmin, ymax - ymin)
        vmax = 4.0 * max([r.top_speed for r in sc.robots] + [o.speed for o in sc.obstacles])
        rmax = 2.0 * max(b.radius for b in sc.bodies())
        head = [span, span, vmax]
        if self.observation == "scan":
            return ScanObserver.space(sc, head)
        row = [1.0, span, span, vmax, vmax, rmax]
        high = np.array(head + row * self.k, np.float32)
        low = -high
        low[2] = 0.0                                        # speed
        low[HEAD::ROW] = 0.0                                # present
        low[HEAD + 5::ROW] = 0.0                            # radius sum
        return spaces.Box(low, high, dtype=np.float32)

    def _check_ego(self, sc: Scenario) -> None:
        if self.ego_index >= len(sc.robots) or sc.robots[self.ego_index].id != self.ego_id:
            raise ValueError(f"ego {self.ego_id!r} is not robot {self.ego_index} of this seed's scenario")
        robot = sc.robots[self.ego_index]
        if robot.goal is None:
            raise ValueError(f"ego {robot.id!r} has no goal: the reward is progress toward it")
        tol = robot.goal_tolerance or robot.radius
        if math.dist(robot.position, robot.goal) <= tol:
            raise ValueError(f"ego {robot.id!r} starts on its goal")

    def _scenario(self, seed: int) -> Scenario:
        if self._data is None:
            return self._base.model_copy(update={"seed": seed})
        sc = scenario_from_data(dict(self._data, seed=seed), self._src, self._node)
        self._check_ego(sc)
        return sc

    # --- the Gymnasium API ----------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None and not 0 <= int(seed) <= MAX_SEED:
            raise ValueError(f"seed {seed}: must be 0..{MAX_SEED}")
        episode_seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2**31))
        sc = self._scenario(episode_seed)
        ego = self.ego_index

        def ego_override(ctx: BuildContext) -> EgoOverride:
            return EgoOverride(build_plugin(POLICIES, sc.avoidance, ctx), ego)

        self.sim = sim = Simulation(sc, policy=ego_override, listeners=self._listeners, keep_events=False)
        self._policy = sim.policy
        robot = sc.robots[self.ego_index]
        self._goal = np.array(robot.goal, float)
        self._top_speed = float(sim.table.top_speed[self.ego_index])
        self._drive_actions = DriveActions(sc, sim.table.top_speed)
        self._turn_rate = math.radians(robot.max_turn_rate if robot.max_turn_rate is not None
                                       else self._default_turn_rate)
        self._range = sc.sensing.range
        self._scanner = ScanObserver(sc, sim.table.radius, sim.nr) if self.observation == "scan" else None
        self.episode_seed = episode_seed
        self._contacts = 0
        self._done = False
        self._record: StepRecord | None = None
        pos, vel = sim.world.state()
        self._dist = self._goal_distance(pos)
        self._min_sep = self._ego_gap(pos)
        self._history = None
        if self.render_mode == "rgb_array":
            self._start_render()
        return self._observe(pos, vel), self._info(pos, [])

    def step(self, action):
        if self.sim is None or self._done:
            raise gym.error.ResetNeeded("call reset() before step() (and after an episode ends)")
        sim, e = self.sim, self.ego_index
        a = np.nan_to_num(np.asarray(action, dtype=np.float64).reshape(2), nan=0.0)
        a = np.clip(a, -1.0, 1.0)
        speed = (a[0] + 1.0) / 2.0 * self._top_speed
        heading = float(sim.heading[e]) + a[1] * self._turn_rate * sim.dt
        heading = (heading + math.pi) % (2 * math.pi) - math.pi
        self._policy.command = (heading, float(speed))
        self._drive_actions.direct(sim.kinematics, np.array([e]), a.reshape(1, 2))
        record = sim.step()
        self._record = record
        if self._history is not None:
            self._history.observe(record)
        mine = [ev for ev in record.events if self._involves(ev)]
        contacts = sum(ev["type"] == "contact" for ev in mine)
        arrived = any(ev["type"] == "goal_reached" for ev in mine)
        self._contacts += contacts
        pos, vel = sim.world.state()
        dist = self._goal_distance(pos)
        parts = {"progress": self.progress_weight * (self._dist - dist),
                 "contact": -self.contact_penalty * contacts if contacts else 0.0,
                 "time": -self.time_penalty,
                 "goal": self.goal_reward if arrived else 0.0}
        reward = float(sum(parts.values()))
        self._dist = dist
        self._min_sep = min(self._min_sep, self._ego_gap(pos))
        terminated = bool(arrived)
        truncated = bool(sim.finished and not terminated)
        self._done = terminated or truncated
        info = self._info(pos, mine)
        info["reward_parts"] = parts
        return self._observe(pos, vel), reward, terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self.sim is None or self._history is None or self._canvas is None:
            raise gym.error.ResetNeeded("call reset() before render()")
        import pygame

        from ..render.draw import draw_frame

        frame = self._history.state_frame(self.sim)
        if self._record is not None:       # the warnings and maneuvers of the last step
            fc = self._record.forecast
            frame = dataclasses.replace(frame, warn_i=fc.i, warn_j=fc.j, warn_ttc=fc.ttc,
                                        flags=np.asarray(self._record.flags))
        self._view = draw_frame(self._canvas, frame, self._view, self._layers)
        return np.ascontiguousarray(pygame.surfarray.array3d(self._canvas.surface).transpose(1, 0, 2))

    def close(self):
        self._canvas = self._view = self._history = None
        super().close()

    # --- parts ----------------------------------------------------------------------------
    @property
    def _running(self) -> Simulation:
        """The episode's simulation; reset() makes one."""
        if self.sim is None:
            raise gym.error.ResetNeeded("call reset() first")
        return self.sim

    def _start_render(self) -> None:
        """The same pieces as `run --gif` (render/output.py): a History, a pygame canvas, draw_frame."""
        from ..render.draw import Layers
        from ..render.pygame_canvas import PygameCanvas, new_surface
        from ..render.scene import Facts, History

        self._history = History(Facts.from_sim(self._running))
        if self._canvas is None or self._canvas.size != self.render_size:
            self._canvas = PygameCanvas(new_surface(self.render_size))
        self._layers = Layers(selected=self.ego_index)
        self._view = None

    def _involves(self, ev: dict) -> bool:
        me = self.ego_id
        return ev.get("a") == me or ev.get("b") == me or ev.get("robot") == me

    def _goal_distance(self, pos: np.ndarray) -> float:
        return float(np.hypot(*(self._goal - pos[self.ego_index])))

    def _ego_gap(self, pos: np.ndarray) -> float:
        """Smallest surface gap between the ego and any other body now (inf when alone)."""
        e, r = self.ego_index, self._running.table.radius
        d = np.hypot(*(pos - pos[e]).T) - r - r[e]
        d[e] = np.inf
        return float(d.min()) if len(d) > 1 else math.inf

    def _observe(self, pos: np.ndarray, vel: np.ndarray) -> np.ndarray:
        e, sim = self.ego_index, self._running
        c, s = math.cos(sim.heading[e]), math.sin(sim.heading[e])
        rot = np.array([[c, s], [-s, c]])                     # world -> ego frame
        if self._scanner is not None:
            ranges = self._scanner.ranges(sim.t, pos, sim.heading, np.array([e]))[0]
            return self._clip(np.concatenate(([*(rot @ (self._goal - pos[e])), math.hypot(*vel[e])], ranges)))
        out = np.zeros(HEAD + ROW * self.k, np.float32)
        out[0:2] = rot @ (self._goal - pos[e])
        out[2] = math.hypot(*vel[e])
        if self.k == 0 or len(pos) < 2:
            return self._clip(out)
        radius = sim.table.radius
        rel, rvel = pos - pos[e], vel - vel[e]
        centre = np.hypot(rel[:, 0], rel[:, 1])
        gap = centre - radius - radius[e]
        gap[e] = np.inf
        if self._range is not None:
            gap[centre > self._range] = np.inf
        k = min(self.k, len(gap) - 1)
        near = np.argpartition(gap, k - 1)[:k] if k < len(gap) else np.arange(len(gap))
        near = near[np.lexsort((near, gap[near]))]            # nearest first, ties by index
        near = near[np.isfinite(gap[near])][:k]
        rows = np.zeros((self.k, ROW))
        m = len(near)
        rows[:m, 0] = 1.0
        rows[:m, 1:3] = rel[near] @ rot.T
        rows[:m, 3:5] = rvel[near] @ rot.T
        rows[:m, 5] = radius[near] + radius[e]
        out[HEAD:] = rows.ravel()
        return self._clip(out)

    def _clip(self, out: np.ndarray) -> np.ndarray:
        space = self.observation_space
        assert isinstance(space, spaces.Box)
        return np.clip(out, space.low, space.high).astype(np.float32, copy=False)

    def _info(self, pos: np.ndarray, events: list[dict]) -> dict[str, Any]:
        sim = self._running
        return {"t": sim.t, "step": sim.step_index, "contacts": self._contacts,
                "distance_to_goal": self._dist, "min_separation": self._min_sep,
                "events": events, "seed": self.episode_seed}


if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="collision_course.envs.gym_env:CollisionCourseEnv")
