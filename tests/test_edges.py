"""Issue 15: the edges a new user hits (numbered items 1-10), one test or more each."""
from __future__ import annotations

import json
import os
import socket
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from conftest import ENV, ROOT, SCENARIOS, one_error_line, scenario_dict, write_yaml

HEAD_ON = SCENARIOS / "head_on.yaml"


# 1 -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("flag, target", [("--gif", "x.gif"), ("--mp4", "x.mp4"),
                                          ("--frames", "frames"), ("--out", "out")])
def test_output_path_under_a_file_is_one_line_exit_2(cli, tmp_path, flag, target):
    blocker = tmp_path / "afile.txt"
    blocker.write_text("not a folder\n")
    bad = str(blocker / target)
    out = bad if flag == "--out" else str(tmp_path / "o")
    argv = ["run", HEAD_ON, "--out", out] + ([] if flag == "--out" else [flag, bad])
    code, _, err = cli(*argv)
    assert code == 2
    line = one_error_line(err)
    assert f"{flag} {bad}" in line and "afile.txt is a file" in line
    assert not (tmp_path / "o").exists()          # refused before any work


@pytest.mark.parametrize("argv", [["measure", HEAD_ON, "--out"], ["compare", HEAD_ON, "--out"],
                                  ["plot", SCENARIOS, "--out"], ["scenarios", "copy", "head_on"]])
def test_other_commands_refuse_a_folder_under_a_file(cli, tmp_path, argv):
    blocker = tmp_path / "afile.txt"
    blocker.write_text("x")
    code, _, err = cli(*argv, blocker / "d")
    assert code == 2 and "afile.txt is a file, not a folder" in one_error_line(err)


def test_output_deeper_under_a_file_is_refused_too(cli, tmp_path):
    (tmp_path / "f").write_text("x")
    code, _, err = cli("run", HEAD_ON, "--out", tmp_path / "o", "--gif", tmp_path / "f" / "a" / "b.gif")
    assert code == 2 and "is a file" in one_error_line(err)


# 2 -----------------------------------------------------------------------------------------
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_sweep_scheduler_with_nothing_listening(cli, tmp_path):
    """Gives up after the 1 s asked for, not the default 10 s: timed against the cold start of
    the same imports on this machine, so a slow or busy machine does not fail it."""
    spec = write_yaml(tmp_path, {"scenarios": [str(HEAD_ON)]}, "spec.yaml")
    address = f"tcp://127.0.0.1:{_free_port()}"
    started = time.monotonic()
    subprocess.run([sys.executable, "-c", "import collision_course.cli.main, collision_course.study.sweep, distributed"],
                   check=True, capture_output=True)
    cold_start = time.monotonic() - started
    started = time.monotonic()
    code, _, err = cli("sweep", spec, "--out", tmp_path / "o", "--scheduler", address, "--connect-timeout", "1")
    took = time.monotonic() - started
    assert code == 2
    line = one_error_line(err)
    assert address in line and "within 1 s" in line
    assert took < 1 + 2 * cold_start + 2       # the timeout, the imports (twice: a busy machine), the exit


def test_sweep_connect_timeout_default_is_at_most_10_s():
    from collision_course.cli.main import build_parser
    args = build_parser().parse_args(["sweep", "s.yaml", "--out", "o"])
    assert 0 < args.connect_timeout <= 10


@pytest.mark.parametrize("value", ["0", "-1"])
def test_sweep_connect_timeout_refuses_nonsense(cli, tmp_path, value):
    code, _, err = cli("sweep", "s.yaml", "--out", tmp_path / "o", "--connect-timeout", value)
    assert code == 2 and "--connect-timeout" in one_error_line(err)


# 3 -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("argv", [["scenarios"], ["schema"], ["--help"], ["run", "--help"],
                                  ["run", str(HEAD_ON), "--out", "{tmp}/o"]])
