"""Thesis-style PNG plots of a run's output folder: `collision-course plot DIR` or `run --plots`.

Reads only the files a run writes (trajectory.csv or .parquet, events.jsonl, metrics.json), so any run,
old or new, can be plotted. Radii (the contact threshold) and goals are not in those files; they
come from the scenario when one is given or a `scenario.yaml` sits in the folder.

Figures are made with `matplotlib.figure.Figure` on the Agg canvas, never pyplot, so plotting
changes no global backend and leaks no open figures.
"""
from __future__ import annotations

import json
import re
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure

from ..errors import UserError
from ..registry import PREDICTORS
from ..scenario import load_scenario
from ..study.figures import rendering
from ..study.trajectory import read_trajectory, trajectory_path

MAX_PAIRS = 4
MAX_SPEED_ROBOTS = 6        # more than this: only the chosen pairs' robots (or the busiest)
MARKS = {"slow": ("v", "tab:orange"), "speed_up": ("^", "tab:green"), "turn": ("D", "tab:purple"),
         "restore": ("o", "0.5")}


@dataclass
class RunData:
    """A run's trajectories as (T, N) arrays, its events, metrics and (if known) scenario facts."""

    ids: list[str]
    n_robots: int
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    speed: np.ndarray
    events: list[dict]
    metrics: dict
    radius: np.ndarray | None = None
    bounds: tuple | None = None
    goals: dict = field(default_factory=dict)

    def index(self, name: str) -> int:
        try:
            return self.ids.index(name)
        except ValueError:
            raise UserError(f"--pairs: no body {name!r} in this run (ids: {', '.join(self.ids[:8])}...)") from None

    @property
    def dt(self) -> float:
        steps = self.metrics.get("steps") or 0
        return self.metrics["t_reached"] / steps if steps else float(np.diff(self.t[:2])[0] if len(self.t) > 1 else 1.0)


def load_run(folder: str | Path, scenario=None) -> RunData:
    folder = Path(folder)
    if trajectory_path(folder) is None:
        raise UserError(f"{folder}: no trajectory.csv or trajectory.parquet; expected the output folder "
                        f"of `collision-course run`")
    for name in ("events.jsonl", "metrics.json"):
        if not (folder / name).is_file():
            raise UserError(f"{folder}: no {name}; expected the output folder of `collision-course run`")
    metrics = json.loads((folder / "metrics.json").read_text())
    events = [json.loads(line) for line in (folder / "events.jsonl").read_text().splitlines() if line.strip()]
    traj = read_trajectory(folder)
    run = RunData(traj.ids, int(metrics.get("robots", len(traj.ids))), traj.t, traj.x, traj.y, traj.speed,
                  events, metrics)
    _add_scenario(run, scenario if scenario is not None else _scenario_beside(folder))
    return run


def _scenario_beside(folder: Path):
    path = folder / "scenario.yaml"
    return path if path.is_file() else None


def _add_scenario(run: RunData, scenario) -> None:
    if scenario is None:
        return
    if not hasattr(scenario, "bodies"):
        scenario = load_scenario(scenario)
    radius = {b.id: b.radius for b in scenario.bodies()}
    if set(run.ids) <= set(radius):
        run.radius = np.array([radius[i] for i in run.ids])
    run.bounds = tuple(scenario.world.bounds)
    run.goals = {r.id: tuple(r.goal) for r in scenario.robots if r.goal is not None}


def parse_pairs(text: str | None) -> list[tuple[str, str]] | None:
    if not text:
        return None
    pairs = []
    for item in text.split(","):
        a, sep, b = item.strip().partition(":")
        if not sep or not a or not b:
            raise UserError(f"--pairs {text!r}: expected A:B[,C:D...], e.g. r1:r2")
        pairs.append((a, b))
    return pairs


def choose_pairs(run: RunData, k: int = MAX_PAIRS) -> list[tuple[str, str]]:
    """Pairs that touched first, then the most warned, else the closest approaches among robots."""
    robots = set(run.ids[: run.n_robots])
    touched = Counter((e["a"], e["b"]) for e in run.events if e["type"] == "contact" and e["b"] != "wall")
    warned = Counter((e["a"], e["b"]) for e in run.events if e["type"] == "warning")
    chosen: list[tuple[str, str]] = []
    for pair, _ in touched.most_common() + warned.most_common():
        if pair not in chosen and (pair[0] in robots or pair[1] in robots):
            chosen.append(pair)
        if len(chosen) == k:
            return chosen
    return chosen or _closest_pairs(run, k)


