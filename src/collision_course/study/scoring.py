"""Score a predictor's warnings against pymunk's real contacts, pair by pair.

Definitions (the issue's, made exact here):
- A warning episode of a pair runs from the first step the pair is warned (`start`) to the
  last consecutive step it still is (`last`).
- A contact (the begin of a contact episode) is *caught* when an episode of the same pair
  started at least `min_lead` before it and the contact falls within that episode's claim,
  i.e. no later than `last + horizon`. Lead time = contact time - start of that episode (the
  latest-starting qualifying episode, so a flicker never inflates the lead; the tables use
  this one). Beside it, `lead_first` is measured from the first warning of the episodes that
  caught the contact (the earliest-starting qualifying one): equal without flicker, larger
  when a warning broke off and restarted before the contact. Otherwise the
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
from array import array
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..sim.keysets import member, sorted_unique
from .intervals import mean_interval

if TYPE_CHECKING:
    from ..sim.simulation import Simulation, StepRecord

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
    lead_first_times: list[float] = field(default_factory=list, repr=False)
    lead_first_median: float | None = None

    def as_dict(self) -> dict:
        out = asdict(self)
        out.pop("errors_by_pair")
        out["lead_times"] = [round(x, 6) for x in self.lead_times]
        out["lead_first_times"] = [round(x, 6) for x in self.lead_first_times]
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


def _qualifying(contact: Episode, warnings: list[Episode], horizon: float, min_lead: float) -> list[float]:
    """Starts of the warning episodes that catch this contact."""
    tc = contact.start
    return [w.start for w in warnings if w.start <= tc - min_lead + EPS and tc <= w.last + horizon + EPS]


def _catch(contact: Episode, warnings: list[Episode], horizon: float, min_lead: float) -> float | None:
    """Lead time of the latest episode that caught this contact, or None (missed)."""
    ok = _qualifying(contact, warnings, horizon, min_lead)
    return contact.start - max(ok) if ok else None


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
    leads: list[float] = []
    firsts: list[float] = []
    errors: dict[int, int] = {}
    missed = 0
    for key, cs in c_by.items():
        for c in cs:
            ok = _qualifying(c, w_by.get(key, []), horizon, min_lead)
            if not ok:
                missed += 1
                errors[key] = errors.get(key, 0) + 1
            else:
                leads.append(c.start - max(ok))       # as _catch
                firsts.append(c.start - min(ok))      # the first warning that caught it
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
                 sorted(leads), med, p10, lo, len(warnings) / minutes if minutes > 0 else 0.0, errors,
                 sorted(firsts), lead_stats(firsts)[0])


class EpisodeTracker:
    """Turns the warned pair keys of each step into warning episodes, vectorised per step."""

    def __init__(self, keep: bool = True):
        self.keep = keep            # False: closed episodes are only returned by update()
        self.episodes: list[Episode] = []
        self._keys = np.empty(0, np.int64)
        self._start = np.empty(0)
        self._t = -math.inf          # time of the last update; no episode is open before one

    def update(self, t: float, keys: np.ndarray) -> list[Episode]:
        """Record the pairs warned at `t`; returns the episodes this closed (last = previous t)."""
        closed_keys, starts, last = self._step(t, keys)
        closed = [Episode(key, s, last) for key, s in zip(closed_keys.tolist(), starts.tolist())]
        if self.keep:
            self.episodes.extend(closed)
        return closed

    def advance(self, t: float, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """`update` as arrays: the closed episodes' keys and starts, and their common `last`.
        No Episode objects are made unless kept: the streaming scorer judges them in bulk."""
        closed_keys, starts, last = self._step(t, keys)
        if self.keep and len(closed_keys):
            self.episodes.extend(Episode(key, s, last) for key, s in
                                 zip(closed_keys.tolist(), starts.tolist()))
        return closed_keys, starts, last

    def _step(self, t: float, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        keys = sorted_unique(keys)                   # both sides sorted: binary search, no sort
        gone = ~member(self._keys, keys)
        closed_keys, starts, last = self._keys[gone], self._start[gone], self._t
        pos = np.searchsorted(self._keys, keys)
        known = member(keys, self._keys)
        start = np.full(len(keys), float(t))
        start[known] = self._start[pos[known]]
        self._keys, self._start, self._t = keys, start, float(t)
        return closed_keys, starts, last

    def _close(self, mask: np.ndarray) -> list[Episode]:
        closed = [Episode(key, s, self._t) for key, s in
                  zip(self._keys[mask].tolist(), self._start[mask].tolist())]
        if self.keep:
            self.episodes.extend(closed)
        return closed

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


def aggregate(per_seed: list[dict]) -> dict:
    """Pooled counts (and rates from them) plus per-seed means with 95% intervals."""
    counts = {k: sum(s[k] for s in per_seed)
              for k in ("contacts", "caught", "missed", "false_alarms", "censored", "episodes")}
    leads = sorted(x for s in per_seed for x in s["lead_times"])
    p = ratio(counts["caught"], counts["caught"] + counts["false_alarms"])
    r = ratio(counts["caught"], counts["contacts"])
    med, p10, lo = lead_stats(leads)
    firsts = [x for s in per_seed for x in s.get("lead_first_times", [])]
    out = counts | {"precision": p, "recall": r, "f1": f1_of(p, r), "lead_median": med,
                    "lead_p10": p10, "lead_min": lo, "lead_first_median": lead_stats(firsts)[0],
                    "seeds": len(per_seed)}
    fields = INTERVAL_FIELDS + (("cost_ms_per_step",) if "cost_ms_per_step" in per_seed[0] else ())
    out["intervals"] = {f: mean_interval([s.get(f) for s in per_seed], RATES.get(f)) for f in fields}
    return out


# --- metrics.json extension: the run's own predictor -----------------------------------------
CAVEAT = ("avoidance is on: a warning that led to a maneuver and no contact cannot be told from a "
          "false alarm, so false_alarms is an upper bound and precision is not reported; run "
          "`collision-course measure` (passive) for precision")


class StreamingScore:
    """`score()` on the fly, in memory that does not grow with the run's length.

    Gives exactly what `score()` gives on the same episodes (tests/test_hardening_memory.py
    checks it against the batch scorer), but settles each item as soon as nothing later can
    change it and then keeps only counters:
    - a contact is judged (caught or missed, and its lead) at the step after it began: by then
      every warning episode that could claim it has started, and one still open has a `last`
      at or after the contact, so it qualifies;
    - a closed warning episode is judged (true or false alarm) once last + horizon is behind
      the current step: no later contact can fall in its claim;
    - a contact episode is forgotten once it ended before every warning episode still to be
      judged began (and every future one begins later).
    What stays is O(pairs warned or touching within the last horizon), plus one float64 per
    caught contact (8 bytes) for the exact lead-time median and 10th percentile.
    `result()` may be called at any time (metrics.json is written at the start and on an
    interrupt); it judges what is still open as `score()` would at that time, without
    disturbing the stream.
    """

    PRUNE_EVERY = 256           # steps between sweeps of the forgotten contact episodes

    def __init__(self, ids: tuple[str, ...], n_robots: int, horizon: float, min_lead: float):
        self.index = {b: k for k, b in enumerate(ids)}
        self.n, self.nr = len(ids), n_robots
        self.horizon, self.min_lead = horizon, min_lead
        self.tracker = EpisodeTracker(keep=False)
        # unjudged closed warning episodes as columns, in closing order (so `last` is sorted):
        # judged a step's worth at a time, most of them (no contact of their pair) in bulk
        self._wk = np.empty(0, np.int64)
        self._ws = np.empty(0)
        self._wl = np.empty(0)
        self._c_by: dict[int, list[list[float]]] = {}   # contact episodes [start, last] kept
        self._c_open: dict[int, list[float]] = {}
        self._pending: list[tuple[int, float]] = []     # contacts of the latest step, unjudged
        self.contacts = self.missed = self.false_alarms = self.episodes = 0
        self.leads = array("d")
        self._steps = 0

    def update(self, t: float, keys: np.ndarray, events: list[dict]) -> None:
        closed_keys, starts, last = self.tracker.advance(t, keys)
        if len(closed_keys):
            self._wk = np.concatenate((self._wk, closed_keys))
            self._ws = np.concatenate((self._ws, starts))
            self._wl = np.concatenate((self._wl, np.full(len(closed_keys), last)))
        for key, tc in self._pending:                   # every claimant has started by now
            self._judge_contact(key, tc)
        self._pending = []
        self._contacts(events)
        until = t - self.horizon - EPS                  # judged: last + horizon + EPS < t
        due = int(np.searchsorted(self._wl, until, side="left"))
        if due:
            self._judge_warnings(due)
        self._steps += 1
        if self._steps % self.PRUNE_EVERY == 0:
            self._prune(t)

    def _judge_warnings(self, due: int) -> None:
        """Settle the first `due` closed warning episodes in bulk, as `_verdict` would one by
        one: true when a contact episode of the pair overlaps [start, last + horizon], else a
        false alarm (nothing later can claim it). Pairs that never touched are false alarms
        outright; the others are matched against their pairs' contact episodes as columns."""
        keys, starts, lasts = self._wk[:due], self._ws[:due], self._wl[:due]
        self._wk, self._ws, self._wl = self._wk[due:], self._ws[due:], self._wl[due:]
        self.episodes += due
        touched = np.sort(np.fromiter(self._c_by, np.int64, len(self._c_by)))
        near = member(keys, touched)                     # np.isin builds a table of the key range
        self.false_alarms += due - int(near.sum())
        if near.any():
            self.false_alarms += int((~self._overlapped(keys[near], starts[near], lasts[near])).sum())

    def _overlapped(self, keys: np.ndarray, starts: np.ndarray, lasts: np.ndarray) -> np.ndarray:
        """(len(keys),) bool: some contact episode of the pair starts by last + horizon (+EPS)
        and lasts until start (-EPS) or later; every key has contact episodes kept."""
        ck: list[int] = []
        cs: list[float] = []
        cl: list[float] = []
        for key in np.unique(keys).tolist():             # sorted, so ck is too
            for start, last in self._c_by.get(key, ()):
                ck.append(key)
                cs.append(start)
                cl.append(last)
        c_key = np.array(ck, np.int64)
        lo = np.searchsorted(c_key, keys, side="left")
        count = np.searchsorted(c_key, keys, side="right") - lo
        episode = np.repeat(np.arange(len(keys)), count)
        row = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count - lo, count)
        c_start, c_last = np.array(cs, float)[row], np.array(cl, float)[row]
        hit = (c_start <= (lasts[episode] + self.horizon) + EPS) & (c_last >= starts[episode] - EPS)
        out = np.zeros(len(keys), bool)
        out[episode[hit]] = True
        return out

    def _contacts(self, events: list[dict]) -> None:
        for ev in events:
            kind = ev["type"]
            if kind not in ("contact", "contact_end") or ev["b"] == "wall":
                continue
            i, j = sorted((self.index[ev["a"]], self.index[ev["b"]]))
            if i >= self.nr:
                continue
            key = i * self.n + j
            t = float(ev["t"])
            if kind == "contact":
                self.contacts += 1
                item = [t, math.inf]
                self._c_by.setdefault(key, []).append(item)
                self._c_open[key] = item
                self._pending.append((key, t))
            elif key in self._c_open:
                self._c_open.pop(key)[1] = t

    def _open_warning(self, key: int) -> list[Episode]:
        tr = self.tracker
        at = int(np.searchsorted(tr._keys, key))
        if at < len(tr._keys) and tr._keys[at] == key:
            return [Episode(key, float(tr._start[at]), tr._t)]
        return []

    def _warnings_of(self, key: int) -> list[Episode]:
        mine = self._wk == key
        return [Episode(key, s, last) for s, last in
                zip(self._ws[mine].tolist(), self._wl[mine].tolist())] + self._open_warning(key)

    def _contact_eps(self, key: int) -> list[Episode]:
        return [Episode(key, s, last) for s, last in self._c_by.get(key, ())]

    def _judge_contact(self, key: int, tc: float) -> None:
        lead = _catch(Episode(key, tc, math.inf), self._warnings_of(key), self.horizon, self.min_lead)
        if lead is None:
            self.missed += 1
        else:
            self.leads.append(lead)

    def _prune(self, t: float) -> None:
        """Forget contact episodes that ended before every warning episode still to be judged."""
        for key in list(self._c_by):
            starts = [w.start for w in self._warnings_of(key)]
            floor = min(starts + [t]) - EPS
            kept = [c for c in self._c_by[key] if c[1] >= floor]
            if kept:
                self._c_by[key] = kept
            else:
                del self._c_by[key]

    def result(self, t_end: float) -> dict:
        """The score so far: what is still open is judged as `score()` would at `t_end`."""
        missed, false_alarms, censored, episodes = self.missed, self.false_alarms, 0, self.episodes
        leads = list(self.leads)
        for key, tc in self._pending:
            lead = _catch(Episode(key, tc, math.inf), self._warnings_of(key), self.horizon, self.min_lead)
            if lead is None:
                missed += 1
            else:
                leads.append(lead)
        tr = self.tracker
        still = [Episode(k, s, last) for k, s, last in
                 zip(self._wk.tolist(), self._ws.tolist(), self._wl.tolist())]
        still += [Episode(k, s, tr._t) for k, s in
                                      zip(tr._keys.tolist(), tr._start.tolist())]
        for w in still:
            v = _verdict(w, self._contact_eps(w.key), self.horizon, t_end)
            false_alarms += v == "false"
            censored += v == "censored"
            episodes += 1
        caught = len(leads)
        p, r = ratio(caught, caught + false_alarms), ratio(caught, caught + missed)
        med, p10, lo = lead_stats(leads)
        return {"contacts": self.contacts, "caught": caught, "missed": missed,
                "false_alarms": false_alarms, "censored": censored, "episodes": episodes,
                "precision": p, "recall": r, "f1": f1_of(p, r),
                "lead_median": med, "lead_p10": p10, "lead_min": lo}


