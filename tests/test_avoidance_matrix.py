"""tools/avoidance_matrix.py in its quick mode: every policy on small families, a real table."""
from __future__ import annotations

import importlib.util
import json

from conftest import ROOT


def _tool():
    spec = importlib.util.spec_from_file_location("avoidance_matrix", ROOT / "tools" / "avoidance_matrix.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_seed_lists():
    tool = _tool()
    assert tool.parse_seeds("0-3") == [0, 1, 2, 3]
    assert tool.parse_seeds("100-101,7") == [100, 101, 7]


def test_quick_matrix_writes_the_table(tmp_path):
    tool = _tool()
    out = tmp_path / "m.md"
    assert tool.main(["--quick", "--seeds", "0", "--no-noise", "--policies", "none,priority_orca",
                      "--families", "swap8_equal,swap9_mixed", "--quiet", "--out", str(out)]) == 0
    md = out.read_text()
    assert "| swap8_equal | none |" in md and "| swap9_mixed | priority_orca |" in md
    rows = json.loads(out.with_suffix(".json").read_text())["rows"]
    assert len(rows) == 4
    passive = [r for r in rows if r["policy"] == "none"]
    ours = [r for r in rows if r["policy"] == "priority_orca"]
    assert sum(r["rr"] for r in passive) > 0               # the swaps do collide without avoidance
    assert all(r["rr"] == r["rw"] == 0 and r["success"] for r in ours)
    assert set(ours[1]["levels"]) == {"1.0", "2.0", "3.0"}   # per-level extra time, three levels


def test_combine_merges_runs_of_one_seed_set_and_puts_sets_side_by_side(tmp_path):
    tool = _tool()

    def row(policy, seed, rr):
        return {"family": "f", "policy": policy, "seed": seed, "rr": rr, "ro": 0, "rw": 0, "success": True,
                "arrived": 2, "robots": 2, "levels": {"1.0": 0.1}, "deadlocks": 0, "stuck_at_end": 0,
                "wall_s": 1.0, "infeasible": []}
    paths = []
    for name, policy, seeds, rr in (("a", "orca", [0, 1], 3), ("b", "priority_orca", [0, 1], 0),
                                     ("c", "orca", [5, 6], 4)):
        p = tmp_path / f"{name}.json"
        p.write_text(json.dumps({"seeds": seeds, "rows": [row(policy, s, rr) for s in seeds]}))
        paths.append(str(p))
    text = tool.combine(paths, tmp_path / "c.md")
    lines = [x for x in text.splitlines() if x.startswith("| f |")]
    assert len(lines) == 3                               # one row per (family, policy, set): no duplicates
    assert lines[0].startswith("| f | orca | 0-1 | 6 |") and lines[1].startswith("| f | orca | 5-6 | 8 |")
    assert lines[2].startswith("| f | priority_orca | 0-1 | 0 |")


def test_drive_gives_every_family_that_drive(tmp_path):
    tool = _tool()
    doc = tool.with_drive(tool.families(True)[0], "diff_drive")
    assert doc["world"]["drive"] == dict(tool.DRIVES["diff_drive"], start="rest")   # robots start standing
    assert tool.with_drive(tool.families(True)[0], "omni") == tool.families(True)[0]
    out = tmp_path / "m.md"
    assert tool.main(["--quick", "--seeds", "0", "--no-noise", "--policies", "priority_orca", "--drive", "unicycle",
                      "--families", "swap8_equal", "--quiet", "--out", str(out)]) == 0
    md = out.read_text()
    assert md.startswith("Drive unicycle") and "| swap8_equal | priority_orca |" in md
