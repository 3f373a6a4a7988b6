"""Sweeps end to end: local processes, a Dask LocalCluster, resume, failures, validation."""
from __future__ import annotations

import argparse
import csv

import pytest
import yaml

from conftest import scenario_dict, write_yaml

VARYING = {"wall_time_s"}      # the only column allowed to differ between two executions


def spec_file(tmp_path, seeds=2, grid=None, plugins=None, scenarios=None):
    """Two small scenarios next to the spec, a grid over avoidance and horizon."""
    fast = {"bounds": [-10, -10, 10, 10], "dt": 0.1, "duration": 4.0}
    write_yaml(tmp_path, scenario_dict(world=fast), "head_on.yaml")
    crossing = scenario_dict(world=fast, name="crossing", robots=[
        {"id": "a", "position": [-3.0, 0.0], "heading": 0, "speed": 1.0, "radius": 0.2, "priority": 1},
        {"id": "b", "position": [0.0, -3.0], "heading": 90, "speed": 1.0, "radius": 0.2}])
    write_yaml(tmp_path, crossing, "crossing.yaml")
    spec = {"scenarios": scenarios or ["head_on.yaml", "crossing.yaml"], "seeds": seeds,
            "grid": grid if grid is not None else {"avoidance.kind": ["none", "priority"],
                                                   "predictor.horizon": [1, 3]}}
    if plugins:
        spec["plugins"] = plugins
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def table(path):
    with open(path, newline="") as fh:
        return [{k: v for k, v in row.items() if k not in VARYING} for row in csv.DictReader(fh)]


def cli_sweep(*argv):
    """The sweep subcommand exactly as main() runs it (parser + guarded)."""
    from collision_course.cli import sweep as cmd
    from collision_course.cli.common import guarded

    parser = argparse.ArgumentParser()
    cmd.add_parser(parser.add_subparsers())
    args = parser.parse_args(["sweep", *map(str, argv)])
    return guarded(args.func, args)


def test_two_local_workers_match_one(tmp_path):
    from collision_course.study.sweep import sweep

    spec = spec_file(tmp_path)
    one = sweep(spec, tmp_path / "one", workers=1)
    assert cli_sweep(spec, "--out", tmp_path / "two", "--workers", 2) == 0
    assert len(one) == 2 * 2 * 2 * 2 and not any(r["error"] for r in one)
    rows = table(tmp_path / "two" / "results.csv")
    assert rows == table(tmp_path / "one" / "results.csv")
    assert [int(r["run"]) for r in rows] == list(range(16))
    assert {r["param.avoidance.kind"] for r in rows} == {"none", "priority"}
    head_on_none = [r for r in rows if r["scenario"] == "head_on.yaml" and r["param.avoidance.kind"] == "none"]
    assert all(int(r["contacts"]) == 1 for r in head_on_none)     # head-on without avoidance collides
    for name in ("summary.csv", "summary.md", "summary.png", "results.jsonl"):
        assert (tmp_path / "two" / name).stat().st_size > 0


def test_dask_local_cluster_matches_local_processes(tmp_path):
    distributed = pytest.importorskip("distributed")
    from collision_course.study.sweep import sweep

    spec = spec_file(tmp_path, seeds=1)
    sweep(spec, tmp_path / "local", workers=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        rows = sweep(spec, tmp_path / "dask", scheduler=client)
    assert len(rows) == 8
    assert table(tmp_path / "dask" / "results.csv") == table(tmp_path / "local" / "results.csv")


def test_failing_run_is_recorded_and_the_sweep_goes_on(tmp_path):
    from collision_course.study.sweep import sweep

    spec = spec_file(tmp_path, seeds=1, plugins=["sweep_plugins"],
                     grid={"predictor.kind": ["cpa", "explode_for_tests"]})
    rows = sweep(spec, tmp_path / "o", workers=2)
    failed = [r for r in rows if r["error"]]
    assert len(rows) == 4 and len(failed) == 2
    assert all(r["param.predictor.kind"] == "explode_for_tests" for r in failed)
    assert all("boom at step 2" in r["error"] and "PluginError" in r["error"] for r in failed)
    assert all(r["steps"] == 40 for r in rows if not r["error"])   # 4 s at 0.1 s: ran to the end
    csv_rows = table(tmp_path / "o" / "results.csv")
    assert [bool(r["error"]) for r in csv_rows] == [bool(r["error"]) for r in rows]


def test_resume_runs_only_what_is_missing(tmp_path):
    from collision_course.study.sweep import sweep

    out = tmp_path / "o"
    sweep(spec_file(tmp_path, seeds=1), out, workers=1)
    first = (out / "results.jsonl").read_text().splitlines()
    assert cli_sweep(spec_file(tmp_path, seeds=1), "--out", out) == 2     # refuses without --resume
    seen = []
    rows = sweep(spec_file(tmp_path, seeds=2), out, workers=1, resume=True,
                 progress=lambda done, total: seen.append((done, total)))
    lines = (out / "results.jsonl").read_text().splitlines()
    assert lines[: len(first)] == first and len(lines) == 16       # only the 8 new runs were added
    assert seen[0] == (8, 16) and seen[-1] == (16, 16)
    assert len(rows) == 16 and [r["run"] for r in rows] == list(range(16))
    fresh = sweep(spec_file(tmp_path, seeds=2), tmp_path / "fresh", workers=1)
    assert table(out / "results.csv") == table(tmp_path / "fresh" / "results.csv")
    assert len(fresh) == 16


@pytest.mark.parametrize("grid, scenarios, field, words", [
    ({"wrld.dt": [0.1]}, None, "grid.wrld.dt", "did you mean 'world'"),
    ({"predictor.horizon": [1, -2]}, None, "predictor.horizon", "greater than 0"),
    ({"avoidance.kind": ["priorty"]}, None, "avoidance.kind", "did you mean 'priority'"),
    ({"robots[5].speed": [1.0]}, None, "grid.robots[5].speed", "no element [5]"),
    ({"predictor.horizon": [1]}, ["head_on.yaml", "missing.yaml"], "scenarios[1]", "missing.yaml"),
])
def test_bad_spec_stops_before_any_run(tmp_path, capsys, grid, scenarios, field, words):
    spec = spec_file(tmp_path, grid=grid, scenarios=scenarios)
    assert cli_sweep(spec, "--out", tmp_path / "o") == 2
    err = capsys.readouterr().err
    assert str(spec) in err and field in err and words in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_spec_keys_are_checked(tmp_path, capsys):
    spec = tmp_path / "spec.yaml"
    spec.write_text("scenarios: [a.yaml]\nseed: 3\n")
    assert cli_sweep(spec, "--out", tmp_path / "o") == 2
    assert "unknown key 'seed' (did you mean 'seeds'?)" in capsys.readouterr().err


def test_sweep_is_a_subcommand(tmp_path, cli):
    code, out, err = cli("sweep", spec_file(tmp_path, seeds=1, grid={}), "--out", tmp_path / "o",
                         "--workers", 1)
    assert code == 0, err
    assert "2 runs, 0 failed" in out and (tmp_path / "o" / "results.csv").exists()
