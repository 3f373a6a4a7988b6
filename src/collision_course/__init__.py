"""collision-course: multi-robot collision prediction and avoidance, judged by real contacts.

    from collision_course import load_scenario, Simulation
    sim = Simulation(load_scenario("scenarios/thesis_two_robots.yaml"))
    sim.run()
"""
from .scenario import load_scenario, scenario_from_data
from .simulation import Simulation, StepRecord
from .metrics import MetricsCollector

__all__ = ["load_scenario", "scenario_from_data", "Simulation", "StepRecord", "MetricsCollector"]
__version__ = "0.1.0"
