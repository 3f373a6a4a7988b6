"""Taking turns at bottlenecks (policies/bottleneck.py): passages found from the walls, a queue
per passage, and what it changes for priority_orca at a door, a single-file corridor and a
dead end."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from collision_course import Simulation
from collision_course.policies.bottleneck import INTERIOR, NONE, PassageMap, PassageQueue, compatible
from collision_course.sim.walls import Walls
from conftest import make, scenario_dict

R = 0.25


def seg(name, a, b):
    return {"id": name, "kind": "segment", "points": [list(a), list(b)]}


def two_rooms(door: float, depth: float = 4.0, half: float = 2.5, thick: float = 0.0) -> list[dict]:
    """Two rooms side by side (x < 0 and x > 0), one door of width `door` in the wall between."""
    w = [seg("s", (-depth, -half), (depth, -half)), seg("n", (-depth, half), (depth, half)),
         seg("w", (-depth, -half), (-depth, half)), seg("e", (depth, -half), (depth, half))]
    for x in sorted({-thick / 2, thick / 2}):
        w += [seg(f"d1_{x}", (x, -half), (x, -door / 2)), seg(f"d2_{x}", (x, door / 2), (x, half))]
    return w


def robot(name, p, g, prio=1, speed=1.0):
    heading = float(np.degrees(np.arctan2(g[1] - p[1], g[0] - p[0])))
    return {"id": name, "position": list(p), "goal": list(g), "heading": heading, "speed": speed, "radius": R,
            "priority": prio}


def door_scene(door=1.0, per_side=3, seed=0, bottlenecks=True, duration=40.0, prio=(1, 1)):
    rng = np.random.default_rng(seed)
    ys = np.linspace(-1.6, 1.6, per_side)
    robots = []
    for k, y in enumerate(ys):
        jit = rng.uniform(-0.2, 0.2, 4)
        robots.append(robot(f"a{k}", (-2.5 + jit[0], y + jit[1] * 0.3), (2.5 + jit[2], -y), prio[0]))
        robots.append(robot(f"b{k}", (2.5 + jit[3], -y + jit[1] * 0.3), (-2.5 - jit[2], y), prio[1]))
    doc = scenario_dict(robots=robots, walls=two_rooms(door),
                        world={"bounds": [-4.5, -3, 4.5, 3], "dt": 0.1, "duration": duration},
                        avoidance={"kind": "priority_orca", "bottlenecks": bottlenecks})
    return make(doc)


def outcome(sim):
    contacts = [e for e in sim.events if e["type"] == "contact"]
    home = {e["robot"] for e in sim.events if e["type"] == "goal_reached"}
    return contacts, home


def passage_map(walls, goals=((3.0, 0.0),), bounds=(-4.5, -3.0, 4.5, 3.0), width=4.5 * 2 * R, discs=None):
    doc = scenario_dict(robots=[robot("x", (-3.0, 0.0), (3.0, 0.0))], walls=walls,
                        world={"bounds": list(bounds), "dt": 0.1, "duration": 1})
    return PassageMap(bounds, Walls.from_scenario(make(doc), bounds=True), R + 0.05, width, np.array(goals), discs)


def pillar_row(ys, r=0.3, half=2.5, depth=4.0):
    """A room whose middle holds no wall but a row of pillars at x = 0 (rows x, y, radius)."""
    walls = [seg("s", (-depth, -half), (depth, -half)), seg("n", (-depth, half), (depth, half)),
             seg("w", (-depth, -half), (-depth, half)), seg("e", (depth, -half), (depth, half))]
    return walls, np.array([[0.0, y, r] for y in ys])


# --- finding passages -------------------------------------------------------------------


def test_gaps_between_pillars_and_between_a_pillar_and_a_wall_are_passages():
    # pillars (0.25 m) at y = -1.4, 0, 1.4 in a room 5 m wide: gaps of 0.9 m between them and
    # 0.85 m between the outer ones and the walls, each narrower than the width
    walls, discs = pillar_row([-1.4, 0.0, 1.4], r=0.25)
    m = passage_map(walls, discs=discs)
    assert m.n_wide == 2 and len(m.passages) == 4
    centres = sorted(float(m.centres[ps.cells].mean(axis=0)[1]) for ps in m.passages)
    assert np.allclose(centres, [-2.07, -0.7, 0.7, 2.07], atol=0.1)
    assert all(ps.sides == (0, 1) for ps in m.passages)
    # the same room without the pillars has none
    assert not passage_map(walls).passages


def test_a_robot_takes_the_gap_with_the_shortest_way_and_keeps_it_near_a_tie():
    walls, discs = pillar_row([-1.4, 0.0, 1.4], r=0.25)
    m = passage_map(walls, discs=discs)
    y_of = {p: float(m.centres[ps.cells].mean(axis=0)[1]) for p, ps in enumerate(m.passages)}
    # from the lower left to the lower right: the lowest gap; upper left to upper right: the top one
    pos = np.array([[-2.0, -2.0], [-2.0, 2.0], [-1.0, -0.7]])
    goal = np.array([[2.0, -2.0], [2.0, 2.0], [1.0, -0.7]])
    cells, gcells = m.cell_of(pos), m.cell_of(goal)
    nxt = m.next_hop(cells, m.node_of(cells), gcells, m.node_of(gcells), np.full(3, NONE), 1.0)
    assert np.allclose([y_of[int(k) - m.n_wide] for k in nxt], [-2.07, 2.07, -0.7], atol=0.1)
    # the robot in line with the gap at -0.7 had chosen the one at +0.7 before: about 1.4 m more
    # way, beyond the slack of 1 m, so it changes; with a slack of 2 m it keeps its choice
    before = np.array([NONE, NONE, next(p for p, y in y_of.items() if y > 0 and y < 1)])
    again = m.next_hop(cells, m.node_of(cells), gcells, m.node_of(gcells), before, 1.0)
    assert y_of[int(again[2]) - m.n_wide] < 0
    kept = m.next_hop(cells, m.node_of(cells), gcells, m.node_of(gcells), before, 2.0)
    assert y_of[int(kept[2]) - m.n_wide] > 0


def test_a_two_way_gate_of_pillars_is_shared_out_and_crossed():
    # the matrix's pillar_gate: two pillars split a 5 m opening into three gaps of 2.5
    # diameters; before passages were found from bodies too, robots stood off a jamb there
    # (dev seed 3: 11 of 12 home, one swinging between the fields into and through a gap)
    contacts, off = _family("pillar_gate", 3)
    assert not contacts and off.max() < R




@pytest.mark.parametrize("door", [1.0, 1.5, 2.0])
@pytest.mark.parametrize("thick", [0.0, 0.4])
def test_a_door_narrower_than_the_width_is_one_passage_between_two_rooms(door, thick):
    m = passage_map(two_rooms(door, thick=thick))
    assert m.n_wide == 2
    assert len(m.passages) == 1
    p = m.passages[0]
    assert sorted(p.sides) == [0, 1]
    # the passage lies in the doorway, and the routes through it lead from room to room
    xy = m.centres[p.cells]
    assert np.abs(xy[:, 1]).max() < door / 2
    assert np.abs(xy[:, 0]).max() < door + thick
    left, right = m.node_of(m.cell_of(np.array([[-3.0, 0.0], [3.0, 0.0]])))
    assert m.hop[left, right] == m.n_wide          # the first hop is the door
    assert m.hop[m.n_wide, right] == right


def test_robots_let_through_where_two_fit_abreast_keep_their_lanes():
    """In a corridor two robots wide (1.3 m, its centre-space clearance above two radii and
    margins), the plain field a robot let through follows runs along the corridor from either
    side of it, where the penalised one bends it toward the middle: two abreast steered into
    each other there (a T's stem, PassageQueue._steer)."""
    half, length = 0.65, 3.0
    walls = [seg("s", (-4, -2.5), (4, -2.5)), seg("n", (-4, 2.5), (4, 2.5)), seg("w", (-4, -2.5), (-4, 2.5)),
             seg("e", (4, -2.5), (4, 2.5))]
    for x in (-length / 2, length / 2):      # the wall between the rooms, but for the corridor
        walls += [seg(f"a{x}", (x, -2.5), (x, -half)), seg(f"b{x}", (x, half), (x, 2.5))]
    walls += [seg("cs", (-length / 2, -half), (length / 2, -half)), seg("cn", (-length / 2, half), (length / 2, half))]
    m = passage_map(walls)
    assert len(m.passages) == 1
    p = m.passages[0]
    east = int(m.node_of(m.cell_of(np.array([[3.0, 0.0]])))[0])
    assert east in p.sides
    starts = np.array([[-0.8, 0.2], [-0.8, -0.2]])      # two abreast in the corridor's west half
    cells = m.cell_of(starts)
    assert m.two_abreast[cells].all()
    hops = int(round(1.0 / m.cell))                      # a metre on, as PassageQueue aims
    plain = m.aim(p.next_to_side_plain[east], cells, hops)
    bent = m.aim(p.next_to_side[east], cells, hops)
    assert np.all(plain[:, 0] > starts[:, 0] + 0.9)                            # along the corridor
    assert abs(plain[0, 1] - plain[1, 1]) >= 0.25                              # each in its lane
    assert abs(bent[0, 1] - bent[1, 1]) < 0.1                                  # both to the middle


def test_a_t_junctions_stem_does_not_lock_two_abreast():
    """t_junction, seed 101: robots let through the stem two abreast, each steered to its
    middle by the penalised field, locked at its foot (one stopped, the one beside it held
    between it and the wall, the file behind them), 5 of 16 home; keeping right along the
    plain field they come down in one file."""
    doc = {"name": "t_junction", "seed": 101, "world": {"bounds": [-9, -6, 9, 6], "dt": 0.1, "duration": 45},
           "generate": {"kind": "t_junction", "per_arm": [4, 8], "width": 1.6, "stem_width": 1.2, "arm_length": 8.5,
                        "spacing": 0.9, "distance": 1.5, "jitter": 0.2, "robot_radius": R, "priority": "levels",
                        "levels": 2},
           "predictor": {"kind": "cpa", "horizon": 3.0}, "avoidance": {"kind": "priority_orca"}}
    sc = make(doc)
    contacts, home = outcome(Simulation(sc).run())
    assert not contacts and len(home) == len(sc.robots) == 16


def test_a_door_wider_than_the_width_is_no_passage():
    assert passage_map(two_rooms(3.0)).passages == []


def test_an_open_room_has_no_passage_and_its_corners_are_none():
    walls = two_rooms(1.0)[:4]
    m = passage_map(walls, goals=((3.9, 2.4), (-3.9, -2.4)))    # goals pressed into corners
    assert m.passages == []
    assert m.n_wide == 1


def test_a_dead_end_is_a_passage_only_where_a_robot_starts_or_ends():
    stub = [seg("s", (-4, -2), (2, -2)), seg("n", (-4, 2), (2, 2)), seg("w", (-4, -2), (-4, 2)),
            seg("e1", (2, -2), (2, -0.45)), seg("e2", (2, 0.45), (2, 2)),
            seg("ss", (2, -0.45), (4, -0.45)), seg("sn", (2, 0.45), (4, 0.45)), seg("se", (4, -0.45), (4, 0.45))]
    bounds = (-4.5, -2.5, 4.5, 2.5)
    with_goal = passage_map(stub, goals=((3.5, 0.0),), bounds=bounds)
    assert len(with_goal.passages) == 1 and len(with_goal.passages[0].sides) == 1
    assert passage_map(stub, goals=((-2.0, 0.0),), bounds=bounds).passages == []


# --- flows ------------------------------------------------------------------------------


def test_flows_that_would_meet_head_on_are_not_compatible():
    a, b, c = 0, 1, 2
    assert compatible((a, b), (a, b))                # a platoon
    assert compatible((a, c), (b, c))                # two streams merging
    assert not compatible((a, b), (b, a))            # head on
    assert not compatible((a, c), (c, b))            # meet in c's arm
    assert not compatible((a, INTERIOR), (a, INTERIOR))   # a dead end fills one at a time
    assert not compatible((INTERIOR, a), (a, INTERIOR))
    assert compatible((INTERIOR, a), (INTERIOR, a))  # two leaving it together
    sides = [a, b, c, INTERIOR]
    for f, g in itertools.product(itertools.product(sides, sides), repeat=2):
        assert compatible(f, g) == compatible(g, f)     # symmetric


class FlowLog:
    """Every step's granted flows per passage, and the last positions."""

    def __init__(self):
        self.flows: list[dict[int, set]] = []
        self.pos = None

    def on_step(self, sim, rec):
        q = sim._policy.queue
        self.pos = rec.pos.copy()
        step = {}
        for r in np.flatnonzero(q.grant >= 0):
            step.setdefault(int(q.grant[r]), set()).add(tuple(int(v) for v in q.flow[r]))
        self.flows.append(step)

    def on_finish(self, sim, complete):
        pass


# --- who goes first (PassageQueue on its own) --------------------------------------------


def door_queue(batch=8, capacity=6, n=3):
    m = passage_map(two_rooms(1.0), goals=((3.0, 0.0), (-3.0, 0.0)))
    return m, PassageQueue(m, n, 0.1, request_distance=3.0, queue_distance=0.0, batch=batch, capacity=capacity,
                           lookahead=1.0, release=0.5)


def ask(q, pos, goal, prio, done=None):
    n = len(pos)
    pos, goal = np.array(pos, float), np.array(goal, float)
    return q.update(pos, np.zeros((n, 2)), goal, np.ones(n, bool), np.zeros(n, bool) if done is None else done,
                    np.array(prio, float), np.ones(n))


def test_the_front_of_the_queue_goes_first_not_the_first_listed():
    """Capacity for one: of three robots of one priority bound through the door, the one nearest
    it is let in, though it is listed last (a crowd at an exit is served from the front; served
    in index order, evacuation_80 got 174 of 400 robots home, from the front 397)."""
    m, q = door_queue(capacity=1)
    ask(q, [(-2.8, 0.0), (-2.0, 1.0), (-0.8, -0.3)], [(3.0, 0.0)] * 3, [1, 1, 1])
    assert q.grant.tolist() == [NONE, NONE, 0]


def test_a_driven_robot_is_let_in_only_while_fewer_than_its_capacity_are_in():
    """Five robots at the door, all bound through it, one flow: with a capacity of 6 all are let
    in; with 3 for the driven ones (the last two here), the three nearest are let in and the
    driven ones behind them wait (with unicycles, six let into a 2-diameter exit at once arched
    in its mouth: evacuation_80 dev 0-4, 61 of 400 home; 285 with 3)."""
    m = passage_map(two_rooms(1.0), goals=((3.0, 0.0), (-3.0, 0.0)))
    pos = [(-0.8, 0.0), (-1.2, 0.5), (-1.2, -0.5), (-1.8, 0.8), (-1.8, -0.8)]
    for capacity_of, want in ((None, [0] * 5), ([6, 6, 6, 3, 3], [0, 0, 0, NONE, NONE])):
        q = PassageQueue(m, 5, 0.1, request_distance=3.0, queue_distance=0.0, batch=8, capacity=6, lookahead=1.0,
                         release=0.5, capacity_of=None if capacity_of is None else np.array(capacity_of))
        ask(q, pos, [(3.0, 0.0)] * 5, [1] * 5)
        assert q.grant.tolist() == want


@pytest.mark.parametrize("convoy", [True, False])
def test_a_waiting_robot_in_the_way_of_a_driven_one_let_in_takes_its_turn(convoy):
    """Capacity for one: a driven robot is let in; then a waiting robot of its flow stands
    nearer the door, on its way to the mouth. A driven robot cannot slip past it, and it
    cannot part without turning, so it takes the turn and the driven one waits again
    (PassageQueue._grant; diff drive door_4d dev seed 0: the three let in stood behind the
    waiting front for the whole run). Robots that can slip past (no `convoy`) keep theirs."""
    m = passage_map(two_rooms(1.0), goals=((3.0, 0.0), (-3.0, 0.0)))
    q = PassageQueue(m, 2, 0.1, request_distance=3.0, queue_distance=0.0, batch=8, capacity=1, lookahead=1.0,
                     release=0.5, convoy=np.array([convoy, convoy]))
    goal = [(3.0, 0.0), (3.0, 0.5)]
    ask(q, [(-1.5, 0.0), (-2.5, 0.2)], goal, [1, 1])
    assert q.grant.tolist() == [0, NONE]
    ask(q, [(-1.5, 0.0), (-0.9, 0.1)], goal, [1, 1])
    assert q.grant.tolist() == ([NONE, 0] if convoy else [0, NONE])
    assert q.queue[0] == (0 if convoy else NONE)


def test_a_higher_priority_robot_waiting_across_the_door_goes_before_a_nearer_one():
    m, q = door_queue()
    ask(q, [(-0.8, 0.0), (2.8, 0.0), (-1.5, 1.0)], [(3.0, 0.0), (-3.0, 0.0), (3.0, 1.0)], [1, 2, 1])
    assert q.grant.tolist() == [NONE, 0, NONE]
    assert tuple(q.flow[1]) == (1, 0)


def test_robots_waiting_at_a_door_keep_the_lane_in_front_of_its_mouth_clear():
    """One robot is let in westward-to-east; on the east side, one waits on the door's axis
    and one walks up at the lane's edge. The one waiting moves sideways out of the lane in front
    of the mouth (PassageQueue._off_lane), to the side it stands on; the one walking up keeps
    coming but not into the lane; one far off it walks up as before. Without the lane the
    waiting crowd rings the mouth and those coming out must get through it: unicycles at a
    door of 3 diameters got 36 of 116 robots home on the dev seeds."""
    m = passage_map(two_rooms(1.0), goals=((3.0, 0.0), (-3.0, 0.0)))
    q = PassageQueue(m, 4, 0.1, request_distance=4.0, queue_distance=2.0, batch=8, capacity=6,
                     lookahead=1.0, release=0.5)
    pos = [(-1.0, 0.0), (1.5, 0.1), (2.6, 0.85), (2.6, 2.0)]
    d = ask(q, pos, [(3.0, 0.0), (-3.0, 0.0), (-3.0, 0.5), (-3.0, 1.0)], [1, 1, 1, 1])
    assert q.grant.tolist() == [0, NONE, NONE, NONE]
    assert d.waiting.tolist() == [False, True, False, False]
    v = d.velocity
    assert abs(v[1, 0]) < 1e-9 and v[1, 1] > 0.5          # sideways, to its own side (north)
    assert v[2, 0] < -0.5 and v[2, 1] >= -1e-9              # on toward the door, not into the lane
    assert v[3, 0] < 0.0 and v[3, 1] < -0.1                 # far off the lane: down the field as before


def test_a_robot_inside_when_its_batch_ran_out_is_let_on_through():
    """Batch of one: a is let in; b, pushed into the doorway behind it, must not be held there
    for the robot waiting on the far side (it would block that robot's way in for good)."""
    m, q = door_queue(batch=1)
    ask(q, [(-0.8, 0.0), (-2.5, 1.0), (2.5, 0.0)], [(3.0, 0.0), (3.0, 1.0), (-3.0, 0.0)], [1, 1, 1])
    assert q.grant.tolist() == [0, NONE, NONE]
    ask(q, [(0.9, 0.0), (0.0, 0.0), (2.5, 0.0)], [(3.0, 0.0), (3.0, 1.0), (-3.0, 0.0)], [1, 1, 1])
    assert q.grant[1] == 0
    assert q.grant[2] == NONE                            # head on with those inside: it waits


def test_an_arrived_robot_in_its_dead_end_does_not_hold_it_shut():
    """The dead end's home robot, back on its goal inside, is the front of the queue (it stands in
    the passage): let in again every step, it held the dead end shut, and the robot bound for the
    goal behind it waited for good (the dead_end family, once the front went first)."""
    stub = [seg("s", (-4, -2), (2, -2)), seg("n", (-4, 2), (2, 2)), seg("w", (-4, -2), (-4, 2)),
            seg("e1", (2, -2), (2, -0.45)), seg("e2", (2, 0.45), (2, 2)),
            seg("ss", (2, -0.45), (4, -0.45)), seg("sn", (2, 0.45), (4, 0.45)), seg("se", (4, -0.45), (4, 0.45))]
    m = passage_map(stub, goals=((3.5, 0.0), (2.6, 0.0)), bounds=(-4.5, -2.5, 4.5, 2.5))
    q = PassageQueue(m, 2, 0.1, request_distance=3.0, queue_distance=0.0, batch=8, capacity=6,
                     lookahead=1.0, release=0.5)
    for _ in range(3):
        ask(q, [(3.5, 0.0), (1.0, 0.0)], [(3.5, 0.0), (2.6, 0.0)], [1, 1], done=np.array([True, False]))
    assert q.grant.tolist() == [NONE, 0]


def test_a_two_way_door_of_two_diameters_lets_one_direction_through_at_a_time():
    sc = door_scene(door=2 * 2 * R, per_side=3)
    log = FlowLog()
    sim = Simulation(sc, listeners=[log]).run()
    contacts, home = outcome(sim)
    assert not contacts
    assert len(home) == 6
    assert any(log.flows)
    for step in log.flows:
        for flows in step.values():
            assert all(compatible(f, g) for f, g in itertools.combinations(flows, 2))
    directions = {f for step in log.flows for flows in step.values() for f in flows}
    assert len(directions) >= 2                      # both directions got their turn


def test_without_the_queue_a_crowded_door_jams():
    """The mechanism is what gets them through, not the scene being easy: the matrix's
    two-diameter door, seed 0 (13 robots a side), gets everyone home with the queue and not
    without it. (Three or even six a side, as above, now get through without the queue too:
    the robots with room step off a stopped robot's way, PriorityORCA._clear_way.)"""
    def run(bottlenecks):
        doc = {"name": "door", "seed": 0, "world": {"bounds": [-7, -4, 7, 4], "dt": 0.1, "duration": 60},
               "generate": {"kind": "door", "door_width": 4 * R, "per_side": [5, 15], "room_length": 6.0,
                            "room_width": 6.0, "robot_radius": R, "priority": "levels", "levels": 2},
               "predictor": {"kind": "cpa", "horizon": 3.0},
               "avoidance": {"kind": "priority_orca", "bottlenecks": bottlenecks}}
        sc = make(doc)
        contacts, home = outcome(Simulation(sc).run())
        return len(contacts), len(home), len(sc.robots)
    assert run(True) == (0, 26, 26)
    contacts, home, n = run(False)
    assert home < n


def test_the_higher_priority_side_goes_first():
    sc = door_scene(door=2 * 2 * R, per_side=3, prio=(1, 3))
    sim = Simulation(sc).run()
    contacts, home = outcome(sim)
    assert not contacts and len(home) == 6
    t = {e["robot"]: e["t"] for e in sim.events if e["type"] == "goal_reached"}
    assert np.mean([t[f"b{k}"] for k in range(3)]) < np.mean([t[f"a{k}"] for k in range(3)])


@pytest.mark.parametrize("drive", [None, "unicycle"])
def test_a_parked_robot_that_blocks_a_dead_end_steps_out_and_comes_back(drive):
    """Omni, and a unicycle: told by the queue to leave, a parked unicycle is not held to the
    speed at which it could turn onto the goal it stands on (PriorityORCA._arc_speed, which
    is zero there; it stood still and the deep robot waited for good)."""
    stub = [seg("s", (-4, -2), (2, -2)), seg("n", (-4, 2), (2, 2)), seg("w", (-4, -2), (-4, 2)),
            seg("e1", (2, -2), (2, -0.42)), seg("e2", (2, 0.42), (2, 2)),
            seg("ss", (2, -0.42), (4.5, -0.42)), seg("sn", (2, 0.42), (4.5, 0.42)),
            seg("se", (4.5, -0.42), (4.5, 0.42))]
    robots = [robot("parked", (2.8, 0.0), (2.8, 0.0)), robot("deep", (-2.0, 0.5), (4.1, 0.0))]
    world = {"bounds": [-4.5, -2.5, 5.0, 2.5], "dt": 0.1, "duration": 25}
    if drive:
        world["drive"] = {"model": drive, "max_turn_rate": 90.0, "max_accel": 1.0, "start": "rest"}
    doc = scenario_dict(robots=robots, walls=stub, world=world, avoidance={"kind": "priority_orca"})
    log = FlowLog()
    sim = Simulation(make(doc), listeners=[log]).run()
    contacts, home = outcome(sim)
    assert not contacts
    assert "deep" in home
    assert any(INTERIOR in f[0:1] for step in log.flows for flows in step.values() for f in flows)  # stepped out
    assert np.hypot(*(log.pos[0] - [2.8, 0.0])) < 0.3      # and is back home
    off = make(dict(doc, avoidance={"kind": "priority_orca", "bottlenecks": False}))
    _, home_off = outcome(Simulation(off).run())
    assert "deep" not in home_off


def test_bad_queue_options_are_named():
    from collision_course.errors import ScenarioError
    doc = scenario_dict(robots=[robot("x", (-3.0, 0.0), (3.0, 0.0))],
                        avoidance={"kind": "priority_orca", "bottleneck_width": 0.5})
    with pytest.raises(ScenarioError, match="bottleneck_width"):
        Simulation(make(doc))


def test_a_parked_robot_pushed_onto_anothers_goal_goes_home_first():
    """The corridor's end, seed 305 of the matrix (docs/avoidance.md): r07, parked but pushed into
    the east end onto r02's goal, and r02 in its way out each waited for the other; now the
    displaced parked robot goes home first and r02 yields until its goal is free."""
    doc = {"name": "corridor", "seed": 305, "world": {"bounds": [-10, -1.6, 10, 1.6], "dt": 0.1, "duration": 45},
           "generate": {"kind": "corridor", "per_side": 8, "lanes": 2, "spacing": 1.2, "margin": 0.5, "jitter": 0.1,
                        "robot_radius": 0.25, "speed": 1.0, "side_walls": True},
           "predictor": {"kind": "cpa", "horizon": 3.0}, "avoidance": {"kind": "priority_orca"}}
    sim = Simulation(make(doc)).run()
    contacts, home = outcome(sim)
    assert not contacts
    assert len(home) == 16


def test_a_higher_priority_robot_gets_past_a_lower_one_in_a_passage_wide_enough():
    """A corridor 1.6 m wide (3.2 diameters: a passage, with room for two abreast) between two
    rooms; a low-priority robot goes in just ahead of a high-priority one, both bound for the
    far room. The one ahead keeps right and slows, and the one behind comes out first (in a
    file it came out behind it: the T-junction's order)."""
    half = 0.8
    walls = [seg("s", (-7, -3), (7, -3)), seg("n", (-7, 3), (7, 3)), seg("w", (-7, -3), (-7, 3)),
             seg("e", (7, -3), (7, 3))]
    for x in (-3.0, 3.0):
        walls += [seg(f"a{x}", (x, -3), (x, -half)), seg(f"b{x}", (x, half), (x, 3))]
    walls += [seg("cs", (-3, -half), (3, -half)), seg("cn", (-3, half), (3, half))]
    robots = [robot("low", (-3.6, 0.0), (5.5, 0.0), prio=1), robot("high", (-4.8, 0.0), (5.5, 0.3), prio=3)]
    doc = scenario_dict(robots=robots, walls=walls, world={"bounds": [-7.5, -3.5, 7.5, 3.5], "dt": 0.1, "duration": 30},
                        avoidance={"kind": "priority_orca"})
    sim = Simulation(make(doc)).run()
    contacts, home = outcome(sim)
    assert not contacts and home == {"low", "high"}
    t = {e["robot"]: e["t"] for e in sim.events if e["type"] == "goal_reached"}
    assert t["high"] < t["low"]


def test_parked_robots_step_off_the_way_to_a_goal_they_ring():
    """The T-junction of the matrix, dev seed 2: the last arrival's goal in the small lobby lay
    behind robots parked on theirs, each held by its parked neighbours; it never got there (14
    of 16 home). Parked robots in the way of a robot deadlocked near its goal now step off that
    way for a moment (priority_orca._make_way)."""
    doc = {"name": "t_junction", "seed": 2, "world": {"bounds": [-9, -6, 9, 6], "dt": 0.1, "duration": 45},
           "generate": {"kind": "t_junction", "per_arm": [4, 8], "width": 1.6, "stem_width": 1.2, "arm_length": 8.5,
                        "spacing": 0.9, "distance": 1.5, "jitter": 0.2, "robot_radius": 0.25,
                        "priority": "levels", "levels": 2},
           "predictor": {"kind": "cpa", "horizon": 3.0}, "avoidance": {"kind": "priority_orca"}}
    log = FlowLog()
    sim = Simulation(make(doc), listeners=[log]).run()
    contacts, home = outcome(sim)
    assert not contacts
    assert len(home) == 16
    goals = np.array([r.goal for r in sim.scenario.robots])
    assert np.all(np.hypot(*(log.pos[:16] - goals).T) < 0.3)        # and every one is on its goal at the end


def test_robots_with_room_step_off_a_stopped_robots_way():
    """A robot whose program had no room stops and counts as still for everyone; the robots
    with room standing in its way ahead step off it (PriorityORCA._clear_way), parked ones
    and those the queue steers excepted."""
    from types import SimpleNamespace
    robots = [robot("stuck", (0.0, 0.0), (5.0, 0.0)), robot("ahead", (0.6, 0.05), (-5.0, 0.0)),
              robot("beside", (0.0, 1.5), (5.0, 1.5)), robot("behind", (-0.6, 0.0), (5.0, 0.0))]
    doc = scenario_dict(robots=robots, world={"bounds": [-6, -3, 6, 3], "dt": 0.1, "duration": 1},
                        avoidance={"kind": "priority_orca"})
    pol = Simulation(make(doc))._policy
    pol.stopped = np.array([True, False, False, False])
    pol._planned = np.array([[1.0, 0.0], [-1.0, 0.0], [1.0, 0.0], [1.0, 0.0]])
    step = SimpleNamespace(obs=SimpleNamespace(pos=np.array([r["position"] for r in robots], float)),
                           done=np.zeros(4, bool), yielding=np.zeros(4, bool), speed=np.zeros(4), margin=0.05)
    vpref = pol._planned.copy()
    out = pol._clear_way(step, vpref, np.zeros(4, bool))
    assert out[1] @ np.array([0.0, 1.0]) > 0.4 and abs(out[1][0]) < 1e-9     # off the way, to its side
    assert np.array_equal(out[[0, 2, 3]], vpref[[0, 2, 3]])                   # nobody else moves
    managed = np.array([False, True, False, False])
    pol._aside_left[:] = 0.0
    assert np.array_equal(pol._clear_way(step, vpref, managed), vpref)       # the queue's robots keep theirs


def test_a_robot_let_in_but_boxed_in_a_corner_gets_out():
    """single_file, seed 102: a robot let into the corridor stands boxed in the far room's
    corner by robots parked round another's goal, and by that robot coming back to it head
    on; it had no room and stopped, the other waited in front of it, and both stood to the
    end (10 of 12 home). The one in front steps off the stopped robot's way."""
    doc = {"name": "single_file", "seed": 102, "world": {"bounds": [-9, -3, 9, 3], "dt": 0.1, "duration": 60},
           "generate": {"kind": "single_file", "width": 1.8 * 2 * R, "length": 6.0, "per_side": [3, 6],
                        "side_rooms": False, "robot_radius": R, "priority": "levels", "levels": 2},
           "predictor": {"kind": "cpa", "horizon": 3.0}, "avoidance": {"kind": "priority_orca"}}
    sc = make(doc)
    contacts, home = outcome(Simulation(sc).run())
    assert not contacts and len(home) == len(sc.robots) == 12


def _matrix_doc(name: str) -> dict:
    """The matrix's family document `name` (tools/avoidance_matrix.py): the runs are the matrix's own."""
    import importlib.util

    from conftest import ROOT
    spec = importlib.util.spec_from_file_location("avoidance_matrix", ROOT / "tools" / "avoidance_matrix.py")
    matrix = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(matrix)
    return next(d for d in matrix.families(False) if d["name"] == name)


def _family(name: str, seed: int):
    """The matrix's family `name` at `seed` with priority_orca, run: (contacts, each robot's
    distance to its goal)."""
    doc = _matrix_doc(name)
    sc = make(dict(doc, seed=seed, avoidance={"kind": "priority_orca"}))
    sim = Simulation(sc).run()
    contacts, _ = outcome(sim)
    pos, _ = sim.world.state()
    goals = np.array([r.goal for r in sc.robots], float)
    return contacts, np.hypot(*(pos[: len(goals)] - goals).T)


@pytest.mark.parametrize("seed", [102, 109])
def test_a_robot_waiting_for_its_goal_steps_off_the_way_home_of_the_parked_robot_on_it(seed):
    """t_junction, held-out seeds 102 and 109: in the stem's goal pocket, a parked robot pushed
    past another's goal into the corner, and the other, waiting for that goal, standing in the
    parked one's way out. Only robots let into a passage stepped off such a way; now every
    still robot on it does (PriorityORCA._clear_way), and both get home."""
    contacts, off = _family("t_junction", seed)
    assert not contacts
    assert np.all(off <= R), off.max()


def test_a_parked_robot_held_off_its_goal_gets_back():
    """evacuation_30, seed 4: in the dense area outside the exit, a parked robot pushed 0.75 m
    off its goal stood there for the last 30 s, held by two parked neighbours at home (parked
    pairs are reciprocal, and neither had a reason to move). Once it has stood off its goal for
    the deadlock window, the parked robots on its way home step off it
    (PriorityORCA._make_way): every robot ends on its goal."""
    contacts, off = _family("evacuation_30", 4)
    assert not contacts
    assert np.all(off <= R), off.max()          # the tolerance is the radius


def test_robots_let_in_side_by_side_at_an_exit_one_file_wide_take_turns():
    """evacuation_30, seed 202: two robots let in side by side at an exit one file wide both
    aimed at its middle and held each other; the one ranked first, counting the other as still,
    had no room, and 14 robots stayed penned in until the end. The one ranked first is cleared
    as a stopped robot's way is (PriorityORCA._clear_way): those let in after it step off it,
    stopped or not."""
    contacts, off = _family("evacuation_30", 202)
    assert not contacts
    assert np.all(off <= R), off.max()


def test_a_robot_that_cannot_get_out_of_a_higher_ones_way_shares_the_pair_with_it():
    """evacuation_30, seed 309: a priority-1 robot in the mouth of the one-file exit, and a
    priority-3 robot let in 0.55 m behind it, ranked first. The one behind planned its way
    through the one ahead, which had to take all of that pair but, boxed in by the jambs, could
    flee at 0.46 m/s only. It stopped, the one behind stopped for it, and every step was the
    same: 15 robots stayed in the room for the last 50 s. A robot stopped so shares the pair
    with the higher one, and the programs are solved again (PriorityORCA._solve)."""
    contacts, off = _family("evacuation_30", 309)
    assert not contacts
    assert np.all(off <= R), off.max()


def test_a_parked_robot_creeping_off_its_goal_gets_back():
    """evacuation_30, seed 108: a parked robot pushed 1 m off its goal by a higher one coming
    home crept back into the ring of parked robots round that goal (0.06 m/s, faster than
    "standing"), pushed one of them off, and that one, coming back, pushed it out again, for
    the last 35 s. Held off its goal is now judged by how fast it closes on the goal, not by
    its speed (PriorityORCA._make_way)."""
    contacts, off = _family("evacuation_30", 108)
    assert not contacts
    assert np.all(off <= R), off.max()


@pytest.mark.parametrize("seed", [104, 0])
def test_a_parked_robot_held_off_its_goal_in_a_dense_goal_area_gets_back(seed):
    """evacuation_80. Seed 104: one parked robot pushed into a corner onto another's goal, that
    other 0.3 m off its goal in the first one's way home; each made the other step off its way
    in turn, both off their goals for the last 50 s. The one further from its goal now goes
    first. Seed 0: two parked robots either side of the way home, clear of it, and ORCA's
    half-planes left no velocity between them above 1 mm/s, 0.55 m off for the last 70 s; the
    robots that step off that way are now those within one body more of it
    (PriorityORCA._make_way)."""
    contacts, off = _family("evacuation_80", seed)
    assert not contacts
    assert np.all(off <= R), off.max()


def test_a_robot_does_not_keep_right_for_a_pillar_beyond_its_goal():
    """pillar_forest (tools/avoidance_matrix.py), dev seed 1: r03 (priority 3, a 4 s trip) has
    its goal 0.8 m short of a pillar. It turned right for the pillar as for any body ahead (the
    keep-right rule) and circled its goal, arriving at 30.9 s: its level's mean extra time rose
    above the lower levels'. A body beyond the goal is not on the way
    (_pair_rules_kernel.keep_right_angles)."""
    sim = Simulation(make(dict(_matrix_doc("pillar_forest"), seed=1, avoidance={"kind": "priority_orca"})), keep_events=True).run()
    assert not [e for e in sim.events if e["type"] == "contact"]
    reached = {e["robot"]: e["t"] for e in sim.events if e["type"] == "goal_reached"}
    assert len(reached) == 24 and reached["r03"] < 8.0, reached.get("r03")


def test_a_parked_robot_pushed_behind_a_pillar_gets_home():
    """pillar_forest, held-out seed 102: a parked robot pushed 1.2 m off its goal, a pillar
    between it and the goal. It kept right for the pillar every other step and slid to and fro
    along it for the last 16 s. A parked robot on its way home does not keep right for an
    obstacle (_pair_rules_kernel.keep_right_angles): ORCA slides it round the pillar."""
    contacts, off = _family("pillar_forest", 102)
    assert not contacts
    assert np.all(off <= R), off.max()


def test_a_robot_waiting_for_its_goal_lets_one_it_pressed_against_a_wall_get_room():
    """t_junction seed 505: a parked robot 0.24 m off its own goal (home, within tolerance) sat
    beside the goal of a late arrival, pressed against the lobby's wall by it; told to step
    aside, its program had no room, and the late one stood 0.8 m from its goal for the last
    25 s. A robot waiting for its goal yields too when one on it had no room
    (PriorityORCA._goal_blockers)."""
    contacts, off = _family("t_junction", 505)
    assert not contacts and off.max() < R


def test_a_goal_beside_a_pillar_behind_it_is_reached_by_a_detour():
    """pillar_forest seed 706: a goal 0.63 m from a pillar's centre, inside the detour grid's
    margin of it, and the robot on the pillar's far side oscillating there for 30 s; the
    detour now leads to the free cell nearest the goal (detour.py)."""
    contacts, off = _family("pillar_forest", 706)
    assert not contacts and off.max() < R


def test_parked_robots_with_no_room_to_step_aside_get_it_from_their_parked_neighbours():
    """evacuation_30 seed 702: a late arrival's way home ran between two parked robots 0.5 m
    apart, each told to step off it and each with no room, its goal neighbours parked at their
    margins; it stood 0.9 m from its goal for the last 30 s. The parked robots in the way of a
    parked one stepping aside with no room step off its way in turn (PriorityORCA._make_way)."""
    contacts, off = _family("evacuation_30", 702)
    assert not contacts and off.max() < R


def test_a_robot_held_by_two_others_does_not_drive_on_into_a_carts_path():
    """intersection seed 902: a robot between the one behind it and one crossing ahead found no
    velocity for all its pairs at the full horizon; halving the horizon of every pair, the
    cart's too, it kept 1 m/s into the cart's path (2 contacts). Pairs with a moving obstacle
    are now relaxed last, after the robot's others are at their shortest
    (_orca_waves_kernel.solve_waves)."""
    contacts, off = _family("intersection", 902)
    # the carts bounce off the arena's bounds at the end (cart-wall contacts): robots' only
    assert not [c for c in contacts if not c["a"].startswith("cart")] and off.max() < R
