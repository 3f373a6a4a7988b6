"""ORCA (van den Berg et al. 2011) in numpy, batched over robots and their constraints.

Each robot's new velocity is the point nearest its preferred velocity inside its speed disc
and every half-plane n . v >= b its neighbours impose. Instead of RVO2's incremental solver
per robot, all robots are solved at once: the optimum of that small quadratic program lies at
one of a few candidates (the preferred velocity clipped to the disc; its projection onto each
line; each line's crossings with the circle; each pairwise line intersection). A compiled
kernel (_orca_lp_kernel.py) walks them per robot in a fixed order and keeps the nearest feasible
one, checking feasibility only for candidates nearer than the best so far and skipping line
pairs that cannot be nearer (a pair's crossing is no nearer than either line). `best` says where the
half-planes leave no room; what to do then (a shorter horizon, then stopping) is the policy's
choice (priority_orca.py): a least-violation velocity was measured to be what made contacts.

Half-planes are kept as (n, b) with |n| = 1. Padded (M, K) arrays carry K constraints per
robot; `mask` marks the real ones.

priority_orca does not go through these batched arrays any more: `solve_waves` makes its
whole solve (waves, programs, retries) one compiled call (_orca_waves_kernel.py) that builds each
robot's program straight into scratch with pair_halfplanes' operations and solves it with
the same walk as `best`. The batched functions stay the reference the kernels are tested
against (tests/test_orca_waves_kernel.py, tests/test_orca_lp_kernel.py).
"""
from __future__ import annotations

import numpy as np

EPS = 1e-7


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


def wall_halfplanes(gap, normal, tau_obst: float, dt: float):
    """A locally flat wall: approach it no faster than gap / tau_obst (leave it at -gap / dt if inside)."""
    b = np.where(gap > 0, -gap / tau_obst, -gap / dt)
    return normal, b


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


def clipped(vpref, vmax):
    """The preferred velocity clipped to the speed disc: candidate 0 of every program."""
    speed = np.hypot(vpref[:, 0], vpref[:, 1])
    return vpref * np.minimum(1.0, vmax / np.maximum(speed, 1e-300))[:, None]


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
    from ._orca_lp_kernel import nearest_feasible  # numba is imported (and compiled) on first use only
    return nearest_feasible(vpref, c0, vmax, np.ascontiguousarray(N, dtype=np.float64),
                            np.ascontiguousarray(B, dtype=np.float64),
                            np.ascontiguousarray(mask, dtype=np.bool_))


def solve_waves(i, j, robot_j, free, higher, alpha0, rel_pos, R, vel_i, vel_j, walls,
                vpref, vmax, done, tau: float, tau_min, dt: float, halt=None):
    """priority_orca's whole solve (waves, programs, horizon halving, stops) in one compiled call.

    Pairs (i, j) of robot i and neighbour j (clipped to robot indices: j only counts where
    robot_j) with their per-pair arrays, walls as (owner, n, b), per robot vpref, vmax, done;
    every robot starts at horizon `tau`, halved down to `tau_min` (a number, or one per robot)
    before it stops. Returns
    (velocity, stopped, tau). `halt` (per robot, default zero) is the velocity a robot that
    stops really has (a driven robot brakes within its limits); the rules are priority_orca._solve's; _orca_waves_kernel.py says why
    the kernel returns what the per-wave numpy programs returned, bit for bit.
    """
    from ._orca_waves_kernel import solve_waves as kernel  # numba is imported (and compiled) on first use only

    f8, b1, i8 = np.float64, np.bool_, np.int64
    vpref = np.ascontiguousarray(vpref, dtype=f8)
    vmax = np.ascontiguousarray(vmax, dtype=f8)
    wo, wn, wb = walls
    c = np.ascontiguousarray
    return kernel(c(i, dtype=i8), c(j, dtype=i8), c(robot_j, dtype=b1), c(free, dtype=b1), c(higher, dtype=b1),
                  c(alpha0, dtype=f8), c(rel_pos, dtype=f8).reshape(-1, 2), c(R, dtype=f8),
                  c(vel_i, dtype=f8).reshape(-1, 2), c(vel_j, dtype=f8).reshape(-1, 2),
                  c(wo, dtype=i8), c(wn, dtype=f8).reshape(-1, 2), c(wb, dtype=f8),
                  vpref, clipped(vpref, vmax), vmax, c(done, dtype=b1), float(tau),
                  np.broadcast_to(np.asarray(tau_min, dtype=f8), vmax.shape).copy(), float(dt),
                  np.zeros((len(vmax), 2)) if halt is None else c(halt, dtype=f8).reshape(-1, 2))
