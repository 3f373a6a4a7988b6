"""What one frame shows: the simulation's fixed facts, its state at a step, and a little past.

`History` is fed every control step (even the steps that are not drawn with `--every K`), so
trails, contact counts and contact flashes are right whatever the drawing rate.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .style import Style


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

    @classmethod
    def from_sim(cls, sim) -> Facts:
        sc = sim.scenario
        goals = np.array([r.goal if r.goal is not None else (math.nan, math.nan) for r in sc.robots], float)
        walls = tuple(Wall(w.kind, np.array(w.points, float), float(w.thickness)) for w in sc.walls)
        table = sim.table
        return cls(sc.name, tuple(table.ids), table.n_robots, table.radius.copy(),
                   table.priority[: table.n_robots].copy(), goals.reshape(-1, 2),
                   _bounds(sc.world.bounds), walls, float(sim.dt))

    @property
    def index(self) -> dict[str, int]:
        return {name: k for k, name in enumerate(self.ids)}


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

    def frame(self, sim, record) -> Frame:
        """The frame of a step record (the state at the start of that step)."""
        fc = record.forecast
        return Frame(self.facts, record.t, record.step, record.pos, record.vel, record.heading,
                     np.asarray(record.flags), record.done, fc.i, fc.j, fc.ttc,
                     sim.predictor_spec.kind, sim.avoidance_spec.kind, self.contacts,
                     self.wall_contacts, self.trails(record.pos), self.flashes(record.t))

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
