"""tools/bench.py works (quick mode). Its timings are never asserted: they belong to a machine."""
from __future__ import annotations

import subprocess
import sys

from conftest import ROOT


def test_bench_quick_prints_the_table():
    out = subprocess.run([sys.executable, str(ROOT / "tools" / "bench.py"), "--quick"],
                         capture_output=True, text=True, timeout=120, check=True).stdout
    rows = [line for line in out.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert [r.split("|")[1].strip() for r in rows] == ["30", "120"]
    for row in rows:
        cells = [c.strip() for c in row.split("|")[1:-1]]
        assert len(cells) == 9
        assert all(float(c) > 0 for c in cells[2:5] + cells[6:8])   # every pipeline measured
    assert "real-time capacity" in out


def test_crowd_world_is_valid_at_constant_density():
    sys.path.insert(0, str(ROOT / "tools"))
    import bench

    small, big = bench.crowd(50), bench.crowd(800)
    area = [(b[2] - b[0]) * (b[3] - b[1]) / len(sc.robots)
            for sc, b in ((small, small.world.bounds), (big, big.world.bounds))]
    assert abs(area[0] - area[1]) / area[1] < 0.25                   # same density, +- grid rounding
    assert all(r.goal is not None for r in big.robots) and big.world.dt == 0.05
