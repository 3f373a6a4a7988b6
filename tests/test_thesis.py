"""The thesis as published (variant: thesis) next to the fixed method, judged by pymunk."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from collision_course.errors import ScenarioError, UserError
from collision_course.policies.priority import PriorityOptions
from collision_course.policies.priority_thesis import ThesisPriority
from collision_course.scenario import load_scenario
from collision_course.scenario.loader import parse_yaml_text, scenario_from_data
from collision_course.scenario.schema import PluginSpec
from collision_course.sim.pairs import PairFilter
from collision_course.sim.simulation import Simulation
from collision_course.sim.state import BodyTable
from collision_course.sim.types import SLOW, TURN, Command, Context, Forecast

ROOT = Path(__file__).resolve().parents[1]
TEN = ROOT / "scenarios" / "thesis_ten_robots_as_published.yaml"
FIXED_PAIRS = {("r1", "r2"), ("r3", "r4"), ("r5", "r6"), ("r7", "r8"), ("r9", "r10")}


class Headings:
    """Records each step's commanded headings (deg) and the warned pairs."""

    def __init__(self):
        self.heading, self.t, self.warned = [], [], []

    def on_step(self, sim, record):
        self.t.append(record.t)
        self.heading.append(np.degrees(record.command.heading))
        ids = sim.table.ids
        self.warned.append({(ids[a], ids[b]) for a, b in zip(record.forecast.i, record.forecast.j)})

    def on_finish(self, sim, complete):
        pass


def _run(sc, predictor=None, avoidance=None):
    rec = Headings()
    sim = Simulation(sc, predictor=predictor and PluginSpec(**predictor),
                     avoidance=avoidance and PluginSpec(**avoidance), listeners=[rec]).run()
    return sim, rec


@pytest.fixture(scope="module")
def ten():
    return load_scenario(TEN)


@pytest.fixture(scope="module")
def published(ten):
    return _run(ten)


def test_robot7_turns_by_30_radians(published):
    """Top.M: new_theta7 = new_theta7 - 30 with theta7 = -pi/2: -90 deg - 1718.87 deg = -8.87 deg."""
    _, rec = published
    k7 = 6
    h = np.array([row[k7] for row in rec.heading])
    first = int(np.flatnonzero(np.abs(h + 90.0) > 1e-9)[0])
    assert (h[first] + 180.0) % 360.0 - 180.0 == pytest.approx(-8.8734, abs=1e-3)
    assert (-90.0 - math.degrees(30.0)) % 360.0 - 360.0 == pytest.approx(-8.8734, abs=1e-3)
    # restored unconditionally at the next iteration (theta7_changed), whatever the warning says
    assert h[first + 1] == pytest.approx(-90.0)


def test_no_warning_outside_the_five_fixed_pairs(published):
    sim, rec = published
    warned = set().union(*rec.warned)
    assert warned and warned <= FIXED_PAIRS
    assert {(e["a"], e["b"]) for e in sim.events if e["type"] == "warning"} <= FIXED_PAIRS


def test_thesis_check_without_fixed_pairs_warns_on_parallel_robots(ten):
    """No distance test: robots on parallel courses at equal speed keep a constant bearing."""
    sim, rec = _run(ten, {"kind": "los", "variant": "thesis"}, {"kind": "none"})
    warned = set().union(*rec.warned)
    assert ("r1", "r3") in warned and ("r2", "r4") in warned      # both move down / both left
    assert len(warned) == 45


def _closest(sc):
    """Closest centre distance per pair over a passive run of the scenario (no avoidance)."""
    sim = Simulation(sc, predictor=PluginSpec(kind="none"), avoidance=PluginSpec(kind="none"))
    ids, best = sim.table.ids, {}
    while not sim.finished:
        pos = sim.step().pos
        for a in range(len(ids)):
            for b in range(a + 1, len(ids)):
                d = float(np.hypot(*(pos[b] - pos[a])))
                best[(ids[a], ids[b])] = min(best.get((ids[a], ids[b]), np.inf), d)
    return best


def test_fixed_variants_warn_on_every_approaching_pair(ten):
    closest = _closest(ten)
    approaching = {p for p, d in closest.items() if d < 2 * 0.4}      # near misses and contacts
    assert approaching == FIXED_PAIRS
    for avoidance in ({"kind": "none"}, {"kind": "priority"}):
        _, rec = _run(ten, {"kind": "los", "horizon": 3.0}, avoidance)
        assert approaching <= set().union(*rec.warned)


