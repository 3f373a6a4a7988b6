"""`collision-course measure`: how well each predictor predicts, scored on pymunk's contacts.

One passive run per seed (avoidance none, physics as the scenario says). Every requested
predictor at every horizon watches that same run: the simulation is built with a fan-out as
its predictor, which hands each step's observation (sensing applied once, so all see the same
noise) to every watcher and warns nothing itself. Each watcher is its own predictor instance,
so estimated velocities, LOS memory and the broad-phase cache stay private to it, and its
predict() is timed alone. Warnings and contacts are then matched pair by pair (scoring.py).

With several seeds the scenario document is re-loaded with seed + k, so generated scenarios
generate new robots and sensing draws new noise; results are pooled and given 95% intervals.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import PluginError, ScenarioError, UserError, raise_plugin_failure
from ..registry import PREDICTORS, UnknownName
from ..scenario.loader import read_yaml, scenario_from_data, validate_model
from ..scenario.schema import PluginSpec
from ..sim.hysteresis import Hysteresis, ThresholdLatch, WarningHysteresis
from ..sim.keysets import member
from ..sim.pairs import PairFilter
from ..sim.simulation import Simulation
from ..sim.state import BodyTable, NeighbourCache
from ..sim.types import BuildContext, Forecast
from .scoring import ContactTracker, Episode, EpisodeTracker, aggregate, score
from .visibility import RangeVisibility, contact_rows, summary

DEFAULT_PREDICTORS = "los,cpa,cone,rollout"
DEFAULT_HORIZONS = "1,2,3,5"


VELOCITIES = ("measured", "estimated", "tracked")
# thresholds swept for predictors that warn on a score (collision_probability's p_on)
SWEEP_LEVELS = (0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99)


@dataclass(frozen=True)
class Entry:
    """One requested predictor: `kind[:velocity][:option=value...]` on the command line,
    e.g. `cpa:estimated`, `cpa:tracked:hold=0.5:confirm=2`, `collision_probability:p_on=0.4`."""

    label: str
    kind: str
    velocity: str | None = None
    options: tuple[tuple[str, Any], ...] = ()


def _value(text: str) -> Any:
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return {"true": True, "false": False}.get(text.lower(), text)


def parse_predictors(text: str) -> list[Entry]:
    out = []
    for item in [s.strip() for s in text.split(",") if s.strip()]:
        kind, *parts = item.split(":")
        if kind not in PREDICTORS:
            raise UserError(f"--predictors: {UnknownName('predictor', kind, PREDICTORS.names())}")
        vel: str | None = None
        opts: list[tuple[str, Any]] = []
        for part in parts:
            if part in VELOCITIES and vel is None and not opts:
                vel = part
            elif "=" in part and part.split("=", 1)[0] and part.split("=", 1)[1]:
                key, value = part.split("=", 1)
                opts.append((key, _value(value)))
            else:
                raise UserError(f"--predictors: {item!r}: expected {kind}[:measured|:estimated|:tracked]"
                                f"[:option=value...], got {part!r}")
        out.append(Entry(item, kind, vel, tuple(opts)))
    if not out:
        raise UserError("--predictors: expected a comma-separated list such as los,cpa")
    if len({e.label for e in out}) < len(out):
        raise UserError("--predictors: a predictor is listed twice")
    return out


def parse_horizons(text: str) -> list[float]:
    try:
        hs = [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise UserError(f"--horizons: expected comma-separated seconds such as 1,2,3, got {text!r}") from None
    if not hs or any(not (h > 0 and h < 1e6) for h in hs):
        raise UserError(f"--horizons: every horizon must be a positive number of seconds, got {text!r}")
    return sorted(set(hs))


class Watcher:
    """One predictor instance at one horizon, watching the passive run."""

    def __init__(self, entry: Entry, horizon: float, base_options: dict, ctx: BuildContext,
                 sensing: str | None = None):
        cls = PREDICTORS.get(entry.kind)
        self.sensing = sensing            # None: the scenario's own observation
        opts = dict(base_options) | {"horizon": horizon}
        for name, value in entry.options:            # `tracking.accel=0.5` sets a nested option
            head, _, rest = name.partition(".")
            if rest:
                opts[head] = dict(opts.get(head) or {}) | {rest: value}
            else:
                opts[name] = value
        if entry.velocity:
            opts["velocity"] = entry.velocity
        try:
            # worded as a scenario file's options are ("did you mean 'hold'?"), one line
            options = validate_model(cls.Options, opts, f"--predictors {entry.label}")
        except ScenarioError as exc:
            first = exc.problems[0]         # without the "validate lists them" of a file
            raise UserError(f"--predictors {entry.label} (at horizon {horizon:g}): {first.path or 'options'}: "
                            f"{first.message}") from None
        self.entry, self.horizon, self.n = entry, horizon, ctx.table.n
        self.options = options
        self.predictor = cls.build(options, ctx)
        self.pairs = PairFilter.for_predictor(options, ctx.table)
        self.hysteresis = WarningHysteresis.for_predictor(options, ctx.table)
        self.tracker = EpisodeTracker()
        self.cache = NeighbourCache()
        self.seconds = 0.0
        self.steps = 0
        self.sweep = SweepLevel.for_options(options, self.n) if hasattr(self.predictor, "scores") else []

    def watch(self, obs) -> None:
        mine = replace(obs, _tree=None, neighbours=self.cache)
        t0 = time.perf_counter()
        fc = self.hysteresis(obs.t, self.pairs(self.predictor.predict(mine)))
        self.seconds += time.perf_counter() - t0
        self.steps += 1
        self.tracker.update(obs.t, fc.keys(self.n))
        if self.sweep:
            keys, value, ttc = self.predictor.scores()
            if self.pairs.active:
                keep = member(keys, self.pairs.keys)
                keys, value, ttc = keys[keep], value[keep], ttc[keep]
            for level in self.sweep:
                level.update(obs.t, keys, value, ttc)


class SweepLevel:
    """The predictor's warnings had its threshold been `level` (same draws, same tracks):
    a point of the operating curve, computed in the same run from the per-pair scores."""

    def __init__(self, level: float, off: float, n: int, hold: float, confirm: int):
        self.level = level
        self.latch = ThresholdLatch(level, off)
        self.hysteresis = Hysteresis(n, hold, confirm) if hold > 0 or confirm > 1 else None
        self.tracker = EpisodeTracker()

    @classmethod
    def for_options(cls, options, n: int) -> list[SweepLevel]:
        on, off = options.p_on, options.p_off
        return [cls(x, x * off / on, n, options.hold, options.confirm)
                for x in sorted(set(SWEEP_LEVELS) | {on})]

    def update(self, t, keys, value, ttc) -> None:
        warned = self.latch.update(keys, value)
        k = keys[warned]
        if self.hysteresis is not None:
            k, _ = self.hysteresis.update(t, k, ttc[warned])
        self.tracker.update(t, k)


class FanOut:
    """The passive run's predictor: every watcher sees the observation, none steers.

    It reports itself as `none` with `none`'s options, so the run adds no wall warnings and
    its metrics name no predictor. With `--sensing ideal,lidar` the run's own observation is
    the ideal one and the fan-out makes the lidar picture of the same step beside it (the
    scans from the world's true state, oriented along each robot's velocity), so both are
    scored on the very same contacts. It also records what each sensing model let each robot
    see (visibility.py).
    """

    name = "none"

    def __init__(self, watchers: list[Watcher], ctx: BuildContext | None = None,
                 lidar_settings: dict | None = None):
        self.watchers = watchers
        self.options = PREDICTORS.get("none").Options()
        self.world = ctx.world if ctx is not None else None
        self.perception = None
        self.ideal_view = None
        if ctx is not None and any(w.sensing == "lidar" for w in watchers):
            from ..sim.lidar import Perception
            self.perception = Perception.for_scenario(ctx.scenario, ctx.table, lidar_settings)
            self.perception.record_visibility = True
        if ctx is not None:
            s = ctx.scenario.sensing
            self.ideal_view = RangeVisibility(ctx.table.n, ctx.table.n_robots, s.range)

    def predict(self, obs) -> Forecast:
        views = {None: obs, "ideal": obs}
        if self.ideal_view is not None and obs.visible is None:
            self.ideal_view.update(obs)
        if self.perception is not None and self.world is not None:
            pos, vel = self.world.state()
            heading = np.arctan2(vel[:, 1], vel[:, 0])
            views["lidar"], _ = self.perception.observe(obs, pos, heading)
        for w in self.watchers:
            try:
                w.watch(views[w.sensing])
            except Exception as exc:  # name the watcher, not the fan-out's "none"
                raise_plugin_failure(f"{w.entry.label} (horizon {w.horizon:g} s)", obs.step, obs.t, exc)
        return Forecast.empty(self.name)


class ContactListener:
    def __init__(self, tracker: ContactTracker):
        self.tracker = tracker

    def on_step(self, sim, record) -> None:
        self.tracker.on_events(record.events)

    def on_finish(self, sim, complete: bool) -> None:
        pass


@dataclass
class SeedRun:
    """What one seed's passive run gave: per watcher a score, plus raw episodes for the plots."""

    seed: int
    robots: int
    ids: tuple[str, ...]
    t_end: float
    contacts: list[Episode]
    results: list[dict] = field(default_factory=list)
    episodes: dict[tuple[str, float], list[Episode]] = field(default_factory=dict)
    errors: dict[tuple[str, float], dict[int, int]] = field(default_factory=dict)
    sweeps: dict[tuple[str, float], list[dict]] = field(default_factory=dict)


