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

__all__ = ["HalfPlanes", "Horizon", "OrcaPairs", "OrcaRobots", "clipped", "solve_waves", "wall_halfplanes"]


def wall_halfplanes(gap, normal, tau_obst: float, dt: float):
    """A locally flat wall: approach it no faster than gap / tau_obst (leave it at -gap / dt if inside)."""
    b = np.where(gap > 0, -gap / tau_obst, -gap / dt)
    return normal, b


def corner_halfplanes(rel, R, vel, tau_obst: float, dt: float):
    """ORCA against a still point (a wall's end or a convex corner): the robot takes all of it.

    rel: the corner relative to the robot; R: the robot's radius plus the wall's and the
    margin; vel: the robot's current velocity. A flat half-plane through the corner would
    forbid every velocity with a component toward it, so a robot passing a door's jamb slows
    as if the wall went on; the truncated cone of the point (van den Berg et al. 2011, with the
    obstacle still and alpha = 1) forbids only what reaches it within tau_obst. Returns
    (n, b, ok): the half-planes n . v >= b, and where they apply. A robot already inside the
    corner's disc (within the margin of a door's jamb) is pushed out of it within one step
    along the line from the corner, as RVO2 does, so it may still slide past; where it sits
    on the corner itself (no direction), the caller keeps the flat wall.
    """
    dist2 = (rel * rel).sum(1)
    R2 = R * R
    ok = dist2 > R2
    w = vel - rel / tau_obst
    w2 = (w * w).sum(1)
    dot1 = (w * rel).sum(1)
    cut = (dot1 < 0.0) & (dot1 * dot1 > R2 * w2)
    wl = np.sqrt(np.maximum(w2, DIV_GUARD))
    unit_w = w / wl[:, None]
    u_cut = (R / tau_obst - wl)[:, None] * unit_w
    leg = np.sqrt(np.maximum(dist2 - R2, 0.0))
    left = rel[:, 0] * w[:, 1] - rel[:, 1] * w[:, 0] > 0.0
    d2 = np.maximum(dist2, DIV_GUARD)
    dl = np.column_stack((rel[:, 0] * leg - rel[:, 1] * R, rel[:, 0] * R + rel[:, 1] * leg)) / d2[:, None]
    dr = -np.column_stack((rel[:, 0] * leg + rel[:, 1] * R, -rel[:, 0] * R + rel[:, 1] * leg)) / d2[:, None]
    direction = np.where(left[:, None], dl, dr)
    u_leg = (vel * direction).sum(1)[:, None] * direction - vel
    n_leg = np.column_stack((-direction[:, 1], direction[:, 0]))
    n = np.where(cut[:, None], unit_w, n_leg)
    u = np.where(cut[:, None], u_cut, u_leg)
    # inside the disc: out of it within one step (w from the corner's position one step on)
    wi = vel - rel / dt
    wil = np.sqrt(np.maximum((wi * wi).sum(1), DIV_GUARD))
    unit_i = wi / wil[:, None]
    n = np.where(ok[:, None], n, unit_i)
    u = np.where(ok[:, None], u, (R / dt - wil)[:, None] * unit_i)
    b = (n * (vel + u)).sum(1)
    return n, b, dist2 > DIV_GUARD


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
