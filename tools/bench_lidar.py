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
import os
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


def timed(fn) -> tuple[float, float]:
    """(wall s, this process's CPU s) of one call: on a machine others load, the CPU time is
    what the code costs; the wall time is what it took with the cores shared."""
    w0, c0 = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w0, time.process_time() - c0


def medians(samples: list[tuple[float, float]], per: float = 1.0) -> tuple[float, float]:
    return (1e3 * statistics.median(s[0] for s in samples) / per, 1e3 * statistics.median(s[1] for s in samples) / per)


def time_scan(n: int, beams: int, repeats: int) -> tuple[tuple[float, float], tuple[float, float]]:
    """((cast wall, cpu) ms, (scan step wall, cpu) ms): medians over scans of the world after
    a few steps (tracks established)."""
    sim = Simulation(scenario_from_data(lidar_world(n, beams)))
    sim.run(steps=4)                                   # compile, load, start the tracks
    pos, _ = sim.world.state()
    lidar, p = sim.perception.lidar, sim.perception
    cast = [timed(lambda: lidar.scan(0.0, pos, sim.heading)) for _ in range(repeats)]
    step = [timed(lambda k=k: p._scan_step(sim.t + 0.1 * (k + 1), pos, sim.heading, 1.5)) for k in range(repeats)]
    return medians(cast), medians(step)


def time_runs(n: int, blocks: int, steps: int) -> dict[str, tuple[float, float]]:
    """(wall, cpu) ms a step of the whole run (cpa + priority_orca), lidar and ideal, interleaved."""
    sims = {"lidar": Simulation(scenario_from_data(lidar_world(n, 180, avoidance="priority_orca"))),
            "ideal": Simulation(scenario_from_data(bench.world_data(n, "dense", avoidance="priority_orca")))}
    for s in sims.values():
        s.run(steps=4)                                 # compile / warm caches
    out: dict[str, list[tuple[float, float]]] = {k: [] for k in sims}
    for _ in range(blocks):
        for k, s in sims.items():
            out[k].append(timed(lambda s=s: s.run(steps=steps)))
    return {k: medians(v, steps) for k, v in out.items()}


def verdict(name: str, got: tuple[float, float], target: float, unit: str) -> str:
    wall, cpu = got
    ok = "meets" if cpu <= target else "MISSES"
    return (f"  {name}: {cpu:.2f} {unit} CPU / {target:g} {unit} -> {cpu / target:.2f} of the target ({ok}); "
            f"wall {wall:.2f} {unit}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes, few repeats")
    ap.add_argument("--repeats", type=int, default=None)
    args = ap.parse_args(argv)
    big, small = (200, 30) if args.quick else (1000, 100)
    repeats = args.repeats or (3 if args.quick else 15)
    print(lines(big, small, repeats, args.quick))
    return 0


def lines(big: int = 1000, small: int = 100, repeats: int = 15, quick: bool = False) -> str:
    out = ["Lidar (dense crowd; medians; measured / target, judged on this process's CPU time, "
           f"wall time beside it; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores):"]
    c1, p1 = time_scan(big, 180, repeats)
    out.append(verdict(f"scan {big:,} robots x 180 beams", c1, 20.0, "ms"))
    out.append(f"    a scan step with detection, association and tracking: {p1[1]:.2f} ms CPU, {p1[0]:.2f} ms wall")
    c2, p2 = time_scan(small, 360, repeats)
    out.append(verdict(f"scan {small:,} robots x 360 beams", c2, 3.0, "ms"))
    out.append(f"    a scan step with detection, association and tracking: {p2[1]:.2f} ms CPU, {p2[0]:.2f} ms wall")
    r = time_runs(big, 3 if quick else 5, 4 if quick else 20)
    ratio = (r["lidar"][0] / r["ideal"][0], r["lidar"][1] / r["ideal"][1])
    out.append(verdict(f"whole run N={big:,} dense, lidar 10 Hz / ideal (cpa + priority_orca)", ratio, 2.0, "x"))
    out.append(f"    lidar {r['lidar'][1]:.1f} ms CPU ({r['lidar'][0]:.1f} wall) vs ideal {r['ideal'][1]:.1f} ms CPU "
               f"({r['ideal'][0]:.1f} wall) a step")
    return "\n".join(out)


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