def base_options(sc, kind: str) -> dict:
    """The scenario's own options for this kind (e.g. los range), without horizon/velocity."""
    if sc.predictor.kind != kind:
        return {}
    return {k: v for k, v in sc.predictor.options.items() if k not in ("horizon", "velocity")}


def run_seed(data: dict, src: str, seed: int, entries: list[Entry], horizons: list[float],
             min_lead: float | None, freeze_gc: bool = False, sensings: list[str] | None = None) -> SeedRun:
    sc = scenario_from_data(dict(data, seed=seed), src)
    lidar_settings = sc.sensing.lidar()
    if sensings:      # the run observes ideally; the fan-out adds the lidar picture beside it
        ideal = {k: v for k, v in sc.sensing.model_dump().items() if k in ("range", "position_noise", "velocity_noise")}
        sc = scenario_from_data(dict(data, seed=seed, sensing=ideal), src)
    watchers: list[Watcher] = []

    def fan_out(ctx: BuildContext) -> FanOut:
        """Built by the simulation, so the watchers get its world (rollout forks it)."""
        for s in (sensings or [None]):  # type: ignore[list-item]
            watchers.extend(Watcher(e, h, base_options(sc, e.kind), ctx, s) for e in entries for h in horizons)
        return FanOut(watchers, ctx, lidar_settings)

    table = BodyTable.from_scenario(sc)
    contacts = ContactTracker(table.ids, table.n_robots)
    sim = Simulation(sc, predictor=fan_out, policy=PluginSpec(kind="none"),
                     listeners=[ContactListener(contacts)], keep_events=False)
    if sim.perception is not None:
        sim.perception.record_visibility = True      # the scenario's own lidar: when each saw each
    try:
        sim.run(freeze_gc=freeze_gc)
    except PluginError as exc:
        # the simulation wraps what FanOut raised in its own PluginError("none", ...)
        raise (exc.cause if isinstance(exc.cause, PluginError) else exc) from None
    lead = sim.dt if min_lead is None else min_lead
    out = SeedRun(seed, sim.nr, sim.table.ids, sim.t, contacts.finish())
    fan = sim.predictor
    for w in watchers:
        eps = w.tracker.finish()
        s = score(eps, out.contacts, horizon=w.horizon, min_lead=lead, t_end=sim.t, n_robots=sim.nr)
        label = w.entry.label if w.sensing is None else f"{w.entry.label}@{w.sensing}"
        key = (label, w.horizon)
        out.episodes[key], out.errors[key] = eps, s.errors_by_pair
        see = _seer(fan, sim, w.sensing)
        rows = contact_rows(out.contacts, eps, see, sim.table.n, sim.nr, w.horizon, lead, sim.table.ids)
        out.results.append({"predictor": label, "horizon": w.horizon, **s.as_dict(),
                            "cost_ms_per_step": 1000.0 * w.seconds / max(w.steps, 1),
                            "contacts_seen": rows})
        if w.sweep:
            out.sweeps[key] = [{"threshold": lv.level, "operating": lv.level == w.options.p_on,
                                **score(lv.tracker.finish(), out.contacts, horizon=w.horizon, min_lead=lead,
                                        t_end=sim.t, n_robots=sim.nr).as_dict()} for lv in w.sweep]
    return out


