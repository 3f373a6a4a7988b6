"""What avoidance costs and buys, added to every run's metrics.json (a metrics extension).

Definitions (per robot with a goal unless said otherwise):
- robot_contacts: contact episodes between a robot and another robot or an obstacle (walls
  apart: robot_wall_contacts); contact_rate_per_robot_hour = robot_contacts / robot-hours.
- infeasible_obstacles: obstacles faster than every robot's top speed (no policy can be held to
  avoiding them), and infeasible_contacts: robot_contacts with those; the case is named rather
  than folded into the score.
- risk_ratio: robot_contacts / those of the passive twin (same scenario and seed, avoidance
  and predictor none), ACAS X's figure of merit. The twin is a second simulation, so it runs
  only when asked (`run --risk-ratio`; always in `compare`, whose own `none` run fills the
  cache); a run without avoidance is its own twin for free. Null when not computed or when
  the twin has no contacts (undefined), with risk_ratio_source saying which.
- success: every goal reached within the duration (null without goals).
- time_to_goal: the goal_reached time; straight = |goal - start| - goal tolerance (arrival
  is within the tolerance); nominal_time = straight / nominal speed; extra_time_ratio = time_to_goal /
  nominal_time - 1 (robots that never arrive are counted with the run's end as their time;
  null for a robot that starts on its goal, as one parked in a dead end, or whose trip is
  shorter than one control step at its nominal speed, since arrival is checked once a step).
- path_length_ratio: distance travelled until arrival (or the end) / straight.
- maneuvers_per_robot: maneuver events other than restore, over all robots.
- deadlocks: episodes of the deadlock rule of sim/liveness.py (the one the policies break):
  a robot with a goal, not arrived, getting less than DEADLOCK_FRACTION of its nominal speed
  x DEADLOCK_WINDOW closer to its goal over the last DEADLOCK_WINDOW s; deadlocked_robots
  counts robots with at least one, stuck_at_end those still deadlocked when the run ends.
- efficacy: mean over robots of (progress toward the goal / active time) / nominal speed.
"""
from __future__ import annotations

import hashlib
import math
from collections import OrderedDict

import numpy as np

from ..scenario.schema import PluginSpec
from ..sim.liveness import ProgressWindow, deadlock_rule_text
from ..sim.simulation import Simulation, StepRecord

TWIN_SOURCE = "passive twin: same scenario and seed, predictor and avoidance none"
TWIN_CACHE = 256           # passive-twin counts remembered per process (a sweep worker runs thousands)


class _Twins(OrderedDict):
    """A small LRU of passive-twin contact counts, keyed by a digest of the scenario, so a
    long-lived process (a sweep worker) does not keep every scenario it ever ran."""

    def __setitem__(self, key, value):
        super().__setitem__(key, value)
        self.move_to_end(key)
        while len(self) > TWIN_CACHE:
            self.popitem(last=False)

    def setdefault(self, key, default=None):
        if key not in self:
            self[key] = default
        return self[key]


_TWINS: dict[str, int] = _Twins()


def _twin_key(scenario) -> str:
    text = scenario.model_dump_json(exclude={"avoidance", "predictor"})
    return hashlib.sha256(text.encode()).hexdigest()


def robot_contacts_of(events, n_robots: int, index: dict) -> tuple[int, int]:
    """(robot-body contacts, robot-wall contacts) among contact events."""
    body = wall = 0
    for ev in events:
        if ev["type"] != "contact" or index.get(ev["a"], n_robots) >= n_robots:
            continue
        if ev["b"] == "wall":
            wall += 1
        else:
            body += 1
    return body, wall


class _ContactCounter:
    def __init__(self):
        self.contacts = 0

    def on_step(self, sim: Simulation, record: StepRecord) -> None:
        index = {i: k for k, i in enumerate(sim.table.ids)}
        self.contacts += robot_contacts_of(record.events, sim.nr, index)[0]

    def on_finish(self, sim: Simulation, complete: bool) -> None:
        pass


