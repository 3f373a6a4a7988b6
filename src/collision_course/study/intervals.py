"""The one confidence interval of the studies: a mean over seeds with its 95% Student-t interval.

measure (per predictor, over seeds) and compare (per policy, over seeds) both report it, so
both call this: the same numbers mean the same thing in every report.
"""
from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from scipy.stats import t as student_t

LEVEL = 0.95


def mean_interval(values: Iterable[float | bool | None],
                  clip: tuple[float, float] | None = None) -> dict:
    """{"mean", "lo", "hi", "n"} of the finite values (None, NaN and inf are left out;
    booleans count as 0/1). With fewer than two values lo and hi are None: one seed has no
    spread to speak of.

    `clip` bounds the interval to a quantity's range (a rate cannot exceed 1): with few
    seeds the symmetric t interval can spill past it.
    """
    x = np.array([float(v) for v in values if v is not None and math.isfinite(float(v))], float)
    if len(x) == 0:
        return {"mean": None, "lo": None, "hi": None, "n": 0}
    mean = float(x.mean())
    if len(x) < 2:
        return {"mean": mean, "lo": None, "hi": None, "n": 1}
    half = float(student_t.ppf(0.5 + LEVEL / 2, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x)))
    lo, hi = mean - half, mean + half
    if clip is not None:
        lo, hi = max(lo, clip[0]), min(hi, clip[1])
    return {"mean": mean, "lo": lo, "hi": hi, "n": int(len(x))}
