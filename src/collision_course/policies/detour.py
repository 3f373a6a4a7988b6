"""Re-planning the preferred velocity of a deadlocked robot: a shortest path round what stands.

Local avoidance (ORCA) only ever looks at velocities, so a robot whose straight line to the
goal runs into bodies that will not move (robots parked on their goals, walls, stopped carts)
slides along them into a pocket and stays there: the deadlock rule (sim/liveness.py) sees it.
Then, and only then, the robot plans once on a coarse occupancy grid of the arena: cells whose
centre is within the robot's radius plus a margin of a wall or of a still body are blocked,
moving robots are ignored (they will have moved), and Dijkstra from the goal gives the free
cells near the robot their distance to it (compiled, _detour_kernel.py: the grid is implicit,
and the search stops once those cells are settled). The robot's path is the descent from the free cell near it that is
cheapest to leave from; its preferred velocity then aims at the path, a waypoint at a time,
until it has used the path up or the plan's time has run out. ORCA still keeps it safe.
A path as short as on an empty grid is no plan: nothing that stands is in the way, so the robot is jammed among moving ones, which the path would lead it
straight back into; the caller's turning break is what unpacks that.
"""
from __future__ import annotations

import numpy as np

from ..sim.kernel_types import Circles
from ..sim.liveness import MOVING_SPEED
from ..sim.tolerances import NO_DIRECTION
from ..sim.walls import Walls

MAX_CELLS = 200_000
# cells round a robot searched for the free cell its path starts from (beyond its clearance):
# a robot pressed against what blocks it stands on blocked cells
START_CELLS = 3


class DetourPlanner:
    def __init__(self, bounds: tuple[float, float, float, float], walls: Walls, cell: float, margin: float,
                 hold: float, dt: float) -> None:
        xmin, ymin, xmax, ymax = bounds
        self.cell = max(cell, np.hypot(xmax - xmin, ymax - ymin) / np.sqrt(MAX_CELLS))
        self.nx = max(2, int(np.ceil((xmax - xmin) / self.cell)))
        self.ny = max(2, int(np.ceil((ymax - ymin) / self.cell)))
        gx = xmin + (np.arange(self.nx) + 0.5) * self.cell
        gy = ymin + (np.arange(self.ny) + 0.5) * self.cell
        X, Y = np.meshgrid(gx, gy)
        self.centres = np.column_stack((X.ravel(), Y.ravel()))
        self._gx, self._gy = gx, gy
        self.walls, self.margin = walls, margin
        self.hold_steps = max(1, int(round(hold / dt)))
        self.paths: dict[int, np.ndarray] = {}
        self.until: dict[int, int] = {}
        self.step = 0
        self._wall_cache: dict[float, np.ndarray] = {}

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

    def plan(self, k: int, pos: np.ndarray, goal: np.ndarray, radius: np.ndarray, still: np.ndarray) -> bool:
        """Plan robot k's detour round the still bodies (indices `still`) and the walls."""
        from ._detour_kernel import Grid, block_discs, grid_dijkstra  # numba loads on first use
        clearance = float(radius[k]) + self.margin
        blocked = self._wall_blocked(clearance).copy()
        others = still[still != k]
        if len(others):
            # cells within clearance + the body's radius of a still body's centre
            reach = clearance + radius[others].astype(np.float64)
            grid = Grid(float(self.centres[0, 0] - self.cell / 2), float(self.centres[0, 1] - self.cell / 2),
                        float(self.cell), self.nx, self.ny, self._gx, self._gy)
            block_discs(blocked, grid, Circles(np.ascontiguousarray(pos[others, 0], np.float64),
                                               np.ascontiguousarray(pos[others, 1], np.float64), reach))
        if not blocked.any():
            # nothing stands anywhere: every path is as short as on an empty grid (the sums of
            # its steps are within rounding of the octile length, far inside the half-cell
            # slack below), so the search could only end in "no plan"
            return False
        free = ~blocked
        g = self._cell_of(goal[k])
        if not free[g]:
            # a goal within the grid's extra margin of a body (a pillar beside it): the path
            # leads to the free cell nearest it, within the robot's radius and margin, and ORCA
            # takes the robot the rest of the way (pillar_forest seed 706: a goal 0.63 m from a
            # pillar's centre, the robot on the pillar's far side, oscillating there for 30 s)
            window = self._window(goal[k], clearance)
            window = window[free[window]]
            off = np.hypot(*(self.centres[window] - goal[k]).T)
            window, off = window[off <= clearance], off[off <= clearance]
            if not len(window):
                return False
            g = int(window[np.lexsort((window, off))[0]])
        if _one_rectangle(free.reshape(self.ny, self.nx)):
            # the free cells are one full rectangle (an arena whose only obstacles are its
            # walls, as in a crowd whose arrived robots move aside): between two of its cells a
            # shortest path is as short as on an empty grid (an octile path stays inside the
            # bounding box of its ends), so the search below could only end in "no plan"
            return False
        # the free cell nearest the robot (its own may be blocked: it is pressed against what
        # blocks it); the nearest, not the cheapest, so the path never starts beyond a body
        start_reach = START_CELLS * self.cell + clearance
        window = self._window(pos[k], start_reach)
        off = np.hypot(*(self.centres[window] - pos[k]).T)
        near = window[off <= start_reach]
        off = off[off <= start_reach]
        # Dijkstra from the goal, stopped once every free cell the robot may start from is settled
        dist, pred = grid_dijkstra(free, self.nx, self.ny, float(self.cell), g, near[free[near]])
        reached = np.isfinite(dist[near])
        near, off = near[reached], off[reached]
        if not len(near):
            return False
        start = near[np.lexsort((dist[near], np.round(off / self.cell * 4)))[0]]
        n = len(self.centres)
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

    def _window(self, p: np.ndarray, r: float) -> np.ndarray:
        """Indices (ascending) of the cells in the square of half-side r (plus a cell) round p:
        a superset of the cells whose centre is within r of p."""
        x0, y0 = self.centres[0] - self.cell / 2
        lo_x = max(0, int(np.floor((p[0] - r - x0) / self.cell)) - 1)
        hi_x = min(self.nx - 1, int(np.floor((p[0] + r - x0) / self.cell)) + 1)
        lo_y = max(0, int(np.floor((p[1] - r - y0) / self.cell)) - 1)
        hi_y = min(self.ny - 1, int(np.floor((p[1] + r - y0) / self.cell)) + 1)
        if lo_x > hi_x or lo_y > hi_y:
            return np.empty(0, np.int64)
        iy, ix = np.mgrid[lo_y: hi_y + 1, lo_x: hi_x + 1]
        return (iy * self.nx + ix).ravel()

    def _octile(self, a: int, b: int) -> float:
        """Length of the shortest 8-connected path between cells a and b on an empty grid."""
        dx, dy = abs(a % self.nx - b % self.nx), abs(a // self.nx - b // self.nx)
        return (max(dx, dy) + (np.sqrt(2) - 1) * min(dx, dy)) * self.cell

    def _cell_of(self, p: np.ndarray) -> int:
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
            out[k] = aim / max(float(np.hypot(*aim)), NO_DIRECTION) * speed[k]
        return out



def _one_rectangle(free: np.ndarray) -> bool:
    """Whether the True cells of a (ny, nx) grid are exactly one axis-aligned rectangle."""
    rows, cols = np.flatnonzero(free.any(axis=1)), np.flatnonzero(free.any(axis=0))
    if not len(rows):
        return False
    box = free[rows[0]: rows[-1] + 1, cols[0]: cols[-1] + 1]
    return bool(box.all()) and box.size == int(np.count_nonzero(free))
