"""The thesis's LOS conditions (Figures 3-6) and the CPA predictor on known cases."""
from __future__ import annotations

import math

import numpy as np
import pytest

from collision_course.predictors import PREDICTORS
from collision_course.sim.state import BodyTable, Observation
from conftest import make, scenario_dict

R = 0.4  # two robots of radius 0.2


def predictor(kind="los", **opts):
    sc = make(scenario_dict(predictor={"kind": kind, **opts}))
    table = BodyTable.from_scenario(sc)
    cls = PREDICTORS.get(kind)
    return cls(cls.Options.model_validate(opts), table), table


def observe(pred, table, samples, dt=0.1):
    """Feed successive (pos_a, pos_b) samples; return the last forecast."""
    fc = None
    for k, (pa, pb) in enumerate(samples):
        pos = np.array([pa, pb], dtype=float)
        obs = Observation(k * dt, k, pos, np.zeros((2, 2)), table)
        fc = pred.predict(obs)
    return fc


def test_constant_los_closing_warns():          # Figure 4
    pred, table = predictor(horizon=10.0)
    fc = observe(pred, table, [((0, 0), (5, 5)), ((0.1, 0.1), (4.9, 4.9))])
    assert len(fc) == 1
    D = math.dist((0.1, 0.1), (4.9, 4.9))
    rate = (math.dist((0, 0), (5, 5)) - D) / 0.1
    assert fc.ttc[0] == pytest.approx((D - R) / rate)


def test_constant_los_opening_does_not_warn():  # Figure 3
    pred, table = predictor(horizon=100.0)
    fc = observe(pred, table, [((0, 0), (5, 5)), ((-0.1, -0.1), (5.1, 5.1))])
    assert len(fc) == 0


@pytest.mark.parametrize("sign", [1, -1])       # Figures 5 and 6
def test_los_drifting_within_E_warns(sign):
    pred, table = predictor(horizon=100.0)
    D0 = 5.0
    E = math.asin(R / D0)
    lam = sign * 0.8 * E                          # within the window
    D1 = 4.8
    fc = observe(pred, table, [((0, 0), (D0, 0)), ((0, 0), (D1 * math.cos(lam), D1 * math.sin(lam)))])
    assert len(fc) == 1


def test_los_drifting_beyond_E_does_not_warn():
    pred, table = predictor(horizon=100.0)
    E = math.asin(R / 5.0)
    lam = 1.2 * E
    fc = observe(pred, table, [((0, 0), (5, 0)), ((0, 0), (4.8 * math.cos(lam), 4.8 * math.sin(lam)))])
    assert len(fc) == 0


def test_los_angle_wraps_at_pi():
    """An LOS near 180 degrees that crosses -180 is a small change, not 2 pi."""
    pred, table = predictor(horizon=100.0)
    fc = observe(pred, table, [((0, 0), (-5, 0.01)), ((0, 0), (-4.8, -0.01))])
    assert len(fc) == 1


def test_los_overlap_is_ttc_zero_and_needs_no_history():
    pred, table = predictor()
    fc = observe(pred, table, [((0, 0), (0.3, 0))])
    assert len(fc) == 1 and fc.ttc[0] == 0.0


def test_los_horizon_limits_warnings():
    pred, table = predictor(horizon=1.0)
    fc = observe(pred, table, [((0, 0), (8, 0)), ((0, 0), (7.9, 0))])   # ttc ~ 75 s
    assert len(fc) == 0


def test_cpa_warns_within_horizon_only():
    pred, table = predictor("cpa", horizon=2.0)
    vel = np.array([[1.0, 0], [-1.0, 0]])
    near = Observation(0.0, 0, np.array([[-1.0, 0], [1.0, 0]]), vel, table)
    far = Observation(0.0, 0, np.array([[-5.0, 0], [5.0, 0]]), vel, table)
    fc = pred.predict(near)
    assert len(fc) == 1 and fc.ttc[0] == pytest.approx((2.0 - R) / 2.0)
    assert len(pred.predict(far)) == 0


def test_cpa_ignores_parallel_and_opening():
    pred, table = predictor("cpa", horizon=50.0)
    pos = np.array([[0.0, 0], [0.0, 1.0]])
    assert len(pred.predict(Observation(0, 0, pos, np.array([[1.0, 0], [1.0, 0]]), table))) == 0
    assert len(pred.predict(Observation(0, 0, pos, np.array([[0, -1.0], [0, 1.0]]), table))) == 0
