"""ORCA (van den Berg et al. 2011): the entry points of priority_orca's compiled solver.

Each robot's new velocity is the point nearest its preferred velocity inside its speed disc
and every half-plane n . v >= b its neighbours and walls impose (|n| = 1). The optimum of that
small quadratic program lies at one of a few candidates (the preferred velocity clipped to
the disc; its projection onto each line; each line's crossings with the circle; each pairwise
line intersection). `solve_waves` makes priority_orca's whole solve (waves, programs, retries)
one compiled call (_orca_waves_kernel.py): it builds each robot's half-planes straight into
scratch and walks the candidates per robot in a fixed order (_orca_lp_kernel.py), keeping the
nearest feasible one. Where the half-planes leave no room, what to do (a shorter horizon, then
stopping) is the policy's choice: a least-violation velocity was measured to be what made
contacts.

reference: tests/reference/orca.py (the batched numpy formulation: pair_halfplanes, pack,
best, solve).
"""
from __future__ import annotations

import numpy as np

from .orca_inputs import HalfPlanes, Horizon, OrcaPairs, OrcaRobots
from .tolerances import DIV_GUARD

__all__ = ["HalfPlanes", "Horizon", "OrcaPairs", "OrcaRobots", "avoid_all", "clipped", "corner_halfplanes",
           "solve_waves", "wall_halfplanes"]


def wall_halfplanes(gap, normal, tau_obst: float, dt: float):
    """A locally flat wall: approach it no faster than gap / tau_obst (leave it at -gap / dt if inside)."""
    b = np.where(gap > 0, -gap / tau_obst, -gap / dt)
    return normal, b


def avoid_all(rel_pos: np.ndarray, rel_vel: np.ndarray, R: np.ndarray, v_self: np.ndarray,
               tau: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """ORCA half-planes n . v >= b of robots at v_self taking all of each pair (alpha 1),
    against a body at relative velocity -rel_vel (a still point, a braking robot),
    horizon `tau` per pair; rel_pos = p_other - p_self, rel_vel = v_self - v_other. Overlapping
    pairs use the control step, to separate now (as the solver's own pairs do)."""
    dist_sq = (rel_pos * rel_pos).sum(-1)
    R_sq = R * R
    apart = dist_sq > R_sq
    inv = np.where(apart, 1.0 / tau, 1.0 / dt)[:, None]
    w = rel_vel - inv * rel_pos
    w_len_sq = (w * w).sum(-1)
    dot1 = (w * rel_pos).sum(-1)
    on_circle = ~apart | ((dot1 < 0) & (dot1 * dot1 > R_sq * w_len_sq))
    w_len = np.sqrt(np.maximum(w_len_sq, DIV_GUARD))
    unit_w = w / w_len[:, None]
    u_circle = ((R * inv[:, 0] - w_len)[:, None]) * unit_w
    leg = np.sqrt(np.maximum(dist_sq - R_sq, 0.0))
    px, py = rel_pos[:, 0], rel_pos[:, 1]
    left = px * w[:, 1] - py * w[:, 0] > 0
    d_left = np.column_stack((px * leg - py * R, px * R + py * leg))
    d_right = -np.column_stack((px * leg + py * R, -px * R + py * leg))
    direction = np.where(left[:, None], d_left, d_right) / np.maximum(dist_sq, DIV_GUARD)[:, None]
    u_leg = (rel_vel * direction).sum(-1)[:, None] * direction - rel_vel
    n_leg = np.column_stack((-direction[:, 1], direction[:, 0]))
    u = np.where(on_circle[:, None], u_circle, u_leg)
    n = np.where(on_circle[:, None], unit_w, n_leg)
    point = v_self + u
    return n, (n * point).sum(-1)


def corner_halfplanes(rel, R, vel, tau_obst: float, dt: float):
    """ORCA against a still point (a wall's end or a convex corner): the robot takes all of it.

    rel: the corner relative to the robot; R: the robot's radius plus the wall's and the
    margin; vel: the robot's current velocity. A flat half-plane through the corner would
    forbid every velocity with a component toward it, so a robot passing a door's jamb slows
    as if the wall went on; the truncated cone of the point (van den Berg et al. 2011, with the
    obstacle still and alpha = 1) forbids only what reaches it within tau_obst. A robot already
    inside the corner's disc (within the margin of a jamb) is pushed out of it within one step
    along the line from the corner, as RVO2 does, so it may still slide past. Returns
    (n, b, ok): the half-planes n . v >= b, and where they apply; where the robot sits on the
    corner itself (no direction) the caller keeps the flat wall.
    """
    n, b = avoid_all(rel, vel, R, vel, np.full(len(R), tau_obst), dt)
    return n, b, (rel * rel).sum(1) > DIV_GUARD


def clipped(vpref, vmax):
    """The preferred velocity clipped to the speed disc: candidate 0 of every program."""
    speed = np.hypot(vpref[:, 0], vpref[:, 1])
    return vpref * np.minimum(1.0, vmax / np.maximum(speed, DIV_GUARD))[:, None]


def solve_waves(pairs: OrcaPairs, walls: HalfPlanes, robots: OrcaRobots,
                horizon: Horizon) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """priority_orca's whole solve (waves, programs, horizon halving, stops) in one compiled call.

    Pairs (i, j) of robot i and neighbour j (clipped to robot indices: j only counts where
    robot_j) with their per-pair arrays, walls as half-planes of their owners, per robot vpref,
    vmax, done, tau_min and halt (orca_inputs.py); every robot starts at horizon `tau`, halved
    down to its `tau_min` before it stops, and then has the velocity `halt` (a driven robot
    brakes within its limits). Returns (velocity, stopped, tau). The rules are
    priority_orca._solve's; _orca_waves_kernel.py says why the kernel returns what the
    per-wave numpy programs returned, bit for bit.
    """
    from ._orca_waves_kernel import solve_waves as kernel  # numba is imported (and compiled) on first use only

    f8, b1, i8 = np.float64, np.bool_, np.int64
    c = np.ascontiguousarray
    p = OrcaPairs(c(pairs.i, dtype=i8), c(pairs.j, dtype=i8), c(pairs.robot_j, dtype=b1), c(pairs.free, dtype=b1),
                  c(pairs.higher, dtype=b1), c(pairs.alpha0, dtype=f8), c(pairs.rel_pos, dtype=f8).reshape(-1, 2),
                  c(pairs.R, dtype=f8), c(pairs.vel_i, dtype=f8).reshape(-1, 2),
                  c(pairs.vel_j, dtype=f8).reshape(-1, 2))
    w = HalfPlanes(c(walls.owner, dtype=i8), c(walls.n, dtype=f8).reshape(-1, 2), c(walls.b, dtype=f8))
    r = OrcaRobots.of(*robots)
    return kernel(p, w, r, clipped(r.vpref, r.vmax), Horizon(float(horizon.tau), float(horizon.dt)))
