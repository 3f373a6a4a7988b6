"""Memory-flat run scoring: the streaming scorer gives exactly the batch scorer's answer, keeps
only what can still change, and the soak stays flat with every metric extension on."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course.study.scoring import ContactTracker, Episode, EpisodeTracker, StreamingScore, score
from conftest import ROOT, make, scenario_dict

FIELDS = ("contacts", "caught", "missed", "false_alarms", "censored", "episodes", "precision",
          "recall", "f1", "lead_median", "lead_p10", "lead_min")


def batch_fields(s) -> dict:
    return {"contacts": s.contacts, "caught": s.caught, "missed": s.missed,
            "false_alarms": s.false_alarms, "censored": s.censored, "episodes": s.episodes,
            "precision": s.precision, "recall": s.recall, "f1": s.f1, "lead_median": s.lead_median,
            "lead_p10": s.lead_p10, "lead_min": s.lead_min}


def replay(steps, n, nr, horizon, min_lead, check_every=7, ids=None):
    """Feed the same (t, keys, events) to the streaming scorer and to the batch trackers,
    comparing the two at intermediate points and at the end."""
    ids = ids or tuple(f"b{k}" for k in range(n))
    stream = StreamingScore(ids, nr, horizon, min_lead)
    tracker, contacts = EpisodeTracker(), ContactTracker(ids, nr)
    for k, (t, keys, events) in enumerate(steps):
        stream.update(t, keys, events)
        tracker.update(t, keys)
        contacts.on_events(events)
        if k % check_every == 0 or k == len(steps) - 1:
            t_end = t + min_lead
            warnings = tracker.episodes + [Episode(key, s, tracker._t) for key, s in
                                           zip(tracker._keys.tolist(), tracker._start.tolist())]
            want = batch_fields(score(warnings, contacts.finish(), horizon=horizon, min_lead=min_lead,
                                      t_end=t_end, n_robots=nr))
            got = stream.result(t_end)
            assert {f: got[f] for f in FIELDS} == want, (k, got, want)
    return stream


@st.composite
def streams(draw):
    """Random warning sets and contact episodes on a few pairs, in simulation order."""
    n, nr = 4, 3
    dt = draw(st.sampled_from([0.05, 0.1]))
    sub = draw(st.integers(1, 4))
    steps_n = draw(st.integers(1, 120))
    pairs = [i * n + j for i in range(nr) for j in range(i + 1, n)]
    ids = [f"b{k}" for k in range(n)]
    touching: set[int] = set()
    steps = []
    for k in range(steps_n):
        t = round(k * dt, 9)
        keys = np.array(sorted(draw(st.sets(st.sampled_from(pairs), max_size=3))), np.int64)
        events = []
        for s in range(sub):
            ts = round(t + (s + 1) * dt / sub, 9)
            for key in draw(st.sets(st.sampled_from(pairs), max_size=2)):
                a, b = ids[key // n], ids[key % n]
                kind = "contact_end" if key in touching else "contact"
                (touching.discard if key in touching else touching.add)(key)
                events.append({"t": ts, "type": kind, "a": a, "b": b})
        if draw(st.booleans()):
            events.append({"t": t + dt, "type": "contact", "a": "b0", "b": "wall"})
        steps.append((t, keys, events))
    return steps, n, nr, draw(st.sampled_from([0.05, 0.3, 1.0, 3.0])), dt


@settings(max_examples=150, deadline=None)
@given(case=streams())
def test_streaming_equals_batch_on_random_streams(case):
    steps, n, nr, horizon, dt = case
    replay(steps, n, nr, horizon, dt)


def test_streaming_equals_batch_on_a_simulated_crowd():
    from collision_course.sim.simulation import Simulation

    sc = make(scenario_dict(world={"bounds": [-6, -6, 6, 6], "dt": 0.1, "duration": 30.0, "contact": "ghost"},
                            robots=[{"id": f"r{k}", "position": [4 * np.cos(k * 0.7), 4 * np.sin(k * 0.7)],
                                     "heading": np.degrees(k * 0.7) + 180, "speed": 1.0, "radius": 0.3}
                                    for k in range(9)],
                            predictor={"kind": "los", "horizon": 2.0}))
    steps = []

    class Tap:
        def on_step(self, sim, record):
            steps.append((record.t, record.forecast.keys(sim.table.n), record.events))

        def on_finish(self, sim, complete):
            pass

    sim = Simulation(sc, listeners=[Tap()], keep_events=False).run()
    stream = replay(steps, 9, 9, 2.0, 0.1, check_every=25, ids=sim.table.ids)
    assert stream.contacts > 0 and len(stream.leads) > 0


def test_streaming_keeps_only_the_recent_past():
    """A long stream of warn-then-touch cycles on many pairs: what is kept stays bounded."""
    n = nr = 20
    ids = tuple(f"b{k}" for k in range(n))
    stream = StreamingScore(ids, nr, horizon=1.0, min_lead=0.1)
    sizes = []
    for k in range(20_000):
        t = round(k * 0.1, 9)
        i = k % (n - 1)
        key = i * n + i + 1
        phase = (k // (n - 1)) % 4
        keys = np.array([key] if phase < 2 else [], np.int64)
        events = []
        if phase == 1:
            events.append({"t": t + 0.05, "type": "contact", "a": ids[i], "b": ids[i + 1]})
        elif phase == 2:
            events.append({"t": t + 0.05, "type": "contact_end", "a": ids[i], "b": ids[i + 1]})
        stream.update(t, keys, events)
        if k % 1000 == 999:
            sizes.append(len(stream._wk) + sum(map(len, stream._c_by.values())) + len(stream._pending))
    assert max(sizes) < 200, sizes
    assert stream.result(2000.0)["contacts"] == len(stream.leads) + stream.missed


def test_soak_with_extensions_is_flat():
    res = subprocess.run([sys.executable, str(ROOT / "tools" / "soak.py"), "--robots", "100",
                          "--steps", "3000", "--tolerance-mb", "3"],
                         capture_output=True, text=True, timeout=240)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "growth" in res.stdout and "prediction" in res.stdout


def test_passive_twin_cache_is_bounded():
    from collision_course.study import avoidance_metrics as am

    before = dict(am._TWINS)
    try:
        for k in range(am.TWIN_CACHE + 50):
            am._TWINS[f"key{k}"] = k
        assert len(am._TWINS) == am.TWIN_CACHE and "key0" not in am._TWINS
        assert am._TWINS.setdefault("new", 7) == 7 and len(am._TWINS) == am.TWIN_CACHE
    finally:
        am._TWINS.clear()
        am._TWINS.update(before)
