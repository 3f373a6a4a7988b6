#!/usr/bin/env python3
"""Sweep scaling: the same 200-run sweep on 1 and on 2 local worker processes.

Target (issue 6): with 2 workers the sweep takes at most 0.6x the time of 1 worker. Both are
measured in this run, alternately, --repeats times; the ratio of the medians is printed. The
results of the two are also compared (they must be identical apart from wall times).

    .venv/bin/python tools/bench_sweep.py             # 200 runs, 1 repeat each (about a minute)
    .venv/bin/python tools/bench_sweep.py --runs 40   # smaller
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from bench import crowd_data  # noqa: E402
from collision_course.study.sweep import sweep  # noqa: E402


def write_spec(folder: Path, runs: int) -> Path:
    """A 20-robot crowd, 20 s at 20 Hz, over 4 grid points x runs/4 seeds."""
    (folder / "crowd.yaml").write_text(yaml.safe_dump(crowd_data(20, duration=20.0)))
    spec = {"scenarios": ["crowd.yaml"], "seeds": max(1, runs // 4),
            "grid": {"avoidance.kind": ["none", "priority"], "predictor.horizon": [1.0, 2.0]}}
    path = folder / "spec.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def timed(spec: Path, out: Path, workers: int) -> tuple[float, list[dict]]:
    t0 = time.perf_counter()
    rows = sweep(spec, out, workers=workers)
    return time.perf_counter() - t0, rows


def strip(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args(argv)
    times: dict[int, list[float]] = {1: [], 2: []}
    with tempfile.TemporaryDirectory() as tmp:
        spec = write_spec(Path(tmp), args.runs)
        results = {}
        for rep in range(args.repeats):
            for workers in (1, 2):
                sec, rows = timed(spec, Path(tmp) / f"out-{workers}-{rep}", workers)
                times[workers].append(sec)
                results[workers] = strip(rows)
                print(f"{len(rows)} runs on {workers} worker(s): {sec:.1f} s", flush=True)
    one, two = statistics.median(times[1]), statistics.median(times[2])
    same = results[1] == results[2]
    for a, b in zip(results[1], results[2]):
        diff = {k: (a.get(k), b.get(k)) for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)}
        if diff:
            print(f"run {a['run']} differs: {diff}")
    print(f"2 workers / 1 worker = {two / one:.2f} (target <= 0.6); results identical: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
