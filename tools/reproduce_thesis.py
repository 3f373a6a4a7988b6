#!/usr/bin/env python3
"""The thesis as published next to the thesis fixed, judged by pymunk's contacts.

"As published" is the appendix MATLAB as printed (scenarios/thesis_*_as_published.yaml:
`variant: thesis` of `los` and `priority`, h = 0.5 s, R = 0.2, the five fixed pairs). "As
fixed" is the same world (same start, speeds, priorities, h, open bounds) with the project's
fixed method: `los` and `priority` at their defaults, every pair checked. Writes:

- fig12_two_robots.png   Figure 12: robots 1 and 2, trajectories, with avoidance
- fig13_los.png          Figure 13: lambda, lambda - E, lambda + E per iteration of the pair the
                         MATLAB plots (its figure(3): pair 5, robots 9 and 10), in seconds, wrapped
- fig14_ten_no_avoidance.png, fig15_ten_avoidance.png: the ten robots without / with avoidance
- tables.md              per variant and pair: closest approach, pymunk contacts, near misses,
                         warnings; the warnings the all-pairs check would have raised; each bug
                         fixed alone, measured; the thesis's claims checked
- results.json           the same numbers, for tests

    .venv/bin/python tools/reproduce_thesis.py --out out/thesis [--quick] [--docs docs/thesis.md]

--docs rewrites the blocks between `<!-- reproduce_thesis: NAME -->` and `<!-- /reproduce_thesis -->`
in that file with the tables of this run, and copies the figures beside it (docs/thesis/).
--quick leaves out the bug-by-bug table (the figures and the main tables are all written).
"""
from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import os
import re
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from collision_course.predictors import PREDICTORS
from collision_course.scenario import load_scenario
from collision_course.scenario.schema import PluginSpec
from collision_course.sim.simulation import Simulation
from collision_course.sim.state import BodyTable, Observation

ROOT = Path(__file__).resolve().parents[1]
TEN = ROOT / "scenarios" / "thesis_ten_robots_as_published.yaml"
TWO = ROOT / "scenarios" / "thesis_two_robots_as_published.yaml"
CONTACT = 0.4           # sum of the radii: centres this close touch
NEAR = 2 * CONTACT      # a near miss: closest approach under 2R
PLOTTED = ("r9", "r10")  # Top.M's figure(3) plots current_sigma_min5/max5: pair 5
MATLAB_AXIS = (-50, 10, -10, 50)

PUBLISHED = "as published"
FIXED = "as fixed"
FIXED_PRED = {"kind": "los"}
FIXED_POLICY = {"kind": "priority"}
NO_POLICY = {"kind": "none"}


@dataclasses.dataclass
class Run:
    """One simulated run: positions at every control step, what was warned, what pymunk saw."""

    label: str
    ids: list[str]
    t: np.ndarray                  # (T,)
    pos: np.ndarray                # (T, N, 2), T = steps + 1 (the end state last)
    warned: list[set]              # per step: warned pairs
    events: list[dict]
    dt: float
    digest: str

    def contacts(self) -> list[dict]:
        return [e for e in self.events if e["type"] == "contact"]

    def pair(self, a: str, b: str) -> np.ndarray:
        return self.pos[:, self.ids.index(b)] - self.pos[:, self.ids.index(a)]


class Recorder:
    def __init__(self):
        self.t, self.pos, self.warned = [], [], []

    def on_step(self, sim, record):
        ids = sim.table.ids
        self.t.append(record.t)
        self.pos.append(record.pos[: sim.nr].copy())
        self.warned.append({(ids[a], ids[b]) for a, b in zip(record.forecast.i.tolist(), record.forecast.j.tolist())})

    def on_finish(self, sim, complete):
        self.t.append(sim.t)
        self.pos.append(sim.state()["pos"][: sim.nr].copy())


def simulate(label: str, scenario, predictor: dict, avoidance: dict, dt: float | None = None) -> Run:
    if dt is not None:
        scenario = scenario.model_copy(update={"world": scenario.world.model_copy(update={"dt": dt})})
    rec = Recorder()
    sim = Simulation(scenario, predictor=PluginSpec(**predictor), avoidance=PluginSpec(**avoidance),
                     listeners=[rec]).run()
    digest = hashlib.sha256(json.dumps(sim.events, sort_keys=True).encode()).hexdigest()[:12]
    return Run(label, list(sim.table.ids[: sim.nr]), np.array(rec.t), np.array(rec.pos), rec.warned,
               sim.events, scenario.world.dt, digest)


