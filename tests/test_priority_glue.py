"""The priority policy's per-step glue, made cheaper, gives what the plain numpy gave."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course.policies.clearance import closest_gap
from collision_course.policies.priority import PriorityAvoidance, conflict_flags
from collision_course.sim.geometry import pair_difference
from collision_course.sim.types import SLOW, SPEED_UP, TURN, Command


def conflict_flags_reference(i, j, table, mode: str) -> np.ndarray:
    """The former conflict_flags, by np.bitwise_or.at."""
    flags = np.zeros(table.n_robots, dtype=np.int8)
    if len(i) == 0:
        return flags
    pi, pj = table.priority[i], table.priority[j]
    robot_j = j < table.n_robots
    lower = np.where(pi < pj, i, j)
    higher = np.where(pi < pj, j, i)
    unequal = pi != pj
    if mode == "slow":
        np.bitwise_or.at(flags, lower[unequal & (lower < table.n_robots)], SLOW)
    else:
        np.bitwise_or.at(flags, higher[unequal & robot_j], SPEED_UP)
        np.bitwise_or.at(flags, lower[unequal & ~robot_j], SLOW)
    turner = np.where(table.id_rank[i] < table.id_rank[j], i, j)[~unequal]
    np.bitwise_or.at(flags, turner, TURN)
    flags[(flags & SLOW) != 0] &= ~np.int8(SPEED_UP)
    return flags


def table_of(rng, n, nr):
    prio = np.concatenate((rng.integers(0, 3, nr).astype(float), np.full(n - nr, np.inf)))
    return SimpleNamespace(n=n, n_robots=nr, priority=prio, id_rank=rng.permutation(n),
                           radius=rng.uniform(0.1, 0.5, n))


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 40), robots=st.integers(1, 40),
       k=st.integers(0, 200), mode=st.sampled_from(["slow", "speed_up"]))
def test_conflict_flags_equal_the_ufunc_at_version(seed, n, robots, k, mode):
    """Repeated robots (many conflicts each) get each bit once, as bitwise_or.at gave it."""
    rng = np.random.default_rng(seed)
    nr = min(robots, n)
    table = table_of(rng, n, nr)
    i = rng.integers(0, nr, k)
    j = rng.integers(0, n, k)
    keep = i != j
    i, j = np.minimum(i, j)[keep], np.maximum(i, j)[keep]
    assert np.array_equal(conflict_flags(i, j, table, mode), conflict_flags_reference(i, j, table, mode))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), m=st.integers(1, 30), steps=st.integers(1, 6), other=st.booleans())
def test_candidate_velocities_equal_the_direct_formula(seed, m, steps, other):
    rng = np.random.default_rng(seed)
    policy = SimpleNamespace(options=SimpleNamespace(turn_angle=30.0, turn_steps=steps, other_side=other,
                                                     factor=0.5))
    heading, speed = rng.uniform(-4, 4, m), rng.uniform(0, 2, m)
    H, S = PriorityAvoidance._candidates(policy, heading, speed, rng.choice([-1.0, 1.0], m))
    expect = S[..., None] * np.stack((np.cos(H), np.sin(H)), axis=-1)
    got = PriorityAvoidance._candidate_velocities(policy, H, S)
    assert got.shape == expect.shape
    assert np.array_equal(got, expect) and np.array_equal(np.signbit(got), np.signbit(expect))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 60), robots=st.integers(1, 60), k=st.integers(0, 300))
def test_release_check_equals_the_full_velocity_version(seed, n, robots, k):
    """Preferred velocities gathered for the pairs only, the gap compiled from 64 pairs: the
    same verdicts as building every body's velocity and taking closest_gap."""
    rng = np.random.default_rng(seed)
    nr = min(robots, n)
    table = table_of(rng, n, nr)
    policy = SimpleNamespace(table=table, options=SimpleNamespace(horizon=3.0, release_clearance=0.25),
                             _preferred_or_sensed=PriorityAvoidance._preferred_or_sensed)
    obs = SimpleNamespace(pos=rng.uniform(-6, 6, (n, 2)), vel=rng.normal(0, 1, (n, 2)))
    preferred = Command(rng.uniform(-4, 4, nr), rng.uniform(0, 1.5, nr))
    a = rng.integers(0, nr, k)
    b = rng.integers(0, n, k)
    v = obs.vel.copy()
    v[:nr] = preferred.velocity
    R = table.radius[a] + table.radius[b]
    expect = closest_gap(pair_difference(obs.pos, a, b), pair_difference(v, a, b), R, 3.0) < 0.25
    assert np.array_equal(PriorityAvoidance._unsafe_release(policy, a, b, obs, preferred), expect)
