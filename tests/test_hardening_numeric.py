"""Numerical edge cases: no warning, no crash, no NaN or inf in any output."""
from __future__ import annotations

import json
import warnings

import pytest

from conftest import finite, scenario_dict, write_yaml


def robot(id, pos, heading=0.0, speed=1.0, radius=0.2, **kw):
    return {"id": id, "position": list(pos), "heading": heading, "speed": speed, "radius": radius, **kw}


def world(bounds=(-10, -10, 10, 10), dt=0.1, duration=3.0, **kw):
    return {"bounds": list(bounds), "dt": dt, "duration": duration, **kw}


EDGE = {
    "coincident centres (ghost)": scenario_dict(world=world(contact="ghost"), robots=[
        robot("a", (-1, 0), 0), robot("b", (1, 0), 180)]),
    "zero speeds": scenario_dict(robots=[robot("a", (-1, 0), speed=0), robot("b", (1, 0), speed=0)]),
    "zero relative velocity": scenario_dict(robots=[robot("a", (-1, 0), 90), robot("b", (1, 0), 90)]),
    "overlapping inside los (ghost)": scenario_dict(world=world(contact="ghost"), predictor={"kind": "los"},
                                                    robots=[robot("a", (-1, 0), 0), robot("b", (1, 0), 180)]),
    "heading +-180 wraps": scenario_dict(robots=[robot("a", (-5, 0.001), -180), robot("b", (5, -0.001), 180.0,
                                                 goal=[-5, 0])], avoidance={"kind": "priority"},
                                         predictor={"kind": "los"}),
    "very large coordinates": scenario_dict(world=world(bounds=(1e6 - 10, 1e6 - 10, 1e6 + 10, 1e6 + 10)),
                                            robots=[robot("a", (1e6 - 3, 1e6), 0), robot("b", (1e6 + 3, 1e6), 180)],
                                            avoidance={"kind": "priority"}),
    "very small radius": scenario_dict(world=world(duration=0.5), robots=[
        robot("a", (-0.01, 0), 0, radius=1e-3), robot("b", (0.01, 0), 180, radius=1e-3)]),
    "goal inside the start circle": scenario_dict(robots=[robot("a", (0, 0), goal=[0.05, 0]),
                                                          robot("b", (3, 0), goal=[-3, 0])]),
    "duration shorter than dt": scenario_dict(world=world(duration=0.01)),
}




@pytest.mark.parametrize("name", list(EDGE))
def test_edge_case_runs_clean(tmp_path, cli, name):
    path = write_yaml(tmp_path, EDGE[name])
    out = tmp_path / "o"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        code, _, err = cli("run", path, "--out", out)
    assert code == 0, err
    for line in (out / "events.jsonl").read_text().splitlines():
        assert finite(json.loads(line)), line
    metrics = json.loads((out / "metrics.json").read_text())
    assert finite(metrics) and metrics["complete"]
    text = (out / "trajectory.csv").read_text().lower()
    assert "nan" not in text and "inf" not in text
    if name == "goal inside the start circle":
        goals = [json.loads(l) for l in (out / "events.jsonl").read_text().splitlines()
                 if '"goal_reached"' in l and '"a"' in l]
        assert goals and goals[0]["t"] == 0.0
    if name == "duration shorter than dt":
        assert metrics["steps"] == 1
    if name.startswith("coincident") or name.startswith("overlapping"):
        assert metrics["contacts"] == 1 and metrics["min_separation"] < 0