def _closest_pairs(run: RunData, k: int) -> list[tuple[str, str]]:
    n = min(run.n_robots, 100)
    if n < 2:
        return []
    dx = run.x[:, :n, None] - run.x[:, None, :n]
    dy = run.y[:, :n, None] - run.y[:, None, :n]
    closest = np.hypot(dx, dy).min(axis=0)
    i, j = np.triu_indices(n, 1)
    order = np.argsort(closest[i, j])[:k]
    return [(run.ids[i[m]], run.ids[j[m]]) for m in order]


def plot_run(folder: str | Path, scenario=None, pairs=None, out: str | Path | None = None) -> list[Path]:
    """Write trajectories.png, los_angle.png, distance.png and speed.png; return their paths."""
    run = load_run(folder, scenario)
    out = Path(out) if out else Path(folder) / "plots"
    out.mkdir(parents=True, exist_ok=True)
    chosen = pairs or choose_pairs(run)
    for a, b in chosen:
        run.index(a), run.index(b)
    written = [plot_trajectories(run, out / "trajectories.png")]
    if chosen:
        window = _los_window(scenario if scenario is not None else _scenario_beside(Path(folder)))
        written += [plot_los_angles(run, chosen, out / "los_angle.png", window_radius=window),
                    plot_distances(run, chosen, out / "distance.png")]
    written.append(plot_speeds(run, out / "speed.png", chosen))
    return written


def _save(fig: Figure, path: Path) -> Path:
    with rendering():
        fig.savefig(path, dpi=110)
    return path


