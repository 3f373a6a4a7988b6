"""Closed-loop checks for rule-based policies: does a candidate velocity keep clear?

For robots x candidate velocities x (nearby bodies, nearby wall segments), vectorised: the
smallest constant-velocity surface gap over a horizon, against what the robot may accept. A
pair already closer than `clearance` may not get any closer (so a robot can always back out
of a near-touch); otherwise the gap must stay at least `clearance`.

`margin` is that gap minus the accepted minimum: >= 0 means the candidate clears. Per robot and
candidate it is the minimum over every body and wall checked.
"""
from __future__ import annotations

import numpy as np

from ..sim.geometry import pair_difference
from ..sim.kernel_types import Bodies
from ..sim.walls import Walls
from .tolerances import DIV_GUARD

# m: a robot already nearer than its clearance accepts a velocity that keeps the gap it has
# now less this, so that holding the gap exactly (up to rounding) counts as keeping it
GAP_TOL = 1e-9
PAIRS_COMPILED_FROM = 64    # pairs from which pair_closest_gap runs compiled (numba loaded)


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    L2 = np.maximum((ab * ab).sum(axis=-1), DIV_GUARD)
    s = np.clip(((p - a) * ab).sum(axis=-1) / L2, 0.0, 1.0)
    d = p - (a + s[..., None] * ab)
    return np.hypot(d[..., 0], d[..., 1])


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0])


