"""What occlusion costs: when each robot could first see the body it later touched.

For every true contact (a, b) the report gives, per predictor, horizon and sensing model:

- `visible`: the first time either robot of the pair could see the other (lidar: a beam of
  its scan hit the body, the ground truth of the caster; ideal: the body was within the
  sensing range, from the start without one); `visible_a` / `visible_b` per robot;
- `first_warning`: the start of the earliest warning episode of the pair that caught the
  contact (scoring.py's rule), None when it was missed;
- `lead` = contact time - first_warning (the warning's lead before the contact) and
  `visible_lead` = first_warning - visible (how long after it could first be seen the
  warning came: 0 is the most any predictor can do once the body is in view); `seen_for` =
  contact time - visible bounds the lead any predictor could have had.

`recall_at_lead[L]` is the share of contacts warned at least L s ahead: recall with the lead
a robot needs to act, the number that falls when bodies come out from behind corners.
"""
from __future__ import annotations

import math

import numpy as np

from ..sim.keysets import member
from .scoring import Episode, _qualifying

RECALL_LEADS = (0.5, 1.0, 2.0)


class RangeVisibility:
    """Ideal sensing: a robot sees a body from the first step it is within the sensing range
    (without a range, from the first step)."""

    def __init__(self, n: int, n_robots: int, sensing_range: float | None):
        self.n, self.nr, self.range = n, n_robots, sensing_range
        self.keys = np.empty(0, np.int64)
        self.first = np.empty(0)
        self.t0: float | None = None

    def update(self, obs) -> None:
        if self.t0 is None:
            self.t0 = obs.t
        if self.range is None:
            return
        i, j = obs.pairs_within(self.range)
        keys = np.concatenate((i * self.n + j, np.where(j < self.nr, j * self.n + i, -1)))
        keys = np.unique(keys[keys >= 0])
        fresh = keys[~member(keys, self.keys)]
        if len(fresh):
            k = np.concatenate((self.keys, fresh))
            f = np.concatenate((self.first, np.full(len(fresh), obs.t)))
            order = np.argsort(k, kind="stable")
            self.keys, self.first = k[order], f[order]

    def first_visible(self, robot: int, body: int) -> float:
        if self.range is None:
            return self.t0 if self.t0 is not None else math.inf
        key = robot * self.n + body
        k = int(np.searchsorted(self.keys, key))
        return float(self.first[k]) if k < len(self.keys) and self.keys[k] == key else math.inf


def contact_rows(contacts: list[Episode], warnings: list[Episode], see, n: int, n_robots: int,
                 horizon: float, min_lead: float, ids) -> list[dict]:
    """One row per contact (module docstring); `see(robot, body)` is the first-visible time."""
    by_key: dict[int, list[Episode]] = {}
    for w in warnings:
        by_key.setdefault(w.key, []).append(w)
    rows = []
    for c in contacts:
        a, b = divmod(c.key, n)
        va = see(a, b) if a < n_robots else math.inf
        vb = see(b, a) if b < n_robots else math.inf
        vis = min(va, vb)
        ok = _qualifying(c, by_key.get(c.key, []), horizon, min_lead)
        first = min(ok) if ok else None
        rows.append({"a": ids[a], "b": ids[b], "t": round(c.start, 9), "visible_a": _r(va), "visible_b": _r(vb),
                     "visible": _r(vis), "first_warning": _r(first),
                     "lead": _r(None if first is None else c.start - first),
                     "visible_lead": _r(None if first is None or not math.isfinite(vis) else first - vis),
                     "seen_for": _r(c.start - vis if math.isfinite(vis) else None)})
    return rows


def _r(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), 6)


def summary(rows: list[dict], leads=RECALL_LEADS) -> dict:
    """visible_lead and seen_for medians, and recall at each lead, over the rows given."""
    n = len(rows)
    vl = [r["visible_lead"] for r in rows if r["visible_lead"] is not None]
    seen = [r["seen_for"] for r in rows if r["seen_for"] is not None]
    return {"visible_lead_median": float(np.median(vl)) if vl else None,
            "seen_for_median": float(np.median(seen)) if seen else None,
            "never_visible": sum(r["visible"] is None for r in rows),
            "recall_at_lead": {f"{L:g}": (sum(r["lead"] is not None and r["lead"] >= L - 1e-9 for r in rows) / n
                                          if n else None) for L in leads}}
