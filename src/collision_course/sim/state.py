"""What one control step sees: a table of fixed body facts and an observation per step.

Arrays of bodies, not lists of body objects: index k is the k-th body, robots first, then
obstacles, so every predictor and policy is numpy over the same indices.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from ..scenario.schema import Scenario


@dataclass(frozen=True)
class BodyTable:
    ids: tuple[str, ...]
    n_robots: int
    radius: np.ndarray          # (N,)
    priority: np.ndarray        # (N,) obstacles and walls are +inf: they never give way
    nominal_speed: np.ndarray   # (N,)
    top_speed: np.ndarray       # (N,)
    id_rank: np.ndarray         # (N,) rank of each id in sorted order ("lower id" rules)

    @property
    def n(self) -> int:
        return len(self.ids)

    @property
    def is_robot(self) -> np.ndarray:
        return np.arange(self.n) < self.n_robots

    @classmethod
    def from_scenario(cls, sc: Scenario) -> BodyTable:
        bodies = sc.bodies()
        ids = tuple(b.id for b in bodies)
        rank = np.empty(len(ids), dtype=np.int64)
        rank[np.argsort(np.array(ids, dtype=object), kind="stable")] = np.arange(len(ids))
        nominal = np.array([b.speed for b in bodies], dtype=float)
        top = np.array([r.top_speed for r in sc.robots] + [o.speed for o in sc.obstacles], dtype=float)
        prio = np.array([r.priority for r in sc.robots] + [np.inf] * len(sc.obstacles), dtype=float)
        return cls(ids, len(sc.robots), np.array([b.radius for b in bodies], dtype=float),
                   prio, nominal, top, rank)


# Pair lists at least this long are sorted and filtered by compiled passes
# (_neighbour_kernel.py); shorter ones by numpy, which is as quick there, so a small run never
# imports numba for them. Both give the same pairs in the same order.
COMPILED_FROM = 4096
# m added to the candidate radius, so a pair exactly at the bound, up to rounding, is a candidate
REACH_SLACK = 1e-9


def _robot_pairs(tree: cKDTree, r: float, n_robots: int) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (i < j, i a robot) with |p_i - p_j| <= r, sorted by (i, j): one cKDTree query."""
    return _sorted_robot_pairs(tree.query_pairs(r, output_type="ndarray"), n_robots, tree.n)