def segment_distance(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance between segments pq and ab (broadcasting over leading axes)."""
    d = np.minimum(np.minimum(point_segment_distance(p, a, b), point_segment_distance(q, a, b)),
                   np.minimum(point_segment_distance(a, p, q), point_segment_distance(b, p, q)))
    d1, d2 = _cross(a, b, p), _cross(a, b, q)
    d3, d4 = _cross(p, q, a), _cross(p, q, b)
    crossing = (d1 * d2 < 0) & (d3 * d4 < 0)
    return np.where(crossing, 0.0, d)


def closest_gap(dp: np.ndarray, dv: np.ndarray, R: np.ndarray, horizon: float) -> np.ndarray:
    """Smallest surface gap of constant-velocity pairs over [0, horizon]."""
    dpx, dpy, dvx, dvy = dp[..., 0], dp[..., 1], dv[..., 0], dv[..., 1]
    vv = dvx * dvx + dvy * dvy
    t = np.clip(-(dpx * dvx + dpy * dvy) / np.maximum(vv, DIV_GUARD), 0.0, horizon)
    return np.hypot(dpx + dvx * t, dpy + dvy * t) - R


def pair_closest_gap(pos: np.ndarray, a: np.ndarray, b: np.ndarray, dv: np.ndarray, R: np.ndarray,
                     horizon: float) -> np.ndarray:
    """closest_gap(pair_difference(pos, a, b), dv, R, horizon), bit for bit.

    The latched conflicts' release check runs it over a few hundred pairs every step in dense
    traffic, where numpy's dozen calls over (k,) arrays cost more than their arithmetic; from
    PAIRS_COMPILED_FROM pairs one compiled pass does it (tests/test_clearance_kernel.py)."""
    if len(a) < PAIRS_COMPILED_FROM:
        return closest_gap(pair_difference(pos, a, b), dv, R, horizon)
    from ._clearance_kernel import pair_gap_kernel  # numba: imported on first use only
    f = np.ascontiguousarray
    return pair_gap_kernel(f(pos[:, 0]), f(pos[:, 1]), (f(a, dtype=np.int64), f(b, dtype=np.int64)),
                           (f(dv[:, 0]), f(dv[:, 1])), f(R, dtype=float), float(horizon), np.empty(len(a)))


def _reduce_rows(score: np.ndarray, rows: np.ndarray, value: np.ndarray) -> None:
    """score[rows[k]] = min(score[rows[k]], value[k]) for (m, C) score, rows sorted or not."""
    if len(rows) == 0:
        return
    order = np.argsort(rows, kind="stable")
    rows, value = rows[order], value[order]
    start = np.flatnonzero(np.r_[True, rows[1:] != rows[:-1]])
    score[rows[start]] = np.minimum(score[rows[start]], np.minimum.reduceat(value, start, axis=0))


def body_margin(pos: np.ndarray, vel: np.ndarray, radius: np.ndarray, me: np.ndarray, rows: np.ndarray,
                other: np.ndarray, V: np.ndarray, horizon: float, clearance: float, m: int, static_horizon: float | None = None) -> np.ndarray:
    """(m, C) margin of candidate velocities V (m, C, 2) of robots `me` (m,) against bodies.

    Each checked pair is (rows[k], other[k]): row into `me`, body index; `vel` holds the
    velocities assumed for the other bodies. A body standing still (below MOVING_SPEED, sim/liveness.py) is checked
    over `static_horizon` if given, as a wall is: it will not come closer by itself.
    """
    score = np.full((m, V.shape[1]), np.inf)
    if len(rows) == 0:
        return score
    from ._clearance_kernel import Check, body_margin_kernel  # numba: imported on first use only
    f = np.ascontiguousarray
    check = Check(float(horizon), float(horizon if static_horizon is None else static_horizon), float(clearance),
                  GAP_TOL)
    return body_margin_kernel(Bodies.of(pos, vel, radius), f(me, dtype=np.int64), f(rows, dtype=np.int64),
                              f(other, dtype=np.int64), f(V, dtype=float), check, score)


def first_clear_against(pos: np.ndarray, vel: np.ndarray, radius: np.ndarray, me: np.ndarray,
                        adjacency: tuple[np.ndarray, np.ndarray], reach: float, V: np.ndarray,
                        horizon: float, clearance: float,
                        static_horizon: float, wall: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(pick, blocked) per robot of `me`: `first_clear` of min(body_margin, wall) over every
    body within `reach`, and whether even the pick does not clear, in one compiled pass.

    `adjacency` is (start, nbr) of `NeighbourCache.adjacency` (a superset of the bodies within
    reach, filtered here); `wall` (m, C) the wall margins of the candidates (+inf: no wall).
    The same pick as computing every margin (tests/test_clearance_kernel.py), at a fraction
    of the work: most candidates fail at one of the first bodies tried, and once one clears
    the rest need not be checked.
    """
    m, C = V.shape[:2]
    pick, blocked = np.zeros(m, np.int64), np.zeros(m, bool)
    if m == 0:
        return pick, blocked
    from ._clearance_kernel import Check, first_clear_kernel  # numba: imported on first use only
    f = np.ascontiguousarray
    check = Check(float(horizon), float(static_horizon), float(clearance), GAP_TOL)
    return first_clear_kernel(Bodies.of(pos, vel, radius), f(me, dtype=np.int64), adjacency,
                              float(reach) * float(reach), f(V, dtype=float), check, f(wall, dtype=float),
                              (pick, blocked))


def wall_margin(walls: Walls, pos: np.ndarray, radius: np.ndarray, V: np.ndarray, horizon: float,
                clearance: float) -> np.ndarray:
    """(m, C) margin of candidate velocities V (m, C, 2) from robots at pos (m, 2) to the walls."""
    m, C = V.shape[:2]
    score = np.full((m, C), np.inf)
    if walls.n_segments == 0 or m == 0:
        return score
    vmax = float(np.sqrt((V ** 2).sum(axis=-1).max())) if V.size else 0.0
    reach = vmax * horizon + float(radius.max()) + clearance + float(walls.radius.max())
    rows, seg = walls.candidates(pos, reach)
    if len(rows) == 0:
        return score
    a, b = walls.a[seg][:, None, :], walls.b[seg][:, None, :]
    p = pos[rows][:, None, :]
    R = (radius[rows] + walls.radius[seg])[:, None]
    now = (walls.closest(pos[rows], seg)[1] - radius[rows])[:, None]    # the gap to the capsule now
    gap = segment_distance(p, p + V[rows] * horizon, a, b) - R
    _reduce_rows(score, rows, gap - np.minimum(clearance, now - GAP_TOL))
    return score


def first_clear(margin: np.ndarray) -> np.ndarray:
    """Per row: the first candidate whose margin is >= 0, else the one with the largest margin."""
    ok = margin >= 0
    return np.where(ok.any(axis=1), ok.argmax(axis=1), margin.argmax(axis=1))