def _table(n, priority=None):
    from collision_course.scenario.schema import Scenario

    robots = [{"id": f"r{k + 1}", "position": [3.0 * k, 0.0], "heading": -90.0, "speed": 1.0,
               "radius": 0.2, "priority": float(priority[k] if priority else 1)} for k in range(n)]
    sc = Scenario.model_validate({"name": "t", "world": {"bounds": [-5, -5, 3 * n, 5], "dt": 0.5,
                                                         "duration": 1}, "robots": robots})
    return BodyTable.from_scenario(sc), sc


def _step(policy, table, pref, pairs):
    i = np.array([p[0] for p in pairs], np.int64)
    j = np.array([p[1] for p in pairs], np.int64)
    fc = Forecast("los", i, j, np.full(len(i), np.inf))
    ctx = Context(table, np.zeros(table.n_robots, bool), 0.5)
    return policy.adjust(None, pref, fc, ctx)


@pytest.mark.parametrize("fix", [[], ["robot5"]])
def test_robot5_restored_from_robot1s_heading(fix):
    """Top.M's `new_theta5 = theta1;`: shows only when robot 1's heading differs from robot 5's."""
    table, sc = _table(6, priority=[10, 1, 3, 1, 5, 5])      # pair (5, 6) equal: robot 5 turns
    policy = ThesisPriority(PriorityOptions(variant="thesis", fix=fix), table, sc)
    pref = Command(np.radians([0.0, 180, -90, 180, -90, 180]), np.ones(6))   # robot 1 heads 0 deg
    cmd, flags = _step(policy, table, pref, [(4, 5)])
    assert flags[4] == TURN and math.degrees(cmd.heading[4]) == pytest.approx(-90 - math.degrees(30))
    cmd, flags = _step(policy, table, pref, [])                # restored, unconditionally
    assert flags[4] == 0
    want = 0.0 if not fix else -90.0
    assert math.degrees(cmd.heading[4]) == pytest.approx(want)
    cmd, _ = _step(policy, table, pref, [])                    # and it keeps robot 1's heading
    assert math.degrees(cmd.heading[4]) == pytest.approx(want)


def test_thesis_priority_halves_the_lower_and_turns_the_first():
    table, sc = _table(5, priority=[10, 1, 1, 1, 5])
    policy = ThesisPriority(PriorityOptions(variant="thesis"), table, sc)
    pref = Command(np.radians([-90.0, 180, -90, 180, 0]), np.array([1.0, 1.2, 1.0, 1.2, 1.0]))
    cmd, flags = _step(policy, table, pref, [(0, 1), (2, 3)])
    assert cmd.speed.tolist() == pytest.approx([1.0, 0.6, 1.0, 1.2, 1.0])
    assert flags.tolist() == [0, SLOW, TURN, 0, 0]
    assert cmd.heading[3] == pytest.approx(math.pi)            # only the pair's first robot turns
    cmd, _ = _step(policy, table, pref, [(0, 1), (1, 4)])      # r2 yields in two pairs: halves twice
    assert cmd.speed[1] == pytest.approx(0.3)


def test_pairs_filter_keeps_listed_pairs_only():
    table, _ = _table(4)
    f = PairFilter([["r2", "r1"], ["r3", "r4"]], table.ids, table.n_robots)
    fc = Forecast("x", np.array([0, 0, 2]), np.array([1, 2, 3]), np.array([1.0, 2.0, 3.0]))
    out = f(fc)
    assert out.i.tolist() == [0, 2] and out.j.tolist() == [1, 3] and out.ttc.tolist() == [1.0, 3.0]
    assert PairFilter(None, table.ids, table.n_robots)(fc) is fc
    with pytest.raises(UserError, match=r"predictor.pairs\[0\]\[1\]: no body 'r9'"):
        PairFilter([["r1", "r9"]], table.ids, table.n_robots)


@pytest.mark.parametrize("kind", ["cpa", "cone", "los"])
def test_pairs_option_on_every_predictor(ten, kind):
    _, everyone = _run(ten, {"kind": kind}, {"kind": "none"})
    assert set().union(*everyone.warned) >= {("r1", "r2")}
    _, rec = _run(ten, {"kind": kind, "pairs": [["r2", "r1"], ["r5", "r9"]]}, {"kind": "none"})
    assert set().union(*rec.warned) == {("r1", "r2")}
    assert [w & {("r1", "r2")} for w in everyone.warned] == rec.warned