def published_specs(scenario) -> tuple[dict, dict]:
    return ({"kind": "los", **scenario.predictor.options}, {"kind": "priority", **scenario.avoidance.options})


# --- measurements -----------------------------------------------------------------------------
def closest_approach(d: np.ndarray) -> tuple[float, float]:
    """(distance, time index as a fraction) of the closest approach of a relative track (T, 2),
    exact for straight motion between samples (the segment's own closest point)."""
    p0, p1 = d[:-1], d[1:]
    v = p1 - p0
    vv = (v * v).sum(axis=1)
    s = np.clip(np.where(vv > 0, -(p0 * v).sum(axis=1) / np.where(vv > 0, vv, 1.0), 0.0), 0.0, 1.0)
    dist = np.hypot(*(p0 + s[:, None] * v).T)
    k = int(np.argmin(dist))
    return float(dist[k]), k + float(s[k])


def episodes(run: Run, pair) -> int:
    """Warning episodes: runs of consecutive warned steps."""
    on = np.array([pair in w for w in run.warned])
    return int(np.sum(on[1:] & ~on[:-1]) + (on[0] if len(on) else 0))


def pair_table(run: Run, pairs=None) -> list[dict]:
    """Per robot pair: closest approach, contacts, near miss, warnings. Pairs that came within
    NEAR, touched or were warned, or the given ones."""
    rows = []
    warned_any = set().union(*run.warned) if run.warned else set()
    touched = {(c["a"], c["b"]) for c in run.contacts()}
    n = len(run.ids)
    for a in range(n):
        for b in range(a + 1, n):
            pair = (run.ids[a], run.ids[b])
            dist, at = closest_approach(run.pair(*pair))
            if pairs is None and not (dist < NEAR or pair in warned_any or pair in touched):
                continue
            if pairs is not None and pair not in pairs:
                continue
            steps = int(sum(pair in w for w in run.warned))
            first = next((run.t[k] for k, w in enumerate(run.warned) if pair in w), None)
            rows.append({"pair": f"{pair[0]}-{pair[1]}", "closest_m": round(dist, 3),
                         "closest_t": round(at * run.dt, 2), "contacts": sum(1 for c in run.contacts()
                                                                               if (c["a"], c["b"]) == pair),
                         "near_miss": bool(dist < NEAR and pair not in touched),
                         "warned_steps": steps, "episodes": episodes(run, pair),
                         "first_warning_t": None if first is None else round(float(first), 2)})
    return rows


def all_pairs_replay(run: Run, predictor: dict, table) -> list[set]:
    """What the same predictor without `pairs:` would have warned on, along this run's track.

    Open loop: the run's own positions are fed to a fresh predictor that checks every pair, so
    the answer is about this run, not a different one steered by other warnings."""
    opts = {k: v for k, v in predictor.items() if k not in ("kind", "pairs")}
    cls = PREDICTORS.get(predictor["kind"])
    pred = cls(cls.Options.model_validate(opts), table)
    out = []
    for k in range(len(run.warned)):
        vel = (run.pos[k + 1] - run.pos[k]) / run.dt
        fc = pred.predict(Observation(float(run.t[k]), k, run.pos[k], vel, table))
        out.append({(run.ids[a], run.ids[b]) for a, b in zip(fc.i.tolist(), fc.j.tolist())})
    return out


def summary(run: Run, approaching: set) -> dict:
    warned = set().union(*run.warned)
    approaching = {p for p in approaching if p[0] in run.ids and p[1] in run.ids}
    closest = min(closest_approach(run.pair(a, b))[0] for i, a in enumerate(run.ids) for b in run.ids[i + 1:])
    return {"run": run.label, "contacts": len(run.contacts()),
            "contact_pairs": sorted({f"{c['a']}-{c['b']}" for c in run.contacts()}),
            "closest_m": round(closest, 3),
            "near_misses": sum(1 for r in pair_table(run) if r["near_miss"]),
            "warned_pairs": len(warned), "false_pairs": len(warned - approaching),
            "missed_pairs": len(approaching - warned),
            "warned_steps": int(sum(len(w) for w in run.warned)),
            "maneuvers": sum(1 for e in run.events if e["type"] == "maneuver" and e["action"] != "restore"),
            "digest": run.digest}


