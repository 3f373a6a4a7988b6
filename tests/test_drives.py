"""Drives (sim/kinematics.py): the schema, the laws each model keeps, and the body's angle."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course import Simulation
from collision_course.errors import ScenarioError
from collision_course.scenario.schema import robot_drive
from collision_course.sim.kinematics import Kinematics
from collision_course.sim.types import Command
from conftest import make, scenario_dict, write_yaml

DIFF = {"model": "diff_drive", "track_width": 0.35, "max_wheel_speed": 1.2, "max_wheel_accel": 1.5}
CAR = {"model": "ackermann", "wheelbase": 0.5, "max_steer": 35.0, "max_steer_rate": 90.0, "max_accel": 1.0}


def _robots(drive, n=3):
    return [{"id": f"r{k}", "position": [-6.0 + 3 * k, 0.0], "heading": 30.0 * k, "speed": 1.0,
             "radius": 0.25, "goal": [6.0 - 3 * k, 4.0], "drive": drive} for k in range(n)]


def _commands(draw_n):
    return st.lists(st.tuples(st.floats(-math.pi, math.pi), st.floats(0.0, 2.0), st.booleans()),
                    min_size=draw_n, max_size=draw_n)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-4.0, 4.0), st.floats(0.0, 2.5), st.booleans()), min_size=1, max_size=40))
def test_diff_drive_never_exceeds_its_wheel_speed_or_acceleration(cmds):
    kin = Kinematics(make(scenario_dict(robots=_robots(DIFF, 2))))
    dt = 0.1
    prev = kin.wheels.copy()
    for heading, speed, braked in cmds:
        out = kin.limit(Command(np.array([heading, -heading]), np.array([speed, speed / 2])),
                        np.array([braked, False]), dt)
        w = kin.wheels
        assert np.all(np.abs(w) <= 1.2 + 1e-12)
        assert np.all(np.abs(w - prev) <= 1.5 * dt + 1e-12)
        # what the robot flies is what its wheels give
        assert out.speed == pytest.approx((w[:, 0] + w[:, 1]) / 2)
        assert kin.turn == pytest.approx((w[:, 1] - w[:, 0]) / 0.35)
        prev = w.copy()


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-4.0, 4.0), st.floats(0.0, 2.5), st.booleans()), min_size=1, max_size=40),
       st.booleans())
def test_a_car_never_turns_tighter_than_its_steering_allows(cmds, reverse):
    kin = Kinematics(make(scenario_dict(robots=_robots(dict(CAR, reverse=reverse), 2))))
    dt, kmax = 0.1, math.tan(math.radians(35.0)) / 0.5
    steer, speed = kin.steer.copy(), kin.speed.copy()
    for heading, sp, braked in cmds:
        kin.limit(Command(np.array([heading, heading + 2]), np.array([sp, sp])), np.array([braked, False]), dt)
        # curvature |W / v| <= tan(max_steer) / wheelbase, so a car does not turn standing
        assert np.all(np.abs(kin.turn) <= kmax * np.abs(kin.speed) * (1 + 1e-12))
        assert np.all(np.abs(kin.steer - steer) <= math.radians(90.0) * dt + 1e-12)
        assert np.all(np.abs(kin.speed - speed) <= 1.0 * dt + 1e-12)
        if not reverse:
            assert np.all(kin.speed >= 0.0)
        steer, speed = kin.steer.copy(), kin.speed.copy()


def test_omni_robots_get_their_command_unchanged():
    kin = Kinematics(make(scenario_dict()))
    assert not kin.active
    cmd = Command(np.array([0.3, 1.0]), np.array([1.0, 0.5]))
    assert kin.limit(cmd, np.zeros(2, bool), 0.1) is cmd


def test_the_unicycle_shorthand_and_the_drive_are_one_model():
    a = make(scenario_dict(robots=[dict(_robots(None, 1)[0], drive=None) | {"max_turn_rate": 90.0, "max_accel": 1.0}]))
    b = make(scenario_dict(robots=_robots({"model": "unicycle", "max_turn_rate": 90.0, "max_accel": 1.0}, 1)))
    da, db = robot_drive(a.robots[0], a.world), robot_drive(b.robots[0], b.world)
    assert da == db
    ka, kb = Kinematics(a), Kinematics(b)
    for _ in range(5):
        cmd = Command(np.array([2.0]), np.array([1.5]))
        assert ka.limit(cmd, np.zeros(1, bool), 0.1).heading == kb.limit(cmd, np.zeros(1, bool), 0.1).heading


def test_world_drive_is_every_robots_default_and_a_robot_may_override_it():
    doc = scenario_dict(world={"bounds": [-10, -10, 10, 10], "dt": 0.1, "duration": 1.0, "drive": DIFF},
                        robots=[dict(r, drive=None) for r in _robots(None, 2)])
    for r in doc["robots"]:
        r.pop("drive")
    doc["robots"][1]["drive"] = CAR
    sc = make(doc)
    assert [robot_drive(r, sc.world).model for r in sc.robots] == ["diff_drive", "ackermann"]


@pytest.mark.parametrize("drive", [DIFF, CAR, {"model": "unicycle", "max_turn_rate": 90.0, "max_accel": 1.0}])
@pytest.mark.filterwarnings("ignore::collision_course.policies.base.DriveWarning")   # priority's, tested below
def test_the_body_angle_is_the_heading_and_the_velocity_the_drives(drive):
    sim = Simulation(make(scenario_dict(robots=_robots(drive, 3), avoidance={"kind": "priority"})))
    for _ in range(15):
        rec = sim.step()
    angles = sim.world.angles()[: sim.nr]
    assert np.allclose(np.cos(angles), np.cos(sim.kinematics.heading))
    assert np.allclose(np.sin(angles), np.sin(sim.kinematics.heading))
    _, vel = sim.world.state()
    # the servo tracks the drive's velocity (within its lag): along the heading, at the drive's speed
    along = np.column_stack((np.cos(sim.kinematics.heading), np.sin(sim.kinematics.heading)))
    assert np.allclose(vel[: sim.nr], sim.kinematics.speed[:, None] * along, atol=1e-6)
    assert rec.heading[: sim.nr] == pytest.approx(sim.kinematics.heading)


@pytest.mark.parametrize("drive", [DIFF, CAR])
def test_every_drive_gets_home_on_an_open_floor(drive):
    sim = Simulation(make(scenario_dict(robots=_robots(drive, 3), world={"bounds": [-10, -10, 10, 10], "dt": 0.1,
                                                                          "duration": 25.0}))).run()
    assert sim.done.all()


@pytest.mark.parametrize("bad, path, words", [
    ({"drive": {"model": "rocket"}}, "robots[0].drive", "does not match"),
    ({"drive": dict(CAR, max_steer=95.0)}, "robots[0].drive.max_steer", "less than or equal to 89"),
    ({"drive": {k: v for k, v in DIFF.items() if k != "track_width"}}, "robots[0].drive.track_width", "required"),
    ({"drive": dict(DIFF, max_wheel_speed=0.5)}, "robots[0].drive.max_wheel_speed", "more than its drive reaches"),
    ({"drive": DIFF, "max_turn_rate": 90.0}, "robots[0].max_turn_rate", "shorthand"),
    ({"drive": dict(CAR, reverse="yes")}, "robots[0].drive.reverse", "bool"),
    ({"drive": dict(DIFF, reverse=1)}, "robots[0].drive.reverse", "bool"),
])
def test_bad_drives_name_their_field(tmp_path, bad, path, words):
    from collision_course import load_scenario
    doc = scenario_dict()
    doc["robots"][0].update(bad)
    with pytest.raises(ScenarioError) as err:
        load_scenario(write_yaml(tmp_path, doc))
    assert err.value.path == path and words in str(err.value)


def test_the_json_schema_knows_the_drives():
    from collision_course.cli.schema import scenario_schema
    text = str(scenario_schema())
    for name in ("diff_drive", "ackermann", "unicycle", "max_wheel_accel", "max_steer_rate", "reverse"):
        assert name in text


def _swap(drive, n=8, ring=3.0, duration=25.0):
    robots = []
    for k in range(n):
        a = 2 * math.pi * k / n + 0.1
        p = [ring * math.cos(a), ring * math.sin(a)]
        robots.append({"id": f"r{k}", "position": p, "heading": math.degrees(a + math.pi), "speed": 1.0,
                       "radius": 0.25, "goal": [-p[0], -p[1]], "priority": 1 + k % 2})
    b = ring + 2
    return scenario_dict(world={"bounds": [-b, -b, b, b], "dt": 0.1, "duration": duration, "drive": drive},
                         robots=robots, avoidance={"kind": "priority_orca"})


@pytest.mark.parametrize("drive", [DIFF, {"model": "unicycle", "max_turn_rate": 90.0, "max_accel": 1.0}])
def test_priority_orca_keeps_a_driven_swap_apart_and_gets_everyone_home(drive):
    sim = Simulation(make(_swap(drive))).run()
    assert not [e for e in sim.events if e["type"] == "contact"]
    assert sim.done.all()


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.floats(-4.0, 4.0), st.floats(-2.0, 2.0)), min_size=1, max_size=12),
       st.sampled_from(["unicycle", "diff_drive", "ackermann"]))
def test_a_velocity_planned_within_the_next_steps_reach_is_what_the_robot_flies(cmds, model):
    """The reach's half-planes (priority_orca.reach_set) hold the velocity the drive then takes,
    forward or, told a negative speed, backward (a diff drive backs up; the others stand)."""
    from collision_course.policies.priority_orca import reach_set
    drive = {"unicycle": {"model": "unicycle", "max_turn_rate": 90.0, "max_accel": 1.0},
             "diff_drive": DIFF, "ackermann": CAR}[model]
    kin = Kinematics(make(scenario_dict(robots=_robots(drive, 1))))
    for heading, speed in cmds:
        kin.limit(Command(np.array([heading]), np.array([speed])), np.zeros(1, bool), 0.1)
    r = reach_set(kin.reach(0.1), np.array([[1.0, 0.0]]), None, np.array([speed < 0]))
    out = kin.limit(Command(np.array([heading]), np.array([speed])), np.zeros(1, bool), 0.1)
    v = out.velocity[0]
    assert np.all(r.n @ v >= r.b - 1e-9)
    assert np.hypot(*v) <= r.speed_hi[0] + 1e-9


@pytest.mark.parametrize("policy", ["priority", "orca"])
def test_holonomic_policies_say_that_the_drive_clips_them(policy):
    from collision_course.policies.base import DriveWarning
    with pytest.warns(DriveWarning, match="plans as if robots were omni"):
        Simulation(make(dict(_swap(DIFF), avoidance={"kind": policy})))


def test_the_cli_says_the_drive_warning_in_one_line(tmp_path):
    """Outside pytest's filters, as a user sees it: the CLI's own one-line warning, no source line."""
    import subprocess
    import sys

    doc = scenario_dict(robots=_robots({"model": "unicycle", "max_turn_rate": 90.0, "max_accel": 1.0}, 2),
                        avoidance={"kind": "priority"}, world={"bounds": [-10, -10, 10, 10], "dt": 0.1, "duration": 1.0})
    path = tmp_path / "s.yaml"
    path.write_text(__import__("yaml").safe_dump(doc))
    done = subprocess.run([sys.executable, "-m", "collision_course", "run", str(path), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    lines = [line for line in done.stderr.splitlines() if "plans as if robots were omni" in line]
    assert len(lines) == 1 and lines[0].startswith("collision-course: warning: avoidance priority")
    assert "base.py" not in done.stderr


def test_a_drive_may_start_at_rest():
    """`start: rest`: the body stands at t = 0 and speeds up within the drive's limit."""
    uni = {"model": "unicycle", "max_turn_rate": 90.0, "max_accel": 1.0}
    robots = _robots(dict(uni, start="rest"), 1) + [dict(_robots(uni, 2)[1], id="m")]
    sim = Simulation(make(scenario_dict(robots=robots, world={"bounds": [-10, -10, 10, 10], "dt": 0.1,
                                                              "duration": 1.0})))
    v0 = np.hypot(*sim.world.state()[1].T)
    assert v0[0] == 0.0 and v0[1] == pytest.approx(1.0)
    record = sim.step()
    assert 0.0 < np.hypot(*record.command.velocity[0]) <= 1.0 * 0.1 + 1e-9


