"""The Kalman tracker behind `velocity: tracked`: convergence, stated covariance, range edges."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course.predictors import PREDICTORS
from collision_course.sim.state import BodyTable, Observation
from collision_course.sim.tracking import Tracker, TrackingOptions

DT = 0.05


def table(n, n_robots=None, radius=0.2):
    nr = n if n_robots is None else n_robots
    return BodyTable(tuple(f"b{k:03d}" for k in range(n)), nr, np.full(n, radius), np.ones(n),
                     np.ones(n), np.full(n, 1.5), np.arange(n))


def observe(t, k, pos, vel, tab, rng, sp, sv, rng_range=None, known=True):
    return Observation(t, k, pos + rng.normal(0, sp, pos.shape), vel + rng.normal(0, sv, vel.shape), tab,
                       rng_range, sp if known else None, sv if known else None)


@settings(max_examples=12, deadline=None)
@given(sp=st.floats(0.005, 0.2), sv=st.floats(0.02, 0.6), seed=st.integers(0, 2**31 - 1),
       use_velocity=st.booleans())
def test_filter_converges_within_its_stated_covariance(sp, sv, seed, use_velocity):
    """Constant-velocity targets: after settling, the errors are consistent with the filter's
    covariance (mean normalised error squared at most its 2 degrees of freedom per axis, since
    the assumed acceleration noise makes it conservative on a truly constant velocity), and
    far below the raw measurement noise."""
    rng = np.random.default_rng(seed)
    n = 200
    tab = table(n)
    p0 = rng.uniform(-5, 5, (n, 2))
    v = rng.uniform(-1.5, 1.5, (n, 2))
    tr = Tracker(TrackingOptions(use_velocity=use_velocity))
    nees = []
    for k in range(120):
        t = k * DT
        tracks = tr.update(observe(t, k, p0 + v * t, v, tab, rng, sp, sv))
        if k >= 80:
            ep = tracks.pos - (p0 + v * t)
            ev = tracks.vel - v
            inv = np.linalg.inv(tracks.cov)                 # per axis [p, v]
            for axis in (0, 1):
                e = np.stack((ep[:, axis], ev[:, axis]), axis=1)
                nees.append(np.einsum("ni,nij,nj->n", e, inv, e))
    nees = np.concatenate(nees)
    assert nees.mean() <= 2.0 * 1.15              # consistent or conservative, never overconfident
    assert np.mean(nees <= 13.8) >= 0.99          # chi-square(2) 99.9% point: no wild outliers
    assert tracks.valid.all() and np.all(tracks.age == 0)
    assert np.sqrt(tracks.cov[:, 0, 0]).max() < sp  # filtered positions beat one measurement
    if use_velocity:
        assert np.sqrt(tracks.cov[:, 1, 1]).max() < sv
    else:                                          # from positions alone, still far below 1-step differences
        assert np.sqrt(tracks.cov[:, 1, 1]).max() < np.sqrt(2) * sp / DT


def test_estimated_noise_recovers_the_sensing_noise():
    rng = np.random.default_rng(3)
    n, sp, sv = 60, 0.05, 0.2
    tab = table(n)
    p0, v = rng.uniform(-5, 5, (n, 2)), rng.uniform(-1, 1, (n, 2))
    tr = Tracker(TrackingOptions(noise="estimated"))
    for k in range(100):
        obs = observe(k * DT, k, p0 + v * k * DT, v, tab, rng, sp, sv, known=False)
        tr.update(obs)
    est_p, est_v = tr.stds(obs)
    assert est_p == pytest.approx(sp, rel=0.1) and est_v == pytest.approx(sv, rel=0.1)


def test_tracks_start_at_first_sight_coast_then_drop_at_the_range_edge():
    """Robot 0 stands still; robot 1 drives away at 1 m/s, leaves the 3 m range at t = 2 s and
    comes back; the obstacle 2 enters later. Coast 0.5 s."""
    tab = table(3, n_robots=2)
    tr = Tracker(TrackingOptions(coast=0.5))
    rng = np.random.default_rng(0)
    seen_at, history = {}, []
    for k in range(160):
        t = k * DT
        x1 = 1.0 + t if t < 3.5 else 1.0 + 3.5 - (t - 3.5)       # out of range for 2.0 < t < 5.0
        pos = np.array([[0.0, 0.0], [x1, 0.0], [0.0, 10.0 - t]])   # obstacle within 3 m from t = 7
        vel = np.array([[0.0, 0.0], [1.0 if t < 3.5 else -1.0, 0.0], [0.0, -1.0]])
        tracks = tr.update(observe(t, k, pos, vel, tab, rng, 0.01, 0.05, rng_range=3.0))
        history.append((t, tracks.valid.copy(), tracks.age.copy()))
        for b in range(3):
            if tracks.valid[b]:
                seen_at.setdefault(b, t)
    valid = {round(t, 3): v for t, v, _ in history}
    age = {round(t, 3): a for t, _, a in history}
    # robot 1 is sensed by robot 0 until ~2.0 s, coasts 0.5 s, then has no track
    assert valid[1.9][1] and age[1.9][1] == 0
    assert valid[2.3][1] and 0 < age[2.3][1] <= 0.5
    assert not valid[2.7][1] and not valid[4.5][1] and np.isinf(age[2.7][1])
    assert valid[5.2][1]                                           # re-acquired on its way back
    # robot 0 is only seen while robot 1 is near it (shared picture: someone else must see it)
    assert not valid[4.0][0]
    assert seen_at[2] == pytest.approx(7.0, abs=0.06)               # the obstacle: at first sight
    assert not valid[6.9][2] and valid[7.05][2]


def test_untracked_bodies_are_unknown_not_zero_noise():
    tab = table(2)
    tr = Tracker()
    obs = Observation(0.0, 0, np.array([[0.0, 0.0], [50.0, 0.0]]), np.zeros((2, 2)), tab, 3.0, 0.05, 0.2)
    tracks = tr.update(obs)
    assert not tracks.valid.any() and np.isinf(tracks.cov).all() and (tracks.vel == 0).all()


def test_tracked_velocity_is_accepted_by_every_predictor():
    tab = table(2)
    for kind in ("none", "los", "cpa", "cone", "rollout", "collision_probability"):   # the built-ins

        opts = PREDICTORS.get(kind).Options.model_validate({"velocity": "tracked"})
        assert opts.velocity == "tracked"
        if kind == "rollout":
            continue                                     # needs a simulation's world
        pred = PREDICTORS.get(kind)(opts, tab)
        pos = np.array([[-1.0, 0.0], [1.0, 0.0]])
        vel = np.array([[1.0, 0.0], [-1.0, 0.0]])
        for k in range(5):
            fc = pred.predict(Observation(k * DT, k, pos + vel * k * DT, vel, tab, None, 0.0, 0.0))
        if kind != "none":
            assert len(fc) == 1, kind                    # a head-on pair 2 m apart at 2 m/s


CLOSED = """
name: noisy_pair_loop
world: {bounds: [-6, -6, 6, 6], dt: 0.05, duration: 4}
robots:
  - {id: a, position: [-3, 0.05], heading: 0, goal: [5, 0.05], speed: 1.0, radius: 0.2, priority: 2}
  - {id: b, position: [3, -0.05], heading: 180, goal: [-5, -0.05], speed: 1.0, radius: 0.2, priority: 1}
sensing: {range: 6.0, position_noise: 0.05, velocity_noise: 0.2}
predictor: {kind: collision_probability, horizon: 2.0}
"""


@pytest.mark.parametrize("policy", ["priority", "priority_orca"])
def test_policies_act_on_tracked_states_deterministically(tmp_path, policy):
    from collision_course.scenario import load_scenario
    from collision_course.scenario.schema import PluginSpec
    from collision_course.sim.simulation import Simulation

    path = tmp_path / "loop.yaml"
    path.write_text(CLOSED + f"avoidance: {{kind: {policy}, velocity: tracked}}\n")
    sc = load_scenario(path)

    def run():
        sim = Simulation(sc).run()
        return sim, [(e["t"], e["type"]) for e in sim.events]

    sim, events = run()
    tracker = sim.policy.velocity.tracker
    assert tracker is not None and tracker.valid.all()           # both robots tracked to the end
    assert not any(kind == "contact" for _, kind in events)      # and they still avoid each other
    assert run()[1] == events
    measured = Simulation(sc, policy=PluginSpec(kind=policy)).run()
    assert measured.policy.velocity.tracker is None
