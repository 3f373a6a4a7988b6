"""tools/avoidance_matrix.py in its quick mode: every policy on small families, a real table."""
from __future__ import annotations

import importlib.util
import json
import math

import pytest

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


def test_order_rule_fails_when_extra_time_rises_with_priority():
    tool = _tool()
    assert tool.order_holds([0.30, 0.20, 0.10]) is True             # falling: higher waits less
    assert tool.order_holds([0.20, 0.21, 0.215]) is True            # rising within the 0.02 tolerance
    assert tool.order_holds([1.19, 1.52]) is False                  # issue 23's door, seed 0
    assert tool.order_holds([0.107, 0.236, 0.123]) is False         # the middle level waits longest
    assert tool.order_holds([0.377, 0.212, 0.294]) is False         # the top beats the middle only
    assert tool.order_holds([0.30, 0.25, 0.269]) is True            # within every lower level + 0.02 ...
    assert tool.order_holds([0.30, 0.25, 0.271]) is False           # ... and just past the lowest of them
    assert tool.order_holds([0.4]) is None and tool.order_holds([]) is None   # equal priorities
    assert tool.order_holds([0.2, float("nan"), 0.1]) is True       # a level without a value is skipped


def test_table_has_a_column_per_level_and_the_order_verdict():
    tool = _tool()

    def row(family, levels):
        return {"family": family, "policy": "orca", "seed": 0, "rr": 0, "ro": 0, "rw": 0, "success": True,
                "arrived": 2, "robots": 2, "levels": levels, "deadlocks": 0, "stuck_at_end": 0,
                "wall_s": 1.0, "infeasible": []}
    rows = [row("rising", {1.0: 0.1, 2.0: 0.3, 3.0: 0.2}), row("falling", {1.0: 0.3, 2.0: 0.2, 3.0: 0.1}),
            row("equal", {0.0: 0.4})]
    lines = tool.table(rows, ["rising", "falling", "equal"], [0])
    assert "| extra time, level 1 (lowest) | level 2 | level 3 | order holds (tol 0.02) |" in lines[0]
    assert lines[2].endswith("| 0.1 | 0.3 | 0.2 | **no** | 0 | 0 | 1.00 |")
    assert lines[3].endswith("| 0.3 | 0.2 | 0.1 | yes | 0 | 0 | 1.00 |")
    assert lines[4].endswith("| 0.4 |  |  | - | 0 | 0 | 1.00 |")
    assert all(line.count("|") == lines[0].count("|") for line in lines)


def test_bottleneck_families_are_in_the_matrix_and_load():
    from collision_course.scenario import scenario_from_data
    tool = _tool()
    names = [d["name"] for d in tool.families(False)]
    for name in ("door_2d", "door_3d", "door_4d", "single_file", "single_file_bays", "evacuation_30",
                 "evacuation_80", "t_junction", "dead_end", "pillar_gate"):
        assert name in names
    for d in tool.bottleneck_families():
        sc = scenario_from_data(d, d["name"])
        assert sc.walls and all(r.goal is not None for r in sc.robots)
    evac = {d["name"]: d for d in tool.bottleneck_families()}
    assert len(scenario_from_data(evac["evacuation_80"]).robots) == 80
    sweep = [d["name"] for d in tool.bottleneck_families(tool.DOOR_SWEEP)]
    assert [n for n in sweep if n.startswith("door")] == ["door_2d", "door_2.5d", "door_3d", "door_3.5d", "door_4d"]


def test_door_widths_run_only_the_door_and_say_where_it_holds(tmp_path):
    tool = _tool()
    out = tmp_path / "d.md"
    doc = tool.door(2.5)
    assert doc["generate"]["door_width"] == 1.25
    # short runs: the table is what is checked here, not the policies
    tool.DURATION["door"] = 1
    assert tool.main(["--door-widths", "2.5", "--seeds", "0", "--no-noise", "--policies", "orca", "--quiet",
                      "--out", str(out)]) == 0
    md = out.read_text()
    assert "| door_2.5d | orca |" in md and "| single_file" not in md
    assert "| 2.5 | 1.25 | orca | yes | no |" in md          # no contacts in 1 s, and nobody home yet
    rows = json.loads(out.with_suffix(".json").read_text())["rows"]
    assert {r["family"] for r in rows} == {"door_2.5d"}


