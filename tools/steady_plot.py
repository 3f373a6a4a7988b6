#!/usr/bin/env python3
"""ms a step against simulated time for each policy on the bench's dense world: docs/steady_state.png.

Each policy runs the whole `run` in process (tools/bench.py's RunInProcess: metrics,
events.jsonl, trajectory.csv, metrics.json), beside bare pymunk and pyrvo on the same world.
The pipelines advance in interleaved blocks of one simulated second, so a load burst on a
shared machine hits all of them alike; each point is one block's mean ms a step. The lower
panel shows the traffic: goals reached so far and warnings begun per second.

    .venv/bin/python tools/steady_plot.py                          # N = 1,000, 60 s simulated
    .venv/bin/python tools/steady_plot.py --seconds 10 --n 200 --out /tmp/s.png   # a quick look
"""
from __future__ import annotations

import argparse
import gc
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "tools"))

import bench  # noqa: E402

POLICIES = ("none", "priority", "orca", "priority_orca")
COLOURS = {"bare pymunk": "0.55", "pyrvo": "black", "none": "tab:gray", "priority": "tab:blue",
           "orca": "tab:green", "priority_orca": "tab:red"}


def measure(n: int, seconds: float, policies: tuple[str, ...], folder: Path) -> dict:
    """Per block of one simulated second: (t at its end, ms a step, goals so far, warnings in it)."""
    block = int(round(1.0 / bench.DT))
    pipes = {"bare pymunk": bench.Bare(bench.world(n, "dense")), "pyrvo": bench.Orca(bench.world(n, "dense"))}
    for p in policies:
        pipes[p] = bench.RunInProcess(bench.world(n, "dense", avoidance=p), folder)
    series: dict[str, dict[str, list[float]]] = {k: {"t": [], "ms": [], "goals": [], "warnings": []} for k in pipes}
    for p in pipes.values():                      # compiled kernels loaded before the clock runs
        p.step()
    gc.collect()
    gc.freeze()
    steps = 1
    while steps * bench.DT < seconds - 1e-9:
        for name, p in pipes.items():
            before = p.traffic() if hasattr(p, "traffic") else (0, 0)
            t0 = time.perf_counter()
            for _ in range(block):
                p.step()
            ms = (time.perf_counter() - t0) / block * 1e3
            after = p.traffic() if hasattr(p, "traffic") else (0, 0)
            s = series[name]
            s["t"].append((steps + block) * bench.DT)
            s["ms"].append(ms)
            s["goals"].append(after[0])
            s["warnings"].append(after[1] - before[1])
        steps += block
        print(f"t = {steps * bench.DT:.0f} s: " + ", ".join(f"{k} {v['ms'][-1]:.2f}" for k, v in series.items()),
              file=sys.stderr, flush=True)
    gc.unfreeze()
    for name in policies:
        pipes[name].close()
    return series


def draw(series: dict, n: int, out: Path) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 7.5), dpi=110)
    top, bottom = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    for name, s in series.items():
        style = "--" if name in ("bare pymunk", "pyrvo") else "-"
        top.plot(s["t"], s["ms"], style, color=COLOURS.get(name), label=name, lw=1.6)
    top.set_ylabel("ms a step (whole run in process; mean of each 1 s block)")
    top.set_ylim(bottom=0)
    top.grid(alpha=0.3)
    top.legend(loc="upper right", fontsize=9, ncol=3)
    top.set_title(f"Dense world, N = {n:,} (2.25 m² a robot, 1.0-1.5 m/s, random goals, 20 Hz): "
                  f"cost against simulated time", fontsize=10)
    right = bottom.twinx()
    for name, s in series.items():
        if name in ("bare pymunk", "pyrvo"):
            continue
        bottom.plot(s["t"], s["goals"], color=COLOURS.get(name), lw=1.6)
        right.plot(s["t"], s["warnings"], ":", color=COLOURS.get(name), lw=1.2)
    bottom.set_ylabel("goals reached so far (solid)")
    right.set_ylabel("warnings begun a second (dotted)")
    bottom.set_xlabel("simulated time, s")
    bottom.grid(alpha=0.3)
    for x, label in ((20, "steady window: 20-40 s"),):
        for ax in (top, bottom):
            ax.axvspan(x, x + 20, color="0.9", zorder=0)
        top.text(x + 0.5, 0.4, label, fontsize=8, color="0.3", va="bottom")
    fig.tight_layout()
    tmp = out.with_name(f".{out.name}.tmp.png")
    fig.savefig(tmp)
    tmp.replace(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated seconds (default 60)")
    ap.add_argument("--policies", type=lambda s: tuple(s.split(",")), default=POLICIES)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "steady_state.png")
    ap.add_argument("--json", type=Path, help="also write the series to this file")
    ap.add_argument("--replot", type=Path, metavar="JSON", help="draw the series of an earlier --json, measure nothing")
    args = ap.parse_args(argv)
    if args.replot:
        series = json.loads(args.replot.read_text())
    else:
        with tempfile.TemporaryDirectory() as tmp:
            series = measure(args.n, args.seconds, args.policies, Path(tmp))
    draw(series, args.n, args.out)
    if args.json:
        args.json.write_text(json.dumps(series))
    print("| policy | ms a step, 0-10 s | 10-20 s | 20-40 s (steady) | 40-60 s | goals at the end |")
    print("|---|---|---|---|---|---|")
    def mean(s: dict, lo: float, hi: float) -> str:
        v = [m for t, m in zip(s["t"], s["ms"]) if lo < t <= hi]
        return f"{sum(v) / len(v):.2f}" if v else "-"

    for name, s in series.items():
        print(f"| {name} | {mean(s, 0, 10)} | {mean(s, 10, 20)} | {mean(s, 20, 40)} | {mean(s, 40, 60)} | "
              f"{s['goals'][-1] if s['goals'] and name in args.policies else '-'} |")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
