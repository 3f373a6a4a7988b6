"""events.jsonl's bulk encoder writes exactly what json.dumps (through json_safe) writes."""
from __future__ import annotations

import json
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course.study.recording import event_line, event_lines, json_safe

values = st.one_of(st.text(max_size=6), st.floats(allow_nan=True, allow_infinity=True), st.none(),
                   st.integers(-5, 5), st.booleans(), st.lists(st.floats(-10, 10), max_size=2),
                   st.sampled_from(["r1", "r2", "cpa", "warning", 'q"uote', "ünï", "%s"]),
                   st.builds(np.float64, st.floats(-1e3, 1e3)))
keys = st.sampled_from(["t", "type", "a", "b", "ttc", "robot", "%d", 'k"'])
# runs of the same shape, as a step's events come, and mixed shapes
events = st.lists(st.dictionaries(keys, values, max_size=5), max_size=12).flatmap(
    lambda evs: st.lists(st.sampled_from(evs), max_size=30) if evs else st.just([]))


def reference(ev: dict) -> str:
    return json.dumps(json_safe(ev), separators=(", ", ": "), allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(evs=events)
def test_event_lines_equal_json_dumps(evs):
    expect = "".join(reference(ev) + "\n" for ev in evs)
    assert event_lines(evs) == expect
    assert all(event_line(ev) == reference(ev) for ev in evs)


def test_a_step_of_warnings_and_maneuvers():
    evs = [{"t": 0.05 * k, "type": "warning", "a": f"r{k}", "b": f"r{k + 1}", "predictor": "cpa",
            "ttc": None if k % 3 == 0 else round(1 / (k + 1), 6)} for k in range(50)]
    evs += [{"t": 1.0, "type": "maneuver", "robot": f"r{k}", "action": "slow"} for k in range(20)]
    evs.append({"t": 1.0, "type": "warning", "a": "r1", "b": "r2", "predictor": "cpa", "ttc": math.inf})
    assert event_lines(evs) == "".join(reference(ev) + "\n" for ev in evs)
    assert event_lines([]) == ""