def _seer(fan: FanOut, sim: Simulation, sensing: str | None):
    """first_visible(robot, body) of the sensing a watcher saw."""
    if sensing == "lidar" and fan.perception is not None:
        return fan.perception.first_visible
    if sensing is None and sim.perception is not None:
        return sim.perception.first_visible
    return fan.ideal_view.first_visible if fan.ideal_view is not None else (lambda r, b: 0.0)


def parse_sensings(text: str | None) -> list[str] | None:
    if not text:
        return None
    out = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in out if s not in ("ideal", "lidar")]
    if bad or not out or len(set(out)) < len(out):
        raise UserError(f"--sensing: expected a comma list of ideal and/or lidar, got {text!r}")
    return out


def measure(path: str | Path, entries: list[Entry], horizons: list[float], seeds: int = 1,
            min_lead: float | None = None,
            on_seed: Callable[[dict], None] | None = None,
            freeze_gc: bool = False, sensings: list[str] | None = None) -> tuple[dict, list[SeedRun]]:
    """Run and score; returns the report (measure.json's content) and the raw seed runs.

    `on_seed` receives the report over the seeds done so far after each seed (the CLI keeps
    a partial measure.json with it, so an interrupt loses at most the seed in progress).
    `freeze_gc` is passed to every `Simulation.run` (the CLI opts in).
    """
    data, node, src = read_yaml(path)
    first = scenario_from_data(data, src, node)        # full validation, with line numbers
    base = first.seed
    runs = []
    for k in range(seeds):
        runs.append(run_seed(data, src, base + k, entries, horizons, min_lead, freeze_gc, sensings))
        if on_seed is not None:
            on_seed(report_of(first, path, entries, horizons, runs, min_lead, sensings))
    return report_of(first, path, entries, horizons, runs, min_lead, sensings), runs


