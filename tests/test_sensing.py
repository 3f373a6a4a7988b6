"""Sensing: seeded noise and range on everything predictors see, never on the physics."""
import numpy as np
import pytest

from collision_course.predictors import PREDICTORS, Forecast
from collision_course.scenario import scenario_from_data
from collision_course.scenario.schema import PluginSpec
from collision_course.sim.simulation import Simulation


def doc(seed=0, **sensing):
    robots = [{"id": f"r{k}", "position": [-4.0 + 2.0 * k, -3.0 + 1.5 * k], "heading": 30.0 * k,
               "speed": 1.0, "radius": 0.2} for k in range(5)]
    return {"name": "sense", "seed": seed, "world": {"bounds": [-12, -12, 12, 12], "dt": 0.1, "duration": 3},
            "robots": robots, "sensing": sensing}


class Recorder:
    """The run's predictor: keeps every observation it is shown."""

    name = "none"

    def __init__(self, options):
        self.options, self.seen = options, []

    def predict(self, obs):
        self.seen.append(obs)
        return Forecast.empty("none")


def observe(d):
    rec = Recorder(PREDICTORS.get("none").Options())
    sim = Simulation(scenario_from_data(d), predictor=rec, policy=PluginSpec(kind="none"))
    truth = []
    while not sim.finished:
        truth.append(sim.world.state())
        sim.step()
    return rec.seen, truth


def test_noise_is_seeded_and_has_the_stated_spread():
    a, truth = observe(doc(7, position_noise=0.05, velocity_noise=0.2))
    b, _ = observe(doc(7, position_noise=0.05, velocity_noise=0.2))
    c, _ = observe(doc(8, position_noise=0.05, velocity_noise=0.2))
    assert all(np.array_equal(x.pos, y.pos) and np.array_equal(x.vel, y.vel) for x, y in zip(a, b))
    assert not np.array_equal(a[3].pos, c[3].pos)
    dpos = np.concatenate([o.pos - p for o, (p, _) in zip(a, truth)])
    dvel = np.concatenate([o.vel - v for o, (_, v) in zip(a, truth)])
    # 150 samples per axis: the sample deviation is within about 20% of the true one
    assert dpos.std() == pytest.approx(0.05, rel=0.2) and abs(dpos.mean()) < 0.02
    assert dvel.std() == pytest.approx(0.2, rel=0.2) and abs(dvel.mean()) < 0.08


def test_noise_never_touches_the_physics():
    _, clean = observe(doc(1))
    seen, noisy = observe(doc(1, position_noise=0.3, velocity_noise=0.5))
    for (p0, v0), (p1, v1) in zip(clean, noisy):
        assert np.array_equal(p0, p1) and np.array_equal(v0, v1)
    assert not np.array_equal(seen[0].pos, noisy[0][0])


def test_without_sensing_robots_see_the_truth():
    seen, truth = observe(doc(2))
    assert all(np.array_equal(o.pos, p) and np.array_equal(o.vel, v) for o, (p, v) in zip(seen, truth))


def test_range_limits_the_pairs_any_predictor_can_examine():
    seen, _ = observe(doc(3, range=2.6))
    obs = seen[0]
    i, j = obs.pairs_within(100.0)
    d = np.hypot(*(obs.pos[j] - obs.pos[i]).T)
    assert len(i) > 0 and np.all(d <= 2.6)
    all_i, all_j = observe(doc(3))[0][0].pairs_within(100.0)
    assert len(all_i) == 10 > len(i)
