#!/usr/bin/env python3
"""Closed loop under noisy sensing: `compare` with measured, estimated and tracked states.

For each noisy family it writes one scenario per (state source, policy): the predictor and
the policy both get `velocity: V` (V = measured, estimated, tracked), with `cpa` at a 2 s
horizon as the predictor, plus a `tracked_cp` variant whose predictor is
`collision_probability`. Then `collision-course compare` runs each policy's variants with
`none` as the passive twin, over N seeds, into OUT/<family>_<policy>/ and OUT/closed_loop.md
collects the tables.

    .venv/bin/python tools/noise_compare.py --out out/noise_compare [--seeds 5]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
FAMILIES = {"gen_crossing_noisy": ROOT / "scenarios" / "gen_crossing_noisy.yaml"}
SENSING = {"range": 6.0, "position_noise": 0.05, "velocity_noise": 0.2}
POLICIES = ("priority", "priority_orca")
SOURCES = {"measured": ("cpa", "measured"), "estimated": ("cpa", "estimated"),
           "tracked": ("cpa", "tracked"), "tracked_cp": ("collision_probability", "tracked")}


def variant(family: str, source: str, policy: str, out: Path) -> Path:
    data = yaml.safe_load(FAMILIES[family].read_text())
    predictor, velocity = SOURCES[source]
    data["name"] = f"{family}_{source}"
    data["sensing"] = dict(SENSING)
    data["predictor"] = {"kind": predictor, "horizon": 2.0, "velocity": velocity}
    data["avoidance"] = {"kind": policy, "velocity": velocity}
    path = out / "scenarios" / f"{family}_{source}_{policy}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def main() -> int:
    from collision_course.cli.main import main as cli

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    out = Path(args.out)
    lines = ["# Closed loop under noisy sensing (tools/noise_compare.py)", ""]
    for family in FAMILIES:
        for policy in POLICIES:
            paths = [str(variant(family, s, policy, out)) for s in SOURCES]
            folder = out / f"{family}_{policy}"
            code = cli(["compare", *paths, "--policies", f"none,{policy}", "--seeds", str(args.seeds),
                        "--out", str(folder), "--force", "--quiet"])
            if code != 0:
                return code
            lines += [f"## {family}, {policy}", "", (folder / "compare.md").read_text(), ""]
    (out / "closed_loop.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
