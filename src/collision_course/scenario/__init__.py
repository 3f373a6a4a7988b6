"""Scenario files: the schema, safe loading with precise errors, and generators.

Owns what a scenario may say (`schema`), reading it with file:line and field paths in every
error (`loader`), the rule for `predictor.pairs` (`pairs`) and `generate:` layouts
(`generators`, found through `registry.GENERATORS`). Plug-in options are checked here through
the registries, so `validate` refuses what a run would, without importing a plug-in package.

May import: `errors`, `registry`. Nothing above: the engine is built from a Scenario, never
the other way round.
"""
from . import generators  # noqa: F401,E402  (registers the `generate:` expander with the loader)
from .loader import format_path, load_scenario, read_yaml, scenario_from_data, validate_model
from .schema import Obstacle, PluginSpec, Robot, Scenario, Sensing, Wall, World

__all__ = ["load_scenario", "read_yaml", "scenario_from_data", "validate_model", "format_path",
           "Scenario", "Robot", "Obstacle", "Wall", "World", "Sensing", "PluginSpec"]