def _legend_outside(ax, **kw) -> None:
    """The legend right of the axes (the figure is laid out around it): it never covers data."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize=8, **kw)


def natural_key(name: str):
    """r2 before r10: digit runs compare as numbers."""
    return [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", name)]


def _contacts(run: RunData) -> list[dict]:
    return [e for e in run.events if e["type"] == "contact"]


def plot_trajectories(run: RunData, path: Path) -> Path:
    """Paths in the plane (the thesis's Figure 12): start o, end s, goals *, contacts x."""
    fig = Figure(figsize=(7.6, 6.4), layout="constrained")
    ax = fig.add_subplot()
    colors = _robot_colors(run.n_robots)
    for k, name in enumerate(run.ids):
        robot = k < run.n_robots
        style = dict(color=colors[k], lw=1.6) if robot else dict(color="0.45", lw=1.2, ls="--")
        ax.plot(run.x[:, k], run.y[:, k], label=name if robot and run.n_robots <= 12 else None, **style)
        ax.plot(run.x[0, k], run.y[0, k], "o", color=style["color"], ms=6)
        ax.plot(run.x[-1, k], run.y[-1, k], "s", color=style["color"], ms=5)
        if name in run.goals:
            ax.plot(*run.goals[name], "*", color=style["color"], ms=11, mec="k", mew=0.5)
    hits = _contacts(run)
    if hits:
        pts = np.array([e["point"] for e in hits])
        ax.plot(pts[:, 0], pts[:, 1], "x", color="red", ms=8, mew=2, label=f"contact ({len(hits)})")
    if run.bounds:
        xmin, ymin, xmax, ymax = run.bounds
        ax.plot([xmin, xmax, xmax, xmin, xmin], [ymin, ymin, ymax, ymax, ymin], color="0.3", lw=1)
    ax.plot([], [], "ko", ms=5, label="start")
    ax.plot([], [], "ks", ms=5, label="end")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set(xlabel="x (m)", ylabel="y (m)",
           title=f"{run.metrics.get('scenario', '')}: trajectories ({run.metrics.get('predictor')}, "
                 f"{run.metrics.get('avoidance')})")
    ax.grid(alpha=0.3)
    _legend_outside(ax, ncol=2 if run.n_robots > 12 else 1)
    return _save(fig, path)


def _robot_colors(n: int) -> list:
    cmap = colormaps["tab10" if n <= 10 else "tab20"]
    return [cmap(k % cmap.N) for k in range(n)]


def _pair_series(run: RunData, a: str, b: str):
    i, j = run.index(a), run.index(b)
    return run.x[:, j] - run.x[:, i], run.y[:, j] - run.y[:, i]


def _warning_spans(run: RunData, a: str, b: str) -> list[tuple[float, float]]:
    spans, start = [], None
    for e in run.events:
        if {e.get("a"), e.get("b")} != {a, b}:
            continue
        if e["type"] == "warning" and start is None:
            start = e["t"]
        elif e["type"] == "warning_end" and start is not None:
            spans.append((start, e["t"]))
            start = None
    if start is not None:
        spans.append((start, float(run.t[-1])))
    return spans


def _break_wraps(t: np.ndarray, *series: np.ndarray):
    """Insert a gap wherever the wrapped angle jumps across +/-180 deg, so no line crosses the plot."""
    jump = np.flatnonzero(np.abs(np.diff(series[0])) > 180.0) + 1
    return [np.insert(np.asarray(s, float), jump, np.nan) for s in (t, *series)]


def _los_window(scenario) -> float | None:
    """The R of the run's +/-E window when it is not the pair's sum of radii (the MATLAB's 0.2)."""
    if scenario is None:
        return None
    if not hasattr(scenario, "predictor"):
        scenario = load_scenario(scenario)
    spec = scenario.predictor
    predictor = PREDICTORS.get(spec.kind)
    return predictor.window_radius(predictor.Options.model_validate(spec.options))


def plot_los_angles(run: RunData, pairs, path: Path, window_radius: float | None = None) -> Path:
    """The line-of-sight angle of each pair over time, with its +/-E window (the thesis's Figure 13).

    lambda is wrapped into (-180, 180] deg, as atan2 gives it (the thesis's MATLAB never unwraps
    it either); E = asin(R / D) with R = `window_radius` (the MATLAB's 0.2) or, by default, the
    pair's sum of radii when the scenario is known. Dots mark the samples at which the pair was
    warned; x is seconds, so runs with different control steps compare.
    """
    fig = Figure(figsize=(7.5, 4.4))
    ax = fig.add_subplot()
    for a, b in pairs:
        dx, dy = _pair_series(run, a, b)
        lam = np.degrees(np.arctan2(dy, dx))
        line, = ax.plot(*_break_wraps(run.t, lam), "-+", lw=1.4, ms=5, label=f"{a}-{b}: \u03bb")
        color = line.get_color()
        R = window_radius
        if R is None and run.radius is not None:
            R = float(run.radius[run.index(a)] + run.radius[run.index(b)])
        if R is not None:
            E = np.degrees(np.arcsin(np.clip(R / np.maximum(np.hypot(dx, dy), 1e-300), 0.0, 1.0)))
            t, _, lo, hi = _break_wraps(run.t, lam, lam - E, lam + E)
            ax.fill_between(t, lo, hi, color=color, alpha=0.18, lw=0)
            ax.plot(t, lo, ls="--", lw=0.9, color=color, label=f"{a}-{b}: \u03bb \u00b1 E (R = {R:g} m)")
            ax.plot(t, hi, ls="--", lw=0.9, color=color)
        warned = np.zeros(len(run.t), bool)
        for s0, s1 in _warning_spans(run, a, b):
            warned |= (run.t >= s0 - 1e-9) & (run.t < s1 - 1e-9)
        if warned.any():
            ax.plot(run.t[warned], lam[warned], "o", color=color, ms=4, mec="k", mew=0.4,
                    label=f"{a}-{b}: warned")
    ax.set_ylim(-180, 180)
    ax.set_yticks(np.arange(-180, 181, 45))
    title = "Line-of-sight angle, wrapped to (-180\u00b0, 180\u00b0]"
    if window_radius is None and run.radius is None:
        title += " (no \u00b1E: pass --scenario)"
    ax.set(xlabel="t (s)", ylabel="LOS angle \u03bb (deg)", title=title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2 if len(pairs) > 2 else 1, loc="best")
    return _save(fig, path)


def plot_distances(run: RunData, pairs, path: Path) -> Path:
    """Centre distance of each pair over time, with its contact threshold (sum of radii).

    The threshold is one legend entry: one dashed line when every pair shares it, else a
    dashed line per pair in the pair's colour under a single "contact threshold" entry.
    """
    fig = Figure(figsize=(8.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    thresholds, any_hit = [], False
    lines = []
    for a, b in pairs:
        dx, dy = _pair_series(run, a, b)
        line, = ax.plot(run.t, np.hypot(dx, dy), lw=1.6, label=f"{a}-{b}")
        lines.append(line)
        if run.radius is not None:
            thresholds.append(float(run.radius[run.index(a)] + run.radius[run.index(b)]))
        hits = [e["t"] for e in _contacts(run) if {e["a"], e["b"]} == {a, b}]
        if hits:
            any_hit = True
            ax.plot(hits, np.interp(hits, run.t, np.hypot(dx, dy)), "x", color="red", ms=8, mew=2)
    if thresholds and len(set(thresholds)) == 1:
        ax.axhline(thresholds[0], color="0.3", ls="--", lw=1,
                   label=f"contact threshold {thresholds[0]:g} m (sum of radii)")
    elif thresholds:
        for line, touch in zip(lines, thresholds):
            ax.axhline(touch, color=line.get_color(), ls="--", lw=1)
        ax.plot([], [], color="0.3", ls="--", lw=1, label="contact threshold (sum of radii), per pair")
    if any_hit:
        ax.plot([], [], "x", color="red", ms=8, mew=2, ls="none", label="contact")
    title = "Distance between pairs"
    if run.radius is None:
        title += " (contact threshold unknown: pass --scenario)"
    ax.set(xlabel="t (s)", ylabel="centre distance (m)", title=title)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    _legend_outside(ax)
    return _save(fig, path)


def speed_robots(run: RunData, pairs) -> tuple[list[str], str]:
    """Which robots speed.png shows, sorted by name, and how the title says so.

    Up to MAX_SPEED_ROBOTS robots: all of them. More: the robots of the chosen pairs (the
    ones the other plots show), else the busiest (most maneuvers).
    """
    robots = run.ids[: run.n_robots]
    if len(robots) <= MAX_SPEED_ROBOTS:
        return sorted(robots, key=natural_key), ""
    in_pairs = [n for pair in (pairs or []) for n in pair if n in robots]
    chosen = list(dict.fromkeys(in_pairs))[: 2 * MAX_PAIRS]
    how = "robots of the chosen pairs"
    if not chosen:
        moves = Counter(e["robot"] for e in run.events if e["type"] == "maneuver")
        chosen = [n for n, _ in moves.most_common(MAX_SPEED_ROBOTS)] or list(robots[:MAX_SPEED_ROBOTS])
        how = "busiest robots"
    return sorted(chosen, key=natural_key), f" ({how}: {len(chosen)} of {len(robots)})"


def plot_speeds(run: RunData, path: Path, pairs=None) -> Path:
    """Speed of each shown robot over time, with its maneuvers marked where they began."""
    fig = Figure(figsize=(8.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    moves = [e for e in run.events if e["type"] == "maneuver"]
    shown, more = speed_robots(run, pairs)
    colors = _robot_colors(len(shown))
    for c, name in enumerate(shown):
        k = run.index(name)
        ax.plot(run.t, run.speed[:, k], color=colors[c], lw=1.4, label=name)
        for e in moves:
            if e["robot"] == name:
                marker, color = MARKS.get(e["action"], ("o", "k"))
                ax.plot(e["t"], np.interp(e["t"], run.t, run.speed[:, k]), marker, color=color, ms=6, mec="k", mew=0.4)
    for action, (marker, color) in MARKS.items():
        if any(e["action"] == action and e["robot"] in shown for e in moves):
            ax.plot([], [], marker, color=color, mec="k", mew=0.4, ls="none", label=f"maneuver: {action}")
    ax.set(xlabel="t (s)", ylabel="speed (m/s)", title="Speed profiles, maneuvers marked" + more)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    _legend_outside(ax)
    return _save(fig, path)
