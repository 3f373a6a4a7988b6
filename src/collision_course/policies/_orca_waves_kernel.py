"""Compiled kernel of priority_orca's solver: waves, per-robot ORCA programs and the retries
(halve the horizon, then stop) for all robots in one call.

Why a kernel: the numpy version built every wave's half-planes, masked all pairs and packed
the constraints into padded arrays once per wave and again for every retry pass: about 18
such calls a step on the dense bench world, each touching every pair. Here each robot's
program is built straight into O(K) scratch from its own rows (pairs grouped by robot once),
and a retry pass solves again only the robots whose program can have changed:
- the robot itself was bad (its horizon was halved);
- a neighbour stopped (the pair then counts it as halted), or an equal-share neighbour's
  horizon became shorter than the robot's own (the pair uses the shorter one);
- a higher-priority neighbour's new velocity changed in this pass (robots are visited in
  wave order, so it is final by then).
Every other robot's program is the same as in the previous pass, bit for bit, so its answer
is too. Should the higher-priority edges ever form a cycle (they cannot while priorities are
strict along them), the waves do not settle and that pass and all later ones solve every
robot from zero velocities, as the numpy version did.

Same formulas in the same order as the reference pair_halfplanes (no fastmath, no contraction:
numba leaves IEEE operations as written), the constraints of each robot in the order the
numpy version packed them (its pairs in input order, then its walls), and the same program
(_orca_lp_kernel.nearest_one), so the velocities are identical to the last bit
(tests/test_orca_waves.py checks this against the numpy version on random inputs).

reference: tests/reference/orca.py:solve (with its pair_halfplanes, waves, pack and best).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..sim._sort_kernel import group
from ._orca_lp_kernel import Lines, nearest_one_warm
from .orca_inputs import HalfPlanes, Horizon, OrcaPairs, OrcaRobots
from .tolerances import DIV_GUARD, ROUNDING  # globals: numba freezes them into the kernel


@njit(cache=True)
def _halfplane(p: tuple[float, float], rv: tuple[float, float], R: float, vs: tuple[float, float], alpha: float,
               tau: float, dt: float) -> tuple[float, float, float]:
    """reference pair_halfplanes for one pair, operation for operation: (nx, ny, b), for the
    relative position p and velocity rv, the combined radius R, the robot's own velocity vs."""
    px, py = p
    rvx, rvy = rv
    vsx, vsy = vs
    dist_sq = px * px + py * py
    R_sq = R * R
    apart = dist_sq > R_sq
    inv = 1.0 / tau if apart else 1.0 / dt
    wx = rvx - inv * px
    wy = rvy - inv * py
    w_len_sq = wx * wx + wy * wy
    dot1 = wx * px + wy * py
    if (not apart) or (dot1 < 0 and dot1 * dot1 > R_sq * w_len_sq):
        w_len = math.sqrt(max(w_len_sq, DIV_GUARD))
        nx = wx / w_len
        ny = wy / w_len
        s = R * inv - w_len
        ux = s * nx
        uy = s * ny
    else:
        leg = math.sqrt(max(dist_sq - R_sq, 0.0))
        if px * wy - py * wx > 0:
            dx = px * leg - py * R
            dy = px * R + py * leg
        else:
            dx = -(px * leg + py * R)
            dy = -(-px * R + py * leg)
        d_sq = max(dist_sq, DIV_GUARD)
        dx = dx / d_sq
        dy = dy / d_sq
        proj = rvx * dx + rvy * dy
        ux = proj * dx - rvx
        uy = proj * dy - rvy
        nx = -dy
        ny = dx
    pointx = vsx + alpha * ux
    pointy = vsy + alpha * uy
    return nx, ny, nx * pointx + ny * pointy


@njit(cache=True)
def _waves(i: np.ndarray, j: np.ndarray, edge: np.ndarray, n: int) -> tuple[np.ndarray, bool]:
    """reference waves (Jacobi sweeps to the fixed point, at most n), and whether it settled."""
    wave = np.zeros(n, np.int64)
    new = np.zeros(n, np.int64)
    for _ in range(n):
        for r in range(n):
            new[r] = wave[r]
        for q in range(len(i)):
            if edge[q] and wave[j[q]] + 1 > new[i[q]]:
                new[i[q]] = wave[j[q]] + 1
        same = True
        for r in range(n):
            if new[r] != wave[r]:
                same = False
                break
        if same:
            return wave, True
        for r in range(n):
            wave[r] = new[r]
    return wave, n == 0


