"""Random and mutated scenario documents: each runs, or exits 2 with one message naming a field."""
from __future__ import annotations

import copy
import json

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import finite, scenario_dict, write_yaml

JUNK = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6), st.text(max_size=20),
    st.floats(allow_nan=True, allow_infinity=True), st.just(1e308), st.just(-1e-308),
    st.lists(st.integers(-3, 3), max_size=4), st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
    st.just([[[[[]]]]]), st.just("r\u00e9bot-\u6a5f\u68b0"), st.just([0.0, 0.0, 0.0]),
)


def paths(doc, prefix=()):
    yield prefix
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for k, v in enumerate(doc):
            yield from paths(v, prefix + (k,))


def base():
    return scenario_dict(world={"bounds": [-10, -10, 10, 10], "dt": 0.1, "duration": 1.0},
                         obstacles=[{"id": "o", "position": [0, 5], "heading": -90, "speed": 1.0, "radius": 0.5}])


ALL_PATHS = [p for p in paths(base()) if p]


@st.composite
def mutated(draw):
    doc = base()
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(ALL_PATHS))
        node = doc
        try:
            for part in path[:-1]:
                node = node[part]
            action = draw(st.sampled_from(["replace", "delete", "extra", "duplicate"]))
            if action == "replace":
                node[path[-1]] = draw(JUNK)
            elif action == "delete":
                del node[path[-1]]
            elif action == "extra" and isinstance(node, dict):
                node[draw(st.text(min_size=1, max_size=8))] = draw(JUNK)
            elif action == "duplicate" and isinstance(node, list):
                node.append(copy.deepcopy(node[path[-1]]))
        except (KeyError, IndexError, TypeError):
            pass
    return doc




RUN_BUDGET = 200_000     # control steps x substeps x bodies a fuzzed run may cost (well under a second)


def run_cost(doc) -> int:
    """What running a valid document would cost (it must load)."""
    from collision_course.scenario import scenario_from_data
    from collision_course.sim.simulation import n_steps
    from collision_course.sim.world import substeps_for

    sc = scenario_from_data(doc, "<fuzz>")
    return n_steps(sc.world.duration, sc.world.dt) * substeps_for(sc) * (len(sc.robots) + len(sc.obstacles))


def check_document(tmp_path, cli, doc):
    path = write_yaml(tmp_path, doc)
    code, out, err = cli("validate", path)
    if code == 2:
        # validate prints every problem of the file, one line each (issue 15, item 6)
        lines = err.strip().splitlines()
        assert "Traceback" not in err and lines, err
        assert all(line.startswith("collision-course: error: ") and str(path) in line for line in lines), err
        return
    assert code == 0, err
    if run_cost(doc) > RUN_BUDGET:
        return              # valid but long (a mutated duration of 1e6 s): loading is what is fuzzed
    out_dir = tmp_path / "run"
    code, out, err = cli("run", path, "--out", out_dir, "--force")
    assert code == 0, err
    metrics = json.loads((out_dir / "metrics.json").read_text())
    assert metrics["complete"] and finite(metrics)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(doc=mutated())
def test_mutated_documents(tmp_path, cli, doc):
    check_document(tmp_path, cli, doc)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(doc=st.one_of(JUNK, st.recursive(JUNK, lambda c: st.lists(c, max_size=3) |
                                        st.dictionaries(st.text(max_size=6), c, max_size=3), max_leaves=8)))
def test_random_documents(tmp_path, cli, doc):
    check_document(tmp_path, cli, doc)


def test_deep_nesting_is_refused(tmp_path, cli):
    path = write_yaml(tmp_path, "name: " + "[" * 5000 + "]" * 5000 + "\n")
    code, _, err = cli("validate", path)
    assert code == 2 and "Traceback" not in err


def test_unicode_ids_run(tmp_path, cli):
    doc = scenario_dict()
    doc["robots"][0]["id"] = "r\u00e9bot-\u6a5f\u68b0"
    path = write_yaml(tmp_path, doc)
    assert cli("run", path, "--out", tmp_path / "o")[0] == 0
    line = (tmp_path / "o" / "trajectory.csv").read_text(encoding="utf-8").splitlines()[1]
    assert "\u6a5f" in line
