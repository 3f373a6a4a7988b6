"""No NaN or inf in any output, over a randomised sweep of edge scenarios and every predictor
and policy; and byte-identical per-run outputs across sweep worker counts."""
from __future__ import annotations

import json
import math
import warnings

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from collision_course.study.runner import run_to_folder
from conftest import make, scenario_dict, write_yaml
from test_hardening_input import finite

PREDICTORS = ["los", "cpa", "cone", "rollout"]
POLICIES = ["none", "priority", "orca", "priority_orca"]


def robot(id, pos, heading=0.0, speed=1.0, radius=0.2, **kw):
    return {"id": id, "position": list(pos), "heading": heading, "speed": speed, "radius": radius, **kw}


@st.composite
def edge_scenarios(draw):
    big = draw(st.sampled_from([0.0, 0.0, 1e6, 1e9 - 50]))          # near the 1e9 coordinate limit
    ghost = draw(st.booleans())
    r = draw(st.sampled_from([1e-3, 0.2, 0.5]))
    dt = draw(st.sampled_from([0.05, 0.1]))
    duration = draw(st.sampled_from([dt / 3, 0.5, 2.0]))            # shorter than dt, or a few steps
    speed = draw(st.sampled_from([0.0, 1.0, 3.0]))
    gap = draw(st.sampled_from([0.0, 2.5 * r, 1.0, 3.0])) if ghost else draw(st.sampled_from([2.5 * r, 1.0, 3.0]))
    heading = draw(st.sampled_from([180.0, -180.0, 0.0, 179.999, 90.0]))
    robots = [robot("a", (big - gap / 2, big), 0.0, speed, r, priority=1),
              robot("b", (big + gap / 2, big), heading, speed if draw(st.booleans()) else 0.0, r)]
    if draw(st.booleans()):                                         # a goal inside its start circle
        robots[0]["goal"] = [big - gap / 2 + r / 3, big]
    elif draw(st.booleans()):
        robots[0]["goal"] = [big + 4, big + 1]
    if draw(st.booleans()):
        robots.append(robot("c", (big, big + 2.0), -90.0, speed, r, goal=[big, big - 3]))
    doc = scenario_dict(world={"bounds": [big - 6, big - 6, big + 6, big + 6], "dt": dt, "duration": duration,
                               "contact": "ghost" if ghost else "physical"}, robots=robots,
                        predictor={"kind": draw(st.sampled_from(PREDICTORS)), "horizon": 2.0},
                        avoidance={"kind": draw(st.sampled_from(POLICIES))})
    if draw(st.booleans()):
        doc["obstacles"] = [{"id": "o", "position": [big + 1.5, big - 3], "heading": 90.0,
                             "speed": draw(st.sampled_from([0.0, 1.0])), "radius": 0.3,
                             "turn_rate": draw(st.sampled_from([0.0, 90.0, -720.0]))}]
    if draw(st.booleans()):
        doc["walls"] = [{"kind": "segment", "points": [[big - 4, big + 4], [big + 4, big + 4]], "thickness": 0.1}]
    return doc


def check_outputs(out) -> None:
    for line in (out / "events.jsonl").read_text().splitlines():
        assert finite(json.loads(line)), line
    metrics = json.loads((out / "metrics.json").read_text())
    assert finite(metrics) and metrics["complete"], metrics
    text = (out / "trajectory.csv").read_text()
    assert "nan" not in text.lower() and "inf" not in text.lower()
    for row in text.splitlines()[1:]:
        assert all(math.isfinite(float(x)) for k, x in enumerate(row.split(",")) if k != 1), row


@settings(max_examples=70, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(doc=edge_scenarios())
def test_edge_scenarios_give_finite_outputs(tmp_path, doc):
    try:
        sc = make(doc)
    except Exception as exc:      # only a clear refusal (touching at start, outside bounds) is fine
        from collision_course.errors import ScenarioError
        assert isinstance(exc, ScenarioError), exc
        event("refused")
        return
    event(f"ran {sc.predictor.kind}")
    out = tmp_path / "o"
    with warnings.catch_warnings():
        warnings.simplefilter("error")             # numpy RuntimeWarnings (0/0, asin domain) fail
        run_to_folder(sc, out, force=True)
    check_outputs(out)


@pytest.mark.parametrize("predictor", PREDICTORS)
@pytest.mark.parametrize("policy", POLICIES)
def test_every_predictor_and_policy_on_coincident_ghosts(tmp_path, predictor, policy):
    """Coincident centres (ghost), a zero speed, a goal inside its start circle, a turning
    obstacle and a wall, all at once."""
    doc = scenario_dict(world={"bounds": [-5, -5, 5, 5], "dt": 0.1, "duration": 1.0, "contact": "ghost"},
                        robots=[robot("a", (-0.5, 0), 0, 1.0), robot("b", (0.5, 0), -180, 1.0),  # meet at t=0.5
                                robot("c", (2, 0), 180, 1.0, goal=[-3, 0]), robot("d", (-3, 3), 90, 0.0),
                                robot("e", (3, 3), 0, 1.0, goal=[3.05, 3])],
                        obstacles=[{"id": "o", "position": [0, 2], "heading": -90, "speed": 1.0, "radius": 0.3,
                                    "turn_rate": 45}],
                        walls=[{"kind": "segment", "points": [[-4, -1], [4, -1]]}],
                        predictor={"kind": predictor, "horizon": 2.0}, avoidance={"kind": policy})
    out = tmp_path / "o"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        run_to_folder(make(doc), out)
    check_outputs(out)
    metrics = json.loads((out / "metrics.json").read_text())
    if policy == "none":        # a passed right through b: centres coincided at t = 0.5
        assert metrics["robot_robot_contacts"] >= 1 and metrics["min_separation"] < -0.39


def test_sweep_outputs_identical_across_worker_counts(tmp_path):
    from collision_course.study.sweep import sweep

    write_yaml(tmp_path, scenario_dict(world={"bounds": [-10, -10, 10, 10], "dt": 0.1, "duration": 3.0},
                                       sensing={"position_noise": 0.05}), "s.yaml")
    spec = write_yaml(tmp_path, {"scenarios": ["s.yaml"], "seeds": [0, 1],
                                 "grid": {"avoidance.kind": ["none", "priority"]}}, "spec.yaml")
    one = sweep(spec, tmp_path / "w1", workers=1, keep_outputs=True)
    two = sweep(spec, tmp_path / "w2", workers=2, keep_outputs=True)
    strip = lambda rows: [{k: v for k, v in r.items() if "wall_time" not in k} for r in rows]  # noqa: E731
    assert strip(one) == strip(two)
    runs = sorted(p.name for p in (tmp_path / "w1" / "runs").iterdir())
    assert len(runs) == 4 and runs == sorted(p.name for p in (tmp_path / "w2" / "runs").iterdir())
    for name in runs:
        for f in ("events.jsonl", "trajectory.csv", "scenario.yaml"):
            a = (tmp_path / "w1" / "runs" / name / f).read_bytes()
            assert a == (tmp_path / "w2" / "runs" / name / f).read_bytes(), (name, f)
