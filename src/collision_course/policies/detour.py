"""Re-planning the preferred velocity of a deadlocked robot: a shortest path round what stands.

Local avoidance (ORCA) only ever looks at velocities, so a robot whose straight line to the
goal runs into bodies that will not move (robots parked on their goals, walls, stopped carts)
slides along them into a pocket and stays there: the deadlock rule (sim/liveness.py) sees it.
Then, and only then, the robot plans once on a coarse occupancy grid of the arena: cells whose
centre is within the robot's radius plus a margin of a wall or of a still body are blocked,
moving robots are ignored (they will have moved), and Dijkstra from the goal gives every free
cell its distance to it. The robot's path is the descent from the free cell near it that is
cheapest to leave from; its preferred velocity then aims at the path, a waypoint at a time,
until it has used the path up or the plan's time has run out. ORCA still keeps it safe.
A path as short as on an empty grid is no plan: nothing that stands is in the way, so the robot is jammed among moving ones, which the path would lead it
straight back into; the caller's turning break is what unpacks that.
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from ..sim.liveness import MOVING_SPEED

MAX_CELLS = 200_000


class DetourPlanner:
    def __init__(self, bounds, walls, cell: float, margin: float, hold: float, dt: float):
        xmin, ymin, xmax, ymax = bounds
        self.cell = max(cell, np.hypot(xmax - xmin, ymax - ymin) / np.sqrt(MAX_CELLS))
        self.nx = max(2, int(np.ceil((xmax - xmin) / self.cell)))
        self.ny = max(2, int(np.ceil((ymax - ymin) / self.cell)))
        gx = xmin + (np.arange(self.nx) + 0.5) * self.cell
        gy = ymin + (np.arange(self.ny) + 0.5) * self.cell
        X, Y = np.meshgrid(gx, gy)
        self.centres = np.column_stack((X.ravel(), Y.ravel()))
        self.walls, self.margin = walls, margin
        self.hold_steps = max(1, int(round(hold / dt)))
        self.paths: dict[int, np.ndarray] = {}
        self.until: dict[int, int] = {}
        self.step = 0
        self._wall_cache: dict[float, np.ndarray] = {}
        self._tree: cKDTree | None = None
        # 8-connected grid edges (each once), as index pairs and lengths
        idx = np.arange(self.nx * self.ny).reshape(self.ny, self.nx)
        pairs = []
        for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
            a = idx[: self.ny - dy, max(0, -dx): self.nx - max(0, dx)]
            b = idx[dy:, max(0, dx): self.nx - max(0, -dx)]
            pairs.append((a.ravel(), b.ravel(), np.hypot(dx, dy) * self.cell))
        self.ea = np.concatenate([p[0] for p in pairs])
        self.eb = np.concatenate([p[1] for p in pairs])
        self.ew = np.concatenate([np.full(len(p[0]), p[2]) for p in pairs])

    def _wall_blocked(self, clearance: float) -> np.ndarray:
        key = round(clearance, 6)
        if key not in self._wall_cache:
            blocked = np.zeros(len(self.centres), bool)
            if self.walls.n_segments:
                rad = np.full(len(self.centres), clearance)
                body, _, gap, _, _ = self.walls.nearest(self.centres, rad, 0.0)
                blocked[body[gap <= 0]] = True
            self._wall_cache[key] = blocked
        return self._wall_cache[key]

    def _cell_tree(self) -> cKDTree:
        """The grid's cell centres never move: their tree is built once (10 ms at 57,600 cells)."""
        if self._tree is None:
            self._tree = cKDTree(self.centres)
        return self._tree

    def plan(self, k: int, pos: np.ndarray, goal: np.ndarray, radius: np.ndarray, still: np.ndarray) -> bool:
        """Plan robot k's detour round the still bodies (indices `still`) and the walls."""
        clearance = float(radius[k]) + self.margin
        blocked = self._wall_blocked(clearance).copy()
        others = still[still != k]
        if len(others):
            tree = self._cell_tree()
            for r in np.unique(radius[others]):
                sel = others[radius[others] == r]
                hits = tree.query_ball_point(pos[sel], clearance + float(r))
                for h in hits:
                    blocked[h] = True
        free = ~blocked
        g = self._cell_of(goal[k])
        if not free[g]:
            return False
        keep = free[self.ea] & free[self.eb]
        n = len(self.centres)
        graph = coo_matrix((self.ew[keep], (self.ea[keep], self.eb[keep])), shape=(n, n)).tocsr()
        dist, pred = dijkstra(graph, directed=False, indices=g, return_predecessors=True)
        # the free cell nearest the robot (its own may be blocked: it is pressed against what
        # blocks it); the nearest, not the cheapest, so the path never starts beyond a body
        off = np.hypot(*(self.centres - pos[k]).T)
        near = np.flatnonzero(off <= 3 * self.cell + clearance)
        near = near[np.isfinite(dist[near])]
        if not len(near):
            return False
        start = near[np.lexsort((dist[near], np.round(off[near] / self.cell * 4)))[0]]
        path = [start]
        while path[-1] != g and len(path) < n:
            nxt = pred[path[-1]]
            if nxt < 0:
                break
            path.append(nxt)
        if dist[start] <= self._octile(start, g) + 0.5 * self.cell:
            # as short as on an empty grid: nothing that stands is in the way, so what blocks
            # the robot moves, and the path would only lead it back into the jam
            return False
        self.paths[k] = np.vstack([self.centres[path], goal[k][None]])
        self.until[k] = self.step + max(self.hold_steps, int(len(path) * 2))
        return True

    def _octile(self, a: int, b: int) -> float:
        """Length of the shortest 8-connected path between cells a and b on an empty grid."""
        dx, dy = abs(a % self.nx - b % self.nx), abs(a // self.nx - b // self.nx)
        return (max(dx, dy) + (np.sqrt(2) - 1) * min(dx, dy)) * self.cell

    def _cell_of(self, p) -> int:
        xmin, ymin = self.centres[0] - self.cell / 2
        ix = int(np.clip((p[0] - xmin) // self.cell, 0, self.nx - 1))
        iy = int(np.clip((p[1] - ymin) // self.cell, 0, self.ny - 1))
        return iy * self.nx + ix

    def steer(self, pos: np.ndarray, vpref: np.ndarray, speed: np.ndarray, done: np.ndarray) -> np.ndarray:
        """Preferred velocities with every robot on a detour aimed at its next waypoint."""
        self.step += 1
        out = vpref
        for k in list(self.paths):
            path = self.paths[k]
            # waypoints within a cell and a half are reached; aim at the first one left
            d = np.hypot(*(path - pos[k]).T)
            left = np.flatnonzero(d > 1.5 * self.cell)
            last_near = np.flatnonzero(d <= 1.5 * self.cell)
            if len(last_near):
                left = left[left > last_near.max()]
            if done[k] or not len(left) or self.step > self.until[k] or speed[k] <= MOVING_SPEED:
                del self.paths[k], self.until[k]
                continue
            aim = path[left[0]] - pos[k]
            if out is vpref:
                out = vpref.copy()
            out[k] = aim / max(float(np.hypot(*aim)), 1e-12) * speed[k]
        return out

