#!/usr/bin/env python3
"""Benchmark the control step against the physical limit, ORCA and the thesis's naive loop.

Every column is measured in this one run on the same generated world (robots on a jittered
grid at constant density, 20 Hz control, each heading for a random goal), so the ratios are
meaningful even on a busy machine where the absolute times are not. Blocks of steps of the
four pipelines are interleaved and repeated; the table shows medians over the repeats.

    .venv/bin/python tools/bench.py            # N = 100, 1,000, 5,000, 10,000 (a few minutes)
    .venv/bin/python tools/bench.py --quick    # tiny sizes, seconds: checks that it works

Columns:
- bare: pymunk alone with our bodies (dynamic circle + kinematic control body + PivotJoint
  servo, same spatial hash, same substeps), one bulk state read and one bulk velocity write per
  control step. The physical limit of this design.
- full: `Simulation.step()` with the cpa predictor (2 s horizon), priority avoidance, physics,
  contact and event recording (events streamed to a file, as `run` does).
- orca: pyrvo (RVO2) on the same robots: per-agent position read, preferred velocities
  toward the goals, per-agent write, do_step. RVO2 integrates positions itself (no physics).
- naive: the thesis's structure in pure Python: every pair's LOS angle and distance against the
  previous sample, E = asin(R/D), then the priority rules robot by robot (N <= 1,000).
"""
from __future__ import annotations

import argparse
import gc
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pymunk
import pymunk.batch as pb

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from collision_course import Simulation, scenario_from_data  # noqa: E402
from collision_course.sim.world import DRIVE_ACCEL, substeps_for  # noqa: E402
from collision_course.study.recording import EventLog  # noqa: E402

DT = 0.05                   # 20 Hz control
AREA_PER_ROBOT = 9.0        # m^2: 3 m mean spacing, a busy warehouse floor
RADIUS = 0.2
SPEED = 1.0
HORIZON = 2.0


