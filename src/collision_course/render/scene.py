"""What one frame shows: the simulation's fixed facts, its state at a step, and a little past.

`History` is fed every control step (even the steps that are not drawn with `--every K`), so
trails, contact counts and contact flashes are right whatever the drawing rate.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .style import Style, robot_groups


@dataclass(frozen=True)
class Wall:
    kind: str               # "segment" or "polygon"
    points: np.ndarray      # (k, 2) metres
    thickness: float


@dataclass(frozen=True)
class Facts:
    """Per-simulation facts a frame needs (they never change during a run)."""

    name: str
    ids: tuple[str, ...]
    n_robots: int
    radius: np.ndarray
    priority: np.ndarray        # robots only
    goals: np.ndarray           # (n_robots, 2), NaN where a robot has no goal
    bounds: tuple[float, float, float, float]
    walls: tuple[Wall, ...]
    dt: float
    groups: np.ndarray | None = None                        # robots' hue groups (style.robot_groups)
    extent: tuple[float, float, float, float] | None = None  # what the default view fits; None: bounds
    # robots' drives (sim/kinematics.MODELS index: 0 omni, 1 unicycle, 2 diff_drive, 3 ackermann)
    # and a car's wheelbase (m, 0 for the others); None: every robot omni
    drive: np.ndarray | None = None
    wheelbase: np.ndarray | None = None

    def __post_init__(self):
        if self.groups is None:       # facts built by hand (tests, plug-ins): hue groups from ids
            nr = self.n_robots
            starts = np.full((nr, 2), np.nan)
            object.__setattr__(self, "groups", robot_groups(self.ids[:nr], starts, self.goals))

    @classmethod
    def from_sim(cls, sim) -> Facts:
        return cls.from_scenario(sim.scenario, sim.table)

    @classmethod
    def from_scenario(cls, sc, table=None, extent=None) -> Facts:
        """The facts of a scenario (its BodyTable is built when not given: the replay has none)."""
        if table is None:
            from ..sim.state import BodyTable
            table = BodyTable.from_scenario(sc)
        goals = np.array([r.goal if r.goal is not None else (math.nan, math.nan) for r in sc.robots], float)
        goals = goals.reshape(-1, 2)
        walls = tuple(Wall(w.kind, np.array(w.points, float), float(w.thickness)) for w in sc.walls)
        bounds = _bounds(sc.world.bounds)
        starts = np.array([b.position for b in sc.bodies()], float).reshape(-1, 2)
        groups = robot_groups(table.ids[: table.n_robots], starts[: table.n_robots], goals)
        if extent is None:
            extent = scenario_extent(sc, starts, goals, walls, float(table.radius.max(initial=0.0)))
        from ..sim.kinematics import MODELS, drives_of
        drives = drives_of(sc)
        model = np.array([MODELS.index(d.model) for d in drives], np.int8)
        wheelbase = np.array([getattr(d, "wheelbase", 0.0) for d in drives], float)
        return cls(sc.name, tuple(table.ids), table.n_robots, table.radius.copy(),
                   table.priority[: table.n_robots].copy(), goals, bounds, walls,
                   float(sc.world.dt), groups, extent, model if model.any() else None,
                   wheelbase if model.any() else None)

    @property
    def view_box(self) -> tuple[float, float, float, float]:
        return self.extent if self.extent is not None else self.bounds

    @property
    def index(self) -> dict[str, int]:
        return {name: k for k, name in enumerate(self.ids)}


def padded_extent(points: np.ndarray, bounds, pad: float) -> tuple[float, float, float, float]:
    """The box around `points`, `pad` metres wider each side, inside `bounds`."""
    xmin, ymin, xmax, ymax = bounds
    pts = points[np.isfinite(points).all(axis=1)]
    if not len(pts):
        return _bounds(bounds)
    lo, hi = pts.min(axis=0) - pad, pts.max(axis=0) + pad
    box = (float(max(xmin, lo[0])), float(max(ymin, lo[1])), float(min(xmax, hi[0])), float(min(ymax, hi[1])))
    return box if box[0] < box[2] and box[1] < box[3] else _bounds(bounds)


def scenario_extent(sc, starts, goals, walls, radius: float) -> tuple[float, float, float, float]:
    """Where a run happens: starts, goals, walls and obstacles' straight paths, padded.

    Worlds are often drawn much larger than the robots' business (dense_crossing has 24 m
    bounds around a 10 m crossing); fitting this box instead of the bounds makes robots
    several times larger on screen. The padding leaves room for avoidance detours.
    """
    bounds = tuple(float(b) for b in sc.world.bounds)
    pts = [starts, goals] + [w.points for w in walls]
    for o in sc.obstacles:
        a = math.radians(o.heading)
        end = np.array(o.position) + o.speed * sc.world.duration * np.array([math.cos(a), math.sin(a)])
        pts.append(np.array([o.position, end]))
    points = np.concatenate([np.asarray(p, float).reshape(-1, 2) for p in pts])
    span = float(np.ptp(points[np.isfinite(points).all(axis=1)], axis=0).max(initial=0.0))
    return padded_extent(points, bounds, max(1.0, 6 * radius, 0.12 * span))


@dataclass(frozen=True)
class Sensor:
    """One robot's last lidar scan and its tracks, as `draw_scan` draws them (world units)."""

    robot: int
    origin: np.ndarray          # (2,) where the scan was taken
    ends: np.ndarray            # (B, 2) where each beam ended: its return, or its range
    hit: np.ndarray             # (B,) bool: the beam came back
    track_pos: np.ndarray       # (K, 2) the bodies the robot tracks, as the picture has them now
    track_vel: np.ndarray       # (K, 2)
    track_radius: np.ndarray    # (K,)


