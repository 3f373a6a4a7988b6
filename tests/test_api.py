"""The Python API example of docs/api.md, run as written, and what it promises."""
from __future__ import annotations

import re

import numpy as np

from conftest import ROOT


def api_example() -> str:
    text = (ROOT / "docs" / "api.md").read_text()
    return re.search(r"```python\n(.*?)```", text, re.S).group(1)


def test_docs_example_runs(monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    scope: dict = {}
    exec(compile(api_example(), "docs/api.md", "exec"), scope)
    sim, summary = scope["sim"], scope["summary"]
    assert sim.finished and summary["complete"]
    assert summary["contacts"] == 0 and summary["warnings"] >= 1      # priority avoidance: a miss
    assert {e["type"] for e in sim.events} >= {"warning", "maneuver"}
    assert "r1" in capsys.readouterr().out


def test_state_arrays_and_records():
    from collision_course import Simulation, load_scenario

    sim = Simulation(load_scenario(ROOT / "scenarios" / "thesis_two_robots.yaml"))
    s0 = sim.state()
    assert s0["pos"].shape == (2, 2) and s0["vel"].dtype == np.float64
    np.testing.assert_allclose(s0["pos"], [[0.0, 3.0], [3.0, 0.0]])
    rec = sim.step()
    np.testing.assert_array_equal(rec.pos, s0["pos"])
    s1 = sim.state()
    assert s1["t"] == sim.dt and not np.array_equal(s1["pos"], s0["pos"])   # they moved
    s1["pos"][:] = 99.0                                                     # a copy: harmless
    assert not np.array_equal(sim.state()["pos"], s1["pos"])


def test_exports():
    import collision_course as cc

    for name in cc.__all__:
        assert callable(getattr(cc, name)), name
