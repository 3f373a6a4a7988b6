#!/usr/bin/env python3
"""Where a step of the whole `run` goes: cProfile over the bench's world, grouped by part.

    .venv/bin/python tools/profile_run.py                 # dense, N = 1,000, 60 steps after 15
    .venv/bin/python tools/profile_run.py --n 10000 --steps 15 --density dense
    .venv/bin/python tools/profile_run.py --policy priority_orca      # its adjust broken out
    .venv/bin/python tools/profile_run.py --policy priority_orca --family swap100_mixed --seed 0

The run is wired as `collision-course run` wires it (metrics, events.jsonl, trajectory.csv,
metrics.json, into a temporary folder), warmed up for a few steps (compiled kernels loaded,
neighbour lists built), then profiled step by step. `--family` instead runs one scenario family of
tools/avoidance_matrix.py (one seed) from start to end as the matrix runs it, with the
metrics collector only, profiling all of it. Each row is the cumulative time of one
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


def _avoidance_parts(policy: str) -> list[tuple[str, list]]:
    """The policy's adjust and its parts ("- " rows)."""
    if policy == "priority_orca":
        from collision_course.policies import deadlock, detour, priority_orca
        po = priority_orca.PriorityORCA
        return [
            ("avoidance: priority_orca adjust", [po.adjust]),
            ("- deadlock rule (StuckDetector.update_*)",
             [deadlock.StuckDetector.update_distances, deadlock.StuckDetector.update_positions]),
            ("- parked robots home (_home)", [po._home]),
            ("- detours (_detours)", [po._detours]),
            ("-- of which planning (DetourPlanner.plan)", [detour.DetourPlanner.plan]),
            ("-- of which steering (DetourPlanner.steer)", [detour.DetourPlanner.steer]),
            ("- neighbour pairs (_neighbours)", [po._neighbours]),
            ("- keep-right (_keep_right)", [po._keep_right]),
            ("- wall-safe turns (_wall_safe_turn)", [po._wall_safe_turn]),
            ("- held by peers (_held_by_peers)", [po._held_by_peers]),
            ("- solve (_solve, preamble and compiled waves)", [po._solve]),
            ("-- of which wall constraints (_wall_constraints)", [po._wall_constraints]),
            ("- deviation flags", [priority_orca.deviation_flags]),
        ]
    if policy == "priority":
        from collision_course.policies import _clearance_kernel, latch, priority
        from collision_course.sim import state
        return [
            ("avoidance: priority adjust", [priority.PriorityAvoidance.adjust]),
            ("- turn pick, compiled (first_clear_kernel)", [_clearance_kernel.first_clear_kernel]),
            ("- its neighbour list (KD-tree rebuilds, CSR)", [state.NeighbourCache.adjacency]),
            ("- slow-downs (_slow)", [priority.PriorityAvoidance._slow]),
            ("- conflict latches", [latch.Latch.update]),
        ]
    return []


def _parts(policy: str = "priority") -> list[tuple[str, list]]:
    """(label, functions), in the order printed; "- " rows are parts of the row above them."""
    from collision_course.predictors import _cpa_kernel, base
    from collision_course.sim import state, world
    from collision_course.study import metrics, scoring
    return [
        ("physics: World.step (pymunk substeps, contact callbacks)", [world.World.step]),
        ("prediction: cpa", [base.ConstantVelocityPredictor.predict]),
        ("- compiled pass (cpa_within)", [_cpa_kernel.cpa_within]),
        ("- its neighbour list (KD-tree rebuilds)", [state.Observation.pair_candidates]),
        *_avoidance_parts(policy),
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
    ap.add_argument("--policy", default="priority", help="avoidance kind (priority, priority_orca, ...)")
    ap.add_argument("--family", default="", help="an avoidance_matrix.py family, run whole instead")
    ap.add_argument("--seed", type=int, default=0, help="the family's seed")
    args = ap.parse_args(argv)
    profile = cProfile.Profile()
    if args.family:
        wall, steps, title = _profile_family(args.family, args.seed, args.policy, profile)
    else:
        wall, steps, title = _profile_world(args, profile)
    stats = pstats.Stats(profile)
    step = _cumulative(stats, [Simulation.step]) / steps * 1e3
    print(f"{title}, {args.policy}: {wall / steps * 1e3:.2f} ms a step under the profiler "
          f"({step:.2f} ms in Simulation.step, {wall:.2f} s in all)\n")
    print("| part | ms/step | share |")
    print("|---|---|---|")
    top = 0.0
    for label, functions in _parts(args.policy):
        ms = _cumulative(stats, functions) / steps * 1e3
        if not label.startswith("-"):
            top += ms
        print(f"| {label} | {ms:.2f} | {ms / step:.0%} |")
    rest = step - top
    print(f"| the rest (observation, steering, kinematics, glue) | {rest:.2f} | {rest / step:.0%} |")
    return 0


def _profile_world(args, profile: cProfile.Profile) -> tuple[float, int, str]:
    """The bench's world as `collision-course run` wires it: warm-up, then `steps` profiled."""
    sc = bench.world(args.n, args.density, avoidance=args.policy)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        collector = MetricsCollector()
        metrics = MetricsFile(out / "metrics.json", collector)
        sim = Simulation(sc, keep_events=False, listeners=[collector, EventLog(out / "events.jsonl"),
                                                           TrajectoryLog(out / "trajectory.csv"), metrics])
        metrics.start(sim)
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
    return wall, args.steps, f"{args.density} world, N = {args.n:,}, {args.steps} steps after {args.warm}"


def _profile_family(name: str, seed: int, policy: str, profile: cProfile.Profile) -> tuple[float, int, str]:
    """One avoidance-matrix run (family, seed) from start to end, as the matrix runs it."""
    import avoidance_matrix
    from collision_course.scenario import scenario_from_data
    from collision_course.scenario.schema import PluginSpec
    docs = {d["name"]: d for d in avoidance_matrix.families(False) + avoidance_matrix.families(True)}
    if name not in docs:
        raise SystemExit(f"--family: expected one of {', '.join(sorted(docs))}, got {name!r}")
    sc = scenario_from_data(dict(docs[name], seed=seed, avoidance={"kind": policy}), name)
    sim = Simulation(sc, avoidance=PluginSpec(kind=policy), listeners=[MetricsCollector()], keep_events=True)
    t0 = time.perf_counter()
    profile.enable()
    sim.run()
    profile.disable()
    wall = time.perf_counter() - t0
    return wall, max(sim.step_index, 1), f"{name} seed {seed}, {sim.step_index} steps"


if __name__ == "__main__":
    sys.exit(main())