def sensor_of(sim, robot_id: str | None) -> Sensor | None:
    """The Sensor of robot `robot_id` in a lidar simulation (None without lidar or scan yet)."""
    p = getattr(sim, "perception", None)
    if robot_id is None or p is None or p.scan is None or robot_id not in sim.table.ids[: sim.nr]:
        return None
    k = sim.table.ids.index(robot_id)
    scan = p.scan
    a, r = scan.angles()[k], scan.ranges[k]
    hit = np.isfinite(r)
    reach = np.where(hit, r, scan.max_range)
    ends = scan.origin[k] + reach[:, None] * np.column_stack((np.cos(a), np.sin(a)))
    bodies = p.tracked_by(k)
    return Sensor(k, scan.origin[k].copy(), ends, hit, p.kpos[bodies].copy(), p.kvel[bodies].copy(),
                  sim.table.radius[bodies].copy())


@dataclass
class Frame:
    """Everything `draw_frame` draws, as arrays indexed like `Facts.ids`."""

    facts: Facts
    t: float
    step: int
    pos: np.ndarray             # (N, 2)
    vel: np.ndarray             # (N, 2)
    heading: np.ndarray         # (N,) rad
    flags: np.ndarray           # (n_robots,) SLOW | SPEED_UP | TURN
    done: np.ndarray            # (n_robots,)
    warn_i: np.ndarray
    warn_j: np.ndarray
    warn_ttc: np.ndarray
    predictor: str
    avoidance: str
    contacts: int = 0
    wall_contacts: int = 0
    trails: np.ndarray | None = None            # (M, N, 2), oldest first
    flashes: list[tuple[float, float, float]] = field(default_factory=list)   # x, y, age 0..1
    sensor: Sensor | None = None                # one robot's scan and tracks (lidar sensing)


class History:
    """Trails (a ring buffer of positions), contact counts and recent contacts of one run."""

    def __init__(self, facts: Facts, style: Style = Style()):  # noqa: B008  (a frozen value)
        self.facts, self.style = facts, style
        self.stride = max(1, round(0.1 / facts.dt))              # a trail point every ~0.1 s
        self.length = max(2, math.ceil(style.trail_seconds / (self.stride * facts.dt)))
        self._ring = np.zeros((self.length, len(facts.ids), 2))
        self._count = 0
        self._index = facts.index
        self.contacts = self.wall_contacts = 0
        self._recent: list[tuple[float, float, float]] = []      # t, x, y

    def observe(self, record) -> None:
        """Take in one control step: its position for the trails, its contacts."""
        if record.step % self.stride == 0:
            self._ring[self._count % self.length] = record.pos
            self._count += 1
        for ev in record.events:
            if ev.get("type") == "contact":
                self._count_contact(ev)
                x, y = ev["point"]
                self._recent.append((float(ev["t"]), float(x), float(y)))
        span = self.style.flash_seconds
        self._recent = [c for c in self._recent if record.t - c[0] <= span]

    def _count_contact(self, ev: dict) -> None:
        """The same rule as metrics.json: walls apart, obstacle-obstacle contacts not counted."""
        if ev["b"] == "wall":
            self.wall_contacts += 1
        elif min(self._index[ev["a"]], self._index[ev["b"]]) < self.facts.n_robots:
            self.contacts += 1

    def trails(self, now: np.ndarray) -> np.ndarray:
        """Stored points oldest first, then the current position so a trail reaches its robot."""
        n = min(self._count, self.length)
        order = (np.arange(n) + self._count - n) % self.length
        return np.concatenate([self._ring[order], now[None]], axis=0)

    def flashes(self, t: float) -> list[tuple[float, float, float]]:
        span = self.style.flash_seconds
        return [(x, y, max(0.0, (t - tc) / span)) for tc, x, y in self._recent if t - tc <= span]

    def frame(self, sim, record, scan: str | None = None) -> Frame:
        """The frame of a step record (the state at the start of that step); with `scan`, that
        robot's lidar scan and tracks."""
        fc = record.forecast
        return Frame(self.facts, record.t, record.step, record.pos, record.vel, record.heading,
                     np.asarray(record.flags), record.done, fc.i, fc.j, fc.ttc,
                     sim.predictor_spec.kind, sim.avoidance_spec.kind, self.contacts,
                     self.wall_contacts, self.trails(record.pos), self.flashes(record.t), sensor_of(sim, scan))

    def state_frame(self, sim) -> Frame:
        """The simulation's state now, without a forecast: before the first step, after the last."""
        st = sim.state()
        z = np.empty(0, np.int64)
        nr = self.facts.n_robots
        return Frame(self.facts, st["t"], sim.step_index, st["pos"], st["vel"], st["heading"],
                     np.zeros(nr, np.int8), st["done"], z, z, np.empty(0), sim.predictor_spec.kind,
                     sim.avoidance_spec.kind, self.contacts, self.wall_contacts,
                     self.trails(st["pos"]), self.flashes(st["t"]))


def _bounds(b) -> tuple[float, float, float, float]:
    xmin, ymin, xmax, ymax = b
    return (float(xmin), float(ymin), float(xmax), float(ymax))
