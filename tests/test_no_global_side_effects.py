"""Library calls leave process-wide settings alone: matplotlib's backend and pyplot, the gc.

Each check runs in a fresh interpreter, so nothing another test imported can hide a change.
"""
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

PLOTS = """
import gc, sys, tempfile
from pathlib import Path
import matplotlib
matplotlib.use("svg")                       # the application's choice, which plotting must keep
from collision_course import load_scenario, run_to_folder
from collision_course.render.plots import plot_run
from collision_course.study import compare, measure, measure_report, sweep_report

out = Path(tempfile.mkdtemp())
run_to_folder(load_scenario("scenarios/thesis_two_robots.yaml"), out / "run")
assert plot_run(out / "run")
agg = {"s": {"none": {k: {"mean": 1.0, "lo": 0.5, "hi": 1.5, "n": 3} for k, _, _ in compare.COLUMNS}}}
compare.plot(agg, out)
row = {"scenario": "s.yaml", "contacts_mean": 1.0, "contacts_sd": 0.1, "min_separation_mean": 0.2,
       "min_separation_sd": 0.0, "warnings_mean": 3.0, "warnings_sd": 1.0, "goals_reached_mean": 2.0,
       "goals_reached_sd": 0.0}
sweep_report.plot_summary(out / "summary.png", [row], [])
entries = measure.parse_predictors("cpa")
report, runs = measure.measure("scenarios/thesis_two_robots.yaml", entries, [2.0])
measure_report.write_plots(report, runs, out)
pngs = sorted(p.name for p in out.rglob("*.png"))
assert len(pngs) >= 5, pngs
assert matplotlib.get_backend() == "svg", matplotlib.get_backend()
assert "matplotlib.pyplot" not in sys.modules
print("ok", len(pngs))
"""

GC = """
import gc
from collision_course import Simulation, load_scenario
sim = Simulation(load_scenario("scenarios/thesis_two_robots.yaml"))
seen = []
class Spy:
    def on_step(self, sim, record): seen.append(gc.get_freeze_count())
    def on_finish(self, sim, complete): pass
Simulation(load_scenario("scenarios/thesis_two_robots.yaml"), listeners=[Spy()]).run()
assert max(seen) == 0, "a library run froze the gc"
seen.clear()
Simulation(load_scenario("scenarios/thesis_two_robots.yaml"), listeners=[Spy()]).run(freeze_gc=True)
assert min(seen) > 0 and gc.get_freeze_count() == 0, "opt-in freezes during the run only"
print("ok")
"""


def run(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], cwd=ROOT, capture_output=True,
                          text=True, timeout=300, env={"PATH": "/usr/bin:/bin", "SDL_VIDEODRIVER": "dummy"})


def test_plotting_keeps_the_backend_and_never_imports_pyplot():
    res = run(PLOTS)
    assert res.returncode == 0 and res.stdout.startswith("ok"), res.stderr[-2000:]


def test_a_run_leaves_the_gc_alone_unless_asked():
    res = run(GC)
    assert res.returncode == 0 and res.stdout.startswith("ok"), res.stderr[-2000:]
