"""Static geometry: moving circles against wall segments and convex polygons, in numpy.

Every wall becomes a set of capsules (a segment with a radius, half the wall's thickness); a
convex polygon is its edges, oriented counter-clockwise. Queries run over (body, segment)
candidate pairs found with a broad phase (a cKDTree over segment midpoints against body
positions), never over all pairs, and are reduced to one answer per (body, wall).

Predictors warn of walls with `time_to_contact` (constant velocity, the exact first time the
circle touches the capsule); `priority` and `priority_orca` use `closest` (gap and outward normal).
The arena bounds are not walls here: they are where the world ends, not obstacles to predict.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .geometry import contact_time
from .kernel_types import Capsules
from .tolerances import DIV_GUARD, NO_DIRECTION

EMPTY_I = np.empty(0, np.int64)
FEW_SEGMENTS = 32     # up to this many segments, nearest() looks at every (body, segment) pair


def counterclockwise(points: np.ndarray) -> np.ndarray:
    """Polygon vertices counter-clockwise (RVO2 wants that, and the inside test relies on it)."""
    x, y = points[:, 0], points[:, 1]
    area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    return points if area >= 0 else points[::-1].copy()


@dataclass(frozen=True)
class Walls:
    """Capsules a -> b with radius, and the wall each belongs to (index into `names`)."""

    a: np.ndarray               # (S, 2)
    b: np.ndarray               # (S, 2)
    radius: np.ndarray          # (S,)
    wall: np.ndarray            # (S,) int
    names: tuple[str, ...]
    polygons: tuple[np.ndarray, ...]   # per wall: vertices (CCW) of a polygon, or the 2 segment ends

    @classmethod
    def from_scenario(cls, scenario, bounds: bool = False) -> Walls:
        """The scenario's walls; with `bounds`, also the arena's sides where the world has them
        as walls (`boundary: walls`), as four segments named "bounds" (for a policy that moves
        robots out of the way and must not push them into the edge of the world)."""
        a: list[np.ndarray] = []
        b: list[np.ndarray] = []
        rad: list[np.ndarray] = []
        owner: list[np.ndarray] = []
        names: list[str] = []
        polys: list[np.ndarray] = []
        if bounds and scenario.world.boundary == "walls":
            xmin, ymin, xmax, ymax = scenario.world.bounds
            c = np.array([(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)], float)
            for k in range(4):
                a.append(c[k][None])
                b.append(c[(k + 1) % 4][None])
                rad.append(np.zeros(1))
                owner.append(np.full(1, len(names)))
                names.append("bounds")
                polys.append(np.vstack([c[k], c[(k + 1) % 4]]))
        for k, w in enumerate(scenario.walls):
            pts = np.array(w.points, dtype=float)
            if w.kind == "polygon":
                pts = counterclockwise(pts)
                ends = np.roll(pts, -1, axis=0)
            else:
                ends = pts[1:]
                pts = pts[:1]
            a.append(pts)
            b.append(ends)
            rad.append(np.full(len(pts), w.thickness / 2))
            owner.append(np.full(len(pts), len(names)))
            names.append(w.id or f"walls[{k}]")
            polys.append(counterclockwise(np.array(w.points, float)) if w.kind == "polygon" else np.array(w.points, float))
        if not names:
            z = np.empty((0, 2))
            return cls(z, z, np.empty(0), EMPTY_I, (), ())
        return cls(np.vstack(a), np.vstack(b), np.concatenate(rad), np.concatenate(owner).astype(np.int64),
                   tuple(names), tuple(polys))

    def __len__(self) -> int:
        return len(self.names)

    @property
    def n_segments(self) -> int:
        return len(self.a)

    # --- broad phase ----------------------------------------------------------------------
    def candidates(self, pos: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
        """(body, segment) pairs whose capsule may lie within `reach` of the body centre."""
        if self.n_segments == 0 or len(pos) == 0:
            return EMPTY_I, EMPTY_I
        mid = (self.a + self.b) / 2
        half = np.hypot(*(self.b - self.a).T) / 2 + self.radius
        seg_tree, body_tree = cKDTree(mid), cKDTree(pos)
        m = body_tree.sparse_distance_matrix(seg_tree, reach + float(half.max()), output_type="ndarray")
        if len(m) == 0:
            return EMPTY_I, EMPTY_I
        body, seg = m["i"].astype(np.int64), m["j"].astype(np.int64)
        order = np.lexsort((seg, body))
        return body[order], seg[order]

    # --- narrow phase ---------------------------------------------------------------------
    def closest(self, p: np.ndarray, seg: np.ndarray):
        """Closest point on each segment to each p, gap to the capsule surface, outward normal."""
        a, b = self.a[seg], self.b[seg]
        ab = b - a
        L2 = np.maximum((ab * ab).sum(axis=1), DIV_GUARD)
        s = np.clip(((p - a) * ab).sum(axis=1) / L2, 0.0, 1.0)
        c = a + s[:, None] * ab
        d = p - c
        dist = np.hypot(d[:, 0], d[:, 1])
        # a centre exactly on the segment: push out along the segment's left normal
        left = np.column_stack((-ab[:, 1], ab[:, 0])) / np.sqrt(L2)[:, None]
        normal = np.where(dist[:, None] > NO_DIRECTION, d / np.maximum(dist, DIV_GUARD)[:, None], left)
        return c, dist - self.radius[seg], normal

    def time_to_contact(self, p: np.ndarray, v: np.ndarray, R: np.ndarray, seg: np.ndarray) -> np.ndarray:
        """First t >= 0 at which a circle (centre p, velocity v, radius R) touches the capsule.

        The capsule is the union of its two end discs and the slab along the segment: the
        earliest of the two disc contacts and the slab entry (if that entry lies beside the
        segment) is the answer; 0 if they already touch, inf if never.
        """
        a, b = self.a[seg], self.b[seg]
        reach = R + self.radius[seg]
        t_ends = np.minimum(contact_time(a - p, -v, reach), contact_time(b - p, -v, reach))
        ab = b - a
        L = np.maximum(np.hypot(ab[:, 0], ab[:, 1]), DIV_GUARD)
        e = ab / L[:, None]
        nrm = np.column_stack((-e[:, 1], e[:, 0]))
        h = ((p - a) * nrm).sum(axis=1)
        side = np.where(h >= 0, 1.0, -1.0)
        vn = (v * nrm).sum(axis=1) * side               # > 0: moving away from the segment
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            t_slab = np.where(vn < 0, (np.abs(h) - reach) / -vn, np.inf)
        t_slab = np.maximum(t_slab, 0.0)
        s = (((p + v * np.where(np.isfinite(t_slab), t_slab, 0.0)[:, None]) - a) * e).sum(axis=1)
        t_slab = np.where((s >= 0) & (s <= L) & ((np.abs(h) > reach) | (vn < 0)), t_slab, np.inf)
        _, gap, _ = self.closest(p, seg)
        touching = gap - R <= 0
        return np.where(touching, 0.0, np.minimum(t_ends, t_slab))

    # --- per (body, wall) answers ---------------------------------------------------------
    def forecast(self, pos, vel, radius, horizon: float, bodies: int | None = None):
        """(body, wall, ttc) for every body that would touch a wall within `horizon`.

        Only the first `bodies` rows (the robots) are examined when given.
        """
        n = len(pos) if bodies is None else bodies
        if self.n_segments == 0 or n == 0:
            return EMPTY_I, EMPTY_I, np.empty(0)
        pos, vel, radius = pos[:n], vel[:n], radius[:n]
        vmax = float(np.hypot(vel[:, 0], vel[:, 1]).max())
        reach = vmax * horizon + float(radius.max()) + float(self.radius.max())
        body, seg = self.candidates(pos, reach)
        if len(body) == 0:
            return EMPTY_I, EMPTY_I, np.empty(0)
        t = self.time_to_contact(pos[body], vel[body], radius[body], seg)
        body, wall, t = reduce_min(body, self.wall[seg], t, len(self.names))
        hit = t <= horizon
        return body[hit], wall[hit], t[hit]

    def nearest(self, pos, radius, reach: float, bodies: int | None = None):
        """Per (body, wall) within `reach` of the surface: gap, outward normal, closest point."""
        n = len(pos) if bodies is None else bodies
        if self.n_segments == 0 or n == 0:
            z = np.empty((0, 2))
            return EMPTY_I, EMPTY_I, np.empty(0), z, z
        if self.n_segments <= FEW_SEGMENTS:
            # every (body, segment) pair, compiled: cheaper than the broad phase, same answer
            from ._walls_kernel import nearest_all  # numba loads on first use
            c = np.ascontiguousarray
            segments = Capsules(c(self.a, np.float64), c(self.b, np.float64), c(self.radius, np.float64))
            return nearest_all(c(pos[:n], np.float64).reshape(-1, 2), c(radius[:n], np.float64), n, segments,
                               c(self.wall, np.int64), len(self.names), float(reach))
        return self._nearest_broad(pos, radius, reach, n)

    def _nearest_broad(self, pos, radius, reach: float, n: int):
        """nearest() through the broad phase (many segments)."""
        body, seg = self.candidates(pos[:n], reach + float(radius[:n].max()) + float(self.radius.max()))
        if len(body) == 0:
            z = np.empty((0, 2))
            return EMPTY_I, EMPTY_I, np.empty(0), z, z
        c, gap, normal = self.closest(pos[body], seg)
        gap = gap - radius[body]
        key = body * max(len(self.names), 1) + self.wall[seg]
        order = np.lexsort((gap, key))            # by (body, wall), nearest segment first
        first = np.r_[True, key[order][1:] != key[order][:-1]]
        pick = order[first]
        keep = gap[pick] <= reach
        pick = pick[keep]
        return body[pick], self.wall[seg][pick], gap[pick], normal[pick], c[pick]


def reduce_min(body: np.ndarray, wall: np.ndarray, value: np.ndarray, n_walls: int):
    """Minimum of `value` per (body, wall), sorted by body then wall."""
    key = body * max(n_walls, 1) + wall
    order = np.lexsort((value, key))
    key, value = key[order], value[order]
    first = np.r_[True, key[1:] != key[:-1]]
    key, value = key[first], value[first]
    return key // max(n_walls, 1), key % max(n_walls, 1), value


class WallWarnings:
    """Turns per-step (robot, wall) forecasts into warning / warning_end episodes."""

    def __init__(self, walls: Walls, n_bodies: int):
        self.walls = walls
        self.n_walls = max(len(walls), 1)
        self._keys = EMPTY_I

    def events(self, t: float, fc, ids) -> list[dict]:
        if not len(fc.wall_i) and not len(self._keys):      # no wall warned, now or before
            return []
        keys = np.sort(fc.wall_i * self.n_walls + fc.wall)
        order = np.argsort(fc.wall_i * self.n_walls + fc.wall, kind="stable")
        gone = self._keys[~np.isin(self._keys, keys)]
        new = ~np.isin(keys, self._keys)
        out = [{"t": t, "type": "warning_end", "a": ids[k // self.n_walls], "b": "wall",
                "wall": self.walls.names[k % self.n_walls], "predictor": fc.predictor} for k in gone.tolist()]
        for idx in np.flatnonzero(new):
            m = order[idx]
            out.append({"t": t, "type": "warning", "a": ids[int(fc.wall_i[m])], "b": "wall",
                        "wall": self.walls.names[int(fc.wall[m])], "predictor": fc.predictor,
                        "ttc": round(float(fc.wall_ttc[m]), 6)})
        self._keys = keys
        return out
