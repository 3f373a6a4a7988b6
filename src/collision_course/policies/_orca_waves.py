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

Same formulas in the same order as orca_core.pair_halfplanes (no fastmath, no contraction:
numba leaves IEEE operations as written), the constraints of each robot in the order the
numpy version packed them (its pairs in input order, then its walls), and the same program
(_orca_lp.nearest_one), so the velocities are identical to the last bit
(tests/test_orca_waves.py checks this against the numpy version on random inputs).

Also here, for the same policy: its neighbour sets (`nearest_within`, the k nearest bodies
without a KD-tree; `symmetric_pairs`, those pairs made symmetric), each one pass over all
robots with O(k) scratch a robot.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._orca_lp import nearest_one_warm


@njit(cache=True)
def _group(owner, n):
    """Stable counting sort of rows by owner: start (n + 1) and the rows in that order."""
    start = np.zeros(n + 1, np.int64)
    for q in range(len(owner)):
        start[owner[q] + 1] += 1
    for r in range(n):
        start[r + 1] += start[r]
    fill = start[:n].copy()
    rows = np.empty(len(owner), np.int64)
    for q in range(len(owner)):
        rows[fill[owner[q]]] = q
        fill[owner[q]] += 1
    return start, rows


@njit(cache=True)
def _halfplane(px, py, rvx, rvy, R, vsx, vsy, alpha, tau, dt):
    """orca_core.pair_halfplanes for one pair, operation for operation: (nx, ny, b)."""
    dist_sq = px * px + py * py
    R_sq = R * R
    apart = dist_sq > R_sq
    inv = 1.0 / tau if apart else 1.0 / dt
    wx = rvx - inv * px
    wy = rvy - inv * py
    w_len_sq = wx * wx + wy * wy
    dot1 = wx * px + wy * py
    if (not apart) or (dot1 < 0 and dot1 * dot1 > R_sq * w_len_sq):
        w_len = math.sqrt(max(w_len_sq, 1e-300))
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
        d_sq = max(dist_sq, 1e-300)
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
def _waves(i, j, edge, n):
    """priority_orca._waves (Jacobi sweeps to the fixed point, at most n), and whether it settled."""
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
def _same(a, b):
    """Bitwise equality of two floats as far as later arithmetic can tell (signed zeros too)."""
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


@njit(cache=True)
def solve_waves(i, jr, robot_j, free, higher, alpha0, rel_pos, R, vel_i, vel_j,
                wo, wn, wb, vpref, c0, vmax, done, tau0, tau_min, dt, halt):
    """(velocity, stopped, tau) of priority_orca._solve's loop; see the module doc.

    Pairs (i, jr) with the preamble's per-pair arrays; walls as rows (wo, wn, wb) of robot wo;
    per robot vpref, c0 (vpref clipped to the disc, as orca_core.best computes it), vmax, done,
    tau_min per robot, and `halt`: what a robot that stops really does (zero, or a driven robot's hardest braking).
    """
    nr = len(vmax)
    P = len(i)
    pstart, prow = _group(i, nr)
    wstart, wrow = _group(wo, nr)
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
    for r in range(nr):
        tau[r] = tau0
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
            wstart_, wrows = _group(wave, top + 2)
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
                    else:
                        ptau = tau[r]
                    n[cnt, 0], n[cnt, 1], b[cnt] = _halfplane(
                        rel_pos[q, 0], rel_pos[q, 1], vel_i[q, 0] - ox, vel_i[q, 1] - oy, R[q],
                        vel_i[q, 0], vel_i[q, 1], alpha, ptau, dt)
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
                vx, vy, good = nearest_one_warm(vpref[r, 0], vpref[r, 1], c0[r, 0], c0[r, 1], vmax[r],
                                                n, b, cap, lines, cnt, order, dist, wx, wy)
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
                if tau[r] > tau_min[r] * (1 + 1e-9):
                    tau[r] = max(tau[r] / 2, tau_min[r])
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


@njit(cache=True)
def symmetric_pairs(idx, n, done):
    """priority_orca._neighbours' pairs from the tree's (robots, k) nearest indices (n where
    none): each active robot's neighbours other than itself, plus the mirror of every pair of
    two active robots, without repeats, sorted by (i, j), as numpy.unique of i * n + j was."""
    nr, k = idx.shape
    start = np.zeros(nr + 1, np.int64)
    for a in range(nr):
        if done[a]:
            continue
        for c in range(k):
            j = idx[a, c]
            if j >= n or j == a:
                continue
            start[a + 1] += 1
            if j < nr and not done[j]:
                start[j + 1] += 1
    for a in range(nr):
        start[a + 1] += start[a]
    fill = start[:nr].copy()
    buf = np.empty(start[nr], np.int64)
    for a in range(nr):
        if done[a]:
            continue
        for c in range(k):
            j = idx[a, c]
            if j >= n or j == a:
                continue
            buf[fill[a]] = j
            fill[a] += 1
            if j < nr and not done[j]:
                buf[fill[j]] = a
                fill[j] += 1
    out_i = np.empty(start[nr], np.int64)
    out_j = np.empty(start[nr], np.int64)
    m = 0
    for a in range(nr):
        lo, hi = start[a], start[a + 1]
        for u in range(lo + 1, hi):          # insertion sort: a row is about 2k long
            v = buf[u]
            w = u
            while w > lo and buf[w - 1] > v:
                buf[w] = buf[w - 1]
                w -= 1
            buf[w] = v
        for u in range(lo, hi):
            if u == lo or buf[u] != buf[u - 1]:
                out_i[m] = a
                out_j[m] = buf[u]
                m += 1
    return out_i[:m].copy(), out_j[:m].copy()


