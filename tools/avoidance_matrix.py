#!/usr/bin/env python3
"""Every avoidance policy on every scenario family over seeds: the liveness matrix (issue 11).

    .venv/bin/python tools/avoidance_matrix.py --seeds 0-9 --out out/matrix_0-9.md
    .venv/bin/python tools/avoidance_matrix.py --seeds 100-109 --jobs 2 --out out/matrix_100.md
    .venv/bin/python tools/avoidance_matrix.py --quick --seeds 0-1      # small families (tests)
    .venv/bin/python tools/avoidance_matrix.py --drive diff_drive --policies priority_orca --no-noise

`--drive MODEL` gives every robot of every family that drive (world.drive), with the limits of
DRIVES: typical of real indoor robots (docs/avoidance.md, "Drives").

Families are `generate:` documents (scenario/generators.py), built here so each seed is its
own layout (circle swaps turn the whole ring by a seeded angle and stay perfectly symmetric).
The bottleneck families (issue 23) make traffic take turns through a gap: a two-way door at 2, 3
and 4 robot diameters (`--door-widths` runs it at 2, 2.5, 3, 3.5 and 4 and says at which
widths there are no contacts, everyone gets home and priority order holds), a single-file
corridor of 1.8 diameters with and without bays (`--corridor-widths` runs it at 1.5, 2 and 2.5
and says the same), an evacuation of 30 and of 80 robots through one exit, two
streams merging at a T, a goal behind a robot parked in a dead end, and a gate of two pillars
(passages between bodies).
Every family is also run with sensing noise (`--noise`), reported in its own table. Per
(family, policy) over the seeds: robot-robot contacts, robot-obstacle contacts (carts never
yield), robot-wall contacts, success (runs where every robot arrived), robots arrived, mean
extra time per priority level (one column per level, lowest first) and whether priority order
holds (`order_holds`: no level's extra time above any lower level's + 0.02; `-` for equal
priorities), deadlock episodes and robots still deadlocked at the end (the rule of
sim/liveness.py), wall time. Where no policy can do it (a cart faster
than every robot), the row says `infeasible: ...` rather than folding it into the score.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))

POLICIES = ["none", "priority", "orca", "priority_orca"]
NOISE = {"position_noise": 0.02, "velocity_noise": 0.05}
# Limits typical of real robots. unicycle: a small indoor robot turning at 90 deg/s and
# speeding up or braking at 1 m/s^2 (issue 22's reference); diff_drive: 0.35 m track, 1.2 m/s
# wheels, 1.5 m/s^2 wheel acceleration (a TurtleBot-class base scaled to 1 m/s cruising);
# ackermann: 0.5 m wheelbase, 35 deg steering at 90 deg/s, 1 m/s^2 (a small car-like robot).
DRIVES = {
    "omni": {"model": "omni"},
    "unicycle": {"model": "unicycle", "max_turn_rate": 90.0, "max_accel": 1.0},
    "diff_drive": {"model": "diff_drive", "track_width": 0.35, "max_wheel_speed": 1.2, "max_wheel_accel": 1.5},
    "ackermann": {"model": "ackermann", "wheelbase": 0.5, "max_steer": 35.0, "max_steer_rate": 90.0,
                  "max_accel": 1.0},
}


def _doc(name, bounds, duration, gen, dt=0.1):
    return {"name": name, "seed": 0, "world": {"bounds": bounds, "dt": dt, "duration": duration},
            "generate": gen, "predictor": {"kind": "cpa", "horizon": 3.0}, "avoidance": {"kind": "none"}}


def _swap(n, ring, prio, duration):
    b = ring + 2
    return _doc(f"swap{n}_{prio}", [-b, -b, b, b], duration,
                {"kind": "circle_swap", "count": n, "radius": ring, "robot_radius": 0.25, "speed": 1.0,
                 "random_phase": True, "priority": "equal" if prio == "equal" else "levels", "levels": 3})


def families(quick: bool) -> list[dict]:
    """The scenario documents, one per family (quick: a few small ones for tests)."""
    if quick:
        return [_swap(8, 3.0, "equal", 20), _swap(9, 3.0, "mixed", 20),
                _doc("crossing2", [-7, -7, 7, 7], 16, {"kind": "crossing", "streams": 2, "per_stream": 3,
                                                       "robot_radius": 0.25, "jitter": 0.2})]
    out = [_swap(20, 8.0, "equal", 40), _swap(20, 8.0, "mixed", 40),
           _swap(40, 12.0, "equal", 50), _swap(40, 12.0, "mixed", 50),
           _swap(100, 18.0, "equal", 70), _swap(100, 18.0, "mixed", 70)]
    for k, angle in ((2, 90.0), (3, 120.0), (4, 90.0)):
        out.append(_doc(f"crossing{k}", [-11, -11, 11, 11], 30,
                        {"kind": "crossing", "streams": k, "angle": angle, "per_stream": 6, "spacing": 1.0,
                         "distance": 3.0, "robot_radius": 0.25, "jitter": 0.2, "priority": "levels"}))
    for per in (16, 8, 4):     # m^2 per robot in a 16 m x 16 m room
        n = 256 // per
        room = _doc(f"random_1per{per}m2", [-8, -8, 8, 8], 40,
                    {"kind": "random", "count": n, "robot_radius": 0.25, "speed_range": [0.8, 1.2],
                     "margin": 0.3, "priority": "levels", "spread_goals": True})
        # the room's sides as walls, so policies plan against them (bounds alone are not)
        corners = [[-8, -8], [8, -8], [8, 8], [-8, 8]]
        room["walls"] = [{"id": f"side{k}", "kind": "segment", "points": [corners[k], corners[(k + 1) % 4]]}
                         for k in range(4)]
        out.append(room)
    # mixed bodies: 36 robots of radii 0.15-0.5 m, speeds 0.5-1.8 m/s and three levels on one ring
    out.append(_doc("swap36_mixed_bodies", [-10, -10, 10, 10], 60,
                    {"kind": "circle_swap", "count": 36, "radius": 8.0, "robot_radius": 0.5,
                     "radius_range": [0.15, 0.5], "speed": 1.15, "speed_jitter": 0.65, "random_phase": True,
                     "priority": "levels", "levels": 3}))
    # a pillar forest: a 5 x 5 grid of pillars (0.3 m, 3 m apart) in the walled 16 m room, 24
    # robots crossing it between random starts and goals
    forest = _doc("pillar_forest", [-8, -8, 8, 8], 40,
                  {"kind": "random", "count": 24, "robot_radius": 0.25, "speed_range": [0.8, 1.2],
                   "margin": 0.3, "priority": "levels", "spread_goals": True})
    forest["walls"] = [{"id": f"side{k}", "kind": "segment", "points": [corners[k], corners[(k + 1) % 4]]}
                       for k in range(4)]
    forest["obstacles"] = [{"id": f"pillar{a}{b}", "position": [3.0 * (a - 2), 3.0 * (b - 2)], "heading": 0.0,
                            "speed": 0.0, "radius": PILLAR} for a in range(5) for b in range(5)]
    out.append(forest)
    out.append(_doc("corridor", [-10, -1.6, 10, 1.6], 45,
                    {"kind": "corridor", "per_side": 8, "lanes": 2, "spacing": 1.2, "margin": 0.5,
                     "jitter": 0.1, "robot_radius": 0.25, "speed": 1.0, "side_walls": True}))
    out.append(_doc("intersection", [-12, -12, 12, 12], 30,
                    {"kind": "intersection", "per_arm": 3, "robot_radius": 0.25, "carts": 2,
                     "cart_speed": 0.8, "jitter": 0.3}))
    out += bottleneck_families()
    # the infeasible case, on purpose: carts faster than every robot (kept out of the default set)
    out.append(_doc("intersection_fast_carts", [-12, -12, 12, 12], 30,
                    {"kind": "intersection", "per_arm": 3, "robot_radius": 0.25, "carts": 2,
                     "cart_speed": 2.5, "jitter": 0.3}))
    return out


DIAMETER = 0.5            # every family's robots have radius 0.25 m
DOOR_WIDTHS = (2.0, 3.0, 4.0)                 # the door family's widths, in robot diameters
DOOR_SWEEP = (2.0, 2.5, 3.0, 3.5, 4.0)        # --door-widths: where does it hold?
CORRIDOR_WIDTH = 1.8                          # the single-file families' width, in robot diameters
CORRIDOR_SWEEP = (1.5, 2.0, 2.5)              # --corridor-widths: where does it hold?


def _width_name(d: float) -> str:
    return f"{d:g}d"


def door(diameters: float) -> dict:
    """Two rooms, one door of `diameters` robot diameters, 5-15 robots a side (drawn per seed)."""
    return _doc(f"door_{_width_name(diameters)}", [-7, -4, 7, 4], DURATION["door"],
                {"kind": "door", "door_width": diameters * DIAMETER, "per_side": [5, 15], "room_length": 6.0,
                 "room_width": 6.0, "robot_radius": DIAMETER / 2, "priority": "levels", "levels": 2})


# Simulated seconds per bottleneck family: about 1.5 x the time of traffic taking strict turns
# at nominal speed (1 m/s), with a headway of two diameters (1 s) through the gap: door, up to
# 30 robots through one door plus a 12 m crossing (42 s); single file, one batch each way of
# up to 6 through the 6 m corridor plus the lobbies (2 x 12 + 6 = 30 s, two rounds of batches
# in 60); evacuation, 30 or 80 through the exit plus the room (42 s, 95 s); T, up to 16 into
# the stem plus 15 m (31 s); dead end, the parked robot out and back and the arrival in (~15 s).
# Measured on dev seeds 0-2 in 150 s runs: the one run where priority_orca got everyone home
# (t_junction, seed 0) took 28 s; RVO2 gets most robots through within these and then jams,
# trickling on (a last arrival at 103 s in evacuation_30, 145 s in single_file): jams, not the
# time the traffic needs, so they do not set the duration.
DURATION = {"door": 60, "single_file": 60, "evacuation_30": 60, "evacuation_80": 120, "t_junction": 45,
            "dead_end": 30}


def single_file(diameters: float, bays: bool) -> dict:
    """The single-file corridor of `diameters` robot diameters between two lobbies, 3-6 robots a
    side, with bays along it or without; named with its width unless it is CORRIDOR_WIDTH."""
    name = "single_file" + ("_bays" if bays else "")
    if diameters != CORRIDOR_WIDTH:
        name += f"_{_width_name(diameters)}"
    return _doc(name, [-9, -3, 9, 3], DURATION["single_file"],
                {"kind": "single_file", "width": diameters * DIAMETER, "length": 6.0, "per_side": [3, 6],
                 "side_rooms": bays, "robot_radius": DIAMETER / 2, "priority": "levels", "levels": 2})


def bottleneck_families(door_widths: tuple[float, ...] = DOOR_WIDTHS) -> list[dict]:
    """Where traffic must take turns through a gap (issue 23): a two-way door at several widths,
    a single-file corridor with and without bays, an evacuation through one exit at two sizes,
    two streams merging at a T, and a goal behind a robot parked in a dead end."""
    out = [door(d) for d in door_widths]
    out += [single_file(CORRIDOR_WIDTH, bays) for bays in (False, True)]
    for n, room, outside, bounds in ((30, 7.0, 5.0, [-7, -5, 7, 5]), (80, 10.0, 8.0, [-10, -6, 10, 6])):
        out.append(_doc(f"evacuation_{n}", bounds, DURATION[f"evacuation_{n}"],
                        {"kind": "evacuation", "count": n, "room_length": room, "room_width": room,
                         "outside_length": outside, "exit_width": 2 * DIAMETER, "robot_radius": DIAMETER / 2,
                         "priority": "levels", "levels": 3}))
    out.append(_doc("t_junction", [-9, -6, 9, 6], DURATION["t_junction"],
                    {"kind": "t_junction", "per_arm": [4, 8], "width": 1.6, "stem_width": 1.2, "arm_length": 8.5,
                     "spacing": 0.9, "distance": 1.5, "jitter": 0.2, "robot_radius": DIAMETER / 2,
                     "priority": "levels", "levels": 2}))
    out.append(_doc("dead_end", [-7, -3, 7, 3], DURATION["dead_end"],
                    {"kind": "dead_end", "stub_width": 1.8 * DIAMETER, "robot_radius": DIAMETER / 2}))
    out.append(pillar_gate())
    return out


def pillar_gate() -> dict:
    """Passages between bodies: the two rooms of the door family with a 5 m opening, two pillars
    (0.3 m) standing in it. The opening alone is no bottleneck; the pillars split it into three
    gaps of 2.5 diameters, one between the pillars and one between each pillar and a jamb, and
    the robots must find them from the pillars and share them out."""
    doc = _doc("pillar_gate", [-7, -4, 7, 4], DURATION["door"],
               {"kind": "door", "door_width": 5.0, "per_side": [5, 15], "room_length": 6.0, "room_width": 6.0,
                "robot_radius": DIAMETER / 2, "priority": "levels", "levels": 2})
    gap = (5.0 - 4 * PILLAR) / 3
    doc["obstacles"] = [{"id": f"pillar{k}", "position": [0.0, side * (gap / 2 + PILLAR)], "heading": 0.0,
                         "speed": 0.0, "radius": PILLAR} for k, side in enumerate((-1, 1))]
    return doc


PILLAR = 0.3              # m: the pillars' radius (pillar_forest, pillar_gate)


def with_drive(doc: dict, model: str) -> dict:
    """The family with every robot on `model` (DRIVES' limits), standing at t = 0 (`start: rest`,
    as a real deployment starts: the families place robots 0.3 m apart, and one placed at full
    speed inside its braking distance of another could not be saved by any policy); omni leaves
    it as it is."""
    if model == "omni":
        return doc
    return dict(doc, world=dict(doc["world"], drive=dict(DRIVES[model], start="rest")))


def unfit(doc: dict, seeds: list[int]) -> str | None:
    """Why the family cannot run as it is generated with its drive, or None: the scenario's
    own error for the first seed that fails (a robot faster than its drive reaches: the
    swap of mixed bodies runs up to 1.8 m/s, the diff drive's wheels 1.2 m/s)."""
    from collision_course.errors import ScenarioError
    from collision_course.scenario import scenario_from_data
    for s in seeds:
        try:
            scenario_from_data(dict(doc, seed=s), doc["name"])
        except ScenarioError as e:
            return f"seed {s}: {e.path}: {e.message}"
    return None


def noisy(doc: dict) -> dict:
    return dict(doc, name=doc["name"] + "+noise", sensing=dict(NOISE))


LIDAR = {"model": "lidar", "beams": 360, "fov": 360.0, "range": 8.0, "noise": 0.01, "rate": 10.0}


def lidar(doc: dict) -> dict:
    """The family seen through a 360-beam lidar at 10 Hz (sim/lidar.py) instead of ideally."""
    return dict(doc, name=doc["name"] + "+lidar", sensing=dict(LIDAR))


def occlusion_families() -> list[dict]:
    """Where occlusion matters: the blind corner and the robot behind a parked one."""
    return [_doc("blind_corner", [-9, -9, 9, 9], 18,
                 {"kind": "blind_corner", "per_arm": 2, "width": 2.0, "distance": 6.0, "spacing": 1.5,
                  "speed": 1.0, "robot_radius": 0.25, "max_accel": 2.0}),
            _doc("parked", [-9, -9, 9, 9], 60,
                 {"kind": "parked", "distance": 6.0, "speed": 1.0, "robot_radius": 0.25, "max_accel": 2.0})]


def parse_seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if "-" in part:
            lo, hi = (int(x) for x in part.split("-", 1))
            out += list(range(lo, hi + 1))
        elif part:
            out.append(int(part))
    if not out:
        raise SystemExit("--seeds: expected e.g. 0-9 or 0,3,7")
    return out


def run_one(task) -> dict:
    """One (family document, policy, seed) headless run; the row of numbers the table needs."""
    doc, policy, seed = task
    from collision_course.scenario import scenario_from_data
    from collision_course.scenario.schema import PluginSpec
    from collision_course.sim.simulation import Simulation
    from collision_course.study.metrics import MetricsCollector
    sc = scenario_from_data(dict(doc, seed=seed, avoidance={"kind": policy}), doc["name"])
    collector = MetricsCollector()
    t0 = time.perf_counter()
    sim = Simulation(sc, avoidance=PluginSpec(kind=policy), listeners=[collector], keep_events=True).run()
    wall = time.perf_counter() - t0
    m = collector.summary(sim)
    nr = sim.nr
    ids = sim.table.ids
    obstacle = set(ids[nr:])
    robot = set(ids[:nr])
    rr = ro = rw = 0
    for ev in sim.events:
        if ev["type"] != "contact" or ev["a"] not in robot:
            continue
        if ev["b"] == "wall":
            rw += 1
        elif ev["b"] in obstacle:
            ro += 1
        else:
            rr += 1
    prio = sim.table.priority[:nr]
    # a robot that starts at its goal (parked in a dead end) has no trip to be late on: it is
    # left out of its level's extra time rather than counted at -1
    per = [m["per_robot"][r] for r in ids[:nr]]
    extra = np.array([p["extra_time_ratio"] if p["extra_time_ratio"] is not None and (p["nominal_time"] or 0) > 0
                      else np.nan for p in per], float)
    # arrival is latched at the first goal_reached; a parked robot that stepped aside and never
    # came back counts as arrived, so where every robot stands at the end is kept too
    has_goal = np.array([r.goal is not None for r in sc.robots])
    home_end = int((sim.steering.arrived(sim.state()["pos"][:nr]) & has_goal).sum())
    levels = {float(p): float(np.nanmean(extra[prio == p])) for p in np.unique(prio) if np.isfinite(extra[prio == p]).any()}
    top_speed = float(sim.table.top_speed[:nr].max())
    fast = [ids[k] for k in range(nr, sim.table.n) if sim.table.nominal_speed[k] > top_speed]
    return {"family": doc["name"], "policy": policy, "seed": seed, "rr": rr, "ro": ro, "rw": rw,
            "success": bool(m["success"]), "arrived": m["arrived"], "robots": m["goal_robots"], "home_end": home_end,
            "levels": levels, "deadlocks": m["deadlocks"], "stuck_at_end": m["stuck_at_end"],
            "min_sep": m.get("min_separation"), "wall_s": wall, "infeasible": fast}


def _fmt(x, digits=3) -> str:
    return "n/a" if x is None or not np.isfinite(x) else f"{x:.{digits}g}"


ORDER_TOLERANCE = 0.02    # extra time a higher priority may exceed a lower one's by (noise)


def order_holds(by_level: list[float], tolerance: float = ORDER_TOLERANCE) -> bool | None:
    """Priority order as a property (issue 23): the mean extra time of every priority level,
    lowest priority first, must not rise with priority, that is each level's is at most every
    lower level's + `tolerance`. None when there is no order to hold (fewer than two levels
    with a value: equal priorities)."""
    vals = [float(x) for x in by_level if x is not None and np.isfinite(x)]
    if len(vals) < 2:
        return None
    return all(vals[j] <= vals[i] + tolerance for i in range(len(vals)) for j in range(i + 1, len(vals)))


def _order_cell(holds: bool | None) -> str:
    return "-" if holds is None else ("yes" if holds else "**no**")


def _home_end(rows: list[dict]) -> str:
    """Robots standing at their goal when the run ended (rows of older runs lack it)."""
    if any("home_end" not in r for r in rows):
        return "n/a"
    return f"{sum(r['home_end'] for r in rows)}/{sum(r['robots'] for r in rows)}"


def _by_level(rows: list[dict]) -> list[float]:
    """Mean over the rows (seeds) of each priority level's mean extra time, lowest level first."""
    levels = sorted({lv for r in rows for lv in r["levels"]})
    return [float(np.nanmean([r["levels"].get(lv, np.nan) for r in rows])) for lv in levels]


def table(rows: list[dict], fams: list[str], seeds: list[int], sets: list[str] | None = None) -> list[str]:
    """One row per (family, policy), or per (family, policy, seed set) when rows carry `set`."""
    split = sets is not None
    shown = [r for r in rows if r["family"] in fams]
    width = max([len({lv for lv in r["levels"]}) for r in shown] + [1])
    heads = ["extra time, level 1 (lowest)"] + [f"level {k + 1}" for k in range(1, width)]
    lines = ["| family | policy | " + ("seeds | " if split else "") + "contacts r-r | r-cart | r-wall | "
             "success | arrived | at goal at end | " + " | ".join(heads) + f" | order holds (tol {ORDER_TOLERANCE:g}) | "
             "deadlocks | stuck at end | wall s |",
             "|---|---|" + ("---|" if split else "") + "---|" * (10 + width)]
    combos = [(fam, p, label) for fam in fams for p in POLICIES for label in (sets or [None])]
    for fam, p, label in combos:
        mine = [r for r in rows if r["family"] == fam and r["policy"] == p and r.get("set") == label]
        if not mine:
            continue
        by = _by_level(mine)
        extra = " | ".join([_fmt(x, 2) for x in by] + [""] * (width - len(by))) + f" | {_order_cell(order_holds(by))}"
        infeasible = sorted({c for r in mine for c in r["infeasible"]})
        note = f" **infeasible: {', '.join(infeasible)} faster than every robot**" if infeasible else ""
        lines.append(
            f"| {fam}{note} | {p} | " + (f"{label} | " if split else "") + f"{sum(r['rr'] for r in mine)} | {sum(r['ro'] for r in mine)} | "
            f"{sum(r['rw'] for r in mine)} | {sum(r['success'] for r in mine)}/{len(mine)} | "
            f"{sum(r['arrived'] for r in mine)}/{sum(r['robots'] for r in mine)} | {_home_end(mine)} | {extra} | "
            f"{sum(r['deadlocks'] for r in mine)} | {sum(r['stuck_at_end'] for r in mine)} | "
            f"{np.mean([r['wall_s'] for r in mine]):.2f} |")
    return lines


def parse_widths(text: str, flag: str = "--door-widths") -> list[float]:
    try:
        out = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise SystemExit(f"{flag}: expected diameters like 2,2.5,3, got {text!r}") from None
    if not out or any(not np.isfinite(d) or d <= 1.0 for d in out):
        raise SystemExit(f"{flag}: every width must be more than 1 robot diameter, got {text!r}")
    return out


def door_table(rows: list[dict], widths: list[float]) -> list[str]:
    """Per door width and policy over the seeds: no contact of any kind, every robot home, and
    priority order holding, each yes or no, and all three together."""
    return width_table(rows, [(d, door(d)["name"]) for d in widths], "door width")


def corridor_table(rows: list[dict], widths: list[float]) -> list[str]:
    """door_table for the single-file corridor, with bays and without, per width."""
    return width_table(rows, [(d, single_file(d, bays)["name"]) for d in widths for bays in (False, True)],
                       "corridor width", with_family=True)


def width_table(rows: list[dict], cases: list[tuple[float, str]], what: str, with_family: bool = False) -> list[str]:
    fam = "family | " if with_family else ""
    lines = [f"| {what} (diameters) | m | {fam}policy | 0 contacts | all home | order holds | all three |",
             "|---|---|---|---|---|---|---|" + ("---|" if with_family else "")]
    for d, name in cases:
        for p in POLICIES:
            mine = [r for r in rows if r["family"] == name and r["policy"] == p]
            if not mine:
                continue
            clean = all(r["rr"] == r["ro"] == r["rw"] == 0 for r in mine)
            home = all(r["success"] and r.get("home_end", r["robots"]) == r["robots"] for r in mine)
            order = order_holds(_by_level(mine))
            yes = {True: "yes", False: "no"}
            cell = f"{name} | " if with_family else ""
            lines.append(f"| {d:g} | {d * DIAMETER:g} | {cell}{p} | {yes[clean]} | {yes[home]} | {_order_cell(order)} | "
                         f"{yes[clean and home and order is not False]} |")
    return lines


def misses(rows: list[dict]) -> list[str]:
    """Every run of priority_orca that missed the goal, with what explains it."""
    out = []
    for r in rows:
        if r["policy"] != "priority_orca":
            continue
        why = []
        if r["rr"] or r["ro"] or r["rw"]:
            why.append(f"contacts r-r {r['rr']}, r-cart {r['ro']}, r-wall {r['rw']}")
        if not r["success"]:
            why.append(f"{r['robots'] - r['arrived']} of {r['robots']} robots not at their goal, "
                       f"{r['stuck_at_end']} deadlocked at the end")
        elif r.get("home_end", r["robots"]) < r["robots"]:
            why.append(f"every robot arrived, but {r['robots'] - r['home_end']} of {r['robots']} were "
                       f"off their goal at the end (pushed or stepped aside, and not back)")
        lv = [r["levels"][k] for k in sorted(r["levels"])]
        if order_holds(lv) is False:
            why.append(f"extra time rises with priority (beyond {ORDER_TOLERANCE:g}): "
                       + " / ".join(_fmt(x, 2) for x in lv))
        if why:
            out.append(f"- {r['family']} seed {r['seed']}: " + "; ".join(why))
    return out


def combine(paths: list[str], out: Path) -> str:
    """The tables of several runs of this tool (e.g. seeds 0-9 and 100-109), side by side:
    each (family, policy) gets one row per seed set, adjacent. Runs of the same seed set (say,
    one per policy) are merged into that set's rows."""
    rows, sets = [], []
    for path in paths:
        data = json.loads(Path(path).read_text())
        s = data["seeds"]
        contiguous = s == list(range(min(s), max(s) + 1))
        # a contiguous range is one set; scattered seeds (0 and 100) get a row each
        labels = [f"{min(s)}-{max(s)}"] if contiguous else [str(x) for x in s]
        sets += labels
        rows += [dict(r, set=labels[0] if contiguous else str(r["seed"]),
                      levels={float(k): v for k, v in r["levels"].items()}) for r in data["rows"]]
    fams = list(dict.fromkeys(r["family"] for r in rows))
    sets = list(dict.fromkeys(sets))        # several runs of one seed set (other policies) merge
    md = table(rows, fams, [], sets)
    misses_by_set = []
    for label in sets:
        miss = misses([r for r in rows if r["set"] == label])
        misses_by_set += ["", f"priority_orca runs that missed the goal, seeds {label}:", ""] + (miss or ["- none"])
    text = "\n".join(md + misses_by_set) + "\n"
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    tmp.write_text(text)
    os.replace(tmp, out)
    return text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--combine", nargs="+", metavar="RUN.json",
                    help="only render the .json files of earlier runs side by side into --out")
    ap.add_argument("--seeds", default="0-9", help="seed list, e.g. 0-9 or 100-109 or 0,4,7")
    ap.add_argument("--quick", action="store_true", help="three small families (for tests)")
    ap.add_argument("--no-noise", action="store_true", help="skip the sensing-noise variants")
    ap.add_argument("--noise-only", action="store_true", help="only the sensing-noise variants")
    ap.add_argument("--lidar", action="store_true", help="also every family seen through a lidar "
                    "(and the occlusion families: blind corner, parked), in its own table")
    ap.add_argument("--families", default="", help="comma-separated family names to keep (default all)")
    ap.add_argument("--door-widths", nargs="?", const=",".join(f"{d:g}" for d in DOOR_SWEEP), metavar="D,D,...",
                    help="run only the door family, at these widths in robot diameters (default "
                         f"{','.join(f'{d:g}' for d in DOOR_SWEEP)}), with a table of where it holds")
    ap.add_argument("--corridor-widths", nargs="?", const=",".join(f"{d:g}" for d in CORRIDOR_SWEEP),
                    metavar="D,D,...", help="run only the single-file corridor (with bays and without), at these "
                    f"widths in robot diameters (default {','.join(f'{d:g}' for d in CORRIDOR_SWEEP)}), with a "
                    "table of where it holds; with --door-widths, both")
    ap.add_argument("--policies", default=",".join(POLICIES))
    ap.add_argument("--drive", choices=sorted(DRIVES), default="omni",
                    help="every robot's drive, with typical limits (default omni)")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (at most 2 on a shared machine)")
    ap.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    ap.add_argument("--out", default="out/avoidance_matrix.md", help="markdown file (a .json beside it)")
    args = ap.parse_args(argv)
    if args.combine:
        print(combine(args.combine, Path(args.out)), end="")
        return 0
    seeds = parse_seeds(args.seeds)
    policies = [p for p in args.policies.split(",") if p]
    widths = parse_widths(args.door_widths) if args.door_widths is not None else []
    corridors = (parse_widths(args.corridor_widths, "--corridor-widths") if args.corridor_widths is not None
                 else [])
    if widths or corridors:
        base = [door(d) for d in widths] + [single_file(d, bays) for d in corridors for bays in (False, True)]
    else:
        base = families(args.quick) + (occlusion_families() if args.lidar else [])
    docs = [with_drive(d, args.drive) for d in base]
    if args.families:
        keep = set(args.families.split(","))
        docs = [d for d in docs if d["name"] in keep]
    skipped = [(d["name"], why) for d in docs if (why := unfit(d, seeds)) is not None]
    docs = [d for d in docs if d["name"] not in dict(skipped)]
    variants = ([] if args.noise_only else docs) + ([] if args.no_noise else [noisy(d) for d in docs])
    variants += [lidar(d) for d in docs] if args.lidar else []
    tasks = [(d, p, s) for d in variants for s in seeds for p in policies]
    t0 = time.perf_counter()
    rows = []

    def done(r):
        rows.append(r)
        if not args.quiet:
            print(f"[{len(rows)}/{len(tasks)}] {r['family']} {r['policy']} seed {r['seed']}: r-r {r['rr']}, "
                  f"arrived {r['arrived']}/{r['robots']}, {r['wall_s']:.1f} s", file=sys.stderr, flush=True)
    if args.jobs > 1:
        with ProcessPoolExecutor(max_workers=min(args.jobs, 2)) as ex:
            for r in ex.map(run_one, tasks, chunksize=1):
                done(r)
    else:
        for t in tasks:
            done(run_one(t))
    wall = time.perf_counter() - t0
    names = [d["name"] for d in docs]
    seed_text = args.seeds
    drive = "" if args.drive == "omni" else f"Drive {args.drive} {json.dumps(DRIVES[args.drive])}. "
    md = [drive + f"Seeds {seed_text} ({len(seeds)} per family); contacts summed over seeds; success = runs where "
          f"every robot arrived; extra time = mean over seeds of the per-level mean; "
          f"{len(tasks)} runs in {wall:.0f} s wall with {args.jobs} process(es).", "",
          ] + ([] if args.noise_only else ["### Without sensing noise", ""] + table(rows, names, seeds))
    if not args.no_noise:
        md += ["", f"### With sensing noise (position {NOISE['position_noise']} m, velocity "
               f"{NOISE['velocity_noise']} m/s)", ""] + table(rows, [n + "+noise" for n in names], seeds)
    if args.lidar:
        md += ["", f"### Seen through a lidar ({LIDAR['beams']} beams, {LIDAR['range']:g} m, "
               f"{LIDAR['rate']:g} Hz, noise {LIDAR['noise']} m)", ""] + table(rows, [n + "+lidar" for n in names], seeds)
    plain = [r for r in rows if not r["family"].endswith("+noise")]
    if widths:
        md += ["", "### Door widths: where it holds (no sensing noise)", ""] + door_table(plain, widths)
    if corridors:
        md += ["", "### Single-file corridor widths: where it holds (no sensing noise)", ""] + corridor_table(
            plain, corridors)
    if skipped:
        md += ["", f"### Families not run with {args.drive}", ""] + [f"- {n}: {why}" for n, why in skipped]
    miss = misses(rows)
    md += ["", "### priority_orca runs that missed the goal", ""] + (miss or ["- none"])
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    tmp.write_text("\n".join(md) + "\n")
    os.replace(tmp, out)
    js = out.with_suffix(".json")
    js.with_suffix(".tmp").write_text(json.dumps({"seeds": seeds, "rows": rows}, indent=1))
    os.replace(js.with_suffix(".tmp"), js)
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