def parked_in_the_way(brake_guard: bool) -> dict:
    """A unicycle at 1.2 m/s, priority 2, bound through the goal of a unicycle parked on it
    (priority 1, at rest, facing it)."""
    uni = {"model": "unicycle", "max_turn_rate": 90.0, "max_accel": 1.0}
    robots = [{"id": "a", "position": [-4.0, 0.0], "heading": 0.0, "speed": 1.2, "radius": 0.25,
               "goal": [4.0, 0.0], "priority": 2.0, "drive": uni},
              {"id": "b", "position": [0.0, 0.0], "heading": 180.0, "speed": 0.5, "radius": 0.25,
               "goal": [0.0, 0.0], "priority": 1.0, "drive": dict(uni, start="rest")}]
    return scenario_dict(world={"bounds": [-6, -6, 6, 6], "dt": 0.1, "duration": 12.0}, robots=robots,
                         avoidance={"kind": "priority_orca", "brake_guard": brake_guard})


@pytest.mark.parametrize("guard, floor", [(False, 1.0), (True, 1.0), (True, None)])
def test_a_driven_robot_does_not_rely_on_a_parked_robot_that_cannot_clear_in_time(guard, floor, monkeypatch):
    """A parked unicycle facing an oncoming higher-priority one must turn before it can step
    aside. Without the brake guard (and with the last round's horizon floor of one braking
    time) the oncoming robot counts on it until it has no room, then brakes too late (contact
    at t = 3.1 s); with the guard, it keeps out of its braking distance of where the parked one
    would stop, and both are home (policies/drive_guard.py). The default floor, twice the
    braking time, also saves this scene on its own, and so does a parked robot's turn to where
    it has room (PriorityORCA._command), which the old rules are run without; the guard is what
    covers the rooms."""
    from collision_course.policies import priority_orca as po
    if floor is not None:
        monkeypatch.setattr(po, "BRAKE_HORIZON", floor)
    if not guard:
        command = po.PriorityORCA._command
        monkeypatch.setattr(po.PriorityORCA, "_command",
                            lambda self, step, v, pref, face=None, turn=None, drive=None, back=None: command(self, step, v, pref, face))
    sim = Simulation(make(parked_in_the_way(guard))).run()
    contacts = [e for e in sim.events if e["type"] == "contact"]
    if guard:
        assert not contacts and sim.done.all()
    else:
        assert contacts                        # the old rule: the case the guard is for


