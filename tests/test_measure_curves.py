"""`measure` under noise: operating curves, first-warning lead, entry options, determinism."""
import json

import pytest

from collision_course.cli.main import main
from collision_course.errors import UserError
from collision_course.study.measure import measure, parse_predictors
from collision_course.study.measure_report import markdown, plot_operating_curves

SCENARIO = """
name: small_noisy
seed: 2
world: {bounds: [-7, -7, 7, 7], dt: 0.1, duration: 8}
generate: {kind: crossing, streams: 4, per_stream: 2, spacing: 1.0, distance: 2.5, jitter: 0.3,
           lane_offset: 0.3, speed_jitter: 0.2}
sensing: {range: 5.0, position_noise: 0.05, velocity_noise: 0.2}
predictor: {kind: collision_probability, horizon: 2.0, p_on: 0.5, p_off: 0.2}
avoidance: {kind: priority}
"""


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("sc") / "noisy.yaml"
    path.write_text(SCENARIO)
    return path


@pytest.fixture(scope="module")
def measured(scenario_file, tmp_path_factory):
    """In-process, and only the operating-curve plot (test_measure.py covers the CLI's others)."""
    out = tmp_path_factory.mktemp("measure")
    report, _ = measure(scenario_file, parse_predictors("cpa,cpa:tracked:hold=0.3:confirm=2,collision_probability"),
                        [1.0, 2.0])
    report = json.loads(json.dumps(report))              # as measure.json holds it
    assert plot_operating_curves(report, out / "operating_curve.png")
    (out / "measure.md").write_text(markdown(report, [str(out / "operating_curve.png")]))
    return out, report


def test_curves_sweep_the_threshold_and_mark_the_scenarios_choice(measured):
    out, report = measured
    sweeps = [c for c in report["curves"] if c["parameter"] == "p_on"]
    assert [c["horizon"] for c in sweeps] == [1.0, 2.0]
    for c in sweeps:
        pts = c["points"]
        assert [p["threshold"] for p in pts] == sorted(p["threshold"] for p in pts)
        assert [p["threshold"] for p in pts if p["operating"]] == [0.5]     # the scenario's p_on
        # a higher threshold never warns more often
        rates = [p["warnings_per_robot_minute"] for p in pts]
        assert rates[0] >= rates[-1]
        recalls = [p["recall"] for p in pts]
        assert recalls[0] >= recalls[-1]
    # the operating point of the sweep is the predictor's own result at that horizon
    own = next(r for r in report["results"] if r["predictor"] == "collision_probability" and r["horizon"] == 2.0)
    op = next(p for p in sweeps[1]["points"] if p["operating"])
    assert (op["caught"], op["false_alarms"], op["missed"]) == (own["caught"], own["false_alarms"], own["missed"])
    horizon_curves = {c["predictor"]: c for c in report["curves"] if c["parameter"] == "horizon"}
    assert set(horizon_curves) == {"cpa", "cpa:tracked:hold=0.3:confirm=2", "collision_probability"}
    assert [p["operating"] for p in horizon_curves["collision_probability"]["points"]] == [False, True]
    assert (out / "operating_curve.png").read_bytes()[:4] == b"\x89PNG"
    assert "![operating_curve](operating_curve.png)" in (out / "measure.md").read_text()


def test_first_warning_lead_is_never_shorter_and_tables_say_which(measured):
    out, report = measured
    for r in report["results"]:
        if r["caught"]:
            assert r["lead_first_median"] >= r["lead_median"] - 1e-9
    md = (out / "measure.md").read_text()
    assert "first-warning lead median s" in md and "warnings /robot-min" in md
    assert "latest" in md                                   # says which lead the tables use


def test_hysteresis_options_cut_the_alert_rate_under_noise(measured):
    _, report = measured
    by = {(r["predictor"], r["horizon"]): r for r in report["results"]}
    assert (by[("cpa:tracked:hold=0.3:confirm=2", 2.0)]["warnings_per_robot_minute"]
            < by[("cpa", 2.0)]["warnings_per_robot_minute"])


def test_deterministic_per_seed(scenario_file):
    entries = parse_predictors("collision_probability,cpa:tracked")
    a, _ = measure(scenario_file, entries, [2.0])
    b, _ = measure(scenario_file, entries, [2.0])
    def strip(rep):          # everything but the timings
        return json.loads(json.dumps(rep["results"]).replace("cost_ms_per_step", "cost"),
                          object_hook=lambda d: {k: v for k, v in d.items() if k != "cost"})
    assert strip(a) == strip(b) and a["curves"] == b["curves"]


@pytest.mark.parametrize("text, message", [
    ("cpa:tracked:hold", "expected cpa[:measured|:estimated|:tracked]"),
    ("cpa:fast", "got 'fast'"),
    ("colision_probability", "did you mean 'collision_probability'"),
])
def test_bad_entries_are_one_clear_line(text, message):
    with pytest.raises(UserError, match=message.replace("[", r"\[").replace("|", r"\|")):
        parse_predictors(text)


def test_bad_entry_option_is_a_user_error(scenario_file, tmp_path, capsys):
    code = main(["measure", str(scenario_file), "--out", str(tmp_path / "o"), "--horizons", "2",
                 "--predictors", "collision_probability:p_on=0.1:p_off=0.5", "--no-plots"])
    err = capsys.readouterr().err
    assert code == 2 and "p_off" in err and "Traceback" not in err
