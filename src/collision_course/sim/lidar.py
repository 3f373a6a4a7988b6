"""Seeing as robots see: a 2-D lidar per robot, detection, tracking, and what each robot knows.

`sensing: {model: lidar}` replaces the ideal picture (every body within range, through walls)
by what the robots' scans show. Each scan step (`rate` Hz) every robot casts `beams` rays over
`fov` degrees from its centre against every other body and every wall, the arena's sides
included (_lidar_kernel.cast, compiled); ranges get seeded Gaussian noise. Then, per robot:

1. **Background**: the robot knows the map, so it casts the same beams against the walls
   alone; a return short of that map range is an object, the rest is wall.
2. **Clusters and circles**: consecutive object returns closer than `cluster_gap` form a
   cluster, fitted with a circle: centre, radius, and the standard deviation of each
   (_lidar_kernel.detect).
3. **Association**: detections are matched to the robot's own tracks by gated nearest
   neighbour on the predicted positions (closest pairs first, each track and detection once).
   A detection no track claims starts a track on the body it is recognised as (the nearest
   body to the fitted centre; robots are assumed to recognise who they see, as priorities
   and ids need). A robot's track ends `coast` s after its last detection.
4. **One picture**: every body's detections by all robots are fused (inverse-variance mean)
   and fed to a constant-velocity Kalman filter per body (the model of `velocity: tracked`,
   position-only measurements with the fit's own variance). Predictors and policies see a
   body only through a robot that tracks it: `Observation.visible[r, b]` says whether robot r
   has a track on body b (a robot always knows itself), and the broad phase drops every pair
   neither of whose robots tracks the other. Tracked bodies carry the filter's means; a body no
   robot tracks keeps its odometry entry, which no pair reaches.

Walls stay known from the map, as with ideal sensing. What each robot could truly see (the
hit codes of its beams, never given to a plug-in) is kept for `measure`: the first time each
body was visible to each robot.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial import cKDTree

from .kernel_types import Capsules, Circles
from .keysets import member
from .state import Observation, Tracks, Visible
from .tolerances import DIV_GUARD, TIME_SLACK, WHOLE_SLACK
from .tracking import FLOOR
from .walls import Walls

GATE_SIGMAS = 3.0
GATE_MIN = 0.3          # m: a track is never gated tighter than this
GATE_MAX = 1.0          # m: nor wider (a detection farther off is recognised afresh)
ID_REACH = 1.0          # m beyond the fitted radius within which a new detection is recognised
NOISE_STREAM = 0x11DA2  # "lidar": the range noise's own stream, apart from every other draw of the run
LEAST_CELL = 1e-3       # m: the ray-casting grid is never finer than this, whatever the bodies


@dataclass(frozen=True)
class Scan:
    """One scan of every robot: ranges (inf: no return), and what each beam truly hit."""

    t: float
    origin: np.ndarray          # (R, 2)
    heading: np.ndarray         # (R,) rad
    ranges: np.ndarray          # (R, B) m, noisy
    hits: np.ndarray            # (R, B) body index, -1 none, -2 - s wall segment s (ground truth)
    map_ranges: np.ndarray      # (R, B) m, the walls alone (what the map predicts; inf behind a body)
    fov: float                  # rad
    max_range: float

    def angles(self) -> np.ndarray:
        """(R, B) world angle of every beam."""
        from ._lidar_kernel import beam_units
        B = self.ranges.shape[1]
        _, _, start, step = beam_units(B, self.fov)
        return self.heading[:, None] + start + step * np.arange(B)[None, :]

    def points(self) -> np.ndarray:
        """(R, B, 2) hit points (NaN where a beam has no return)."""
        a = self.angles()
        r = np.where(np.isfinite(self.ranges), self.ranges, np.nan)
        return self.origin[:, None, :] + r[..., None] * np.stack((np.cos(a), np.sin(a)), axis=-1)


@dataclass(frozen=True)
class Detections:
    robot: np.ndarray           # (M,) which robot's scan
    centre: np.ndarray          # (M, 2)
    radius: np.ndarray          # (M,)
    sigma: np.ndarray           # (M,) std of the centre, per axis
    sigma_radius: np.ndarray    # (M,)
    points: np.ndarray          # (M,) beams in the cluster
    body: np.ndarray            # (M,) the body each was associated with (-1: none)


class Lidar:
    """The caster: every robot's beams against bodies and the map (walls and arena sides)."""

    def __init__(self, sensing, walls: Walls, radius: np.ndarray, n_robots: int, seed: int):
        self.beams = int(sensing.beams)
        self.fov = math.radians(float(sensing.fov))
        self.max_range = float(sensing.range)
        self.noise = float(sensing.noise)
        self.walls = walls
        self.radius = np.ascontiguousarray(radius, np.float64)
        self.n_robots = n_robots
        # its own stream: switching the lidar on changes no other random draw of the run
        self.rng = np.random.default_rng([seed, NOISE_STREAM])
        # grid cell: a quarter of the range (rings of cells outward give a near-first order),
        # never finer than the bodies
        self.cell = max(self.max_range / 4.0, 2.0 * float(self.radius.max(initial=0.1)), LEAST_CELL)

    def scan(self, t: float, pos: np.ndarray, heading: np.ndarray, robots: np.ndarray | None = None) -> Scan:
        """Every robot's scan (or those of `robots`, indices), from the bodies at `pos`."""
        from ._lidar_kernel import Beams, Rays, cast
        c = np.ascontiguousarray
        who = np.arange(self.n_robots, dtype=np.int64) if robots is None else np.asarray(robots, np.int64)
        pos = c(pos, np.float64)
        origin = pos[who].copy()
        head = c(np.asarray(heading, np.float64)[who])
        walls = Capsules(c(self.walls.a, np.float64).reshape(-1, 2), c(self.walls.b, np.float64).reshape(-1, 2),
                         c(self.walls.radius, np.float64))
        ranges, hits, maps = cast(Rays(c(origin[:, 0]), c(origin[:, 1]), head, who),
                                  Beams(self.beams, self.fov, self.max_range),
                                  Circles(c(pos[:, 0]), c(pos[:, 1]), self.radius), walls, self.cell)
        if self.noise > 0:
            hit = np.isfinite(ranges)
            noisy = ranges[hit] + self.rng.normal(0.0, self.noise, int(hit.sum()))
            ranges[hit] = np.maximum(noisy, 0.0)
            ranges[ranges > self.max_range] = np.inf
        return Scan(t, origin, head, ranges, hits, maps, self.fov, self.max_range)