def test_pairs_bad_id_names_file_line_and_path():
    text = TEN.read_text().replace("[r9, r10]]", "[r9, r12]]")
    data, node, src = parse_yaml_text(text, "ten.yaml")
    with pytest.raises(ScenarioError) as err:
        scenario_from_data(data, src, node)
    line = next(k + 1 for k, row in enumerate(text.splitlines()) if "r12" in row)
    assert str(err.value).startswith(f"ten.yaml:{line}: predictor.pairs[4][1]: no body 'r12'")


def test_fix_needs_the_thesis_variant():
    with pytest.raises(ValueError, match="variant: thesis"):
        PriorityOptions(fix=["degrees"])


def test_open_world_has_no_bounds_walls(published):
    """Top.M has no walls: robot 4 leaves the MATLAB's axis (x < -50) without touching anything."""
    sim, _ = _run(published[0].scenario, None, {"kind": "none"})
    assert not any(e["type"] == "contact" and e["b"] == "wall" for e in sim.events)
    assert sim.state()["pos"][3, 0] < -50


def _matlab(n_iter=19):
    """Top.M, Lambda.M and Collision.M transcribed literally (kinematic, no physics)."""
    v = np.array([1, 1.2] * 5)
    prio = [10, 1, 11, 1, 1, 11, 1, 1, 10, 1]
    theta = np.array([-math.pi / 2, -math.pi] * 5)
    X = np.array([0, 3, -45, -40, -35, -30, -25, -20, -15, -10], float)
    Y = np.array([3, 0, 45, 40, 35, 30, 25, 20, 15, 10], float)
    nv, nt = v.copy(), theta.copy()
    vch, tch = np.zeros(10, bool), np.zeros(10, bool)
    prev = [None] * 5
    warned = []
    for _ in range(n_iter):
        X, Y = X + 0.5 * nv * np.cos(nt), Y + 0.5 * nv * np.sin(nt)
        now = set()
        for p in range(5):
            a, b = 2 * p, 2 * p + 1
            sig = math.atan2(Y[b] - Y[a], X[b] - X[a])
            e = math.asin(0.2 / math.hypot(X[b] - X[a], Y[b] - Y[a]))
            cur = (sig - e, sig + e)
            if prev[p] is None:
                prev[p] = (cur[0] + 1, cur[1] + 1)
            if vch[a]:
                nv[a], vch[a] = v[a], False
            elif vch[b]:
                nv[b], vch[b] = v[b], False
            elif tch[a]:
                nt[a], tch[a] = theta[0 if a == 4 else a], False
            elif tch[b]:
                nt[b], tch[b] = theta[b], False
            lo, hi = prev[p]
            if (lo <= cur[0] <= hi) or (lo <= cur[1] <= hi) or (cur[0] <= lo <= cur[1]) or (cur[0] <= hi <= cur[1]):
                now.add((f"r{a + 1}", f"r{b + 1}"))
                if prio[a] > prio[b]:
                    nv[b], vch[b] = nv[b] / 2, True
                elif prio[b] > prio[a]:
                    nv[a], vch[a] = nv[a] / 2, True
                else:
                    nt[a], tch[a] = nt[a] - 30, True
            prev[p] = cur
        warned.append(now)
    return warned


def test_same_warnings_as_a_literal_transcription_of_top_m(published):
    """Iteration by iteration, the variants warn on the pairs the MATLAB itself would."""
    _, rec = published
    sim_warned = rec.warned[1:]            # step 0 looks at the start, which Top.M never samples
    assert sim_warned == _matlab(len(sim_warned))


