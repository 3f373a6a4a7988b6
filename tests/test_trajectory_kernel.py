"""trajectory.csv rows formatted by the compiled pass are Python's, byte for byte."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course.study._trajectory_kernel import LIMIT
from collision_course.study.recording import TrajectoryLog

EDGES = [0.0, -0.0, 1e-7, -4e-7, 5e-7, 5.000001e-7, 1.5e-6, -1e-5, 1.2e-5, 9.94e-5, 9.95e-5, 1e-4, -0.1, 0.5,
         2.0, -180.0, 179.9999996, 12.3456785, 1e6 + 0.25, -(LIMIT - 1.0), 0.1 + 0.2, 1 / 3]


def _both(tmp_path, t, ids, cols):
    log = TrajectoryLog(tmp_path / "t.csv")
    log.fh.close()
    pos, heading, speed = cols[:, :2], np.radians(cols[:, 2]), cols[:, 3]
    log.COMPILED_FROM = 0
    fast = log._rows(t, ids, pos, heading, speed)
    log.COMPILED_FROM = 10**9
    return fast, log._rows(t, ids, pos, heading, speed)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(1, 60), scale=st.sampled_from([1e-6, 1e-4, 1e-2, 1.0, 50.0, 1e5, 9e7]),
       t=st.floats(0, 1e5), edges=st.booleans())
def test_compiled_rows_equal_python(tmp_path_factory, seed, n, scale, t, edges):
    rng = np.random.default_rng(seed)
    cols = rng.uniform(-scale, scale, (n, 4))
    cols[rng.uniform(size=cols.shape) < 0.1] = 0.0
    if edges:
        cols.flat[: min(cols.size, len(EDGES))] = EDGES[: cols.size]
        cols.flat[::5] = np.round(cols.flat[::5], 7) + 5e-7     # halfway cases of the 6th decimal
    ids = [f"r{k}" if k % 3 else f"ロボ,{k}" for k in range(n)]   # any text, UTF-8
    fast, slow = _both(tmp_path_factory.mktemp("t"), t, ids, cols)
    assert fast == slow


def test_out_of_range_values_take_the_python_path(tmp_path):
    cols = np.array([[LIMIT * 2, np.nan, 3.0, -np.inf], [1.0, 2.0, 3.0, 4.0]])
    fast, slow = _both(tmp_path, 0.05, ["a", "b"], cols)
    assert fast == slow and b"nan" in fast and b"200000000.0" in fast


def test_event_lines_are_json_dumps_of_the_safe_event():
    """The once-built C encoder writes json.dumps' text; NaN, inf and numpy scalars become
    null / plain numbers through the slow path, as before."""
    import json

    from collision_course.study.recording import event_line, json_safe

    events = [{"t": 0.05, "type": "warning", "a": "r1", "b": "ロボ\"2", "predictor": "cpa", "ttc": 1.25},
              {"t": 1e-07, "type": "contact", "a": "a", "b": "wall", "point": [-0.0, 3.5], "wall": "w"},
              {"t": 2.0, "type": "warning", "a": "a", "b": "b", "predictor": "los", "ttc": float("inf")},
              {"t": np.float64(0.1), "type": "goal_reached", "robot": "x", "n": np.int64(3), "ok": True, "v": None},
              {"t": 0.5, "type": "x%d", "a%s": "5%s", "b": None, "c": 7, "d": False},
              {"t": 0.5, "type": "x%d", "a%s": "5%s", "b": 1.5, "c": 7.0, "d": "é\n"}]
    for ev in events + events:                 # the second time from the templates and quotes kept
        assert event_line(ev) == json.dumps(json_safe(ev), separators=(", ", ": "), allow_nan=False)
