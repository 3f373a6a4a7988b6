"""Plug-ins are found through entry points, the built-ins and a third party's alike.

A tiny package, "installed" the way pip leaves one (the package beside a `*.dist-info` with
METADATA and entry_points.txt) in a directory on PYTHONPATH, adds a predictor, a policy and a
generator; the CLI, in a fresh process, validates and runs a scenario naming them. Nothing
imports the package by name: only its entry points say it exists.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from collision_course.registry import GENERATORS, POLICIES, PREDICTORS, Plugin, Registry, UnknownName

# The installed console script, as a user runs it (it sits beside this interpreter in the venv)
SCRIPT = Path(sys.executable).parent / "collision-course"
CLI = [str(SCRIPT)] if SCRIPT.exists() else [sys.executable, "-m", "collision_course.cli.main"]

TINY = '''
"""A third-party plug-in package: one predictor, one policy, one generator."""
import numpy as np
from pydantic import Field

from collision_course.policies import Options as PolicyOptions, Policy
from collision_course.predictors import Forecast, Options, Predictor
from collision_course.scenario.generators import Common, Generator, Layout


class NearPairs(Predictor, name="tiny_near"):
    """Warns every robot pair closer than `reach` (centre to centre), due now."""

    class Options(Options):
        reach: float = Field(2.0, gt=0)

    def __init__(self, options, table):
        self.options, self.table = options, table

    def predict(self, obs):
        i, j = obs.pairs_within(self.options.reach)
        return Forecast(self.name, i, j, np.zeros(len(i)))


class StopWhenWarned(Policy, name="tiny_stop"):
    """Robots in a warned pair stop; the flag is SLOW (1)."""

    Options = PolicyOptions

    def adjust(self, obs, preferred, forecast, ctx):
        cmd = preferred.copy()
        flags = np.zeros(len(cmd.speed), np.int8)
        warned = np.unique(np.concatenate([forecast.i, forecast.j]))
        warned = warned[warned < len(cmd.speed)]
        cmd.speed[warned] = 0.0
        flags[warned] = 1
        return cmd, flags


class LineOptions(Common):
    count: int = Field(2, ge=2)
    gap: float = Field(3.0, gt=0)


class Line(Generator, name="tiny_line"):
    """Robots on the x axis, each heading for the start of the next one (the last for the first)."""

    Options = LineOptions
    crowding_field, bounds_field = "gap", "count"

    @staticmethod
    def layout(o, rng, bounds):
        x = (np.arange(o.count) - (o.count - 1) / 2) * o.gap
        pos = np.column_stack((x, np.zeros(o.count)))
        goal = np.roll(pos, -1, axis=0)
        heading = np.degrees(np.arctan2(*(goal - pos)[:, ::-1].T))
        return Layout(pos, heading, np.ones(o.count), goal)
'''

ENTRY_POINTS = """
[collision_course.predictors]
tiny_near = tiny_plugin:NearPairs

[collision_course.policies]
tiny_stop = tiny_plugin:StopWhenWarned

