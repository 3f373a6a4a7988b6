"""The 2-D lidar: ranges against an exact oracle, detection, tracking, occlusion in a run."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course.sim._lidar_kernel import Beams, Rays, beam_units, cast
from collision_course.sim.kernel_types import Capsules, Circles
from conftest import scenario_dict, write_yaml
from reference import lidar as reference

coord = st.floats(-6, 6, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 30), walls=st.integers(0, 6),
       B=st.sampled_from([1, 7, 90, 360]), fov=st.sampled_from([30.0, 180.0, 270.0, 360.0]),
       max_range=st.floats(0.5, 12.0))
def test_ranges_equal_the_exact_first_hit(seed, n, walls, B, fov, max_range):
    rng = np.random.default_rng(seed)
    cx, cy = rng.uniform(-6, 6, n), rng.uniform(-6, 6, n)
    cr = rng.uniform(0.05, 1.0, n)
    a = rng.uniform(-7, 7, (walls, 2))
    b = a + rng.uniform(-4, 4, (walls, 2))
    ra = np.where(rng.random(walls) < 0.5, 0.0, rng.uniform(0.01, 0.3, walls))
    nr = max(1, n // 2)
    heading = rng.uniform(-4, 4, nr)
    got, hits, maps = cast(Rays(cx[:nr].copy(), cy[:nr].copy(), heading, np.arange(nr, dtype=np.int64)),
                           Beams(B, math.radians(fov), max_range), Circles(cx, cy, cr),
                           Capsules(a.reshape(-1, 2), b.reshape(-1, 2), ra), max(max_range, 2.0))
    want = reference.ranges(np.column_stack((cx[:nr], cy[:nr])), heading, np.arange(nr), B, math.radians(fov), max_range,
                  cx, cy, cr, a, b, ra)
    assert np.array_equal(np.isinf(got), np.isinf(want))
    fin = np.isfinite(want)
    np.testing.assert_allclose(got[fin], want[fin], rtol=1e-9, atol=1e-9)
    # the hit code names a shape at that distance, and never the robot itself
    assert not (hits == np.arange(nr)[:, None]).any()
    assert ((hits == -1) == np.isinf(got)).all()
    walls_only = reference.ranges(np.column_stack((cx[:nr], cy[:nr])), heading, np.arange(nr), B, math.radians(fov),
                        max_range, np.empty(0), np.empty(0), np.empty(0), a, b, ra)
    # the map's range: the walls-only first hit wherever no body stands in front of it
    front = np.isfinite(walls_only) & (walls_only < want - 1e-9)
    wall_first = np.isfinite(walls_only) & ~front & (np.abs(walls_only - want) <= 1e-9)
    np.testing.assert_allclose(maps[wall_first], walls_only[wall_first], rtol=1e-9, atol=1e-9)
    assert not front.any()                                  # the first hit is never behind a wall hit
    hidden = np.isfinite(want) & ~wall_first
    assert (maps[hidden] > got[hidden] - 1e-9).all()        # behind a body: inf or beyond it


def test_beam_geometry():
    cb, sb, start, step = beam_units(4, 2 * math.pi)
    assert start == 0 and step == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(np.arctan2(sb, cb), [0, math.pi / 2, math.pi, -math.pi / 2], atol=1e-12)
    cb, sb, start, step = beam_units(3, math.pi)
    np.testing.assert_allclose(np.arctan2(sb, cb), [-math.pi / 2, 0, math.pi / 2], atol=1e-12)


def _lidar_doc(**sensing):
    robots = [{"id": "a", "position": [1.0, 5.0], "heading": 0.0, "speed": 1.0, "radius": 0.3, "goal": [9.0, 5.0]},
              {"id": "b", "position": [9.0, 5.0], "heading": 180.0, "speed": 1.0, "radius": 0.3, "goal": [1.0, 5.0]}]
    return scenario_dict(robots=robots, world={"bounds": [0, 0, 10, 10], "dt": 0.1, "duration": 2.0},
                         sensing={"model": "lidar", "beams": 360, "noise": 0.01} | sensing)


def test_detection_fits_the_circle_it_sees():
    from collision_course.scenario.loader import scenario_from_data
    from collision_course.sim.simulation import Simulation

    sim = Simulation(scenario_from_data(_lidar_doc()))
    sim.step()
    det = sim.perception.detections
    a = det.robot == 0
    assert a.sum() == 1                                     # a sees b, the walls are background
    np.testing.assert_allclose(det.centre[a][0], [9.0, 5.0], atol=max(0.05, 4 * det.sigma[a][0]))
    assert det.radius[a][0] == pytest.approx(0.3, abs=0.08)
    assert det.body[a][0] == 1


def test_a_body_behind_a_wall_has_no_track_and_no_warning():
    from collision_course.scenario.loader import scenario_from_data
    from collision_course.sim.simulation import Simulation

    doc = _lidar_doc(track_events=True)
    doc["walls"] = [{"kind": "segment", "points": [[5.0, 3.0], [5.0, 7.0]], "thickness": 0.1}]
    doc["predictor"] = {"kind": "cpa", "horizon": 5.0}
    doc["avoidance"] = {"kind": "none"}
    doc["world"]["duration"] = 1.0
    sim = Simulation(scenario_from_data(doc))
    sim.run()
    assert not len(sim.perception.keys)
    assert not [e for e in sim.events if e["type"] in ("warning", "track_start") and e.get("b") != "wall"]
    assert [e for e in sim.events if e["type"] == "warning" and e["b"] == "wall"]     # walls: from the map
    # the same run with ideal sensing sees through the wall
    doc["sensing"] = {}
    ideal = Simulation(scenario_from_data(doc)).run()
    assert [e for e in ideal.events if e["type"] == "warning" and e["b"] != "wall"]


def test_lidar_run_is_deterministic_and_tracks_start_once():
    from collision_course.scenario.loader import scenario_from_data
    from collision_course.sim.simulation import Simulation

    runs = [Simulation(scenario_from_data(_lidar_doc(track_events=True))).run() for _ in range(2)]
    assert runs[0].events == runs[1].events
    starts = [e for e in runs[0].events if e["type"] == "track_start"]
    assert {(e["robot"], e["body"]) for e in starts} == {("a", "b"), ("b", "a")}
    assert len(starts) == 2
    quiet = Simulation(scenario_from_data(_lidar_doc())).run()
    assert not [e for e in quiet.events if e["type"].startswith("track_")]     # opt-in


def test_tracked_velocity_converges():
    from collision_course.scenario.loader import scenario_from_data
    from collision_course.sim.simulation import Simulation

    doc = _lidar_doc()
    doc["avoidance"] = {"kind": "none"}
    doc["world"]["contact"] = "ghost"
    sim = Simulation(scenario_from_data(doc))
    for _ in range(15):
        sim.step()
    tr = sim.perception
    assert tr.kvalid.all()
    np.testing.assert_allclose(tr.kvel[1], [-1.0, 0.0], atol=0.25)
    np.testing.assert_allclose(tr.kvel[0], [1.0, 0.0], atol=0.25)


def test_lidar_fields_need_model_lidar(tmp_path, cli):

    path = write_yaml(tmp_path, scenario_dict(sensing={"beams": 90}))
    code, _, err = cli("validate", str(path))
    assert code == 2
    assert "sensing.beams" in err and "model: lidar" in err and "Traceback" not in err


BLIND = {"name": "blind", "seed": 0, "world": {"bounds": [-9, -9, 9, 9], "dt": 0.1, "duration": 7.0},
         "generate": {"kind": "blind_corner", "distance": 6.0, "speed": 1.0, "robot_radius": 0.25},
         "sensing": {"model": "lidar", "beams": 180, "range": 8.0},
         "predictor": {"kind": "cpa", "horizon": 3.0}, "avoidance": {"kind": "none"}}


def test_measure_reports_what_the_corner_hid(tmp_path):
    from collision_course.study.measure import measure, parse_predictors
    path = write_yaml(tmp_path, BLIND)
    report, _ = measure(path, parse_predictors("cpa"), [3.0, 5.0], sensings=["ideal", "lidar"])
    res = {(r["predictor"], r["horizon"]): r for r in report["results"]}
    ideal, lidar = res[("cpa@ideal", 5.0)], res[("cpa@lidar", 5.0)]
    (ci,), (cl,) = ideal["contacts_seen"], lidar["contacts_seen"]
    assert ci["t"] == cl["t"]                                # the same run, the same contact
    assert cl["visible"] > ci["visible"] + 2.0               # the corner hid each from the other
    assert cl["lead"] < ci["lead"]                           # so the warning came later
    assert cl["lead"] <= cl["seen_for"] + 1e-9               # never before it could be seen
    assert cl["visible_lead"] == pytest.approx(cl["first_warning"] - cl["visible"])
    assert lidar["recall_at_lead"]["2"] == 0.0 and ideal["recall_at_lead"]["2"] == 1.0
    curve = next(c for c in report["curves"] if c["predictor"] == "cpa@lidar" and c["parameter"] == "horizon")
    assert all("recall_at_lead" in p for p in curve["points"])


def test_blind_corner_and_parked_generators_are_valid():
    from collision_course.scenario.loader import scenario_from_data

    sc = scenario_from_data(BLIND)
    assert [w.id for w in sc.walls] == ["inside_corner", "west_arm_north", "south_arm_east"]
    assert [r.heading for r in sc.robots] == [0.0, 90.0]
    doc = dict(BLIND, generate={"kind": "parked"})
    sc = scenario_from_data(doc)
    assert [o.id for o in sc.obstacles] == ["parked"] and sc.obstacles[0].speed == 0.0


def test_scan_is_drawn_only_when_asked_and_ends_at_the_returns(tmp_path, cli):
    from collision_course.render.canvas import RecordingCanvas
    from collision_course.render.draw import Layers, draw_frame
    from collision_course.render.scene import Facts, History
    from collision_course.render.style import Style
    from collision_course.scenario.loader import scenario_from_data
    from collision_course.sim.simulation import Simulation

    style = Style()
    sim = Simulation(scenario_from_data(_lidar_doc()))
    history = History(Facts.from_sim(sim), style)
    record = sim.step()
    history.observe(record)
    plain, shown = RecordingCanvas(400, 400), RecordingCanvas(400, 400)
    draw_frame(plain, history.frame(sim, record))
    frame = history.frame(sim, record, "a")
    draw_frame(shown, frame, layers=Layers(scan="a"))
    assert not plain.of_kind("line", style.scan_ray) and not plain.of_kind("circle", style.track)
    assert len(shown.of_kind("line", style.scan_ray)) == 360            # one ray a beam
    assert len(shown.of_kind("circle", style.scan_hit)) == int(frame.sensor.hit.sum())
    assert len(shown.of_kind("circle", style.track)) == 1                # a tracks b
    np.testing.assert_allclose(frame.sensor.track_pos[0], [9.0, 5.0], atol=0.1)
    # the option is checked before anything runs
    path = write_yaml(tmp_path, scenario_dict())
    code, _, err = cli("run", path, "--out", tmp_path / "o", "--gif", tmp_path / "g.gif", "--show-scan", "a")
    assert code == 2 and "model: lidar" in err
    code, _, err = cli("run", path, "--out", tmp_path / "o", "--gif", tmp_path / "g.gif", "--show-scan", "zz")
    assert code == 2 and "no robot" in err


def test_scan_observation_in_the_learning_environments():
    import warnings

    import gymnasium as gym
    from gymnasium.utils.env_checker import check_env
    from pettingzoo.test import parallel_api_test

    import collision_course.envs  # noqa: F401  (registers CollisionCourse-v0)
    from collision_course.envs.gym_env import CollisionCourseEnv
    from collision_course.envs.pettingzoo_env import CollisionCourseParallelEnv
    from collision_course.scenario.loader import scenario_from_data

    sc = scenario_from_data(_lidar_doc(beams=90))
    env = CollisionCourseEnv(sc, observation="scan")
    assert env.observation_space.shape == (3 + 90,)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        made = gym.make("CollisionCourse-v0", scenario=sc, observation="scan", render_mode="rgb_array")
        check_env(made.unwrapped, skip_render_check=False)
    obs, _ = env.reset(seed=3)
    # beam 0 points along the ego's heading (east): b, 8 m ahead, radius 0.3, is 7.7 m away
    assert obs[3] == pytest.approx(7.7, abs=0.05)
    assert (obs[3:] <= 8.0).all() and (obs[3:] > 0).all()
    again, _ = CollisionCourseEnv(sc, observation="scan").reset(seed=3)
    assert np.array_equal(obs, again)
    penv = CollisionCourseParallelEnv(sc, observation="scan")
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        parallel_api_test(penv, num_cycles=20)
    pobs, _ = penv.reset(seed=3)
    np.testing.assert_array_equal(pobs["a"], obs)
    with pytest.raises(ValueError, match="observation"):
        CollisionCourseEnv(sc, observation="pixels")
