"""run --trajectory-format parquet: the CSV's columns and values (to float32), read back by
pyarrow, `plot`, `view OUTDIR` and `read_trajectory`; readable after SIGTERM; without pyarrow,
exit 2 with the pip command."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import ROOT, scenario_dict, write_yaml

pq = pytest.importorskip("pyarrow.parquet")


def _runs(tmp_path, cli, scenario="circle_swap_12", *extra):
    """The same scenario written as CSV and as parquet."""
    outs = {}
    for fmt in ("csv", "parquet"):
        out = tmp_path / fmt
        code, _, err = cli("run", scenario, "--out", out, "--trajectory-format", fmt, *extra)
        assert code == 0, err
        outs[fmt] = out
    return outs


def _csv_columns(path):
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=(0, 2, 3, 4, 5))
    ids = np.loadtxt(path, delimiter=",", skiprows=1, usecols=1, dtype=str)
    return data, ids


def test_parquet_holds_the_csv_columns_and_values_to_float32(tmp_path, cli):
    outs = _runs(tmp_path, cli)
    table = pq.read_table(outs["parquet"] / "trajectory.parquet")
    assert table.column_names == ["t", "id", "x", "y", "heading", "speed"]
    assert [str(table.schema.field(c).type) for c in ("x", "y", "heading", "speed")] == ["float"] * 4
    assert pq.ParquetFile(outs["parquet"] / "trajectory.parquet").metadata.row_group(0).column(2).compression == "ZSTD"
    data, ids = _csv_columns(outs["csv"] / "trajectory.csv")
    assert table.num_rows == len(data)
    assert table.column("id").to_pylist() == ids.tolist()
    np.testing.assert_array_equal(table.column("t").to_numpy(), data[:, 0])       # %.6f times, exactly
    for k, name in enumerate(("x", "y", "heading", "speed"), start=1):
        got = table.column(name).to_numpy().astype(float)
        # the CSV rounds to 6 decimals, the parquet keeps float32: they agree to the coarser of the two
        np.testing.assert_allclose(got, data[:, k], rtol=2 ** -23, atol=5.1e-7, err_msg=name)
    # events.jsonl does not depend on the trajectory's format
    assert (outs["csv"] / "events.jsonl").read_bytes() == (outs["parquet"] / "events.jsonl").read_bytes()


def test_pandas_reads_the_parquet_as_the_csv_to_float32(tmp_path, cli):
    """What a user of the data does: pandas.read_parquet beside pandas.read_csv of the same run."""
    pd = pytest.importorskip("pandas")
    outs = _runs(tmp_path, cli)
    frame = pd.read_parquet(outs["parquet"] / "trajectory.parquet")
    text = pd.read_csv(outs["csv"] / "trajectory.csv", dtype={"id": str})
    assert list(frame.columns) == list(text.columns) == ["t", "id", "x", "y", "heading", "speed"]
    assert len(frame) == len(text) and (frame["id"].astype(str).to_numpy() == text["id"].to_numpy()).all()
    np.testing.assert_array_equal(frame["t"].to_numpy(float), text["t"].to_numpy(float))
    for name in ("x", "y", "heading", "speed"):
        np.testing.assert_allclose(frame[name].to_numpy(float), text[name].to_numpy(float),
                                   rtol=2 ** -23, atol=5.1e-7, err_msg=name)


def test_read_trajectory_gives_either_file_the_same_arrays(tmp_path, cli):
    from collision_course import read_trajectory

    outs = _runs(tmp_path, cli)
    a, b = read_trajectory(outs["csv"]), read_trajectory(outs["parquet"] / "trajectory.parquet")
    assert a.ids == b.ids and a.x.shape == b.x.shape == (len(a.t), 12)
    np.testing.assert_array_equal(a.t, b.t)
    for name in ("x", "y", "heading", "speed"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=2 ** -23, atol=5.1e-7)


def test_plot_and_replay_read_a_parquet_run(tmp_path, cli):
    from collision_course.render.plots import load_run
    from collision_course.render.replay import Recording

    outs = _runs(tmp_path, cli, "head_on")
    code, out, err = cli("plot", outs["parquet"])
    assert code == 0, err
    assert "trajectories.png" in out
    rec_csv, rec_pq = Recording(outs["csv"]), Recording(outs["parquet"])
    assert len(rec_csv) == len(rec_pq)
    np.testing.assert_allclose(rec_pq.frame(30).pos, rec_csv.frame(30).pos, atol=1e-5)
    np.testing.assert_allclose(load_run(outs["parquet"]).speed, load_run(outs["csv"]).speed, atol=1e-5)
    code, _, err = cli("view", outs["parquet"], "--screenshot", tmp_path / "shot.png")
    assert code == 0, err


def test_a_rerun_in_the_other_format_removes_the_stale_file(tmp_path, cli):
    out = tmp_path / "o"
    assert cli("run", "head_on", "--out", out)[0] == 0
    assert cli("run", "head_on", "--out", out, "--trajectory-format", "parquet")[0] == 0
    assert (out / "trajectory.parquet").is_file() and not (out / "trajectory.csv").exists()


def test_row_groups_are_flushed_every_few_simulated_seconds(tmp_path):
    from collision_course import run_to_folder
    from collision_course.study.trajectory import FLUSH_SECONDS
    from conftest import make

    sc = make(scenario_dict(world={"bounds": [-10, -10, 10, 10], "dt": 0.1, "duration": 12.0}))
    run_to_folder(sc, tmp_path / "o", trajectory_format="parquet")
    meta = pq.ParquetFile(tmp_path / "o" / "trajectory.parquet").metadata
    # 121 recorded times (0 .. 12 s) in groups of FLUSH_SECONDS, the last holding the rest
    assert meta.num_row_groups == int(12.0 // FLUSH_SECONDS) + 1
    assert meta.num_rows == 2 * 121
    assert meta.row_group(0).num_rows == 2 * int(FLUSH_SECONDS / 0.1 + 1)


def test_sigterm_leaves_a_readable_parquet_with_the_rows_so_far(tmp_path):
    doc = scenario_dict(world={"bounds": [-10, -10, 10, 10], "dt": 0.01, "duration": 10000})
    path = write_yaml(tmp_path, doc)
    out = tmp_path / "o"
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    proc = subprocess.Popen([sys.executable, "-m", "collision_course.cli.main", "run", str(path), "--out", str(out),
                             "--trajectory-format", "parquet"], env=env, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    traj = out / "trajectory.parquet"
    while time.time() < deadline and not traj.exists():    # the first row group is on disk
        time.sleep(0.05)
    time.sleep(0.2)                                         # and some rows buffered after it
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    metrics = json.loads((out / "metrics.json").read_text())
    table = pq.read_table(traj)                             # the footer was written
    t = table.column("t").to_numpy()
    assert table.num_rows % 2 == 0 and np.all(np.diff(t[::2]) > 0)
    # the rows up to the interrupt: the signal may land between the step's trajectory row and
    # the metrics' update of the same step, so the two agree to within that one step (dt 0.01)
    assert abs(t[-1] - metrics["t_reached"]) <= 0.01 + 1e-6
    assert metrics["t_reached"] > 5.0


def test_without_pyarrow_the_option_exits_2_with_the_pip_command(tmp_path, monkeypatch, cli):
    monkeypatch.setitem(sys.modules, "pyarrow", None)       # import pyarrow raises ImportError
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    code, _, err = cli("run", "head_on", "--out", tmp_path / "o", "--trajectory-format", "parquet")
    assert code == 2
    assert "pip install 'collision-course[parquet]'" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()                    # refused before any work


def test_unreadable_and_partial_files(tmp_path, cli):
    from collision_course import read_trajectory
    from collision_course.errors import UserError

    outs = _runs(tmp_path, cli, "head_on")
    full = read_trajectory(outs["csv"])
    lines = (outs["csv"] / "trajectory.csv").read_text().splitlines(keepends=True)
    (outs["csv"] / "trajectory.csv").write_text("".join(lines[:-1]))      # cut inside the last block
    assert len(read_trajectory(outs["csv"]).t) == len(full.t) - 1
    broken = outs["parquet"] / "trajectory.parquet"
    broken.write_bytes(broken.read_bytes()[:-100])                         # no footer: a hard kill
    with pytest.raises(UserError, match="trajectory.parquet: unreadable"):
        read_trajectory(broken)
    code, _, err = cli("plot", outs["parquet"])
    assert code == 2 and "unreadable" in err and "Traceback" not in err