class RunPredictionScore:
    """Listener: caught / missed contacts, false alarms and lead time of the run's predictor,
    scored as the run goes (StreamingScore), so a long run's memory stays flat."""

    def __init__(self, **_run_options):
        self.stream: StreamingScore | None = None
        self.horizon = 0.0

    def on_step(self, sim: Simulation, record: StepRecord) -> None:
        if self.stream is None:
            self.horizon = float(getattr(sim.predictor.options, "horizon", 0.0))
            self.stream = StreamingScore(sim.table.ids, sim.nr, self.horizon, sim.dt)
        self.stream.update(record.t, record.forecast.keys(sim.table.n), record.events)

    def on_finish(self, sim: Simulation, complete: bool) -> None:
        pass

    def metrics(self, sim: Simulation) -> dict:
        if self.stream is None:
            return {}
        s = self.stream.result(sim.t)
        out = {"predictor": sim.predictor_spec.kind, "horizon": self.horizon, "min_lead": sim.dt,
               "contacts": s["contacts"], "caught": s["caught"], "missed": s["missed"],
               "false_alarms": s["false_alarms"], "censored": s["censored"], "recall": s["recall"],
               "lead_time": {"median": s["lead_median"], "p10": s["lead_p10"], "min": s["lead_min"]}}
        if sim.avoidance_spec.kind == "none":
            out |= {"precision": s["precision"], "f1": s["f1"]}
        else:
            out["caveat"] = CAVEAT
        return {"prediction": out}

