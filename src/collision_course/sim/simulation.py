"""The control loop: observe -> predict -> avoid -> steer -> physics substeps -> record.

Every robot is observed before any acts, so results never depend on list order. The loop does
no I/O: listeners (file writers, metrics, renderers) receive one `StepRecord` per step.
"""
from __future__ import annotations

import dataclasses
import gc
import math
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field
from typing import Any, Protocol, Union

import numpy as np
from pydantic import BaseModel

from ..errors import raise_plugin_failure
from ..registry import POLICIES, PREDICTORS, Registry
from ..scenario.schema import PluginSpec, Scenario
from .hysteresis import WarningHysteresis
from .keysets import member
from .kinematics import Kinematics
from .pairs import PairFilter
from .state import BodyTable, NeighbourCache, Observation
from .steering import Steering
from .tolerances import WHOLE_SLACK
from .types import ACTIONS, BuildContext, Command, Context, Forecast
from .walls import Walls, WallWarnings
from .world import WALL, Contact, World


@dataclass
class StepRecord:
    """One control step: the state it started from, what was predicted and decided, what happened."""

    step: int
    t: float                    # start of the step (observation time)
    pos: np.ndarray             # (N, 2) true positions at t
    vel: np.ndarray             # (N, 2) true velocities at t
    heading: np.ndarray         # (N,) rad: robots' commanded heading, obstacles' course
    command: Command            # robots' commands for this step
    forecast: Forecast
    flags: np.ndarray           # (n_robots,) maneuver flags
    done: np.ndarray            # (n_robots,) arrived robots
    events: list[dict] = field(default_factory=list)
    # The robots' goals in force during the step, so a listener needs no handle on steering:
    goal: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))   # (n_robots, 2); own position if none
    has_goal: np.ndarray = field(default_factory=lambda: np.empty(0, bool))  # (n_robots,) shared, read-only
    goal_tolerance: np.ndarray = field(default_factory=lambda: np.empty(0))  # (n_robots,) m, shared, read-only


class Listener(Protocol):
    def on_step(self, sim: Simulation, record: StepRecord) -> None: ...

    def on_finish(self, sim: Simulation, complete: bool) -> None: ...


def n_steps(duration: float, dt: float) -> int:
    """Control steps to cover the duration; at least one, even when duration < dt."""
    return max(1, math.ceil(duration / dt - WHOLE_SLACK))


def _t(x: float) -> float:
    """Event times rounded to a nanosecond: no 2.6300000000000003 in the logs."""
    return round(float(x), 9)


# A collaborator given to the Simulation: a `{kind, options}` spec resolved through the
# registry, a built plug-in, or a factory that builds one from the run's BuildContext (for a
# plug-in that needs the world, which exists only once the simulation does).
PluginArg = Union[PluginSpec, Any, Callable[[BuildContext], Any]]