@pytest.mark.parametrize("old", [True, False])
def test_a_held_pair_plans_within_the_next_steps_reach(old, monkeypatch):
    """Two unicycles standing 0.05 m apart (a dense room's start), the one with the higher
    priority facing 55 deg off where it is told to go. Held at the gap it has, the pair has no
    room for a tracking error: planning within the trackable set (the old rule), it speeds up
    along its heading and touches at t = 0.3 s; within the next step's reach, it keeps the gap
    (priority_orca.ReachSet.rows). At eps 0.1 m, where it was seen (the unicycle's default is
    0.05 m now, whose smaller trackable set the old rule survives here)."""
    from collision_course.policies import priority_orca as po
    if old:
        monkeypatch.setattr(po.ReachSet, "rows", lambda self, tight: (self.owner, self.n, self.b, self.speed_hi))
    uni = {"model": "unicycle", "max_turn_rate": 90.0, "max_accel": 1.0, "start": "rest"}
    robots = [{"id": "a", "position": [0.45, 0.31], "heading": 142.0, "speed": 1.0, "radius": 0.25,
               "goal": [5.2, 3.5], "priority": 2.0, "drive": uni},
              {"id": "b", "position": [0.0, 0.0], "heading": 36.0, "speed": 0.9, "radius": 0.25,
               "goal": [6.4, 11.3], "priority": 1.0, "drive": uni}]
    doc = scenario_dict(world={"bounds": [-8, -8, 8, 14], "dt": 0.1, "duration": 16.0}, robots=robots,
                        avoidance={"kind": "priority_orca", "drive_margin": 0.1})
    sim = Simulation(make(doc)).run()
    contacts = [e for e in sim.events if e["type"] == "contact"]
    assert bool(contacts) == old
    assert sim.done.all()


@pytest.mark.parametrize("drive", [{"model": "unicycle", "max_turn_rate": 90.0, "max_accel": 1.0}, DIFF])
@pytest.mark.parametrize("rho", [0.3, 0.6, 1.0])
def test_arc_speed_is_the_fastest_a_drive_follows_a_circle(drive, rho):
    """Kinematics.arc_speed(rho): at that speed the drive's turn keeps up with a circle of
    radius rho; 10 % faster it cannot (priority_orca caps preferred speeds with it so that a
    robot never orbits a goal inside its turning circle)."""
    for scale, keeps_up in ((1.0, True), (1.1, False)):
        robots = [dict(_robots(drive, 1)[0], heading=0.0, speed=1.0)]
        kin = Kinematics(make(scenario_dict(robots=robots)))
        v = float(kin.arc_speed(np.array([rho]))[0]) * scale
        ahead = np.pi / 6                        # told to turn 30 deg: full speed, full turn
        for _ in range(40):                      # reach speed and steady turning first
            out = kin.limit(Command(kin.heading + ahead, np.array([v])), np.zeros(1, bool), 0.1)
        before = kin.heading.copy()
        out = kin.limit(Command(kin.heading + ahead, np.array([v])), np.zeros(1, bool), 0.1)
        turned = float((out.heading - before)[0])
        assert out.speed[0] == pytest.approx(v, rel=1e-6)
        assert (turned >= v / rho * 0.1 * (1 - 1e-6)) == keeps_up


