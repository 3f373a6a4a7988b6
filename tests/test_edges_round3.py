"""Issue 26: edges a newcomer hits, round three (items 1-16), one test or more each."""
from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import pytest

from conftest import ENV, ROOT, SCENARIOS, one_error_line, scenario_dict, write_yaml

HEAD_ON = SCENARIOS / "head_on.yaml"


# 4 -----------------------------------------------------------------------------------------
def test_results_scenario_column_is_the_spec_path_for_good_and_failed_rows():
    from collision_course.study.sweep import Task, execute

    good = scenario_dict()
    bad = scenario_dict(robots=[{"id": "a", "position": [0, 0], "speed": 1.0}])   # one robot: fine...
    bad["world"] = {"bounds": [-10, -10, 10, 10], "dt": 0.1, "duration": -1}      # ...a bad duration is not
    rows = [execute(Task(k, f"r{k}", "scenarios/head_on.yaml", 0, {}, data)) for k, data in enumerate((good, bad))]
    assert not rows[0]["error"] and rows[1]["error"]
    assert [r["scenario"] for r in rows] == ["scenarios/head_on.yaml"] * 2


# 5 -----------------------------------------------------------------------------------------
def test_summary_md_has_the_sd_columns_summary_csv_has():
    from collision_course.study.sweep_report import markdown, summarise

    rows = [{"scenario": "a.yaml", "contacts": c, "min_separation": 0.5, "error": ""} for c in (1, 3)]
    summary = summarise(rows, [])
    header = markdown(summary).splitlines()[0]
    assert "contacts_sd" in header and "contacts_mean" in header
    assert [c.strip() for c in header.strip("|").split("|")] == list(summary[0])
    assert "| 1.414 |" in markdown(summary)         # sd of 1 and 3


# 7 -----------------------------------------------------------------------------------------
def test_collision_probability_run_raises_no_numpy_warning():
    from collision_course import Simulation
    from collision_course.scenario import read_yaml, scenario_from_data
    from collision_course.scenario.overrides import replace_kind

    data, node, src = read_yaml(HEAD_ON)
    sc = scenario_from_data(replace_kind(data, "predictor", "collision_probability"), src, node)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sim = Simulation(sc).run()
    assert any(e["type"] == "warning" for e in sim.events)


# 8 -----------------------------------------------------------------------------------------
def test_predictor_option_typo_on_the_command_line_gets_did_you_mean(cli, tmp_path):
    code, _, err = cli("measure", HEAD_ON, "--predictors", "cpa:hodl=1", "--out", tmp_path / "m", "--no-plots")
    assert code == 2
    line = one_error_line(err)
    assert "--predictors cpa:hodl=1" in line and "did you mean 'hold'?" in line
    assert "Extra inputs" not in line and "validate" not in line


