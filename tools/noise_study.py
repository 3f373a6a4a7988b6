#!/usr/bin/env python3
"""The noisy-sensing study of docs/measure.md: `measure` on noise variants, two seed sets.

For each family (gen_crossing_noisy, and gen_random given the same sensing) it writes the
scenario with its sensing noise scaled by 0 (noiseless), 0.5, 1 and 2 into OUT/scenarios/,
runs `collision-course measure` on each at a 2 s horizon over seeds S..S+4 for each seed set
S (0: development, 100: confirmation), and writes OUT/study.md: every noisy row beside the
goal of issue 16 (collision_probability with velocity: tracked: recall >= 0.98, precision
>= 0.5, median lead >= 1.0 s, warnings per robot-minute at most 3x noiseless cpa's).

    .venv/bin/python tools/noise_study.py --out out/noise_study [--quick]
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
FAMILIES = {"gen_crossing_noisy": ROOT / "scenarios" / "gen_crossing_noisy.yaml",
            "gen_random_noisy": ROOT / "scenarios" / "gen_random.yaml"}
BASE_SENSING = {"range": 6.0, "position_noise": 0.05, "velocity_noise": 0.2}
SCALES = (0.0, 0.5, 1.0, 2.0)
SEED_SETS = (0, 100)
NOISY = ("los,cpa,cone,cpa:estimated,cpa:tracked,los:hold=0.5:confirm=2,cpa:hold=0.5:confirm=2,"
         "cone:hold=0.5:confirm=2,collision_probability")
WITH_ROLLOUT = NOISY + ",rollout"
GOAL = {"recall": 0.98, "precision": 0.5, "lead_median": 1.0, "rate_factor": 3.0}


def variant(family: str, scale: float, seed: int, out: Path) -> Path:
    data = yaml.safe_load(FAMILIES[family].read_text())
    data["name"] = f"{family}_x{scale:g}"
    data["seed"] = seed
    data["sensing"] = {"range": BASE_SENSING["range"],
                       "position_noise": BASE_SENSING["position_noise"] * scale,
                       "velocity_noise": BASE_SENSING["velocity_noise"] * scale}
    path = out / "scenarios" / f"{family}_x{scale:g}_s{seed}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def run(path: Path, predictors: str, out: Path, seeds: int, report_only: bool = False) -> dict:
    if report_only:                      # re-tabulate the measure.json files already written
        return json.loads((out / "measure.json").read_text())
    from collision_course.cli.main import main

    code = main(["measure", str(path), "--out", str(out), "--predictors", predictors, "--horizons", "2",
                 "--seeds", str(seeds), "--force"])
    if code != 0:
        sys.exit(code)
    return json.loads((out / "measure.json").read_text())


def row(r: dict) -> str:
    f = lambda x, p="{:.2f}": "n/a" if x is None else p.format(x)  # noqa: E731
    return (f"| {r['predictor']} | {r['caught']} | {r['missed']} | {r['false_alarms']} | {f(r['precision'])} | "
            f"{f(r['warnings_per_robot_minute'], '{:.1f}')} | {f(r['recall'])} | {f(r['lead_median'])} | "
            f"{f(r.get('lead_first_median'))} |")


HEAD = ("| predictor | caught | missed | false alarms | precision | warnings /robot-min | recall | "
        "lead median s | first-warning lead median s |\n|---|---|---|---|---|---|---|---|---|")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="one seed set, crossing only, no rollout")
    ap.add_argument("--report-only", action="store_true", help="only re-tabulate OUT's measure.json files")
    args = ap.parse_args()
    out = Path(args.out)
    families = ["gen_crossing_noisy"] if args.quick else list(FAMILIES)
    seed_sets = SEED_SETS[:1] if args.quick else SEED_SETS
    lines = ["# Noisy-sensing study (tools/noise_study.py)", "",
             f"`measure` at a 2 s horizon, {args.seeds} seeds per set; noise scale x1 = "
             f"{BASE_SENSING['position_noise']} m position, {BASE_SENSING['velocity_noise']} m/s velocity, "
             f"range {BASE_SENSING['range']} m. Goal (collision_probability, velocity: tracked): recall >= "
             f"{GOAL['recall']}, precision >= {GOAL['precision']}, median lead >= {GOAL['lead_median']} s, "
             f"warnings per robot-minute <= {GOAL['rate_factor']:g}x noiseless cpa's.", ""]
    summary = ["| family | seeds | noise | contacts | recall | precision | lead median s | "
               "warnings /robot-min | 3x noiseless cpa | verdict |", "|---|---|---|---|---|---|---|---|---|---|"]
    body: list[str] = []
    for family in families:
        for s0 in seed_sets:
            clean = run(variant(family, 0.0, s0, out), "cpa", out / f"{family}_x0_s{s0}", args.seeds,
                        args.report_only)
            base_rate = clean["results"][0]["warnings_per_robot_minute"]
            seeds = clean["seeds"]
            noiseless = row(dict(clean["results"][0], predictor="cpa, noiseless"))
            body += [f"## {family}, seeds {seeds[0]}-{seeds[-1]}", "",
                      f"3x noiseless cpa's alert rate = {3 * base_rate:.1f} warnings per robot-minute.", ""]
            for scale in SCALES[1:]:
                preds = WITH_ROLLOUT if scale == 1.0 and not args.quick else NOISY
                rep = run(variant(family, scale, s0, out), preds, out / f"{family}_x{scale:g}_s{s0}", args.seeds,
                          args.report_only)
                cp = next(r for r in rep["results"] if r["predictor"] == "collision_probability")
                ok = {"recall": (cp["recall"] or 0) >= GOAL["recall"],
                      "precision": (cp["precision"] or 0) >= GOAL["precision"],
                      "lead": (cp["lead_median"] or 0) >= GOAL["lead_median"],
                      "rate": cp["warnings_per_robot_minute"] <= GOAL["rate_factor"] * base_rate}
                verdict = "goal met" if all(ok.values()) else "goal missed on " + ", ".join(k for k, v in ok.items() if not v)
                f = lambda x, p="{:.2f}": "n/a" if x is None else p.format(x)  # noqa: E731
                summary.append(f"| {family} | {seeds[0]}-{seeds[-1]} | x{scale:g} | {sum(rep['contacts_per_seed'])} | "
                               f"{f(cp['recall'], '{:.3f}')} | {f(cp['precision'])} | {f(cp['lead_median'])} | "
                               f"{f(cp['warnings_per_robot_minute'], '{:.1f}')} | {f(3 * base_rate, '{:.1f}')} | {verdict} |")
                body += [f"### noise x{scale:g} ({sum(rep['contacts_per_seed'])} contacts): {verdict}", "",
                          HEAD, noiseless] + [row(r) for r in rep["results"]] + [""]
    lines += ["## collision_probability (velocity: tracked, defaults) against the goal", ""] + summary + [""] + body
    (out / "study.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
