#!/usr/bin/env python3
"""The blind corner: at which speeds can a robot stop within what it can see, and does it?

    .venv/bin/python tools/blind_corner_study.py                      # dev staggers
    .venv/bin/python tools/blind_corner_study.py --staggers 0.15,-0.45,0.6 --seeds 100,101,102

Two robots (one per arm) drive through the junction of scenarios/blind_corner.yaml at speed v
with max_accel a. For each (v, stagger, seed) it runs:

- the passive lidar run (avoidance none): when each robot first had the other in a beam,
  and the contact, giving the visible distance d_vis = v (t_contact - t_visible) each had
  left, with the geometry of the corner alone deciding it;
- priority_orca with lidar and with ideal sensing: robot-robot contacts, arrivals.

The stopping bound: a robot that reacts L s after first sight and then brakes at a stops in
v L + v^2 / (2 a); it can stop short of the contact when that is at most d_vis. L is one
scan period (1 / rate) plus one control step (dt). The table gives, per v, the bound's
verdict beside the contacts measured.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))


def doc(v: float, a: float, stagger: float, seed: int, sensing: dict, avoidance: str) -> dict:
    dist = 6.0
    return {"name": "blind_corner", "seed": seed,
            "world": {"bounds": [-9, -9, 9, 9], "dt": 0.1, "duration": 2.0 * (dist + 9) / v + 4},
            "generate": {"kind": "blind_corner", "per_arm": 1, "width": 2.0, "distance": dist, "stagger": stagger,
                         "speed": v, "robot_radius": 0.25, "max_accel": a},
            "sensing": sensing, "predictor": {"kind": "cpa", "horizon": 3.0}, "avoidance": {"kind": avoidance}}


LIDAR = {"model": "lidar", "beams": 360, "fov": 360.0, "range": 8.0, "noise": 0.01, "rate": 10.0}


def run(d: dict):
    from collision_course.scenario import scenario_from_data
    from collision_course.sim.simulation import Simulation
    sim = Simulation(scenario_from_data(d))
    if sim.perception is not None:
        sim.perception.record_visibility = True
    return sim.run()


def contacts(sim) -> int:
    robots = set(sim.table.ids[: sim.nr])
    return sum(1 for e in sim.events if e["type"] == "contact" and e["a"] in robots and e["b"] in robots)


def arrived(sim) -> int:
    return int(sim.done.sum())


def visible_distance(v: float, a: float, stagger: float, seed: int) -> float | None:
    """d_vis of the robot that saw the other last (the smaller of the two), or None (no contact)."""
    sim = run(doc(v, a, stagger, seed, LIDAR, "none"))
    first = next((e for e in sim.events if e["type"] == "contact" and e["b"] != "wall"), None)
    if first is None:
        return None
    p = sim.perception
    seen = min(p.first_visible(0, 1), p.first_visible(1, 0))
    late = max(p.first_visible(0, 1), p.first_visible(1, 0))
    return v * (first["t"] - late) if math.isfinite(late) and math.isfinite(seen) else None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", default="0.5,1.0,1.5,2.0,2.5,3.0")
    ap.add_argument("--accel", type=float, default=2.0)
    ap.add_argument("--staggers", default="0,0.3,-0.3")
    ap.add_argument("--seeds", default="0,1,2")
    args = ap.parse_args(argv)
    speeds = [float(x) for x in args.speeds.split(",")]
    staggers = [float(x) for x in args.staggers.split(",")]
    seeds = [int(x) for x in args.seeds.split(",")]
    a = args.accel
    latency = 1.0 / LIDAR["rate"] + 0.1
    print(f"a = {a:g} m/s^2, L = 1/rate + dt = {latency:g} s; staggers {staggers}, seeds {seeds}")
    print("| v m/s | d_vis m (min over cases) | stop distance v L + v^2/2a m | stoppable | "
          "contacts lidar | contacts ideal | arrived lidar | arrived ideal |")
    print("|---|---|---|---|---|---|---|---|")
    for v in speeds:
        dv, cl, ci, al, ai, n = [], 0, 0, 0, 0, 0
        for st, seed in zip(staggers, seeds):
            d = visible_distance(v, a, st, seed)
            if d is not None:
                dv.append(d)
            lid = run(doc(v, a, st, seed, LIDAR, "priority_orca"))
            ide = run(doc(v, a, st, seed, {}, "priority_orca"))
            cl, ci = cl + contacts(lid), ci + contacts(ide)
            al, ai, n = al + arrived(lid), ai + arrived(ide), n + 2
        stop = v * latency + v * v / (2 * a)
        dmin = min(dv) if dv else None
        ok = "n/a" if dmin is None else ("yes" if stop <= dmin else "no")
        print(f"| {v:g} | {'n/a' if dmin is None else f'{dmin:.2f}'} | {stop:.2f} | {ok} | {cl} | {ci} | "
              f"{al}/{n} | {ai}/{n} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