# --- figures -----------------------------------------------------------------------------------
def _trajectories(ax, run: Run, title: str, axis=None, names=None):
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    for k, name in enumerate(run.ids):
        if names and name not in names:
            continue
        ax.plot(run.pos[:, k, 0], run.pos[:, k, 1], "-o" if k % 2 == 0 else "-*", ms=3, lw=1.2,
                color=cmap(k % 10), label=name)
        ax.plot(*run.pos[0, k], "s", color=cmap(k % 10), ms=6, mec="k", mew=0.5)
    hits = [c for c in run.contacts() if not names or (c["a"] in names and c["b"] in names)]
    if hits:
        pts = np.array([c["point"] for c in hits])
        ax.plot(pts[:, 0], pts[:, 1], "x", color="red", ms=10, mew=2.5, label=f"pymunk contact ({len(hits)})")
    if names and len(names) == 2:
        _closest_marks(ax, run, names)
    if axis:
        ax.set_xlim(axis[0], axis[1])
        ax.set_ylim(axis[2], axis[3])
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.set(xlabel="x (m)", ylabel="y (m)", title=title)
    ax.legend(fontsize=7, ncol=2, loc="upper right" if names else "lower left")


def _closest_marks(ax, run: Run, names) -> None:
    """Both robots drawn to scale (radius 0.2 m) where the pair came closest, and the gap."""
    from matplotlib.patches import Circle

    a, b = names
    dist, at = closest_approach(run.pair(a, b))
    k, f = int(at), at - int(at)
    pts = []
    for name in (a, b):
        p = run.pos[k, run.ids.index(name)] * (1 - f) + run.pos[min(k + 1, len(run.t) - 1), run.ids.index(name)] * f
        ax.add_patch(Circle(tuple(p), 0.2, fill=False, lw=1.5, color="k"))
        pts.append(p)
    pts = np.array(pts)
    ax.plot(pts[:, 0], pts[:, 1], "k:", lw=1)
    ax.annotate(f"closest {dist:.3f} m\nat t = {at * run.dt:.2f} s", pts.mean(axis=0), xytext=(28, 28),
                textcoords="offset points", fontsize=8)


def side_by_side(path: Path, left: Run, right: Run, suptitle: str, axis=None, names=None, quick=False) -> Path:
    fig = Figure(figsize=(11, 5.4))
    for k, run in enumerate((left, right)):
        n = len(run.contacts()) if not names else sum(1 for c in run.contacts() if c["a"] in names and c["b"] in names)
        _trajectories(fig.add_subplot(1, 2, k + 1), run, f"{run.label}: {n} contact{'s' if n != 1 else ''}",
                      axis, names)
    fig.suptitle(suptitle)
    fig.tight_layout()
    fig.savefig(path, dpi=70 if quick else 100)
    return path


def fig13(path: Path, left: Run, right: Run, radii: tuple[float, float], quick=False) -> Path:
    """lambda and lambda +/- E per iteration for the plotted pair, in seconds, wrapped."""
    fig = Figure(figsize=(11, 4.6))
    for k, (run, R) in enumerate(zip((left, right), radii)):
        ax = fig.add_subplot(1, 2, k + 1)
        d = run.pair(*PLOTTED)[:-1]
        t = run.t[:-1]
        lam = np.degrees(np.arctan2(d[:, 1], d[:, 0]))          # (-180, 180], as atan2 gives it
        E = np.degrees(np.arcsin(np.clip(R / np.hypot(*d.T), 0, 1)))
        first = 1 if run.label == PUBLISHED else 0              # Top.M samples after its first move
        ax.plot(t[first:], (lam + E)[first:], "-+r", label="\u03bb + E (sigma_max)")
        ax.plot(t[first:], (lam - E)[first:], "-+b", label="\u03bb - E (sigma_min)")
        ax.plot(t[first:], lam[first:], "-", color="0.3", lw=0.8, label="\u03bb")
        on = np.array([PLOTTED in w for w in run.warned])
        ax.plot(t[on], lam[on], "o", color="orange", mec="k", mew=0.4, ms=5, label="warned")
        ax.set(xlabel="t (s)", ylabel="LOS angle (deg)", ylim=(-180, 180),
               title=f"{run.label}: {PLOTTED[0]}-{PLOTTED[1]}, E = asin({R:g} m / D)")
        ax.set_yticks(np.arange(-180, 181, 45))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    fig.suptitle("Figure 13: line-of-sight angle per iteration (h = 0.5 s), wrapped to (-180\u00b0, 180\u00b0]")
    fig.tight_layout()
    fig.savefig(path, dpi=70 if quick else 100)
    return path