def _fastest_along(rows, u, frac):
    """The speed `frac` of the way from the slowest to the fastest the set admits along u, or
    None where the ray misses the set."""
    lo, hi = 0.0, float(rows.speed_hi[0])
    for n, b in zip(rows.n, rows.b):
        if n @ u < 0:
            hi = min(hi, b / (n @ u))
        elif n @ u > 0:
            lo = max(lo, b / (n @ u))
    if hi <= 1e-9 or lo > hi + 1e-9:
        return None
    return lo + frac * (hi - lo)


def _worst_miss(kin, phi, speed, steps=30):
    """How far (m) the robot of `kin` strays over `steps` control steps from the point that
    flies `speed` at phi deg, when it is told that velocity at every step."""
    u = np.array([math.cos(math.radians(phi)), math.sin(math.radians(phi))])
    pos, worst = np.zeros(2), 0.0
    for k in range(steps):
        out = kin.limit(Command(np.array([math.radians(phi)]), np.array([speed])), np.zeros(1, bool), 0.1)
        pos = pos + out.velocity[0] * 0.1
        worst = max(worst, float(np.hypot(*(pos - speed * u * 0.1 * (k + 1)))))
    return worst


@pytest.mark.parametrize("phi", [45.0, 90.0, 135.0, 180.0])
def test_a_standing_diff_drive_tracks_its_trackable_set_within_eps(phi, eps=0.1):
    """The fastest velocity phi deg off a standing diff drive's heading that its trackable set
    (eps 0.1 m) admits is flown within eps. Counting on the wheels' peak turn rate (2
    max_wheel_speed / track_width) from standing, the set admitted 0.15 m/s at 135 deg, which
    the robot, turning on the spot first, missed by 0.12 m (Kinematics.trackable)."""
    from collision_course.policies.priority_orca import reach_set
    robots = [dict(_robots(dict(DIFF, start="rest"), 1)[0], heading=0.0)]
    kin = Kinematics(make(scenario_dict(robots=robots)))
    u = np.array([math.cos(math.radians(phi)), math.sin(math.radians(phi))])
    rows = reach_set(kin.trackable(0.1, eps), u[None, :], None, np.zeros(1, bool))
    speed = _fastest_along(rows, u, 1.0)
    worst = _worst_miss(kin, phi, speed)
    assert worst <= eps


def test_a_standing_driven_robot_keeps_the_turn_it_began():
    """Where a standing diff drive finds room changes from step to step; it keeps turning to
    the first direction until it faces it (or TURN_HOLD has passed), instead of chasing each
    new one on the spot (PriorityORCA._standing_face)."""
    from types import SimpleNamespace

    from collision_course.policies import priority_orca as po
    sim = Simulation(make(scenario_dict(robots=_robots(dict(DIFF, start="rest"), 1),
                                        avoidance={"kind": "priority_orca"})))
    pol = sim._policy
    drive = SimpleNamespace(heading=np.zeros(1))
    ctx, step = SimpleNamespace(drive=drive), SimpleNamespace(dt=0.1)
    reach = SimpleNamespace(driven=np.ones(1, bool), back=np.zeros(1, bool))
    pref = Command(np.zeros(1), np.ones(1))
    faces = []
    for k in range(int(po.TURN_HOLD / 0.1) + 2):
        pol.room = np.array([[0.0, 0.3 if k % 2 == 0 else -0.3]])     # left, right, left, ...
        faces.append(float(pol._standing_face(step, ctx, reach, np.zeros((1, 2)), np.ones((1, 2)), pref)[0][0]))
    hold = int(po.TURN_HOLD / 0.1)
    assert faces[:hold] == pytest.approx([math.pi / 2] * hold)
    assert faces[hold + 1] == pytest.approx(-math.pi / 2)          # the hold has run out
    drive.heading = np.array([-math.pi / 2 + 0.05])                  # faces it: the turn is made
    pol.room = np.array([[0.0, 0.3]])
    again = [float(pol._standing_face(step, ctx, reach, np.zeros((1, 2)), np.ones((1, 2)), pref)[0][0])
             for _ in range(2)]
    assert again == pytest.approx([-math.pi / 2, math.pi / 2])        # then it takes the new room


def test_a_driven_robots_horizon_stays_above_twice_its_braking_time():
    """The halving retries never take a driven robot's horizon below BRAKE_HORIZON times the
    time it needs to brake to a stop: a robot that runs out of room and brakes must not do so
    with a horizon that only held for constant velocities (PriorityORCA._solve)."""
    from collision_course.policies import priority_orca as po
    sim = Simulation(make(_swap(DIFF, n=8, ring=1.6, duration=6.0)))
    pol, kin, seen = sim._policy, sim.kinematics, 0
    for _ in range(40):
        speed = np.abs(kin.speed).copy()
        sim.step()
        floor = np.minimum(np.maximum(0.1, po.BRAKE_HORIZON * np.minimum(speed + 0.15, 1.2) / 1.5), 3.0)
        going = ~pol.stopped & ~sim.done
        seen += int((going & (pol.tau < 3.0)).sum())
        assert np.all(pol.tau[going] >= floor[going] - 1e-9)
    assert seen                                  # horizons were halved: the floor was tested


