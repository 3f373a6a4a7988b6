"""`rollout` warns of exactly the contacts the passive run then has, and refuses big crowds."""
import pytest

from collision_course.errors import UserError
from collision_course.predictors import PREDICTORS
from collision_course.scenario import scenario_from_data
from collision_course.scenario.schema import PluginSpec
from collision_course.sim.simulation import Simulation
from collision_course.sim.state import Observation

H = 2.0


def crossing_doc(contact):
    """Six robots with no goals on straight, crossing courses, far from the walls."""
    robots = [
        {"id": "a", "position": [-3.0, 0.0], "heading": 0, "speed": 1.0, "radius": 0.2},
        {"id": "b", "position": [0.0, -3.0], "heading": 90, "speed": 1.0, "radius": 0.2},
        {"id": "c", "position": [3.0, 0.15], "heading": 180, "speed": 1.2, "radius": 0.25},
        {"id": "d", "position": [-2.0, 3.0], "heading": -60, "speed": 0.9, "radius": 0.2},
        {"id": "e", "position": [4.0, -4.0], "heading": 135, "speed": 1.1, "radius": 0.2},
        {"id": "f", "position": [-5.0, -5.0], "heading": 45, "speed": 0.3, "radius": 0.3},
    ]
    return {"name": "rollout_check", "world": {"bounds": [-20, -20, 20, 20], "dt": 0.1, "duration": 7,
                                               "contact": contact},
            "robots": robots, "avoidance": {"kind": "none"}, "predictor": {"kind": "none"}}


def passive_with_rollout(contact):
    sc = scenario_from_data(crossing_doc(contact))
    sim = Simulation(sc, predictor=PluginSpec(kind="none"), avoidance=PluginSpec(kind="none"))
    cls = PREDICTORS.get("rollout")
    pred = cls.build(cls.Options(horizon=H), sim.context)
    forecasts, contacts = [], []
    while not sim.finished:
        pos, vel = sim.world.state()
        fc = pred.predict(Observation(sim.t, sim.step_index, pos, vel, sim.table))
        forecasts.append((sim.t, fc))
        rec = sim.step()
        contacts += [(ev["t"], sim.table.ids.index(ev["a"]), sim.table.ids.index(ev["b"]))
                     for ev in rec.events if ev["type"] == "contact" and ev["b"] != "wall"]
    return sim, forecasts, contacts


@pytest.mark.parametrize("contact", ["ghost", "physical"])
def test_rollout_warns_of_exactly_the_passive_contacts(contact):
    sim, forecasts, contacts = passive_with_rollout(contact)
    first = {}
    for t, a, b in contacts:
        first.setdefault((min(a, b), max(a, b)), t)
    assert len(first) >= 3, "the scenario must have contacts to check"
    for t, fc in forecasts:
        due = {p: tc for p, tc in first.items() if t < tc <= t + H + 1e-9}
        warned = {(int(i), int(j)): t + float(ttc) for i, j, ttc in zip(fc.i, fc.j, fc.ttc)}
        # a pair already past its first contact may warn again (re-contact); judge only the rest
        warned = {p: tc for p, tc in warned.items() if p not in first or first[p] > t}
        assert warned.keys() == due.keys(), f"t={t:g}"
        for p, tc in due.items():
            assert warned[p] == pytest.approx(tc, abs=1e-9)


def test_rollout_refuses_more_robots_than_its_limit():
    doc = crossing_doc("ghost") | {"predictor": {"kind": "rollout", "max_robots": 5}}
    with pytest.raises(UserError, match="predictor.max_robots: .*max_robots = 5"):
        scenario_from_data(doc)                     # refused at load time: `validate` sees it
    sc = scenario_from_data(crossing_doc("ghost"))
    with pytest.raises(UserError, match="max_robots = 5"):   # and when swapped in at run time
        Simulation(sc, predictor=PluginSpec(kind="rollout", max_robots=5))


def test_rollout_in_a_run_is_built_with_the_world_and_deterministic():
    doc = crossing_doc("physical") | {"predictor": {"kind": "rollout", "horizon": 1.5}}
    a = Simulation(scenario_from_data(doc)).run()
    b = Simulation(scenario_from_data(doc)).run()
    warnings = [e for e in a.events if e["type"] == "warning"]
    assert warnings and a.events == b.events
    assert all(w["predictor"] == "rollout" for w in warnings)


def test_rollout_respects_sensing_range():
    doc = crossing_doc("ghost") | {"sensing": {"range": 0.5}}
    sc = scenario_from_data(doc)
    sim = Simulation(sc, predictor=PluginSpec(kind="none"), avoidance=PluginSpec(kind="none"))
    cls = PREDICTORS.get("rollout")
    pred = cls(cls.Options(horizon=5.0), sim.table, sim.world)
    pos, vel = sim.world.state()
    assert len(pred.predict(Observation(0.0, 0, pos, vel, sim.table))) > 0
    assert len(pred.predict(Observation(0.0, 0, pos, vel, sim.table, sensing_range=0.5))) == 0


def test_rollout_is_built_with_the_world_it_forks():
    """No attach step: the simulation builds it from its BuildContext, world included, and a
    rollout built outside is given the world at construction too."""
    sc = scenario_from_data(crossing_doc("ghost"))
    sim = Simulation(sc, predictor=PluginSpec(kind="rollout", horizon=2.0), avoidance=PluginSpec(kind="none"))
    assert sim.predictor.world is sim.world and not hasattr(sim.predictor, "attach")
    cls = PREDICTORS.get("rollout")
    with pytest.raises(TypeError):
        cls(cls.Options(), sim.table)            # the world is a required argument
