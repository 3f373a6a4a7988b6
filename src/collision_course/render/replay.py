"""A recorded run (`run --out DIR`) as a sequence of frames, for `collision-course view DIR`.

The folder holds everything a frame needs: trajectory.csv or trajectory.parquet (positions,
headings, speeds at each recorded step, read by `study.trajectory.read_trajectory`), events.jsonl (warnings, contacts, maneuvers, goals) and scenario.yaml (radii,
priorities, goals, walls). `Recording.frame(m)` rebuilds the frame of the m-th recorded time
with the same rules as the live `History` (trails of the last few seconds, contacts counted
as in metrics.json, contact markers fading over `Style.flash_seconds`), so a replay looks like
the live run did.

Two things are not in the files and are approximated: the velocity is the recorded speed
along the recorded heading, and a warning's time to contact is the one it had when it began.
Maneuver badges show every action started since the robot's last "restore".
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..errors import UserError
from ..sim.types import SLOW, SPEED_UP, TURN
from ..study.trajectory import read_trajectory, trajectory_path
from .scene import Facts, Frame, padded_extent
from .style import Style

ACTION_BITS = {"slow": SLOW, "speed_up": SPEED_UP, "turn": TURN}
NEEDED = ("events.jsonl", "scenario.yaml")


def is_run_folder(path: str | Path) -> bool:
    return Path(path).is_dir()


def _read_events(path: Path) -> list[dict]:
    out = []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            raise UserError(f"{path}:{n}: not a JSON line") from None
    return out


class Recording:
    """Frames of a recorded run, by index of its recorded times."""

    def __init__(self, folder: str | Path, style: Style | None = None):
        from ..scenario import load_scenario

        folder = Path(folder)
        path = trajectory_path(folder)
        if path is None:
            raise UserError(f"{folder}: no trajectory.csv or trajectory.parquet; expected the output folder "
                            f"of `collision-course run`")
        for name in NEEDED:
            if not (folder / name).is_file():
                raise UserError(f"{folder}: no {name}; expected the output folder of `collision-course run`")
        self.folder, self.style = folder, style or Style()
        self.scenario = load_scenario(folder / "scenario.yaml")
        metrics_path = folder / "metrics.json"
        metrics = json.loads(metrics_path.read_text()) if metrics_path.is_file() else {}
        facts = Facts.from_scenario(self.scenario)
        traj = read_trajectory(path)
        if tuple(traj.ids) != facts.ids:
            raise UserError(f"{path}: bodies {traj.ids[:4]}... do not match scenario.yaml's "
                            f"{list(facts.ids[:4])}...")
        self.times, self.pos, self.heading, speed = traj.t, traj.pos, np.radians(traj.heading), traj.speed
        self.vel = speed[..., None] * np.stack((np.cos(self.heading), np.sin(self.heading)), axis=-1)
        walls = [w.points for w in facts.walls]
        where = np.concatenate([self.pos.reshape(-1, 2)] + walls)      # everywhere the run went
        pad = 2 * float(facts.radius.max(initial=0.0)) + 0.5
        self.facts = Facts.from_scenario(self.scenario, extent=padded_extent(where, facts.bounds, pad))
        self.predictor = metrics.get("predictor") or self.scenario.predictor.kind
        self.avoidance = metrics.get("avoidance") or self.scenario.avoidance.kind
        self.dt = float(self.scenario.world.dt)
        self._index_events(_read_events(folder / "events.jsonl"))

    def __len__(self) -> int:
        return len(self.times)

    def _index_events(self, events: list[dict]) -> None:
        index = self.facts.index
        nr = self.facts.n_robots
        # contacts: counted as in metrics.json (walls apart, obstacle-obstacle not at all)
        ct, cx, cy, robot_contact, wall = [], [], [], [], []
        open_warn: dict[tuple[int, int], tuple[float, float]] = {}
        spans: list[tuple[float, float, int, int, float]] = []
        flag_events: list[tuple[float, int, int]] = []
        goals: list[tuple[float, int]] = []
        for ev in events:
            kind, t = ev.get("type"), float(ev.get("t", 0.0))
            if kind == "contact":
                is_wall = ev.get("b") == "wall"
                if not is_wall and (ev["a"] not in index or ev["b"] not in index):
                    continue
                ct.append(t)
                cx.append(float(ev["point"][0]))
                cy.append(float(ev["point"][1]))
                wall.append(is_wall)
                robot_contact.append(not is_wall and min(index[ev["a"]], index[ev["b"]]) < nr)
            elif kind in ("warning", "warning_end") and ev.get("a") in index and ev.get("b") in index:
                key = (index[ev["a"]], index[ev["b"]])
                if kind == "warning":
                    ttc = ev.get("ttc")
                    open_warn[key] = (t, math.inf if ttc is None else float(ttc))
                elif key in open_warn:
                    t0, ttc = open_warn.pop(key)
                    spans.append((t0, t, key[0], key[1], ttc))
            elif kind == "maneuver" and ev.get("robot") in index:
                k = index[ev["robot"]]
                flag_events.append((t, k, ACTION_BITS.get(str(ev.get("action")), 0)))
            elif kind == "goal_reached" and ev.get("robot") in index:
                goals.append((t, index[ev["robot"]]))
        for (i, j), (t0, ttc) in open_warn.items():
            spans.append((t0, math.inf, i, j, ttc))
        self.contact_t = np.array(ct)
        self.contact_xy = np.column_stack((cx, cy)) if ct else np.empty((0, 2))
        self.contact_robot = np.array(robot_contact, bool)
        self.contact_wall = np.array(wall, bool)
        w = np.array(spans, float).reshape(-1, 5)
        self.warn_start, self.warn_end = w[:, 0], w[:, 1]
        self.warn_i, self.warn_j, self.warn_ttc = w[:, 2].astype(int), w[:, 3].astype(int), w[:, 4]
        self._flags = self._flag_table(flag_events, nr)
        self._goal_t = np.full(nr, math.inf)
        for t, k in goals:
            if k < nr:
                self._goal_t[k] = min(self._goal_t[k], t)

    def _flag_table(self, flag_events, nr: int) -> np.ndarray:
        """(T, n_robots) maneuver flags at each recorded time: actions since the last restore."""
        table = np.zeros((len(self.times), nr), np.int8)
        current = np.zeros(nr, np.int8)
        flag_events.sort(key=lambda e: e[0])
        m = 0
        for row, t in enumerate(self.times.tolist()):
            while m < len(flag_events) and flag_events[m][0] <= t + 1e-9:
                _, k, bit = flag_events[m]
                if k < nr:
                    current[k] = (current[k] | bit) if bit else 0
                m += 1
            table[row] = current
        return table

    # --- frames ---------------------------------------------------------------------------
    def frame(self, m: int) -> Frame:
        m = int(np.clip(m, 0, len(self.times) - 1))
        t = float(self.times[m])
        step = int(round(t / self.dt))
        until = t + self.dt * (1 - 1e-6)          # the live frame of a step has counted its contacts
        seen = self.contact_t < until
        active = (self.warn_start <= t + 1e-9) & (t + 1e-9 < self.warn_end)
        span = self.style.flash_seconds
        recent = seen & (t - self.contact_t <= span)
        flashes = [(float(x), float(y), max(0.0, (t - tc) / span))
                   for tc, (x, y) in zip(self.contact_t[recent].tolist(), self.contact_xy[recent].tolist())]
        return Frame(self.facts, t, step, self.pos[m], self.vel[m], self.heading[m], self._flags[m],
                     self._goal_t <= t + 1e-9, self.warn_i[active], self.warn_j[active], self.warn_ttc[active],
                     self.predictor, self.avoidance, int((seen & self.contact_robot).sum()),
                     int((seen & self.contact_wall).sum()), self.trails(m), flashes)

    def trails(self, m: int) -> np.ndarray:
        """Recorded positions of the last `trail_seconds`, a point about every 0.1 s, oldest first."""
        t = self.times[m]
        first = int(np.searchsorted(self.times, t - self.style.trail_seconds - 1e-9))
        rec_dt = float(np.median(np.diff(self.times))) if len(self.times) > 1 else self.dt
        stride = max(1, round(0.1 / max(rec_dt, 1e-9)))
        rows = list(range(m, first - 1, -stride))[::-1]
        return self.pos[rows]

    # --- seeking --------------------------------------------------------------------------
    def index_at(self, t: float) -> int:
        return int(np.clip(np.searchsorted(self.times, t - 1e-9), 0, len(self.times) - 1))

    def event_times(self, kind: str) -> np.ndarray:
        """Sorted times of contacts (robot contacts and wall contacts) or of warning onsets."""
        return np.sort(self.contact_t if kind == "contact" else self.warn_start)

    def next_index(self, m: int, kind: str, direction: int = 1) -> int | None:
        """The first frame showing the next (or previous) contact or warning after frame m, if any.

        A contact during the step from t to t + dt is shown in the frame at t (as live).
        """
        times = self.event_times(kind)
        lead = self.dt * (1 - 1e-6) if kind == "contact" else 0.0
        t = float(self.times[int(np.clip(m, 0, len(self.times) - 1))])
        if direction > 0:
            later = times[times > t + lead + 1e-9]
            return self.index_at(float(later[0]) - lead) if len(later) else None
        earlier = times[times < t + lead - 1e-9]
        earlier = earlier[[self.index_at(float(x) - lead) < m for x in earlier]] if len(earlier) else earlier
        return self.index_at(float(earlier[-1]) - lead) if len(earlier) else None
