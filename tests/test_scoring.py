"""Scoring on hand-built episode lists whose answers are known by construction."""
import math

import numpy as np
import pytest

from collision_course.study.scoring import ContactTracker, Episode, EpisodeTracker, aggregate, score

H, LEAD, END = 2.0, 0.1, 20.0
A, B = 1, 2          # two pair keys


def run(warnings, contacts, horizon=H, min_lead=LEAD, t_end=END, n_robots=3):
    return score(warnings, contacts, horizon=horizon, min_lead=min_lead, t_end=t_end, n_robots=n_robots)


def test_caught_with_lead_time():
    s = run([Episode(A, 1.0, 2.9)], [Episode(A, 3.0, 3.5)])
    assert (s.caught, s.missed, s.false_alarms) == (1, 0, 0)
    assert s.lead_times == [pytest.approx(2.0)]
    assert s.precision == 1.0 and s.recall == 1.0 and s.f1 == 1.0


def test_missed_when_no_warning_for_that_pair():
    s = run([Episode(B, 1.0, 2.9)], [Episode(A, 3.0, 3.5)])
    assert (s.caught, s.missed) == (0, 1)
    assert s.false_alarms == 1          # B warned and never touched
    assert s.recall == 0.0 and s.precision == 0.0 and s.f1 == 0.0
    assert s.errors_by_pair == {A: 1, B: 1}


def test_false_alarm_and_censored():
    s = run([Episode(A, 1.0, 1.5), Episode(A, 19.0, 19.5)], [])
    assert s.false_alarms == 1          # window 1.0..3.5 lies in the run, nothing touched
    assert s.censored == 1              # window 19.0..21.5 runs past t_end = 20
    assert s.precision == 0.0 and s.recall is None and s.f1 is None


def test_contact_after_the_claim_is_missed_and_the_warning_false():
    # the episode ended at 1.0 and claimed contact by 1.0 + H = 3.0; contact at 3.5 is too late
    s = run([Episode(A, 0.5, 1.0)], [Episode(A, 3.5, 4.0)])
    assert (s.caught, s.missed, s.false_alarms) == (0, 1, 1)


def test_min_lead_edge():
    at_edge = run([Episode(A, 2.9, 3.0)], [Episode(A, 3.0, 3.2)])
    assert at_edge.caught == 1 and at_edge.lead_times == [pytest.approx(0.1)]
    late = run([Episode(A, 2.9 + 1e-6, 3.0)], [Episode(A, 3.0, 3.2)])
    assert late.caught == 0 and late.missed == 1
    assert late.false_alarms == 0       # a late warning is not a false alarm: the pair did touch


def test_latest_qualifying_episode_gives_the_lead():
    ws = [Episode(A, 1.0, 1.5), Episode(A, 2.0, 2.9), Episode(A, 2.95, 3.0)]
    s = run(ws, [Episode(A, 3.0, 3.2)])
    assert s.caught == 1 and s.lead_times == [pytest.approx(1.0)]   # 2.0; 2.95 is < min_lead ahead
    assert s.false_alarms == 0


def test_warning_during_an_ongoing_contact_is_not_false():
    s = run([Episode(A, 3.5, 3.6)], [Episode(A, 3.0, 4.0)])
    assert s.false_alarms == 0 and s.missed == 1


def test_lead_statistics_and_rate():
    ws = [Episode(A, t0, t0 + 0.5) for t0 in (0.0, 5.0, 10.0)]
    cs = [Episode(A, t0 + lead, t0 + lead + 0.1) for t0, lead in ((0.0, 1.0), (5.0, 2.0), (10.0, 0.5))]
    s = run(ws, cs)
    assert s.caught == 3
    assert s.lead_median == pytest.approx(1.0) and s.lead_min == pytest.approx(0.5)
    assert s.lead_p10 == pytest.approx(np.percentile([0.5, 1.0, 2.0], 10))
    assert s.warnings_per_robot_minute == pytest.approx(3 / (3 * END / 60))


def test_episode_tracker_builds_episodes():
    tr = EpisodeTracker()
    for t, keys in [(0.0, [5]), (0.1, [5, 7]), (0.2, [7]), (0.3, []), (0.4, [5])]:
        tr.update(t, np.array(keys))
    eps = tr.finish()
    assert eps == [Episode(5, 0.0, 0.1), Episode(7, 0.1, 0.2), Episode(5, 0.4, 0.4)]


def test_contact_tracker_pairs_and_skips_walls():
    ct = ContactTracker(("r1", "r2", "o1", "o2"), n_robots=2)
    ct.on_events([{"t": 1.0, "type": "contact", "a": "r2", "b": "r1"},
                  {"t": 1.1, "type": "contact", "a": "r1", "b": "wall"},
                  {"t": 1.2, "type": "contact", "a": "o1", "b": "o2"},
                  {"t": 1.5, "type": "contact_end", "a": "r1", "b": "r2"},
                  {"t": 2.0, "type": "contact", "a": "r1", "b": "o1"}])
    assert ct.finish() == [Episode(0 * 4 + 1, 1.0, 1.5), Episode(0 * 4 + 2, 2.0, math.inf)]


def test_aggregate_pools_counts():
    a = run([Episode(A, 1.0, 2.9)], [Episode(A, 3.0, 3.5)]).as_dict()
    b = run([Episode(B, 1.0, 1.5)], [Episode(A, 3.0, 3.5)]).as_dict()
    agg = aggregate([a, b])
    assert (agg["caught"], agg["missed"], agg["false_alarms"]) == (1, 1, 1)
    assert agg["precision"] == 0.5 and agg["recall"] == 0.5
    assert agg["intervals"]["recall"]["mean"] == pytest.approx(0.5)
