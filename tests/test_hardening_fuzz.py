"""Every command that reads a scenario or a sweep spec, on random and mutated documents: it
runs (and says its outputs are complete), or it exits 2 with one line naming the file and
the field, before writing anything. Never a traceback, a hang or partial output as complete.

Bounded: few examples, tiny worlds, and a valid document whose run would be long (a mutated
duration of 1e6 s, say) is only loaded, never run.
"""
from __future__ import annotations

import json

import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from collision_course.errors import ScenarioError
from conftest import scenario_dict, write_yaml
from test_hardening_input import JUNK, finite, mutated

FIXTURE = [HealthCheck.function_scoped_fixture, HealthCheck.too_slow]
BUDGET = 3000           # control steps x substeps x bodies that a fuzzed run may cost


def run_cost(doc) -> int | None:
    """What running `doc` would cost, or None when it does not load."""
    from collision_course.scenario import scenario_from_data
    from collision_course.sim.simulation import n_steps
    from collision_course.sim.world import substeps_for

    try:
        sc = scenario_from_data(doc, "<fuzz>")
    except ScenarioError:
        return None
    return n_steps(sc.world.duration, sc.world.dt) * substeps_for(sc) * (len(sc.robots) + len(sc.obstacles))


def one_clear_line(err: str, path) -> None:
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert str(path) in err and err.startswith("collision-course: error: "), err


@settings(max_examples=30, deadline=None, suppress_health_check=FIXTURE)
@given(doc=mutated())
def test_scenario_commands_on_mutated_documents(tmp_path, cli, doc):
    path = write_yaml(tmp_path, doc)
    code, _, err = cli("validate", path)
    outs = {c: tmp_path / f"out_{c}" for c in ("measure", "compare")}
    for c in outs.values():
        if c.exists():
            import shutil
            shutil.rmtree(c)
    if code == 2:
        for argv in (["measure", path, "--out", outs["measure"], "--predictors", "cpa", "--no-plots"],
                     ["compare", path, "--out", outs["compare"], "--policies", "none", "--quiet"],
                     ["view", path], ["view", path, "--paused"]):
            code, _, err2 = cli(*argv)
            assert code == 2, (argv, err2)
            one_clear_line(err2, path)
        assert not any(o.exists() for o in outs.values())     # nothing written before the check
        return
    assert code == 0, err
    cost = run_cost(doc)
    if cost is None or cost > BUDGET:
        return
    code, _, err = cli("measure", path, "--out", outs["measure"], "--predictors", "cpa,los",
                       "--horizons", "1", "--no-plots")
    assert code == 0, err
    report = json.loads((outs["measure"] / "measure.json").read_text())
    assert report["complete"] is True and finite(report)
    code, _, err = cli("compare", path, "--out", outs["compare"], "--policies", "none,priority", "--quiet")
    assert code == 0, err
    report = json.loads((outs["compare"] / "compare.json").read_text())
    assert report["complete"] is True and len(report["runs"]) == 2


def test_view_refuses_bad_overrides_before_a_window(tmp_path, cli):
    """--predictor / --avoidance / --seed are applied to the document, as for run (they were
    silently ignored), so a bad one is exit 2 and no window opens."""
    path = write_yaml(tmp_path, scenario_dict())
    for argv, words in ((["--predictor", "lso"], "did you mean 'los'"),
                        (["--avoidance", "priorty"], "did you mean 'priority'"),
                        (["--seed", "-1"], "seed")):
        code, _, err = cli("view", path, *argv)
        assert code == 2 and words in err, err
        if argv[0] == "--seed":          # lands in the document: the file's field is named
            one_clear_line(err, path)
        else:                            # a mistyped kind is the flag's fault (issue 15, item 9)
            one_clear_line(err, argv[0])


# --- sweep specs ----------------------------------------------------------------------------
BAD_FILES = {"empty.yaml": "", "tag.yaml": "!!python/object/apply:os.system [echo pwned]\n",
             "bin.yaml": b"\x00\xff\xfe\x01", "list.yaml": "- 1\n- 2\n", "bad.yaml": "name: x\nrobots: 3\n",
             "broken.yaml": "name: [unclosed\n"}
NAMES = ["s.yaml", "s.yaml", "adir", "missing.yaml", "", "../s.yaml", *BAD_FILES]
PATHS = ["predictor.horizon", "predictor.kind", "avoidance.kind", "robots[0].speed", "robots[*].radius",
         "robots[1].heading", "robots[5].speed", "world.dt", "world.duration", "world.contact", "seed",
         "name", "nosuch.key", "robots[x]", "[*]", "", ".", "robots.speed", "world", "robots[0]"]
GOOD = {"predictor.horizon": [0.5, 1, 2.5], "predictor.kind": ["los", "cpa", "cone", "none"],
        "avoidance.kind": ["none", "priority", "orca", "priority_orca"], "robots[0].speed": [0, 0.5, 2],
        "robots[*].radius": [0.1, 0.3], "world.dt": [0.05, 0.1], "world.contact": ["ghost", "physical"],
        "seed": [0, 7]}
VALUES = st.one_of(st.sampled_from([0.5, 1, 2, 0.05, "los", "cpa", "cone", "none", "priority", "orca",
                                    "ghost", "physical", -1, 0, 1e9, "x"]), JUNK)
GOOD_GRID = st.dictionaries(st.sampled_from(sorted(GOOD)), st.just(None), min_size=1, max_size=2).flatmap(
    lambda d: st.fixed_dictionaries({k: st.lists(st.sampled_from(GOOD[k]), min_size=1, max_size=2, unique=True)
                                     for k in d}))