def test_a_robot_parked_at_its_goal_is_left_out_of_its_levels_extra_time():
    tool = _tool()
    dead_end = next(d for d in tool.bottleneck_families() if d["name"] == "dead_end")
    doc = dict(dead_end, world=dict(dead_end["world"], duration=2.0))
    row = tool.run_one((doc, "none", 0))
    assert row["robots"] == 2 and row["arrived"] == 1 and row["home_end"] == 1   # only the parked one
    # one level (equal priorities): r01's extra time alone (2 s so far against its nominal trip),
    # not averaged with the parked robot's meaningless -1
    from collision_course.scenario import scenario_from_data
    r01 = scenario_from_data(doc).robots[0]
    nominal = (math.dist(r01.position, r01.goal) - r01.radius) / r01.speed
    (extra,) = row["levels"].values()
    assert extra == pytest.approx(2.0 / nominal - 1.0, abs=0.06)


def test_corridor_widths_run_only_the_single_file_corridor_and_say_where_it_holds(tmp_path):
    tool = _tool()
    out = tmp_path / "c.md"
    assert tool.single_file(2.5, True)["generate"]["width"] == 1.25
    assert tool.single_file(tool.CORRIDOR_WIDTH, False)["name"] == "single_file"
    tool.DURATION["single_file"] = 1
    assert tool.main(["--corridor-widths", "1.5", "--seeds", "0", "--no-noise", "--policies", "orca", "--quiet",
                      "--out", str(out)]) == 0
    md = out.read_text()
    assert "| 1.5 | 0.75 | single_file_1.5d | orca | yes | no |" in md
    assert "| 1.5 | 0.75 | single_file_bays_1.5d | orca | yes | no |" in md
    rows = json.loads(out.with_suffix(".json").read_text())["rows"]
    assert {r["family"] for r in rows} == {"single_file_1.5d", "single_file_bays_1.5d"}
    with pytest.raises(SystemExit, match="--corridor-widths"):
        tool.main(["--corridor-widths", "1,x", "--out", str(out)])


def test_a_family_its_drive_cannot_run_is_listed_with_the_reason_not_run(tmp_path):
    """The swap of mixed bodies generates robots up to 1.8 m/s, beyond the matrix's diff drive
    (1.2 m/s wheels): the scenario refuses such a robot, so the family is left out and listed
    with that reason, instead of failing the whole pool of runs."""
    tool = _tool()
    doc = tool.with_drive([d for d in tool.families(False) if d["name"] == "swap36_mixed_bodies"][0], "diff_drive")
    why = tool.unfit(doc, [0, 1])
    assert why is not None and "max_wheel_speed" in why and "more than its drive reaches" in why
    assert tool.unfit(tool.with_drive(doc, "unicycle"), [0]) is None
    out = tmp_path / "m.md"
    assert tool.main(["--seeds", "0", "--no-noise", "--policies", "priority_orca", "--drive", "diff_drive",
                      "--families", "swap36_mixed_bodies,crossing2", "--quiet", "--jobs", "1", "--out", str(out)]) == 0
    md = out.read_text()
    assert "### Families not run with diff_drive" in md and "- swap36_mixed_bodies: seed 0:" in md
    assert "| crossing2 | priority_orca |" in md and "| swap36_mixed_bodies |" not in md


def test_a_scenario_error_survives_a_trip_through_a_worker_process():
    """A worker's ScenarioError is pickled back to the pool; unpicklable, it broke the pool."""
    import pickle

    from collision_course.errors import ScenarioError
    e = pickle.loads(pickle.dumps(ScenarioError("a.yaml", "robots[0].speed", "too fast", 3)))
    assert (e.source, e.path, e.message, e.line, str(e)) == ("a.yaml", "robots[0].speed", "too fast", 3,
                                                            "a.yaml:3: robots[0].speed: too fast")
