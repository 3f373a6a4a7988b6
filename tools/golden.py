#!/usr/bin/env python3
"""Fingerprint every shipped scenario's run: sha256 of events.jsonl and trajectory.csv.

    python tools/golden.py            # print the fingerprints
    python tools/golden.py --write    # store them in tests/data/golden.json

tests/test_golden.py holds every change of code to these fingerprints: a refactor must leave
them as they are, and a fix that changes results updates the file in the same commit, which
names the fix.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STORE = ROOT / "tests" / "data" / "golden.json"


def fingerprint(path: Path, out: Path) -> dict[str, str]:
    """Run one scenario file to `out` and hash its two deterministic outputs."""
    from collision_course import load_scenario, run_to_folder

    run_to_folder(load_scenario(path), out, force=True)
    return {name: hashlib.sha256((out / name).read_bytes()).hexdigest()
            for name in ("events.jsonl", "trajectory.csv")}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help=f"store the fingerprints in {STORE.relative_to(ROOT)}")
    args = parser.parse_args(argv)
    result = {}
    with tempfile.TemporaryDirectory() as tmp:
        for path in sorted((ROOT / "scenarios").glob("*.yaml")):
            result[path.stem] = fingerprint(path, Path(tmp) / path.stem)
            print(path.stem, result[path.stem]["events.jsonl"][:12], result[path.stem]["trajectory.csv"][:12])
    if args.write:
        STORE.parent.mkdir(parents=True, exist_ok=True)
        STORE.write_text(json.dumps(result, indent=1, sort_keys=True) + "\n")
        print(f"wrote {STORE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
