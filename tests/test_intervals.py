"""The one interval of measure and compare: mean and 95% Student-t over seeds."""
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from collision_course.study import compare, scoring
from collision_course.study.intervals import mean_interval

T_975_2 = 4.302653                      # t(0.975, 2 degrees of freedom), from tables


def test_it_is_student_t():
    iv = mean_interval([1.0, 2.0, 3.0, None])
    assert iv["mean"] == pytest.approx(2.0) and iv["n"] == 3
    assert iv["hi"] - iv["mean"] == pytest.approx(T_975_2 / math.sqrt(3), rel=1e-6)
    assert iv["mean"] - iv["lo"] == pytest.approx(T_975_2 / math.sqrt(3), rel=1e-6)


def test_few_values_and_odd_ones():
    assert mean_interval([5.0]) == {"mean": 5.0, "lo": None, "hi": None, "n": 1}
    assert mean_interval([]) == {"mean": None, "lo": None, "hi": None, "n": 0}
    assert mean_interval([None, math.nan, math.inf])["n"] == 0
    assert mean_interval([True, False])["mean"] == 0.5


def test_clip_keeps_a_rate_in_its_range():
    iv = mean_interval([0.9, 1.0, 1.0], clip=(0.0, 1.0))
    assert iv["hi"] == 1.0 and iv["lo"] < iv["mean"] < 1.0


def test_measure_and_compare_use_this_one():
    assert scoring.mean_interval is mean_interval and compare.mean_interval is mean_interval
    assert not hasattr(scoring, "mean_ci") and not hasattr(compare, "interval")


@given(st.lists(st.floats(-1e6, 1e6), min_size=2, max_size=30), st.floats(-1e3, 1e3))
def test_the_interval_holds_the_mean_and_moves_with_a_shift(xs, shift):
    iv = mean_interval(xs)
    assert iv["lo"] <= iv["mean"] + 1e-6 and iv["mean"] <= iv["hi"] + 1e-6
    moved = mean_interval([x + shift for x in xs])
    assert moved["mean"] == pytest.approx(iv["mean"] + shift, abs=1e-6)
    assert moved["hi"] - moved["lo"] == pytest.approx(iv["hi"] - iv["lo"], rel=1e-6, abs=1e-6)