# --- tables ------------------------------------------------------------------------------------
def md_table(rows: list[dict], cols: list[tuple[str, str]]) -> str:
    def cell(v):
        if v is None:
            return "-"
        if isinstance(v, bool):
            return "yes" if v else "no"
        if isinstance(v, list):
            return ", ".join(map(str, v)) or "-"
        return str(v)
    out = ["| " + " | ".join(h for _, h in cols) + " |", "|" + "---|" * len(cols)]
    out += ["| " + " | ".join(cell(r.get(k)) for k, _ in cols) + " |" for r in rows]
    return "\n".join(out)


PAIR_COLS = [("pair", "pair"), ("closest_m", "closest approach (m)"), ("closest_t", "at t (s)"),
             ("contacts", "pymunk contacts"), ("near_miss", "near miss (< 2R = 0.8 m)"),
             ("warned_steps", "warned steps"), ("episodes", "warning episodes"),
             ("first_warning_t", "first warning (s)")]
SUM_COLS = [("run", "run"), ("contacts", "contacts"), ("contact_pairs", "contact pairs"),
            ("closest_m", "closest approach (m)"), ("near_misses", "near misses"),
            ("warned_pairs", "pairs warned"), ("false_pairs", "of them never approaching"),
            ("missed_pairs", "approaching pairs never warned"), ("warned_steps", "pair-steps warned"),
            ("maneuvers", "maneuvers"), ("same", "events identical to as published")]

BUGS = [
    ("window", {"los_fix": ["window"]}, "Collision.M: the previous and current [\u03bb-E, \u03bb+E] overlap (about 2E)"),
    ("distance", {"los_fix": ["distance"]}, "Collision.M: no test that D decreases"),
    ("wrap", {"los_fix": ["wrap"]}, "Lambda.M/Collision.M: atan2 compared without wrapping across \u00b1\u03c0"),
    ("first", {"los_fix": ["first"]}, "Top.M: `previous_sigma = current_sigma + 1` on the first iteration"),
    ("radius", {"los_fix": ["radius"]}, "Lambda.M: `R = .2`, one robot's radius, not the sum"),
    ("start", {"los_fix": ["start"]}, "Top.M: moves before it samples (the start is never looked at)"),
    ("degrees", {"pol_fix": ["degrees"]}, "Top.M: `new_theta = new_theta - 30` turns 30 rad"),
    ("robot5", {"pol_fix": ["robot5"]}, "Top.M: `new_theta5 = theta1`"),
    ("all pairs", {"all_pairs": True}, "Top.M: only pairs (1,2) (3,4) (5,6) (7,8) (9,10) (Figure 8, not 9)"),
    ("h = 0.1 s", {"dt": 0.1}, "Top.M: `h = .5`"),
    ("all of the above", {"los_fix": ["window", "distance", "wrap", "first", "radius", "start"],
                          "pol_fix": ["degrees", "robot5"], "all_pairs": True}, "every fix in the thesis variants"),
]


def bug_rows(ten, approaching, base: Run, avoid: bool) -> list[dict]:
    pred0, pol0 = published_specs(ten)
    rows = []
    for name, change, line in BUGS:
        pred = dict(pred0)
        pol = dict(pol0) if avoid else dict(NO_POLICY)
        if "los_fix" in change:
            pred["fix"] = change["los_fix"]
        if "pol_fix" in change and avoid:
            pol["fix"] = change["pol_fix"]
        if change.get("all_pairs"):
            pred.pop("pairs", None)
        run = simulate(f"fix {name}", ten, pred, pol, dt=change.get("dt"))
        row = summary(run, approaching)
        row.update(run=f"fix {name}", bug=line, same=run.digest == base.digest)
        rows.append(row)
    return rows