# --- the world ------------------------------------------------------------------------------
def crowd_data(n: int, seed: int = 0, *, area_per_robot: float = AREA_PER_ROBOT,
               duration: float = 3600.0, predictor: str = "cpa", avoidance: str = "priority") -> dict:
    """A scenario document: n robots on a jittered grid, each heading for a random goal."""
    rng = np.random.default_rng(seed)
    cols = math.ceil(math.sqrt(n))
    spacing = math.sqrt(area_per_robot)
    side = cols * spacing
    cells = np.array([(k % cols, k // cols) for k in range(n)], dtype=float)
    jitter = rng.uniform(-1, 1, (n, 2)) * (spacing / 2 - RADIUS - 0.05)
    pos = (cells + 0.5) * spacing + jitter - side / 2
    goals = rng.uniform(-side / 2 + 1, side / 2 - 1, (n, 2))
    heading = np.degrees(np.arctan2(*(goals - pos).T[::-1]))
    prio = rng.integers(0, 4, n)
    robots = [{"id": f"r{k:05d}", "position": [float(pos[k, 0]), float(pos[k, 1])],
               "heading": float(heading[k]), "speed": SPEED, "radius": RADIUS,
               "priority": int(prio[k]), "goal": [float(goals[k, 0]), float(goals[k, 1])]}
              for k in range(n)]
    half = side / 2
    return {"name": f"crowd_{n}", "seed": seed,
            "world": {"bounds": [-half, -half, half, half], "dt": DT, "duration": duration},
            "robots": robots, "predictor": {"kind": predictor, "horizon": HORIZON},
            "avoidance": {"kind": avoidance}}


def crowd(n: int, seed: int = 0, **kw):
    return scenario_from_data(crowd_data(n, seed, **kw), f"<crowd {n}>")


def goal_velocity(pos: np.ndarray, goals: np.ndarray) -> np.ndarray:
    d = goals - pos
    dist = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-9)
    speed = np.minimum(SPEED, dist / DT)
    return d * (speed / dist)[:, None]


# --- the four pipelines ---------------------------------------------------------------------
class Bare:
    """pymunk with our bodies and servos, driven in bulk: the floor our step cannot go under."""

    def __init__(self, sc):
        self.substeps = substeps_for(sc)
        self.space = pymunk.Space()
        self.space.iterations = 10
        xmin, ymin, xmax, ymax = sc.world.bounds
        n = len(sc.robots)
        self.space.use_spatial_hash(max(2 * RADIUS, math.sqrt((xmax - xmin) * (ymax - ymin) / n)), 2 * n)
        self.goals = np.array([r.goal for r in sc.robots], dtype=float)
        bodies = [self._add(r) for r in sc.robots]
        corners = [(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)]
        for k in range(4):
            self.space.add(pymunk.Segment(self.space.static_body, corners[k], corners[(k + 1) % 4], 0))
        self.buf, self.wbuf = pb.Buffer(), pb.Buffer()
        pb.get_space_bodies(self.space, pb.BodyFields.BODY_ID, self.buf)
        slot = {int(b): s for s, b in enumerate(np.frombuffer(self.buf.int_buf(), dtype=np.int64))}
        self.n_rec = len(slot)
        self.dyn = np.array([slot[b.id] for b, _ in bodies])
        self.ctrl = np.array([slot[c.id] for _, c in bodies])

    def _add(self, r):
        mass = math.pi * r.radius ** 2
        body = pymunk.Body(mass, math.inf)
        body.position = tuple(r.position)
        shape = pymunk.Circle(body, r.radius)
        control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        joint = pymunk.PivotJoint(control, body, (0, 0), (0, 0))
        joint.max_bias, joint.max_force = 0.0, mass * DRIVE_ACCEL
        self.space.add(body, shape, control, joint)
        return body, control

    def _read(self, fields) -> np.ndarray:
        self.buf.clear()
        pb.get_space_bodies(self.space, fields, self.buf)
        return np.frombuffer(self.buf.float_buf()).reshape(self.n_rec, -1)

    def step(self) -> None:
        state = self._read(pb.BodyFields.POSITION | pb.BodyFields.VELOCITY)
        pos = state[self.dyn, 0:2]
        vel = state[:, 2:4].copy()
        vel[self.ctrl] = goal_velocity(pos, self.goals)
        self.wbuf.set_float_buf(vel.tobytes())
        pb.set_space_bodies(self.space, pb.BodyFields.VELOCITY, self.wbuf)
        for _ in range(self.substeps):
            self.space.step(DT / self.substeps)


class Full:
    """Our whole control step, events streamed to a file as `collision-course run` does."""

    def __init__(self, sc, folder: Path):
        self.log = EventLog(folder / f"events_{len(sc.robots)}.jsonl")
        self.sim = Simulation(sc, keep_events=False, listeners=[self.log])

    def step(self) -> None:
        self.sim.step()


class Orca:
    """pyrvo's ORCA on the same robots; per-agent calls are the only interface it has."""

    def __init__(self, sc):
        import pyrvo

        n = len(sc.robots)
        self.sim = pyrvo.RVOSimulator(DT, 2 * SPEED * HORIZON + 2 * RADIUS, 10, HORIZON, HORIZON,
                                      RADIUS, 2 * SPEED)
        self.agents = [self.sim.add_agent(list(r.position)) for r in sc.robots]
        self.goals = np.array([r.goal for r in sc.robots], dtype=float)
        self.pos = np.empty((n, 2))

    def step(self) -> None:
        sim = self.sim
        for k, a in enumerate(self.agents):
            self.pos[k] = sim.get_agent_position(a).to_tuple()
        pref = goal_velocity(self.pos, self.goals).tolist()
        for a, v in zip(self.agents, pref):
            sim.set_agent_pref_velocity(a, v)
        sim.do_step()


class Naive:
    """The thesis's loops in pure Python: all N^2 pairs, then the rules robot by robot."""

    def __init__(self, sc):
        self.pos = [list(r.position) for r in sc.robots]
        self.goal = [list(r.goal) for r in sc.robots]
        self.prio = [r.priority for r in sc.robots]
        self.r = [r.radius for r in sc.robots]
        self.prev: dict = {}

    def step(self) -> None:
        n, pos, prev = len(self.pos), self.pos, self.prev
        slow, turn = [False] * n, [False] * n
        for i in range(n):
            xi, yi = pos[i]
            for j in range(i + 1, n):
                dx, dy = pos[j][0] - xi, pos[j][1] - yi
                lam, d = math.atan2(dy, dx), math.hypot(dx, dy)
                R = self.r[i] + self.r[j]
                old = prev.get((i, j))
                prev[(i, j)] = (lam, d)
                if old is None or d >= old[1]:
                    continue
                e = math.asin(min(1.0, R / old[1]))
                dl = (lam - old[0] + math.pi) % (2 * math.pi) - math.pi
                if abs(dl) <= e:
                    if self.prio[i] == self.prio[j]:
                        turn[i] = True
                    else:
                        slow[i if self.prio[i] < self.prio[j] else j] = True
        self._move(slow, turn)

    def _move(self, slow, turn) -> None:
        for k, (p, g) in enumerate(zip(self.pos, self.goal)):
            h = math.atan2(g[1] - p[1], g[0] - p[0]) - (math.radians(30) if turn[k] else 0.0)
            v = SPEED * (0.5 if slow[k] else 1.0) * DT
            p[0] += v * math.cos(h)
            p[1] += v * math.sin(h)


# --- measuring ------------------------------------------------------------------------------
def time_block(pipe, steps: int) -> float:
    """Seconds per step over a block of steps."""
    t0 = time.perf_counter()
    for _ in range(steps):
        pipe.step()
    return (time.perf_counter() - t0) / steps


def measure(n: int, repeats: int, steps: int, naive_max: int, folder: Path) -> dict:
    sc = crowd(n)
    pipes = {"bare": Bare(sc), "full": Full(sc, folder), "orca": Orca(sc)}
    if n <= naive_max:
        pipes["naive"] = Naive(sc)
    gc.collect()
    gc.freeze()                                   # set-up objects are never rescanned
    for name, p in pipes.items():                 # warm-up: caches, first contacts, LOS history
        time_block(p, 1 if name == "naive" else 3)
    times: dict[str, list[float]] = {k: [] for k in pipes}
    for _ in range(repeats):                      # interleaved, so load spikes hit all alike
        for name, p in pipes.items():
            times[name].append(time_block(p, 1 if name == "naive" else steps))
    gc.unfreeze()
    out = {k: statistics.median(v) * 1e3 for k, v in times.items()}
    out["substeps"] = pipes["bare"].substeps
    pipes["full"].log.fh.close()
    return out


def capacity(rows: dict[int, dict], budget_ms: float = DT * 1e3) -> int:
    """Largest N with full <= budget, interpolated log-log between (or past) measured sizes."""
    ns = sorted(rows)
    logs = [(math.log(n), math.log(rows[n]["full"])) for n in ns]
    target = math.log(budget_ms)
    if len(logs) == 1:                            # one size: assume linear scaling
        return int(ns[0] * budget_ms / rows[ns[0]]["full"])
    for (a, ta), (b, tb) in zip(logs, logs[1:]):
        if ta <= target <= tb:
            return int(math.exp(a + (target - ta) * (b - a) / (tb - ta)))
    (a, ta), (b, tb) = logs[-2], logs[-1]
    if tb < target:
        slope = max((tb - ta) / (b - a), 1.0)     # never assume better than linear
        return int(math.exp(b + (target - tb) / slope))
    return int(math.exp(logs[0][0] + (target - logs[0][1])))


def verify_capacity(n: int, repeats: int, steps: int, folder: Path) -> float:
    """Median ms of our full step at N = n, measured on its own world."""
    full = Full(crowd(n), folder)
    gc.collect()
    gc.freeze()
    time_block(full, 3)
    ms = statistics.median(time_block(full, steps) for _ in range(repeats)) * 1e3
    gc.unfreeze()
    full.log.fh.close()
    return ms


def fmt(x: float | None) -> str:
    return "-" if x is None else (f"{x:.3g}" if x < 10 else f"{x:.1f}")


def table(rows: dict[int, dict]) -> str:
    head = ("| N | substeps | bare pymunk ms | full step ms | pyrvo ORCA ms | naive loop ms "
            "| full/bare | full/orca | naive/full |")
    lines = [head, "|" + "---|" * 9]
    for n, r in sorted(rows.items()):
        naive = r.get("naive")
        lines.append(f"| {n:,} | {r['substeps']} | {fmt(r['bare'])} | {fmt(r['full'])} | {fmt(r['orca'])} "
                     f"| {fmt(naive)} | {r['full'] / r['bare']:.2f} | {r['full'] / r['orca']:.2f} "
                     f"| {fmt(naive / r['full']) if naive else '-'} |")
    return "\n".join(lines)


def targets(rows: dict[int, dict]) -> list[str]:
    """The issue's targets, each with its measured value (only where the sizes were run)."""
    out = []
    if 1000 in rows:
        r = rows[1000]
        out.append(f"N=1,000 full/bare = {r['full'] / r['bare']:.2f} (target <= 3)")
        out.append(f"N=1,000 full/orca = {r['full'] / r['orca']:.2f} (target <= 0.5)")
        if "naive" in r:
            out.append(f"N=1,000 naive/full = {r['naive'] / r['full']:.0f}x (target >= 100)")
    if 10000 in rows:
        out.append(f"N=10,000 full = {rows[10000]['full']:.1f} ms (target <= 25)")
        if 1000 in rows:
            out.append(f"t(10,000)/t(1,000) = {rows[10000]['full'] / rows[1000]['full']:.1f} (target <= 11)")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes and few repeats: a smoke test")
    ap.add_argument("--sizes", type=lambda s: [int(x) for x in s.split(",")], default=None)
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--steps", type=int, default=None, help="steps per timed block")
    args = ap.parse_args(argv)
    sizes = args.sizes or ([30, 120] if args.quick else [100, 1000, 5000, 10000])
    repeats = args.repeats or (2 if args.quick else 7)
    steps = args.steps or (3 if args.quick else 10)
    naive_max = 120 if args.quick else 1000
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            rows[n] = measure(n, repeats, steps, naive_max, Path(tmp))
            print(f"measured N={n:,}", file=sys.stderr, flush=True)
        print(table(rows))
        print()
        for line in targets(rows):
            print(line)
        cap = capacity(rows)
        check = "" if args.quick else f"; measured there: {verify_capacity(cap, repeats, steps, Path(tmp)):.1f} ms"
        print(f"real-time capacity (full step <= {DT * 1e3:.0f} ms at 20 Hz): about N = {cap:,}{check}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