def labelled(entries: list[Entry], sensings: list[str] | None) -> list[Entry]:
    """The entries as the report names them: `cpa@lidar` beside `cpa@ideal` with --sensing."""
    if not sensings:
        return entries
    return [replace(e, label=f"{e.label}@{s}") for s in sensings for e in entries]


def report_of(first, path, entries: list[Entry], horizons: list[float], runs: list[SeedRun],
              min_lead: float | None, sensings: list[str] | None = None) -> dict:
    """measure.json's content for the seed runs given."""
    entries = labelled(entries, sensings)
    lead = first.world.dt if min_lead is None else min_lead
    report: dict[str, Any] = {
        "scenario": first.name, "source": str(path), "seeds": [r.seed for r in runs],
        "robots": [r.robots for r in runs], "duration": first.world.duration, "min_lead": lead,
        "predictors": [e.label for e in entries], "horizons": horizons,
        "contacts_per_seed": [len(r.contacts) for r in runs], "results": []}
    for e in entries:
        for h in horizons:
            per_seed = [next(x for x in r.results if x["predictor"] == e.label and x["horizon"] == h)
                        for r in runs]
            agg = aggregate(per_seed)
            agg["cost_ms_per_step"] = sum(s["cost_ms_per_step"] for s in per_seed) / len(per_seed)
            agg["warnings_per_robot_minute"] = agg["intervals"]["warnings_per_robot_minute"]["mean"]
            rows = [dict(c, seed=r.seed) for r, s in zip(runs, per_seed) for c in s["contacts_seen"]]
            report["results"].append({"predictor": e.label, "horizon": h, **agg, **summary(rows),
                                      "lead_times": sorted(x for s in per_seed for x in s["lead_times"]),
                                      "contacts_seen": rows,
                                      "per_seed": [{k: v for k, v in s.items()
                                                    if k not in ("lead_times", "lead_first_times", "contacts_seen")}
                                                   for s in per_seed]})
    report["curves"] = curves_of(first, entries, horizons, runs)
    return report


