"""Score a predictor's warnings against pymunk's real contacts, pair by pair.

Definitions (the issue's, made exact here):
- A warning episode of a pair runs from the first step the pair is warned (`start`) to the
  last consecutive step it still is (`last`).
- A contact (the begin of a contact episode) is *caught* when an episode of the same pair
  started at least `min_lead` before it and the contact falls within that episode's claim,
  i.e. no later than `last + horizon`. Lead time = contact time - start of that episode (the
  latest-starting qualifying episode, so a flicker never inflates the lead). Otherwise the
  contact is *missed*: a warning that starts less than `min_lead` ahead is too late to act on.
- An episode is a *false alarm* when the pair never touches within [start, last + horizon].
  An episode whose window runs past the end of the run without a contact is *censored*:
  neither true nor false, reported apart.
- precision = TP / (TP + FA), recall = TP / (TP + missed), F1 their harmonic mean, with
  TP = caught contacts; None where the denominator is 0.

Also here: the episode tracker the scorers share, aggregation over seeds with 95% intervals,
and the metrics extension that adds the run's own predictor's score to metrics.json.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .metrics import METRIC_EXTENSIONS

EPS = 1e-9          # event times are sums of float steps; min_lead's edge must not flicker


@dataclass(frozen=True)
class Episode:
    """A pair's warning episode, or (with `last` = end time) a contact episode."""

    key: int        # i * n + j, i < j body indices
    start: float
    last: float     # warnings: last step warned; contacts: separation time (inf if never)


@dataclass
class Score:
    contacts: int
    caught: int
    missed: int
    false_alarms: int
    censored: int
    episodes: int
    precision: float | None
    recall: float | None
    f1: float | None
    lead_times: list[float] = field(repr=False)
    lead_median: float | None
    lead_p10: float | None
    lead_min: float | None
    warnings_per_robot_minute: float
    errors_by_pair: dict[int, int] = field(repr=False)

    def as_dict(self) -> dict:
        out = asdict(self)
        out.pop("errors_by_pair")
        out["lead_times"] = [round(x, 6) for x in self.lead_times]
        return out


def ratio(num: int, den: int) -> float | None:
    return num / den if den else None


def f1_of(p: float | None, r: float | None) -> float | None:
    if p is None or r is None:
        return None
    return 2 * p * r / (p + r) if p + r > 0 else 0.0


def lead_stats(leads: list[float]) -> tuple[float | None, float | None, float | None]:
    """Median, 10th percentile and minimum lead time (None without caught contacts)."""
    if not leads:
        return None, None, None
    a = np.asarray(leads, float)
    return float(np.median(a)), float(np.percentile(a, 10)), float(a.min())


def _by_key(episodes: list[Episode]) -> dict[int, list[Episode]]:
    out: dict[int, list[Episode]] = {}
    for e in episodes:
        out.setdefault(e.key, []).append(e)
    return out


def _catch(contact: Episode, warnings: list[Episode], horizon: float, min_lead: float) -> float | None:
    """Lead time of the latest episode that caught this contact, or None (missed)."""
    tc = contact.start
    ok = [w.start for w in warnings if w.start <= tc - min_lead + EPS and tc <= w.last + horizon + EPS]
    return tc - max(ok) if ok else None


def _verdict(w: Episode, contacts: list[Episode], horizon: float, t_end: float) -> str:
    """'true', 'false' (false alarm) or 'censored' for one warning episode."""
    until = w.last + horizon
    if any(c.start <= until + EPS and c.last >= w.start - EPS for c in contacts):
        return "true"
    return "false" if until <= t_end + EPS else "censored"


