"""`collision_probability`: limits, monotonicity, agreement with plain Monte Carlo, the latch."""
import numpy as np
import pytest

from collision_course.predictors.collision_probability import (
    CollisionProbabilityOptions,
    CollisionProbabilityPredictor,
    normal_draws,
    pair_probability,
)
from collision_course.sim.geometry import contact_time
from collision_course.sim.state import BodyTable, Observation

Z = normal_draws(512)


def one(dp, dv, S, R=0.4, H=2.0, z=Z):
    p, ttc = pair_probability(np.array([dp], float), np.array([dv], float), np.array([S], float),
                              np.array([R]), H, z)
    return float(p[0]), float(ttc[0])


def monte_carlo(dp, dv, S, R=0.4, H=2.0, n=200_000, seed=1):
    """Plain pseudo-random sampling of the same Gaussian, written out independently."""
    rng = np.random.default_rng(seed)
    a, b, c = S
    cov = np.array([[a, b], [b, c]])
    x = rng.multivariate_normal([dp[0], dv[0]], cov, n)
    y = rng.multivariate_normal([dp[1], dv[1]], cov, n)
    t = contact_time(np.column_stack((x[:, 0], y[:, 0])), np.column_stack((x[:, 1], y[:, 1])), np.full(n, R))
    return float(np.mean(t <= H))


TRACKED = (0.02 ** 2, 0.0005, 0.1 ** 2)         # a settled track: 2 cm, 10 cm/s


def test_diverging_pair_has_probability_zero():
    assert one((1.0, 0.0), (1.0, 0.0), TRACKED)[0] == 0.0
    assert one((3.0, 0.5), (2.0, 1.0), TRACKED)[0] == 0.0


def test_head_on_at_close_range_is_nearly_certain():
    p, ttc = one((1.5, 0.0), (-2.0, 0.0), TRACKED)
    assert p > 0.99 and ttc == pytest.approx((1.5 - 0.4) / 2.0, abs=0.02)


@pytest.mark.parametrize("S", [(0.05 ** 2, 0.0, 0.1 ** 2), (0.05 ** 2, 0.0, 0.2 ** 2), (0.1 ** 2, 0.002, 0.3 ** 2)])
def test_probability_falls_with_the_miss_distance(S):
    """Non-increasing in the miss distance up to the sampling error (M = 512 draws: a few
    draws, 0.01), and falling from the head-on value to almost nothing over 1.2 m."""
    misses = np.linspace(0.0, 1.2, 25)
    ps = [one((2.0, m), (-1.0, 0.0), S)[0] for m in misses]
    assert ps[0] - ps[-1] > 0.3
    assert all(b <= a + 0.01 for a, b in zip(ps, ps[1:])), ps
    assert ps[0] == pytest.approx(monte_carlo((2.0, 0.0), (-1.0, 0.0), S), abs=0.03)
    assert ps[-1] == pytest.approx(monte_carlo((2.0, 1.2), (-1.0, 0.0), S), abs=0.03)


@pytest.mark.parametrize("dp, dv, S", [
    ((2.0, 0.3), (-1.0, 0.0), (0.05 ** 2, 0.0, 0.2 ** 2)),      # offset head-on
    ((1.5, 1.5), (-0.6, -0.9), (0.08 ** 2, 0.002, 0.3 ** 2)),   # crossing, correlated
    ((0.9, 0.0), (0.0, 0.3), (0.03 ** 2, 0.0, 0.25 ** 2)),       # slow, close, sideways
    ((3.5, 0.0), (-1.5, 0.0), (0.1 ** 2, 0.0, 0.5 ** 2)),        # the horizon cuts it short
])
def test_sampled_probability_agrees_with_plain_monte_carlo(dp, dv, S):
    p, _ = one(dp, dv, S)
    ref = monte_carlo(dp, dv, S)
    assert 0.02 < ref < 0.98                                  # the cases are not trivial
    assert p == pytest.approx(ref, abs=0.03)


def table(n):
    return BodyTable(tuple(f"r{k}" for k in range(n)), n, np.full(n, 0.2), np.ones(n), np.ones(n),
                     np.full(n, 1.5), np.arange(n))


def test_noisy_head_on_warns_once_and_deterministically():
    """Two robots head on through 5 cm / 0.2 m/s noise: p flickers around any single threshold
    on a raw test, but the latched predictor gives one warning episode that starts well ahead."""
    def run(seed):
        rng = np.random.default_rng(seed)
        tab = table(2)
        pred = CollisionProbabilityPredictor(CollisionProbabilityOptions(horizon=2.0), tab)
        starts, prev, probs = [], False, []
        for k in range(60):
            t = 0.05 * k
            pos = np.array([[-3.0 + t, 0.1], [3.0 - t, -0.1]])
            vel = np.array([[1.0, 0.0], [-1.0, 0.0]])
            obs = Observation(t, k, pos + rng.normal(0, 0.05, (2, 2)), vel + rng.normal(0, 0.2, (2, 2)),
                              tab, None, 0.05, 0.2)
            on = len(pred.predict(obs)) == 1
            probs.append(float(pred.scores()[1][0]) if len(pred.scores()[1]) else 0.0)
            if on and not prev:
                starts.append(t)
            prev = on
        return starts, probs
    starts, probs = run(7)
    assert len(starts) == 1 and 2.6 - starts[0] >= 1.0      # contact at t = (6 - 0.4) / 2 = 2.8 s
    assert run(7) == (starts, probs)


def test_p_off_must_be_below_p_on():
    with pytest.raises(ValueError, match="p_off"):
        CollisionProbabilityOptions(p_on=0.3, p_off=0.3)
