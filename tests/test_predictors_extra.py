"""cone against cpa, the velocity option, and los's indifference to it."""
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from collision_course.predictors import PREDICTORS
from collision_course.predictors.cone import cone_test
from collision_course.sim.geometry import contact_time
from collision_course.sim.state import BodyTable, Observation

coord = st.floats(-10, 10, allow_nan=False)
speed = st.floats(-3, 3, allow_nan=False)
rad = st.floats(0.05, 1.0)


def table(radii, n_robots=None):
    n = len(radii)
    return BodyTable(tuple(f"r{k}" for k in range(n)), n if n_robots is None else n_robots,
                     np.asarray(radii, float), np.zeros(n), np.ones(n), np.full(n, 2.0), np.arange(n))


def build(kind, tab, **opts):
    cls = PREDICTORS.get(kind)
    return cls(cls.Options.model_validate(opts), tab)


def pairs(fc):
    return set(zip(fc.i.tolist(), fc.j.tolist()))


@settings(max_examples=300, deadline=None)
@given(coord, coord, speed, speed, speed, speed, rad, rad)
def test_cone_equals_cpa_with_unbounded_horizon(x, y, vax, vay, vbx, vby, ra, rb):
    dp, dv, R = np.array([[x, y]]), np.array([[vbx - vax, vby - vay]]), np.array([ra + rb])
    D = np.hypot(x, y)
    speed2 = float((dv ** 2).sum())
    assume(speed2 > 1e-4)
    dcpa = abs(x * dv[0, 1] - y * dv[0, 0]) / np.sqrt(speed2)
    assume(abs(dcpa - R[0]) > 1e-6 and abs(D - R[0]) > 1e-6)   # tangency is a rounding coin toss
    on, tau = cone_test(dp, dv, R)
    t_cpa = contact_time(dp, dv, R)
    assert bool(on[0]) == bool(np.isfinite(t_cpa[0]))
    if on[0]:
        assert tau[0] >= 0 and np.isfinite(tau[0])


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(coord, coord, speed, speed), min_size=2, max_size=8, unique_by=lambda p: p[:2]))
def test_cone_and_cpa_predictors_agree_as_horizon_grows(bodies):
    arr = np.array(bodies, float)
    pos, vel = arr[:, :2], arr[:, 2:]
    tab = table([0.2] * len(bodies))
    d = np.hypot(*(pos[:, None] - pos[None]).transpose(2, 0, 1))
    np.fill_diagonal(d, np.inf)
    assume(np.all(np.abs(d - 0.4) > 1e-6))
    obs = Observation(1.0, 0, pos, vel, tab)
    big = 1e9
    cone = build("cone", tab, horizon=big).predict(obs)
    cpa = build("cpa", tab, horizon=big).predict(obs)
    # drop exact tangencies, where the two closed forms round differently
    dp, dv = pos[:, None] - pos[None], vel[:, None] - vel[None]
    dcpa = np.abs(dp[..., 0] * dv[..., 1] - dp[..., 1] * dv[..., 0]) / np.maximum(np.hypot(*dv.transpose(2, 0, 1)), 1e-300)
    assume(np.all(np.abs(dcpa - 0.4) > 1e-6))
    assert pairs(cone) == pairs(cpa)


def test_cone_special_case_constant_los_closing():
    tab = table([0.2, 0.2])
    obs = Observation(0.0, 0, np.array([[0.0, 0.0], [4.0, 0.0]]), np.array([[1.0, 0.0], [-1.0, 0.0]]), tab)
    fc = build("cone", tab, horizon=5.0).predict(obs)
    assert pairs(fc) == {(0, 1)}
    assert fc.ttc[0] == pytest.approx((4.0 - 0.4) / 2.0)
    away = Observation(0.0, 0, obs.pos, -obs.vel, tab)
    assert len(build("cone", tab, horizon=5.0).predict(away)) == 0