def score(warnings: list[Episode], contacts: list[Episode], *, horizon: float, min_lead: float,
          t_end: float, n_robots: int) -> Score:
    """Match warning episodes to contact episodes pair by pair (see the module docstring)."""
    w_by, c_by = _by_key(warnings), _by_key(contacts)
    leads, errors, missed = [], {}, 0
    for key, cs in c_by.items():
        for c in cs:
            lead = _catch(c, w_by.get(key, []), horizon, min_lead)
            if lead is None:
                missed += 1
                errors[key] = errors.get(key, 0) + 1
            else:
                leads.append(lead)
    verdicts = {"true": 0, "false": 0, "censored": 0}
    for key, ws in w_by.items():
        for w in ws:
            v = _verdict(w, c_by.get(key, []), horizon, t_end)
            verdicts[v] += 1
            if v == "false":
                errors[key] = errors.get(key, 0) + 1
    tp, fa = len(leads), verdicts["false"]
    p, r = ratio(tp, tp + fa), ratio(tp, tp + missed)
    med, p10, lo = lead_stats(leads)
    minutes = n_robots * t_end / 60.0
    return Score(len(contacts), tp, missed, fa, verdicts["censored"], len(warnings), p, r, f1_of(p, r),
                 sorted(leads), med, p10, lo, len(warnings) / minutes if minutes > 0 else 0.0, errors)


class EpisodeTracker:
    """Turns the warned pair keys of each step into warning episodes, vectorised per step."""

    def __init__(self):
        self.episodes: list[Episode] = []
        self._keys = np.empty(0, np.int64)
        self._start = np.empty(0)
        self._t: float | None = None

    def update(self, t: float, keys: np.ndarray) -> None:
        keys = np.unique(np.asarray(keys, np.int64))
        stay = np.isin(self._keys, keys)
        self._close(~stay)
        pos = np.searchsorted(self._keys, keys)
        known = np.isin(keys, self._keys)
        start = np.full(len(keys), float(t))
        start[known] = self._start[pos[known]]
        self._keys, self._start, self._t = keys, start, float(t)

    def _close(self, mask: np.ndarray) -> None:
        for key, s in zip(self._keys[mask].tolist(), self._start[mask].tolist()):
            self.episodes.append(Episode(key, s, self._t))

    def finish(self) -> list[Episode]:
        """Close the episodes still open at the last update; return all, in time order."""
        self._close(np.ones(len(self._keys), bool))
        self._keys, self._start = np.empty(0, np.int64), np.empty(0)
        return sorted(self.episodes, key=lambda e: (e.start, e.key))


class ContactTracker:
    """Body-body contact episodes from the simulation's events (walls are scored elsewhere)."""

    def __init__(self, ids: tuple[str, ...], n_robots: int):
        self.index = {b: k for k, b in enumerate(ids)}
        self.n, self.nr = len(ids), n_robots
        self._open: dict[int, float] = {}
        self.episodes: list[Episode] = []

    def on_events(self, events: list[dict]) -> None:
        for ev in events:
            if ev["type"] not in ("contact", "contact_end") or ev["b"] == "wall":
                continue
            i, j = sorted((self.index[ev["a"]], self.index[ev["b"]]))
            if i >= self.nr:
                continue                     # obstacle-obstacle: no robot, no predictor looks
            key = i * self.n + j
            if ev["type"] == "contact":
                self._open[key] = float(ev["t"])
            elif key in self._open:
                self.episodes.append(Episode(key, self._open.pop(key), float(ev["t"])))

    def finish(self) -> list[Episode]:
        out = self.episodes + [Episode(k, t, math.inf) for k, t in self._open.items()]
        return sorted(out, key=lambda e: (e.start, e.key))


# --- aggregation over seeds ------------------------------------------------------------------
INTERVAL_FIELDS = ("precision", "recall", "f1", "lead_median", "warnings_per_robot_minute")


RATES = {"precision": (0.0, 1.0), "recall": (0.0, 1.0), "f1": (0.0, 1.0)}