# 9 -----------------------------------------------------------------------------------------
def test_measure_help_names_every_predictor_form(cli, capsys):
    from collision_course.cli.main import main

    with pytest.raises(SystemExit):
        main(["measure", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for form in (":measured", ":estimated", ":tracked", ":option=value"):
        assert form in text
    from collision_course.study.measure import parse_predictors
    example = text.split("e.g. ")[1].split(")")[0]
    assert [e.label for e in parse_predictors(example)] == ["cpa:tracked:hold=2", "los"]


# 15d ---------------------------------------------------------------------------------------
def test_readme_run_sample_is_what_run_prints(tmp_path):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    block = readme.split("### `run` and its outputs")[1].split("```")[1]
    commands = [line[2:] for line in block.splitlines() if line.startswith("$ ")]
    assert len(commands) == 2
    printed = []
    for command in commands:
        argv = command.split()[1:]
        argv[1] = str(ROOT / argv[1])
        done = subprocess.run([sys.executable, "-m", "collision_course", *argv], cwd=tmp_path, env=ENV,
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        printed += [f"$ {command}", *done.stdout.splitlines()]
    masked = [line.split(" simulated in ")[0] for line in printed]
    assert masked == [line.split(" simulated in ")[0] for line in block.strip().splitlines()]


# 15a, 15b ----------------------------------------------------------------------------------
def test_finished_compare_json_says_runs_done_and_total(cli, tmp_path):
    scenario = write_yaml(tmp_path, scenario_dict(world={"bounds": [-10, -10, 10, 10], "dt": 0.1,
                                                         "duration": 1.0}))
    code, _, _ = cli("compare", scenario, "--policies", "none,priority", "--seeds", 2,
                     "--out", tmp_path / "c", "--quiet")
    assert code == 0
    doc = json.loads((tmp_path / "c" / "compare.json").read_text())
    assert doc["complete"] is True
    assert doc["runs_done"] == doc["runs_total"] == 4 == len(doc["runs"])


def test_compare_intervals_of_positive_quantities_stay_positive():
    from collision_course.study.compare import _cell, aggregate

    walls = [0.011, 0.012, 0.61]         # one slow run: the t interval reaches far below 0
    rows = [{"scenario": "s", "policy": "none", "seed": k,
             "metrics": {"wall_time_s": w, "robot_contacts": c, "success": 1.0, "min_separation": m}}
            for k, (w, c, m) in enumerate(zip(walls, (0, 0, 3), (-0.01, 0.2, 0.3)))]
    agg = aggregate(rows, ["none"])["s"]["none"]
    assert agg["wall_time_s"]["lo"] == 0.0 and agg["wall_time_s"]["hi"] > 0.61
    assert agg["robot_contacts"]["lo"] == 0.0
    assert agg["min_separation"]["lo"] < -0.01        # a separation may be negative: not clipped
    assert _cell(agg["wall_time_s"]).startswith("0.211 [0, ")


# 15c ---------------------------------------------------------------------------------------
def test_plot_out_refuses_a_run_folder_holding_a_users_file(cli, tmp_path):
    from collision_course.cli.plot import check_plot_dir

    run = tmp_path / "run"
    code, _, _ = cli("run", HEAD_ON, "--out", run)
    assert code == 0
    check_plot_dir(run, force=False)                 # a run folder of ours alone: fine
    (run / "notes.txt").write_text("mine\n")
    code, _, err = cli("plot", run, "--out", run)
    assert code == 2 and "'notes.txt'" in one_error_line(err)
    assert not (run / "trajectories.png").exists()
    code, _, _ = cli("plot", run, "--out", run, "--force")
    assert code == 0 and (run / "trajectories.png").exists()


# 14 ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("argv, said", [
    (["run", "head_on", "--otu", "out/x"], "unknown option --otu (did you mean --out?)"),
    (["run", "head_on", "--out", "x", "--avoidence", "none"], "unknown option --avoidence (did you mean --avoidance?)"),
    (["scenarios", "copy", "head_on", "d", "--frce"], "unknown option --frce (did you mean --force?)"),
    (["validate", "head_on", "--zzz"], "unknown option --zzz"),
])
def test_flag_typos_suggest_the_nearest_flag_with_the_subcommands_usage(capsys, argv, said):
    from collision_course.cli.main import main

    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err
    command = " ".join(argv[:2] if argv[0] == "scenarios" else argv[:1])
    assert err.startswith(f"usage: collision-course {command} ")
    assert err.rstrip().splitlines()[-1] == f"collision-course {command}: error: {said}"


# 12 ----------------------------------------------------------------------------------------
def test_a_scenario_given_to_sweep_is_named_as_such(cli, tmp_path):
    code, _, err = cli("sweep", HEAD_ON, "--out", tmp_path / "o")
    line = one_error_line(err)
    assert code == 2 and "this is a scenario file, not a sweep spec" in line
    assert "unknown key" not in line and "validate" not in line
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("command", ["run", "validate"])
def test_a_sweep_spec_given_to_run_is_named_as_such(cli, tmp_path, command):
    spec = write_yaml(tmp_path, {"scenarios": ["head_on"], "seeds": 2}, "spec.yaml")
    code, _, err = cli(command, spec, *(["--out", tmp_path / "o"] if command == "run" else []))
    line = one_error_line(err)
    assert code == 2 and "this is a sweep spec" in line and "collision-course sweep" in line
    assert "sensing" not in line


def test_a_spec_with_two_typos_does_not_send_the_user_to_validate(cli, tmp_path):
    spec = write_yaml(tmp_path, {"scenarios": ["head_on"], "seds": 2, "grd": {}}, "spec.yaml")
    code, _, err = cli("sweep", spec, "--out", tmp_path / "o")
    line = one_error_line(err)
    assert code == 2 and "did you mean 'seeds'?" in line and "and 1 more problem" in line
    assert "validate" not in line


# 13 ----------------------------------------------------------------------------------------
def test_a_sweep_spec_may_name_a_shipped_example(tmp_path):
    from collision_course.study.sweep_spec import load_spec

    spec = write_yaml(tmp_path, {"scenarios": ["head_on", "crossing_equal.yaml"], "seeds": 2}, "spec.yaml")
    _, runs = load_spec(spec)
    assert [(r.scenario, r.seed) for r in runs] == [("head_on", 0), ("head_on", 1),
                                                    ("crossing_equal.yaml", 0), ("crossing_equal.yaml", 1)]
    assert runs[0].data["name"] == "head_on"


@pytest.mark.parametrize("argv", [["run", "headon", "--out", "OUT"], ["validate", "headon"],
                                  ["measure", "headon", "--out", "OUT"], ["compare", "headon", "--out", "OUT"],
                                  ["view", "headon", "--screenshot", "OUT.png"],
                                  ["plot", str(SCENARIOS), "--scenario", "headon", "--out", "OUT"]])
def test_a_near_miss_of_a_shipped_name_gets_the_nearest(cli, tmp_path, argv):
    code, _, err = cli(*[str(tmp_path / "o") if a == "OUT" else str(tmp_path / "o.png") if a == "OUT.png"
                         else a for a in argv])
    line = one_error_line(err)
    assert code == 2 and "headon" in line and "did you mean 'head_on'?" in line
    assert not (tmp_path / "o").exists()


def test_a_spec_with_a_near_miss_gets_the_nearest_name_and_its_line(tmp_path):
    from collision_course.errors import ScenarioError
    from collision_course.study.sweep_spec import load_spec

    spec = write_yaml(tmp_path, {"scenarios": ["head_on", "crossing_equl"]}, "spec.yaml")
    with pytest.raises(ScenarioError) as err:
        load_spec(spec)
    assert err.value.path == "scenarios[1]" and "did you mean 'crossing_equal'?" in str(err.value)


# 10 ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("frames", [0, 30, 9999])
def test_live_and_replay_screenshots_show_the_same_step(cli, tmp_path, frames):
    import numpy as np

    from collision_course.render.replay import Recording
    from collision_course.render.viewer import Viewer
    from collision_course.scenario import load_scenario

    code, _, _ = cli("run", HEAD_ON, "--out", tmp_path / "run")
    assert code == 0
    live = Viewer(load_scenario(HEAD_ON), (320, 320), headless=True)
    live.run_headless(frames, tmp_path / "live.png")
    replay = Viewer(None, (320, 320), recording=Recording(tmp_path / "run"), headless=True)
    replay.run_headless(frames, tmp_path / "replay.png")
    a, b = live.current_frame(), replay.current_frame()
    assert a.step == b.step == min(frames, live.sim.n_steps)
    assert np.allclose(a.pos, b.pos, atol=1e-5) and a.t == pytest.approx(b.t)
    assert (a.contacts, len(a.warn_i)) == (b.contacts, len(b.warn_i))


# 11 ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("argv", [["--frames", "3", "--screenshot", "UNDER/s.png"], ["--out-dir", "UNDER/d"]])
def test_view_says_a_path_under_a_file_as_run_does(cli, tmp_path, argv):
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    code, _, err = cli("view", HEAD_ON, *[a.replace("UNDER", str(blocker)) for a in argv])
    line = one_error_line(err)
    assert code == 2 and f"{blocker} is a file, not a folder" in line and "File exists" not in line


# 6 -----------------------------------------------------------------------------------------
def test_validate_reports_every_kind_of_problem_at_once(cli, tmp_path):
    doc = scenario_dict(predictor={"kind": "cpa", "horizn": 3}, avoidance={"kind": "priorty"})
    doc["robots"][1]["position"] = [-2.9, 0.0]            # overlaps robot a at the start
    path = write_yaml(tmp_path, doc)
    code, _, err = cli("validate", path)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 3 and "Traceback" not in err
    assert "overlaps" in lines[0]
    assert "predictor.horizn" in lines[1] and "did you mean 'horizon'?" in lines[1]
    assert "avoidance.kind" in lines[2] and "did you mean 'priority'?" in lines[2]
    code, _, err = cli("run", path, "--out", tmp_path / "o")       # run: the first, and a count
    assert code == 2 and "overlaps" in one_error_line(err) and "and 2 more problems" in err


# 16 ----------------------------------------------------------------------------------------
def _big_step(tmp_path, dt=5.0):
    doc = scenario_dict(world={"bounds": [-50, -50, 50, 50], "dt": dt, "duration": 20.0},
                        avoidance={"kind": "none"})
    for robot, x in zip(doc["robots"], (-20.0, 20.0)):
        robot.update(position=[x, 0.0], speed=3.0)
    return write_yaml(tmp_path, doc)


@pytest.mark.parametrize("command", ["run", "validate", "measure"])
def test_a_step_longer_than_a_robot_can_be_seen_across_warns_once(cli, tmp_path, command):
    path = _big_step(tmp_path)
    extra = [] if command == "validate" else ["--out", tmp_path / "o"] + (["--no-plots"] if command == "measure" else [])
    code, _, err = cli(command, path, *extra)
    assert code == 0
    lines = [line for line in err.splitlines() if "diameter" in line]
    assert len(lines) == 1 and lines[0].startswith("collision-course: warning: ")
    assert "world.dt 5 s" in lines[0] and "15 m per control step" in lines[0] and "0.4 m" in lines[0]


def test_no_big_step_warning_where_robots_stay_within_their_diameter(cli, tmp_path):
    code, _, err = cli("validate", _big_step(tmp_path, dt=0.1), HEAD_ON)
    assert code == 0 and "warning" not in err


# 1 -----------------------------------------------------------------------------------------
def _command() -> list[str]:
    """The installed console script when there is one (what a user types), else `python -m`."""
    script = Path(sys.executable).with_name("collision-course")
    return [str(script)] if script.exists() else [sys.executable, "-m", "collision_course"]


@pytest.mark.parametrize("delay", [0.15, 0.3, 0.5, 0.8, 1.2])
def test_ctrl_c_during_start_up_is_one_line(tmp_path, delay):
    """Sent while numba, scipy and the subcommand load (about the first second), or while
    the run starts: never a traceback, exit 130 (-2: ended by the signal, said in one line)."""
    proc = subprocess.Popen([*_command(), "run", "dense_crossing", "--out", str(tmp_path / "o")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV, cwd=tmp_path)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert proc.returncode in (130, -signal.SIGINT), (proc.returncode, err)
    lines = err.strip().splitlines()
    assert len(lines) <= 1 and all(line.startswith("collision-course: interrupted") for line in lines), err


def test_ctrl_c_after_the_work_while_python_exits_is_one_line(tmp_path):
    code = ("import os, signal, sys\n"
            "sys.argv = ['collision-course', 'validate', 'head_on']\n"
            "from collision_course.cli.main import main\n"
            "code = main()\n"
            "os.kill(os.getpid(), signal.SIGINT)\n"       # the interpreter's shutdown, as late as it gets
            "signal.pause() if hasattr(signal, 'pause') else None\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=ENV, timeout=60)
    assert done.returncode == 130
    assert done.stderr.strip() == "collision-course: interrupted by SIGINT" and "ok" in done.stdout


def test_importing_the_package_is_light():
    """The console script's first import must not pull in numba or scipy: that is where an
    early Ctrl-C would land, before main() can catch it."""
    code = "import sys, collision_course.cli.main; print(sorted(m for m in ('numba', 'scipy', 'numpy', 'pydantic') if m in sys.modules))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=ENV, timeout=60)
    assert done.stdout.strip() == "[]", done.stderr


# 2 -----------------------------------------------------------------------------------------
def _small_spec(tmp_path, seeds=2, **extra):
    fast = {"bounds": [-10, -10, 10, 10], "dt": 0.1, "duration": 1.0}
    write_yaml(tmp_path, scenario_dict(world=fast), "s.yaml")
    return write_yaml(tmp_path, {"scenarios": ["s.yaml"], "seeds": seeds, **extra}, "spec.yaml")


def test_interrupt_while_the_reports_are_written_leaves_a_true_sweep_json(cli, tmp_path, monkeypatch):
    """All runs done, Ctrl-C during the summary plot: sweep.json must say so (runs_ok, why it
    stopped), not the 0 of the start, and results.csv must hold every row."""
    import csv

    from collision_course.cli.common import Interrupted
    from collision_course.study import sweep as sweep_module

    real = sweep_module.write_reports

    def interrupted_at_the_plot(rows, grid, out, plots=True):
        if plots:
            real(rows, grid, out, plots=False)
            raise Interrupted(signal.SIGINT)
        return real(rows, grid, out, plots=plots)

    monkeypatch.setattr(sweep_module, "write_reports", interrupted_at_the_plot)
    out = tmp_path / "o"
    code, _, err = cli("sweep", _small_spec(tmp_path), "--out", out, "--workers", 1)
    assert code == 130 and "interrupted by SIGINT" in err
    status = json.loads((out / "sweep.json").read_text())
    assert status["complete"] is False and status["runs_total"] == status["runs_ok"] == 2
    assert "SIGINT" in status["stopped_by"] and "--resume" in status["resume"]
    with open(out / "results.csv", newline="") as fh:
        assert len(list(csv.DictReader(fh))) == 2
    assert not (out / "summary.png").exists()
    monkeypatch.setattr(sweep_module, "write_reports", real)
    code, _, _ = cli("sweep", tmp_path / "spec.yaml", "--out", out, "--resume", "--workers", 1)
    assert code == 0 and json.loads((out / "sweep.json").read_text())["complete"] is True
    assert (out / "summary.png").exists()


# 3 -----------------------------------------------------------------------------------------
def test_sweep_from_a_script_without_a_main_guard(tmp_path):
    spec = _small_spec(tmp_path)
    script = tmp_path / "study.py"
    script.write_text("from collision_course import sweep\n"
                      f"rows = sweep({str(spec)!r}, {str(tmp_path / 'o')!r}, workers=2)\n"
                      "print('rows', len(rows), 'failed', sum(bool(r['error']) for r in rows))\n")
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=ENV,
                          cwd=tmp_path, timeout=240)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == ["rows 2 failed 0"], done.stdout + done.stderr
    assert "Traceback" not in done.stderr
    assert json.loads((tmp_path / "o" / "sweep.json").read_text())["complete"] is True


def test_workers_that_die_stop_the_sweep_with_one_line_not_exit_0(cli, tmp_path):
    spec = _small_spec(tmp_path, seeds=3, plugins=["sweep_dying_plugin"],
                       grid={"predictor.kind": ["die_for_tests"]})
    out = tmp_path / "o"
    code, _, err = cli("sweep", spec, "--out", out, "--workers", 1)
    line = one_error_line(err)
    assert code == 1 and "worker processes stopped" in line and "--resume" in line
    status = json.loads((out / "sweep.json").read_text())
    assert status["complete"] is False and status["runs_ok"] == 0 and "WorkersLost" in status["stopped_by"]


@pytest.mark.parametrize("after", [0.2, 0.6])
def test_ctrl_c_while_the_sweep_workers_start_is_clean(tmp_path, after):
    """sweep.json is written just before the workers start, which takes a second or more (each
    imports numba): an interrupt then must stop a worker still starting too, and print no
    traceback from the pool's thread or from the worker."""
    spec = _small_spec(tmp_path)
    out = tmp_path / "o"
    proc = subprocess.Popen([*_command(), "sweep", str(spec), "--out", str(out), "--workers", "1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV, cwd=tmp_path)
    deadline = time.monotonic() + 60
    while not (out / "sweep.json").exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    time.sleep(after)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "Traceback" not in err, err
    assert err.strip().splitlines() == ["collision-course: interrupted by SIGINT; partial outputs kept"], err
    status = json.loads((out / "sweep.json").read_text())
    assert status["complete"] is False and "SIGINT" in status.get("stopped_by", ""), status
