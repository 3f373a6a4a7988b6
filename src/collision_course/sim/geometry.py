"""Pair geometry shared by predictors, walls and policies: closed forms over arrays of pairs."""
from __future__ import annotations

import numpy as np


def contact_time(dp: np.ndarray, dv: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Smallest t >= 0 with |dp + dv t| = R, 0 if already overlapping, inf if never.

    The closed form for constant-velocity circles; `cpa` warns on it and the tests hold the
    physics to it.
    """
    dpx, dpy, dvx, dvy = dp[..., 0], dp[..., 1], dv[..., 0], dv[..., 1]
    a = dvx * dvx + dvy * dvy            # columns, not .sum(axis=-1): no reduction over a length-2 axis
    b = 2.0 * (dpx * dvx + dpy * dvy)
    c = dpx * dpx + dpy * dpy - R * R
    disc = b * b - 4.0 * a * c
    closing = (b < 0) & (disc >= 0) & (a > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        root = (-b - np.sqrt(np.where(closing, disc, 0.0))) / np.where(closing, 2.0 * a, 1.0)
    t = np.where(closing, np.maximum(root, 0.0), np.inf)
    return np.where(c <= 0, 0.0, t)


def pair_difference(a: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """a[j] - a[i] for (N, 2) arrays, gathered column by column: fancy-indexing whole rows
    of an (N, 2) array costs more (docs/performance.md), and this runs over every candidate pair."""
    x, y = a[:, 0], a[:, 1]
    return np.column_stack((x[j] - x[i], y[j] - y[i]))
