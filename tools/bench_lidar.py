#!/usr/bin/env python3
"""Lidar speed: a scan at 1,000 robots x 180 beams and 100 x 360, and a whole dense run with lidar vs ideal.

    python tools/bench_lidar.py            # the three targets, measured / target
    python tools/bench_lidar.py --quick    # small sizes: a smoke test
    python tools/bench.py --lidar          # the same, from the main bench

The worlds are tools/bench.py's dense crowd (2.25 m^2 a robot, 1.0-1.5 m/s, arena walls).
A scan is the compiled cast alone (every robot's beams against bodies and walls); "perceive"
adds detection, association and the Kalman picture (what a scan step of a run costs). The
whole-run ratio steps the same scenario with `sensing: {model: lidar, rate: 10}` and with
ideal sensing, interleaved block by block, and compares the medians.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench  # noqa: E402  (the dense world lives there)
from collision_course.scenario.loader import scenario_from_data  # noqa: E402
from collision_course.sim.simulation import Simulation  # noqa: E402


def lidar_world(n: int, beams: int, rate: float = 10.0, **kw) -> dict:
    doc = bench.world_data(n, "dense", **kw)
    doc["sensing"] = {"model": "lidar", "beams": beams, "fov": 360.0, "range": 8.0, "noise": 0.01, "rate": rate}
    return doc


def time_scan(n: int, beams: int, repeats: int) -> tuple[float, float]:
    """(cast ms, perceive ms): medians over `repeats` scans of the world's start state."""
    sim = Simulation(scenario_from_data(lidar_world(n, beams)))
    pos, vel = sim.world.state()
    lidar = sim.perception.lidar
    lidar.scan(0.0, pos, sim.heading)                 # compile / load
    cast = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        lidar.scan(0.0, pos, sim.heading)
        cast.append(time.perf_counter() - t0)
    perceive = []
    for k in range(repeats):
        p = sim.perception
        t0 = time.perf_counter()
        p._scan_step(0.1 * (k + 1), pos, sim.heading, 1.5)
        perceive.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(cast), 1e3 * statistics.median(perceive)


def time_runs(n: int, blocks: int, steps: int) -> tuple[float, float]:
    """(lidar ms, ideal ms) a step of the whole run (cpa + priority_orca), interleaved blocks."""
    sims = {"lidar": Simulation(scenario_from_data(lidar_world(n, 180, avoidance="priority_orca"))),
            "ideal": Simulation(scenario_from_data(bench.world_data(n, "dense", avoidance="priority_orca")))}
    for s in sims.values():
        s.run(steps=4)                                 # compile / warm caches
    out: dict[str, list[float]] = {k: [] for k in sims}
    for _ in range(blocks):
        for k, s in sims.items():
            t0 = time.perf_counter()
            s.run(steps=steps)
            out[k].append((time.perf_counter() - t0) / steps)
    return 1e3 * statistics.median(out["lidar"]), 1e3 * statistics.median(out["ideal"])


def verdict(name: str, got: float, target: float, unit: str) -> str:
    ok = "meets" if got <= target else "MISSES"
    return f"  {name}: {got:.2f} {unit} / {target:g} {unit} -> {got / target:.2f} of the target ({ok})"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes, few repeats")
    ap.add_argument("--repeats", type=int, default=None)
    args = ap.parse_args(argv)
    big, small = (200, 30) if args.quick else (1000, 100)
    repeats = args.repeats or (3 if args.quick else 15)
    print(lines(big, small, repeats, args.quick))
    return 0


def lines(big: int, small: int, repeats: int, quick: bool) -> str:
    out = ["Lidar (dense crowd; medians; measured / target):"]
    c1, p1 = time_scan(big, 180, repeats)
    out.append(verdict(f"scan {big:,} robots x 180 beams", c1, 20.0, "ms"))
    out.append(f"    with detection, association and tracking: {p1:.2f} ms a scan step")
    c2, p2 = time_scan(small, 360, repeats)
    out.append(verdict(f"scan {small:,} robots x 360 beams", c2, 3.0, "ms"))
    out.append(f"    with detection, association and tracking: {p2:.2f} ms a scan step")
    lid, ideal = time_runs(big, 3 if quick else 5, 4 if quick else 20)
    out.append(verdict(f"whole run N={big:,} dense, lidar 10 Hz / ideal (cpa + priority_orca)", lid / ideal, 2.0, "x"))
    out.append(f"    {lid:.1f} ms vs {ideal:.1f} ms a step")
    return "\n".join(out)


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
