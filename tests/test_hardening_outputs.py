"""Output folders and failing plug-ins, for every command that writes.

- A non-empty folder that is not a previous output of ours is refused (exit 2, nothing
  written, the foreign file untouched) unless --force; a previous output is reused.
- A plug-in that raises mid-run in measure / compare: exit 1, one message naming the plug-in
  and the step, partial outputs valid and saying so; in a sweep the run's row records it and
  the sweep goes on.
"""
from __future__ import annotations

import json

import pytest

import sweep_plugins  # noqa: F401  (registers explode_at_3, explode_policy, explode_for_tests)
from conftest import scenario_dict, write_yaml


def short(**kw):
    return scenario_dict(world={"bounds": [-10, -10, 10, 10], "dt": 0.1, "duration": 1.0}, **kw)


def command(name, tmp_path, out):
    """argv of `name` writing into `out`, with its inputs made in tmp_path."""
    scen = write_yaml(tmp_path, short(), "s.yaml")
    if name == "run":
        return ["run", scen, "--out", out]
    if name == "measure":
        return ["measure", scen, "--out", out, "--predictors", "cpa", "--horizons", "1", "--no-plots"]
    if name == "compare":
        return ["compare", scen, "--policies", "none,priority", "--out", out, "--quiet"]
    if name == "sweep":
        spec = write_yaml(tmp_path, {"scenarios": ["s.yaml"], "seeds": [0, 1]}, "spec.yaml")
        return ["sweep", spec, "--out", out, "--workers", "1"]
    if name == "plot":
        run = tmp_path / "the_run"
        if not run.exists():
            from collision_course.cli.main import main
            assert main(["run", str(scen), "--out", str(run)]) == 0
        return ["plot", run, "--out", out]
    raise AssertionError(name)


WRITERS = ["run", "measure", "compare", "sweep", "plot"]


@pytest.mark.parametrize("name", WRITERS)
def test_foreign_folder_refused_unless_forced(tmp_path, cli, name):
    out = tmp_path / "foreign"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    argv = command(name, tmp_path, out)
    code, _, err = cli(*argv)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "--force" in err and str(out) in err
    assert sorted(p.name for p in out.iterdir()) == ["thesis.tex"]
    code, _, err = cli(*argv, "--force")
    assert code == 0, err
    assert (out / "thesis.tex").read_text() == "precious"


@pytest.mark.parametrize("name", WRITERS)
def test_own_previous_output_is_reused_and_a_file_is_refused(tmp_path, cli, name):
    out = tmp_path / "mine"
    argv = command(name, tmp_path, out)
    assert cli(*argv)[0] == 0
    if name == "sweep":
        argv.append("--resume")          # a finished sweep is continued, not silently redone
    code, _, err = cli(*argv)
    assert code == 0, err
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    argv = command(name, tmp_path, a_file)
    code, _, err = cli(*argv)
    assert code == 2 and "not a directory" in err and a_file.read_text() == "x"


def test_plugin_failure_in_measure(tmp_path, cli):
    scen = write_yaml(tmp_path, short())
    out = tmp_path / "m"
    code, _, err = cli("measure", scen, "--out", out, "--predictors", "cpa,explode_at_3",
                       "--horizons", "1", "--no-plots")
    assert code == 1, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "explode_at_3 (horizon 1 s)" in err and "step 3" in err and "ZeroDivisionError" in err
    report = json.loads((out / "measure.json").read_text())
    assert report["complete"] is False


def test_plugin_failure_in_compare(tmp_path, cli):
    scen = write_yaml(tmp_path, short())
    out = tmp_path / "c"
    code, _, err = cli("compare", scen, "--policies", "none,explode_policy", "--out", out, "--quiet")
    assert code == 1, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "explode_policy" in err and "step 4" in err and "KeyError" in err
    report = json.loads((out / "compare.json").read_text())
    assert report["complete"] is False and [r["policy"] for r in report["runs"]] == ["none"]


def test_plugin_failure_in_sweep_is_a_row(tmp_path, cli):
    write_yaml(tmp_path, short(), "s.yaml")
    spec = write_yaml(tmp_path, {"scenarios": ["s.yaml"], "plugins": ["sweep_plugins"],
                                 "grid": {"predictor.kind": ["cpa", "explode_for_tests"]}}, "spec.yaml")
    out = tmp_path / "sw"
    code, stdout, err = cli("sweep", spec, "--out", out, "--workers", "1")
    assert code == 0, err
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    bad = [r for r in rows if r["error"]]
    assert len(rows) == 2 and len(bad) == 1
    assert "'explode_for_tests' failed at step 2" in bad[0]["error"]
    assert json.loads((out / "sweep.json").read_text()) == {"complete": True, "runs_total": 2, "runs_ok": 1}
    assert "1 failed" in stdout


def test_frames_folder_with_foreign_files_refused_before_the_run(tmp_path, cli):
    path = write_yaml(tmp_path, scenario_dict())
    frames = tmp_path / "frames"
    frames.mkdir()
    (frames / "notes.txt").write_text("mine")
    out = tmp_path / "out"
    code, _, err = cli("run", path, "--out", out, "--frames", frames)
    assert code == 2 and "--frames" in err and "--force" in err
    assert not out.exists() and (frames / "notes.txt").read_text() == "mine"
    code, _, err = cli("run", path, "--out", out, "--frames", frames, "--force")
    assert code == 0, err
    assert (frames / "notes.txt").exists() and (frames / "frame_00000.png").exists()
    code, _, err = cli("run", path, "--out", out, "--frames", tmp_path / "only_ours")
    assert code == 0 and cli("run", path, "--out", out, "--frames", tmp_path / "only_ours")[0] == 0
