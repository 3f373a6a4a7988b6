#!/usr/bin/env python3
"""Where a step of the whole `run` goes: cProfile over the bench's world, grouped by part.

    .venv/bin/python tools/profile_run.py                 # dense, N = 1,000, 60 steps after 15
    .venv/bin/python tools/profile_run.py --n 10000 --steps 15 --density dense

The run is wired as `collision-course run` wires it (metrics, events.jsonl, trajectory.csv,
metrics.json, into a temporary folder), warmed up for a few steps (compiled kernels loaded,
neighbour lists built), then profiled step by step. Each row is the cumulative time of one
part per step; the parts of the policy and the predictor are broken out below them. cProfile
adds a little to every Python call, so the Python-heavy parts read somewhat high; the shares
are what to compare, and the bench (tools/bench.py) is what to quote for speed.
"""
from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "tools"))

import bench  # noqa: E402
from collision_course.sim.simulation import Simulation, frozen_gc  # noqa: E402
from collision_course.study.metrics import MetricsCollector  # noqa: E402
from collision_course.study.recording import EventLog, MetricsFile, TrajectoryLog  # noqa: E402


def _parts() -> list[tuple[str, list]]:
    """(label, functions), in the order printed; "- " rows are parts of the row above them."""
    from collision_course.policies import _clearance_kernel, latch, priority
    from collision_course.predictors import _cpa_kernel, base
    from collision_course.sim import state, world
    from collision_course.study import metrics, scoring
    return [
        ("physics: World.step (pymunk substeps, contact callbacks)", [world.World.step]),
        ("prediction: cpa", [base.ConstantVelocityPredictor.predict]),
        ("- compiled pass (cpa_within)", [_cpa_kernel.cpa_within]),
        ("- its neighbour list (KD-tree rebuilds)", [state.Observation.pair_candidates]),
        ("avoidance: priority adjust", [priority.PriorityAvoidance.adjust]),
        ("- turn pick, compiled (first_clear_kernel)", [_clearance_kernel.first_clear_kernel]),
        ("- its neighbour list (KD-tree rebuilds, CSR)", [state.NeighbourCache.adjacency]),
        ("- slow-downs (_slow)", [priority.PriorityAvoidance._slow]),
        ("- conflict latches", [latch.Latch.update]),
        ("metrics (MetricsCollector.on_step)", [metrics.MetricsCollector.on_step]),
        ("- prediction score (StreamingScore.update)", [scoring.StreamingScore.update]),
        ("- smallest gap (min_gap)", [metrics.min_gap]),
        ("events.jsonl (EventLog.on_step)", [EventLog.on_step]),
        ("trajectory.csv (TrajectoryLog.on_step)", [TrajectoryLog.on_step]),
        ("event bookkeeping (warnings, maneuvers, goals)",
         [Simulation._warning_events, Simulation._maneuver_events, Simulation._goal_events]),
    ]


def _key(fn) -> tuple[str, int, str]:
    code = getattr(fn, "py_func", fn).__code__          # a numba dispatcher profiles as its py_func
    return code.co_filename, code.co_firstlineno, code.co_name


def _cumulative(stats: pstats.Stats, functions: list) -> float:
    table = stats.stats  # type: ignore[attr-defined]
    return sum(table[_key(f)][3] for f in functions if _key(f) in table)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--density", choices=list(bench.DENSITIES), default="dense")
    ap.add_argument("--steps", type=int, default=60)
    # 15: past the latches' 0.5 s hold, so the release check's kernel is loaded before profiling
    ap.add_argument("--warm", type=int, default=15)
    args = ap.parse_args(argv)
    sc = bench.world(args.n, args.density)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        collector = MetricsCollector()
        metrics = MetricsFile(out / "metrics.json", collector)
        sim = Simulation(sc, keep_events=False, listeners=[collector, EventLog(out / "events.jsonl"),
                                                           TrajectoryLog(out / "trajectory.csv"), metrics])
        metrics.start(sim)
        profile = cProfile.Profile()
        with frozen_gc():
            for _ in range(args.warm):
                sim.step()
            t0 = time.perf_counter()
            profile.enable()
            for _ in range(args.steps):
                sim.step()
            profile.disable()
            wall = time.perf_counter() - t0
        sim.finish(True)
    stats = pstats.Stats(profile)
    step = _cumulative(stats, [Simulation.step]) / args.steps * 1e3
    print(f"{args.density} world, N = {args.n:,}, {args.steps} steps after {args.warm}: "
          f"{wall / args.steps * 1e3:.2f} ms a step under the profiler ({step:.2f} ms in Simulation.step)\n")
    print("| part | ms/step | share |")
    print("|---|---|---|")
    top = 0.0
    for label, functions in _parts():
        ms = _cumulative(stats, functions) / args.steps * 1e3
        if not label.startswith("- "):
            top += ms
        print(f"| {label} | {ms:.2f} | {ms / step:.0%} |")
    rest = step - top
    print(f"| the rest (observation, steering, kinematics, glue) | {rest:.2f} | {rest / step:.0%} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
