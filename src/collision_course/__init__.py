"""collision-course: multi-robot collision prediction and avoidance, judged by real contacts.

    from collision_course import load_scenario, Simulation
    sim = Simulation(load_scenario("scenarios/thesis_two_robots.yaml"))
    sim.run()
    sim.events            # warnings, maneuvers, contacts, goals, as dicts
    sim.state()["pos"]    # (N, 2) numpy array of true positions

See docs/api.md for stepping, reading metrics and writing output folders.
"""
from .scenario import load_scenario, scenario_from_data
from .sim.simulation import Simulation, StepRecord
from .study.metrics import MetricsCollector
from .study.runner import run_to_folder
from .study.trajectory import Trajectory, read_trajectory


def sweep(*args, **kwargs):
    """Run a sweep spec (see docs/sweeps.md); imported lazily, it pulls in process pools."""
    from .study.sweep import sweep as _sweep
    return _sweep(*args, **kwargs)


def __getattr__(name):
    """`CollisionCourseEnv` on first use: gymnasium is an optional extra (`.[gym]`), so the
    package never imports it until asked (and it is left out of `__all__` for `import *`)."""
    if name == "CollisionCourseEnv":
        from .envs.gym_env import CollisionCourseEnv
        return CollisionCourseEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["load_scenario", "scenario_from_data", "Simulation", "StepRecord", "MetricsCollector",
           "run_to_folder", "read_trajectory", "Trajectory", "sweep"]
__version__ = "0.1.0"
