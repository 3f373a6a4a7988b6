"""`run` end to end: the output contract, determinism, partial outputs, the folder guard."""
from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time

from conftest import ROOT, SCENARIOS, scenario_dict, write_yaml

EVENT_FIELDS = {"contact": ["a", "b", "point"], "contact_end": ["a", "b"], "warning": ["a", "b", "predictor", "ttc"],
                "warning_end": ["a", "b"], "maneuver": ["robot", "action"], "goal_reached": ["robot"]}
METRICS = ["contacts", "wall_contacts", "first_contact_t", "min_separation", "warnings", "maneuvers",
           "goals_reached", "robots", "steps", "wall_time_s", "complete"]


def events(out):
    with open(out / "events.jsonl") as fh:
        return [json.loads(line) for line in fh]


def check_contract(out):
    evs = events(out)
    ts = [e["t"] for e in evs]
    assert ts == sorted(ts)
    for e in evs:
        for key in EVENT_FIELDS[e["type"]]:
            assert key in e, e
        if e["type"] == "maneuver":
            assert e["action"] in {"slow", "speed_up", "turn", "restore"}
    with open(out / "trajectory.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["t", "id", "x", "y", "heading", "speed"]
    assert all(math.isfinite(float(r[k])) for r in rows for k in ("t", "x", "y", "heading", "speed"))
    metrics = json.loads((out / "metrics.json").read_text())
    for key in METRICS:
        assert key in metrics
    return evs, rows, metrics


def test_run_writes_the_contract(tmp_path, cli):
    out = tmp_path / "out"
    code, stdout, err = cli("run", SCENARIOS / "thesis_two_robots.yaml", "--out", out, "--avoidance", "none")
    assert code == 0, err
    assert "contacts 1" in stdout
    evs, rows, m = check_contract(out)
    assert m["complete"] and m["contacts"] == 1 and m["robots"] == 2 and m["steps"] == 80
    assert 2.6 <= m["first_contact_t"] <= 2.67
    assert m["min_separation"] < 0                      # they did overlap
    assert {r["id"] for r in rows} == {"r1", "r2"}
    assert len(rows) == 2 * (80 + 1)                     # every step, and the final state
    contact = next(e for e in evs if e["type"] == "contact")
    assert (contact["a"], contact["b"]) == ("r1", "r2") and len(contact["point"]) == 2


def test_goal_reached_and_maneuvers_recorded(tmp_path, cli):
    out = tmp_path / "o"
    code, _, err = cli("run", SCENARIOS / "head_on.yaml", "--out", out)
    assert code == 0, err
    evs, _, m = check_contract(out)
    assert m["goals_reached"] == 2 and m["contacts"] == 0
    assert {e["robot"] for e in evs if e["type"] == "goal_reached"} == {"a", "b"}
    turns = [e for e in evs if e["type"] == "maneuver" and e["action"] == "turn"]
    assert turns and {e["robot"] for e in turns} == {"a"}          # the lower id turns


def test_same_seed_gives_byte_identical_outputs(tmp_path, cli):
    for k in (1, 2):
        assert cli("run", SCENARIOS / "circle_swap_12.yaml", "--out", tmp_path / f"r{k}")[0] == 0
    for name in ("events.jsonl", "trajectory.csv"):
        assert (tmp_path / "r1" / name).read_bytes() == (tmp_path / "r2" / name).read_bytes()


def test_sensing_noise_is_seeded(tmp_path, cli):
    doc = scenario_dict(sensing={"position_noise": 0.05}, avoidance={"kind": "priority"},
                        predictor={"kind": "cpa", "horizon": 3})
    path = write_yaml(tmp_path, doc)
    outs = []
    for k, seed in enumerate((1, 1, 2)):
        out = tmp_path / f"s{k}"
        assert cli("run", path, "--out", out, "--seed", seed)[0] == 0
        outs.append((out / "trajectory.csv").read_bytes())
    assert outs[0] == outs[1] and outs[0] != outs[2]


def test_refuses_foreign_non_empty_folder(tmp_path, cli):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    code, _, err = cli("run", SCENARIOS / "head_on.yaml", "--out", out)
    assert code == 2 and "--force" in err
    assert (out / "thesis.tex").read_text() == "precious"
    assert cli("run", SCENARIOS / "head_on.yaml", "--out", out, "--force")[0] == 0
    assert cli("run", SCENARIOS / "head_on.yaml", "--out", out)[0] == 0     # ours now: reuse is fine


def test_sigterm_leaves_valid_partial_outputs(tmp_path):
    doc = scenario_dict(world={"bounds": [-10, -10, 10, 10], "dt": 0.01, "duration": 10000})
    path = write_yaml(tmp_path, doc)
    out = tmp_path / "o"
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    proc = subprocess.Popen([sys.executable, "-m", "collision_course.cli.main", "run", str(path), "--out", str(out)],
                            env=env, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    traj = out / "trajectory.csv"
    # wait for steps, not for a fixed time: the first step may load compiled kernels first
    while time.time() < deadline and not (traj.exists() and traj.read_text().count("\n") > 8):
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 143, err
    assert "Traceback" not in err
    evs, rows, m = check_contract(out)
    assert m["complete"] is False and 0 < m["t_reached"] < 10000
    assert len(rows) > 2


def test_every_shipped_scenario_validates(cli):
    paths = sorted(SCENARIOS.glob("*.yaml"))
    assert len(paths) >= 15
    for path in paths:
        code, out, err = cli("validate", path)
        assert code == 0, (path, err)
