"""`collision-course measure` end to end on a small generated scenario, and run's own score."""
import json
from pathlib import Path

import pytest

from collision_course.cli.main import main
from collision_course.scenario import load_scenario, read_yaml, scenario_from_data
from collision_course.scenario.schema import PluginSpec
from collision_course.sim.simulation import Simulation
from collision_course.study.measure import measure, parse_predictors
from collision_course.study.runner import run_to_folder

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = """
name: small_crossing
seed: 4
world: {bounds: [-7, -7, 7, 7], dt: 0.1, duration: 9}
generate: {kind: crossing, streams: 4, per_stream: 2, spacing: 1.0, distance: 2.5, jitter: 0.3,
           lane_offset: 0.3, speed_jitter: 0.2}
avoidance: {kind: priority}
"""


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("sc") / "small.yaml"
    path.write_text(SCENARIO)
    return path


@pytest.fixture(scope="module")
def measured(scenario_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("measure") / "out"
    code = main(["measure", str(scenario_file), "--out", str(out), "--horizons", "1,2.5",
                 "--predictors", "los,cpa,cone,rollout,cpa:estimated", "--seeds", "2"])
    assert code == 0
    return out, json.loads((out / "measure.json").read_text())


def passive_contacts(path, seed):
    data, node, src = read_yaml(path)
    sc = scenario_from_data(dict(data, seed=seed), src)          # regenerates the robots
    sim = Simulation(sc, predictor=PluginSpec(kind="none"), avoidance=PluginSpec(kind="none")).run()
    return sum(1 for e in sim.events if e["type"] == "contact" and e["b"] != "wall")


def test_measure_writes_its_outputs(measured):
    out, report = measured
    for name in ("measure.json", "measure.md", "precision_recall.png", "lead_time.png", "timeline.png"):
        assert (out / name).stat().st_size > 0
    for png in out.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    md = (out / "measure.md").read_text()
    assert "| predictor | horizon s | caught |" in md and "| cpa:estimated | 2.5 |" in md


def test_every_predictor_is_scored_on_the_same_passive_contacts(measured, scenario_file):
    _, report = measured
    assert report["seeds"] == [4, 5]
    # generated anew per seed, yet every watcher saw exactly the passive run's contacts
    assert report["contacts_per_seed"] == [passive_contacts(scenario_file, s) for s in (4, 5)]
    assert sum(report["contacts_per_seed"]) > 0
    assert len(report["results"]) == 5 * 2
    for r in report["results"]:
        assert r["caught"] + r["missed"] == r["contacts"] == sum(report["contacts_per_seed"])
        assert len(r["lead_times"]) == r["caught"]
        assert all(lt >= report["min_lead"] - 1e-9 for lt in r["lead_times"])
        assert r["cost_ms_per_step"] > 0
        assert {"precision", "recall", "f1"} <= set(r["intervals"])


def test_rollout_is_the_physics_reference(measured):
    _, report = measured
    roll = {r["horizon"]: r for r in report["results"] if r["predictor"] == "rollout"}
    assert all(r["recall"] == 1.0 for r in roll.values())


def test_watchers_do_not_share_state(scenario_file):
    """A predictor scored beside others gives what it gives alone: no shared memory or cache."""
    together, _ = measure(scenario_file, parse_predictors("los,cpa:estimated,cone"), [1.5])
    alone, _ = measure(scenario_file, parse_predictors("cpa:estimated"), [1.5])
    strip = lambda r: {k: v for k, v in r.items() if "cost" not in k and k not in ("per_seed", "intervals")}
    assert strip(together["results"][1]) == strip(alone["results"][0])
    los_alone, _ = measure(scenario_file, parse_predictors("los"), [1.5])
    assert strip(together["results"][0]) == strip(los_alone["results"][0])


def test_measure_bad_arguments_exit_2(scenario_file, tmp_path, capsys):
    assert main(["measure", str(scenario_file), "--out", str(tmp_path / "a"), "--predictors", "cap"]) == 2
    assert "did you mean 'cpa'" in capsys.readouterr().err
    assert main(["measure", str(scenario_file), "--out", str(tmp_path / "b"), "--horizons", "0,1"]) == 2
    assert main(["measure", str(scenario_file), "--out", str(tmp_path / "c"), "--predictors", "cpa:guess"]) == 2


def test_rollout_refusal_is_a_user_error(scenario_file, tmp_path, capsys):
    text = scenario_file.read_text().replace("avoidance: {kind: priority}",
                                             "predictor: {kind: rollout, max_robots: 3}")
    path = tmp_path / "tight.yaml"
    path.write_text(text)
    assert main(["measure", str(path), "--out", str(tmp_path / "o"), "--predictors", "rollout"]) == 2
    assert "max_robots = 3" in capsys.readouterr().err


def test_run_metrics_score_the_runs_own_predictor(tmp_path):
    sc = load_scenario(ROOT / "scenarios" / "thesis_two_robots.yaml")
    passive = run_to_folder(sc.model_copy(update={"avoidance": PluginSpec(kind="none")}), tmp_path / "p")
    pred = passive["prediction"]
    assert pred["contacts"] == passive["robot_robot_contacts"] == 1
    assert pred["caught"] == 1 and pred["missed"] == 0 and pred["precision"] == 1.0
    assert 0.1 <= pred["lead_time"]["median"] <= pred["horizon"]
    avoided = run_to_folder(sc, tmp_path / "a")["prediction"]
    assert "precision" not in avoided and "cannot be told from a false alarm" in avoided["caveat"]
    on_disk = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert on_disk["prediction"]["caveat"] == avoided["caveat"]
