"""collision-course: multi-robot collision prediction and avoidance, judged by real contacts.

    from collision_course import load_scenario, Simulation
    sim = Simulation(load_scenario("scenarios/thesis_two_robots.yaml"))
    sim.run()
    sim.events            # warnings, maneuvers, contacts, goals, as dicts
    sim.state()["pos"]    # (N, 2) numpy array of true positions

See docs/api.md for stepping, reading metrics and writing output folders.
"""
from __future__ import annotations

TYPE_CHECKING = False     # typing.TYPE_CHECKING without importing typing: start-up stays minimal
if TYPE_CHECKING:
    from .envs.gym_env import CollisionCourseEnv as CollisionCourseEnv
    from .scenario import load_scenario, scenario_from_data
    from .sim.simulation import Simulation, StepRecord
    from .study.metrics import MetricsCollector
    from .study.runner import run_to_folder
    from .study.trajectory import Trajectory, read_trajectory

# Every name is imported on first use (PEP 562), so `import collision_course.cli.main` (the
# console script) costs nothing before the CLI's own handling of Ctrl-C is in place: an
# interrupt during the heavy imports (numba, scipy) is then one line, not a traceback. The
# gym env is also lazy because gymnasium is an optional extra (`.[gym]`), and it is left out
# of `__all__`, so `import *` never asks for it.
_LAZY = ("load_scenario", "scenario_from_data", "Simulation", "StepRecord", "MetricsCollector",
         "run_to_folder", "read_trajectory", "Trajectory", "CollisionCourseEnv")


def sweep(*args, **kwargs):
    """Run a sweep spec (see docs/sweeps.md); imported lazily, it pulls in process pools."""
    from .study.sweep import sweep as _sweep
    return _sweep(*args, **kwargs)


def __getattr__(name: str):
    value: object
    if name in ("load_scenario", "scenario_from_data"):
        from . import scenario
        value = getattr(scenario, name)
    elif name in ("Simulation", "StepRecord"):
        from .sim import simulation
        value = getattr(simulation, name)
    elif name == "MetricsCollector":
        from .study.metrics import MetricsCollector
        value = MetricsCollector
    elif name == "run_to_folder":
        from .study.runner import run_to_folder
        value = run_to_folder
    elif name in ("read_trajectory", "Trajectory"):
        from .study import trajectory
        value = getattr(trajectory, name)
    elif name == "CollisionCourseEnv":
        from .envs.gym_env import CollisionCourseEnv
        value = CollisionCourseEnv
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = ["load_scenario", "scenario_from_data", "Simulation", "StepRecord", "MetricsCollector",
           "run_to_folder", "read_trajectory", "Trajectory", "sweep"]
__version__ = "0.1.0"
