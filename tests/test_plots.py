"""The plots of a run's folder: written, readable, and about the right pairs."""
from pathlib import Path

import pytest
from PIL import Image

from collision_course.cli.main import main as cli
from collision_course.errors import UserError
from collision_course.render.plots import choose_pairs, load_run, parse_pairs, plot_run
from collision_course.scenario import load_scenario
from collision_course.study.runner import run_to_folder

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
THESIS = SCENARIOS / "thesis_two_robots.yaml"
NAMES = ["trajectories.png", "los_angle.png", "distance.png", "speed.png"]


@pytest.fixture(scope="module")
def thesis_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("thesis")
    run_to_folder(load_scenario(THESIS), out, force=True)
    return out


def test_plot_run_writes_the_four_figures(thesis_run, tmp_path):
    written = plot_run(thesis_run, scenario=THESIS, out=tmp_path)
    assert [p.name for p in written] == NAMES
    for path in written:
        with Image.open(path) as im:
            assert im.format == "PNG" and im.size[0] >= 600 and im.size[1] >= 400


def test_run_data_reads_trajectories_and_scenario_facts(thesis_run):
    run = load_run(thesis_run, scenario=THESIS)
    assert run.ids == ["r1", "r2"] and run.n_robots == 2
    assert run.x.shape == (81, 2) and run.t[0] == 0 and run.t[-1] == pytest.approx(8.0)
    assert run.y[0, 0] == pytest.approx(3.0) and run.x[0, 1] == pytest.approx(3.0)
    assert list(run.radius) == [0.2, 0.2] and run.dt == pytest.approx(0.1)
    assert choose_pairs(run) == [("r1", "r2")]


def test_plot_command_and_run_plots(thesis_run, tmp_path, capsys):
    assert cli(["plot", str(thesis_run), "--out", str(tmp_path / "p"), "--pairs", "r1:r2"]) == 0
    assert sorted(p.name for p in (tmp_path / "p").iterdir()) == sorted(NAMES)
    assert cli(["run", str(SCENARIOS / "head_on.yaml"), "--out", str(tmp_path / "h"), "--plots"]) == 0
    assert sorted(p.name for p in (tmp_path / "h" / "plots").iterdir()) == sorted(NAMES)


def test_bad_plot_inputs_are_user_errors(thesis_run, tmp_path, capsys):
    with pytest.raises(UserError, match="A:B"):
        parse_pairs("r1-r2")
    with pytest.raises(UserError, match="no body 'zz'"):
        plot_run(thesis_run, pairs=[("r1", "zz")], out=tmp_path)
    assert cli(["plot", str(tmp_path / "nothing")]) == 2
    assert "no trajectory.csv" in capsys.readouterr().err


def test_a_name_the_font_lacks_draws_without_a_warning(tmp_path):
    """User-given names may hold characters DejaVu lacks (hypothesis found '\\x1f'): a box is
    drawn, and matplotlib's missing-glyph warning stays off the terminal; others still show."""
    import warnings

    from matplotlib.figure import Figure

    from collision_course.study.figures import rendering

    fig = Figure()
    fig.add_subplot().set_title("robot \x1f \u68b0")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with rendering():
            fig.tight_layout()
            fig.savefig(tmp_path / "a.png")
        with pytest.raises(UserWarning, match="Glyph"):
            fig.savefig(tmp_path / "b.png")          # the filter is the context's only
        with pytest.raises(UserWarning, match="other"), rendering():
            warnings.warn("other", UserWarning, stacklevel=1)
