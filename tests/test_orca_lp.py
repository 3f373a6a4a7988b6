"""The compiled ORCA program (_orca_lp_kernel) against the exhaustive enumeration it replaced.

The enumeration (tests/reference/orca.py: enumerate_best) is the former numpy implementation,
kept as the oracle: every candidate optimum of every robot built as arrays (M*K^3 memory), the nearest feasible one
kept. The kernel must pick the very same candidate, bit for bit, and the same flag.
"""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course.policies import orca_core
from reference.orca import best, enumerate_best


def _random_programs(seed, M, K, feasible_share):
    rng = np.random.default_rng(seed)
    ang = rng.uniform(0, 2 * np.pi, (M, K))
    N = np.stack((np.cos(ang), np.sin(ang)), -1)
    target = rng.uniform(-0.8, 0.8, (M, 2))
    slack = rng.uniform(-0.4, 0.3, (M, K))
    B = (N * target[:, None]).sum(-1) - slack
    B[rng.uniform(size=M) < feasible_share] -= 0.5          # some surely feasible
    mask = rng.uniform(size=(M, K)) < 0.8
    vpref = rng.uniform(-2, 2, (M, 2))
    vmax = rng.uniform(0.5, 1.5, M)
    return vpref, vmax, N, B, mask


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), K=st.integers(1, 12), share=st.floats(0, 1))
def test_kernel_picks_the_enumerations_candidate(seed, K, share):
    vpref, vmax, N, B, mask = _random_programs(seed, 50, K, share)
    got, ok = best(vpref, vmax, N, B, mask)
    want, want_ok = enumerate_best(vpref, vmax, N, B, mask)
    assert np.array_equal(ok, want_ok)
    assert np.array_equal(got, want)


def test_degenerate_programs_match():
    """Parallel and repeated lines, vpref on a line, zero constraints: ties and det ~ 0."""
    n = np.array([[1.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]])
    N = np.broadcast_to(n, (5, 4, 2)).copy()
    B = np.array([[0.2, 0.2, -0.5, 0.0], [0.2, 0.2, 0.1, 0.0], [2.0, 0.0, 0.0, 0.0],
                  [0.0, 0.0, 0.0, 0.0], [0.3, -0.3, -0.3, 0.3]])
    mask = np.array([[1, 1, 1, 1], [1, 1, 1, 0], [1, 0, 0, 0], [0, 0, 0, 0], [1, 1, 1, 1]], bool)
    vpref = np.array([[0.0, 0.0], [0.2, 0.0], [1.0, 1.0], [3.0, 0.0], [0.3, 0.3]])
    vmax = np.ones(5)
    got, ok = best(vpref, vmax, N, B, mask)
    want, want_ok = enumerate_best(vpref, vmax, N, B, mask)
    assert np.array_equal(ok, want_ok) and np.array_equal(got, want)
    assert not ok[1] and not ok[2] and ok[3]       # 0.2 <= vx <= -0.1; |v| >= 2; no constraints


def test_memory_is_linear_in_constraints():
    """max_neighbors 64 (plus walls) for 2,000 robots: the former enumeration needed ~60 GB."""
    vpref, vmax, N, B, mask = _random_programs(3, 2000, 70, 0.5)
    got, ok = best(vpref, vmax, N, B, mask)
    assert got.shape == (2000, 2) and ok.dtype == bool
    sub = slice(0, 20)
    want, want_ok = enumerate_best(vpref[sub], vmax[sub], N[sub], B[sub], mask[sub])
    assert np.array_equal(got[sub], want) and np.array_equal(ok[sub], want_ok)


def _warm_and_cold(vpref, vmax, N, B, mask, guesses):
    """nearest_one and nearest_one_warm of every program, the warm one per guess."""
    from collision_course.policies._orca_lp_kernel import Lines, nearest_one, nearest_one_warm

    c0 = orca_core.clipped(vpref, vmax)
    M, K = B.shape
    order, dist = np.empty(K, np.int64), np.empty(K)
    for m in range(M):
        lines = np.flatnonzero(mask[m]).astype(np.int64)
        count = len(lines)
        lines = np.concatenate((lines, np.zeros(K - count, np.int64)))
        args = ((vpref[m, 0], vpref[m, 1]), (c0[m, 0], c0[m, 1]), vmax[m], Lines(N[m], B[m], K, lines, count),
                (order, dist))
        cold = nearest_one(*args)
        for g in guesses(m, cold):
            warm = nearest_one_warm(*args, (float(g[0]), float(g[1])))
            assert warm[2] == cold[2] and np.array_equal(np.array(warm[:2]), np.array(cold[:2])), (m, g)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), K=st.integers(1, 12), share=st.floats(0, 1))
def test_a_warm_guess_never_changes_the_answer(seed, K, share):
    """Any guess (the answer itself, a point a hair inside or outside it, the preferred
    velocity, random points, points on a constraint line) gives nearest_one's answer bit for bit."""
    vpref, vmax, N, B, mask = _random_programs(seed, 40, K, share)
    rng = np.random.default_rng(seed + 1)

    def guesses(m, cold):
        answer = np.array(cold[:2])
        k = int(rng.integers(K))
        on_line = N[m, k] * B[m, k]                          # the foot of line k from the origin
        return [answer, answer * (1 - 1e-9), answer * (1 + 1e-7) + 1e-8, vpref[m], on_line,
                *rng.uniform(-1.5, 1.5, (4, 2))]

    _warm_and_cold(vpref, vmax, N, B, mask, guesses)


def test_a_warm_guess_on_degenerate_programs():
    n = np.array([[1.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]])
    N = np.broadcast_to(n, (5, 4, 2)).copy()
    B = np.array([[0.2, 0.2, -0.5, 0.0], [0.2, 0.2, 0.1, 0.0], [2.0, 0.0, 0.0, 0.0],
                  [0.0, 0.0, 0.0, 0.0], [0.3, -0.3, -0.3, 0.3]])
    mask = np.array([[1, 1, 1, 1], [1, 1, 1, 0], [1, 0, 0, 0], [0, 0, 0, 0], [1, 1, 1, 1]], bool)
    vpref = np.array([[0.0, 0.0], [0.2, 0.0], [1.0, 1.0], [3.0, 0.0], [0.3, 0.3]])
    grid = [np.array([x, y]) for x in (-0.5, -0.3, 0.0, 0.2, 0.3) for y in (-0.3, 0.0, 0.3)]
    _warm_and_cold(vpref, np.ones(5), N, B, mask, lambda m, cold: [np.array(cold[:2]), *grid])
