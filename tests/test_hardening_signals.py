"""SIGINT / SIGTERM during measure, compare and sweep (run: test_hardening_failures.py): exit
130 / 143, no traceback, every file written so far valid and saying it is partial, sweep
workers stopped and finished rows kept for --resume."""
from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import ROOT, scenario_dict, write_yaml

LONG = scenario_dict(world={"bounds": [-10, -10, 10, 10], "dt": 0.01, "duration": 5000},
                     avoidance={"kind": "priority"})


def start(*argv, group=False):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    return subprocess.Popen([sys.executable, "-m", "collision_course.cli.main", *map(str, argv)],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=group)


def wait_for(cond, timeout=90):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if cond():
            return
        time.sleep(0.05)
    raise AssertionError("timed out waiting")


def stop(proc, sig, code, group=False):
    (os.killpg(proc.pid, sig) if group else proc.send_signal(sig))
    out, err = proc.communicate(timeout=90)
    assert proc.returncode == code, err
    assert "Traceback" not in err and "interrupted" in err
    return out, err


def children(pid: int) -> list[int]:
    out = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                if int((p / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    out.append(int(p.name))
            except (OSError, IndexError, ValueError):
                pass
    return out


def alive(pid: int) -> bool:
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_during_measure(tmp_path, sig, code):
    path = write_yaml(tmp_path, LONG)
    out = tmp_path / "m"
    proc = start("measure", path, "--out", out, "--predictors", "los,cpa", "--horizons", "1,2",
                 "--seeds", "3", "--no-plots")
    wait_for(lambda: (out / "measure.json").exists())
    time.sleep(0.5)
    stop(proc, sig, code)
    report = json.loads((out / "measure.json").read_text())
    assert report["complete"] is False and report["seeds_requested"] == 3
    assert not (out / "measure.md").exists()


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_during_compare(tmp_path, sig, code):
    quick = write_yaml(tmp_path, scenario_dict(world={"bounds": [-10, -10, 10, 10], "dt": 0.1,
                                                      "duration": 2}), "quick.yaml")
    slow = write_yaml(tmp_path, LONG, "slow.yaml")
    out = tmp_path / "c"
    proc = start("compare", quick, slow, "--policies", "none,priority", "--out", out)
    wait_for(lambda: (out / "compare.json").exists()
             and json.loads((out / "compare.json").read_text())["runs_done"] >= 2)
    time.sleep(0.3)
    stop(proc, sig, code)
    report = json.loads((out / "compare.json").read_text())
    assert report["complete"] is False and report["runs_total"] == 4
    assert report["runs_done"] == len(report["runs"]) >= 2
    assert not (out / "compare.md").exists()


def _spec(tmp_path) -> Path:
    write_yaml(tmp_path, scenario_dict(world={"bounds": [-10, -10, 10, 10], "dt": 0.01, "duration": 1}),
               "s.yaml")
    # four quick runs first, then four that would take far longer than the test
    return write_yaml(tmp_path, {"scenarios": ["s.yaml"], "seeds": [0, 1, 2, 3],
                                 "grid": {"world.duration": [0.2, 5000]}}, "spec.yaml")


@pytest.mark.parametrize("sig,code,group", [(signal.SIGINT, 130, True), (signal.SIGTERM, 143, False)])
def test_signal_during_sweep(tmp_path, sig, code, group):
    from collision_course.study.sweep import RESULTS, plan
    from collision_course.study.sweep_spec import load_spec

    spec = _spec(tmp_path)
    out = tmp_path / "sw"
    proc = start("sweep", spec, "--out", out, "--workers", "2", group=group)
    results = out / RESULTS
    wait_for(lambda: results.exists() and len(results.read_text().splitlines()) >= 4)
    time.sleep(0.5)                       # the long runs are under way
    kids = children(proc.pid)
    assert kids
    stop(proc, sig, code, group)
    time.sleep(0.5)
    assert not [k for k in kids if alive(k)], "sweep workers left running"
    rows = [json.loads(line) for line in results.read_text().splitlines()]
    assert len(rows) == 4 and not any(r["error"] for r in rows)
    status = json.loads((out / "sweep.json").read_text())
    assert status["complete"] is False and status["runs_total"] == 8 and status["runs_ok"] == 4
    with open(out / "results.csv", newline="") as fh:
        assert len(list(csv.DictReader(fh))) == 4
    _, runs = load_spec(spec)
    tasks, done = plan(runs, [], out, resume=True, keep_outputs=False)
    assert len(done) == 4 and len(tasks) == 4          # --resume runs only the rest


def _free_port() -> int:
    import socket
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def dask_cluster():
    """A real scheduler and one worker process on loopback, as a user would start them."""
    pytest.importorskip("distributed")
    port = _free_port()
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    address = f"tcp://127.0.0.1:{port}"
    quiet = dict(env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    sched = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                              "--port", str(port), "--no-dashboard"], **quiet)
    worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address,
                               "--nworkers", "1", "--nthreads", "1", "--no-dashboard"], **quiet)
    try:
        yield address
    finally:
        for proc in (worker, sched):
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait(timeout=30)


def test_sigint_during_a_dask_sweep(tmp_path, dask_cluster):
    from collision_course.study.sweep import RESULTS

    spec = _spec(tmp_path)
    out = tmp_path / "sw"
    proc = start("sweep", spec, "--out", out, "--scheduler", dask_cluster)
    results = out / RESULTS
    wait_for(lambda: results.exists() and len(results.read_text().splitlines()) >= 4, timeout=120)
    time.sleep(0.5)
    t0 = time.time()
    stop(proc, signal.SIGINT, 130)
    assert time.time() - t0 < 30                       # the client does not wait for the long runs
    rows = [json.loads(line) for line in results.read_text().splitlines()]
    assert len(rows) == 4 and not any(r["error"] for r in rows)
    status = json.loads((out / "sweep.json").read_text())
    assert status["complete"] is False and status["runs_ok"] == 4
