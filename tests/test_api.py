"""The Python API example of docs/api.md, run as written, and what it promises."""
from __future__ import annotations

import re

import numpy as np
import pytest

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


def public_table() -> list[str]:
    """The names in docs/api.md's first table (the package's exports)."""
    text = (ROOT / "docs" / "api.md").read_text()
    table = text.split("| name | what |", 1)[1].split("\n\n", 1)[0]
    return [re.match(r"\| `(\w+)", row).group(1) for row in table.splitlines()[2:] if row.startswith("| `")]


def test_docs_list_exactly_the_exports():
    import collision_course as cc

    assert sorted(public_table()) == sorted([*cc.__all__, "CollisionCourseEnv"])


def test_docs_plugin_interface_names_exist():
    import importlib

    text = (ROOT / "docs" / "api.md").read_text()
    table = text.split("| module | public names |", 1)[1].split("\n\n", 1)[0]
    for row in table.splitlines()[2:]:
        module, names = re.match(r"\| `([\w.]+)` \| (.*) \|", row).groups()
        mod = importlib.import_module(module)
        for name in re.findall(r"`(\w+)`", names):
            assert hasattr(mod, name), f"{module}.{name}"


def test_plugins_are_composed_not_patched():
    """A built instance, a spec and a factory are all accepted; the record carries the goals."""
    from collision_course import Simulation, load_scenario
    from collision_course.policies import PolicyWrapper
    from collision_course.registry import POLICIES, PREDICTORS
    from collision_course.scenario import PluginSpec
    from collision_course.sim.simulation import build_plugin

    sc = load_scenario(ROOT / "scenarios" / "head_on.yaml")
    base = Simulation(sc).run().events
    calls = []

    class Counting(PolicyWrapper):
        def adjust(self, obs, preferred, forecast, ctx):
            calls.append(obs.step)
            return self.policy.adjust(obs, preferred, forecast, ctx)

    sim = Simulation(sc, predictor=PluginSpec(kind=sc.predictor.kind, **sc.predictor.options),
                     policy=lambda ctx: Counting(build_plugin(POLICIES, sc.avoidance, ctx)))
    rec = sim.step()
    assert rec.goal.shape == (sim.nr, 2) and (rec.goal_tolerance > 0).all()
    assert rec.has_goal.tolist() == [r.goal is not None for r in sc.robots]
    sim.run()
    assert sim.events == base and calls == list(range(sim.n_steps))     # wrapping changes nothing
    assert sim.avoidance_spec.kind == sc.avoidance.kind                 # reported as the wrapped one
    cpa = PREDICTORS.get("cpa")
    built = cpa(cpa.Options(), sim.table)
    sim = Simulation(sc, predictor=built)
    assert sim.predictor is built
    for name in ("predictor", "policy", "listeners"):       # no patching from outside
        with pytest.raises(AttributeError):
            setattr(sim, name, None)
