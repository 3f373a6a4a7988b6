"""compare, measure and sweep warn before a job of many runs that will take hours (as `run`
does for one long run), and compare takes a shipped example's name as `run` does."""
from __future__ import annotations

import json

import pytest

from conftest import scenario_dict, write_yaml

TINY_DT = {"bounds": [-10, -10, 10, 10], "dt": 1e-5, "duration": 60.0}   # 6,000,000 steps, ~35 min a run


def blocked_out(tmp_path):
    """An --out that cannot be made: the command stops after its checks, before any run."""
    blocker = tmp_path / "afile.txt"
    blocker.write_text("not a folder\n")
    return blocker / "out"


def test_compare_resolves_a_shipped_example_name(cli, tmp_path):
    code, out, err = cli("compare", "head_on", "--policies", "none", "--out", tmp_path / "o", "--quiet")
    assert code == 0, err
    assert "warning" not in err
    rows = json.loads((tmp_path / "o" / "compare.json").read_text())
    assert rows["complete"] is True


@pytest.mark.parametrize("command", ["compare", "measure", "sweep"])
def test_a_job_of_hours_is_warned_before_it_starts(cli, tmp_path, command):
    path = write_yaml(tmp_path, scenario_dict(world=TINY_DT))
    if command == "sweep":
        path = write_yaml(tmp_path, {"scenarios": [str(path)], "seeds": 5}, "spec.yaml")
    extra = ["--seeds", "3"] if command == "measure" else []   # compare: 4 policies x 1 seed
    code, _, err = cli(command, path, "--out", blocked_out(tmp_path), *extra)
    assert code == 2                                   # the folder, after the warning
    warning = next(line for line in err.splitlines() if "warning" in line)
    assert f"{command} is " in warning and "hours in all" in warning and "world.dt" in warning
    assert "Traceback" not in err


def test_the_estimate_adds_up_the_runs(tmp_path):
    from collision_course.cli.common import LONG_RUN_S, long_job_note, run_cost
    from collision_course.scenario import load_scenario

    sc = load_scenario(write_yaml(tmp_path, scenario_dict(world=dict(TINY_DT, dt=1e-4))))
    one = run_cost(sc)[2]
    assert one < LONG_RUN_S                            # a single run is not worth a word
    runs = int(LONG_RUN_S / one) + 1
    assert long_job_note("compare", [(sc, runs - 2)]) is None
    note = long_job_note("compare", [(sc, runs)])
    assert note is not None and f"{runs:,} runs" in note
    assert long_job_note("sweep", [(sc, runs)], workers=2) is None   # two workers halve it
