"""Generic hold / confirm hysteresis and the two-threshold latch (predictors/hysteresis.py)."""
import numpy as np
import pytest

from collision_course.predictors import PREDICTORS, build_predictor
from collision_course.predictors.hysteresis import Hysteresis, HysteresisPredictor, ThresholdLatch
from collision_course.sim.state import BodyTable, Observation
from collision_course.study.scoring import EpisodeTracker

DT = 0.05
# one pair's raw test over 30 steps: on with gaps of one and two steps, plus isolated blips
FLICKER = [0, 1, 0, 0, 0, 0, 0, 0, 1, 1, 0, 1, 1, 1, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1, 1, 1, 1, 1]


def episodes(flags, h: Hysteresis) -> int:
    tr = EpisodeTracker()
    for k, on in enumerate(flags):
        keys = np.array([5] if on else [], np.int64)
        out, _ = h.update(k * DT, keys, np.full(len(keys), 1.0))
        tr.update(k * DT, out)
    return len(tr.finish())


def test_raw_flicker_is_many_episodes_and_hold_makes_one():
    assert episodes(FLICKER, Hysteresis(10)) == 6              # no hysteresis: every flick
    assert episodes(FLICKER[5:], Hysteresis(10, hold=0.1)) == 1  # gaps of <= 2 steps bridged


def test_confirm_drops_blips_and_delays_the_start():
    h = Hysteresis(10, confirm=3)
    first = None
    for k, on in enumerate(FLICKER):
        out, _ = h.update(k * DT, np.array([5] if on else [], np.int64), np.ones(int(on)))
        if len(out) and first is None:
            first = k
    assert first == 13                                          # the first run of 3 ends at step 13
    assert episodes(FLICKER, Hysteresis(10, hold=0.1, confirm=3)) == 1


def test_held_warning_counts_its_time_to_contact_down():
    h = Hysteresis(10, hold=0.5)
    h.update(0.0, np.array([3]), np.array([1.0]))
    keys, ttc = h.update(0.2, np.empty(0, np.int64), np.empty(0))
    assert keys.tolist() == [3] and ttc[0] == pytest.approx(0.8)
    keys, _ = h.update(0.55, np.empty(0, np.int64), np.empty(0))
    assert len(keys) == 0                                       # hold over: gone


def test_latch_is_one_episode_where_one_threshold_flickers():
    rng = np.random.default_rng(0)
    p = np.clip(np.linspace(0, 1, 60) + rng.normal(0, 0.08, 60), 0, 1)   # noisy ramp up
    p = np.concatenate([p, p[::-1]])
    latch, raw = ThresholdLatch(0.5, 0.2), ThresholdLatch(0.5, 0.5)
    flips = lambda xs: int(np.sum(np.diff(np.r_[0, xs, 0]) == 1))
    lat = [bool(latch.update(np.array([1]), np.array([x]))[0]) for x in p]
    one = [bool(raw.update(np.array([1]), np.array([x]))[0]) for x in p]
    assert flips(one) > 1 and flips(lat) == 1


def test_defaults_leave_predictors_unwrapped_and_options_wrap_any():
    tab = BodyTable(("a", "b"), 2, np.full(2, 0.2), np.ones(2), np.ones(2), np.ones(2), np.arange(2))
    for kind in ("cpa", "los", "cone"):
        cls = PREDICTORS.get(kind)
        assert not isinstance(build_predictor(cls, cls.Options(), tab), HysteresisPredictor)
        wrapped = build_predictor(cls, cls.Options(hold=0.3, confirm=2), tab)
        assert isinstance(wrapped, HysteresisPredictor) and wrapped.name == kind
        pos, vel = np.array([[-1.0, 0.0], [1.0, 0.0]]), np.array([[1.0, 0.0], [-1.0, 0.0]])
        seen = [len(wrapped.predict(Observation(k * DT, k, pos + vel * k * DT, vel, tab))) for k in range(4)]
        assert seen[0] == 0 and seen[2] == 1, (kind, seen)     # confirm 2: not on the first step
