"""Reference of sim/_lidar_kernel.py's ray casting: every ray against every circle and every
capsule, brute force in numpy (tests/test_lidar.py holds the kernel to it)."""
from __future__ import annotations

import math

import numpy as np

from collision_course.sim._lidar_kernel import beam_units


def _discs(o, d, px, py, r):
    """First hit of every ray d (B, 2) from o on any of the discs (inf: none, 0: from inside)."""
    dx, dy = px - o[0], py - o[1]
    tca = d[:, :1] * dx[None] + d[:, 1:] * dy[None]
    d2 = (dx * dx + dy * dy)[None] - tca ** 2
    with np.errstate(invalid="ignore"):
        th = np.sqrt(r[None] ** 2 - d2)
    t = np.where(tca - th >= 0, tca - th, np.where(tca + th >= 0, 0.0, np.inf))
    return np.where(d2 <= r[None] ** 2, t, np.inf).min(axis=1, initial=np.inf)


def _segs(o, d, p, q):
    """First hit of every ray on any of the segments p-q (parallel rays miss)."""
    e = q - p
    den = d[:, :1] * e[None, :, 1] - d[:, 1:] * e[None, :, 0]
    w = p - o
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[None, :, 0] * e[None, :, 1] - w[None, :, 1] * e[None, :, 0]) / den
        u = (w[None, :, 0] * d[:, 1:] - w[None, :, 1] * d[:, :1]) / den
    ok = (den != 0) & (t >= 0) & (u >= 0) & (u <= 1)
    return np.where(ok, t, np.inf).min(axis=1, initial=np.inf)


def ranges(origin, heading, me, B, fov, max_range, cx, cy, cr, a, b, ra):
    """Brute force: every ray against every circle and every capsule, written in numpy
    independently of the kernel (capsule = two end discs + the two offset sides)."""
    cb, sb, _, _ = beam_units(B, fov)
    out = np.full((len(origin), B), np.inf)
    for row, (o, h) in enumerate(zip(origin, heading)):
        c = math.cos(h) * cb - math.sin(h) * sb
        s = math.sin(h) * cb + math.cos(h) * sb
        d = np.stack((c, s), axis=1)                      # (B, 2)
        keep = np.arange(len(cx)) != me[row]
        best = _discs(o, d, cx[keep], cy[keep], cr[keep])
        for k in range(len(a)):
            p, q, r = a[k], b[k], ra[k]
            e = q - p
            L2 = float(e @ e)
            u = min(1.0, max(0.0, float((o - p) @ e) / L2)) if L2 > 0 else 0.0
            if np.hypot(*(o - (p + u * e))) <= r and r > 0:
                best = np.zeros(B)
                continue
            hit = _segs(o, d, p[None], q[None])
            if r > 0:
                n = np.array([-e[1], e[0]]) / math.sqrt(L2) * r
                hit = np.minimum.reduce([hit, _segs(o, d, (p + n)[None], (q + n)[None]), _segs(o, d, (p - n)[None], (q - n)[None]),
                                         _discs(o, d, np.array([p[0], q[0]]), np.array([p[1], q[1]]), np.array([r, r]))])
            best = np.minimum(best, hit)
        out[row] = np.where(best <= max_range, best, np.inf)
    return out
