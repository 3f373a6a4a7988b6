"""References of the detour planner's kernels (policies/_detour_kernel.py): scipy's Dijkstra
over the 8-connected grid, and the planner as it was before the compiled search (KD-tree
ball queries, scipy over every cell), frozen (tests/test_detour_kernel.py) but for the goal
inside a body's margin, which both now reach through the free cell nearest it."""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from collision_course.policies.detour import DetourPlanner


def _edges(nx: int, ny: int, cell: float):
    """The 8-connected grid's edges, each once, as the former planner listed them."""
    idx = np.arange(nx * ny).reshape(ny, nx)
    pairs = []
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = idx[: ny - dy, max(0, -dx): nx - max(0, dx)]
        b = idx[dy:, max(0, dx): nx - max(0, -dx)]
        pairs.append((a.ravel(), b.ravel(), np.hypot(dx, dy) * cell))
    return (np.concatenate([p[0] for p in pairs]), np.concatenate([p[1] for p in pairs]),
            np.concatenate([np.full(len(p[0]), p[2]) for p in pairs]))


def scipy_search(free, nx, ny, cell, g):
    ea, eb, ew = _edges(nx, ny, cell)
    keep = free[ea] & free[eb]
    n = nx * ny
    graph = coo_matrix((ew[keep], (ea[keep], eb[keep])), shape=(n, n)).tocsr()
    return dijkstra(graph, directed=False, indices=g, return_predecessors=True)


class FormerPlanner(DetourPlanner):
    """plan() as it was before the compiled search: KD-tree ball queries, the grid's edge list,
    scipy's Dijkstra over every cell, the nearest cells over the whole grid."""

    def plan(self, k, pos, goal, radius, still):
        clearance = float(radius[k]) + self.margin
        blocked = self._wall_blocked(clearance).copy()
        others = still[still != k]
        if len(others):
            tree = cKDTree(self.centres)
            for r in np.unique(radius[others]):
                sel = others[radius[others] == r]
                for h in tree.query_ball_point(pos[sel], clearance + float(r)):
                    blocked[h] = True
        free = ~blocked
        g = self._cell_of(goal[k])
        if not free[g]:
            # the goal's cell blocked: the free cell nearest the goal within the clearance
            # (over the whole grid; ties to the lower index), as the planner does since
            off_goal = np.hypot(*(self.centres - goal[k]).T)
            cand = np.flatnonzero(free & (off_goal <= clearance))
            if not len(cand):
                return False
            g = int(cand[np.lexsort((cand, off_goal[cand]))[0]])
        dist, pred = scipy_search(free, self.nx, self.ny, self.cell, g)
        off = np.hypot(*(self.centres - pos[k]).T)
        near = np.flatnonzero(off <= 3 * self.cell + clearance)
        near = near[np.isfinite(dist[near])]
        if not len(near):
            return False
        n = len(self.centres)
        start = near[np.lexsort((dist[near], np.round(off[near] / self.cell * 4)))[0]]
        path = [start]
        while path[-1] != g and len(path) < n:
            nxt = pred[path[-1]]
            if nxt < 0:
                break
            path.append(nxt)
        if dist[start] <= self._octile(start, g) + 0.5 * self.cell:
            return False
        self.paths[k] = np.vstack([self.centres[path], goal[k][None]])
        self.until[k] = self.step + max(self.hold_steps, int(len(path) * 2))
        return True