def mean_ci(values: list[float | None], clip: tuple[float, float] | None = None) -> dict:
    """Mean and 95% Student-t interval over seeds (None where fewer than two values).

    `clip` bounds the interval to a quantity's range (a rate cannot exceed 1): with few
    seeds the symmetric t interval can spill past it.
    """
    x = np.array([v for v in values if v is not None], float)
    if len(x) == 0:
        return {"mean": None, "lo": None, "hi": None, "n": 0}
    if len(x) < 2:
        return {"mean": float(x[0]), "lo": None, "hi": None, "n": 1}
    from scipy.stats import t as student_t

    half = float(student_t.ppf(0.975, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x)))
    m = float(x.mean())
    lo, hi = m - half, m + half
    if clip is not None:
        lo, hi = max(lo, clip[0]), min(hi, clip[1])
    return {"mean": m, "lo": lo, "hi": hi, "n": len(x)}


def aggregate(per_seed: list[dict]) -> dict:
    """Pooled counts (and rates from them) plus per-seed means with 95% intervals."""
    counts = {k: sum(s[k] for s in per_seed)
              for k in ("contacts", "caught", "missed", "false_alarms", "censored", "episodes")}
    leads = sorted(x for s in per_seed for x in s["lead_times"])
    p = ratio(counts["caught"], counts["caught"] + counts["false_alarms"])
    r = ratio(counts["caught"], counts["contacts"])
    med, p10, lo = lead_stats(leads)
    out = counts | {"precision": p, "recall": r, "f1": f1_of(p, r), "lead_median": med,
                    "lead_p10": p10, "lead_min": lo, "seeds": len(per_seed)}
    fields = INTERVAL_FIELDS + (("cost_ms_per_step",) if "cost_ms_per_step" in per_seed[0] else ())
    out["intervals"] = {f: mean_ci([s.get(f) for s in per_seed], RATES.get(f)) for f in fields}
    return out


# --- metrics.json extension: the run's own predictor -----------------------------------------
CAVEAT = ("avoidance is on: a warning that led to a maneuver and no contact cannot be told from a "
          "false alarm, so false_alarms is an upper bound and precision is not reported; run "
          "`collision-course measure` (passive) for precision")


class RunPredictionScore:
    """Listener: caught / missed contacts, false alarms and lead time of the run's predictor."""

    def __init__(self):
        self.tracker = EpisodeTracker()
        self.contacts: ContactTracker | None = None

    def on_step(self, sim, record) -> None:
        if self.contacts is None:
            self.contacts = ContactTracker(sim.table.ids, sim.nr)
        self.tracker.update(record.t, record.forecast.keys(sim.table.n))
        self.contacts.on_events(record.events)

    def on_finish(self, sim, complete: bool) -> None:
        pass

    def metrics(self, sim) -> dict:
        if self.contacts is None:
            return {}
        horizon = float(getattr(sim.predictor.options, "horizon", 0.0))
        warnings = self.tracker.episodes + _open_episodes(self.tracker)
        s = score(warnings, self.contacts.finish(), horizon=horizon, min_lead=sim.dt,
                  t_end=sim.t, n_robots=sim.nr)
        out = {"predictor": sim.predictor_spec.kind, "horizon": horizon, "min_lead": sim.dt,
               "contacts": s.contacts, "caught": s.caught, "missed": s.missed,
               "false_alarms": s.false_alarms, "censored": s.censored, "recall": s.recall,
               "lead_time": {"median": s.lead_median, "p10": s.lead_p10, "min": s.lead_min}}
        if sim.avoidance_spec.kind == "none":
            out |= {"precision": s.precision, "f1": s.f1}
        else:
            out["caveat"] = CAVEAT
        return {"prediction": out}


def _open_episodes(tracker: EpisodeTracker) -> list[Episode]:
    """Episodes still running, closed at the last update (without disturbing the tracker)."""
    return [Episode(k, s, tracker._t) for k, s in zip(tracker._keys.tolist(), tracker._start.tolist())]


METRIC_EXTENSIONS.append(RunPredictionScore)
