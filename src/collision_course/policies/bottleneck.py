"""Taking turns at bottlenecks: passages found from the walls and still bodies, and a queue per passage.

Local avoidance alone jams where traffic must take turns through a gap: robots from both sides
meet in a door, each waits for the other, and no deadlock break untangles a crowd pressed
into both mouths. Traffic engineers solve that with a rule everyone shares, and so does this:

- **Passages are found, not named.** The free space of a robot's centre (the arena minus the
  walls and the obstacles that never move, grown by the largest robot's radius) is
  rasterised once. A cell is *narrow* where no disc of the passage width fits round it: the
  opening of the free space by a disc of `width` (in real space: two walls, wall ends or
  pillars closer than `width`). Connected narrow cells that join two or more wide regions
  are passages (doors, single-file corridors, junctions, the gaps in a row of pillars);
  narrow cells joined to one wide region at one mouth are dead ends, kept when a robot
  starts or has its goal in one. Room corners are narrow too, but join one region and hold
  none, and a pinch between a pillar and a wall opens into its one region at two mouths:
  both are dropped.
- **A route is a walk on the region graph** (wide regions and passages): a robot whose goal
  lies beyond a passage follows the geodesic distance field of that passage (Dijkstra over
  the free grid, penalised near walls); inside it, and from then on, the field of its exit
  side, which runs through that passage and the regions it joins only. Where several passages lie on a
  shortest walk (a row of pillars, a room with two doors), it takes the one with the shortest
  way (to the passage, then from its exit's mouth to the goal), and keeps it while that way is
  within ROUTE_SLACK of the best.
- **A flow** is a passage's (entry side, exit side); the inside of a dead end is a side of its
  own. Two flows may share a passage unless one's entry is the other's exit (they would meet
  head on) or both end inside (a dead end fills from the back, one robot at a time).
- **Who goes first**: the robots that want a passage (those within `request_distance` of it
  on their route) are served from the front: nearest the passage first, then by when they
  arrived at the queue, then by index. Walking that order, a robot is let in when its flow is
  compatible with every flow inside, fewer than `capacity` robots from outside are in, and it
  overtakes no waiting robot of a conflicting flow with a higher priority, wherever that one
  stands; one of equal priority it overtakes only while its direction has let in fewer than
  `batch` robots since it last changed (batches, as at road works). Priority decides which
  direction goes; within a direction the front goes first, since a robot let in from the back
  of a crowd must wade through it (an exit served by priority clogged). A robot already inside
  is never held by the capacity or the batch. A robot let in has the right of way over every robot that is not (the policy
  raises its priority above theirs), until it is `request_distance / 2` beyond the passage;
  a robot that waits stands `queue_distance` short of the passage. Where two fit abreast, the
  robots let through keep right (one file, the left lane free for getting past).
- **A robot that blocks another's goal steps out**: a robot inside a passage that nobody let
  in (parked on its goal there, or pushed in) and that stands between a robot let in or
  first in the queue and that robot's goal, leaves through the nearest other side first and
  queues again to come back.

Liveness (docs/avoidance.md, "Bottlenecks"): with a finite number of robots, a passage wider
than one diameter plus the margins, and robots inside that move (one flow at a time cannot
meet head on, and every robot outside gives way to those inside), each group let in leaves in
finite time; the queue's order is total and a robot's place in it only moves forward but for
higher-priority robots that arrive later, of which there are finitely many; each direction's
batch is finite. So every robot is let in, in finite time.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sim.walls import Walls

MAX_CELLS = 400_000
INTERIOR = -1          # the side id of a dead end's inside
NONE = -2              # no flow
# the cost of a step grows near walls, so routes keep off them where there is room
WALL_PENALTY = 0.5
WALL_SOFT = 0.5        # m of clearance beyond the robot's radius over which the penalty fades
# m: a dead end must reach this far from its region to be one (room corners do not)
DEAD_END_DEPTH = 0.5
MERGE_CELLS = 3
CORE_SHARE = 0.75
# the queue rank of arrived robots and those without a finite priority: behind every other
LAST = -1e18
# m within which a robot in a file makes way for a higher priority behind it, and the share of
# its speed it keeps meanwhile (PassageQueue._let_pass)
PASS_DISTANCE = 2.0
PASS_SLOW = 0.5
PASS_SIDE = 0.5        # how far left the one behind aims to pass (tangent of the angle)
# where two fit abreast, how far right of its way a robot let through keeps (tangent of the
# angle): one file on the right, the left lane free for getting past (PassageQueue._steer)
KEEP_RIGHT = 0.3
TIE = 1e-9             # of a cell: distances nearer than this are equal (PassageMap._descent)
RELEASE_TIME = 3.0     # s a robot let in keeps its right of way once out of the passage, at most
# the lane in front of a mouth that waiting robots keep clear for those coming out: how far
# from the mouth beyond queue_distance, and how far either side of its axis beyond one
# robot's radius and margin (a robot coming out follows the passage's middle)
LANE_BEYOND = 1.0
LANE_SLACK = 0.1
# m: a robot keeps the passage it chose while the way through it is within this of the best
# (PassageMap.next_hop)
ROUTE_SLACK = 1.0


@dataclass(frozen=True)
class Passage:
    cells: np.ndarray          # flat indices of its narrow cells
    sides: tuple[int, ...]     # the wide regions it joins
    to_passage: np.ndarray     # m: geodesic distance of every cell to it (inf: unreachable)
    to_side: dict[int, np.ndarray]   # m: per side, distance to that side's cells at its mouth
    next_to_passage: np.ndarray      # the next cell on the descent of to_passage
    next_to_side: dict[int, np.ndarray]
    # per side, the descent of the plain distance to that side's mouth (no wall penalty): where
    # two fit abreast, the robots let through keep their lanes along it (PassageQueue._steer)
    next_to_side_plain: dict[int, np.ndarray]
    # per side, its mouth's centre and the unit axis out of the passage into that side
    mouths: dict[int, tuple[np.ndarray, np.ndarray]]


class PassageMap:
    """The arena's passages and wide regions, found once from the walls (module doc)."""

    def __init__(self, bounds: tuple[float, float, float, float], walls: Walls, radius: float, width: float,
                 anchors: np.ndarray, discs: np.ndarray | None = None) -> None:
        from scipy import ndimage
        xmin, ymin, xmax, ymax = bounds
        self.radius = radius
        self.cell = max(radius / 5.0, np.sqrt((xmax - xmin) * (ymax - ymin) / MAX_CELLS))
        self.nx = max(3, int(np.ceil((xmax - xmin) / self.cell)))
        self.ny = max(3, int(np.ceil((ymax - ymin) / self.cell)))
        self.origin = np.array([xmin, ymin], float)
        gx = xmin + (np.arange(self.nx) + 0.5) * self.cell
        gy = ymin + (np.arange(self.ny) + 0.5) * self.cell
        X, Y = np.meshgrid(gx, gy)
        self.centres = np.column_stack((X.ravel(), Y.ravel()))
        # clearance of every cell centre to the nearest wall (and to the arena's edge)
        edge = np.minimum.reduce([X - xmin, xmax - X, Y - ymin, ymax - Y]).ravel()
        clear = edge.copy()
        if walls.n_segments:
            reach = max(width, radius) + 2 * self.cell
            body, _, gap, _, _ = walls.nearest(self.centres, np.zeros(len(self.centres)), reach)
            np.minimum.at(clear, body, gap)
        # still bodies (rows x, y, radius) bound the free space as walls do: a gap between two
        # pillars, or between a pillar and a wall, is a passage like a door
        reach = max(width, radius) + 2 * self.cell
        for x, y, r in np.asarray(discs if discs is not None else np.empty((0, 3)), float).reshape(-1, 3):
            far = r + reach
            i0, i1 = (int(np.clip(np.floor((v - xmin) / self.cell), 0, self.nx - 1)) for v in (x - far, x + far))
            j0, j1 = (int(np.clip(np.floor((v - ymin) / self.cell), 0, self.ny - 1)) for v in (y - far, y + far))
            box = (np.arange(j0, j1 + 1)[:, None] * self.nx + np.arange(i0, i1 + 1)[None, :]).ravel()
            gap = np.hypot(self.centres[box, 0] - x, self.centres[box, 1] - y) - r
            clear[box] = np.minimum(clear[box], gap)
        self.clearance = clear.reshape(self.ny, self.nx)
        free = self.clearance > radius
        # only the free space some robot can reach counts (not the far side of a room's walls)
        eight = np.ones((3, 3), bool)
        comp, _ = ndimage.label(free, structure=eight)
        ij = np.floor((np.asarray(anchors, float).reshape(-1, 2) - self.origin) / self.cell).astype(np.int64)
        ix, iy = np.clip(ij[:, 0], 0, self.nx - 1), np.clip(ij[:, 1], 0, self.ny - 1)
        if free.any():
            # an anchor pressed closer to a wall than its radius counts in the free cell nearest it
            _, near = ndimage.distance_transform_edt(~free, return_indices=True)
            iy, ix = near[0][iy, ix], near[1][iy, ix]
        reached = np.unique(comp[iy, ix])
        free = free & np.isin(comp, reached[reached > 0])
        self.free = free
        # the cores of the wide regions: cells round which a disc of the passage's centre-space
        # radius fits in the free space (in a reachable space narrower than the width everywhere,
        # as a corridor with a dead end off it, CORE_SHARE of its own widest clearance). Each
        # free cell belongs to the core whose discs cover it; cells that no core covers (a
        # corridor), or that two cores cover (a door in a thin wall, seen from both rooms), are
        # narrow
        rho = max(width / 2.0 - radius, 0.0) / self.cell
        edt = ndimage.distance_transform_edt(free)
        comp = np.where(free, comp, 0)
        widest = ndimage.maximum(edt, comp, index=np.arange(comp.max() + 1))
        rho_of = np.minimum(rho, CORE_SHARE * np.asarray(widest))
        core_lab, n_core = ndimage.label(free & (edt >= rho_of[comp]), structure=eight)
        owner = np.full(free.shape, -1, np.int64)
        count = np.zeros(free.shape, np.int64)
        for c in range(1, n_core + 1):
            core = core_lab == c
            r_c = float(rho_of[comp[core][0]])
            cov = free & (ndimage.distance_transform_edt(~core) <= r_c)
            count += cov
            owner[cov] = c
        wide = free & (count == 1)
        narrow = free & (count != 1)
        wide_lab = np.where(wide, owner, 0)
        n_wide = n_core
        # pieces of one throat a few cells apart (a door near the width splits into slivers)
        # are one passage: label the narrow cells grown by MERGE_CELLS, keep the narrow ones
        joined = ndimage.binary_dilation(narrow, structure=eight, iterations=MERGE_CELLS) & free
        nar_lab, n_nar = ndimage.label(joined, structure=eight)
        nar_lab = np.where(narrow, nar_lab, 0)
        self.region = np.full(self.ny * self.nx, NONE, np.int64)      # wide region id, or NONE
        self.region[wide.ravel()] = wide_lab.ravel()[wide.ravel()] - 1
        self.n_wide = int(n_wide)
        # nearest free cell of every cell (for a robot pressed closer to a wall than its radius)
        _, idx = ndimage.distance_transform_edt(~free, return_indices=True)
        self.nearest_free = (idx[0] * self.nx + idx[1]).ravel()
        self._graph = self._grid_graph(free, radius)
        self._plain = self._grid_graph(free, radius, penalty=0.0)
        anchor_cells = self.cell_of(anchors) if len(anchors) else np.empty(0, np.int64)
        self.passages: list[Passage] = []
        self.passage_of = np.full(self.ny * self.nx, NONE, np.int64)
        grown = ndimage.binary_dilation
        found: list[tuple[np.ndarray, tuple[int, ...], np.ndarray]] = []
        for k in range(1, n_nar + 1):
            mask = nar_lab == k
            ring = grown(mask, structure=eight) & wide
            sides = tuple(int(s) for s in np.unique(wide_lab[ring]) - 1)
            cells = np.flatnonzero(mask.ravel())
            if len(sides) == 0:
                continue
            if len(sides) == 1:
                holds_goal = np.isin(anchor_cells, cells).any()
                mouth = np.flatnonzero((ring & (wide_lab == sides[0] + 1)).ravel())
                depth = self._field(mouth)[cells].max() if len(mouth) else 0.0
                # a pinch with its one region on both sides (between a pillar and a wall, the
                # region going round the pillar) opens at two mouths: it is no dead end
                _, mouths_apart = ndimage.label(grown(ring, structure=eight), structure=eight)
                if not holds_goal or depth < DEAD_END_DEPTH or mouths_apart > 1:
                    self.region[cells] = sides[0]      # a corner of that region, no passage
                    continue
            found.append((cells, sides, ring))
            self.passage_of[cells] = len(found) - 1
        # a passage's fields to its sides run through it and the regions it joins only, after
        # every room corner has joined its region: one descent carries a robot let in from its
        # side through the passage to its exit (the nearest passage cell, followed in turn, sent
        # one back and forth between a jamb's corner and the gap beside it), and never through
        # another gap in the same row
        node_all = np.where(self.passage_of >= 0, self.n_wide + self.passage_of, self.region)
        for pid, (cells, sides, ring) in enumerate(found):
            keep = np.isin(node_all, [self.n_wide + pid, *sides])
            graph, plain_graph = self._within(self._graph, keep), self._within(self._plain, keep)
            to_side, next_side, plain, mouths = {}, {}, {}, {}
            for s in sides:
                mouth = np.flatnonzero((ring & (wide_lab == s + 1)).ravel())
                mouths[s] = self._mouth(cells, mouth)
                to_side[s] = self._field(mouth, graph)
                next_side[s] = self._descent(to_side[s])
                plain[s] = self._descent(self._field(mouth, plain_graph), straight_first=True)
            to_passage = self._field(cells)
            self.passages.append(Passage(cells, sides, to_passage, to_side, self._descent(to_passage), next_side,
                                         plain, mouths))
        # where two robots fit abreast in a passage: its widest clearance within a robot's
        # diameter and margins of the cell (the passage's half width, wherever across it the
        # robot stands), counting passage cells only (not the room beyond a door's mouth)
        span = max(1, int(np.ceil(2.0 * radius / self.cell)))
        inner = np.where((self.passage_of >= 0).reshape(self.ny, self.nx), self.clearance, 0.0)
        self.two_abreast = (ndimage.maximum_filter(inner, size=2 * span + 1) >= 2.0 * radius).ravel()
        # the region graph: node ids 0..n_wide-1 wide regions, n_wide + p passage p
        n_nodes = self.n_wide + len(self.passages)
        hop = np.full((n_nodes, n_nodes), NONE, np.int64)
        hops = np.full((n_nodes, n_nodes), np.iinfo(np.int64).max // 2, np.int64)
        adj: list[list[int]] = [[] for _ in range(n_nodes)]
        for p, ps in enumerate(self.passages):
            for s in ps.sides:
                adj[self.n_wide + p].append(s)
                adj[s].append(self.n_wide + p)
        for t in range(n_nodes):          # breadth first from every target: the first hop toward it
            hop[t, t] = t
            hops[t, t] = 0
            frontier = [t]
            while frontier:
                nxt = []
                for u in frontier:
                    for w in adj[u]:
                        if hop[w, t] == NONE:
                            hop[w, t] = u
                            hops[w, t] = hops[u, t] + 1
                            nxt.append(w)
                frontier = nxt
        self.hop = hop
        self.hops = hops      # how many nodes apart on the region graph

    def next_hop(self, cells: np.ndarray, node: np.ndarray, gcell: np.ndarray, gnode: np.ndarray,
                 prev: np.ndarray, slack: float) -> np.ndarray:
        """The next region-graph node of each robot (node, gnode valid) on its way to its goal.
        From a wide region with more than one passage on a shortest route (a row of pillars, a
        room with two doors), the one with the shortest way: to the passage, then from its exit
        mouth to the goal. The passage it chose before (`prev`) stays while its way is within
        `slack` m of the best, so a robot near a tie does not swing between two."""
        nw = self.n_wide
        nxt = self.hop[node, gnode]
        wide = (node < nw) & (node != gnode)
        if not wide.any() or len(self.passages) < 2:
            return nxt
        cost = np.full((len(cells), len(self.passages)), np.inf)
        for p, ps in enumerate(self.passages):
            pn = nw + p
            ok = wide & np.isin(node, ps.sides) & (self.hops[pn, gnode] == self.hops[node, gnode] - 1)
            if not ok.any():
                continue
            rest = np.zeros(len(cells))
            ex = self.hop[pn, gnode]
            for s in ps.sides:
                # the goal in the region beyond: the way on from the exit's mouth (a goal further
                # on: the way to the passage decides)
                k = ok & (ex == s) & (gnode == s)
                rest[k] = ps.to_side[s][gcell[k]]
            cost[ok, p] = ps.to_passage[cells[ok]] + rest[ok]
        rows = np.flatnonzero(wide & np.isfinite(cost).any(axis=1))
        best = np.argmin(cost[rows], axis=1)
        was = prev[rows]
        keep = (was >= 0) & (was < len(self.passages))
        c_was = np.where(keep, cost[rows, np.clip(was, 0, len(self.passages) - 1)], np.inf)
        keep &= c_was <= cost[rows, best] + slack
        out = nxt.copy()
        out[rows] = nw + np.where(keep, was, best)
        return out

    def _grid_graph(self, free: np.ndarray, radius: float, penalty: float = WALL_PENALTY):
        """Sparse 8-neighbour graph of the free cells (no corner cutting), each step's cost its
        length times a penalty that grows near walls (`penalty` at a wall, none for the plain
        distance)."""
        from scipy.sparse import csr_matrix
        ny, nx = free.shape
        idx = np.arange(ny * nx).reshape(ny, nx)
        soft = 1.0 + penalty * np.clip(1.0 - (self.clearance - radius) / WALL_SOFT, 0.0, 1.0)
        rows, cols, w = [], [], []
        flat = free.ravel()
        for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
            # every cell (y, x) whose neighbour (y + dy, x + dx) lies on the grid
            ia = idx[: ny - dy, max(0, -dx): nx - max(0, dx)].ravel()
            ib = ia + dy * nx + dx
            ok = flat[ia] & flat[ib]
            if dy and dx:      # a diagonal step needs both orthogonal cells free
                ok &= flat[ia + dy * nx] & flat[ia + dx]
            ia, ib = ia[ok], ib[ok]
            step = self.cell * np.hypot(dy, dx)
            cost = step * 0.5 * (soft.ravel()[ia] + soft.ravel()[ib])
            rows += [ia, ib]
            cols += [ib, ia]
            w += [cost, cost]
        n = ny * nx
        return csr_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))

    @staticmethod
    def _within(graph, keep: np.ndarray):
        """The graph's edges between cells that `keep` holds both ends of (no explicit zeros:
        csgraph would take them for edges of no length)."""
        from scipy.sparse import csr_matrix
        coo = graph.tocoo()
        ok = keep[coo.row] & keep[coo.col]
        return csr_matrix((coo.data[ok], (coo.row[ok], coo.col[ok])), shape=graph.shape)

    def _field(self, sources: np.ndarray, graph=None) -> np.ndarray:
        """m: geodesic distance of every cell to the nearest of `sources` (inf: unreachable),
        over the penalised grid or `graph`."""
        from scipy.sparse.csgraph import dijkstra
        if not len(sources):
            return np.full(self.ny * self.nx, np.inf)
        return np.asarray(dijkstra(self._graph if graph is None else graph, indices=sources, min_only=True))

    def _descent(self, field: np.ndarray, straight_first: bool = False) -> np.ndarray:
        """Per cell, its neighbour with the least distance (itself where none is less); ties go
        to the first neighbour looked at, the straight ones first if `straight_first`. Along an
        axis-aligned corridor the plain distance to its mouth is the same at three neighbours
        ahead, and the first diagonal taken bent every robot toward one wall."""
        ny, nx = self.ny, self.nx
        f = field.reshape(ny, nx)
        best = f.copy()
        nxt = np.arange(ny * nx).reshape(ny, nx)
        pad = np.pad(f, 1, constant_values=np.inf)
        pidx = np.pad(nxt, 1, constant_values=0)
        order = [(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dy or dx]
        # distances summed along different paths differ in their last bits: a tie is a tie
        tie = TIE * self.cell if straight_first else 0.0
        if straight_first:
            order.sort(key=lambda d: abs(d[0]) + abs(d[1]))      # stable: diagonals keep their order
        for dy, dx in order:
            cand = pad[1 + dy: 1 + dy + ny, 1 + dx: 1 + dx + nx]
            ci = pidx[1 + dy: 1 + dy + ny, 1 + dx: 1 + dx + nx]
            better = cand < best - tie
            best = np.where(better, cand, best)
            nxt = np.where(better, ci, nxt)
        return nxt.ravel()

    def cell_of(self, pos: np.ndarray) -> np.ndarray:
        """Flat index of the free cell each position lies in (or the nearest free one)."""
        ij = np.floor((np.asarray(pos, float).reshape(-1, 2) - self.origin) / self.cell).astype(np.int64)
        ix = np.clip(ij[:, 0], 0, self.nx - 1)
        iy = np.clip(ij[:, 1], 0, self.ny - 1)
        return self.nearest_free[iy * self.nx + ix]

    def node_of(self, cells: np.ndarray) -> np.ndarray:
        """Region-graph node of each cell: its wide region, or n_wide + its passage (NONE: a
        narrow cell of no passage, as a room corner, counted with the wide region next to it)."""
        node = np.where(self.passage_of[cells] >= 0, self.n_wide + self.passage_of[cells], self.region[cells])
        return node

    def _mouth(self, cells: np.ndarray, mouth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A mouth's centre and the unit axis out of the passage through it: the direction in
        which its cells spread least (they lie across the opening), pointing away from the
        passage's cells. (From the passage's centroid to the mouth's: the cells of a wide door
        lie within 0.15 m of its mouths, and the axis came out 14 degrees off the wall's normal.)"""
        pts = self.centres[mouth]
        centre = pts.mean(axis=0)
        if len(pts) < 2:
            return centre, np.zeros(2)
        _, vecs = np.linalg.eigh(np.cov((pts - centre).T))
        axis = vecs[:, 0]
        return centre, (axis if (centre - self.centres[cells].mean(axis=0)) @ axis >= 0.0 else -axis)

    def aim(self, nxt: np.ndarray, cells: np.ndarray, hops: int) -> np.ndarray:
        """The point `hops` cells down a descent from each cell."""
        c = cells.copy()
        for _ in range(hops):
            c = nxt[c]
        return self.centres[c]


def compatible(f: tuple[int, int], g: tuple[int, int]) -> bool:
    """Two flows may share a passage unless one's entry is the other's exit (head on), or both
    end inside a dead end (which fills one robot at a time)."""
    return f[0] != g[1] and f[1] != g[0] and not (f[1] == INTERIOR and g[1] == INTERIOR)


@dataclass(frozen=True)
class Where:
    """Each robot's place this step, as the queue's stages read it (rows: robots)."""

    cells: np.ndarray          # the free cell it stands in
    node: np.ndarray           # its region-graph node (NONE: none)
    gcell: np.ndarray          # its goal's cell and node
    gnode: np.ndarray
    want: np.ndarray           # the passage it heads for (NONE: none)
    flow: np.ndarray           # (n, 2): its (entry, exit) there
    inside: np.ndarray         # it stands in a passage


@dataclass(frozen=True)
class Directive:
    """What the queue asks of each robot this step (rows: robots)."""

    managed: np.ndarray        # robots whose preferred velocity the queue sets
    velocity: np.ndarray       # (n, 2) preferred velocities (unmanaged rows: as given)
    waiting: np.ndarray        # robots told to stand in the queue (not stuck: held)
    right_of_way: np.ndarray   # robots let into a passage: above every robot that is not
    remaining: np.ndarray      # m: a robot let in, how far it still has to its passage's exit
    queued: np.ndarray         # robots in a queue, not let in yet
    to_gap: np.ndarray         # m: a robot in a queue, how far it is from its passage
    approaching: np.ndarray    # robots let in, still on their side of the passage


class PassageQueue:
    """Per passage, who is inside in which flow and who waits, from step to step (module doc)."""

    def __init__(self, pmap: PassageMap, n: int, dt: float, request_distance: float, queue_distance: float,
                 batch: int, capacity: int, lookahead: float, release: float,
                 keep_right: np.ndarray | None = None, convoy: np.ndarray | None = None,
                 capacity_of: np.ndarray | None = None) -> None:
        self.map = pmap
        # robots that keep right where two fit abreast (driven ones follow the penalised field:
        # a unicycle tilted toward a wall meets its eps-grown margin, and at the T-junction
        # 21 of 66 came home keeping right, 40 following the field)
        self.keep_right = np.ones(n, bool) if keep_right is None else np.asarray(keep_right, bool)
        # robots that take the waiting robots ahead of them in their flow in with them once let
        # in (driven ones: they cannot slip past them, _grant)
        self.convoy = np.zeros(n, bool) if convoy is None else np.asarray(convoy, bool)
        self.n, self.dt = n, dt
        self.request_distance, self.queue_distance, self.batch = request_distance, queue_distance, batch
        # per robot, the most let in from outside at once while it is let in (driven robots
        # fewer, _grant); `capacity` for every robot unless given
        self.capacity_of = np.full(n, capacity, np.int64) if capacity_of is None else np.asarray(capacity_of, np.int64)
        self.release = release
        self.out_since = np.full(n, -1, np.int64)      # the step a robot let in came out of it
        self.hops = max(1, int(round(lookahead / pmap.cell)))
        self.grant = np.full(n, NONE, np.int64)        # the passage a robot was let into
        self.flow = np.full((n, 2), NONE, np.int64)    # its (entry side, exit side) there
        self.queue = np.full(n, NONE, np.int64)        # the passage whose queue it stands in
        self.arrival = np.zeros(n, np.int64)           # the step it joined that queue
        self.served = np.zeros(len(pmap.passages), np.int64)     # let in since the direction changed
        self.direction: list[tuple[int, int] | None] = [None] * len(pmap.passages)
        self.step = 0
        self.route = np.full(n, NONE, np.int64)        # the passage it headed for last step
        self.been_in = np.zeros(n, bool)               # a robot let in has been inside its passage

    def update(self, pos: np.ndarray, vpref: np.ndarray, goal: np.ndarray, has_goal: np.ndarray,
               done: np.ndarray, priority: np.ndarray, nominal: np.ndarray) -> Directive:
        """This step's queue: routes, who is let in, who waits, who steps out."""
        self.step += 1
        at = self._routes(pos, goal, has_goal)
        self._release(at, done)
        self._step_out(at, done)
        # the queue's priorities: arrived robots and those without a finite priority last
        prio = np.where(np.isfinite(priority[: self.n]) & ~done, priority[: self.n], LAST)
        self._grant(at, done, prio, pos)
        speed = np.hypot(vpref[:, 0], vpref[:, 1])
        speed = np.where(speed > 0, speed, nominal[: self.n])     # parked robots that step out
        out, managed, waiting = self._steer(at, pos, vpref, speed, has_goal, done, prio)
        return self._ranking(at, out, managed, waiting)

    def _routes(self, pos: np.ndarray, goal: np.ndarray, has_goal: np.ndarray) -> Where:
        """Where each robot is on the region graph, the passage it heads for and its flow there."""
        m, n, nw = self.map, self.n, self.map.n_wide
        cells = m.cell_of(pos[:n])
        node = m.node_of(cells)
        gcell = m.cell_of(goal)
        gnode = m.node_of(gcell)
        routed = has_goal & (node >= 0) & (gnode >= 0)
        want = np.full(n, NONE, np.int64)
        flow = np.full((n, 2), NONE, np.int64)
        nxt = np.where(routed, m.next_hop(cells, np.maximum(node, 0), gcell, np.maximum(gnode, 0), self.route,
                                          ROUTE_SLACK), NONE)
        k = np.flatnonzero(routed & (node < nw) & (node != gnode) & (nxt >= nw))
        want[k] = nxt[k] - nw
        flow[k, 0] = node[k]
        flow[k, 1] = np.where(nxt[k] == gnode[k], INTERIOR, m.hop[nxt[k], gnode[k]])
        # the passage each robot heads for, kept for next step's choice (a robot let in keeps its own)
        self.route = np.where(self.grant >= 0, self.grant, np.where(nxt >= nw, nxt - nw, NONE))
        inside = routed & (node >= nw)
        k = np.flatnonzero(inside)
        want[k] = node[k] - nw
        flow[k, 1] = np.where(node[k] == gnode[k], INTERIOR, m.hop[node[k], gnode[k]])
        for r in k:
            # entry: the nearest side that is not its exit; none (the inside) where the exit is
            # the only side, as for a robot leaving a dead end
            ps = m.passages[want[r]]
            sides = [s for s in ps.sides if s != flow[r, 1]]
            flow[r, 0] = min(sides, key=lambda s: ps.to_side[s][cells[r]]) if sides else INTERIOR
        return Where(cells, node, gcell, gnode, want, flow, inside)

    def _release(self, at: Where, done: np.ndarray) -> None:
        """Robots let in give up their turn: through (`release` beyond the passage in their exit
        region, or out of it for RELEASE_TIME), home inside a dead end, or no longer on a route
        through it."""
        nw = self.map.n_wide
        node, cells, want = at.node, at.cells, at.want
        for r in np.flatnonzero(self.grant >= 0):
            p = int(self.grant[r])
            ps = self.map.passages[p]
            ex = int(self.flow[r, 1])
            if ex == INTERIOR:
                gone = bool(done[r]) and node[r] == nw + p or node[r] < nw and want[r] != p
            else:
                beyond = node[r] == ex
                if not beyond:
                    self.out_since[r] = -1
                elif self.out_since[r] < 0:
                    self.out_since[r] = self.step
                # a robot boxed in by the queue on its exit side must not hold the passage for good
                gone = beyond and (ps.to_passage[cells[r]] > self.release
                                   or (self.step - self.out_since[r]) * self.dt >= RELEASE_TIME)
                gone = gone or (node[r] < nw and node[r] != ex and want[r] != p)
            if gone:
                self.been_in[r] = False
                self.out_since[r] = -1
                self.grant[r] = NONE
                self.flow[r] = NONE

    def _step_out(self, at: Where, done: np.ndarray) -> None:
        """Robots nobody let in that stand in a passage somebody wants leave it first: moving
        ones always, parked ones in a dead end where their home is nearer its mouth than the
        goal of one who wants in (by homes, not positions, so two parked robots never turn each
        other out in turn)."""
        nw = self.map.n_wide
        for p, ps in enumerate(self.map.passages):
            wanting = np.flatnonzero((at.want == p) & (self.grant != p) & ~(done & at.inside))
            held = np.flatnonzero(at.inside & (at.node == nw + p) & (self.grant != p))
            if not len(wanting) or not len(held):
                continue
            for r in held:
                if not done[r] and at.want[r] == p:
                    continue                       # in the queue like any other
                blocks = True
                if done[r] and len(ps.sides) == 1:
                    depth = ps.to_side[ps.sides[0]]
                    blocks = bool(np.any(depth[at.gcell[r]] < depth[at.gcell[wanting]]))
                if blocks:
                    self.grant[r] = p
                    self.been_in[r] = False
                    self.flow[r] = (INTERIOR, self._escape(ps, at.cells[r], at.flow, wanting))

    def _grant(self, at: Where, done: np.ndarray, prio: np.ndarray, pos: np.ndarray) -> None:
        """Stamp arrivals in the queues and let robots in, passage by passage, in each queue's
        order (module doc, "Who goes first"); `prio` is the queue's priority (update)."""
        n, nw = self.n, self.map.n_wide
        near = np.zeros(n, bool)
        for p, ps in enumerate(self.map.passages):
            rows = np.flatnonzero(at.want == p)
            near[rows] = ps.to_passage[at.cells[rows]] <= self.request_distance
        # an arrived robot inside the passage its goal is in is home: it wants no turn (let in
        # again, it would hold a dead end shut for good)
        near &= ~(done & at.inside & (at.node == at.gnode))
        joined = near & (self.grant < 0) & (self.queue != at.want)
        self.arrival[joined] = self.step
        self.queue = np.where(near & (self.grant < 0), at.want, NONE)
        for p in range(len(self.map.passages)):
            active = [tuple(f) for f in self.flow[self.grant == p]]
            if not active:
                self.direction[p] = None
            rows = np.flatnonzero(self.queue == p)
            # the front of the queue first, as at any queue: nearest the passage, then first come
            order = rows[np.lexsort((rows, self.arrival[rows], self.map.passages[p].to_passage[at.cells[rows]]))]
            f0, f1 = at.flow[order, 0], at.flow[order, 1]
            to_p = self.map.passages[p].to_passage[at.cells]
            wait_prio = prio[order].copy()          # -inf once let in: it no longer waits
            for k, r in enumerate(order):
                f = (int(f0[k]), int(f1[k]))
                # the waiting robots whose flow would meet this one's head on (compatible, negated)
                against = (f1 == f[0]) | (f0 == f[1]) | ((f1 == INTERIOR) & (f[1] == INTERIOR))
                rival = float(wait_prio[against].max(initial=-np.inf))
                # metering and batches are at the entrance: a robot already inside (pushed in, or
                # in when its direction's batch ran out) is never held there, where it blocks the
                # way out of the robots let in behind it
                outside = at.node[r] < nw
                metered = outside and len(active) >= self.capacity_of[r]
                # it overtakes no waiting robot of a conflicting flow with a higher priority, and
                # one of equal priority only while its direction's batch lasts
                overtakes = outside and (rival > prio[r] or (rival == prio[r] and self.direction[p] == f
                                                             and self.served[p] >= self.batch))
                # but a waiting robot ahead of a driven one let in behind it in its own flow goes
                # in ahead of it: it stands in that one's way, and a driven robot cannot slip past
                # a waiting one, nor can that one part for it without turning first (door_2d with
                # unicycles, dev seed 2: two let in stood behind the waiting front for 20 s while
                # the other side's higher priorities waited for the passage to clear)
                blocked = self._convoy_behind(p, f, int(r), at, to_p, pos)
                if overtakes and len(blocked):
                    overtakes = False
                # and where the passage is full, it takes the turn of the one let in farthest
                # behind it, which waits again: a driven robot cannot get past it, so the turn
                # it holds is no use to it (diff drive door_4d dev seed 0: the three let in
                # stood behind the waiting front for the whole run, nobody went through)
                if metered and len(blocked):
                    b = int(blocked[np.argmax(to_p[blocked])])
                    active.remove(tuple(self.flow[b]))
                    self.grant[b] = NONE
                    self.flow[b] = NONE
                    self.queue[b] = p
                    metered = len(active) >= self.capacity_of[r]
                if metered or overtakes or not all(compatible(f, g) for g in active):
                    continue
                self.grant[r] = p
                self.been_in[r] = False
                self.flow[r] = f
                if self.direction[p] != f:
                    self.direction[p] = f
                    self.served[p] = 0
                self.served[p] += 1
                active.append(f)
                self.queue[r] = NONE
                wait_prio[k] = -np.inf

    def _convoy_behind(self, p: int, f: tuple[int, int], r: int, at: Where, to_p: np.ndarray,
                       pos: np.ndarray) -> np.ndarray:
        """The driven robots let into passage p in waiting robot r's flow f, still on their side,
        whose way r stands in (`convoy`, _grant): r is nearer the passage than each, and within
        two bodies of the straight way from it to the passage's mouth on their side."""
        nw = self.map.n_wide
        behind = np.flatnonzero((self.grant == p) & self.convoy & (self.flow[:, 0] == f[0])
                                & (self.flow[:, 1] == f[1]) & (at.node < nw) & ~self.been_in
                                & (to_p > to_p[r]))
        if not len(behind) or f[0] not in self.map.passages[p].mouths:
            return behind[:0]
        mouth, _ = self.map.passages[p].mouths[f[0]]
        way = mouth - pos[behind]
        length2 = np.maximum(np.einsum("ij,ij->i", way, way), 1e-12)
        along = np.clip(np.einsum("ij,ij->i", pos[r] - pos[behind], way) / length2, 0.0, 1.0)
        off = np.hypot(*(pos[r] - (pos[behind] + along[:, None] * way)).T)
        return behind[off < 4.0 * self.map.radius]

    def _steer(self, at: Where, pos: np.ndarray, vpref: np.ndarray, speed: np.ndarray, has_goal: np.ndarray,
               done: np.ndarray, priority: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Preferred velocities: down the passage's field toward it, standing `queue_distance`
        short of it while not let in; once let in, into it and on to the exit side (a dead end:
        the goal as given), and away from it until released. Returns (velocity, managed, waiting)."""
        m, n, nw = self.map, self.n, self.map.n_wide
        node, cells = at.node, at.cells
        out = vpref.copy()
        managed = np.zeros(n, bool)
        waiting = np.zeros(n, bool)
        ent, ex = self.flow[:, 0], self.flow[:, 1]
        for p, ps in enumerate(m.passages):
            rows = np.flatnonzero((at.want == p) & (node < nw) & (self.grant != p))
            if len(rows):
                out[rows] = self._toward(pos[rows], m.aim(ps.next_to_passage, cells[rows], self.hops), speed[rows])
                hold = ps.to_passage[cells[rows]] <= self.queue_distance
                out[rows[hold]] = 0.0
                waiting[rows[hold]] = True
                # only on a side robots let in are coming out to: in an evacuation, waiting
                # robots moved off the lane approached the exit from both sides and met in its
                # mouth (held-out evacuation_80 seed 102: 39 of 80 home, 80 with no lane)
                met = rows[np.isin(node[rows], ex[self.grant == p])]
                out[met] = self._off_lane(ps, node[met], pos[met], out[met], speed[met])
                managed[rows] = True
            mine = self.grant == p
            # once in, a robot goes on down its exit side's field (which runs through this
            # passage only) even where that takes it over a cell of its entry side again: beside
            # a jamb's corner, the nearest passage cell lay behind a robot, the exit's field led
            # back out of it, and it swung between the two every step (pillar_gate dev seed 3)
            self.been_in[mine & (node == nw + p)] = True
            entering = mine & (node < nw) & (node != ex) & (ent != INTERIOR) & ~self.been_in
            through = mine & ((node == nw + p) | (self.been_in & (node < nw) & (node != ex))) & (ex != INTERIOR)
            leaving = mine & ~entering & ~through & (node == ex) & (~has_goal | (at.gnode != node) | done)
            rows = np.flatnonzero(entering)
            out[rows] = self._toward(pos[rows], m.aim(ps.next_to_passage, cells[rows], self.hops), speed[rows])
            for s in ps.sides:
                rows = np.flatnonzero(through & (ex == s))
                # where two fit abreast, keep right: along the plain field (the penalised one
                # bends every robot toward the passage's middle, and two abreast steered into
                # each other there: a T's stem, one stopped at the stem's foot and held the file
                # behind it) and KEEP_RIGHT off it, into one file on the right
                abreast = m.two_abreast[cells[rows]] & self.keep_right[rows]
                aim = np.empty((len(rows), 2))
                aim[~abreast] = m.aim(ps.next_to_side[s], cells[rows[~abreast]], self.hops)
                aim[abreast] = m.aim(ps.next_to_side_plain[s], cells[rows[abreast]], self.hops)
                v = self._toward(pos[rows], aim, speed[rows])
                right = np.column_stack((v[:, 1], -v[:, 0]))
                v[abreast] = (v[abreast] + KEEP_RIGHT * right[abreast]) / np.sqrt(1.0 + KEEP_RIGHT ** 2)
                out[rows] = self._let_pass(ps.to_side[s][cells[rows]], pos[rows], v, cells[rows], priority[rows])
            rows = np.flatnonzero(leaving)
            back = m.aim(ps.next_to_passage, cells[rows], self.hops)
            out[rows] = self._toward(pos[rows], 2 * pos[rows] - back, speed[rows])
            steered = entering | through | leaving
            managed[mine & ~steered] = False     # let in, but going on its own way (to its goal)
            managed |= steered
        return out, managed, waiting

    def _ranking(self, at: Where, out: np.ndarray, managed: np.ndarray, waiting: np.ndarray) -> Directive:
        """The directive, with what the policy ranks robots by: the way left to the exit of
        those let in, the distance to the passage of those queued."""
        n, nw = self.n, self.map.n_wide
        rights = self.grant >= 0
        # the right of way over everyone starts at the passage: a robot let in but still on its
        # side gives way to the robots that are not in a queue, those coming out among them
        # (else the two groups box each other in at the mouth)
        approaching = rights & (at.node < nw) & (at.node == self.flow[:, 0])
        remaining = np.zeros(n)
        queued = (self.queue >= 0) & ~rights
        to_gap = np.zeros(n)
        for p, ps in enumerate(self.map.passages):
            mine = rights & (self.grant == p)
            for s in ps.sides:
                rows = np.flatnonzero(mine & (self.flow[:, 1] == s))
                remaining[rows] = ps.to_side[s][at.cells[rows]]
                # into a dead end: the deeper, the nearer it is done
                rows = np.flatnonzero(mine & (self.flow[:, 1] == INTERIOR) & (self.flow[:, 0] == s))
                remaining[rows] = -ps.to_side[s][at.cells[rows]]
            rows = np.flatnonzero(queued & (self.queue == p))
            to_gap[rows] = ps.to_passage[at.cells[rows]]
        remaining = np.where(np.isfinite(remaining), remaining, 0.0)
        to_gap = np.where(np.isfinite(to_gap), to_gap, 0.0)
        return Directive(managed, out, waiting, rights, remaining, queued, to_gap, approaching)

    def _let_pass(self, remaining: np.ndarray, pos: np.ndarray, vel: np.ndarray, cells: np.ndarray,
                  priority: np.ndarray) -> np.ndarray:
        """Preferred velocities of robots in one flow through a passage, where one with a higher
        priority close behind (within PASS_DISTANCE, on the way to the same exit) gets past: the
        one ahead keeps right and slows to PASS_SLOW, as the thesis's lower priority slows down,
        where the passage leaves room for two abreast (its clearance there is at least two
        robots' radii and margins). In a file one behind is otherwise held behind every lower
        one ahead of it, and a T-junction's higher priority came through later on the mean."""
        if len(pos) < 2:
            return vel
        ahead = remaining[None, :] - remaining[:, None]          # [a, b]: how far b is behind a
        near = np.hypot(*(pos[None, :, :] - pos[:, None, :]).transpose(2, 0, 1)) <= PASS_DISTANCE
        behind = (ahead > 0) & (ahead <= PASS_DISTANCE) & near & (priority[None, :] > priority[:, None])
        room = self.map.two_abreast[cells]
        slow = behind.any(axis=1) & room            # keeps right and slows
        past = behind.any(axis=0) & room & ~slow    # keeps left and goes on
        if not (slow.any() or past.any()):
            return vel
        out = vel.copy()
        right = np.column_stack((vel[:, 1], -vel[:, 0]))
        out[slow] = (vel[slow] + right[slow]) / np.sqrt(2.0) * PASS_SLOW
        out[past] = (vel[past] - PASS_SIDE * right[past]) / np.sqrt(1.0 + PASS_SIDE ** 2)
        return out

    def _off_lane(self, ps: Passage, side: np.ndarray, pos: np.ndarray, vel: np.ndarray,
                  speed: np.ndarray) -> np.ndarray:
        """Preferred velocities `vel` of robots queued on `side` of a passage, kept out of the lane
        in front of its mouth: sideways out of it while in it, and along its edge rather than into
        it when walking up. Those coming out are then not met head on by robots walking up, nor
        by a ring of waiting ones (robots with real drives cannot slip through one: unicycles at a
        door of 2 diameters, 1 robot through every 5 s against 5 for omnidirectional robots)."""
        out = vel.copy()
        half = 2.0 * self.map.radius + LANE_SLACK
        for s in ps.sides:
            rows = np.flatnonzero(side == s)
            if not len(rows):
                continue
            centre, axis = ps.mouths[s]
            left = np.array([-axis[1], axis[0]])
            rel = pos[rows] - centre
            along = rel @ axis
            lateral = rel @ left
            sign = np.where(lateral > 0.0, 1.0, -1.0)
            ahead = (along > -self.map.radius) & (along < self.queue_distance + LANE_BEYOND)
            inside = ahead & (np.abs(lateral) < half)
            out[rows[inside]] = sign[inside, None] * left * speed[rows[inside], None]
            # just outside, walking up: no velocity toward the lane's axis while at its edge
            edge = ahead & ~inside & (np.abs(lateral) < half + self.map.radius)
            into = edge & (sign * (vel[rows] @ left) < 0.0)
            v = vel[rows[into]]
            out[rows[into]] = v - (v @ left)[:, None] * left
        return out

    @staticmethod
    def _toward(pos: np.ndarray, aim: np.ndarray, speed: np.ndarray) -> np.ndarray:
        d = aim - pos
        dist = np.hypot(d[:, 0], d[:, 1])
        unit = d / np.where(dist > 0, dist, 1.0)[:, None]
        return unit * speed[:, None]

    def _escape(self, ps: Passage, cell: int, flow: np.ndarray, wanting: np.ndarray) -> int:
        """The side a robot in the way leaves by: the exit of those who want in where that is a
        side (it moves ahead of them), else the nearest side."""
        exits = [int(flow[w, 1]) for w in wanting if flow[w, 1] in ps.sides]
        if exits:
            return exits[0]
        return min(ps.sides, key=lambda s: ps.to_side[s][cell])
