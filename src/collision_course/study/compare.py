"""`compare`: the same scenarios and seeds under several policies, on the same physics.

Every (scenario, policy, seed) is one headless run with the full metrics (avoidance_metrics.py
included). `none` runs first for each scenario and seed, so its contacts are the passive twin
the other policies' risk ratios divide by. Seeds are scenario.seed, +1, ... +N-1, and each seed is
validated again from the scenario's document with that seed (a `Source`), as `measure`,
`sweep` and the Gym env do: a generated scenario (`generate:`) gets its own layout for every
seed. A scenario without randomness (no sensing noise, no generator) gives the same run for
every seed, and its intervals have zero width, which is the truth rather than a defect.

Intervals: mean +/- t(0.975, n-1) s / sqrt(n) over seeds (Student t), null for one seed.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..scenario.loader import read_yaml, scenario_from_data
from ..scenario.schema import PluginSpec, Scenario
from ..sim.simulation import Simulation
from .figures import rendering
from .intervals import mean_interval
from .metrics import MetricsCollector
from .recording import prepare_out_dir, write_atomic, write_json

# (metrics.json key, column title, lower is better?)
COLUMNS = [
    ("robot_contacts", "contacts", True),
    ("contact_rate_per_robot_hour", "contacts / robot-h", True),
    ("risk_ratio", "risk ratio", True),
    ("min_separation", "min sep. (m)", False),
    ("success", "success", False),
    ("time_to_goal_mean", "time to goal (s)", True),
    ("extra_time_ratio_mean", "extra time", True),
    ("top_priority_extra_time_ratio", "top-priority extra time", True),
    ("path_length_ratio_mean", "path ratio", True),
    ("maneuvers_per_robot", "maneuvers / robot", True),
    ("deadlocks", "deadlocks", True),
    ("efficacy", "efficacy", False),
    ("wall_time_s", "wall time (s)", True),
]

# the range of the quantities that cannot be negative (or exceed 1): with few seeds the
# symmetric t interval of a skewed one, wall time say, spills below 0, which nothing can be
INF = math.inf
RANGES = {"robot_contacts": (0.0, INF), "contact_rate_per_robot_hour": (0.0, INF), "risk_ratio": (0.0, INF),
          "success": (0.0, 1.0), "time_to_goal_mean": (0.0, INF), "path_length_ratio_mean": (0.0, INF),
          "maneuvers_per_robot": (0.0, INF), "deadlocks": (0.0, INF), "wall_time_s": (0.0, INF)}


class Source:
    """A scenario document that is validated again for every seed, so `generate:` re-draws.

    `first` is the document at its own seed, validated at once (with line numbers in any
    error), before a single run starts.
    """

    def __init__(self, data: dict, src: str, node=None):
        self.data, self.src = data, src
        self.first = scenario_from_data(data, src, node)

    @classmethod
    def from_path(cls, path: str | Path) -> Source:
        data, node, src = read_yaml(path)
        return cls(data, src, node)

    @property
    def name(self) -> str:
        return self.first.name

    @property
    def seed(self) -> int:
        return self.first.seed

    def at(self, seed: int) -> Scenario:
        """The scenario with this seed: its own layout when it is generated."""
        if seed == self.first.seed:
            return self.first
        return scenario_from_data(dict(self.data, seed=seed), self.src)


def with_policy(sc: Scenario, policy: str, seed: int | None = None) -> Scenario:
    """The scenario under `policy` (its own options kept if it already names that policy).

    A new `seed` here only changes the noise draws, never a generated layout: re-seed through
    `Source.at` for that.
    """
    spec = sc.avoidance if sc.avoidance.kind == policy else PluginSpec(kind=policy)
    return sc.model_copy(update={"avoidance": spec, "seed": sc.seed if seed is None else seed})


def run_one(sc: Scenario, freeze_gc: bool = False) -> dict:
    collector = MetricsCollector(risk_ratio=True)
    sim = Simulation(sc, listeners=[collector], keep_events=False).run(freeze_gc=freeze_gc)
    out = collector.summary(sim)
    out.pop("per_robot", None)
    return out


def compare(scenarios: list[Source], policies: list[str], seeds: int,
            progress: Callable[[str], None] | None = None,
            on_row: Callable[[list[dict]], None] | None = None, freeze_gc: bool = False) -> list[dict]:
    """One row per (scenario, policy, seed); `none` first so the twins are cached.

    Each seed is its own validation of the document (`Source.at`): generated robots are drawn
    again. `on_row` receives the rows so far after each run (the CLI keeps a partial
    compare.json). `freeze_gc` is passed to every `Simulation.run` (the CLI opts in).
    """
    order = sorted(policies, key=lambda p: p != "none")
    rows = []
    for source in scenarios:
        for k in range(seeds):
            sc = source.at(source.seed + k)
            for policy in order:
                m = run_one(with_policy(sc, policy), freeze_gc)
                rows.append({"scenario": sc.name, "policy": policy, "seed": sc.seed, "metrics": m})
                if on_row:
                    on_row(rows)
                if progress:
                    progress(f"{sc.name} seed {sc.seed} {policy}: contacts {m['robot_contacts']}, "
                             f"success {m['success']}, {m['wall_time_s']:.2f} s")
    return rows


def aggregate(rows: list[dict], policies: list[str]) -> dict:
    """{scenario: {policy: {metric: interval}}} in the order given."""
    out: dict = {}
    for name in dict.fromkeys(r["scenario"] for r in rows):
        out[name] = {}
        for p in policies:
            mine = [r["metrics"] for r in rows if r["scenario"] == name and r["policy"] == p]
            out[name][p] = {key: mean_interval([m.get(key) for m in mine], RANGES.get(key))
                            for key, _, _ in COLUMNS}
    return out


def _cell(iv: dict) -> str:
    if iv["mean"] is None:
        return "n/a"
    m = iv["mean"]
    text = f"{m:.3g}" if abs(m) < 1000 else f"{m:.0f}"
    if iv["lo"] is not None and iv["hi"] - iv["lo"] > 1e-12:
        text += f" [{iv['lo']:.3g}, {iv['hi']:.3g}]"
    return text


def markdown(agg: dict, seeds: int) -> str:
    lines = [f"# collision-course compare ({seeds} seed{'s' if seeds != 1 else ''}; mean [95% interval])", ""]
    for name, by_policy in agg.items():
        lines += [f"## {name}", "", "| policy | " + " | ".join(t for _, t, _ in COLUMNS) + " |",
                  "|---|" + "---|" * len(COLUMNS)]
        for p, cols in by_policy.items():
            lines.append(f"| {p} | " + " | ".join(_cell(cols[k]) for k, _, _ in COLUMNS) + " |")
        lines.append("")
    return "\n".join(lines)


def plot(agg: dict, out: Path) -> list[Path]:
    """contacts_vs_extra_time.png: one panel per scenario, a point per policy with its intervals."""
    from matplotlib.figure import Figure  # deferred: matplotlib is slow to import

    names = list(agg)
    cols = min(3, len(names))
    rows = math.ceil(len(names) / cols)
    fig = Figure(figsize=(4.6 * cols, 3.8 * rows))   # its own canvas: no pyplot, no global backend
    axes = fig.subplots(rows, cols, squeeze=False)
    for ax, name in zip(axes.flat, names):
        _panel(ax, name, agg[name])
    for ax in list(axes.flat)[len(names):]:
        ax.set_visible(False)
    path = out / "contacts_vs_extra_time.png"
    with rendering():
        fig.tight_layout()
        fig.savefig(path, dpi=110)
    return [path]


MARKERS = "osD^v<>"


def spread(xs: list[float], ys: list[float], x_tol: float, y_tol: float, step: float) -> list[float]:
    """x offsets that set apart points lying on top of each other (within the tolerances).

    Deterministic (no random jitter): each cluster of coinciding points is fanned out
    symmetrically around its true x by `step`, so the picture is the same on every run.
    """
    offsets = [0.0] * len(xs)
    clusters: list[list[int]] = []
    for k, (x, y) in enumerate(zip(xs, ys)):
        for cl in clusters:
            j = cl[0]
            if abs(xs[j] - x) <= x_tol and abs(ys[j] - y) <= y_tol:
                cl.append(k)
                break
        else:
            clusters.append([k])
    for cl in clusters:
        for rank, k in enumerate(cl):
            offsets[k] = (rank - (len(cl) - 1) / 2) * step
    return offsets


def _panel(ax, name: str, by_policy: dict) -> None:
    """A point per policy (mean, with its interval), labelled; coinciding points fanned out."""
    pts = []
    for k, (p, cols) in enumerate(by_policy.items()):
        x, y = cols["extra_time_ratio_mean"], cols["robot_contacts"]
        if x["mean"] is not None and y["mean"] is not None:
            pts.append((k, p, x, y))
    xs = [100 * x["mean"] for _, _, x, _ in pts]
    ys = [y["mean"] for _, _, _, y in pts]
    span_x = (max(xs) - min(xs)) if xs else 0.0
    span_y = (max(ys) - min(ys)) if ys else 0.0
    step = max(0.08 * span_x, 0.8)          # about a marker and a half at the panel's width
    x_tol, y_tol = max(0.02 * span_x, 0.05), max(0.02 * span_y, 0.05)
    offsets = spread(xs, ys, x_tol, y_tol, step)
    moved = any(abs(o) > 0 for o in offsets)
    for n, ((k, p, x, y), px, py, dx) in enumerate(zip(pts, xs, ys, offsets)):
        rank = sum(abs(xs[m] - px) <= x_tol and abs(ys[m] - py) <= y_tol for m in range(n))
        xerr = None if x["lo"] is None else 100 * np.array([[x["mean"] - x["lo"]], [x["hi"] - x["mean"]]])
        yerr = None if y["lo"] is None else [[y["mean"] - y["lo"]], [y["hi"] - y["mean"]]]
        ax.errorbar(px + dx, py, xerr=xerr, yerr=yerr, fmt=MARKERS[k % len(MARKERS)], ms=8, capsize=3,
                    color=f"C{k}", alpha=0.9, label=p)
        ax.annotate(p, (px + dx, py), textcoords="offset points", xytext=(6, 6 + 10 * rank), fontsize=7,
                    color=f"C{k}")       # labels of a cluster stacked, not printed over each other
    ax.set_title(name + ("\n(coinciding points set apart sideways)" if moved else ""), fontsize=10)
    ax.set_xlabel("extra time vs straight line (%)")
    ax.set_ylabel("robot contacts per run (mean)")
    ax.set_ylim(bottom=-0.5 if ax.get_ylim()[1] < 5 else None)
    ax.margins(x=0.15, y=0.15)
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    else:   # robots without goals have no nominal time to be late against
        ax.text(0.5, 0.5, "no goals: no extra time", ha="center", va="center", transform=ax.transAxes)


PARTIAL = ("compare.md", "contacts_vs_extra_time.png")     # written only when complete


def write_partial(out: Path, rows: list[dict], policies: list[str], seeds: int, total: int) -> None:
    """compare.json while runs are still going: the runs so far, saying it is incomplete."""
    write_json(out / "compare.json", {"complete": False, "policies": policies, "seeds": seeds,
                                      "runs_done": len(rows), "runs_total": total, "runs": rows})


def write(out: str | Path, rows: list[dict], policies: list[str], seeds: int, force: bool = False) -> dict:
    out = prepare_out_dir(out, force)
    agg = aggregate(rows, policies)
    write_json(out / "compare.json", {"complete": True, "policies": policies, "seeds": seeds,
                                      "runs_done": len(rows), "runs_total": len(rows),
                                      "columns": [{"key": k, "title": t, "lower_is_better": lo}
                                                  for k, t, lo in COLUMNS],
                                      "summary": agg, "runs": rows})
    write_atomic(out / "compare.md", markdown(agg, seeds))
    plot(agg, out)
    return agg