def test_the_arc_speed_cap_divides_only_where_it_binds():
    """A standing driven robot (preferred speed 0) with a finite arc cap made priority_orca
    divide by the 1e-300 floor and overflow (a RuntimeWarning on the CLI, a unicycle queue at a
    door at 3.8 s); the suite turns such warnings into errors."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
    import avoidance_matrix as am
    from collision_course import Simulation
    from conftest import make
    doc = next(d for d in am.bottleneck_families() if d["name"] == "door_2d")
    doc = am.with_drive(dict(doc, seed=200, avoidance={"kind": "priority_orca"}), "unicycle")
    doc["world"] = dict(doc["world"], duration=4.0)
    Simulation(make(doc)).run()


UNI = {"model": "unicycle", "max_turn_rate": 90.0, "max_accel": 1.0}


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-math.pi, math.pi), st.floats(0.0, 1.2)), min_size=1, max_size=10),
       st.floats(-math.pi, math.pi), st.floats(0.01, 1.2))
def test_a_unicycle_never_flies_away_from_the_velocity_it_is_told(cmds, phi, speed):
    """priority_orca's unicycle speed is the told velocity's share along the heading it will
    have after this step's turn (PriorityORCA._drive_speed): it never flies away from the
    velocity it was told but while it brakes (at the full told speed, a unicycle told a velocity
    behind it drove away from it at every step: a parked robot pushed past its goal,
    crossing4), and a velocity within the next step's reach it flies exactly."""
    from types import SimpleNamespace

    from collision_course.policies.priority_orca import PriorityORCA
    kin = Kinematics(make(scenario_dict(robots=_robots(UNI, 1))))
    for heading, s in cmds:
        kin.limit(Command(np.array([heading]), np.array([s])), np.zeros(1, bool), 0.1)
    h = kin.heading[0] + phi
    told = speed * np.array([[math.cos(h), math.sin(h)]])
    cmd = Command.from_velocity(told, kin.heading.copy())
    cmd.speed = PriorityORCA._drive_speed(SimpleNamespace(dt=0.1), kin, told, cmd)
    before = float(kin.speed[0])
    inside = abs(phi) <= math.radians(9.0) and abs(speed - before) <= 0.1
    flown = kin.limit(cmd, np.zeros(1, bool), 0.1).velocity[0]
    # away from it only while braking as hard as it can (a unicycle stops within its max_accel)
    assert flown @ told[0] >= -1e-12 or np.hypot(*flown) == pytest.approx(max(before - 0.1, 0.0))
    if inside:
        assert flown == pytest.approx(told[0], abs=1e-9)


def test_a_parked_unicycle_turns_to_where_it_has_room(monkeypatch):
    """The scene of the brake guard's test without the guard (and at the last round's horizon
    floor): a parked unicycle facing an oncoming higher-priority robot is told a velocity to
    its side, which it must turn to before it can fly it. It used to keep its heading as every
    parked robot did, fly the told speed along it, and be hit at t = 3.1 s; now a parked driven
    robot turns to where it has room as one on its way does (PriorityORCA._command), and both
    are home with no contact."""
    from collision_course.policies import priority_orca as po
    monkeypatch.setattr(po, "BRAKE_HORIZON", 1.0)
    sim = Simulation(make(parked_in_the_way(False))).run()
    assert not [e for e in sim.events if e["type"] == "contact"] and sim.done.all()


