#!/usr/bin/env python3
"""Benchmark the control step and the whole `run` against pymunk alone and pyrvo alone.

Every column is measured in this one run on the same generated worlds (robots on a jittered
grid, 20 Hz control, each heading for a random goal), so the ratios are meaningful even on a
busy machine where the absolute times are not. Blocks of steps of the pipelines are
interleaved and repeated; the tables show medians over the repeats.

Two densities (`--density sparse,dense`): sparse is 9 m^2 per robot at 1.0 m/s, where few
robots meet; dense is 2.25 m^2 per robot at 1.0-1.5 m/s, where avoidance is exercised.

    .venv/bin/python tools/bench.py            # N = 1,000, 5,000, 10,000, both densities
    .venv/bin/python tools/bench.py --quick    # tiny sizes, seconds: checks that it works

Columns:
- bare: pymunk alone with our bodies (dynamic circle + kinematic control body + PivotJoint
  servo, same spatial hash, same substeps), one bulk state read and one bulk velocity write per
  control step. The physical limit of this design.
- pyrvo: RVO2 alone on the same robots, at the `orca` policy's neighbourhood (neighbor_dist,
  max_neighbors, time horizons): per-agent position read, preferred velocities toward the
  goals, per-agent write, do_step. RVO2 integrates positions itself (no physics).
- step: `Simulation.step()` with the cpa predictor (2 s horizon) and priority avoidance,
  physics, contacts and events streamed to a file.
- run: the whole `collision-course run` per step (CLI, scenario.yaml, events, trajectory and
  metrics, everything it does by default), from the wall time of a short and a long run of
  the same world as subprocesses: (t_long - t_short) / (steps_long - steps_short), so start-up
  cancels out. On a shared machine the start-up of a 10,000-robot file varies by seconds,
  at times more than the difference (negative values are that noise); then read:
- run in-process: the same listeners on `Simulation.step()` in this process (the whole run
  per step without start-up), timed in the interleaved blocks beside bare and pyrvo.
- naive (sparse, N <= 1,000): the thesis's structure in pure Python: every pair's LOS angle
  and distance against the previous sample, E = asin(R/D), then the priority rules robot by
  robot.

Every figure is given for two windows of simulated time (`--windows`), each its own table
row: `start`, the first seconds as before (the interleaved blocks from step 3, the whole run
differenced from step 10 to 210), before the crowd has mixed; and `steady`, 20 s after 20 s
of warm-up (steps 400-800 for every pipeline, bare pymunk and pyrvo included, and the whole
run differenced from 400 to 800 steps), when robots have met, jammed and parked. The goals
reached and the warnings begun within each window (from the in-process run's metrics) show
the traffic. The world keeps the scenario's goals (the issue's world): a robot that arrives
parks and stays in the crowd as a body to avoid.

Then, on the dense world at --target-n (1,000), each of the issue's targets as measured/target,
for each window:
the whole run with priority and with priority_orca against bare and pyrvo, the `orca` policy's
own `adjust` against pyrvo, RSS of priority_orca at max_neighbors 10 and 64, N = 10,000 in
real time, and loading + validating a 10,000-robot file against the start-up on a 2-robot one.
"""
from __future__ import annotations

import argparse
import gc
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pymunk
import pymunk.batch as pb
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from collision_course import Simulation, scenario_from_data  # noqa: E402
from collision_course.policies.orca import ORCAOptions  # noqa: E402
from collision_course.sim.world import DRIVE_ACCEL, substeps_for  # noqa: E402
from collision_course.study.metrics import MetricsCollector  # noqa: E402
from collision_course.study.recording import EventLog, MetricsFile, TrajectoryLog  # noqa: E402

DT = 0.05                   # 20 Hz control
AREA_PER_ROBOT = 9.0        # m^2: 3 m mean spacing
RADIUS = 0.2
SPEED = 1.0
HORIZON = 2.0
DENSITIES = {               # name: (m^2 per robot, speed range or None for SPEED)
    "sparse": (9.0, None),
    "dense": (2.25, (1.0, 1.5)),
}
CLI = [sys.executable, "-m", "collision_course.cli.main"]


