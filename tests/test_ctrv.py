"""`ctrv`: constant turn rate and velocity, against the closed form and against cpa on an arc."""
from __future__ import annotations

import math

import numpy as np
import pytest

from collision_course import Simulation
from collision_course.scenario.schema import PluginSpec
from conftest import make, scenario_dict


def _orbit(standing_at_deg: float):
    """A cart going round a 2 m circle at 1 m/s, and a robot standing on that circle."""
    a = math.radians(standing_at_deg)
    doc = scenario_dict(
        robots=[{"id": "r", "position": [2 * math.cos(a), 2 * math.sin(a)], "heading": 0, "speed": 0.0,
                 "radius": 0.25}],
        obstacles=[{"id": "cart", "position": [2.0, 0.0], "heading": 90, "speed": 1.0, "radius": 0.25,
                    "turn_rate": math.degrees(0.5)}],
        world={"bounds": [-5, -5, 5, 5], "dt": 0.1, "duration": 3.0, "contact": "ghost"})
    return make(doc)


def _first_warning(sc, kind):
    sim = Simulation(sc, predictor=PluginSpec.model_validate({"kind": kind, "horizon": 3.0}))
    for _ in range(10):
        rec = sim.step()
    fc = rec.forecast
    return fc.ttc[0] if len(fc) else None


def test_ctrv_foresees_a_contact_on_an_arc_that_cpa_misses():
    sc = _orbit(120.0)                       # 120 deg round the circle: 4.2 s of arc, off the tangent
    assert _first_warning(sc, "cpa") is None
    ttc = _first_warning(sc, "ctrv")
    # from t = 0.9 s (its tenth step) the cart has (120 deg - angle covered) of arc left, less
    # the two radii along the circle: the closed form, to a sample step and one control step
    # (the velocity observed is the one of the step before, dt * turn_rate behind the turn)
    covered = 0.9 * 0.5
    arc_left = 2 * (math.radians(120.0) - covered) - 2 * math.asin(0.25 / 2) * 2
    assert arc_left <= ttc <= arc_left + 0.1 + 0.05 + 1e-9


def test_ctrv_is_cpa_on_straight_lines():
    doc = scenario_dict()                    # two robots head-on, 6 m apart, 1 m/s each
    sim_a = Simulation(make(doc), predictor=PluginSpec.model_validate({"kind": "cpa", "horizon": 3.0}))
    sim_b = Simulation(make(doc), predictor=PluginSpec.model_validate({"kind": "ctrv", "horizon": 3.0, "step": 0.01}))
    for _ in range(12):
        a, b = sim_a.step().forecast, sim_b.step().forecast
    assert list(zip(a.i, a.j)) == list(zip(b.i, b.j))
    assert np.allclose(a.ttc, b.ttc, atol=0.011)


def test_ctrv_options_are_checked():
    from collision_course.predictors.ctrv import CTRVOptions
    with pytest.raises(ValueError):
        CTRVOptions.model_validate({"step": 0})
