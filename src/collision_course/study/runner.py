"""Run one scenario to an output folder: the shared path of `run`, sweeps and the API.

Listener order matters: metrics are totalled before metrics.json is written.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path

import yaml

from ..scenario.loader import gc_paused
from ..scenario.schema import Scenario
from ..sim.simulation import Listener, Simulation
from .metrics import MetricsCollector
from .recording import EventLog, MetricsFile, TrajectoryLog, prepare_out_dir, write_atomic
from .trajectory import FILES, ParquetTrajectoryLog, check_format

# libyaml's emitter writes the same bytes as PyYAML's (checked on every shipped scenario),
# faster (docs/performance.md); pure Python where pyyaml was built without it
SafeDumper = yaml.CSafeDumper if getattr(yaml, "__with_libyaml__", False) else yaml.SafeDumper


def write_scenario(scenario: Scenario, path: Path) -> None:
    """The resolved scenario (generators expanded, defaults filled): the run can be repeated
    from this file alone, and plots know radii, goals and bounds."""
    with gc_paused():
        data = scenario.model_dump(mode="json", exclude_none=True)
        text = yaml.dump(data, Dumper=SafeDumper, sort_keys=False, allow_unicode=True, default_flow_style=None)
    write_atomic(path, text)


def run_to_folder(scenario: Scenario, out: str | Path, *, force: bool = False,
                  listeners: Iterable[Listener] = (), trajectory_every: int = 1,
                  on_start: Callable[[Simulation], None] | None = None, freeze_gc: bool = False,
                  risk_ratio: bool = False, trajectory_format: str = "csv") -> dict:
    """Run `scenario`, writing scenario.yaml, events.jsonl, trajectory.csv (or
    trajectory.parquet with `trajectory_format="parquet"`, the `parquet` extra) and metrics.json.

    `freeze_gc` is passed to `Simulation.run` (a process-wide setting: applications opt in).

    On an exception (including an interrupt) the files written so far are closed valid, with
    metrics.json saying "complete": false, and the exception propagates. `risk_ratio`
    simulates the passive twin at the end (a second run of the scenario without avoidance).
    """
    check_format(trajectory_format)
    out = prepare_out_dir(out, force)
    for fmt, name in FILES.items():               # a previous run's other format is not this run's
        if fmt != trajectory_format:
            (out / name).unlink(missing_ok=True)
    write_scenario(scenario, out / "scenario.yaml")
    collector = MetricsCollector(risk_ratio=risk_ratio)
    metrics = MetricsFile(out / "metrics.json", collector)
    log = (ParquetTrajectoryLog if trajectory_format == "parquet" else TrajectoryLog)(
        out / FILES[trajectory_format], trajectory_every)
    sim = Simulation(scenario, keep_events=False,
                     listeners=[collector, EventLog(out / "events.jsonl"), log, *listeners, metrics])
    metrics.start(sim)
    if on_start:
        on_start(sim)
    try:
        sim.run(freeze_gc=freeze_gc)
    except BaseException:
        sim.finish(False)
        raise
    return collector.summary(sim) | {"out": str(out)}
