"""Plots that read: labels that do not overprint, markers that do not hide each other, captions
that say only what is there (sweep summary.png, compare's contacts_vs_extra_time.png,
measure's timeline.png)."""
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_course.study.compare import _panel, spread
from collision_course.study.measure_report import timeline_pairs
from collision_course.study.sweep_report import summary_figure, summary_labels


def boxes_overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def summary_rows(n: int, long: bool):
    rows = []
    for k in range(n):
        name = f"scenarios/a_really_long_scenario_name_for_testing_layout_{k}.yaml" if long else f"s{k}.yaml"
        row = {"scenario": name, "param.avoidance.kind": ["priority_orca", "orca", "none"][k % 3],
               "param.predictor.horizon": 1.5 + k}
        for m in ("contacts", "min_separation", "warnings", "goals_reached"):
            row[f"{m}_mean"], row[f"{m}_sd"] = float(k + 1), 0.1
        rows.append(row)
    return rows


def test_sweep_summary_tick_labels_never_overprint_even_with_long_names():
    grid = ["avoidance.kind", "predictor.horizon"]
    summary = summary_rows(12, long=True)
    labels = summary_labels(summary, grid)
    assert all(max(len(line) for line in label.split("\n")) <= 28 for label in labels)
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = summary_figure(summary, grid)
    FigureCanvasAgg(fig).draw()
    renderer = fig.canvas.get_renderer()
    ax = fig.axes[0]
    ticks = [t.get_window_extent(renderer) for t in ax.get_yticklabels() if t.get_text()]
    assert len(ticks) == 12
    for k, a in enumerate(ticks):
        for b in ticks[k + 1:]:
            assert not boxes_overlap(a, b)
    assert all(t.x0 >= 0 for t in ticks)                       # inside the figure
    assert all("(" in a.get_title() for a in fig.axes)         # units in every title


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.sampled_from([0.0, 1.0, 5.0]), st.sampled_from([0.0, 2.0])), min_size=1, max_size=7))
def test_spread_sets_apart_exactly_the_points_that_coincide(points):
    xs, ys = [p[0] for p in points], [p[1] for p in points]
    off = spread(xs, ys, 0.01, 0.01, 0.1)
    for p in set(points):
        members = [k for k, q in enumerate(points) if q == p]
        moved = [xs[k] + off[k] for k in members]
        assert len(set(moved)) == len(members)                  # no two markers on one spot
        assert abs(sum(off[k] for k in members)) < 1e-9          # fanned around the true value
        if len(members) == 1:
            assert off[members[0]] == 0.0                        # a point alone stays put


def cols(x, y):
    ci = dict(lo=None, hi=None)
    return {"extra_time_ratio_mean": {"mean": x, **ci}, "robot_contacts": {"mean": y, **ci}}


def test_compare_points_that_coincide_are_set_apart_and_all_labelled():
    from matplotlib.figure import Figure

    ax = Figure().subplots()
    _panel(ax, "swap", {"none": cols(0.0, 3.0), "orca": cols(0.1, 0.0), "priority": cols(0.1, 0.0),
                        "priority_orca": cols(0.1, 0.0)})
    texts = [t.get_text() for t in ax.texts]
    assert sorted(texts) == ["none", "orca", "priority", "priority_orca"]
    xs = sorted(round(line.get_xdata()[0], 6) for line in ax.lines if len(line.get_xdata()) == 1)
    assert len(set(xs)) == 4
    assert "set apart" in ax.get_title() and "(%)" in ax.get_xlabel()


class Contact:
    def __init__(self, key):
        self.key = key


class Run:
    def __init__(self, contacts):
        self.contacts = [Contact(k) for k in contacts]


def test_timeline_shows_pairs_that_touched_before_pairs_with_more_errors():
    errors = {1: 10, 2: 8, 3: 1, 4: 0}
    assert timeline_pairs(Run([3, 3, 4]), errors, 3) == [3, 4, 1]
    assert timeline_pairs(Run([]), errors, 6) == [1, 2, 3]       # pairs without errors are left out


class Episode:
    def __init__(self, start, last, key):
        self.start, self.last, self.key = start, last, key


class Touch(Contact):
    def __init__(self, key, start, last):
        super().__init__(key)
        self.start, self.last = start, last


class TimelineRun:
    def __init__(self, contacts):
        self.ids, self.t_end, self.seed = ["a", "b", "c"], 5.0, 0
        self.errors = {("cpa", 2.0): {1: 2, 5: 1}}                  # a-b and b-c (key i * 3 + j)
        self.episodes = {("cpa", 2.0): [Episode(1.0, 2.0, 1), Episode(3.0, 3.5, 5)]}
        self.contacts = contacts


def timeline_caption(monkeypatch, tmp_path, run) -> tuple[str, str]:
    from collision_course.study import measure_report

    seen = []
    monkeypatch.setattr(measure_report, "_save", lambda fig, path: seen.append(fig))
    measure_report.plot_timeline({"horizons": [2.0], "predictors": ["cpa"]}, run, tmp_path / "t.png")
    fig = seen[0]
    return fig.axes[-1].get_xlabel(), fig.axes[0].get_title(loc="left")


def test_timeline_mentions_contact_episodes_only_when_it_shows_some(monkeypatch, tmp_path):
    caption, first = timeline_caption(monkeypatch, tmp_path, TimelineRun([]))
    assert "black" not in caption and "no contacts" in caption and "time (s)" in caption
    assert first.startswith("a - b")                            # most errors first
    caption, first = timeline_caption(monkeypatch, tmp_path, TimelineRun([Touch(5, 3.2, 3.4)]))
    assert "black: contact episodes" in caption
    assert first.startswith("b - c")                            # the pair that touched comes first
