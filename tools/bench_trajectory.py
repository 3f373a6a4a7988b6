#!/usr/bin/env python3
"""Bytes a row and ms a step of trajectory.csv against trajectory.parquet, on the bench's world.

The dense world (tools/bench.py) is simulated once with priority avoidance; its step records
are kept, then fed to each writer in turn, alternately and repeated, so the writers see the
same rows and only their own cost is timed (the simulation is not in the figures). The last
repeat's files are measured on disk.

    .venv/bin/python tools/bench_trajectory.py --sizes 1000,10000
    .venv/bin/python tools/bench_trajectory.py --sizes 200 --steps 40 --repeats 1   # seconds
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "tools"))

import bench  # noqa: E402
from collision_course import Simulation  # noqa: E402
from collision_course.study.recording import TrajectoryLog  # noqa: E402
from collision_course.study.trajectory import ParquetTrajectoryLog  # noqa: E402

WRITERS = {"csv": (TrajectoryLog, "trajectory.csv"), "parquet": (ParquetTrajectoryLog, "trajectory.parquet")}


def records(n: int, steps: int, warm: int):
    sim = Simulation(bench.world(n, "dense"), keep_events=False)
    for _ in range(warm):
        sim.step()
    return sim, [sim.step() for _ in range(steps)]


def time_writer(kind: str, sim, recs, folder: Path) -> tuple[float, int]:
    """(ms a step including the final flush and close, bytes on disk)."""
    cls, name = WRITERS[kind]
    path = folder / name
    log = cls(path)
    t0 = time.perf_counter()
    for r in recs:
        log.on_step(sim, r)
    log.on_finish(sim, True)
    return (time.perf_counter() - t0) / len(recs) * 1e3, path.stat().st_size


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=lambda s: [int(x) for x in s.split(",")], default=[1000, 10000])
    ap.add_argument("--steps", type=int, default=400, help="recorded steps (20 s simulated at 400)")
    ap.add_argument("--warm", type=int, default=200, help="steps simulated before recording")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    print("| N | steps | rows | csv bytes/row | parquet bytes/row | csv ms/step | parquet ms/step | parquet/csv size |")
    print("|---|---|---|---|---|---|---|---|")
    for n in args.sizes:
        sim, recs = records(n, args.steps, args.warm)
        rows = (len(recs) + 1) * n
        ms: dict[str, list[float]] = {k: [] for k in WRITERS}
        size: dict[str, int] = {}
        with tempfile.TemporaryDirectory() as tmp:
            for _ in range(args.repeats):
                for kind in WRITERS:                  # alternated: a load burst hits both
                    t, size[kind] = time_writer(kind, sim, recs, Path(tmp))
                    ms[kind].append(t)
        med = {k: statistics.median(v) for k, v in ms.items()}
        print(f"| {n:,} | {len(recs)} | {rows:,} | {size['csv'] / rows:.1f} | {size['parquet'] / rows:.2f} "
              f"| {med['csv']:.3f} | {med['parquet']:.3f} | {size['parquet'] / size['csv']:.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