def test_closed_stdout_is_quiet(tmp_path, argv):
    """The reader is gone before we write (`| head` that has exited): no traceback, no
    'Exception ignored', the status of a process stopped by SIGPIPE."""
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    r, w = os.pipe()
    os.close(r)                       # nobody will ever read: every write is EPIPE
    try:
        proc = subprocess.run([sys.executable, "-m", "collision_course", *argv], stdout=w,
                              stderr=subprocess.PIPE, text=True, env=ENV, timeout=120)
    finally:
        os.close(w)
    assert proc.stderr == ""
    # argparse swallows a failed write of --help itself and exits 0; ours stop as SIGPIPE would
    assert proc.returncode == (0 if "--help" in argv else 141)


# 4 -----------------------------------------------------------------------------------------
TOOLS = sorted((ROOT / "tools").glob("*.py"))


def _snapshot() -> dict:
    out = {}
    for folder in ("scenarios", "docs", "tests/data"):
        for p in (ROOT / folder).rglob("*"):
            if p.is_file():
                out[str(p)] = p.stat().st_mtime_ns
    return out


@pytest.mark.parametrize("tool", TOOLS, ids=lambda p: p.name)
def test_every_tool_takes_help_and_writes_nothing(tmp_path, tool):
    before = _snapshot()
    proc = subprocess.run([sys.executable, str(tool), "--help"], cwd=tmp_path, env=ENV,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("usage: "), proc.stdout[:200]
    assert _snapshot() == before
    assert list(tmp_path.iterdir()) == []


def test_make_avoidance_scenarios_writes_only_when_asked(tmp_path):
    tool = ROOT / "tools" / "make_avoidance_scenarios.py"
    proc = subprocess.run([sys.executable, str(tool), "--out", str(tmp_path)], capture_output=True,
                          text=True, env=ENV, timeout=120)
    assert proc.returncode == 1 and "out of date" in proc.stdout
    assert list(tmp_path.iterdir()) == []
    proc = subprocess.run([sys.executable, str(tool), "--out", str(tmp_path), "--write"],
                          capture_output=True, text=True, env=ENV, timeout=120)
    assert proc.returncode == 0
    written = sorted(p.name for p in tmp_path.iterdir())
    assert len(written) == 5
    # and what it writes is what is committed
    for name in written:
        assert (tmp_path / name).read_text() == (SCENARIOS / name).read_text()


# 5 -----------------------------------------------------------------------------------------
def test_sweep_grid_kind_replaces_the_blocks_options(tmp_path):
    from collision_course.study.sweep_spec import load_spec

    assert "turn_angle" in yaml.safe_load(HEAD_ON.read_text())["avoidance"]
    spec = write_yaml(tmp_path, {"scenarios": [str(HEAD_ON)], "grid": {"avoidance.kind": ["none", "orca"]}},
                      "spec.yaml")
    _, runs = load_spec(spec)
    assert [r.data["avoidance"] for r in runs] == [{"kind": "none"}, {"kind": "orca"}]


def test_sweep_grid_kind_matches_run_avoidance(cli, tmp_path):
    """The grid's `avoidance.kind: none` and `run --avoidance none` make the same run."""
    from collision_course.study.sweep import Task, execute
    from collision_course.study.sweep_spec import load_spec

    spec = write_yaml(tmp_path, {"scenarios": [str(HEAD_ON)], "grid": {"avoidance.kind": ["none"]}}, "spec.yaml")
    _, runs = load_spec(spec)
    r = runs[0]
    row = execute(Task(r.index, r.run_id, r.scenario, r.seed, r.params, r.data))
    code, _, _ = cli("run", HEAD_ON, "--out", tmp_path / "o", "--avoidance", "none")
    assert code == 0 and row["error"] == ""
    metrics = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert row["contacts"] == metrics["contacts"] and row["min_separation"] == metrics["min_separation"]


def test_sweep_grid_kind_and_options_validated_together(tmp_path):
    from collision_course.errors import ScenarioError
    from collision_course.study.sweep_spec import load_spec

    ok = write_yaml(tmp_path, {"scenarios": [str(HEAD_ON)],
                               "grid": {"avoidance.time_horizon": [1.5, 3.0], "avoidance.kind": ["orca"]}},
                    "ok.yaml")
    _, runs = load_spec(ok)
    assert [r.data["avoidance"] for r in runs] == [{"kind": "orca", "time_horizon": 1.5},
                                                   {"kind": "orca", "time_horizon": 3.0}]
    bad = write_yaml(tmp_path, {"scenarios": [str(HEAD_ON)],
                                "grid": {"avoidance.kind": ["orca", "none"], "avoidance.time_horizon": [2.0]}},
                     "bad.yaml")
    with pytest.raises(ScenarioError) as exc:
        load_spec(bad)
    msg = str(exc.value)
    assert "avoidance.kind='none'" in msg and "time_horizon" in msg and "expected one of: ;" not in msg
    assert not msg.rstrip().endswith(":")


def test_grid_predictor_kind_keeps_the_horizon_like_run_predictor(tmp_path):
    from collision_course.study.sweep_spec import load_spec

    spec = write_yaml(tmp_path, {"scenarios": [str(HEAD_ON)], "grid": {"predictor.kind": ["los"]}}, "spec.yaml")
    _, runs = load_spec(spec)
    horizon = yaml.safe_load(HEAD_ON.read_text())["predictor"]["horizon"]
    assert runs[0].data["predictor"] == {"kind": "los", "horizon": horizon}


# 6 -----------------------------------------------------------------------------------------
BAD = """name: bad
world: {bounds: [0, 0, 10, 10], dt: 0.1, duration: 5}
robots: []
obstacles:
  - {id: o, position: [5, 5], heading: 0, speed: 0, radius: 0.3, colour: red}
walls:
  - {kind: segment, points: [[0, 0]]}
"""


def test_validate_checks_every_file_and_reports_every_problem(cli, tmp_path):
    bad = write_yaml(tmp_path, BAD, "bad.yaml")
    worse = write_yaml(tmp_path, "name: [", "worse.yaml")
    code, out, err = cli("validate", HEAD_ON, bad, SCENARIOS / "thesis_two_robots.yaml", worse)
    assert code == 2
    assert f"{HEAD_ON}: ok" in out and "thesis_two_robots.yaml: ok" in out
    lines = err.splitlines()
    assert any("bad.yaml:3: robots:" in line for line in lines)
    assert any("bad.yaml:5: obstacles[0].colour: unknown key 'colour'" in line for line in lines)
    assert any("bad.yaml:7: walls[0].points:" in line for line in lines)
    assert any("worse.yaml" in line and "malformed YAML" in line for line in lines)
    assert "more problem" not in err and "Traceback" not in err
    assert "2 of 4 files failed" in err


def test_validate_all_good_exits_0(cli):
    code, out, err = cli("validate", HEAD_ON, SCENARIOS / "thesis_two_robots.yaml")
    assert code == 0 and out.count(": ok:") == 2 and err == ""


def test_run_still_says_one_line_and_counts_the_rest(cli, tmp_path):
    bad = write_yaml(tmp_path, BAD, "bad.yaml")
    code, _, err = cli("run", bad, "--out", tmp_path / "o")
    assert code == 2
    assert "(and 2 more problems; `collision-course validate` lists them)" in one_error_line(err)


# 7 -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("k", ["0", "-2"])
def test_trajectory_every_below_one_is_refused(cli, tmp_path, k):
    code, _, err = cli("run", HEAD_ON, "--out", tmp_path / "o", "--trajectory-every", k)
    assert code == 2
    assert f"--trajectory-every {k}: must be at least 1" in one_error_line(err)
    assert not (tmp_path / "o").exists()


# 8 -----------------------------------------------------------------------------------------
def test_tiny_dt_warns_but_validates(cli, tmp_path):
    doc = scenario_dict(world={"bounds": [-10, -10, 10, 10], "dt": 1e-6, "duration": 12.0})
    path = write_yaml(tmp_path, doc)
    code, out, err = cli("validate", path)
    assert code == 0 and "12,000,000 steps" in out
    assert "warning" in err and "hours" in err and "world.dt" in err


def test_ordinary_dt_does_not_warn(cli):
    code, _, err = cli("validate", HEAD_ON)
    assert code == 0 and "warning" not in err


def test_docs_state_the_generate_count_cap():
    from collision_course.scenario.generators import MAX_COUNT
    text = (ROOT / "docs" / "scenarios.md").read_text()
    assert f"{MAX_COUNT:,}" in text and "count" in text


# 9 -----------------------------------------------------------------------------------------
def test_missing_scenario_in_a_spec_is_named_once(cli, tmp_path):
    spec = write_yaml(tmp_path, {"scenarios": ["nothere.yaml"]}, "spec.yaml")
    code, _, err = cli("sweep", spec, "--out", tmp_path / "o")
    line = one_error_line(err)
    assert code == 2 and line.count("nothere.yaml") == 1 and "nothere.yaml: cannot read" in line


def test_union_field_paths_have_no_pydantic_tags(cli, tmp_path):
    spec = write_yaml(tmp_path, {"scenarios": [str(HEAD_ON)], "seeds": -1}, "spec.yaml")
    code, _, err = cli("sweep", spec, "--out", tmp_path / "o")
    line = one_error_line(err)
    assert code == 2 and "constrained" not in line and "['" not in line
    assert "spec.yaml:3: seeds: " in line and "greater than or equal to 1" in line


def test_list_length_messages_are_english(cli, tmp_path):
    code, _, err = cli("validate", write_yaml(tmp_path, scenario_dict(robots=[])))
    assert code == 2
    assert "robots: expected at least 1 item, got an empty list" in err


def test_validate_counts_in_the_singular(cli, tmp_path):
    doc = scenario_dict(obstacles=[{"id": "o", "position": [0, 5], "heading": 0, "speed": 0, "radius": 0.3}],
                        walls=[{"kind": "segment", "points": [[-9, 9], [9, 9]]}])
    doc["robots"] = doc["robots"][:1]
    code, out, _ = cli("validate", write_yaml(tmp_path, doc))
    assert code == 0
    assert "1 robot, 1 obstacle, 1 wall," in out and "obstacles" not in out


@pytest.mark.parametrize("flag, value, expect", [("--avoidance", "orcaa", "did you mean 'orca'"),
                                                 ("--predictor", "cpaa", "did you mean 'cpa'")])
def test_mistyped_kind_flag_is_named_not_the_file(cli, tmp_path, flag, value, expect):
    code, _, err = cli("run", HEAD_ON, "--out", tmp_path / "o", flag, value)
    line = one_error_line(err)
    assert code == 2 and line.startswith(f"collision-course: error: {flag} {value}: ")
    assert expect in line and "head_on.yaml" not in line


# 10 ----------------------------------------------------------------------------------------
def _modes(folder: Path) -> dict:
    return {p.name: stat.S_IMODE(p.stat().st_mode) for p in folder.iterdir() if p.is_file()}


@pytest.mark.parametrize("umask, mode", [(0o027, 0o640)])     # not the usual 022: it must be read
def test_outputs_get_the_users_umask(tmp_path, umask, mode):
    spec = write_yaml(tmp_path, {"scenarios": [str(HEAD_ON)], "grid": {"avoidance.kind": ["none"]}},
                      "spec.yaml")
    for argv in (["run", HEAD_ON, "--out", tmp_path / "run"],
                 ["sweep", spec, "--out", tmp_path / "sweep", "--workers", "1"]):
        proc = subprocess.run([sys.executable, "-m", "collision_course", *map(str, argv)], env=ENV,
                              capture_output=True, text=True, timeout=300,
                              preexec_fn=lambda: os.umask(umask))
        assert proc.returncode == 0, proc.stderr
    run, sweep = _modes(tmp_path / "run"), _modes(tmp_path / "sweep")
    assert {"metrics.json", "scenario.yaml", "events.jsonl", "trajectory.csv"} <= set(run)
    assert {"summary.md", "results.csv", "sweep.json"} <= set(sweep)
    assert set(run.values()) == {mode}, run
    assert set(sweep.values()) == {mode}, sweep