def _sorted_robot_pairs(pairs: np.ndarray, n_robots: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A KD-tree's pair rows (either way round, any order) as (i < j, i a robot) sorted by (i, j)."""
    if len(pairs) == 0:
        return np.empty(0, np.int64), np.empty(0, np.int64)
    if len(pairs) >= COMPILED_FROM:
        from ._neighbour_kernel import sorted_pairs  # numba: imported on first use only
        return sorted_pairs(np.ascontiguousarray(pairs, dtype=np.int64), n_robots, n)
    pairs = pairs.astype(np.int64)
    pairs.sort(axis=1)
    pairs = pairs[pairs[:, 0] < n_robots]
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    return pairs[order, 0], pairs[order, 1]


class NeighbourCache:
    """A Verlet list: the pairs within r + skin, reused until some body has moved skin / 2.

    Building the pair list is the dearest part of a step (a KD-tree and its pair query), yet
    bodies move a few centimetres per step. A pair closer than r now was closer than
    r + 2 * (largest displacement since the build) then, so while that stays within the built
    radius, filtering the cached list by the exact distance gives exactly the pairs a fresh
    query would, in the same order. Any position jump (sensing noise, a teleport) only makes
    it rebuild sooner; it is never wrong.
    """

    SKIN = 0.25   # extra radius, as a fraction of the radius asked for

    def __init__(self, skin: float = SKIN) -> None:
        self.skin = skin
        self._pos0: np.ndarray | None = None
        self._built_r = -1.0
        self._n_robots = -1
        self._raw = np.empty((0, 2), np.int64)    # the tree's pairs, as it returned them
        self._sorted: tuple[np.ndarray, np.ndarray] | None = None
        self._both: tuple[np.ndarray, np.ndarray] | None = None
        self.builds = 0

    def _valid_for(self, pos: np.ndarray, r: float, n_robots: int) -> bool:
        if self._pos0 is None or self._pos0.shape != pos.shape or n_robots != self._n_robots:
            return False
        dx, dy = pos[:, 0] - self._pos0[:, 0], pos[:, 1] - self._pos0[:, 1]
        max_disp = float(np.sqrt((dx * dx + dy * dy).max()))
        return r + 2.0 * max_disp <= self._built_r

    def _refresh(self, pos: np.ndarray, r: float, n_robots: int) -> None:
        if not self._valid_for(pos, r, n_robots):
            built = r * (1.0 + self.skin)
            self._raw = cKDTree(pos).query_pairs(built, output_type="ndarray")
            self._pos0, self._built_r, self._n_robots = pos.copy(), built, n_robots
            self._sorted = self._both = None      # each form is made when first asked for
            self.builds += 1

    @property
    def _ij(self) -> tuple[np.ndarray, np.ndarray]:
        """The cached list as (i < j, i a robot) sorted by (i, j)."""
        if self._sorted is None:
            n = 0 if self._pos0 is None else len(self._pos0)
            self._sorted = _sorted_robot_pairs(self._raw, self._n_robots, n)
        return self._sorted

    def pairs_within(self, pos: np.ndarray, r: float, n_robots: int) -> tuple[np.ndarray, np.ndarray]:
        """Pairs (i < j, i a robot) with |p_i - p_j| <= r now, sorted by (i, j)."""
        self._refresh(pos, r, n_robots)
        i, j = self._ij
        if len(i) >= COMPILED_FROM:
            from ._neighbour_kernel import filter_pairs  # numba: imported on first use only
            f = np.ascontiguousarray
            return filter_pairs(f(pos[:, 0]), f(pos[:, 1]), i, j, float(r) * float(r))
        x, y = pos[:, 0], pos[:, 1]          # per column, not (M, 2).sum(axis=1) (docs/performance.md)
        dx, dy = x[j] - x[i], y[j] - y[i]
        near = dx * dx + dy * dy <= r * r
        return i[near], j[near]

    def candidates(self, pos: np.ndarray, r: float, n_robots: int) -> np.ndarray:
        """The cached pairs as the KD-tree returned them, refreshed for r: (M, 2) rows (a, b),
        either way round, in no order, some of two non-robots; every pair of
        pairs_within(pos, r, n_robots) is among them (read-only)."""
        self._refresh(pos, r, n_robots)
        return self._raw

    def smallest_gap(self, pos: np.ndarray, radius: np.ndarray, r: float, n_robots: int) -> float | None:
        """Smallest surface gap over the pairs of pairs_within(pos, r, n_robots); None if none."""
        self._refresh(pos, r, n_robots)
        i, j = self._ij
        if len(i) >= COMPILED_FROM:
            from ._neighbour_kernel import smallest_gap  # numba: imported on first use only
            f = np.ascontiguousarray
            found, gap = smallest_gap(f(pos[:, 0]), f(pos[:, 1]), f(radius, dtype=float), i, j, float(r) * float(r))
            return float(gap) if found else None
        i, j = self.pairs_within(pos, r, n_robots)
        if not len(i):
            return None
        return float((np.hypot(*(pos[i] - pos[j]).T) - radius[i] - radius[j]).min())

    def adjacency(self, pos: np.ndarray, r: float, n_robots: int) -> tuple[np.ndarray, np.ndarray]:
        """(start, nbr): every body within r of body b now is among nbr[start[b]:start[b + 1]]
        (the cached list read both ways, CSR, straight from the tree's pairs: no sorted list
        is made for a cache only read this way; a superset: the caller filters by exact
        distance, as a compiled kernel does in the same pass as its own work)."""
        self._refresh(pos, r, n_robots)
        if self._both is None:
            from ._neighbour_kernel import adjacency  # numba: imported on first use only
            self._both = adjacency(np.ascontiguousarray(self._raw, dtype=np.int64), n_robots, len(pos))
        return self._both


@dataclass(frozen=True)
class Tracks:
    """What a tracker believes of every body (sim/tracking.py): mean, spread, age.

    The filter runs the x and y axes as two identical, independent [position, velocity]
    filters (isotropic noise, the same measurements on both axes), so one 2x2 covariance per
    body, `cov[k] = [[var p, cov pv], [cov pv, var v]]`, holds for x and for y alike and the
    axes are uncorrelated; `cov4` spells it out as the full 4x4 over (px, py, vx, vy).
    A body without a track (never seen, or dropped after coasting) has `valid` False, its
    observed position, zero velocity and an infinite covariance: nothing is known of it.
    """

    pos: np.ndarray             # (N, 2) estimated positions
    vel: np.ndarray             # (N, 2) estimated velocities
    cov: np.ndarray             # (N, 2, 2) per-axis [position, velocity] covariance
    valid: np.ndarray           # (N,) bool: has a track now
    age: np.ndarray             # (N,) s since the track's last measurement (inf without track)

    @property
    def cov4(self) -> np.ndarray:
        """(N, 4, 4) covariance over (px, py, vx, vy)."""
        out = np.zeros((len(self.cov), 4, 4))
        for axis in (0, 1):
            idx = np.array([axis, axis + 2])
            out[:, idx[:, None], idx[None, :]] = self.cov
        return out


@dataclass(frozen=True)
class Visible:
    """Which robot tracks which body (lidar sensing): sorted keys robot * n + body.

    Sparse, because a robot tracks only the few bodies its scan shows; a robot always knows
    itself, which `has` adds."""

    keys: np.ndarray            # (K,) int64, sorted
    n: int
    bits: np.ndarray | None = None   # the same as a bitmap over robot * n + body, when small

    DENSE_UP_TO = 1 << 22       # robots x bodies up to this get the bitmap (1,000 x 1,000: 1 MB)

    @classmethod
    def of(cls, keys: np.ndarray, n: int, n_robots: int) -> Visible:
        bits = None
        if n_robots * n <= cls.DENSE_UP_TO:
            bits = np.zeros(n_robots * n, bool)
            bits[keys] = True
        return cls(keys, n, bits)

    def has(self, robot: np.ndarray, body: np.ndarray) -> np.ndarray:
        """Per (robot, body): does the robot track the body (or is it the robot itself)?"""
        q = robot.astype(np.int64) * self.n + body
        if self.bits is not None:
            return (robot == body) | self.bits[q]
        from .keysets import member
        return (robot == body) | member(q, self.keys)


@dataclass
class Observation:
    """Positions and velocities as the robots perceive them at time t (noisy if sensing says so).

    `position_noise` / `velocity_noise` are the sensing model's standard deviations when the
    source knows them (None: unknown, a tracker must estimate them); `tracks` is set once a
    tracker has filtered the observation (`velocity: tracked`), for policies as well as
    predictors. `visible` (lidar sensing, sim/lidar.py) says which robot has a track on
    which body (a robot always knows itself); the broad phase then keeps only the pairs one of
    whose robots tracks the other. None: every body is perceived (within the range).
    """

    t: float
    step: int
    pos: np.ndarray             # (N, 2)
    vel: np.ndarray             # (N, 2)
    table: BodyTable
    sensing_range: float | None = None
    position_noise: float | None = None
    velocity_noise: float | None = None
    tracks: Tracks | None = None
    _tree: cKDTree | None = field(default=None, repr=False)
    neighbours: NeighbourCache | None = field(default=None, repr=False)   # kept across steps
    visible: Visible | None = field(default=None, repr=False)

    def seen_by(self, i: np.ndarray, j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The pairs (robot i, body j) where robot i tracks j: what a policy that plans each
        robot against its own neighbours may use (all of them without lidar)."""
        if self.visible is None:
            return i, j
        keep = self.visible.has(i, j)
        return i[keep], j[keep]

    def perceived(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Per pair (a, b), either way round: does one of its robots track the other?"""
        if self.visible is None:
            return np.ones(len(a), bool)
        nr = self.table.n_robots
        v = self.visible
        ar, br = a < nr, b < nr
        out = np.zeros(len(a), bool)
        out[ar] = v.has(a[ar], b[ar])
        out[br] |= v.has(b[br], a[br])
        return out

    @property
    def tree(self) -> cKDTree:
        if self._tree is None:
            self._tree = cKDTree(self.pos)
        return self._tree

    def pairs_within(self, r: float) -> tuple[np.ndarray, np.ndarray]:
        """Broad phase: pairs (i < j) closer than r that involve at least one robot, sorted."""
        if self.sensing_range is not None:
            r = min(r, self.sensing_range)
        if self.table.n < 2 or not np.isfinite(r) or r <= 0:
            return np.empty(0, np.int64), np.empty(0, np.int64)
        if self.neighbours is not None:
            i, j = self.neighbours.pairs_within(self.pos, r, self.table.n_robots)
        else:
            i, j = _robot_pairs(self.tree, r, self.table.n_robots)
        if self.visible is not None:
            keep = self.perceived(i, j)
            i, j = i[keep], j[keep]
        return i, j

    def pair_candidates(self, r: float) -> tuple[np.ndarray, float]:
        """(pairs, r2): rows (a, b) holding every pair of pairs_within(r) and others (either
        way round, in no order, some of two obstacles), and the squared radius that selects
        exactly those (dx^2 + dy^2 <= r2), for a compiled caller that filters, orients and
        orders in its own pass. The neighbour cache's list as the tree returned it (no pass
        of its own over it), or a fresh KD-tree query at r, already exact (r2 = inf)."""
        if self.sensing_range is not None:
            r = min(r, self.sensing_range)
        if self.table.n < 2 or not np.isfinite(r) or r <= 0:
            return np.empty((0, 2), np.int64), 0.0
        if self.neighbours is not None:
            rows, r2 = self.neighbours.candidates(self.pos, r, self.table.n_robots), float(r) * float(r)
        else:
            rows, r2 = self.tree.query_pairs(r, output_type="ndarray"), math.inf
        if self.visible is not None and len(rows):
            rows = rows[self.perceived(rows[:, 0].astype(np.int64), rows[:, 1].astype(np.int64))]
        return rows, r2

    def candidate_radius(self, horizon: float) -> float:
        """No pair farther apart than this can touch within `horizon` at current speeds."""
        vmax = float(np.sqrt((self.vel ** 2).sum(axis=1).max())) if self.table.n else 0.0
        return 2.0 * vmax * horizon + 2.0 * float(self.table.radius.max()) + REACH_SLACK
