"""Every shipped scenario against its golden record (tests/data/golden.json, tools/golden.py).

Three checks, from the strictest to the most portable:
- the bytes of events.jsonl and trajectory.csv, only where this process is the environment that
  wrote the record (package versions, architecture, C library, numpy's active SIMD features):
  elsewhere they are skipped with the difference as the reason, since another CPU's libm or
  numpy's AVX-512 (SVML) loops give other last bits;
- the portable record, in any environment: discrete events exactly and continuous values
  within one written unit for calm scenarios, outcomes within bounds for the ones that amplify
  a last-bit difference until events move (golden.py says how both were measured);
- the portable record again with numpy's transcendentals one ulp off in patterns that were not
  used to write it: a stand-in for a CPU this machine is not.
A fix that changes results rewrites the record with `python tools/golden.py --write` in the
commit that names it.
"""
from __future__ import annotations

import sys

import pytest

from conftest import ROOT, SCENARIOS

sys.path.insert(0, str(ROOT / "tools"))
import golden  # noqa: E402

STORED = golden.load_store()
NAMES = sorted(p.stem for p in SCENARIOS.glob("*.yaml"))


def test_every_shipped_scenario_has_a_record():
    assert sorted(STORED["scenarios"]) == NAMES, "run tools/golden.py --write"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Each scenario run once in this process, shared by the byte and the portable checks."""
    root = tmp_path_factory.mktemp("golden")
    return {name: golden.run(SCENARIOS / f"{name}.yaml", root / name) for name in NAMES}


@pytest.mark.parametrize("name", NAMES)
def test_bytes_where_the_environment_is_the_recorded_one(runs, name):
    mismatch = golden.environment_mismatch(STORED["environment"])
    if mismatch:
        pytest.skip(f"bytes are recorded for another environment ({mismatch})")
    assert golden.hashes(runs[name]) == STORED["scenarios"][name]["sha256"]


@pytest.mark.parametrize("name", NAMES)
def test_portable_record_holds(runs, name):
    problems = golden.portable_differences(STORED["scenarios"][name]["portable"], golden.summarise(runs[name]))
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("direction,bit", golden.HELD_OUT)
def test_portable_record_holds_on_an_emulated_other_cpu(tmp_path, direction, bit):
    problems = []
    with golden.emulated_other_libm(direction, bit):
        assert golden.environment_mismatch(STORED["environment"])   # bytes would be skipped here
        for name in NAMES:
            summary = golden.summarise(golden.run(SCENARIOS / f"{name}.yaml", tmp_path / name))
            problems += [f"{name}: {p}" for p in golden.portable_differences(STORED["scenarios"][name]["portable"], summary)]
    assert not problems, "\n".join(problems)


def test_the_checks_can_fail(runs):
    """A moved event, a drifted position and an outcome out of bounds are each caught."""
    calm = STORED["scenarios"]["gen_random"]["portable"]
    summary = golden.summarise(runs["gen_random"])
    moved = dict(summary, events=[[e[0] + 1, *e[1:]] if k == 3 else e for k, e in enumerate(summary["events"])])
    assert any(p.startswith("event 3:") for p in golden.portable_differences(calm, moved))
    t = next(iter(summary["checkpoints"]))
    ident = next(iter(summary["checkpoints"][t]))
    drifted = {tt: {i: list(xy) for i, xy in rows.items()} for tt, rows in summary["checkpoints"].items()}
    drifted[t][ident][0] += 3 * golden.CALM_TOLERANCE
    assert golden.portable_differences(calm, dict(summary, checkpoints=drifted))
    drifted[t][ident][0] -= 2.5 * golden.CALM_TOLERANCE        # within one written unit: holds
    assert not golden.portable_differences(calm, dict(summary, checkpoints=drifted))
    chaotic = STORED["scenarios"]["circle_swap_50"]["portable"]
    crowd = golden.summarise(runs["circle_swap_50"])
    assert not golden.portable_differences(chaotic, crowd)
    hi = chaotic["bounds"]["contacts"][1]
    assert golden.portable_differences(chaotic, dict(crowd, metrics=dict(crowd["metrics"], contacts=hi + 1)))


def test_diff_names_the_first_step_body_and_column(tmp_path, capsys):
    """--diff against another run names where they part, not two hashes."""
    other = golden.run(SCENARIOS / "head_on.yaml", tmp_path / "other")
    rows = (other / "trajectory.csv").read_text().splitlines()
    t, ident, x, *rest = rows[40].split(",")
    rows[40] = ",".join([t, ident, repr(float(x) + 0.25), *rest])
    (other / "trajectory.csv").write_text("\n".join(rows) + "\n")
    assert golden.main(["head_on", "--diff", "--against", str(other)]) == 1
    out = capsys.readouterr().out
    assert f"first difference at t={t}, body {ident}, column x" in out
    assert "delta -0.25" in out