@njit(cache=True)
def _same(a: float, b: float) -> bool:
    """Bitwise equality of two floats as far as later arithmetic can tell (signed zeros too)."""
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


@njit(cache=True)
def solve_waves(pairs: OrcaPairs, walls: HalfPlanes, robots: OrcaRobots, c0: np.ndarray,
                horizon: Horizon) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(velocity, stopped, tau) of priority_orca._solve's loop; see the module doc.

    The inputs are orca_inputs.py's, as orca_core.solve_waves makes them contiguous; c0 is
    each robot's vpref clipped to its disc (orca_core.clipped), the first candidate of its
    program.
    """
    i, jr, robot_j, free, higher, alpha0, rel_pos, R, vel_i, vel_j = pairs
    wo, wn, wb = walls
    vpref, vmax, done, tau_min, halt = robots
    tau0, dt = horizon
    nr = len(vmax)
    P = len(i)
    pstart, prow = group(i, nr)
    wstart, wrow = group(wo, nr)
    cap = 1
    for r in range(nr):
        c = pstart[r + 1] - pstart[r] + wstart[r + 1] - wstart[r]
        if c > cap:
            cap = c
    n = np.zeros((cap, 2))
    b = np.zeros(cap)
    lines = np.arange(cap)
    order = np.empty(cap, np.int64)
    dist = np.empty(cap)

    tau = np.empty(nr)
    tau_obst = np.empty(nr)        # the horizon of the robot's pairs with moving obstacles
    mover = np.zeros(nr, np.bool_)  # it has such a pair
    for r in range(nr):
        tau[r] = tau0
        tau_obst[r] = tau0
    for q in range(len(i)):
        if not robot_j[q] and (vel_j[q, 0] != 0.0 or vel_j[q, 1] != 0.0):
            mover[i[q]] = True
    stopped = np.zeros(nr, np.bool_)
    velocity = np.zeros((nr, 2))
    ok = np.ones(nr, np.bool_)
    live = np.zeros(nr, np.bool_)
    dirty = np.zeros(nr, np.bool_)
    changed = np.zeros(nr, np.bool_)
    moved = np.zeros(nr, np.bool_)          # horizon or stopped state changed after a pass
    halted = np.zeros(P, np.bool_)
    edge = np.zeros(P, np.bool_)
    new_v = np.zeros((nr, 2))
    new_ok = np.zeros(nr, np.bool_)
    solved = np.zeros(nr, np.bool_)         # velocity[r] is an answer of an earlier pass
    for r in range(nr):
        dirty[r] = not done[r]
    scratch = False
    first = True
    top = -1
    wstart_ = np.zeros(1, np.int64)
    wrows = np.zeros(0, np.int64)
    while True:
        for r in range(nr):
            live[r] = not done[r] and not stopped[r]
        for q in range(P):
            halted[q] = robot_j[q] and stopped[jr[q]]
            edge[q] = higher[q] and not halted[q] and live[i[q]]
        if first or scratch:
            # later passes only lose edges, so once settled the first waves stay an order in
            # which every robot comes after its higher-priority neighbours
            wave, settled = _waves(i, jr, edge, nr)
            first = False
            scratch = scratch or not settled  # answers of an unsettled pass are no cache
            top = -1
            for r in range(nr):
                if live[r] and wave[r] > top:
                    top = wave[r]
            for r in range(nr):
                if not live[r]:
                    wave[r] = top + 1
            wstart_, wrows = group(wave, top + 2)
        if scratch:                           # the numpy version's pass, from zero velocities
            for r in range(nr):
                velocity[r, 0], velocity[r, 1] = 0.0, 0.0
                dirty[r] = live[r]
        for r in range(nr):
            changed[r] = False
        for w in range(top + 1):
            for t in range(wstart_[w], wstart_[w + 1]):
                r = wrows[t]
                if not live[r]:
                    continue
                need = dirty[r]
                if not need:
                    for u in range(pstart[r], pstart[r + 1]):
                        q = prow[u]
                        if higher[q] and not halted[q] and changed[jr[q]]:
                            need = True
                            break
                if not need:
                    continue
                cnt = 0
                for u in range(pstart[r], pstart[r + 1]):
                    q = prow[u]
                    known = halted[q] or higher[q]
                    alpha = 1.0 if known else alpha0[q]
                    if not alpha > 0:
                        continue
                    if halted[q]:
                        ox, oy = halt[jr[q], 0], halt[jr[q], 1]
                    elif higher[q]:
                        ox, oy = velocity[jr[q], 0], velocity[jr[q], 1]
                    else:
                        ox, oy = vel_j[q, 0], vel_j[q, 1]
                    if robot_j[q] and not free[q] and not halted[q] and not higher[q]:
                        ptau = min(tau[r], tau[jr[q]])
                    elif not robot_j[q] and (vel_j[q, 0] != 0.0 or vel_j[q, 1] != 0.0):
                        ptau = tau_obst[r]
                    else:
                        ptau = tau[r]
                    n[cnt, 0], n[cnt, 1], b[cnt] = _halfplane(
                        (rel_pos[q, 0], rel_pos[q, 1]), (vel_i[q, 0] - ox, vel_i[q, 1] - oy), R[q],
                        (vel_i[q, 0], vel_i[q, 1]), alpha, ptau, dt)
                    cnt += 1
                for u in range(wstart[r], wstart[r + 1]):
                    k = wrow[u]
                    n[cnt, 0], n[cnt, 1], b[cnt] = wn[k, 0], wn[k, 1], wb[k]
                    cnt += 1
                # the guess that bounds the walk (nearest_one_warm: the same answer): the
                # robot's answer of the previous pass, else its velocity now
                if solved[r]:
                    wx, wy = velocity[r, 0], velocity[r, 1]
                elif pstart[r + 1] > pstart[r]:
                    wx, wy = vel_i[prow[pstart[r]], 0], vel_i[prow[pstart[r]], 1]
                else:
                    wx, wy = c0[r, 0], c0[r, 1]
                vx, vy, good = nearest_one_warm((vpref[r, 0], vpref[r, 1]), (c0[r, 0], c0[r, 1]), vmax[r],
                                                Lines(n, b, cap, lines, cnt), (order, dist), (wx, wy))
                solved[r] = good
                if not good:
                    vx, vy = 0.0, 0.0
                new_v[r, 0], new_v[r, 1], new_ok[r] = vx, vy, good
                dirty[r] = True               # marks this wave's solved robots until committed
            # commit after the wave: robots of one wave read only earlier waves' velocities
            for t in range(wstart_[w], wstart_[w + 1]):
                r = wrows[t]
                if dirty[r]:
                    changed[r] = not (_same(new_v[r, 0], velocity[r, 0]) and _same(new_v[r, 1], velocity[r, 1]))
                    velocity[r, 0], velocity[r, 1], ok[r] = new_v[r, 0], new_v[r, 1], new_ok[r]
                    dirty[r] = False
        any_bad = False
        for r in range(nr):
            moved[r] = False
        for r in range(nr):
            if live[r] and not ok[r]:
                any_bad = True
                moved[r] = True
                # the pairs with moving obstacles (they never yield) are relaxed last: first the
                # robot's other pairs down to tau_min, then those (all halved together, a cart's
                # constraint let a robot held by two others drive on into its path:
                # intersection seed 902)
                if tau[r] > tau_min[r] * (1 + ROUNDING):
                    tau[r] = max(tau[r] / 2, tau_min[r])
                elif mover[r] and tau_obst[r] > tau_min[r] * (1 + ROUNDING):
                    tau_obst[r] = max(tau_obst[r] / 2, tau_min[r])
                else:
                    stopped[r] = True
                    velocity[r, 0], velocity[r, 1] = halt[r, 0], halt[r, 1]
                    new_v[r, 0], new_v[r, 1] = halt[r, 0], halt[r, 1]   # what a later commit copies
        if not any_bad:
            break
        for r in range(nr):
            dirty[r] = moved[r]
        # a neighbour's program changed only through a pair that the move touches: a robot
        # that stopped now counts as halted to all; a shorter horizon matters only to an
        # equal-share pair (the pair's horizon is the shorter of the two) where it is shorter
        # than the neighbour's own (a higher-priority robot's new velocity is tracked as
        # `changed`; a lower-priority one imposes nothing)
        for q in range(P):
            b_ = jr[q]
            if robot_j[q] and moved[b_]:
                if stopped[b_]:
                    dirty[i[q]] = True
                elif not free[q] and not higher[q] and alpha0[q] > 0 and tau[b_] < tau[i[q]]:
                    dirty[i[q]] = True
    return velocity, stopped, tau