def claims(two_pub: Run, ten_pub: Run, ten_pub_none: Run) -> list[dict]:
    out = []
    for run, pair in ((two_pub, ("r1", "r2")), (ten_pub, PLOTTED)):
        d = run.pair(*pair)[1:-1]             # the MATLAB's samples
        lam = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
        later = lam[2:]
        out.append({"claim": f"\u03bb constant after two iterations ({run.label}, {pair[0]}-{pair[1]})",
                    "measured": f"\u03bb goes from {later.min():.1f}\u00b0 to {later.max():.1f}\u00b0 after "
                                f"iteration 2; largest change per iteration {np.abs(np.diff(lam[1:])).max():.1f}\u00b0",
                    "holds": bool(np.ptp(later) < 1.0)})
    hits = len(ten_pub.contacts())
    out.append({"claim": "every collision is avoided (ten robots, as published)",
                "measured": f"{len(ten_pub_none.contacts())} pymunk contact(s) without avoidance "
                            f"({', '.join(sorted({c['a'] + '-' + c['b'] for c in ten_pub_none.contacts()}))}), "
                            f"{hits} with it; closest approach with it "
                            f"{summary(ten_pub, set())['closest_m']} m",
                "holds": hits == 0})
    # Figure 12 text: the robot moving in x slows and lets the other pass the crossing first
    d1 = two_pub.pos[:, 0]
    d2 = two_pub.pos[:, 1]
    t1 = float(np.interp(0.0, -d1[:, 1], two_pub.t))      # robot 1 crosses y = 0
    t2 = float(np.interp(0.0, -d2[:, 0], two_pub.t))      # robot 2 crosses x = 0
    out.append({"claim": "robot 2 (moving in x, lower priority) slows, robot 1 passes the crossing first",
                "measured": f"robot 1 crosses at t = {t1:.2f} s, robot 2 at t = {t2:.2f} s",
                "holds": t1 < t2})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, help="folder for the figures and tables")
    ap.add_argument("--quick", action="store_true", help="leave out the bug-by-bug table")
    ap.add_argument("--docs", metavar="MD", help="update the generated blocks of this markdown file")
    args = ap.parse_args(argv)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        ap.exit(2, f"reproduce_thesis: error: --out {out}: exists and is not a directory\n")
    if args.docs and not Path(args.docs).is_file():
        ap.exit(2, f"reproduce_thesis: error: --docs {args.docs}: no such markdown file\n")
    out.mkdir(parents=True, exist_ok=True)

    ten, two = load_scenario(TEN), load_scenario(TWO)
    pred, pol = published_specs(ten)
    pred2, pol2 = published_specs(two)
    runs = {
        "two_pub": simulate(PUBLISHED, two, pred2, pol2),
        "two_fix": simulate(FIXED, two, FIXED_PRED, FIXED_POLICY),
        "ten_pub_none": simulate(PUBLISHED, ten, pred, NO_POLICY),
        "ten_fix_none": simulate(FIXED, ten, FIXED_PRED, NO_POLICY),
        "ten_pub": simulate(PUBLISHED, ten, pred, pol),
        "ten_fix": simulate(FIXED, ten, FIXED_PRED, FIXED_POLICY),
    }
    cpa_none = simulate("cpa (exact constant velocity)", ten, {"kind": "cpa"}, NO_POLICY)
    passive = runs["ten_fix_none"]
    approaching = {(a, b) for i, a in enumerate(passive.ids) for b in passive.ids[i + 1:]
                   if closest_approach(passive.pair(a, b))[0] < NEAR}

    figs = [side_by_side(out / "fig12_two_robots.png", runs["two_pub"], runs["two_fix"],
                         "Figure 12: two robots with avoidance (h = 0.5 s; marks every 0.5 s)", axis=(-3.5, 3.5, -3.5, 3.5),
                         names=("r1", "r2"), quick=args.quick),
            fig13(out / "fig13_los.png", runs["ten_pub"], runs["ten_fix"], (0.2, CONTACT), quick=args.quick),
            side_by_side(out / "fig14_ten_no_avoidance.png", runs["ten_pub_none"], runs["ten_fix_none"],
                         "Figure 14: ten robots without avoidance", axis=MATLAB_AXIS, quick=args.quick),
            side_by_side(out / "fig15_ten_avoidance.png", runs["ten_pub"], runs["ten_fix"],
                         "Figure 15: ten robots with avoidance", axis=MATLAB_AXIS, quick=args.quick)]

    table = runs["ten_pub"]
    replay = all_pairs_replay(runs["ten_pub"], pred, BodyTable.from_scenario(ten))
    fixed_pairs = {tuple(p) for p in pred["pairs"]}
    extra = {}
    for k, w in enumerate(replay):
        for p in w - fixed_pairs:
            extra.setdefault(p, []).append(float(runs["ten_pub"].t[k]))
    replay_rows = []
    for p in sorted(extra, key=lambda q: (int(q[0][1:]), int(q[1][1:]))):
        d, at = closest_approach(table.pair(*p))
        replay_rows.append({"pair": f"{p[0]}-{p[1]}", "warned_steps": len(extra[p]),
                            "first_warning_t": extra[p][0], "closest_m": round(d, 3),
                            "closest_t": round(at * table.dt, 2), "approaching": d < NEAR})

    results = {"approaching": sorted(f"{a}-{b}" for a, b in approaching),
               "summary": [dict(summary(runs[k], approaching), run=f"{runs[k].label}, {k.split('_')[0]} robots, "
                                f"{'avoidance' if not k.endswith('none') else 'no avoidance'}") for k in runs]
               + [dict(summary(cpa_none, approaching), run="cpa, ten robots, no avoidance")],
               "pairs": {k: pair_table(runs[k]) for k in ("ten_pub_none", "ten_fix_none", "ten_pub", "ten_fix")},
               "all_pairs_replay": replay_rows,
               "claims": claims(runs["two_pub"], runs["ten_pub"], runs["ten_pub_none"]),
               "cpa_pairs": pair_table(cpa_none),
               "figures": [p.name for p in figs]}
    results["window_false_alarms"] = [
        {"pair": r["pair"], "closest_m": r["closest_m"], "miss_over_R": round(r["closest_m"] / CONTACT, 2),
         "published_warned_steps": r["warned_steps"],
         "fixed_warned_steps": next(x["warned_steps"] for x in results["pairs"]["ten_fix_none"] if x["pair"] == r["pair"]),
         "cpa_warned_steps": next((x["warned_steps"] for x in results["cpa_pairs"] if x["pair"] == r["pair"]), 0)}
        for r in results["pairs"]["ten_pub_none"] if r["contacts"] == 0 and r["warned_steps"] > 0
        and r["closest_m"] < NEAR]
    if not args.quick:
        results["bugs_avoidance"] = bug_rows(ten, approaching, runs["ten_pub"], avoid=True)
        results["bugs_passive"] = bug_rows(ten, approaching, runs["ten_pub_none"], avoid=False)

    blocks = render_blocks(results)
    (out / "tables.md").write_text("\n\n".join(f"### {k}\n\n{v}" for k, v in blocks.items()) + "\n")
    _atomic_json(out / "results.json", results)
    if args.docs:
        update_docs(Path(args.docs), blocks, figs)
    for p in figs + [out / "tables.md", out / "results.json"]:
        print(p)
    return 0