[collision_course.generators]
tiny_line = tiny_plugin:Line
"""

SCENARIO = """
name: tiny
world: {bounds: [-10, -10, 10, 10], dt: 0.1, duration: 3}
generate: {kind: tiny_line, count: 3, gap: 3.0}
predictor: {kind: tiny_near, reach: 3.5}
avoidance: {kind: tiny_stop}
"""


def install(site: Path, dist: str = "tiny_plugin", entry_points: str = ENTRY_POINTS, code: str = TINY) -> None:
    (site / "tiny_plugin").mkdir(parents=True)
    (site / "tiny_plugin" / "__init__.py").write_text(textwrap.dedent(code))
    info = site / f"{dist}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(entry_points)


def cli(site: Path, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(site), SDL_VIDEODRIVER="dummy")
    return subprocess.run(CLI + list(args), cwd=cwd, env=env, capture_output=True, text=True, timeout=120)


@pytest.fixture
def site(tmp_path):
    site = tmp_path / "site"
    install(site)
    (tmp_path / "tiny.yaml").write_text(SCENARIO)
    return site


def test_cli_validates_and_runs_a_third_party_plugins_kinds(site, tmp_path):
    ok = cli(site, "validate", "tiny.yaml", cwd=tmp_path)
    assert ok.returncode == 0, ok.stderr
    run = cli(site, "run", "tiny.yaml", "--out", "out", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["predictor"] == "tiny_near" and metrics["avoidance"] == "tiny_stop"
    assert metrics["robots"] == 3 and metrics["complete"]
    events = [json.loads(line) for line in (tmp_path / "out" / "events.jsonl").read_text().splitlines()]
    # the robots start 3 m apart, within reach 3.5: warned at once, so all stop (slow) and never touch
    assert {e["predictor"] for e in events if e["type"] == "warning"} == {"tiny_near"}
    assert {e["robot"] for e in events if e["type"] == "maneuver" and e["action"] == "slow"} == {"r01", "r02", "r03"}
    assert metrics["contacts"] == 0


def test_without_the_package_its_kinds_are_unknown(tmp_path):
    (tmp_path / "tiny.yaml").write_text(SCENARIO)
    bad = cli(tmp_path / "empty", "validate", "tiny.yaml", cwd=tmp_path)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert "unknown scenario generator 'tiny_line'" in bad.stderr


def test_a_broken_plugin_package_is_one_line_naming_it(tmp_path):
    site = tmp_path / "site"
    install(site, code="raise ImportError('needs libfoo')\n")
    own = SCENARIO.replace("generate: {kind: tiny_line, count: 3, gap: 3.0}",
                           "robots: [{id: a, position: [0, 0], heading: 0, speed: 1, radius: 0.2}]")
    (tmp_path / "tiny.yaml").write_text(own)
    bad = cli(site, "validate", "tiny.yaml", cwd=tmp_path)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert "tiny_plugin:NearPairs" in bad.stderr and "needs libfoo" in bad.stderr
    # runs that do not name its plug-ins are not affected: entry points load one by one
    (tmp_path / "builtin.yaml").write_text(own.replace("tiny_near, reach: 3.5", "cpa").replace("tiny_stop", "priority"))
    ok = cli(site, "validate", "builtin.yaml", cwd=tmp_path)
    assert ok.returncode == 0, ok.stderr


def test_an_entry_point_must_match_the_declared_name(tmp_path):
    site = tmp_path / "site"
    install(site, entry_points="[collision_course.predictors]\nnear = tiny_plugin:NearPairs\n")
    (tmp_path / "tiny.yaml").write_text("name: t\nworld: {bounds: [-5, -5, 5, 5], dt: 0.1, duration: 1}\n"
                                        "robots: [{id: a, position: [0, 0], heading: 0, speed: 1, radius: 0.2}]\npredictor: {kind: near}\n")
    bad = cli(site, "validate", "tiny.yaml", cwd=tmp_path)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert "'near'" in bad.stderr and "'tiny_near'" in bad.stderr


def test_builtins_come_from_this_projects_entry_points():
    """Every built-in is an entry point of this project, and its class names itself the same."""
    from importlib import metadata

    groups = {"collision_course.predictors": (PREDICTORS, {"none", "cpa", "cone", "los", "rollout", "ctrv"}),
              "collision_course.policies": (POLICIES, {"none", "priority", "orca", "priority_orca"}),
              "collision_course.generators": (GENERATORS, {"circle_swap", "crossing", "random", "corridor"})}
    for group, (registry, core) in groups.items():
        ours = [ep for ep in metadata.entry_points(group=group) if ep.value.startswith("collision_course.")]
        assert core <= {ep.name for ep in ours} <= set(registry.names()), group
        builtin = {n for n in registry.names() if registry.get(n).__module__.startswith("collision_course.")}
        assert {ep.name for ep in ours} == builtin, group       # no built-in left undeclared
        for ep in ours:
            cls = registry.get(ep.name)
            assert cls.name == ep.name and f"{cls.__module__}:{cls.__qualname__}" == ep.value


def test_a_class_statement_names_and_registers(monkeypatch):
    reg: Registry = Registry("widget", "collision_course.tests.no_such_group")
    monkeypatch.setattr(reg, "_points", {})             # no entry points for this test family

    class Widget(Plugin, registry=reg):
        pass

    class Round(Widget, name="round"):
        pass

    class Abstract(Widget):                             # no name: an intermediate base, not registered
        pass

    assert reg.get("round") is Round and Round.name == "round" and reg.names() == ["round"]
    with pytest.raises(ValueError, match="registered twice"):
        class Other(Widget, name="round"):
            pass
    with pytest.raises(UnknownName, match="did you mean 'round'"):
        reg.get("rond")
    with pytest.raises(TypeError, match="plug-in family"):
        class Orphan(Plugin, name="orphan"):
            pass
