"""Scenario files: schema, loading with precise errors."""
from . import generators  # noqa: F401,E402  (registers the `generate:` expander with the loader)
from .loader import format_path, load_scenario, read_yaml, scenario_from_data, validate_model
from .schema import Obstacle, PluginSpec, Robot, Scenario, Sensing, Wall, World

__all__ = ["load_scenario", "read_yaml", "scenario_from_data", "validate_model", "format_path",
           "Scenario", "Robot", "Obstacle", "Wall", "World", "Sensing", "PluginSpec"]
