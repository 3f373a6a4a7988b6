"""A sweep's outputs: results.csv (+ Parquet), a summary over seeds, and summary plots.

results.csv has one row per run, sorted by run index; columns: run, run_id, scenario, seed,
param.<dotted path> for each grid key, every metric of metrics.json, wall_time_s, error.
The summary groups runs by scenario and grid point and averages over the seeds.
"""
from __future__ import annotations

import csv
import io
import json
import math
import statistics
import textwrap
from pathlib import Path

from .figures import rendering
from .recording import write_atomic

FIRST = ["run", "run_id", "scenario", "seed"]
LAST = ["wall_time_s", "error"]
SKIP = {"traceback"}            # kept in results.jsonl only
SUMMARY_METRICS = ["contacts", "wall_contacts", "min_separation", "warnings", "maneuvers",
                   "goals_reached", "wall_time_s"]


def columns(rows: list[dict], grid: list[str]) -> list[str]:
    """Fixed columns first, then the parameters, then metrics in order of first appearance."""
    params = [f"param.{g}" for g in grid]
    seen = FIRST + params
    rest: list[str] = []
    for row in rows:
        rest += [k for k in row if k not in seen and k not in rest and k not in LAST and k not in SKIP]
    return seen + rest + LAST


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, (dict, list)):
        return json.dumps(v, sort_keys=True)
    return v


def write_csv(path: Path, rows: list[dict], cols: list[str]) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for row in rows:
        w.writerow([_cell(row.get(c)) for c in cols])
    write_atomic(path, buf.getvalue())


def write_parquet(path: Path, rows: list[dict], cols: list[str]) -> bool:
    """Parquet beside the CSV when pyarrow is installed (it is optional)."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return False
    table = pa.table({c: [_cell(r.get(c)) if isinstance(r.get(c), (dict, list)) else r.get(c)
                          for r in rows] for c in cols})
    tmp = path.with_suffix(".parquet.tmp")
    pq.write_table(table, tmp)
    tmp.replace(path)
    return True


def _number(v) -> float | None:
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) else None


def summarise(rows: list[dict], grid: list[str]) -> list[dict]:
    """One line per scenario x grid point: runs, errors, mean (and sd) of the key metrics."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        key = (row["scenario"], *(json.dumps(row.get(f"param.{g}")) for g in grid))
        groups.setdefault(key, []).append(row)
    out = []
    for key, members in groups.items():
        ok = [r for r in members if not r.get("error")]
        line = {"scenario": key[0], **{f"param.{g}": members[0].get(f"param.{g}") for g in grid},
                "runs": len(members), "errors": len(members) - len(ok)}
        for m in SUMMARY_METRICS:
            vals = [x for x in (_number(r.get(m)) for r in ok) if x is not None]
            line[f"{m}_mean"] = round(statistics.fmean(vals), 6) if vals else None
            line[f"{m}_sd"] = round(statistics.stdev(vals), 6) if len(vals) > 1 else None
        out.append(line)
    return out


def markdown(summary: list[dict]) -> str:
    if not summary:
        return "(no runs)\n"
    cols = list(summary[0])         # means and sds, as summary.csv (docs/sweeps.md)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for s in summary:
        lines.append("| " + " | ".join("" if s[c] is None else f"{s[c]:.4g}" if isinstance(s[c], float)
                                       else str(s[c]) for c in cols) + " |")
    return "\n".join(lines) + "\n"


def summary_labels(summary: list[dict], grid: list[str], width: int = 28) -> list[str]:
    """"scenario, key=value, ..." wrapped at `width` characters (long names break, never overprint)."""
    out = []
    for s in summary:
        parts = [Path(s["scenario"]).stem] + [f"{g}={s[f'param.{g}']}" for g in grid]
        wrapped = [textwrap.fill(p, width, break_long_words=True, break_on_hyphens=False) for p in parts]
        out.append("\n".join(wrapped))
    return out


def plot_summary(path: Path, summary: list[dict], grid: list[str]) -> None:
    """Bars of the mean (error bar: sd over seeds) of four metrics per scenario x grid point."""
    fig = summary_figure(summary, grid)
    tmp = path.with_name(f".{path.name}.tmp.png")
    with rendering():
        fig.savefig(tmp, dpi=90)
    tmp.replace(path)


def summary_figure(summary: list[dict], grid: list[str]):
    """The figure of plot_summary (apart, so tests can measure where its labels landed)."""
    from matplotlib.figure import Figure  # deferred: matplotlib is slow to import

    labels = summary_labels(summary, grid)
    metrics = [("contacts", "contacts (count)"), ("min_separation", "min separation (m)"),
               ("warnings", "warnings (count)"), ("goals_reached", "goals reached (count)")]
    # horizontal bars, one row per scenario x grid point, the labels once on the left:
    # long names wrap instead of overprinting, and the figure grows with the number of rows
    lines = max(label.count("\n") + 1 for label in labels)
    height = 1.6 + len(summary) * max(0.32, 0.2 * lines)
    fig = Figure(figsize=(3.2 * len(metrics) + 3.2, height))   # its own canvas: no pyplot, no global backend
    axes = fig.subplots(1, len(metrics), sharey=True, squeeze=False)
    rows = list(range(len(summary)))
    for ax, (m, title) in zip(axes[0], metrics):
        means = [s[f"{m}_mean"] if s[f"{m}_mean"] is not None else math.nan for s in summary]
        sds = [s[f"{m}_sd"] or 0.0 for s in summary]
        ax.barh(rows, means, xerr=sds, capsize=3, color="#4878a8")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("mean over seeds, whisker: sd", fontsize=8)
        ax.grid(axis="x", alpha=0.3)
    axes[0][0].set_yticks(rows, labels, fontsize=7)
    axes[0][0].invert_yaxis()           # first row on top, as in summary.md
    fig.suptitle("Sweep summary: one row per scenario and grid point", fontsize=10)
    with rendering():
        fig.tight_layout()
    return fig


def write_reports(rows: list[dict], grid: list[str], out: Path, plots: bool = True) -> list[dict]:
    """results.csv/.parquet and the summary; without `plots` (an interrupted sweep) a previous
    summary.png is removed rather than left to pass for this one."""
    cols = columns(rows, grid)
    write_csv(out / "results.csv", rows, cols)
    write_parquet(out / "results.parquet", rows, cols)
    summary = summarise(rows, grid)
    if summary:
        write_csv(out / "summary.csv", summary, list(summary[0]))
        write_atomic(out / "summary.md", markdown(summary))
    if summary and plots:
        plot_summary(out / "summary.png", summary, grid)
    else:
        (out / "summary.png").unlink(missing_ok=True)
    return summary
