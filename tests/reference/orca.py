"""numpy references of the ORCA kernels (policies/_orca_lp_kernel.py, _orca_waves_kernel.py):
the batched formulation they replaced, kept here as the oracle their bit-for-bit tests
compare against (tests/test_orca_lp.py, test_orca_waves.py, test_policies_orca.py).

- `pair_halfplanes`: ORCA's half-planes of many pairs as arrays (_orca_waves_kernel._halfplane
  is the same formulas for one pair, operation for operation);
- `pack` and `best`: constraints scattered into padded (M, K) arrays and the batched program
  (the compiled walk, _orca_lp_kernel.nearest_feasible, over every robot);
- `enumerate_best`: the exhaustive enumeration the walk must agree with;
- `waves`, `program`, `solve`: PriorityORCA's former numpy solve, which
  _orca_waves_kernel.solve_waves must reproduce to the last bit.
"""
from __future__ import annotations

import numpy as np

from collision_course.policies._orca_lp_kernel import EPS, nearest_feasible
from collision_course.policies.orca_core import clipped


def _det(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def pair_halfplanes(rel_pos, rel_vel, R, v_self, alpha, tau: float, dt: float):
    """ORCA half-planes for robots with velocity v_self against neighbours (arrays of pairs).

    rel_pos = p_other - p_self, rel_vel = v_self - v_other, R the combined radius, alpha the
    share of the avoidance this robot takes (RVO2: 1/2). Follows RVO2's Agent.cc geometry:
    project the relative velocity onto the truncated cone's cut-off circle or nearer leg, u
    is the smallest change that leaves the velocity obstacle, the line passes through
    v_self + alpha u. Overlapping pairs use the time step as horizon, to separate now.
    """
    dist_sq = (rel_pos * rel_pos).sum(-1)
    R_sq = R * R
    apart = dist_sq > R_sq
    inv = np.where(apart, 1.0 / tau, 1.0 / dt)[:, None]
    w = rel_vel - inv * rel_pos
    w_len_sq = (w * w).sum(-1)
    dot1 = (w * rel_pos).sum(-1)
    on_circle = ~apart | ((dot1 < 0) & (dot1 * dot1 > R_sq * w_len_sq))
    # cut-off circle (or overlap): u along w
    w_len = np.sqrt(np.maximum(w_len_sq, 1e-300))
    unit_w = w / w_len[:, None]
    u_circle = ((R * inv[:, 0] - w_len)[:, None]) * unit_w
    n_circle = unit_w
    # legs
    leg = np.sqrt(np.maximum(dist_sq - R_sq, 0.0))
    px, py = rel_pos[:, 0], rel_pos[:, 1]
    left = _det(rel_pos, w) > 0
    d_left = np.column_stack((px * leg - py * R, px * R + py * leg))
    d_right = -np.column_stack((px * leg + py * R, -px * R + py * leg))
    direction = np.where(left[:, None], d_left, d_right) / np.maximum(dist_sq, 1e-300)[:, None]
    u_leg = (rel_vel * direction).sum(-1)[:, None] * direction - rel_vel
    n_leg = np.column_stack((-direction[:, 1], direction[:, 0]))
    u = np.where(on_circle[:, None], u_circle, u_leg)
    n = np.where(on_circle[:, None], n_circle, n_leg)
    point = v_self + alpha[:, None] * u
    return n, (n * point).sum(-1)


def pack(owner: np.ndarray, n: np.ndarray, b: np.ndarray, weight: np.ndarray, m: int, k_max: int):
    """Scatter constraints of robots `owner` (sorted) into padded (m, K) arrays; K <= k_max + walls."""
    counts = np.bincount(owner, minlength=m)
    K = max(int(counts.max()) if len(owner) else 0, 1)
    start = np.concatenate(([0], np.cumsum(counts)[:-1]))
    slot = np.arange(len(owner)) - start[owner]
    N = np.zeros((m, K, 2))
    B = np.zeros((m, K))
    W = np.zeros((m, K))
    mask = np.zeros((m, K), bool)
    N[owner, slot], B[owner, slot], W[owner, slot], mask[owner, slot] = n, b, weight, True
    return N, B, W, mask


def best(vpref, vmax, N, B, mask):
    """Nearest feasible candidate per robot, and whether one exists.

    The answer is the candidate an exhaustive enumeration would pick (the nearest one that
    every real half-plane admits within EPS and the disc within 1e-9; the first of equals in
    the fixed order preferred velocity, projections, circle crossings, line pairs), but found
    by one compiled pass per robot with branch and bound, in O(K) memory instead of M*K^3.
    """
    vpref = np.ascontiguousarray(vpref, dtype=np.float64)
    vmax = np.ascontiguousarray(vmax, dtype=np.float64)
    c0 = clipped(vpref, vmax)
    if B.shape[1] == 0:
        return c0, np.hypot(c0[:, 0], c0[:, 1]) <= vmax * (1 + 1e-9) + EPS
    return nearest_feasible(vpref, c0, vmax, np.ascontiguousarray(N, dtype=np.float64),
                            np.ascontiguousarray(B, dtype=np.float64),
                            np.ascontiguousarray(mask, dtype=np.bool_))


def waves(i, j, edge, n):
    """Wave of each robot: 0 without higher-priority neighbours (edges i <- j), else one more
    than the latest of theirs (Jacobi sweeps to the fixed point, at most n)."""
    wave = np.zeros(n, np.int64)
    src, dst = j[edge], i[edge]
    for _ in range(n):
        new = wave.copy()
        np.maximum.at(new, dst, wave[src] + 1)
        if np.array_equal(new, wave):
            break
        wave = new
    return wave


def program(rows, nr, k_max, i, alpha, rel_pos, rel_vel, R, v_self, tau, walls, vpref, vmax, dt):
    """One wave's programs: its robots' half-planes built and packed as arrays, solved batched."""
    solve_me = np.zeros(nr, bool)
    solve_me[rows] = True
    keep = (alpha > 0) & solve_me[i]
    n, b = pair_halfplanes(rel_pos[keep], rel_vel[keep], R[keep], v_self[keep],
                            alpha[keep], tau[keep], dt)
    wo, wn, wb = walls
    wk = solve_me[wo]
    owner = np.concatenate((i[keep], wo[wk]))
    order = np.argsort(owner, kind="stable")
    slot = np.full(nr, -1)
    slot[rows] = np.arange(len(rows))
    N, B, _, mask = pack(slot[owner[order]], np.concatenate((n, wn[wk]))[order],
                         np.concatenate((b, wb[wk]))[order], np.ones(len(owner)), len(rows), k_max)
    return best(vpref[rows], vmax[rows], N, B, mask)


def enumerate_best(vpref, vmax, N, B, mask):
    """Every candidate optimum of every robot built as arrays (M*K^3 memory), the nearest
    feasible one kept: the exhaustive enumeration the program kernel replaced."""
    M, K = B.shape
    speed = np.hypot(vpref[:, 0], vpref[:, 1])
    c0 = vpref * np.minimum(1.0, vmax / np.maximum(speed, 1e-300))[:, None]
    proj = vpref[:, None, :] + (B - (N * vpref[:, None, :]).sum(-1))[..., None] * N
    foot = B[..., None] * N
    half = np.sqrt(np.maximum(vmax[:, None] ** 2 - B * B, 0.0))
    tangent = np.stack((-N[..., 1], N[..., 0]), axis=-1)
    ok_circle = mask & (np.abs(B) <= vmax[:, None])
    a, c = np.triu_indices(K, 1)
    nk, nl, bk, bl = N[:, a], N[:, c], B[:, a], B[:, c]
    det = _det(nk, nl)
    good = np.abs(det) > 1e-9
    sdet = np.where(good, det, 1.0)
    cross = np.stack(((bk * nl[..., 1] - bl * nk[..., 1]) / sdet,
                      (nk[..., 0] * bl - nl[..., 0] * bk) / sdet), -1)
    cands = np.concatenate((c0[:, None], proj, foot + half[..., None] * tangent,
                            foot - half[..., None] * tangent, cross), axis=1)
    valid = np.concatenate((np.ones((M, 1), bool), mask, ok_circle, ok_circle,
                            mask[:, a] & mask[:, c] & good), axis=1)
    reach = np.einsum("mck,mjk->mcj", cands, N)       # n . v, no BLAS: plain products and sums
    worst = (np.where(mask, B, -np.inf)[:, None, :] - reach).max(-1)
    ok = valid & (worst <= EPS)
    ok &= np.hypot(cands[..., 0], cands[..., 1]) <= vmax[:, None] * (1 + 1e-9) + EPS
    cost = np.where(ok, ((cands - vpref[:, None, :]) ** 2).sum(-1), np.inf)
    pick = np.argmin(cost, axis=1)
    rows = np.arange(M)
    return cands[rows, pick], ok[rows, pick]


def solve(i, jr, robot_j, free, higher, alpha0, rel_pos, R, vel_i, vel_j, walls, vpref, vmax, done,
          tau0, tau_min, dt):
    """The former PriorityORCA._solve: wave by wave, every retry pass (halved horizons, stopped
    robots) made again from scratch from zero velocities."""
    nr = len(vmax)
    tau = np.full(nr, tau0)
    tau_obst = np.full(nr, tau0)
    mover_pair = ~robot_j & (np.hypot(vel_j[:, 0], vel_j[:, 1]) > 0)
    mover = np.zeros(nr, bool)
    mover[i[mover_pair]] = True
    stopped = np.zeros(nr, bool)
    while True:
        velocity = np.zeros((nr, 2))
        halted = robot_j & stopped[jr]
        live = ~done & ~stopped
        wave = waves(i, jr, higher & ~halted & live[i], nr)
        pair_tau = np.where(robot_j & ~free & ~halted & ~higher, np.minimum(tau[i], tau[jr]), tau[i])
        # a moving obstacle's pair has its own horizon, relaxed only once the robot's is at tau_min
        pair_tau = np.where(mover_pair, tau_obst[i], pair_tau)
        bad = []
        for w in range(int(wave[live].max()) + 1 if live.any() else 0):
            rows = np.flatnonzero(live & (wave == w))
            known = halted | higher
            v_other = np.where(halted[:, None], 0.0, np.where(higher[:, None], velocity[jr], vel_j))
            alpha = np.where(known, 1.0, alpha0)
            v, ok = program(rows, nr, 10, i, alpha, rel_pos, vel_i - v_other, R, vel_i, pair_tau, walls,
                             vpref, vmax, dt)
            velocity[rows] = np.where(ok[:, None], v, 0.0)
            bad.append(rows[~ok])
        bad = np.concatenate(bad) if bad else np.empty(0, np.int64)
        if not len(bad):
            break
        shrink = tau[bad] > tau_min * (1 + 1e-9)
        tau[bad[shrink]] = np.maximum(tau[bad[shrink]] / 2, tau_min)
        relax = ~shrink & mover[bad] & (tau_obst[bad] > tau_min * (1 + 1e-9))
        tau_obst[bad[relax]] = np.maximum(tau_obst[bad[relax]] / 2, tau_min)
        stopped[bad[~shrink & ~relax]] = True
    return velocity, stopped, tau