@st.composite
def specs(draw):
    doc = {}
    if draw(st.integers(0, 9)):
        doc["scenarios"] = ["s.yaml"] if draw(st.booleans()) else \
            draw(st.one_of(st.lists(st.sampled_from(NAMES), max_size=3), JUNK))
    if draw(st.booleans()):
        doc["seeds"] = draw(st.one_of(st.integers(-2, 3), st.lists(st.integers(-2, 4), max_size=3),
                                      st.sampled_from([None, 1.5, "3", True, [0.5], 2**64, [2**63]])))
    if draw(st.booleans()):
        doc["grid"] = draw(st.one_of(GOOD_GRID, GOOD_GRID, JUNK,
                                     st.dictionaries(st.one_of(st.sampled_from(PATHS), st.text(max_size=8)),
                                                     st.one_of(st.lists(VALUES, max_size=3), JUNK), max_size=2)))
    if not draw(st.integers(0, 5)):
        doc["plugins"] = draw(st.sampled_from([["nosuch_module_xyz"], ["sweep_plugins"], [3], "x", []]))
    if not draw(st.integers(0, 6)):
        doc[draw(st.text(min_size=1, max_size=6))] = draw(JUNK)
    if not draw(st.integers(0, 8)):
        return draw(JUNK)
    return doc


def sweep_inputs(tmp_path):
    write_yaml(tmp_path, scenario_dict(world={"bounds": [-10, -10, 10, 10], "dt": 0.1, "duration": 0.5}),
               "s.yaml")
    (tmp_path / "adir").mkdir(exist_ok=True)
    for name, text in BAD_FILES.items():
        (tmp_path / name).write_bytes(text if isinstance(text, bytes) else text.encode())


@settings(max_examples=150, deadline=None, suppress_health_check=FIXTURE)
@given(doc=specs())
def test_sweep_specs(tmp_path, cli, doc):
    from collision_course.study.sweep import Task, execute
    from collision_course.study.sweep_spec import load_spec

    sweep_inputs(tmp_path)
    spec = write_yaml(tmp_path, doc, "spec.yaml")
    out = tmp_path / "sweep_out"
    assume(not out.exists())
    try:
        loaded = load_spec(spec)
    except ScenarioError:
        loaded = None
    event("refused" if loaded is None else "loaded")
    if loaded is None:
        code, _, err = cli("sweep", spec, "--out", out, "--workers", "1")
        assert code == 2, err
        one_clear_line(err, spec)
        assert not out.exists()
        return
    spec_model, runs = loaded
    assert len({r.run_id for r in runs}) == len(runs)      # every run its own row
    for r in runs[:3]:
        cost = run_cost(r.data)
        assert cost is not None                              # validated up front means it loads
        if cost <= BUDGET:
            event("executed")
            row = execute(Task(r.index, r.run_id, r.scenario, r.seed, r.params, r.data,
                               tuple(spec_model.plugins)))
            assert row["error"] == "" or "explode" in row["error"], row
            assert finite(row)


@pytest.mark.parametrize("name", [*BAD_FILES, "adir", "missing.yaml"])
def test_bad_spec_files_are_refused(tmp_path, cli, name):
    """The spec itself empty, a tag, binary, not a mapping, a directory, missing."""
    sweep_inputs(tmp_path)
    code, _, err = cli("sweep", tmp_path / name, "--out", tmp_path / "o", "--workers", "1")
    assert code == 2, err
    one_clear_line(err, tmp_path / name)
    assert not (tmp_path / "o").exists()
    if name == "tag.yaml":
        assert "tag not allowed" in err


@pytest.mark.parametrize("name", [*BAD_FILES, "adir", "missing.yaml"])
def test_bad_scenario_files_named_by_a_spec(tmp_path, cli, name):
    sweep_inputs(tmp_path)
    spec = write_yaml(tmp_path, {"scenarios": ["s.yaml", name]}, "spec.yaml")
    code, _, err = cli("sweep", spec, "--out", tmp_path / "o", "--workers", "1")
    assert code == 2, err
    one_clear_line(err, spec)
    assert "scenarios[1]" in err and name in err


@pytest.mark.parametrize("doc,field", [
    ({"scenarios": ["s.yaml", "s.yaml"]}, "scenarios[1]"),
    ({"scenarios": ["s.yaml"], "seeds": [3, 1, 3]}, "seeds[2]"),
    ({"scenarios": ["s.yaml"], "grid": {"predictor.horizon": [1, 2, 1.0]}}, "grid.predictor.horizon[2]"),
    ({"scenarios": ["s.yaml"], "seeds": 1000, "grid": {"world.dt": [0.1 + k / 100 for k in range(40)],
                                                       "predictor.horizon": list(range(1, 41))}}, "grid"),
])
def test_duplicates_and_huge_expansions_are_refused(tmp_path, cli, doc, field):
    """Duplicates used to give two runs one run_id (one row, or a resumed run skipped)."""
    sweep_inputs(tmp_path)
    spec = write_yaml(tmp_path, doc, "spec.yaml")
    code, _, err = cli("sweep", spec, "--out", tmp_path / "o", "--workers", "1")
    assert code == 2 and f": {field}: " in err, err
    one_clear_line(err, spec)


@pytest.mark.parametrize("key", ["\r", "a\nb", "tab\there", "\x1e", "\u2028"])
def test_a_grid_key_with_a_line_break_stays_one_line(tmp_path, cli, key):
    """Found by test_sweep_specs: a grid key of "\\r" split the error over two lines."""
    sweep_inputs(tmp_path)
    spec = write_yaml(tmp_path, {"scenarios": ["s.yaml"], "grid": {key: []}}, "spec.yaml")
    code, _, err = cli("sweep", spec, "--out", tmp_path / "o", "--workers", "1")
    assert code == 2, err
    one_clear_line(err, spec)
    assert "expected a non-empty list of values" in err