@njit(cache=True)
def nearest_within(pos, nr, k, reach):
    """What cKDTree(pos).query(pos[:nr], k, distance_upper_bound=reach) answers, as a set per
    row: the k nearest bodies (the robot itself among them) with squared distance below
    reach^2, the index len(pos) filling the rest. The tree breaks a tie at the k-th distance
    by the order it happens to visit the points, so rows with such a tie are flagged for the
    caller to ask the tree itself; every other row's set is fixed by the distances alone.

    A uniform grid of about one body a cell, searched ring by ring until the ring is
    farther than the (k+1)-th nearest found (or than reach): O(k) work a robot, no tree."""
    n = len(pos)
    idx = np.full((nr, k), n, np.int64)
    tie = np.zeros(nr, np.bool_)
    if nr == 0 or n == 0:
        return idx, tie
    xmin, ymin, xmax, ymax = pos[0, 0], pos[0, 1], pos[0, 0], pos[0, 1]
    for b in range(n):
        xmin, xmax = min(xmin, pos[b, 0]), max(xmax, pos[b, 0])
        ymin, ymax = min(ymin, pos[b, 1]), max(ymax, pos[b, 1])
    w, hgt = xmax - xmin, ymax - ymin
    h = max(math.sqrt(w * hgt / n), max(w, hgt) / n, 1e-6)
    gx, gy = int(w / h) + 1, int(hgt / h) + 1
    while gx * gy > 4 * n + 16:
        h *= 2.0
        gx, gy = int(w / h) + 1, int(hgt / h) + 1
    cell = np.empty(n, np.int64)
    for b in range(n):
        cx = min(int((pos[b, 0] - xmin) / h), gx - 1)
        cy = min(int((pos[b, 1] - ymin) / h), gy - 1)
        cell[b] = cy * gx + cx
    start, items = _group(cell, gx * gy)
    r2 = reach * reach
    bd = np.empty(k + 1)
    bi = np.empty(k + 1, np.int64)
    for a in range(nr):
        ax, ay = pos[a, 0], pos[a, 1]
        cx, cy = cell[a] % gx, cell[a] // gx
        fx, fy = ax - xmin - cx * h, ay - ymin - cy * h      # where in its cell (~0..h)
        m = 0
        rho = 0
        while True:
            for yy in range(cy - rho, cy + rho + 1):
                if yy < 0 or yy >= gy:
                    continue
                edge_row = yy == cy - rho or yy == cy + rho
                step = 1 if edge_row else 2 * rho
                xx = cx - rho
                while xx <= cx + rho:
                    if 0 <= xx < gx:
                        c = yy * gx + xx
                        for t in range(start[c], start[c + 1]):
                            b = items[t]
                            dx = ax - pos[b, 0]
                            dy = ay - pos[b, 1]
                            d2 = dx * dx + dy * dy
                            if not d2 < r2:
                                continue
                            if m == k + 1 and not d2 < bd[k]:
                                continue
                            u = m if m < k + 1 else k        # insertion into the k+1 nearest
                            while u > 0 and bd[u - 1] > d2:
                                if u < k + 1:
                                    bd[u], bi[u] = bd[u - 1], bi[u - 1]
                                u -= 1
                            bd[u], bi[u] = d2, b
                            if m < k + 1:
                                m += 1
                    xx += step
            # nothing unvisited is nearer than the edge of the (2 rho + 1)^2 block of cells
            reach_out = rho * h + min(fx, h - fx, fy, h - fy)
            if m == k + 1 and reach_out > math.sqrt(bd[k]) * (1 + 1e-9) + 1e-9:
                break
            if reach_out > reach * (1 + 1e-9) + 1e-9:
                break
            if cx - rho <= 0 and cy - rho <= 0 and cx + rho >= gx - 1 and cy + rho >= gy - 1:
                break
            rho += 1
        for u in range(min(m, k)):
            idx[a, u] = bi[u]
        tie[a] = m == k + 1 and bd[k - 1] == bd[k]
    return idx, tie
