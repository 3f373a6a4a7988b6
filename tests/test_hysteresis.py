"""Generic hold / confirm hysteresis and the two-threshold latch (sim/hysteresis.py)."""
import numpy as np
import pytest

from collision_course.predictors import PREDICTORS
from collision_course.sim.hysteresis import Hysteresis, ThresholdLatch, WarningHysteresis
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


def test_defaults_pass_through_and_options_apply_to_any_predictor():
    tab = BodyTable(("a", "b"), 2, np.full(2, 0.2), np.ones(2), np.ones(2), np.ones(2), np.arange(2))
    for kind in ("cpa", "los", "cone", "collision_probability"):
        cls = PREDICTORS.get(kind)
        assert not WarningHysteresis.for_predictor(cls.Options(), tab).active
        pred = cls(cls.Options(), tab)
        h = WarningHysteresis.for_predictor(cls.Options(hold=0.3, confirm=2), tab)
        pos, vel = np.array([[-1.0, 0.0], [1.0, 0.0]]), np.array([[1.0, 0.0], [-1.0, 0.0]])
        raw, seen = [], []
        for k in range(4):
            fc = pred.predict(Observation(k * DT, k, pos + vel * k * DT, vel, tab, None, 0.01, 0.01))
            raw.append(len(fc))
            seen.append(len(h(k * DT, fc)))
        assert raw[1] == 1 and seen[0] == 0 and seen[2] == 1, (kind, raw, seen)   # confirm 2


SCENARIO = """
name: noisy_pair
world: {bounds: [-6, -6, 6, 6], dt: 0.05, duration: 5}
robots:
  - {id: a, position: [-3, 0.15], heading: 0, goal: [5, 0.15], speed: 1.0, radius: 0.2}
  - {id: b, position: [3, -0.15], heading: 180, goal: [-5, -0.15], speed: 1.0, radius: 0.2}
sensing: {position_noise: 0.05, velocity_noise: 0.2}
predictor: {kind: cpa, horizon: 2.0}
avoidance: {kind: none}
"""


def test_the_simulation_applies_hold_and_confirm_to_its_warning_events(tmp_path):
    from collision_course.scenario import load_scenario
    from collision_course.scenario.schema import PluginSpec
    from collision_course.sim.simulation import Simulation

    path = tmp_path / "pair.yaml"
    path.write_text(SCENARIO)
    sc = load_scenario(path)

    def warnings(**options):
        sim = Simulation(sc, predictor=PluginSpec(kind="cpa", horizon=2.0, **options)).run()
        return [e["t"] for e in sim.events if e["type"] == "warning"]

    raw, held = warnings(), warnings(hold=0.5, confirm=2)
    assert len(raw) > 3 and len(held) == 1          # the flicker is one warning
    assert held[0] <= 1.9                           # contact near t = 2.8 s: still well ahead
