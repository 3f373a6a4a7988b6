"""A plug-in that raises mid-run, and SIGINT: exit status, message, valid partial outputs."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

import sweep_plugins  # noqa: F401  (registers explode_at_5)
from conftest import ROOT, scenario_dict, write_yaml


def test_plugin_failure_exit_1_names_plugin_and_step(tmp_path, cli):
    path = write_yaml(tmp_path, scenario_dict(predictor={"kind": "explode_at_5"}))
    out = tmp_path / "o"
    code, _, err = cli("run", path, "--out", out)
    assert code == 1
    assert "explode_at_5" in err and "step 5" in err and "ZeroDivisionError" in err
    assert "Traceback" not in err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["complete"] is False and metrics["steps"] == 5
    for line in (out / "events.jsonl").read_text().splitlines():
        json.loads(line)


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_during_run(tmp_path, sig, code):
    doc = scenario_dict(world={"bounds": [-10, -10, 10, 10], "dt": 0.01, "duration": 10000},
                        avoidance={"kind": "priority"})
    path = write_yaml(tmp_path, doc)
    out = tmp_path / "o"
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    proc = subprocess.Popen([sys.executable, "-m", "collision_course.cli.main", "run", str(path),
                             "--out", str(out)], env=env, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    traj = out / "trajectory.csv"
    # wait for steps, not for a fixed time: the first step may load compiled kernels first
    while time.time() < deadline and not (traj.exists() and traj.read_text().count("\n") > 8):
        time.sleep(0.05)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert "Traceback" not in err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["complete"] is False and metrics["t_reached"] > 0
    for line in (out / "events.jsonl").read_text().splitlines():
        json.loads(line)
    lines = (out / "trajectory.csv").read_text().splitlines()
    assert all(len(l.split(",")) == 6 for l in lines)
