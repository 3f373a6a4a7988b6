"""Run one scenario to an output folder: the shared path of `run`, sweeps and the API.

Listener order matters: metrics are totalled before metrics.json is written.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path

import yaml

from ..scenario.schema import Scenario
from ..sim.simulation import Listener, Simulation
from .metrics import MetricsCollector
from .recording import EventLog, MetricsFile, TrajectoryLog, prepare_out_dir, write_atomic


def write_scenario(scenario: Scenario, path: Path) -> None:
    """The resolved scenario (generators expanded, defaults filled): the run can be repeated
    from this file alone, and plots know radii, goals and bounds."""
    data = scenario.model_dump(mode="json", exclude_none=True)
    write_atomic(path, yaml.safe_dump(data, sort_keys=False, allow_unicode=True, default_flow_style=None))


def run_to_folder(scenario: Scenario, out: str | Path, *, force: bool = False,
                  listeners: Iterable[Listener] = (), trajectory_every: int = 1,
                  on_start: Callable[[Simulation], None] | None = None, freeze_gc: bool = False) -> dict:
    """Run `scenario`, writing scenario.yaml, events.jsonl, trajectory.csv and metrics.json.

    `freeze_gc` is passed to `Simulation.run` (a process-wide setting: applications opt in).

    On an exception (including an interrupt) the files written so far are closed valid, with
    metrics.json saying "complete": false, and the exception propagates.
    """
    out = prepare_out_dir(out, force)
    write_scenario(scenario, out / "scenario.yaml")
    collector = MetricsCollector()
    metrics = MetricsFile(out / "metrics.json", collector)
    sim = Simulation(scenario, keep_events=False,
                     listeners=[collector, EventLog(out / "events.jsonl"),
                                TrajectoryLog(out / "trajectory.csv", trajectory_every), *listeners, metrics])
    metrics.start(sim)
    if on_start:
        on_start(sim)
    try:
        sim.run(freeze_gc=freeze_gc)
    except BaseException:
        sim.finish(False)
        raise
    return collector.summary(sim) | {"out": str(out)}
