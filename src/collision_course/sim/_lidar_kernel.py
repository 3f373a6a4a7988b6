"""Compiled ray casting for the 2-D lidar (sim/lidar.py owns the model).

Every robot casts `B` beams from its centre. Instead of marching each ray through a grid, the
kernel turns the problem around, as a z-buffer does: for each body found near the robot in a
uniform grid, and for each wall capsule within range, it works out the few beams whose
direction can meet it (the angular interval the shape subtends, widened by one beam each
side) and runs the exact ray test on those beams only, keeping the nearest hit per beam. A
body at distance d with radius r covers about 2 asin(r / d) / step beams, so a scan costs the
sum of the shapes' angular sizes, not beams x shapes.

The interval only prunes: every beam that decides a hit is tested exactly, so the ranges equal
a brute-force first hit over every shape (tests/test_lidar.py holds the kernel to that oracle).

Hit codes: body index >= 0, -1 no return within range, -2 - s for wall segment s.

reference: tests/reference/lidar.py:ranges (brute-force first hit over every shape).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ._sort_kernel import group
from .kernel_types import Capsules, Circles
from .tolerances import DIV_GUARD  # a global: numba freezes it into the kernel

TWO_PI = 2.0 * math.pi
NO_HIT = -1
# rad: a field of view this close below 2 pi is a full circle (its beams are spaced 2 pi / B
# and the last meets the first), so that fov = radians(360) counts whatever its rounding
FULL_CIRCLE_TOL = 1e-12
# the circle fit (_fit_circle): its least starting radius (m), least residual variance (m^2),
# the floor of a point's distance from the centre it divides by (m), and the step (m,
# summed over centre and radius) below which Gauss-Newton has converged
FIT_LEAST_RADIUS = 1e-3
FIT_LEAST_VARIANCE = 1e-8
FIT_LEAST_DISTANCE = 1e-12
FIT_CONVERGED = 1e-7


class Rays(NamedTuple):
    """The scanning robots (R,): each casts its beams from (x, y) around `heading` (rad) and
    never hits its own body `self_index`."""

    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    self_index: np.ndarray   # int64


class Beams(NamedTuple):
    """`n_beams` beams over `fov` (rad; a full circle from 2 pi), no return beyond `max_range` (m)."""

    n_beams: int
    fov: float
    max_range: float


class Fan(NamedTuple):
    """The beams relative to the heading (beam_units) and whether they close a full circle."""

    cb: np.ndarray
    sb: np.ndarray
    start: float
    step: float
    n_beams: int
    full: bool


class Shape(NamedTuple):
    """One shape a beam may meet: a circle (kind 0: centre cx, cy) or a capsule (kind 1:
    segment a-b), of radius r, whose nearest point is `near` (m) from the robot."""

    kind: int
    cx: float
    cy: float
    r: float
    ax: float
    ay: float
    bx: float
    by: float
    near: float


class Gate(NamedTuple):
    """Association gate: within max(least, sigmas x the pair's std), never beyond most (m)."""

    sigmas: float
    least: float
    most: float


class Clustering(NamedTuple):
    """Scan segmentation: an object return falls short of the map by more than wall_tol (m);
    returns of one cluster are within gap (m); noise is the range std (m) the fits assume."""

    wall_tol: float
    gap: float
    noise: float


@njit(cache=True)
def ray_circle(ray: tuple[float, float, float, float], cx: float, cy: float, r: float) -> float:
    """Distance along ray = (ox, oy, c, s), from (ox, oy) in the unit direction (c, s), to the
    circle; inf on a miss; 0 from inside."""
    ox, oy, c, s = ray
    dx = cx - ox
    dy = cy - oy
    tca = dx * c + dy * s
    d2 = dx * dx + dy * dy - tca * tca
    r2 = r * r
    if d2 > r2:
        return np.inf
    th = math.sqrt(r2 - d2)
    if tca - th >= 0.0:
        return tca - th
    if tca + th >= 0.0:
        return 0.0
    return np.inf


@njit(cache=True)
def ray_segment(ray: tuple[float, float, float, float], ax: float, ay: float, bx: float, by: float) -> float:
    """Distance along the ray (ray_circle's) to the segment a-b; inf on a miss (or when parallel)."""
    ox, oy, c, s = ray
    ex = bx - ax
    ey = by - ay
    den = c * ey - s * ex
    if den == 0.0:
        return np.inf
    wx = ax - ox
    wy = ay - oy
    t = (wx * ey - wy * ex) / den
    u = (wx * s - wy * c) / den
    if t >= 0.0 and 0.0 <= u <= 1.0:
        return t
    return np.inf


@njit(cache=True)
def ray_capsule(ray: tuple[float, float, float, float], ax: float, ay: float, bx: float, by: float,
                r: float) -> float:
    """Distance along the ray (ray_circle's) to the capsule (segment a-b swept by radius r); 0
    from inside."""
    ox, oy = ray[0], ray[1]
    if r <= 0.0:
        return ray_segment(ray, ax, ay, bx, by)
    if point_segment_distance(ox, oy, ax, ay, bx, by) <= r:
        return 0.0
    best = min(ray_circle(ray, ax, ay, r), ray_circle(ray, bx, by, r))
    ex = bx - ax
    ey = by - ay
    L = math.sqrt(ex * ex + ey * ey)
    if L > 0.0:
        nx = -ey / L * r
        ny = ex / L * r
        best = min(best, ray_segment(ray, ax + nx, ay + ny, bx + nx, by + ny))
        best = min(best, ray_segment(ray, ax - nx, ay - ny, bx - nx, by - ny))
    return best


@njit(cache=True)
def point_segment_distance(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """Distance from (px, py) to the segment a-b (a point where a == b)."""
    ex = bx - ax
    ey = by - ay
    L2 = ex * ex + ey * ey
    u = 0.0
    if L2 > 0.0:
        u = min(1.0, max(0.0, ((px - ax) * ex + (py - ay) * ey) / L2))
    dx = px - (ax + u * ex)
    dy = py - (ay + u * ey)
    return math.sqrt(dx * dx + dy * dy)


@njit(cache=True)
def _wrap_pi(a: float) -> float:
    """a wrapped into [-pi, pi)."""
    return a - TWO_PI * math.floor((a + math.pi) / TWO_PI)


@njit(cache=True)
def build_grid(x: np.ndarray, y: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray, float, float, int, int, float]:
    """Bodies bucketed in a uniform grid: (start, items, x0, y0, nx, ny, cell), CSR by cell.

    The cell is the one asked for, coarsened so neither side has more than 2,048 cells (a
    few far-flung bodies must not make the grid huge)."""
    n = len(x)
    x0 = x.min()
    y0 = y.min()
    cell = max(cell, (x.max() - x0) / 2048.0, (y.max() - y0) / 2048.0)
    nx = int((x.max() - x0) / cell) + 1
    ny = int((y.max() - y0) / cell) + 1
    cid = np.empty(n, np.int64)
    for k in range(n):
        cid[k] = int((x[k] - x0) / cell) * ny + int((y[k] - y0) / cell)
    count, items = group(cid, nx * ny)
    return count, items, x0, y0, nx, ny, cell


@njit(inline="always")
def _cover(scan: tuple[np.ndarray, np.ndarray, np.ndarray], row: int, code: int,
           pose: tuple[float, float, float, float], fan: Fan, centre: float, half: float, shape: Shape) -> None:
    """Test the beams within `half` of direction `centre` (plus one each side) against a shape,
    keeping the nearest hit per beam in scan = (ranges, hits, maps) of `row` (hit code `code`).
    pose = (ox, oy, ch, sh): the ray origin and the heading's rotation (cos, sin). Inlined
    into cast (numba IR), so its grouped arguments cost no reference counts per shape."""
    ranges, hits, maps = scan
    ox, oy, ch, sh = pose
    cb, sb, start, step, B, full = fan
    kind, cx, cy, r, ax, ay, bx, by, near = shape
    if full:
        rel = centre - start
        k_lo = int(math.floor((rel - half) / step)) - 1
        k_hi = int(math.ceil((rel + half) / step)) + 1
        if k_hi - k_lo + 1 > B:
            k_lo = 0
            k_hi = B - 1
        shifts = 1
    else:
        shifts = 3
    for sh_i in range(shifts):
        if not full:
            rel = _wrap_pi(centre) - start + (sh_i - 1) * TWO_PI
            k_lo = max(0, int(math.floor((rel - half) / step)) - 1)
            k_hi = min(B - 1, int(math.ceil((rel + half) / step)) + 1)
        for kk in range(k_lo, k_hi + 1):
            k = kk % B
            if ranges[row, k] <= near:
                continue            # already a return nearer than any point of this shape
            # beam direction: heading rotation (ch, sh) applied to the beam's unit (cb, sb)
            c = ch * cb[k] - sh * sb[k]
            s = sh * cb[k] + ch * sb[k]
            if kind == 0:
                t = ray_circle((ox, oy, c, s), cx, cy, r)
            else:
                t = ray_capsule((ox, oy, c, s), ax, ay, bx, by, r)
            if t < ranges[row, k]:
                ranges[row, k] = t
                hits[row, k] = code
            if kind == 1 and t < maps[row, k]:
                maps[row, k] = t


@njit(cache=True)
def cast(rays: Rays, beams: Beams, bodies: Circles, walls: Capsules,
         cell: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ranges (R, B), hit codes (R, B) and the map's ranges (R, B) of the robots' beams.

    Beam k points at heading + k 2pi/B for a full circle (fov >= 2pi), else at
    heading - fov/2 + k fov/(B-1) (B = 1: the heading). `self_index[r]` is the robot's own
    body, which its beams never hit. Beyond `max_range` a beam has no return (inf, -1).
    The map's range of a beam is its first hit on the walls alone where no body stands in
    front of that hit, and inf where one does (bodies are cast first, and a wall behind a
    nearer return is never tested): all that telling wall returns from objects needs.
    """
    ox, oy, heading, self_index = rays
    B, fov, max_range = beams
    cx, cy, cr = bodies
    seg_a, seg_b, seg_r = walls
    R = len(ox)
    cb, sb, start, step = beam_units(B, fov)
    fan = Fan(cb, sb, start, step, B, full_circle(fov))
    ranges = np.full((R, B), np.inf)
    maps = np.full((R, B), np.inf)
    hits = np.full((R, B), NO_HIT, np.int64)
    scan = (ranges, hits, maps)
    n = len(cx)
    rmax = 0.0
    for k in range(n):
        rmax = max(rmax, cr[k])
    reach = max_range + rmax
    if n > 0:
        start_c, items, x0, y0, nx, ny, cell = build_grid(cx, cy, cell)
    else:
        start_c = np.zeros(1, np.int64)
        items = np.zeros(0, np.int64)
        x0 = y0 = 0.0
        nx = ny = 0
    S = len(seg_r)
    for row in range(R):
        px = ox[row]
        py = oy[row]
        ch = math.cos(heading[row])
        sh = math.sin(heading[row])
        me = self_index[row]
        if n > 0:
            # cells in rings outward from the robot's: near bodies first, so the far ones
            # behind them mostly fail the occlusion test before any exact ray test
            gcx = int(math.floor((px - x0) / cell))
            gcy = int(math.floor((py - y0) / cell))
            K = int(math.ceil(reach / cell)) + 1
            for ring in range(K + 1):
                if ring >= 2:
                    # every body of this ring and beyond is at least (ring - 1) cells away:
                    # once every beam has a nearer return, they are all hidden
                    far = 0.0
                    for k in range(B):
                        far = max(far, ranges[row, k])
                    if far <= (ring - 1) * cell - rmax:
                        break
                m_cells = 1 if ring == 0 else 8 * ring
                for e in range(m_cells):
                    if ring == 0:
                        gx = gcx
                        gy = gcy
                    elif e < 2 * ring + 1:
                        gx = gcx - ring + e
                        gy = gcy - ring
                    elif e < 4 * ring + 2:
                        gx = gcx - ring + (e - 2 * ring - 1)
                        gy = gcy + ring
                    elif e < 6 * ring + 1:
                        gx = gcx - ring
                        gy = gcy - ring + 1 + (e - 4 * ring - 2)
                    else:
                        gx = gcx + ring
                        gy = gcy - ring + 1 + (e - 6 * ring - 1)
                    if gx < 0 or gy < 0 or gx >= nx or gy >= ny:
                        continue
                    c = gx * ny + gy
                    for q in range(start_c[c], start_c[c + 1]):
                        j = items[q]
                        if j == me:
                            continue
                        dx = cx[j] - px
                        dy = cy[j] - py
                        d = math.sqrt(dx * dx + dy * dy)
                        if d - cr[j] > max_range:
                            continue
                        if d <= cr[j]:
                            half = math.pi
                        else:
                            half = math.asin(cr[j] / d)
                        _cover(scan, row, j, (px, py, ch, sh), fan, math.atan2(dy, dx) - heading[row], half,
                               Shape(0, cx[j], cy[j], cr[j], 0.0, 0.0, 0.0, 0.0, d - cr[j]))
        for sg in range(S):
            ax = seg_a[sg, 0]
            ay = seg_a[sg, 1]
            bx = seg_b[sg, 0]
            by = seg_b[sg, 1]
            r = seg_r[sg]
            dmin = point_segment_distance(px, py, ax, ay, bx, by)
            if dmin - r > max_range:
                continue
            if dmin <= r:
                centre = 0.0
                half = math.pi
            else:
                fa = math.atan2(ay - py, ax - px)
                diff = _wrap_pi(math.atan2(by - py, bx - px) - fa)
                centre = fa + 0.5 * diff
                half = 0.5 * abs(diff) + math.asin(min(1.0, r / dmin))
                if half >= math.pi:
                    half = math.pi
            _cover(scan, row, -2 - sg, (px, py, ch, sh), fan, centre - heading[row], half,
                   Shape(1, 0.0, 0.0, r, ax, ay, bx, by, dmin - r))
        for k in range(B):
            if ranges[row, k] > max_range:
                ranges[row, k] = np.inf
                hits[row, k] = NO_HIT
            if maps[row, k] > max_range:
                maps[row, k] = np.inf
    return ranges, hits, maps


@njit(cache=True)
def full_circle(fov: float) -> bool:
    """Whether a field of view (rad) closes the circle: 2 pi up to FULL_CIRCLE_TOL."""
    return fov >= TWO_PI - FULL_CIRCLE_TOL


@njit(cache=True)
def beam_units(B: int, fov: float) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(cos, sin, start, step) of the beams relative to the heading (see cast)."""
    full = full_circle(fov)
    if full:
        step = TWO_PI / B
        start = 0.0
    elif B > 1:
        step = fov / (B - 1)
        start = -0.5 * fov
    else:
        step = 1.0
        start = 0.0
    cb = np.empty(B)
    sb = np.empty(B)
    for k in range(B):
        a = start + k * step
        cb[k] = math.cos(a)
        sb[k] = math.sin(a)
    return cb, sb, start, step


@njit(cache=True)
def _fit_circle(cluster: tuple[np.ndarray, np.ndarray, int], origin: tuple[float, float], step: float, noise: float,
                out: np.ndarray, q: int) -> None:
    """Fit a circle to the points of one cluster = (px, py, m), px[:m] and py[:m], seen from
    origin = (ox, oy); write (cx, cy, rho, sigma_centre, sigma_rho) to out[q].

    Start from the geometry of the cluster's angular width w and nearest range r_min (a circle
    of radius rho at distance D subtends 2 asin(rho / D), and r_min = D - rho), then refine by
    Gauss-Newton on the geometric residuals |p - c| - rho with a weak prior on that starting
    radius, which keeps a short arc (few beams) well posed. The covariance is the residual
    variance (at least the range noise) times the inverse normal matrix, plus the beam's
    angular quantisation at that distance.
    """
    px, py, m = cluster
    ox, oy = origin
    rmin = np.inf
    for k in range(m):
        rmin = min(rmin, math.sqrt((px[k] - ox) ** 2 + (py[k] - oy) ** 2))
    a0 = math.atan2(py[0] - oy, px[0] - ox)
    a1 = math.atan2(py[m - 1] - oy, px[m - 1] - ox)
    width = abs(_wrap_pi(a1 - a0)) + step          # each beam stands for one step of angle
    sh = min(math.sin(0.5 * width), 0.9)
    D = rmin / (1.0 - sh)
    rho0 = max(D * sh, FIT_LEAST_RADIUS)
    mid = a0 + 0.5 * _wrap_pi(a1 - a0)
    cx = ox + D * math.cos(mid)
    cy = oy + D * math.sin(mid)
    rho = rho0
    sig2 = max(noise * noise, FIT_LEAST_VARIANCE)
    wprior = sig2 / (rho0 * rho0)                  # prior std on rho: rho0 itself
    ok = m >= 3
    ok = m >= 3
    a00 = a01 = a02 = a11 = a12 = a22 = 0.0
    if ok:
        # few points: little to refine beyond the start; many: up to 8 steps
        for _ in range(3 if m <= 4 else 8):
            a00 = a01 = a02 = a11 = a12 = a22 = 0.0
            g0 = g1 = g2 = 0.0
            for k in range(m):
                dx = px[k] - cx
                dy = py[k] - cy
                d = max(math.sqrt(dx * dx + dy * dy), FIT_LEAST_DISTANCE)
                e = d - rho
                j0 = -dx / d
                j1 = -dy / d
                a00 += j0 * j0
                a01 += j0 * j1
                a02 -= j0
                a11 += j1 * j1
                a12 -= j1
                a22 += 1.0
                g0 += j0 * e
                g1 += j1 * e
                g2 -= e
            a22 += wprior
            g2 += wprior * (rho - rho0)
            # Cramer's rule on the symmetric 3 x 3 normal equations A delta = -g
            m00 = a11 * a22 - a12 * a12
            m01 = a01 * a22 - a12 * a02
            m02 = a01 * a12 - a11 * a02
            det = a00 * m00 - a01 * m01 + a02 * m02
            if not (abs(det) > DIV_GUARD):
                ok = False
                break
            b0, b1, b2 = -g0, -g1, -g2
            d0 = (b0 * m00 - a01 * (b1 * a22 - a12 * b2) + a02 * (b1 * a12 - a11 * b2)) / det
            d1 = (a00 * (b1 * a22 - a12 * b2) - b0 * m01 + a02 * (a01 * b2 - b1 * a02)) / det
            d2 = (a00 * (a11 * b2 - b1 * a12) - a01 * (a01 * b2 - b1 * a02) + b0 * m02) / det
            cx += d0
            cy += d1
            rho += d2
            if abs(d0) + abs(d1) + abs(d2) < FIT_CONVERGED:
                break
        dc = math.sqrt((cx - ox) ** 2 + (cy - oy) ** 2)
        if not (0.0 < rho < 4.0 * rho0 + 0.5) or dc < rmin or not math.isfinite(cx + cy + rho):
            ok = False
    if ok:
        sse = 0.0
        for k in range(m):
            e = math.sqrt((px[k] - cx) ** 2 + (py[k] - cy) ** 2) - rho
            sse += e * e
        s2 = max(sig2, sse / max(m - 3, 1))
        det = a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02) + a02 * (a01 * a12 - a11 * a02)
        # diagonal of A^-1 from the adjugate (A is symmetric)
        c00 = (a11 * a22 - a12 * a12) / det * s2
        c11 = (a00 * a22 - a02 * a02) / det * s2
        c22 = (a00 * a11 - a01 * a01) / det * s2
        quant = (dc * step) ** 2 / 12.0
        out[q, 0] = cx
        out[q, 1] = cy
        out[q, 2] = rho
        out[q, 3] = math.sqrt(max(0.5 * (c00 + c11), 0.0) + quant)
        out[q, 4] = math.sqrt(max(c22, 0.0) + quant)
    else:
        # too few points (or a degenerate arc): the width estimate, as uncertain as it is wide
        cx = ox + D * math.cos(mid)
        cy = oy + D * math.sin(mid)
        out[q, 0] = cx
        out[q, 1] = cy
        out[q, 2] = rho0
        out[q, 3] = rho0 + D * step
        out[q, 4] = rho0 + D * step


@njit(cache=True)
def detect(ox: np.ndarray, oy: np.ndarray, heading: np.ndarray, ranges: np.ndarray, map_ranges: np.ndarray,
           fov: float, clustering: Clustering) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Clusters of each scan fitted with circles.

    A beam is an object return when it came back short of the map's own range for it (the
    walls the robot knows, cast from its pose) by more than `wall_tol`; consecutive object
    returns closer than `gap` to each other form a cluster (a full circle joins across beam
    0). Returns (robot (M,), fit (M, 5): cx, cy, rho, sigma_centre, sigma_rho, points (M,)).
    """
    wall_tol, gap, noise = clustering
    R, B = ranges.shape
    cb, sb, start, step = beam_units(B, fov)
    full = full_circle(fov)
    cap = R * (B // 2 + 1)
    robot = np.empty(cap, np.int64)
    fit = np.empty((cap, 5))
    npts = np.empty(cap, np.int64)
    px = np.empty(B)
    py = np.empty(B)
    obj = np.empty(B, np.bool_)
    q = 0
    for row in range(R):
        ch = math.cos(heading[row])
        sh = math.sin(heading[row])
        any_obj = False
        for k in range(B):
            r = ranges[row, k]
            obj[k] = math.isfinite(r) and r < map_ranges[row, k] - wall_tol
            any_obj = any_obj or obj[k]
        if not any_obj:
            continue
        # start just after a break so a full circle's wrap-around cluster is not split
        first = 0
        if full:
            first = -1
            for k in range(B):
                if not obj[k]:
                    first = k + 1
                    break
            if first < 0:
                first = 0
        m = 0
        lastx = 0.0
        lasty = 0.0
        for kk in range(B + 1):
            k = (first + kk) % B
            brk = kk == B
            if not brk and obj[k]:
                r = ranges[row, k]
                c = ch * cb[k] - sh * sb[k]
                s = sh * cb[k] + ch * sb[k]
                x = ox[row] + r * c
                y = oy[row] + r * s
                if m > 0 and (x - lastx) ** 2 + (y - lasty) ** 2 > gap * gap:
                    _fit_circle((px, py, m), (ox[row], oy[row]), step, noise, fit, q)
                    robot[q] = row
                    npts[q] = m
                    q += 1
                    m = 0
                px[m] = x
                py[m] = y
                m += 1
                lastx = x
                lasty = y
            elif m > 0:
                _fit_circle((px, py, m), (ox[row], oy[row]), step, noise, fit, q)
                robot[q] = row
                npts[q] = m
                q += 1
                m = 0
    return robot[:q], fit[:q], npts[:q]


@njit(cache=True)
def associate(detections: tuple[np.ndarray, np.ndarray, np.ndarray],
              tracks: tuple[np.ndarray, int, np.ndarray, np.ndarray], gate: Gate) -> np.ndarray:
    """Gated nearest-neighbour association of each robot's detections with its own tracks.

    detections = (robot, xy, sigma), sorted by robot; tracks = (keys, n, pred_xy, pred_sigma):
    `keys` (sorted r * n + b) are the (robot, body) tracks, each body predicted at pred_xy
    with std pred_sigma. A (detection, track) pair is a candidate within
    max(gate.least, gate.sigmas * sqrt(var sum)), at most gate.most; per robot
    the closest candidates are taken first, each detection and each track once. A robot has
    a few dozen tracks and detections, so its candidates come from one tight double loop over
    its own tracks, gathered first. Returns the body of each detection (-1: unmatched).
    """
    det_robot, det_xy, det_sigma = detections
    keys, n, pred_xy, pred_sigma = tracks
    gate_sigmas, gate_min, gate_max = gate
    M = len(det_robot)
    out = np.full(M, -1, np.int64)
    if M == 0 or len(keys) == 0:
        return out
    cap = 64
    cand_d = np.empty(cap)
    cand_a = np.empty(cap, np.int64)
    cand_t = np.empty(cap, np.int64)
    tx = np.empty(cap)
    ty = np.empty(cap)
    ts = np.empty(cap)
    g2max = gate_max * gate_max
    q = 0
    while q < M:
        r = det_robot[q]
        e = q
        while e < M and det_robot[e] == r:
            e += 1
        lo = np.searchsorted(keys, r * n)
        hi = np.searchsorted(keys, (r + 1) * n)
        nt = hi - lo
        if nt > 0:
            if nt > len(tx):
                tx = np.empty(2 * nt)
                ty = np.empty(2 * nt)
                ts = np.empty(2 * nt)
            for u in range(nt):
                b = keys[lo + u] - r * n
                tx[u] = pred_xy[b, 0]
                ty[u] = pred_xy[b, 1]
                ts[u] = pred_sigma[b] ** 2
            c = 0
            for a in range(q, e):
                ax = det_xy[a, 0]
                ay = det_xy[a, 1]
                s2 = det_sigma[a] ** 2
                for u in range(nt):
                    dx = ax - tx[u]
                    dy = ay - ty[u]
                    d2 = dx * dx + dy * dy
                    if d2 > g2max:
                        continue
                    g = max(gate_min, gate_sigmas * math.sqrt(s2 + ts[u]))
                    if d2 > g * g:
                        continue
                    if c == len(cand_d):
                        cand_d = np.concatenate((cand_d, np.empty(c)))
                        cand_a = np.concatenate((cand_a, np.empty(c, np.int64)))
                        cand_t = np.concatenate((cand_t, np.empty(c, np.int64)))
                    cand_d[c] = d2
                    cand_a[c] = a
                    cand_t[c] = u
                    c += 1
            if c > 0:
                order = np.argsort(cand_d[:c], kind="mergesort")
                taken = np.zeros(nt, np.bool_)
                for o in order:
                    a = cand_a[o]
                    u = cand_t[o]
                    if out[a] >= 0 or taken[u]:
                        continue
                    taken[u] = True
                    out[a] = keys[lo + u] - r * n
        q = e
    return out


@njit(cache=True)
def hit_keys(hits: np.ndarray, n: int) -> np.ndarray:
    """Sorted distinct keys robot * n + body of the bodies each robot's beams hit."""
    R, B = hits.shape
    out = np.empty(R * B, np.int64)
    q = 0
    for row in range(R):
        s = q
        for k in range(B):
            if hits[row, k] >= 0:
                out[q] = row * n + hits[row, k]
                q += 1
        if q - s > 1:
            part = np.sort(out[s:q])
            w = s
            for u in range(len(part)):
                if u == 0 or part[u] != part[u - 1]:
                    out[w] = part[u]
                    w += 1
            q = w
    return out[:q].copy()


@njit(cache=True)
def settle(robot: np.ndarray, body: np.ndarray, sigma: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """One detection per (robot, body): where a robot's scan claims a body twice (a cluster
    split by an occluder), the sharper detection keeps it and the others are dropped (-1).
    Returns the settled bodies and the sorted distinct keys robot * n + body that remain.
    Detections are sorted by robot."""
    M = len(robot)
    out = body.copy()
    keys = np.empty(M, np.int64)
    q = 0
    a = 0
    while a < M:
        r = robot[a]
        e = a
        while e < M and robot[e] == r:
            e += 1
        for u in range(a, e):
            if out[u] < 0:
                continue
            for w in range(u + 1, e):
                if out[w] == out[u]:
                    if sigma[w] < sigma[u]:
                        out[u] = -1
                        break
                    out[w] = -1
        s = q
        for u in range(a, e):
            if out[u] >= 0:
                keys[q] = r * n + out[u]
                q += 1
        if q - s > 1:
            keys[s:q] = np.sort(keys[s:q])
        a = e
    return out, keys[:q].copy()