def test_reproduction_tool_quick_writes_every_figure(tmp_path):
    import importlib.util
    import json

    spec = importlib.util.spec_from_file_location("reproduce_thesis", ROOT / "tools" / "reproduce_thesis.py")
    tool = importlib.util.module_from_spec(spec)
    import sys
    sys.modules.setdefault("reproduce_thesis", tool)        # dataclasses look their module up
    spec.loader.exec_module(tool)
    md = tmp_path / "page.md"
    md.write_text("x\n<!-- reproduce_thesis: claims -->\nSTALE\n<!-- /reproduce_thesis -->\ny\n")
    assert tool.main(["--out", str(tmp_path / "out"), "--quick", "--docs", str(md)]) == 0
    figs = ["fig12_two_robots.png", "fig13_los.png", "fig14_ten_no_avoidance.png", "fig15_ten_avoidance.png"]
    for name in figs:
        data = (tmp_path / "out" / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
        assert (tmp_path / "page" / name).read_bytes() == data
    res = json.loads((tmp_path / "out" / "results.json").read_text())
    assert res["approaching"] == sorted(f"{a}-{b}" for a, b in FIXED_PAIRS)
    by_run = {r["run"]: r for r in res["summary"]}
    assert by_run["as published, ten robots, no avoidance"]["contact_pairs"] == ["r1-r2"]
    assert by_run["as published, ten robots, avoidance"]["contacts"] == 0
    assert {r["pair"] for r in res["window_false_alarms"]} == {"r3-r4", "r5-r6", "r7-r8", "r9-r10"}
    assert all(r["miss_over_R"] == 1.6 and r["cpa_warned_steps"] == 0 for r in res["window_false_alarms"])
    assert len(res["all_pairs_replay"]) == 40 and not any(r["approaching"] for r in res["all_pairs_replay"])
    text = md.read_text()
    assert "STALE" not in text and "| claim | measured | holds |" in text and text.endswith("y\n")
    assert "bugs_avoidance" not in res                      # --quick


def test_run_plots_los_angle_for_chosen_pairs(tmp_path, cli):
    """`run --plots --pairs`: los_angle.png with the thesis variant's own window (R = 0.2)."""
    from collision_course.render.plots import _los_window

    assert _los_window(TEN) == 0.2
    assert _los_window(ROOT / "scenarios" / "thesis_ten_robots.yaml") is None     # sum of radii
    out = tmp_path / "run"
    code, _, err = cli("run", TEN, "--out", out, "--plots", "--pairs", "r9:r10")
    assert code == 0, err
    assert (out / "plots" / "los_angle.png").stat().st_size > 10_000
    code, _, err = cli("run", TEN, "--out", tmp_path / "bad", "--plots", "--pairs", "r9-r10")
    assert code == 2 and "expected A:B" in err and "Traceback" not in err
    assert not (tmp_path / "bad").exists()                  # refused before running


def _collision_m(cur_min, cur_max, prev_min, prev_max) -> int:
    """Collision.M as printed."""
    if prev_min > prev_max:
        prev_min, prev_max = prev_max, prev_min
    if cur_min > cur_max:
        cur_min, cur_max = cur_max, cur_min
    if cur_min >= prev_min and cur_min <= prev_max:
        return 1
    elif cur_max >= prev_min and cur_max <= prev_max:
        return 1
    elif prev_min >= cur_min and prev_min <= cur_max:
        return 1
    elif prev_max >= cur_min and prev_max <= cur_max:
        return 1
    return 0


coord = st.floats(-20, 20, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(coord, coord, coord, coord), min_size=3, max_size=3))
def test_thesis_los_is_collision_m_on_lambda_m(track):
    """Any two-robot track: the variant warns exactly when Lambda.M + Collision.M say 1."""
    from collision_course.predictors.los import LOSOptions, LOSPredictor
    from collision_course.sim.state import Observation

    # r < R: asin(R/r) is complex in MATLAB (the variant clips E to pi/2); bodies never get there
    assume(all(math.hypot(x2 - x1, y2 - y1) >= 0.2 for x1, y1, x2, y2 in track))
    table, _ = _table(2)
    pred = LOSPredictor(LOSOptions(variant="thesis"), table)
    prev = None
    for k, (x1, y1, x2, y2) in enumerate([(0.0, 0.0, 5.0, 5.0)] + track):
        pos = np.array([[x1, y1], [x2, y2]])
        got = len(pred.predict(Observation(0.5 * k, k, pos, np.zeros((2, 2)), table)))
        if k == 0:
            assert got == 0                 # Top.M never samples the start
            continue
        r = math.sqrt(abs(x2 - x1) ** 2 + abs(y2 - y1) ** 2)
        sigma, e = math.atan2(y2 - y1, x2 - x1), math.asin(0.2 / r)
        cur = (sigma - e, sigma + e)
        if prev is None:
            prev = (cur[0] + 1, cur[1] + 1)
        assert got == _collision_m(*cur, *prev)
        prev = cur


def test_thesis_check_respects_range_and_sensing_range(ten):
    """The MATLAB has no range; the variant takes `range` or the scenario's sensing range."""
    _, rec = _run(ten, {"kind": "los", "variant": "thesis", "range": 8.0}, {"kind": "none"})
    near = set().union(*rec.warned)
    assert FIXED_PAIRS <= near and len(near) < 45
    sensed = ten.model_copy(update={"sensing": ten.sensing.model_copy(update={"range": 8.0})})
    _, rec = _run(sensed, {"kind": "los", "variant": "thesis"}, {"kind": "none"})
    assert set().union(*rec.warned) == near