class Simulation:
    """One run of a scenario, with its collaborators fixed at construction.

    `predictor` and `policy` default to the scenario's; each may be a `PluginSpec`, a built
    plug-in, or a factory `(BuildContext) -> plug-in`. `listeners` receive every StepRecord
    and the end of the run. Nothing is swapped from outside afterwards; the live viewer's
    plug-in keys go through `replace_plugins`, between steps.
    """

    def __init__(self, scenario: Scenario, *, predictor: PluginArg | None = None,
                 policy: PluginArg | None = None, listeners: Iterable[Listener] = (),
                 keep_events: bool = True, avoidance: PluginArg | None = None):
        if avoidance is not None:            # the scenario's field name, kept as an alias
            if policy is not None:
                raise TypeError("give policy= or avoidance=, not both")
            policy = avoidance
        self.scenario = scenario
        self.dt = scenario.world.dt
        self.table = BodyTable.from_scenario(scenario)
        self.nr = self.table.n_robots
        self.steering = Steering(scenario, self.dt)
        self.rng = np.random.default_rng(scenario.seed)
        obstacles = scenario.obstacles
        self.obstacle_heading = np.radians([o.heading for o in obstacles]).astype(float)
        self.obstacle_turn = np.radians([o.turn_rate for o in obstacles]).astype(float)
        self.obstacle_speed = np.array([o.speed for o in obstacles], dtype=float)
        pos0 = np.array([b.position for b in scenario.bodies()], dtype=float)
        self.done = self.steering.arrived(pos0[: self.nr])
        first = self.steering.preferred(pos0[: self.nr], self.done)
        self.kinematics = Kinematics(scenario)
        driven = self.kinematics.driven
        self.heading = np.where(driven, self.kinematics.heading, first.heading)
        self.world = World(scenario, np.vstack([self.kinematics.initial_velocity(first.velocity),
                                                self._obstacle_velocity()]),
                           heading=self.kinematics.heading if self.kinematics.active else None)
        self.context = BuildContext(self.table, scenario, self.world)
        self._set_predictor(predictor if predictor is not None else scenario.predictor)
        self._set_policy(policy if policy is not None else scenario.avoidance)
        self.walls = Walls.from_scenario(scenario)
        self.perception = _perception(scenario, self.table)
        self._track_events: list[dict] = []
        self._wall_warnings = WallWarnings(self.walls, self.table.n)
        self._listeners: tuple[Listener, ...] = tuple(listeners)
        self.keep_events = keep_events
        self.events: list[dict] = []
        self.step_index = 0
        self.n_steps = n_steps(scenario.world.duration, self.dt)
        self.neighbours = NeighbourCache()      # broad-phase pairs, reused across steps
        self._warn_keys = np.empty(0, np.int64)
        self._flags = np.zeros(self.nr, dtype=np.int8)
        self._initial_goals = [{"t": 0.0, "type": "goal_reached", "robot": self.table.ids[k]}
                               for k in np.flatnonzero(self.done)]

    def _set_predictor(self, arg: PluginArg) -> None:
        self._predictor = resolve(PREDICTORS, arg, self.context, "predict")
        self.predictor_spec = spec_of(arg, self._predictor)
        self._horizon = getattr(self._predictor.options, "horizon", None)
        self.pair_filter = PairFilter.for_predictor(getattr(self._predictor, "options", None), self.table)
        self.hysteresis = WarningHysteresis.for_predictor(getattr(self._predictor, "options", None), self.table)

    def _set_policy(self, arg: PluginArg) -> None:
        self._policy = resolve(POLICIES, arg, self.context, "adjust")
        self.avoidance_spec = spec_of(arg, self._policy)
        # arrived robots are braked, unless the policy goes on commanding them (base.Policy)
        self._brakes_parked = not getattr(self._policy, "commands_parked", False)

    # Read-only: collaborators are given at construction (or swapped by replace_plugins), so an
    # assignment from outside is an AttributeError, not a silent patch.
    @property
    def predictor(self) -> Any:
        return self._predictor

    @property
    def policy(self) -> Any:
        return self._policy

    @property
    def listeners(self) -> tuple[Listener, ...]:
        return self._listeners

    # --- public API -----------------------------------------------------------------------
    @property
    def t(self) -> float:
        return self.step_index * self.dt

    @property
    def finished(self) -> bool:
        return self.step_index >= self.n_steps

    def state(self) -> dict[str, Any]:
        """The true state now, as numpy arrays indexed like `ids`."""
        pos, vel = self.world.state()
        return {"t": self.t, "ids": list(self.table.ids), "pos": pos, "vel": vel,
                "heading": np.concatenate([self.heading, self.obstacle_heading]),
                "radius": self.table.radius.copy(), "done": self.done.copy()}

    def set_goals(self, robots: np.ndarray, goals: np.ndarray) -> None:
        """Send `robots` (indices) to new `goals` (k, 2) from the next step on; they are no
        longer done. For moving-goal studies (tools/soak.py), between steps."""
        robots = np.asarray(robots, dtype=np.int64)
        self.steering.goal[robots] = goals
        if not self.steering.has_goal[robots].all():   # records share has_goal: never edit it in place
            self.steering.has_goal = self.steering.has_goal.copy()
            self.steering.has_goal[robots] = True
        self.done[robots] = False

    def replace_plugins(self, predictor: PluginSpec | None = None,
                        avoidance: PluginSpec | None = None) -> None:
        """Swap the predictor or the policy between steps (the live viewer's p and a keys)."""
        if predictor is not None:
            self._set_predictor(predictor)
        if avoidance is not None:
            self._set_policy(avoidance)

    def run(self, steps: int | None = None, *, freeze_gc: bool = False) -> Simulation:
        """Run to the end (or `steps` more steps), then tell the listeners it is complete.

        `freeze_gc=True` keeps the collector off the set-up objects while the run lasts (see
        `frozen_gc`). It is a process-wide setting, so it is the
        application's choice: the CLI and the sweep's own worker processes opt in; a library
        caller's gc is left as it set it.
        """
        stop = self.n_steps if steps is None else min(self.n_steps, self.step_index + steps)
        with frozen_gc() if freeze_gc else nullcontext():
            while self.step_index < stop:
                self.step()
        if self.finished:
            self.finish(True)
        return self

    def finish(self, complete: bool) -> None:
        for listener in self._listeners:
            listener.on_finish(self, complete)

    def step(self) -> StepRecord:
        t, k = self.t, self.step_index
        pos, vel = self.world.state()
        obs = self._observe(t, k, pos, vel)
        forecast = self.hysteresis(t, self.pair_filter(self._call(self.predictor_spec.kind, k, t,
                                                                   self._predictor.predict, obs)))
        forecast = self._with_walls(obs, forecast)
        preferred = self.steering.preferred(pos[: self.nr], self.done, self.kinematics.heading)
        ctx = Context(self.table, self.done, self.dt, self.kinematics)
        command, flags = self._call(self.avoidance_spec.kind, k, t, self._policy.adjust,
                                    obs, preferred, forecast, ctx)
        braked = self.done if self._brakes_parked else np.zeros(self.nr, bool)
        kin = self.kinematics
        command = kin.limit(command, braked, self.dt)
        # a driven robot faces where its drive has turned it; an omni one where it was told to go
        self.heading = np.where(braked & ~kin.driven, self.heading, command.heading)
        events = self._initial_goals if k == 0 else []
        events = events + self._track_events + self._warning_events(t, forecast) + self._maneuver_events(t, flags)
        events += self._wall_warnings.events(_t(t), forecast, self.table.ids)
        velocity = np.vstack([command.velocity, self._obstacle_velocity()])
        contacts = self.world.step(velocity, t, self.heading if kin.active else None)
        events += [self._contact_event(c) for c in contacts]
        self.step_index += 1
        self.obstacle_heading = self.obstacle_heading + self.obstacle_turn * self.dt
        events += self._goal_events()
        st = self.steering
        record = StepRecord(k, t, pos, vel, np.concatenate([self.heading, self.obstacle_heading]),
                            command, forecast, flags, self.done.copy(), events,
                            st.goal.copy(), st.has_goal, st.tolerance)
        if self.keep_events:
            self.events.extend(events)
        for listener in self._listeners:
            listener.on_step(self, record)
        return record

    # --- the parts of a step --------------------------------------------------------------
    def _observe(self, t, k, pos, vel) -> Observation:
        s = self.scenario.sensing
        true_pos = pos
        if s.position_noise > 0:
            pos = pos + self.rng.normal(0.0, s.position_noise, pos.shape)
        if s.velocity_noise > 0:
            vel = vel + self.rng.normal(0.0, s.velocity_noise, vel.shape)
        obs = Observation(t, k, pos, vel, self.table, s.range, s.position_noise, s.velocity_noise,
                          neighbours=self.neighbours)
        if self.perception is None:
            return obs
        # lidar: the scans' picture (sim/lidar.py), scanned from where the robots truly are
        obs, self._track_events = self.perception.observe(obs, true_pos, self.heading)
        return obs

    def _obstacle_velocity(self) -> np.ndarray:
        h = self.obstacle_heading
        return self.obstacle_speed[:, None] * np.column_stack((np.cos(h), np.sin(h)))

    def _call(self, plugin: str, k: int, t: float, fn, *args):
        try:
            return fn(*args)
        except Exception as exc:  # a plug-in bug must name itself and the step
            raise_plugin_failure(plugin, k, t, exc)

    def _with_walls(self, obs: Observation, fc: Forecast) -> Forecast:
        """Robot-wall warnings (constant-velocity time to contact, walls.py) within the horizon.

        Added for every predictor with a horizon unless it reported walls itself; `none` predicts nothing.
        """
        horizon = self._horizon
        if not len(self.walls) or horizon is None or len(fc.wall_i) or self.predictor_spec.kind == "none":
            return fc
        i, w, ttc = self.walls.forecast(obs.pos, obs.vel, self.table.radius, horizon, self.nr)
        return dataclasses.replace(fc, wall_i=i, wall=w, wall_ttc=ttc)

    def _warning_events(self, t: float, fc: Forecast) -> list[dict]:
        """Pairs that started or stopped being warned: array work, then one dict per event."""
        n = self.table.n
        keys = fc.keys(n)
        order = np.argsort(keys, kind="stable")
        keys = keys[order]
        new = order[~member(keys, self._warn_keys)]
        gone = self._warn_keys[~member(self._warn_keys, keys)]
        ids, name, now = self.table.ids, fc.predictor, _t(t)
        out = [{"t": now, "type": "warning_end", "a": ids[a], "b": ids[b], "predictor": name}
               for a, b in zip((gone // n).tolist(), (gone % n).tolist())]
        out += [{"t": now, "type": "warning", "a": ids[a], "b": ids[b], "predictor": name,
                 "ttc": round(x, 6) if math.isfinite(x) else None}     # Python's round: exact decimal
                for a, b, x in zip(fc.i[new].tolist(), fc.j[new].tolist(), fc.ttc[new].tolist())]
        self._warn_keys = keys
        return out

    def _maneuver_events(self, t: float, flags: np.ndarray) -> list[dict]:
        """Maneuvers started (one event per flag bit) and ended (restore), robot by robot in
        index order, restore first: built from arrays, with no loop over robots."""
        flags = np.asarray(flags, dtype=np.int8)
        started = flags & ~self._flags
        ended = (self._flags != 0) & (flags == 0)
        self._flags = flags
        per_kind = [np.flatnonzero(ended)] + [np.flatnonzero(started & bit) for bit, _ in ACTIONS]
        if not sum(len(r) for r in per_kind):
            return []
        kind = np.concatenate([np.full(len(r), q) for q, r in enumerate(per_kind)])
        robot = np.concatenate(per_kind)
        order = np.lexsort((kind, robot))
        actions = ["restore"] + [a for _, a in ACTIONS]
        ids, now = self.table.ids, _t(t)
        return [{"t": now, "type": "maneuver", "robot": ids[r], "action": actions[q]}
                for r, q in zip(robot[order].tolist(), kind[order].tolist())]

    def _contact_event(self, c: Contact) -> dict:
        ev: dict[str, Any] = {"t": _t(c.t), "type": "contact_end" if c.end else "contact", "a": self.table.ids[c.a],
              "b": "wall" if c.b == WALL else self.table.ids[c.b],
              "point": [round(c.point[0], 6), round(c.point[1], 6)]}
        if c.b == WALL:
            ev["wall"] = c.wall
        return ev

    def _goal_events(self) -> list[dict]:
        pos, _ = self.world.state()
        arrived = self.steering.arrived(pos[: self.nr]) & ~self.done
        self.done = self.done | arrived
        return [{"t": _t(self.t), "type": "goal_reached", "robot": self.table.ids[r]}
                for r in np.flatnonzero(arrived)]


def _perception(scenario: Scenario, table: BodyTable):
    """The lidar pipeline for `sensing: {model: lidar}`, else None (ideal sensing)."""
    if scenario.sensing.model != "lidar":
        return None
    from .lidar import Perception
    return Perception.for_scenario(scenario, table)


@contextmanager
def frozen_gc() -> Iterator[None]:
    """Keep the collector off the set-up objects while a run lasts.

    pymunk's bodies, shapes and joints and the scenario's models never die during a run, yet
    every full collection rescans them (docs/performance.md has what that costs). They are
    unfrozen at the end, so a process that runs many simulations (a sweep worker) can still
    collect each finished one. (Freezing is cheap; no collection first, so run(steps=1) in a
    viewer loop costs nothing.)
    """
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


def resolve(registry: Registry[Any], arg: PluginArg, ctx: BuildContext, method: str) -> Any:
    """A built plug-in from a spec (looked up by kind), a built instance, or a factory."""
    if isinstance(arg, PluginSpec):
        return build_plugin(registry, arg, ctx)
    if hasattr(arg, method):
        return arg
    if callable(arg):
        return arg(ctx)
    raise TypeError(f"expected a PluginSpec, a {registry.kind} with {method}() or a factory, "
                    f"got {type(arg).__name__}")


def build_plugin(registry: Registry[Any], spec: PluginSpec, ctx: BuildContext) -> Any:
    """The plug-in `spec.kind` of `registry`, its options validated, built for this run."""
    cls = registry.get(spec.kind)
    return cls.build(cls.Options.model_validate(spec.options), ctx)


def spec_of(arg: PluginArg, plugin: Any) -> PluginSpec:
    """The `{kind, options}` a run reports (metrics.json, the viewer's title) for its plug-in."""
    if isinstance(arg, PluginSpec):
        return arg
    options = getattr(plugin, "options", None)
    dumped = options.model_dump() if isinstance(options, BaseModel) else {}
    return PluginSpec(kind=plugin.name, **{k: v for k, v in dumped.items() if k != "kind"})