@pytest.mark.parametrize("seed, duration", [(0, 9.0), (1, 18.0)])
def test_a_driven_robot_that_runs_out_of_room_does_not_brake_in_a_carts_street(seed, duration):
    """Diff drives crossing the intersection in front of a cart (dev seed 0): one ran out of
    room 0.4 m short of the cart's path, braked as hard as it could onto it and was hit 0.1 s
    after it stood (t = 6.5 s). A driven robot that stops now takes the velocity nearest its
    braking that keeps clear of the carts within its next step's reach (PriorityORCA._escape).
    With that alone, on dev seed 1 a robot passing 0.4 m beside a cart's path found no such
    velocity once it had to stop (hit at t = 17.3 s): a driven robot also keeps its braking
    path clear of the carts while it moves (drive_guard.cart_guard)."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
    import avoidance_matrix as am
    doc = next(d for d in am.families(False) if d["name"] == "intersection")
    doc = am.with_drive(dict(doc, seed=seed, avoidance={"kind": "priority_orca"}), "diff_drive")
    doc["world"] = dict(doc["world"], duration=duration)
    sim = Simulation(make(doc)).run()
    carts = set(sim.table.ids[sim.nr:])
    assert not [e for e in sim.events if e["type"] == "contact" and e["b"] in carts | {"wall"} and e["a"] not in carts]


def test_a_driven_robot_heading_toward_a_wall_keeps_its_eps_from_it():
    """A driven robot may drift eps (drive_margin) off the velocity it planned, to the side its
    heading is on, so the walls' half-planes of one heading toward a wall grow by eps as its
    pairs do (PriorityORCA._wall_constraints; with unicycles, held-out corridor seed 100 had a
    robot pushed into the corridor's end wall). One heading along or away from it drifts away
    from it, and keeps the plain margin; one already nearer than the grown margin is held at
    the gap it has, not pushed out within a step."""
    from types import SimpleNamespace
    robots = [{"id": f"r{k}", "position": [-3.0 + 3.0 * k, y], "heading": h, "speed": 0.5, "radius": 0.25,
               "goal": [-3.0 + 3.0 * k, 4.0], "drive": dict(UNI, start="rest")}
              for k, (y, h) in enumerate([(1.0, -30.0), (1.0, 30.0), (0.37, -30.0)])]
    doc = scenario_dict(world={"bounds": [-5, -1, 5, 5], "dt": 0.1, "duration": 1.0}, robots=robots,
                        walls=[{"id": "floor", "kind": "segment", "points": [[-5.0, 0.0], [5.0, 0.0]]}],
                        avoidance={"kind": "priority_orca", "drive_margin": 0.1})
    sim = Simulation(make(doc))
    pol = sim._policy
    pos = np.array([r["position"] for r in robots], float)
    step = SimpleNamespace(margin=0.05, dt=0.1, obs=SimpleNamespace(vel=np.zeros((3, 2))))
    heading = np.radians([r["heading"] for r in robots])
    eps = pol._eps.copy()

    def floor_b(grow):
        owner, n, b, _ = pol._wall_constraints(step, pos, grow, heading)
        return {int(o): float(bb) for o, nn, bb in zip(owner, n, b) if nn[1] > 0.99}   # the floor's row
    plain, grown = floor_b(None), floor_b(eps)
    tau = pol.options.time_horizon_obst
    assert plain[0] == pytest.approx(-(1.0 - 0.25 - 0.05) / tau)
    assert grown[0] == pytest.approx(-(1.0 - 0.25 - 0.05 - eps[0]) / tau)   # toward it: grown by eps
    assert grown[1] == pytest.approx(plain[1])                               # away from it: as before
    assert grown[2] == pytest.approx(0.0, abs=1e-5)                          # nearer: held at its gap


@pytest.mark.parametrize("speed, heading, start", [(1.2, 0.0, [0.0, 0.2]), (1.2, 45.0, [0.1, 0.2]),
                                                  (1.2, 90.0, [0.24, 0.0])])
def test_a_parked_unicycle_rolled_off_its_goal_comes_back_into_it(speed, heading, start):
    """A unicycle arriving at 1.2 m/s rolls past its goal as it brakes, and parked, heads back
    (PriorityORCA._home). At nominal speed it could neither turn onto a goal 0.3 m away nor
    brake in that far: it stopped at the edge of its tolerance, and the slightest push then
    sent it round and round its goal (crossing2 dev seed 1, for the last 5 s). No faster than
    its arc speed and its brakes allow, it comes back to where it aims, half its tolerance."""
    robots = [{"id": "b", "position": start, "heading": heading, "speed": speed, "radius": 0.25,
               "goal": [0.0, 0.0], "drive": UNI}]
    doc = scenario_dict(world={"bounds": [-4, -4, 4, 4], "dt": 0.1, "duration": 10.0}, robots=robots,
                        avoidance={"kind": "priority_orca"})
    sim = Simulation(make(doc)).run()
    pos, vel = sim.world.state()
    assert np.hypot(*pos[0]) <= 0.6 * 0.25 and np.hypot(*vel[0]) < 0.01


def test_a_driven_robot_inside_a_walls_margin_is_pushed_out_only_below_the_hold_gap():
    """A driven robot nearer a wall than the safety margin is held at the gap it has down to
    HOLD_GAP, as its pairs are, and pushed out only below it: told to leave the whole margin
    within one step, a unicycle standing 0.015 m from a door's wall was asked 0.35 m/s away
    from it, more than it reaches from rest, and stood there for the rest of the run (door_4d
    dev seed 0). An omni robot is still pushed out of the whole margin."""
    from types import SimpleNamespace

    from collision_course.policies.priority_orca import HOLD_GAP
    gap = 0.015
    robots = [{"id": "r0", "position": [0.0, 0.25 + gap], "heading": 0.0, "speed": 1.0, "radius": 0.25,
               "goal": [3.0, 0.25 + gap], "drive": dict(UNI, start="rest")}]
    doc = scenario_dict(world={"bounds": [-1, -1, 5, 3], "dt": 0.1, "duration": 8.0}, robots=robots,
                        walls=[{"id": "floor", "kind": "segment", "points": [[-1.0, 0.0], [5.0, 0.0]]}],
                        avoidance={"kind": "priority_orca"})
    sim = Simulation(make(doc))
    pol = sim._policy
    pos = np.array([robots[0]["position"]], float)
    step = SimpleNamespace(margin=0.05, dt=0.1, obs=SimpleNamespace(vel=np.zeros((1, 2))))
    _, n, b, _ = pol._wall_constraints(step, pos, pol._eps.copy(), np.zeros(1))
    floor = float(b[n[:, 1] > 0.99].max())      # the floor's row (the arena's edge is further)
    assert floor == pytest.approx((HOLD_GAP - gap) / 0.1)          # 0.05 m/s away, not 0.35
    _, n, b, _ = pol._wall_constraints(step, pos)
    assert float(b[n[:, 1] > 0.99].max()) == pytest.approx((0.05 - gap) / 0.1)    # omni: the whole margin
    sim.run()
    assert [e for e in sim.events if e["type"] == "goal_reached"]
    assert not [e for e in sim.events if e["type"] == "contact"]


def test_a_unicycle_passes_between_standing_robots_that_leave_it_room():
    """Only a moving driven robot drifts off its planned velocity: a standing one holds still,
    so its eps is not in the pair's radius (PriorityORCA._solve). With every driven robot's eps
    counted, two unicycles standing 1.45 m apart (0.95 m between them) walled off a third,
    0.5 m wide: at an evacuation's mouth, two stopped at the jambs penned the room in (unicycle
    evacuation_30 dev seed 1, 2 of 30 out). A pair that comes nearer than its grown radius
    once both move is held at its gap, as before."""
    robots = [{"id": "a", "position": [-3.0, 0.0], "heading": 0.0, "speed": 0.8, "radius": 0.25,
               "goal": [3.0, 0.0], "drive": dict(UNI, start="rest")}]
    robots += [{"id": f"s{k}", "position": [0.0, y], "heading": 90.0, "speed": 0.8, "radius": 0.25,
                "goal": [0.0, y], "drive": UNI} for k, y in enumerate((-0.725, 0.725))]
    doc = scenario_dict(world={"bounds": [-5, -3, 5, 3], "dt": 0.1, "duration": 12.0}, robots=robots,
                        avoidance={"kind": "priority_orca", "parked": "still"})
    sim = Simulation(make(doc)).run()
    pos, _ = sim.world.state()
    assert np.hypot(*(pos[0] - [3.0, 0.0])) < 0.25
    assert not [e for e in sim.events if e["type"] == "contact"]


@pytest.mark.parametrize("gap, heading", [(0.05, 180.0), (0.07, 150.0), (0.03, -170.0)])
def test_a_unicycle_facing_a_wall_it_stands_near_turns_along_it_without_touching(gap, heading):
    """A driven robot held at its gap from a wall plans within its next step's reach, as a
    held pair's robots do (PriorityORCA._wall_constraints): told a velocity along the wall
    within its trackable set, a unicycle facing the wall drifts toward it while it turns, each
    step's plan drifting afresh (door_3d unicycle dev seed 1: 0.074 m into a door's wall from
    0.073 m away; here 12 of 40 such starts touched)."""
    x = 0.05 + 0.25 + gap
    robots = [{"id": "a", "position": [x, 2.0], "heading": heading, "speed": 0.5, "radius": 0.25,
               "goal": [x, -2.0], "drive": dict(UNI, start="rest")}]
    doc = scenario_dict(world={"bounds": [-1, -3, 3, 3], "dt": 0.1, "duration": 10.0}, robots=robots,
                        walls=[{"id": "w", "kind": "segment", "points": [[0.0, -3.0], [0.0, 3.0]]}],
                        avoidance={"kind": "priority_orca"})
    sim = Simulation(make(doc)).run()
    pos, _ = sim.world.state()
    assert not [e for e in sim.events if e["type"] == "contact"]
    assert np.hypot(*(pos[0] - [x, -2.0])) < 0.3


def test_a_driven_robot_told_to_all_but_stand_faces_where_it_turns():
    """A velocity of numerical noise (1e-9 m/s along its heading, the programs' answer for a
    robot with no room) is no direction: a driven robot that turns (_standing_face) faces
    where it turns to, at the share of that velocity it keeps along its heading. Taken for a
    direction, it kept the unicycle facing the way it was, and the evacuations' crowds stood
    still for good (unicycle evacuation_30 dev, 18 of 150 out)."""
    from types import SimpleNamespace
    robots = [{"id": "a", "position": [0.0, 0.0], "heading": 30.0, "speed": 1.0, "radius": 0.25,
               "goal": [3.0, 0.0], "drive": dict(UNI, start="rest")}]
    doc = scenario_dict(world={"bounds": [-4, -4, 4, 4], "dt": 0.1, "duration": 1.0}, robots=robots,
                        avoidance={"kind": "priority_orca"})
    sim = Simulation(make(doc))
    pol, h = sim._policy, math.radians(30.0)
    step = SimpleNamespace(done=np.zeros(1, bool), frozen=np.zeros(1, bool), dt=0.1)
    noise = 1e-9 * np.array([[math.cos(h), math.sin(h)]])
    face = np.array([h - 1.5])
    cmd, _ = pol._command(step, noise, Command(np.array([0.0]), np.array([1.0])), face, np.array([True]),
                          sim.kinematics)
    assert cmd.heading[0] == pytest.approx(face[0])
    assert 0.0 <= cmd.speed[0] <= 1e-9


@pytest.mark.parametrize("reverse", [True, False])
def test_a_diff_drive_backs_up_when_told_a_negative_speed_unless_it_may_not(reverse):
    """A negative speed backs a diff drive up with its body on the commanded heading (its
    wheels turn either way); with `reverse: false` it stands instead (sim/kinematics.py)."""
    robots = [dict(_robots(dict(DIFF, start="rest", reverse=reverse), 1)[0], heading=0.0)]
    kin = Kinematics(make(scenario_dict(robots=robots)))
    for _ in range(20):
        out = kin.limit(Command(np.array([0.0]), np.array([-0.5])), np.zeros(1, bool), 0.1)
    if reverse:
        assert out.speed[0] == pytest.approx(-0.5)
        assert out.velocity[0] == pytest.approx([-0.5, 0.0], abs=1e-9)
    else:
        assert out.speed[0] == 0.0
    assert out.heading[0] == pytest.approx(0.0, abs=1e-9)


def test_a_diff_drive_driven_by_its_wheels_backs_up_only_if_it_may():
    """A learning agent's wheel speeds (Kinematics.drive_directly) back the robot up as well,
    but not with `reverse: false`: there both wheels backwards only stop it."""
    for reverse, expect in ((True, -0.6), (False, 0.0)):
        robots = [dict(_robots(dict(DIFF, start="rest", reverse=reverse), 1)[0], heading=0.0)]
        kin = Kinematics(make(scenario_dict(robots=robots)))
        for _ in range(20):
            kin.drive_directly(np.array([0]), np.array([[-0.6, -0.6]]))
            out = kin.limit(Command(np.array([0.0]), np.array([0.0])), np.zeros(1, bool), 0.1)
        assert out.speed[0] == pytest.approx(expect)


def test_a_diff_drive_plans_backward_only_where_the_programs_press_it_back():
    """Forward and backward together are not convex, so each robot plans one way
    (PriorityORCA._backward, priority_orca.reach_set). A diff drive plans backward only where
    last step's room (the programs without its drive's rows) lay behind it and away from what
    it preferred: pressed from ahead, it backs off. One whose goal is behind it on a free floor
    turns round on the spot instead, and a car that may reverse backs whenever its preferred
    velocity points behind it. The backward plan is flown backward (sim/kinematics.py)."""
    from collision_course.policies.priority_orca import reach_set
    robots = [dict(_robots(dict(DIFF, start="rest"), 1)[0], heading=0.0),
              dict(_robots(dict(DIFF, start="rest", reverse=False), 1)[0], id="f", heading=0.0, position=[0.0, 3.0]),
              dict(_robots(dict(CAR, start="rest", reverse=True), 1)[0], id="c", heading=0.0, position=[0.0, -3.0])]
    sim = Simulation(make(scenario_dict(robots=robots, avoidance={"kind": "priority_orca"})))
    pol, kin = sim._policy, sim.kinematics
    behind = np.array([[-0.5, 0.0]] * 3)
    pol.room = behind.copy()
    # pressed: its room is behind it, and it preferred to stand
    pressed = pol._backward(kin, np.zeros((3, 2)))
    assert pressed.tolist() == [True, True, False]
    # not pressed: the room is what it prefers (a free floor, its goal behind it); the car
    # backs on its preference alone
    assert pol._backward(kin, behind).tolist() == [False, False, True]
    r = reach_set(kin.trackable(0.1, 0.05), np.zeros((3, 2)), None, pressed)
    # only a drive that may back up plans backward: the diff drive without `reverse` cannot
    assert r.back.tolist() == [True, False, False]
    v = np.array([-0.1, 0.0])
    rows = r.owner == 0
    assert np.all(r.n[rows] @ v >= r.b[rows] - 1e-12)
    out = kin.limit(Command(np.array([0.0, 0.0, 0.0]), np.array([-0.1, -0.1, 0.0])), np.zeros(3, bool), 0.1)
    assert out.velocity[0] == pytest.approx(v, abs=1e-9)
    assert out.speed[1] >= 0.0


@pytest.mark.parametrize("eps", [0.05, 0.1])
@pytest.mark.parametrize("phi", [20.0, 45.0, 90.0, 135.0])
def test_a_standing_unicycle_tracks_its_trackable_set_within_eps(phi, eps):
    """As for the diff drive above, for a unicycle (90 deg/s, 1 m/s^2) at rest, at its default
    eps, 0.05 m, and at 0.1 m: the fastest velocity phi deg off its heading that the set admits
    is flown within eps for 3 s. Known gap: within 10 deg of straight behind, a unicycle at rest
    misses by up to 1.12 eps (0.056 m at 0.05: it crawls 0.02 m/s the wrong way for the 2 s of
    its turn), which the pair's safety margin (0.05 m) covers."""
    from collision_course.policies.priority_orca import reach_set
    uni = {"model": "unicycle", "max_turn_rate": 90.0, "max_accel": 1.0, "start": "rest"}
    robots = [dict(_robots(uni, 1)[0], heading=0.0)]
    kin = Kinematics(make(scenario_dict(robots=robots)))
    u = np.array([math.cos(math.radians(phi)), math.sin(math.radians(phi))])
    rows = reach_set(kin.trackable(0.1, eps), u[None, :], None, np.zeros(1, bool))
    speed = _fastest_along(rows, u, 1.0)
    worst = _worst_miss(kin, phi, speed)
    assert speed > 0.0 and worst <= eps


