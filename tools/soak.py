#!/usr/bin/env python3
"""Soak test: a long run must not grow in memory.

100 robots on the benchmark's crowd world run for 100,000 control steps with the files of
`collision-course run` streamed (events, trajectory every --trajectory-every steps, metrics)
and the metrics collector on, with every metric extension (the run's own prediction score,
scoring.py, and the avoidance metrics) unless --no-extensions. Each robot that reaches its goal gets a new random one, so the
crowd keeps moving, warning, manoeuvring and touching for the whole run. Resident memory is
sampled along the way; the script compares the peak of the first window (after warm-up) with
the peak of the last and exits 1 if it grew by more than --tolerance-mb.

    .venv/bin/python tools/soak.py                  # 100 robots x 100,000 steps (minutes)
    .venv/bin/python tools/soak.py --steps 3000     # the short mode the tests use
"""
from __future__ import annotations

import argparse
import gc
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from bench import crowd, world  # noqa: E402
from collision_course import MetricsCollector, Simulation  # noqa: E402
from collision_course.study.recording import EventLog, TrajectoryLog  # noqa: E402


def rss_mb() -> float:
    """Resident set size now (Linux /proc), in MB."""
    with open("/proc/self/statm") as fh:
        pages = int(fh.read().split()[1])
    import os
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


class NewGoals:
    """A listener that sends each arrived robot to a fresh random goal (seeded)."""

    def __init__(self, scenario, seed: int = 1):
        self.rng = np.random.default_rng(seed)
        xmin, ymin, xmax, ymax = scenario.world.bounds
        self.lo, self.hi = np.array([xmin + 1, ymin + 1]), np.array([xmax - 1, ymax - 1])

    def on_step(self, sim, record) -> None:
        arrived = np.flatnonzero(record.done)
        if len(arrived):
            sim.set_goals(arrived, self.rng.uniform(self.lo, self.hi, (len(arrived), 2)))

    def on_finish(self, sim, complete) -> None:
        pass


def soak(robots: int, steps: int, every: int, folder: Path, samples: int = 20,
         extensions: bool = True, density: str = "", policy: str = "") -> list[tuple[int, float]]:
    """Run and return (step, RSS MB) samples, the first taken after a warm-up."""
    kw = {"avoidance": policy} if policy else {}
    sc = (world(robots, density, duration=steps * 0.05 + 1.0, **kw) if density
          else crowd(robots, duration=steps * 0.05 + 1.0, **kw))
    collector = MetricsCollector() if extensions else MetricsCollector(extensions=[])
    sim = Simulation(sc, keep_events=False,
                     listeners=[collector, EventLog(folder / "events.jsonl"),
                                TrajectoryLog(folder / "trajectory.csv", every), NewGoals(sc)])
    warm = min(500, steps // 10)
    sim.run(warm)
    gc.collect()
    out = [(sim.step_index, rss_mb())]
    chunk = max(1, (steps - warm) // samples)
    while sim.step_index < steps:
        sim.run(min(chunk, steps - sim.step_index))
        gc.collect()
        out.append((sim.step_index, rss_mb()))
    # Not finish(True): that would make the avoidance metrics simulate the passive twin, a
    # second 100,000-step run (and of a different world: the twin has no NewGoals). The
    # summary below still judges everything the scorer holds, as metrics.json would.
    sim.finish(False)
    summary = collector.summary(sim)
    out.append((sim.step_index, rss_mb()))
    print(f"contacts {collector.contacts}, warnings {collector.warnings}, maneuvers "
          f"{collector.maneuvers}, goals {collector.goals_reached}", flush=True)
    pred = summary.get("prediction")
    if pred:
        print(f"prediction ({pred['predictor']}, horizon {pred['horizon']:g} s): {pred['contacts']} "
              f"contacts, {pred['caught']} caught, {pred['missed']} missed, {pred['false_alarms']} false "
              f"alarms (upper bound), lead median {pred['lead_time']['median']}", flush=True)
    return out


def growth(samples: list[tuple[int, float]]) -> float:
    """Peak RSS of the last quarter of the samples minus the peak of the first quarter."""
    q = max(1, len(samples) // 4)
    return max(m for _, m in samples[-q:]) - max(m for _, m in samples[:q])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=100)
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--trajectory-every", type=int, default=10, metavar="K")
    ap.add_argument("--tolerance-mb", type=float, default=5.0)
    ap.add_argument("--tolerance-pct", type=float, default=10.0, help="and at most this %% growth")
    ap.add_argument("--density", default="", help="the bench's sparse or dense world (default: its crowd)")
    ap.add_argument("--policy", default="", help="avoidance kind (default: the world's, priority)")
    ap.add_argument("--no-extensions", action="store_true",
                    help="without the metric extensions (prediction score, avoidance metrics)")
    args = ap.parse_args(argv)
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        samples = soak(args.robots, args.steps, args.trajectory_every, Path(tmp),
                       extensions=not args.no_extensions, density=args.density, policy=args.policy)
    for step, mb in samples:
        print(f"step {step:>7,}: RSS {mb:7.1f} MB")
    grew = growth(samples)
    first = max(m for _, m in samples[:max(1, len(samples) // 4)])
    print(f"{args.robots} robots x {args.steps:,} steps in {time.perf_counter() - started:.0f} s; "
          f"peak RSS first window {max(m for _, m in samples[:max(1, len(samples) // 4)]):.1f} MB, "
          f"last window {max(m for _, m in samples[-max(1, len(samples) // 4):]):.1f} MB, "
          f"growth {grew:+.1f} MB = {100 * grew / first:+.1f}% (tolerance {args.tolerance_mb} MB and "
          f"{args.tolerance_pct:g}%); peak RSS of the process "
          f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.1f} MB")
    return 0 if grew <= args.tolerance_mb and 100 * grew / first <= args.tolerance_pct else 1


if __name__ == "__main__":
    sys.exit(main())