def test_cone_respects_the_horizon():
    tab = table([0.2, 0.2])
    obs = Observation(0.0, 0, np.array([[0.0, 0.0], [4.0, 0.0]]), np.array([[1.0, 0.0], [-1.0, 0.0]]), tab)
    assert len(build("cone", tab, horizon=1.7).predict(obs)) == 0
    assert len(build("cone", tab, horizon=1.9).predict(obs)) == 1


@pytest.mark.parametrize("dt", [0.1, 0.01, 0.001])
def test_estimated_velocity_converges_to_measured(dt):
    """Finite differences of noise-free positions: error O(a dt) on a curved path, 0 on a straight one."""
    tab = table([0.1, 0.1])
    src = PREDICTORS.get("cpa")(PREDICTORS.get("cpa").Options(velocity="estimated"), tab).velocity
    w = 0.5                                   # body 0 circles at angular rate w, body 1 goes straight

    def state(t):
        pos = np.array([[np.cos(w * t), np.sin(w * t)], [3.0 + 2.0 * t, -1.0 + 0.5 * t]])
        vel = np.array([[-w * np.sin(w * t), w * np.cos(w * t)], [2.0, 0.5]])
        return pos, vel

    errs = []
    for k in range(5):
        pos, vel = state(k * dt)
        est = src(Observation(k * dt, k, pos, vel, tab)).vel
        if k == 0:
            assert np.all(est == 0.0)         # nothing known to move before the second sample
            continue
        errs.append(np.abs(est - vel).max())
        assert np.allclose(est[1], vel[1], atol=1e-9)
    assert max(errs) <= w * w * dt          # |v(t) - mean v over [t - dt, t]| <= a dt / 2 (+ slack)


@pytest.mark.parametrize("kind", ["cpa", "cone"])
def test_estimated_predictor_warns_from_the_second_sample(kind):
    tab = table([0.2, 0.2])
    pred = build(kind, tab, horizon=5.0, velocity="estimated")
    wrong_vel = np.zeros((2, 2))              # measured velocities must not be used
    pos0 = np.array([[0.0, 0.0], [4.0, 0.0]])
    assert len(pred.predict(Observation(0.0, 0, pos0, wrong_vel, tab))) == 0
    pos1 = pos0 + np.array([[0.1, 0.0], [-0.1, 0.0]])
    assert pairs(pred.predict(Observation(0.1, 1, pos1, wrong_vel, tab))) == {(0, 1)}


def test_estimated_state_is_per_instance():
    tab = table([0.2, 0.2])
    a, b = (build("cpa", tab, horizon=5.0, velocity="estimated") for _ in range(2))
    pos0, pos1 = np.array([[0.0, 0.0], [4.0, 0.0]]), np.array([[0.1, 0.0], [3.9, 0.0]])
    zero = np.zeros((2, 2))
    a.predict(Observation(0.0, 0, pos0, zero, tab))
    assert len(a.predict(Observation(0.1, 1, pos1, zero, tab))) == 1
    assert len(b.predict(Observation(0.1, 1, pos1, zero, tab))) == 0   # b has no earlier sample


def test_los_ignores_the_velocity_option():
    rng = np.random.default_rng(3)
    tab = table([0.2] * 6)
    preds = [build("los", tab, horizon=3.0, range=8.0, velocity=v) for v in ("measured", "estimated")]
    pos = rng.uniform(-3, 3, (6, 2))
    vel = rng.uniform(-1, 1, (6, 2))
    for k in range(30):
        obs = Observation(0.1 * k, k, pos + vel * 0.1 * k, vel, tab)
        a, b = (p.predict(obs) for p in preds)
        assert pairs(a) == pairs(b)
        assert np.array_equal(a.ttc, b.ttc)


def test_velocity_option_is_validated():
    from pydantic import ValidationError
    with pytest.raises(ValidationError):
        PREDICTORS.get("cone").Options.model_validate({"velocity": "guessed"})