def passive_twin_contacts(scenario) -> int:
    """Robot contacts of the same scenario and seed with no prediction and no avoidance (cached)."""
    key = _twin_key(scenario)
    if key not in _TWINS:
        counter = _ContactCounter()
        Simulation(scenario, predictor=PluginSpec(kind="none"), avoidance=PluginSpec(kind="none"),
                   listeners=[counter], keep_events=False).run()
        _TWINS[key] = counter.contacts
    return _TWINS[key]


class AvoidanceMetrics:
    """Accumulates per-robot paths, arrival times, maneuvers and stalls step by step."""

    def __init__(self, *, risk_ratio: bool = False, **_run_options):
        self.started = False
        self.want_twin = risk_ratio
        self.twin: int | None = None
        self.twin_source = "not computed (run --risk-ratio to simulate the passive twin)"

    def _start(self, sim: Simulation, record: StepRecord) -> None:
        nr = sim.nr
        self.start = record.pos[:nr].copy()
        self.last = self.start.copy()
        self.goal = record.goal.copy()
        self.has_goal = record.has_goal.copy()
        self.nominal = sim.table.nominal_speed[:nr].copy()
        dist = np.hypot(*(self.goal - self.start).T)
        # arrival is within the goal tolerance, so the nominal path ends that far short of the goal
        self.straight = np.where(self.has_goal, np.maximum(dist - record.goal_tolerance, 0.0), np.nan)
        self.tolerance = record.goal_tolerance.copy()
        self.nominal_time = self.straight / np.maximum(self.nominal, 1e-12)
        self.path = np.zeros(nr)
        self.parked = record.done.copy()
        self.arrived_last = record.done.copy()
        self.t_goal = np.full(nr, np.nan)
        self.maneuvers = np.zeros(nr, np.int64)
        self.body = self.wall = 0
        self.window = ProgressWindow(nr, sim.dt, self.nominal)
        self.stuck = np.zeros(nr, bool)
        self.deadlocks = 0
        self.ever_stuck = np.zeros(nr, bool)
        self.index = {i: k for k, i in enumerate(sim.table.ids)}
        # obstacles faster than every robot can go: no policy can be held to avoiding them
        t = sim.table
        top = float(t.top_speed[:nr].max()) if nr else 0.0
        self.fast = {t.ids[k] for k in range(nr, t.n) if t.nominal_speed[k] > top}
        self.fast_contacts = 0
        self.started = True

    def on_step(self, sim: Simulation, record: StepRecord) -> None:
        if not self.started:
            self._start(sim, record)
        self._move(record.pos[: sim.nr], record.done)
        self._stalls(record.pos[: sim.nr], record.done)
        for ev in record.events:
            if ev["type"] == "goal_reached":
                self.t_goal[self.index[ev["robot"]]] = ev["t"]
            elif ev["type"] == "maneuver" and ev["action"] != "restore":
                self.maneuvers[self.index[ev["robot"]]] += 1
        body, wall = robot_contacts_of(record.events, sim.nr, self.index)
        if self.fast and body:
            self.fast_contacts += sum(1 for ev in record.events if ev["type"] == "contact"
                                      and ev["b"] in self.fast and self.index.get(ev["a"], sim.nr) < sim.nr)
        self.body += body
        self.wall += wall

    def _move(self, pos, done) -> None:
        """Add the leg since the last record, for robots that had not arrived before that leg.

        A record's `done` already includes arrivals at the end of its own step, whose leg shows
        up only in the next record: hence the flags of the record before the last one.
        """
        step = np.hypot(*(pos - self.last).T)
        self.path += np.where(self.parked, 0.0, step)
        self.last = pos.copy()
        self.parked, self.arrived_last = self.arrived_last, done.copy()

    def _stalls(self, pos, done) -> None:
        stuck = self.window.update(np.hypot(*(self.goal - pos).T), self.has_goal & ~done)
        self.deadlocks += int((stuck & ~self.stuck).sum())
        self.ever_stuck |= stuck
        self.stuck = stuck

    def on_finish(self, sim: Simulation, complete: bool) -> None:
        if not self.started:
            return
        st = sim.state()
        self._move(st["pos"][: sim.nr], st["done"])
        if complete and sim.avoidance_spec.kind == "none":
            self.twin = _TWINS.setdefault(_twin_key(sim.scenario), self.body)
            self.twin_source = "this run: no avoidance, so it is its own passive twin"
        elif complete and self.want_twin:
            self.twin = passive_twin_contacts(sim.scenario)
            self.twin_source = TWIN_SOURCE

    def metrics(self, sim: Simulation) -> dict:
        if not self.started:
            return {}
        return self._summary(sim) | {"per_robot": self._per_robot(sim)}

    def _times(self, sim: Simulation):
        end = sim.t
        t = np.where(np.isnan(self.t_goal), end, self.t_goal)
        # a robot that starts within its goal's tolerance has no trip to be late on: undefined.
        # Nor has one whose trip is shorter than a control step at its nominal speed: arrival
        # is checked once a step, so the ratio is only the step over that trip (a robot placed
        # 1.5 cm outside its tolerance arrived at the first step, "5.8 times late", and moved
        # its level's mean in pillar_forest seed 501 by 0.7)
        trip = self.nominal_time > sim.dt
        return t, np.where(trip, t / np.where(trip, self.nominal_time, 1.0) - 1.0, np.nan)

    def _summary(self, sim: Simulation) -> dict:
        g = self.has_goal
        t, extra = self._times(sim)
        robot_hours = sim.nr * max(sim.t, 1e-12) / 3600.0
        reached = ~np.isnan(self.t_goal) & g
        progress = self.straight + self.tolerance - np.hypot(*(self.goal - self.last).T)
        efficacy = progress / np.maximum(t, 1e-12) / np.maximum(self.nominal, 1e-12)
        top = g & (sim.table.priority[: sim.nr] == sim.table.priority[: sim.nr][g].max()) if g.any() else g
        return {
            "robot_contacts": self.body, "robot_wall_contacts": self.wall,
            "infeasible_obstacles": sorted(self.fast), "infeasible_contacts": self.fast_contacts,
            "contact_rate_per_robot_hour": self.body / robot_hours,
            "passive_twin_contacts": self.twin,
            "risk_ratio": (self.body / self.twin) if self.twin else None,
            "risk_ratio_source": self.twin_source,
            "success": bool(reached[g].all()) if g.any() else None,
            "goal_robots": int(g.sum()), "arrived": int(reached.sum()),
            "time_to_goal_mean": _mean(self.t_goal[reached]), "time_to_goal_max": _max(self.t_goal[reached]),
            "extra_time_ratio_mean": _mean(extra[g]), "extra_time_ratio_max": _max(extra[g]),
            "top_priority_extra_time_ratio": _max(extra[top]),
            "path_length_ratio_mean": _mean(self.path[g] / np.maximum(self.straight[g], 1e-12)),
            "maneuvers_per_robot": float(self.maneuvers.sum()) / sim.nr,
            "deadlocks": self.deadlocks, "deadlocked_robots": int(self.ever_stuck.sum()),
            "stuck_at_end": int(self.stuck.sum()), "deadlock_rule": deadlock_rule_text(),
            "efficacy": _mean(efficacy[g]),
        }

    def _per_robot(self, sim: Simulation) -> dict:
        t, extra = self._times(sim)
        out = {}
        for k in range(sim.nr):
            out[sim.table.ids[k]] = {
                "time_to_goal": _num(self.t_goal[k]),
                "nominal_time": _num(self.nominal_time[k]) if self.has_goal[k] else None,
                "extra_time_ratio": _num(extra[k]) if self.has_goal[k] else None,
                "path_length": round(float(self.path[k]), 6), "maneuvers": int(self.maneuvers[k]),
            }
        return out


def _num(x) -> float | None:
    return None if x is None or not math.isfinite(float(x)) else round(float(x), 6)


def _mean(a) -> float | None:
    a = np.asarray(a, float)
    a = a[np.isfinite(a)]
    return round(float(a.mean()), 6) if len(a) else None


def _max(a) -> float | None:
    a = np.asarray(a, float)
    a = a[np.isfinite(a)]
    return round(float(a.max()), 6) if len(a) else None