@dataclass(frozen=True)
class Window:
    """A window of simulated time: in-process pipelines are advanced to step `first` untimed,
    then timed over `span` steps (in blocks); the whole `run` is differenced between runs of
    `run_short` and `run_long` steps."""

    name: str
    first: int
    span: int
    run_short: int
    run_long: int

    def block(self, repeats: int) -> int:
        """Steps a block, so that `repeats` blocks cover at least the span."""
        return max(1, -(-self.span // repeats))

    def sized(self, n: int) -> Window:
        """At large N the start window's run difference is shorter (each step costs more);
        the steady window keeps its 20 s: that is what it measures."""
        if self.name != "start" or n <= 1000:
            return self
        extra = self.run_long - self.run_short
        return replace(self, run_long=self.run_short + max(extra * 1000 // n * 4, 60))


WINDOWS = {"start": Window("start", 3, 50, 10, 210),       # steps 3-53 in process, 10-210 whole run
           "steady": Window("steady", 400, 400, 400, 800)}  # 20-40 s simulated, after 20 s of warm-up
QUICK_WINDOWS = {"start": Window("start", 3, 6, 3, 13), "steady": Window("steady", 20, 6, 20, 30)}


# --- the world ------------------------------------------------------------------------------
def crowd_data(n: int, seed: int = 0, *, area_per_robot: float = AREA_PER_ROBOT,
               duration: float = 3600.0, predictor: str = "cpa", avoidance: str = "priority",
               speeds: tuple[float, float] | None = None, avoidance_options: dict | None = None) -> dict:
    """A scenario document: n robots on a jittered grid, each heading for a random goal
    (at SPEED, or at speeds drawn uniformly from `speeds`)."""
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
    speed = np.full(n, SPEED) if speeds is None else rng.uniform(speeds[0], speeds[1], n)
    robots = [{"id": f"r{k:05d}", "position": [float(pos[k, 0]), float(pos[k, 1])],
               "heading": float(heading[k]), "speed": float(speed[k]), "radius": RADIUS,
               "priority": int(prio[k]), "goal": [float(goals[k, 0]), float(goals[k, 1])]}
              for k in range(n)]
    half = side / 2
    avoid = {"kind": avoidance, **(avoidance_options or {})}
    return {"name": f"crowd_{n}", "seed": seed,
            "world": {"bounds": [-half, -half, half, half], "dt": DT, "duration": duration},
            "robots": robots, "predictor": {"kind": predictor, "horizon": HORIZON},
            "avoidance": avoid}


def world_data(n: int, density: str, **kw) -> dict:
    area, speeds = DENSITIES[density]
    return crowd_data(n, area_per_robot=area, speeds=speeds, **kw)


def crowd(n: int, seed: int = 0, **kw):
    return scenario_from_data(crowd_data(n, seed, **kw), f"<crowd {n}>")


def world(n: int, density: str, **kw):
    return scenario_from_data(world_data(n, density, **kw), f"<{density} crowd {n}>")


def goal_velocity(pos: np.ndarray, goals: np.ndarray, speed: np.ndarray | float = SPEED) -> np.ndarray:
    d = goals - pos
    dist = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-9)
    v = np.minimum(speed, dist / DT)
    return d * (v / dist)[:, None]


# --- the pipelines --------------------------------------------------------------------------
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
        self.speed = np.array([r.speed for r in sc.robots], dtype=float)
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
        vel[self.ctrl] = goal_velocity(pos, self.goals, self.speed)
        self.wbuf.set_float_buf(vel.tobytes())
        pb.set_space_bodies(self.space, pb.BodyFields.VELOCITY, self.wbuf)
        for _ in range(self.substeps):
            self.space.step(DT / self.substeps)


class Full:
    """`Simulation.step()`, events streamed to a file as `collision-course run` does."""

    def __init__(self, sc, folder: Path):
        self.log = EventLog(folder / f"events_{len(sc.robots)}_{id(self)}.jsonl")
        self.sim = Simulation(sc, keep_events=False, listeners=[self.log])

    def step(self) -> None:
        self.sim.step()

    def close(self) -> None:
        self.log.fh.close()


class RunInProcess:
    """`Simulation.step()` with every listener `collision-course run` attaches (metrics,
    events.jsonl, trajectory.csv, metrics.json), in this process: the whole run's per-step
    cost without start-up, timed in the same interleaved blocks as bare and pyrvo, so far
    steadier on a shared machine than the differenced subprocesses of the `run` column."""

    def __init__(self, sc, folder: Path):
        out = folder / f"inproc_{len(sc.robots)}_{id(self)}"
        out.mkdir()
        self.collector = MetricsCollector()
        metrics = MetricsFile(out / "metrics.json", self.collector)
        self.sim = Simulation(sc, keep_events=False, listeners=[
            self.collector, EventLog(out / "events.jsonl"), TrajectoryLog(out / "trajectory.csv"), metrics])
        metrics.start(self.sim)

    def step(self) -> None:
        self.sim.step()

    def traffic(self) -> tuple[int, int]:
        """(goals reached, warnings begun) so far."""
        return self.collector.goals_reached, self.collector.warnings

    def close(self) -> None:
        self.sim.finish(False)      # (True would simulate the passive twin for the risk ratio)


class Orca:
    """pyrvo's ORCA alone on the same robots, at the orca policy's neighbourhood; per-agent
    calls are the only interface pyrvo has."""

    def __init__(self, sc):
        import pyrvo

        o = ORCAOptions()
        n = len(sc.robots)
        self.sim = pyrvo.RVOSimulator(DT, o.neighbor_dist, o.max_neighbors, o.time_horizon,
                                      o.time_horizon_obst, RADIUS + o.safety_margin / 2, SPEED)
        self.agents = [self.sim.add_agent(list(r.position)) for r in sc.robots]
        for a, r in zip(self.agents, sc.robots):
            self.sim.set_agent_max_speed(a, float(r.top_speed))
        self.goals = np.array([r.goal for r in sc.robots], dtype=float)
        self.speed = np.array([r.speed for r in sc.robots], dtype=float)
        self.pos = np.empty((n, 2))

    def step(self) -> None:
        sim = self.sim
        get = sim.get_agent_position
        for k, a in enumerate(self.agents):
            self.pos[k] = get(a).to_tuple()
        put = sim.set_agent_pref_velocity
        for a, v in zip(self.agents, goal_velocity(self.pos, self.goals, self.speed).tolist()):
            put(a, v)
        sim.do_step()


class PolicyShare:
    """`Simulation.step()` with the `orca` policy, timing its `adjust` call alone: the policy
    object's adjust is wrapped in a timer (an instrument of this benchmark, not how the
    simulator is built; the simulation's own plug-ins are read-only)."""

    class _Timed:
        def __init__(self, adjust):
            self.inner, self.seconds, self.calls = adjust, 0.0, 0

        def __call__(self, *args):
            t0 = time.perf_counter()
            out = self.inner(*args)
            self.seconds += time.perf_counter() - t0
            self.calls += 1
            return out

    def __init__(self, sc):
        self.sim = Simulation(sc, keep_events=False)
        self.timer = self._Timed(self.sim.policy.adjust)
        self.sim.policy.adjust = self.timer

    def step(self) -> None:
        self.sim.step()

    def take(self) -> float:
        """Seconds per adjust since the last take."""
        out = self.timer.seconds / max(self.timer.calls, 1)
        self.timer.seconds, self.timer.calls = 0.0, 0
        return out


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


def advance(pipes: dict, done: dict[str, int], to_step: int) -> None:
    """Step each pipeline, untimed, until it has done `to_step` steps."""
    for name, p in pipes.items():
        while done[name] < to_step:
            p.step()
            done[name] += 1


def interleaved(pipes: dict, repeats: int, steps: int, warm: int = 3,
                done: dict[str, int] | None = None) -> dict[str, list[float]]:
    """ms per step of each pipeline, block by block in turn, so load spikes hit all alike,
    after advancing each to step `warm` (caches, compiles, LOS history; a window's start).
    `done` counts each pipeline's steps across calls (windows one after another)."""
    done = {k: 0 for k in pipes} if done is None else done
    gc.collect()
    gc.freeze()                                   # set-up objects are never rescanned
    advance(pipes, done, warm)
    times: dict[str, list[float]] = {k: [] for k in pipes}
    for _ in range(repeats):
        for name, p in pipes.items():
            k = 1 if name == "naive" else steps
            times[name].append(time_block(p, k) * 1e3)
            done[name] += k
    gc.unfreeze()
    return times


def _timed_cli(args: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(CLI + args, check=True, stdout=subprocess.DEVNULL, cwd=ROOT,
                   env=dict(os.environ, PYTHONPATH=str(ROOT / "src")))
    return time.perf_counter() - t0


def run_per_step(data: dict, folder: Path, short: int, long: int, repeats: int) -> list[float]:
    """ms per step of the whole `collision-course run`, start-up differenced away: the same
    world for `short` and `long` steps, run alternately `repeats` times."""
    files = {}
    for k in (short, long):
        doc = dict(data, world=dict(data["world"], duration=k * DT))
        files[k] = folder / f"run_{data['name']}_{k}.yaml"
        files[k].write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    _timed_cli(["run", str(files[short]), "--out", str(folder / "out_warm"), "--force"])  # compile caches
    out = []
    for _ in range(repeats):
        t = {k: _timed_cli(["run", str(files[k]), "--out", str(folder / f"out_{k}"), "--force"])
             for k in (short, long)}
        out.append((t[long] - t[short]) / (long - short) * 1e3)
    return out


def rss_of_priority_orca(n: int, max_neighbors: int, steps: int) -> float:
    """Peak RSS (MB) of a process that runs `steps` steps of priority_orca on the dense world."""
    code = ("import sys, resource; sys.path.insert(0, 'tools'); import bench; "
            "from collision_course import Simulation; "
            f"sc = bench.world({n}, 'dense', avoidance='priority_orca', "
            f"avoidance_options={{'max_neighbors': {max_neighbors}}}); "
            f"sim = Simulation(sc, keep_events=False); sim.run({steps}); "
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)")
    res = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True, cwd=ROOT,
                         env=dict(os.environ, PYTHONPATH=str(ROOT / "src")))
    return float(res.stdout.split()[-1])


def load_ratio(folder: Path, n: int, repeats: int) -> tuple[float, float, float]:
    """(validate of an n-robot file, validate of a 2-robot file, median ratio), alternately."""
    big, small = folder / "load_big.yaml", folder / "load_small.yaml"
    # a minute of simulated time, as a user's file would say: the bench's hour-long default
    # would only add validate's long-run warning to every timing
    big.write_text(yaml.safe_dump(world_data(n, "dense", duration=60.0), sort_keys=False, default_flow_style=None))
    small.write_text(yaml.safe_dump(world_data(2, "dense", duration=60.0), sort_keys=False, default_flow_style=None))
    tb, ts = [], []
    for _ in range(repeats):
        ts.append(_timed_cli(["validate", str(small)]))
        tb.append(_timed_cli(["validate", str(big)]))
    return (statistics.median(tb), statistics.median(ts),
            statistics.median(b / s for b, s in zip(tb, ts)))


def med(x: list[float]) -> float:
    return statistics.median(x)


def measure(n: int, density: str, repeats: int, naive_max: int, windows: list[Window],
            run_repeats: int, folder: Path) -> dict[str, dict]:
    """Every column of the table for each window, the in-process pipelines carried from one
    window into the next (so the steady window starts where the warm-up left the crowd)."""
    sc = world(n, density)
    pipes = {"bare": Bare(sc), "pyrvo": Orca(sc), "step": Full(sc, folder), "inproc": RunInProcess(sc, folder)}
    if n <= naive_max and density == "sparse":
        pipes["naive"] = Naive(sc)
    done = {k: 0 for k in pipes}
    rows: dict[str, dict] = {}
    for w in sorted(windows, key=lambda w: w.first):
        if w.first > 3:
            pipes.pop("naive", None)              # seconds a step: the start shows its scale
        advance(pipes, done, w.first)
        before = pipes["inproc"].traffic()
        times = interleaved(pipes, repeats, w.block(repeats), warm=w.first, done=done)
        after = pipes["inproc"].traffic()
        out = {k: med(v) for k, v in times.items()}
        # per-repeat ratios (same block of time) are steadier than ratios of medians
        out["step/bare"] = med([a / b for a, b in zip(times["step"], times["bare"])])
        out["inproc/bare"] = med([a / b for a, b in zip(times["inproc"], times["bare"])])
        out["inproc/pyrvo"] = med([a / b for a, b in zip(times["inproc"], times["pyrvo"])])
        out["substeps"] = pipes["bare"].substeps
        out["steps"] = (w.first, done["inproc"])
        out["goals"], out["warnings"] = after[0] - before[0], after[1] - before[1]
        rows[w.name] = out
    pipes["step"].close()
    pipes["inproc"].close()
    del pipes
    for w in windows:
        run = run_per_step(world_data(n, density), folder, w.run_short, w.run_long, run_repeats)
        rows[w.name]["run"] = med(run)
        rows[w.name]["run steps"] = (w.run_short, w.run_long)
    return rows


def dense_targets(n: int, repeats: int, windows: list[Window], run_repeats: int, folder: Path) -> dict[str, dict]:
    """The issue's dense-world targets at N = n for each window, each reference measured right
    beside it: per repeat, a block of every in-process pipeline (bare pymunk, pyrvo, the orca
    policy, the whole run in process with priority and with priority_orca), then the whole
    `run` of both policies as subprocesses differenced over the window's steps."""
    sc = world(n, "dense")
    ref = {"bare": Bare(sc), "pyrvo": Orca(sc), "orca policy": PolicyShare(world(n, "dense", avoidance="orca")),
           "inproc": RunInProcess(sc, folder),
           "inproc porca": RunInProcess(world(n, "dense", avoidance="priority_orca"), folder)}
    done = {k: 0 for k in ref}
    runs = {"run priority": world_data(n, "dense"),
            "run priority_orca": world_data(n, "dense", avoidance="priority_orca")}
    result: dict[str, dict] = {}
    for w in sorted(windows, key=lambda w: w.first):
        gc.collect()
        advance(ref, done, w.first)
        ref["orca policy"].take()
        traffic = {k: ref[k].traffic() for k in ("inproc", "inproc porca")}
        sub = max(1, -(-w.span // (run_repeats * repeats)))     # blocks covering at least the span
        t: dict[str, list[float]] = {k: [] for k in (*ref, "orca step", "orca adjust", *runs)}
        for _ in range(run_repeats):              # each repeat: references, then both runs
            for name in ("bare", "pyrvo", "inproc", "inproc porca"):
                t[name].append(med([time_block(ref[name], sub) * 1e3 for _ in range(repeats)]))
                done[name] += sub * repeats
            t["orca step"].append(time_block(ref["orca policy"], sub * repeats) * 1e3)
            done["orca policy"] += sub * repeats
            t["orca adjust"].append(ref["orca policy"].take() * 1e3)
            for name, data in runs.items():
                t[name].append(run_per_step(data, folder, w.run_short, w.run_long, 1)[0])
        del t["orca policy"]
        pairs = {"prio/bare": ("run priority", "bare"), "prio/pyrvo": ("run priority", "pyrvo"),
                 "porca/pyrvo": ("run priority_orca", "pyrvo"), "adjust/pyrvo": ("orca adjust", "pyrvo"),
                 "bare/pyrvo": ("bare", "pyrvo"), "inproc/bare": ("inproc", "bare"),
                 "inproc/pyrvo": ("inproc", "pyrvo"), "inproc porca/pyrvo": ("inproc porca", "pyrvo")}
        # per-repeat ratios (the same stretch of time), then medians
        d = {k: med(v) for k, v in t.items()} | {
            k: med([x / y for x, y in zip(t[a], t[b])]) for k, (a, b) in pairs.items()}
        for k, (g0, w0) in traffic.items():
            g1, w1 = ref[k].traffic()
            d[f"{k} goals"], d[f"{k} warnings"] = g1 - g0, w1 - w0
        d["steps"], d["run steps"] = (w.first, done["inproc"]), (w.run_short, w.run_long)
        result[w.name] = d
    ref["inproc"].close()
    ref["inproc porca"].close()
    return result


def fmt(x: float | None) -> str:
    return "-" if x is None else (f"{x:.3g}" if x < 10 else f"{x:.1f}")


TABLE_HEAD = ("| N | density | window | steps (run) | goals | warnings | substeps | bare pymunk ms | pyrvo ms "
              "| step ms | run ms/step | run/bare | run/pyrvo | step/bare | run in-process ms | in-process/bare "
              "| in-process/pyrvo | naive ms |")


def table(rows: dict[tuple[int, str], dict[str, dict]]) -> str:
    """One row per size, density and window; goals and warnings are those begun in the window."""
    lines = [TABLE_HEAD, "|" + "---|" * (TABLE_HEAD.count("|") - 1)]
    order = sorted(rows, key=lambda k: (k[0], list(DENSITIES).index(k[1])))
    for n, d in order:
        for window, r in rows[(n, d)].items():
            (a, b), (ra, rb) = r["steps"], r["run steps"]
            lines.append(
                f"| {n:,} | {d} | {window} | {a}-{b} ({ra}-{rb}) | {r['goals']} | {r['warnings']} | {r['substeps']} "
                f"| {fmt(r['bare'])} | {fmt(r['pyrvo'])} | {fmt(r['step'])} | {fmt(r['run'])} "
                f"| {r['run'] / r['bare']:.2f} | {r['run'] / r['pyrvo']:.2f} | {r['step/bare']:.2f} "
                f"| {fmt(r['inproc'])} | {r['inproc/bare']:.2f} | {r['inproc/pyrvo']:.2f} | {fmt(r.get('naive'))} |")
    return "\n".join(lines)


def verdict(name: str, measured: float, target: float, unit: str = "") -> str:
    ok = "n/a: start-up noise exceeded the difference" if measured <= 0 else "met" if measured <= target else "MISSED"
    return f"{name}: {measured:.3g}{unit} / {target:g}{unit} = {measured / target:.2f} ({ok})"


def floor_line(bare: float, target: float, unit: str, of: str = "") -> str:
    """What the physics alone already costs against a target: a pipeline that keeps pymunk's
    contacts as ground truth cannot be cheaper than the bare pymunk step, so a target below it
    is out of reach of any such pipeline, whatever prediction and avoidance cost."""
    head = f"floor: bare pymunk alone is {bare:.3g}{unit}{of} against the {target:g}{unit} target"
    if bare >= target:
        return head + ": out of reach of any pipeline that includes the physics ground truth"
    return head + f", leaving {target - bare:.3g}{unit} for prediction, avoidance and recording"


def capacity(rows: dict[int, float], budget_ms: float = DT * 1e3) -> int:
    """Largest N with ms <= budget, interpolated log-log between (or past) measured sizes."""
    ns = sorted(rows)
    logs = [(math.log(n), math.log(rows[n])) for n in ns]
    target = math.log(budget_ms)
    if len(logs) == 1:                            # one size: assume linear scaling
        return int(ns[0] * budget_ms / rows[ns[0]])
    for (a, ta), (b, tb) in zip(logs, logs[1:]):
        if ta <= target <= tb:
            return int(math.exp(a + (target - ta) * (b - a) / (tb - ta)))
    (a, ta), (b, tb) = logs[-2], logs[-1]
    if tb < target:
        slope = max((tb - ta) / (b - a), 1.0)     # never assume better than linear
        return int(math.exp(b + (target - tb) / slope))
    return int(math.exp(logs[0][0] + (target - logs[0][1])))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes, windows and few repeats: a smoke test")
    ap.add_argument("--sizes", type=lambda s: [int(x) for x in s.split(",")], default=None)
    ap.add_argument("--density", type=lambda s: s.split(","), default=list(DENSITIES),
                    help="comma list of sparse (9 m^2 a robot) and dense (2.25 m^2, 1.0-1.5 m/s)")
    ap.add_argument("--windows", type=lambda s: s.split(","), default=list(WINDOWS),
                    help="comma list of start (the first seconds) and steady (20 s after 20 s of warm-up)")
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--target-n", type=int, default=None, help="N of the dense targets (default 1,000)")
    ap.add_argument("--no-targets", action="store_true", help="the table only")
    ap.add_argument("--json", metavar="FILE", help="also write every number measured to FILE")
    ap.add_argument("--lidar", action="store_true", help="only the lidar targets (tools/bench_lidar.py)")
    args = ap.parse_args(argv)
    if args.lidar:
        import bench_lidar
        print(bench_lidar.lines(*((200, 30, 3, True) if args.quick else ())))
        return 0
    bad = [d for d in args.density if d not in DENSITIES]
    if bad:
        ap.error(f"--density: unknown {', '.join(bad)}; expected sparse and/or dense")
    known = QUICK_WINDOWS if args.quick else WINDOWS
    if [w for w in args.windows if w not in known]:
        ap.error(f"--windows: expected start and/or steady, got {','.join(args.windows)}")
    sizes = args.sizes or ([30, 120] if args.quick else [1000, 5000, 10000])
    repeats = args.repeats or (2 if args.quick else 5)
    run_repeats = 1 if args.quick else 3
    target_n = args.target_n or (120 if args.quick else 1000)
    naive_max = 120 if args.quick else 1000
    rows: dict[tuple[int, str], dict[str, dict]] = {}
    result: dict = {"rows": {}, "targets": {}}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for n in sizes:
            windows = [known[w].sized(n) for w in args.windows]
            for d in args.density:
                rows[(n, d)] = measure(n, d, repeats, naive_max, windows, run_repeats, folder)
                result["rows"][f"{n} {d}"] = rows[(n, d)]
                print(f"measured N={n:,} {d}", file=sys.stderr, flush=True)
        print(table(rows))
        print()
        if not args.no_targets:
            windows = [known[w].sized(target_n) for w in args.windows]
            lines = targets(rows, target_n, repeats, windows, run_repeats, folder, args.quick, result)
            print("\n".join(lines))
        for d in args.density:
            for w in args.windows:
                by_n = {n: rows[(n, d)][w]["inproc"] for n in sizes if (n, d) in rows}
                cap = f"about N = {capacity(by_n):,} (interpolated)" if by_n else "n/a"
                print(f"real-time capacity, {d}, {w} window (whole run in process <= {DT * 1e3:.0f} ms a step "
                      f"at 20 Hz): {cap}")
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1, default=float))
    return 0


def targets(rows, n, repeats, windows, run_repeats, folder, quick, result) -> list[str]:
    """Every dense target as measured / target, from this run, for each window."""
    out = [f"Targets (dense world, N = {n:,}; measured / target; ratios are per repeat, then medians):"]
    by_window = dense_targets(n, max(repeats // 2, 1), windows, run_repeats, folder)
    result["targets"]["dense"] = by_window
    big = 120 if quick else 10000
    small = 30 if quick else 1000
    for w in windows:
        d = by_window[w.name]
        (a, b), (ra, rb) = d["steps"], d["run steps"]
        out.append(f" {w.name} window: steps {a}-{b} in process, {ra}-{rb} for the whole run "
                   f"({a * DT:g}-{b * DT:g} s simulated); in it priority reached {d['inproc goals']} goals "
                   f"and began {d['inproc warnings']} warnings, priority_orca {d['inproc porca goals']} and "
                   f"{d['inproc porca warnings']}")
        out.append(f"  references: bare pymunk {fmt(d['bare'])} ms, pyrvo {fmt(d['pyrvo'])} ms; whole run: "
                   f"priority {fmt(d['run priority'])} ms, priority_orca {fmt(d['run priority_orca'])} ms; "
                   f"orca policy adjust {fmt(d['orca adjust'])} ms of a {fmt(d['orca step'])} ms step")
        out.append("  " + verdict("run cpa+priority / bare pymunk", d["prio/bare"], 3.0, "x"))
        out.append(f"    in process (the run's listeners, no start-up to difference away): {d['inproc/bare']:.2f}x "
                   f"bare, {d['inproc/pyrvo']:.2f}x pyrvo ({fmt(d['inproc'])} ms a step)")
        out.append("  " + verdict("run cpa+priority / pyrvo", d["prio/pyrvo"], 0.5, "x"))
        out.append("    " + floor_line(d["bare/pyrvo"], 0.5, "x", " pyrvo"))
        out.append("  " + verdict("run cpa+priority_orca / pyrvo", d["porca/pyrvo"], 1.5, "x"))
        out.append("  " + verdict("run cpa+priority_orca in process / pyrvo", d["inproc porca/pyrvo"], 1.5, "x")
                   + f" ({fmt(d['inproc porca'])} ms a step; goal 1x)")
        out.append("    " + floor_line(d["bare/pyrvo"], 1.0, "x", " pyrvo"))
        out.append("  " + verdict("orca adjust / pyrvo", d["adjust/pyrvo"], 1.5, "x"))
        if (big, "dense") in rows and (small, "dense") in rows and w.name in rows[(big, "dense")]:
            t_big, t_small = rows[(big, "dense")][w.name], rows[(small, "dense")][w.name]
            out.append("  " + verdict(f"N={big:,} dense whole run cpa+priority", t_big["run"], 50.0, " ms"))
            out.append("  " + verdict(f"N={big:,} dense whole run in process", t_big["inproc"], 50.0, " ms"))
            out.append("  " + verdict(f"N={big:,} dense Simulation.step cpa+priority", t_big["step"], 50.0, " ms"))
            out.append("    " + floor_line(t_big["bare"], 50.0, " ms"))
            out.append(f"  t({big:,})/t({small:,}) dense: whole run {t_big['run'] / t_small['run']:.1f} "
                       f"(in process {t_big['inproc'] / t_small['inproc']:.1f}), "
                       f"step {t_big['step'] / t_small['step']:.1f}, bare pymunk "
                       f"{t_big['bare'] / t_small['bare']:.1f} (x{big // small} robots)")
    mem_n, mem_steps = (120, 3) if quick else (n, 10)
    rss = {k: rss_of_priority_orca(mem_n, k, mem_steps) for k in (10, 64)}
    result["targets"]["rss_mb"] = rss
    out.append(f"  priority_orca peak RSS, N={mem_n:,} dense, {mem_steps} steps: max_neighbors 10: "
               f"{rss[10]:.0f} MB, 64: {rss[64]:.0f} MB (bounded: no M*K^3 arrays; flat over a long run: "
               f"tools/soak.py --robots {mem_n} --density dense --policy priority_orca)")
    load_n = 500 if quick else 10000
    tb, ts, ratio = load_ratio(folder, load_n, 2 if quick else 5)
    result["targets"]["load"] = {"big_s": tb, "small_s": ts, "ratio": ratio}
    out.append("  " + verdict(f"validate {load_n:,}-robot file ({tb:.2f} s) / 2-robot file ({ts:.2f} s)",
                              ratio, 3.0, "x"))
    return out


if __name__ == "__main__":
    sys.exit(main())