def render_blocks(res: dict) -> dict[str, str]:
    b = {"summary": md_table(res["summary"], SUM_COLS[:-1])}
    for key, _title in (("ten_pub_none", "as published, no avoidance"), ("ten_fix_none", "as fixed, no avoidance"),
                       ("ten_pub", "as published, avoidance"), ("ten_fix", "as fixed, avoidance")):
        b[f"pairs_{key}"] = md_table(res["pairs"][key], PAIR_COLS)
    b["all_pairs_replay"] = md_table(res["all_pairs_replay"], [
        ("pair", "pair (not one of the five)"), ("warned_steps", "steps it would have warned"),
        ("first_warning_t", "first (s)"), ("closest_m", "closest approach (m)"), ("approaching", "< 2R")])
    b["window_false_alarms"] = md_table(res["window_false_alarms"], [
        ("pair", "pair"), ("closest_m", "closest approach (m)"), ("miss_over_R", "miss / R"),
        ("published_warned_steps", "as published: warned steps"), ("fixed_warned_steps", "fixed los: warned steps"),
        ("cpa_warned_steps", "cpa: warned steps")])
    b["claims"] = md_table(res["claims"], [("claim", "claim"), ("measured", "measured"), ("holds", "holds")])
    bug_cols = [("run", "bug fixed alone"), ("bug", "line")] + SUM_COLS[1:]
    if "bugs_avoidance" in res:
        b["bugs_avoidance"] = md_table(res["bugs_avoidance"], bug_cols)
        b["bugs_passive"] = md_table(res["bugs_passive"], [c for c in bug_cols if c[0] != "maneuvers"])
    return b


def update_docs(md: Path, blocks: dict[str, str], figs: list[Path]) -> None:
    text = md.read_text()
    for name, body in blocks.items():
        pat = re.compile(rf"(<!-- reproduce_thesis: {re.escape(name)} -->\n).*?(<!-- /reproduce_thesis -->)", re.S)
        text = pat.sub(lambda m, body=body: m.group(1) + body + "\n" + m.group(2), text)
    _atomic_text(md, text)
    dest = md.parent / md.stem
    dest.mkdir(exist_ok=True)
    for f in figs:
        shutil.copyfile(f, dest / f.name)


def _atomic_text(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)


def _atomic_json(path: Path, data) -> None:
    _atomic_text(path, json.dumps(data, indent=1, default=float) + "\n")


if __name__ == "__main__":
    sys.exit(main())
