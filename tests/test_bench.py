"""tools/bench.py works (quick mode). Its timings are never asserted: they belong to a machine."""
from __future__ import annotations

import subprocess
import sys

from conftest import ROOT


def test_bench_quick_prints_both_densities_and_both_windows():
    out = subprocess.run([sys.executable, str(ROOT / "tools" / "bench.py"), "--quick", "--no-targets",
                          "--sizes", "30"], capture_output=True, text=True, timeout=240, check=True).stdout
    head = next(line for line in out.splitlines() if line.startswith("| N |"))
    columns = [c.strip() for c in head.split("|")[1:-1]]
    rows = [line for line in out.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert [tuple(c.strip() for c in r.split("|")[1:4]) for r in rows] == \
        [("30", "sparse", "start"), ("30", "sparse", "steady"), ("30", "dense", "start"), ("30", "dense", "steady")]
    col = {name: k for k, name in enumerate(columns)}
    for row in rows:
        cells = [c.strip() for c in row.split("|")[1:-1]]
        assert len(cells) == len(columns) == 18
        assert all(float(cells[col[c]]) > 0 for c in ("bare pymunk ms", "pyrvo ms", "step ms"))
        float(cells[col["run ms/step"]])                          # the whole run, differenced (may be noise)
        assert float(cells[col["run in-process ms"]]) > 0
        assert int(cells[col["goals"]]) >= 0 and int(cells[col["warnings"]]) >= 0
    # the steady window starts after the start window, the whole run's difference too
    start, steady = (r.split("|")[4].strip() for r in rows[:2])
    assert int(steady.split("-")[0]) > int(start.split("-")[1].split()[0])
    assert "real-time capacity, dense, steady window" in out


def test_windows_are_20_s_after_20_s_of_warm_up():
    sys.path.insert(0, str(ROOT / "tools"))
    import bench

    steady = bench.WINDOWS["steady"]
    assert steady.first * bench.DT >= 20 and steady.span * bench.DT >= 20
    assert steady.run_short * bench.DT >= 20 and (steady.run_long - steady.run_short) * bench.DT >= 20
    assert steady.sized(10_000) == steady                       # the steady window never shrinks
    assert bench.WINDOWS["start"].sized(10_000).run_long < bench.WINDOWS["start"].run_long


def test_worlds_are_valid_at_their_density():
    sys.path.insert(0, str(ROOT / "tools"))
    import bench

    for density, (area_per_robot, speeds) in bench.DENSITIES.items():
        small, big = bench.world(50, density), bench.world(800, density)
        area = [(b[2] - b[0]) * (b[3] - b[1]) / len(sc.robots)
                for sc, b in ((small, small.world.bounds), (big, big.world.bounds))]
        assert abs(area[0] - area[1]) / area[1] < 0.25               # same density, +- grid rounding
        assert abs(area[1] - area_per_robot) / area_per_robot < 0.1
        v = [r.speed for r in big.robots]
        lo, hi = speeds or (bench.SPEED, bench.SPEED)
        assert lo <= min(v) and max(v) <= hi
        assert all(r.goal is not None for r in big.robots) and big.world.dt == 0.05
    assert bench.verdict("x", 2.0, 4.0).endswith("= 0.50 (met)")
    assert "MISSED" in bench.verdict("x", 5.0, 4.0)


def test_floor_line_says_when_the_physics_alone_exceeds_a_target():
    sys.path.insert(0, str(ROOT / "tools"))
    import bench

    assert "out of reach" in bench.floor_line(0.62, 0.5, "x", " pyrvo")
    reachable = bench.floor_line(30.0, 50.0, " ms")
    assert "out of reach" not in reachable and "leaving 20 ms" in reachable


def test_profile_run_breaks_a_step_into_its_parts():
    out = subprocess.run([sys.executable, str(ROOT / "tools" / "profile_run.py"), "--n", "40", "--steps", "3",
                          "--warm", "2"], capture_output=True, text=True, timeout=240, check=True).stdout
    rows = {r.split("|")[1].strip(): float(r.split("|")[2]) for r in out.splitlines()
            if r.startswith("| ") and r.split("|")[2].strip()[:1].isdigit()}
    assert {"physics: World.step (pymunk substeps, contact callbacks)", "prediction: cpa",
            "avoidance: priority adjust", "trajectory.csv (TrajectoryLog.on_step)"} <= set(rows)
    assert rows["physics: World.step (pymunk substeps, contact callbacks)"] > 0   # profiled, found