class Perception:
    """Scans -> detections -> per-robot tracks -> one fused Kalman picture (module docstring).

    `update(t, pos, vel, heading)` returns (pos, vel, tracks, visible, events); `pos`, `vel`
    are the odometry entries the picture starts from (the ideal observation's).
    """

    def __init__(self, sensing, walls: Walls, radius: np.ndarray, n_robots: int, seed: int):
        self.lidar = Lidar(sensing, walls, radius, n_robots, seed)
        self.rate = float(sensing.rate)
        self.coast = float(sensing.coast)
        self.accel = float(sensing.accel)
        self.gap = float(sensing.cluster_gap)
        self.wall_tol = max(4.0 * float(sensing.noise), 0.02)
        self.track_events = bool(sensing.track_events)
        self.nr = n_robots
        self.n = len(radius)
        n = self.n
        self.kpos = np.zeros((n, 2))
        self.kvel = np.zeros((n, 2))
        self.P = np.zeros((n, 2, 2))
        self.kvalid = np.zeros(n, bool)
        self.kseen = np.full(n, -np.inf)           # time of each body's last fused measurement
        # the robots' own tracks, sparse: sorted keys robot * n + body, time of last detection
        self.keys = np.empty(0, np.int64)
        self.last = np.empty(0)
        # ground truth, sparse likewise: the first time a beam of the robot hit the body
        self.seen_keys = np.empty(0, np.int64)
        self.seen_first = np.empty(0)
        self._t: float | None = None
        self._scan_index = -1
        self.scan: Scan | None = None
        self.detections: Detections | None = None
        self.scans = 0
        self.record_visibility = False     # first_visible kept only when asked (measure): it costs

    @classmethod
    def for_scenario(cls, scenario, table, settings: dict | None = None) -> Perception:
        """The pipeline for a scenario: its lidar settings (or `settings`), its walls and the
        arena's sides, its bodies."""
        from types import SimpleNamespace
        cfg = SimpleNamespace(**(settings if settings is not None else scenario.sensing.lidar()))
        return cls(cfg, Walls.from_scenario(scenario, bounds=True), table.radius, table.n_robots, scenario.seed)

    def observe(self, obs: Observation, true_pos: np.ndarray, heading: np.ndarray) -> tuple[Observation, list[dict]]:
        """The lidar picture of an ideal observation `obs` (its entries are the odometry a body
        no robot tracks keeps), scanned from the true positions; and the track events."""
        table = obs.table
        top = float(table.top_speed.max(initial=1.0))
        pos, vel, tracks, visible, events = self.update(obs.t, obs.pos, obs.vel, true_pos, heading, top, table.ids)
        return replace(obs, pos=pos, vel=vel, sensing_range=None, position_noise=None, velocity_noise=None,
                       tracks=tracks, visible=visible, _tree=None), events

    def due(self, t: float) -> bool:
        return math.floor(t * self.rate + WHOLE_SLACK) > self._scan_index

    def update(self, t: float, pos: np.ndarray, vel: np.ndarray, true_pos: np.ndarray, heading: np.ndarray,
               top_speed: float, ids) -> tuple[np.ndarray, np.ndarray, Tracks, Visible, list[dict]]:
        dt = 0.0 if self._t is None else t - self._t
        self._predict(dt)
        self._t = t
        before = self.keys
        if self.due(t):
            self._scan_index = math.floor(t * self.rate + WHOLE_SLACK)
            self._scan_step(t, true_pos, heading, top_speed)
        alive = (t - self.last) <= self.coast + TIME_SLACK
        if not alive.all():
            self.keys, self.last = self.keys[alive], self.last[alive]
        self.kvalid &= (t - self.kseen) <= self.coast + TIME_SLACK
        # a body is in the picture while some robot tracks it
        self.kvalid &= np.bincount(self.keys % self.n, minlength=self.n) > 0
        v = self.kvalid
        out_pos = np.where(v[:, None], self.kpos, pos)
        out_vel = np.where(v[:, None], self.kvel, vel)
        cov = np.where(v[:, None, None], self.P, np.inf)
        age = np.where(v, t - self.kseen, np.inf)
        tracks = Tracks(out_pos.copy(), out_vel.copy(), cov, v.copy(), age)
        events: list[dict] = []
        if self.track_events:
            events = self._events(t, before, self.keys, ids)
        return out_pos, out_vel, tracks, Visible.of(self.keys, self.n, self.nr), events

    def _events(self, t: float, before: np.ndarray, after: np.ndarray, ids) -> list[dict]:
        if np.array_equal(before, after):
            return []
        now, n = round(float(t), 9), self.n
        out = []
        for kind, keys in (("track_end", before[~member(before, after)]), ("track_start", after[~member(after, before)])):
            out += [{"t": now, "type": kind, "robot": ids[k // n], "body": ids[k % n]} for k in keys.tolist()]
        return out

    # --- the Kalman picture (per axis [p, v], the tracker of sim/tracking.py) --------------
    def _predict(self, dt: float) -> None:
        if dt <= 0:
            return
        a2 = self.accel ** 2
        P = self.P
        p00 = P[:, 0, 0] + 2 * dt * P[:, 0, 1] + dt * dt * P[:, 1, 1] + a2 * dt ** 4 / 4
        p01 = P[:, 0, 1] + dt * P[:, 1, 1] + a2 * dt ** 3 / 2
        p11 = P[:, 1, 1] + a2 * dt * dt
        self.P[:, 0, 0], self.P[:, 0, 1], self.P[:, 1, 0], self.P[:, 1, 1] = p00, p01, p01, p11
        self.kpos = self.kpos + dt * self.kvel

    def _measure(self, t: float, seen: np.ndarray, z: np.ndarray, var: np.ndarray, top_speed: float) -> None:
        new = seen & ~self.kvalid
        if new.any():
            self.kpos[new] = z[new]
            self.kvel[new] = 0.0
            # a first sight knows position only: the velocity is bounded by the top speed
            self.P[new, 0, 0] = var[new]
            self.P[new, 0, 1] = self.P[new, 1, 0] = 0.0
            self.P[new, 1, 1] = max(top_speed, 1.0) ** 2
        old = seen & self.kvalid
        if old.any():
            P = self.P[old]
            s = P[:, 0, 0] + var[old]
            k0, k1 = P[:, 0, 0] / s, P[:, 1, 0] / s
            zp = z[old] - self.kpos[old]
            self.kpos[old] += k0[:, None] * zp
            self.kvel[old] += k1[:, None] * zp
            q00 = (1 - k0) * P[:, 0, 0]
            q01 = (1 - k0) * P[:, 0, 1]
            q11 = P[:, 1, 1] - k1 * P[:, 0, 1]
            self.P[old, 0, 0], self.P[old, 0, 1], self.P[old, 1, 0], self.P[old, 1, 1] = q00, q01, q01, q11
        self.kvalid |= seen
        self.kseen[seen] = t

    # --- one scan ------------------------------------------------------------------------
    def _scan_step(self, t: float, true_pos: np.ndarray, heading: np.ndarray, top_speed: float) -> None:
        from ._lidar_kernel import Clustering, Gate, associate, detect, hit_keys, settle
        scan = self.lidar.scan(t, true_pos, heading)
        self.scan, self.scans = scan, self.scans + 1
        n = self.n
        # ground truth of visibility (measure asks for it): which bodies each robot's beams touched
        keys = hit_keys(scan.hits, n) if self.record_visibility else np.empty(0, np.int64)
        fresh = keys[~member(keys, self.seen_keys)]
        if len(fresh):
            keys = np.concatenate((self.seen_keys, fresh))
            first = np.concatenate((self.seen_first, np.full(len(fresh), t)))
            order = np.argsort(keys, kind="stable")
            self.seen_keys, self.seen_first = keys[order], first[order]
        c = np.ascontiguousarray
        robot, fit, npts = detect(c(scan.origin[:, 0]), c(scan.origin[:, 1]), scan.heading, scan.ranges,
                                  scan.map_ranges, self.lidar.fov, Clustering(self.wall_tol, self.gap, self.lidar.noise))
        centre, sigma = fit[:, :2], fit[:, 3]
        # association with each robot's tracks, on the picture predicted to now
        pred_sigma = np.sqrt(np.maximum(self.P[:, 0, 0], 0.0))
        body = associate((robot, c(centre), c(sigma)), (self.keys, n, c(self.kpos), c(pred_sigma)),
                         Gate(GATE_SIGMAS, GATE_MIN, GATE_MAX))
        free = np.flatnonzero(body < 0)
        if len(free):
            body[free] = self._recognise(robot[free], centre[free], fit[free, 2], true_pos)
        # a body claimed twice by one robot (a split cluster): the sharper detection keeps it
        body, claimed = settle(robot, body, c(sigma), n)
        self.detections = Detections(robot, centre.copy(), fit[:, 2].copy(), sigma.copy(), fit[:, 4].copy(),
                                     npts, body.copy())
        ok = body >= 0
        b_ok = body[ok]
        self._touch(claimed, t)
        # fuse all robots' detections of a body: inverse-variance mean
        w = 1.0 / np.maximum(sigma[ok], FLOOR) ** 2
        W = np.bincount(b_ok, w, n)
        seen = W > 0
        zx = np.bincount(b_ok, w * centre[ok, 0], n)
        zy = np.bincount(b_ok, w * centre[ok, 1], n)
        z = np.zeros((n, 2))
        z[seen, 0], z[seen, 1] = zx[seen] / W[seen], zy[seen] / W[seen]
        var = np.where(seen, 1.0 / np.maximum(W, DIV_GUARD), np.inf)
        self._measure(t, seen, z, var, top_speed)

    def _recognise(self, robot: np.ndarray, centre: np.ndarray, radius: np.ndarray, true_pos: np.ndarray) -> np.ndarray:
        """The body each unclaimed detection is (nearest centre, not the robot itself), or -1."""
        k = min(3, self.n)
        d, idx = cKDTree(true_pos).query(centre, k=k)
        d, idx = d.reshape(len(centre), k), idx.reshape(len(centre), k)
        ok = (idx != robot[:, None]) & (d <= (radius + ID_REACH)[:, None])
        pick = np.argmax(ok, axis=1)
        found = ok[np.arange(len(centre)), pick]
        return np.where(found, idx[np.arange(len(centre)), pick], -1).astype(np.int64)

    def _touch(self, keys: np.ndarray, t: float) -> None:
        """(robot, body) tracks detected at t: refreshed, or started."""
        known = member(keys, self.keys)
        if known.any():
            self.last[np.searchsorted(self.keys, keys[known])] = t
        new = keys[~known]
        if len(new):
            k = np.concatenate((self.keys, new))
            last = np.concatenate((self.last, np.full(len(new), t)))
            order = np.argsort(k, kind="stable")
            self.keys, self.last = k[order], last[order]

    def tracked_by(self, robot: int) -> np.ndarray:
        """Bodies the robot has a track on now."""
        lo, hi = np.searchsorted(self.keys, [robot * self.n, (robot + 1) * self.n])
        return self.keys[lo:hi] % self.n

    def first_visible(self, robot: int, body: int) -> float:
        """When a beam of the robot first hit the body (inf: never so far); kept only while
        `record_visibility` is set."""
        key = robot * self.n + body
        k = int(np.searchsorted(self.seen_keys, key))
        return float(self.seen_first[k]) if k < len(self.seen_keys) and self.seen_keys[k] == key else math.inf