CURVE_FIELDS = ("caught", "missed", "false_alarms", "precision", "recall", "lead_median",
                "lead_first_median", "warnings_per_robot_minute")


def _point(per_seed: list[dict]) -> dict:
    agg = aggregate(per_seed)
    out = {k: agg[k] for k in CURVE_FIELDS if k in agg}
    out["warnings_per_robot_minute"] = agg["intervals"]["warnings_per_robot_minute"]["mean"]
    if all("contacts_seen" in s for s in per_seed):
        out["recall_at_lead"] = summary([c for s in per_seed for c in s["contacts_seen"]])["recall_at_lead"]
    return out


def curves_of(first, entries: list[Entry], horizons: list[float], runs: list[SeedRun]) -> list[dict]:
    """Operating curves, pooled over seeds: for a scored predictor, its threshold swept at each
    horizon; for every predictor, the horizon swept (the horizon is the threshold of cpa, cone
    and los: warn when the time to contact is within it). `operating` marks the point the
    scenario chose (its p_on; its horizon when the scenario's predictor is of that kind)."""
    out: list[dict] = []
    for e in entries:
        for h in horizons:
            key = (e.label, h)
            if runs and key in runs[0].sweeps:
                n_levels = len(runs[0].sweeps[key])
                points = []
                for k in range(n_levels):
                    per_seed = [r.sweeps[key][k] for r in runs]
                    points.append({"threshold": per_seed[0]["threshold"],
                                   "operating": per_seed[0]["operating"], **_point(per_seed)})
                out.append({"predictor": e.label, "horizon": h, "parameter": "p_on", "points": points})
        if len(horizons) > 1:
            chosen = first.predictor.options.get("horizon", 3.0) if first.predictor.kind == e.kind else None
            points = []
            for h in horizons:
                per_seed = [next(x for x in r.results if x["predictor"] == e.label and x["horizon"] == h)
                            for r in runs]
                points.append({"threshold": h, "operating": chosen is not None and abs(h - chosen) < 1e-9,
                               **_point(per_seed)})
            out.append({"predictor": e.label, "horizon": None, "parameter": "horizon", "points": points})
    return out


def default_entries(path: str | Path) -> tuple[list[Entry], list[str]]:
    """The default predictors, without rollout where it would refuse the robot count."""
    entries = parse_predictors(DEFAULT_PREDICTORS)
    data, node, src = read_yaml(path)
    sc = scenario_from_data(data, src, node)
    limit = PREDICTORS.get("rollout").Options().max_robots
    if len(sc.robots) > limit:
        return [e for e in entries if e.kind != "rollout"], [
            f"note: rollout left out: {len(sc.robots)} robots > its max_robots = {limit}"]
    return entries, []