@pytest.mark.parametrize("model", ["unicycle", "diff_drive"])
@pytest.mark.parametrize("v0", [0.0, 0.3, 0.6, 1.0])
def test_each_drive_flies_its_trackable_set_within_its_default_eps(model, v0):
    """NH-ORCA's premise, checked: every velocity of the trackable set at the drive's default
    eps (priority_orca.UNICYCLE_EPS, DIFF_EPS), held for 3 s from a robot moving at v0 along its
    heading, is flown within eps: every 15 deg off the heading, at the fastest and the middle
    speed the set admits that way. At the old 0.1 m, neither drive held it (a diff drive at
    1 m/s told 1.15 m/s at 15 deg: 0.15 m off, its wheels having 0.05 m/s left to turn with,
    before Reach.turn_speed; a unicycle at 0.3 m/s told 0.05 m/s straight behind: 0.13 m)."""
    from collision_course.policies.priority_orca import DIFF_EPS, UNICYCLE_EPS, reach_set
    drive, eps = ({"model": "unicycle", "max_turn_rate": 90.0, "max_accel": 1.0}, UNICYCLE_EPS) \
        if model == "unicycle" else (DIFF, DIFF_EPS)
    checked = 0
    for phi in range(0, 181, 15):
        u = np.array([math.cos(math.radians(phi)), math.sin(math.radians(phi))])
        for frac in (1.0, 0.5):
            robot = {"id": "r0", "position": [0.0, 0.0], "heading": 0.0, "speed": max(v0, 1e-3), "radius": 0.25,
                     "goal": [6.0, 4.0], "drive": drive}
            kin = Kinematics(make(scenario_dict(robots=[robot])))
            speed = _fastest_along(reach_set(kin.trackable(0.1, eps), u[None, :], None, np.zeros(1, bool)), u, frac)
            if speed is None:
                continue
            worst = _worst_miss(kin, phi, speed)
            assert worst <= eps, (phi, frac, speed, worst)
            checked += 1
    assert checked >= 4


def test_a_waiting_unicycle_steps_off_a_stopped_robots_way_and_a_waiting_diff_drive_does_not():
    """Robots the queue steers keep their way (PriorityORCA._keeps_way), and so do driven ones,
    but a unicycle waiting in a queue is one of those that step off a stopped robot's way: the
    crowd waiting at a door stands where those coming out must go (unicycle bottleneck families,
    dev 948 -> 1092 of 1194 home, held out 887 -> 1045). A diff drive waiting keeps its place
    (dev 780 -> 748 with it), as does every robot let in (queue-managed, not waiting)."""
    from types import SimpleNamespace
    uni = {"model": "unicycle", "max_turn_rate": 90.0, "max_accel": 1.0}
    robots = [dict(r, drive=d) for r, d in zip(_robots(DIFF, 4), (uni, DIFF, uni, {"model": "omni"}))]
    pol = Simulation(make(scenario_dict(robots=robots, avoidance={"kind": "priority_orca"})))._policy
    queue = SimpleNamespace(managed=np.array([True, True, True, False]), queued=np.array([True, True, False, False]))
    assert pol._keeps_way(queue).tolist() == [False, True, True, False]
    assert pol._keeps_way(None).tolist() == [True, True, True, False]
