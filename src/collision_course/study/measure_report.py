"""measure.md and the PNG plots of `collision-course measure`, written atomically.

Plots: precision and recall against horizon (one line per predictor, 95% intervals when there
are several seeds), lead-time histograms at the focus horizon, and a timeline of warning and
contact episodes for the pairs with the most errors (misses + false alarms) in the first seed.
"""
from __future__ import annotations

import io
from pathlib import Path

from .figures import rendering
from .recording import write_atomic

TIMELINE_PAIRS = 6


def focus_horizon(horizons: list[float]) -> float:
    """The horizon the histogram and timeline show: the middle one of those measured."""
    return horizons[len(horizons) // 2]


def _num(x, fmt="{:.2f}") -> str:
    return "n/a" if x is None else fmt.format(x)


def _with_ci(r: dict, key: str) -> str:
    ci = r["intervals"].get(key, {})
    if r["seeds"] > 1 and ci.get("lo") is not None:
        return f"{_num(ci['mean'])} [{_num(ci['lo'])}, {_num(ci['hi'])}]"
    return _num(r[key])


def markdown_table(report: dict) -> str:
    many = len(report["seeds"]) > 1
    head = ("| predictor | horizon s | caught | missed | false alarms | precision | warnings /robot-min | "
            "recall | F1 | lead median s | first-warning lead median s | lead p10 s | lead min s | "
            "visible lead median s | recall at 1 s lead | cost ms/step |")
    rows = [head, "|" + "|".join(["---"] * (head.count("|") - 1)) + "|"]
    for r in report["results"]:
        p = _with_ci(r, "precision") if many else _num(r["precision"])
        rec = _with_ci(r, "recall") if many else _num(r["recall"])
        f1 = _with_ci(r, "f1") if many else _num(r["f1"])
        rows.append(f"| {r['predictor']} | {r['horizon']:g} | {r['caught']} | {r['missed']} | "
                    f"{r['false_alarms']} | {p} | {_num(r['warnings_per_robot_minute'])} | {rec} | {f1} | "
                    f"{_num(r['lead_median'])} | {_num(r.get('lead_first_median'))} | "
                    f"{_num(r['lead_p10'])} | {_num(r['lead_min'])} | {_num(r.get('visible_lead_median'))} | "
                    f"{_num((r.get('recall_at_lead') or {}).get('1'))} | {_num(r['cost_ms_per_step'], '{:.3f}')} |")
    return "\n".join(rows) + "\n"


def markdown(report: dict, plots: list[str]) -> str:
    seeds = report["seeds"]
    lines = [f"# measure: {report['scenario']}", "",
             f"Passive run (avoidance none) of `{report['source']}`, seed{'s' if len(seeds) > 1 else ''} "
             f"{', '.join(map(str, seeds))}; {sum(report['contacts_per_seed'])} body-body contacts "
             f"({', '.join(map(str, report['contacts_per_seed']))} per seed); min_lead "
             f"{report['min_lead']:g} s.", "",
             "A contact is caught when a warning of that pair began at least min_lead before it; a "
             "warning episode with no contact of its pair before its end plus the horizon is a "
             "false alarm. Precision = caught / (caught + false alarms); recall = caught / contacts. "
             "Lead (the one the tables and plots use) is measured from the start of the latest "
             "warning episode that caught the contact; first-warning lead from the earliest one "
             "(they differ when a warning broke off and restarted before the contact)."
             + (" Brackets: 95% Student-t interval over seeds; counts are pooled." if len(seeds) > 1 else ""),
             "", markdown_table(report)]
    lines += [f"![{Path(p).stem}]({Path(p).name})" for p in plots]
    return "\n".join(lines) + "\n"


def _save(fig, path: Path) -> None:
    buf = io.BytesIO()
    with rendering():
        fig.savefig(buf, format="png", dpi=110)
    write_atomic(path, buf.getvalue())


def _figure(*args, **kw):
    """A Figure with its own canvas: no pyplot, no process-wide backend; imported late
    because matplotlib is slow to import."""
    from matplotlib.figure import Figure

    return Figure(*args, **kw)


def plot_precision_recall(report: dict, path: Path) -> None:
    fig = _figure(figsize=(9, 3.8), layout="constrained")
    axes = fig.subplots(1, 2, sharex=True)
    for ax, key in zip(axes, ("precision", "recall")):
        for label in report["predictors"]:
            rs = [r for r in report["results"] if r["predictor"] == label]
            h = [r["horizon"] for r in rs]
            y = [r[key] if r[key] is not None else float("nan") for r in rs]
            line, = ax.plot(h, y, marker="o", label=label)
            lo = [r["intervals"][key]["lo"] for r in rs]
            hi = [r["intervals"][key]["hi"] for r in rs]
            if all(v is not None for v in lo + hi):
                ax.fill_between(h, lo, hi, color=line.get_color(), alpha=0.15, linewidth=0)
        ax.set(xlabel="horizon (s)", ylabel=key, ylim=(-0.03, 1.03), title=key.capitalize())
        ax.grid(alpha=0.3)
    axes[1].legend(loc="best", fontsize="small")
    _save(fig, path)


def plot_lead_times(report: dict, path: Path) -> None:
    h = focus_horizon(report["horizons"])
    fig = _figure(figsize=(6.5, 3.8), layout="constrained")
    ax = fig.subplots()
    rs = [r for r in report["results"] if r["horizon"] == h]
    top = max([max(r["lead_times"], default=0.0) for r in rs] + [h, 1e-3])
    bins = [top * k / 24 for k in range(25)]
    styles = ["-", "--", "-.", ":"]
    for k, r in enumerate(rs):       # step outlines, thinner and dashed in turn: equal ones stay visible
        ax.hist(r["lead_times"], bins=bins, histtype="step", linewidth=2.6 - 0.5 * (k % 4),
                linestyle=styles[k % 4], label=f"{r['predictor']} (n={len(r['lead_times'])})")
    ax.axvline(report["min_lead"], color="grey", linestyle=":", label="min_lead")
    ax.set(xlabel="lead time (s): contact time - warning start", ylabel="caught contacts",
           title=f"Lead time at horizon {h:g} s")
    ax.legend(fontsize="small")
    _save(fig, path)


def _errors(run, labels: list[str], h: float) -> dict[int, int]:
    total: dict[int, int] = {}
    for label in labels:
        for key, n in run.errors[(label, h)].items():
            total[key] = total.get(key, 0) + n
    return total


def timeline_pairs(run, errors: dict[int, int], k: int = TIMELINE_PAIRS) -> list[int]:
    """Pairs that touched first (most errors first among them), then the most errors."""
    touched: dict[int, int] = {}
    for c in run.contacts:
        touched[c.key] = touched.get(c.key, 0) + 1
    order = sorted(set(touched) | set(errors),
                   key=lambda key: (key not in touched, -errors.get(key, 0), -touched.get(key, 0), key))
    return [key for key in order if key in touched or errors.get(key, 0) > 0][:k]


def plot_timeline(report: dict, run, path: Path) -> None:
    """Warning episodes per predictor and contact episodes, over time, for a few pairs."""
    h = focus_horizon(report["horizons"])
    labels = report["predictors"]
    errors = _errors(run, labels, h)
    pairs = timeline_pairs(run, errors)
    fig = _figure(figsize=(9, 1.2 + 0.35 * max(1, len(pairs)) * (len(labels) + 1)), layout="constrained")
    axes = fig.subplots(max(1, len(pairs)), 1, sharex=True, squeeze=False)[:, 0]
    n = len(run.ids)
    if not pairs:
        axes[0].text(0.5, 0.5, "no contacts, no missed contacts and no false alarms", ha="center",
                     va="center", transform=axes[0].transAxes)
        axes[0].set_yticks([])
    for ax, key in zip(axes, pairs):
        _timeline_row(ax, run, labels, h, key)
        touches = sum(c.key == key for c in run.contacts)
        ax.set_title(f"{run.ids[key // n]} - {run.ids[key % n]}: {touches} contact(s), {errors.get(key, 0)} "
                     f"errors (misses + false alarms) over all predictors", fontsize="small", loc="left")
    axes[-1].set_xlim(0, run.t_end)
    shown_contacts = any(c.key in pairs for c in run.contacts)
    caption = f"time (s); bars: warning episodes at horizon {h:g} s, one row per predictor"
    axes[-1].set_xlabel(caption + ("; black: contact episodes" if shown_contacts else "; no contacts in these pairs"))
    first = "pairs that touched first, then the most errors" if run.contacts else "pairs with the most errors"
    fig.suptitle(f"Warning timeline: {first} (seed {run.seed})", fontsize="medium")
    _save(fig, path)


def _timeline_row(ax, run, labels, h, key) -> None:
    for row, label in enumerate(labels):
        spans = [(e.start, max(e.last - e.start, 0.0) + 0.02) for e in run.episodes[(label, h)] if e.key == key]
        ax.broken_barh(spans, (row - 0.35, 0.7), color=f"C{row}")
    for c in (c for c in run.contacts if c.key == key):
        end = min(c.last, run.t_end)
        ax.axvspan(c.start, max(end, c.start + 0.02), color="black", alpha=0.25, linewidth=0)
        ax.axvline(c.start, color="black", linewidth=1.2)
    ax.set_yticks(range(len(labels)), labels, fontsize="small")
    ax.set_ylim(-0.6, len(labels) - 0.4)
    ax.grid(axis="x", alpha=0.3)


def plot_operating_curves(report: dict, path: Path) -> bool:
    """Precision against recall and median lead against alert rate, one line per curve of
    measure.json's `curves` (a swept threshold, or the horizon); the scenario's operating point
    ringed. False when there is no curve to draw (one horizon and no scored predictor)."""
    curves = report.get("curves", [])
    if not curves:
        return False
    fig = _figure(figsize=(10, 4.2), layout="constrained")
    ax_pr, ax_lead = fig.subplots(1, 2)
    for k, c in enumerate(curves):
        pts = c["points"]
        label = (f"{c['predictor']} @ {c['horizon']:g} s, p_on swept" if c["parameter"] == "p_on"
                 else f"{c['predictor']}, horizon swept")
        style = "-" if c["parameter"] == "p_on" else "--"
        nan = float("nan")
        rec = [p["recall"] if p["recall"] is not None else nan for p in pts]
        prec = [p["precision"] if p["precision"] is not None else nan for p in pts]
        rate = [p["warnings_per_robot_minute"] for p in pts]
        lead = [p["lead_median"] if p["lead_median"] is not None else nan for p in pts]
        line, = ax_pr.plot(rec, prec, style, marker=".", color=f"C{k % 10}", label=label)
        ax_lead.plot(rate, lead, style, marker=".", color=line.get_color())
        for p, x, y, xr, yl in zip(pts, rec, prec, rate, lead):
            if p["operating"]:
                ax_pr.plot([x], [y], "o", ms=11, mfc="none", mec=line.get_color(), mew=2)
                ax_lead.plot([xr], [yl], "o", ms=11, mfc="none", mec=line.get_color(), mew=2)
                ax_pr.annotate(f"{p['threshold']:g}", (x, y), textcoords="offset points", xytext=(6, 6),
                               fontsize="small", color=line.get_color())
    # predictors with no curve of their own (one horizon, no score): one point each
    swept = {c["predictor"] for c in curves if c["parameter"] == "horizon"}
    markers = "sD^vP*X"
    k0 = len(curves)
    for m, r in enumerate(x for x in report["results"] if x["predictor"] not in swept
                          and not any(c["predictor"] == x["predictor"] and c["parameter"] == "p_on" for c in curves)):
        color = f"C{(k0 + m) % 10}"
        lab = f"{r['predictor']} @ {r['horizon']:g} s"
        if r["recall"] is not None and r["precision"] is not None:
            ax_pr.plot([r["recall"]], [r["precision"]], markers[m % len(markers)], color=color, label=lab)
        if r["lead_median"] is not None:
            ax_lead.plot([r["warnings_per_robot_minute"]], [r["lead_median"]], markers[m % len(markers)], color=color)
    ax_pr.set(xlabel="recall", ylabel="precision", title="Precision against recall", xlim=(-0.02, 1.02),
              ylim=(-0.02, 1.02))
    ax_lead.set(xlabel="warnings per robot-minute", ylabel="median lead (s)",
                title="Lead time against alert rate")
    ax_lead.set_xscale("log")
    from matplotlib.ticker import LogFormatter

    ax_lead.xaxis.set_major_formatter(LogFormatter(labelOnlyBase=False, minor_thresholds=(0, 0)))
    ax_lead.xaxis.set_minor_formatter(LogFormatter(labelOnlyBase=False, minor_thresholds=(2, 0.5)))
    for ax in (ax_pr, ax_lead):
        ax.grid(alpha=0.3)
    ax_pr.legend(fontsize="x-small", loc="center left")        # recall near 1 is where the points are
    seeds = report["seeds"]
    which = f"seed {seeds[0]}" if len(seeds) == 1 else f"seeds {seeds[0]}-{seeds[-1]}"
    fig.suptitle(f"Operating curves, {report['scenario']} ({which}); ringed: the scenario's choice",
                 fontsize="medium")
    _save(fig, path)
    return True


def write_plots(report: dict, runs, out: Path) -> list[str]:
    paths = [out / "precision_recall.png", out / "lead_time.png", out / "timeline.png"]
    plot_precision_recall(report, paths[0])
    plot_lead_times(report, paths[1])
    plot_timeline(report, runs[0], paths[2])
    if plot_operating_curves(report, out / "operating_curve.png"):
        paths.append(out / "operating_curve.png")
    return [str(p) for p in paths]
