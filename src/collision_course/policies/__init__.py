"""Avoidance policies: preferred commands in, adjusted commands and maneuver flags out.

A new policy is one module here with `class Mine(Policy, name="mine")` (see base.py) and one
line in pyproject.toml's `collision_course.policies` entry points; a third-party package
declares the same entry point in its own metadata. `PolicyWrapper` changes what another policy
decides (the Gym env's ego override), as Gymnasium's Wrapper changes an env.

May import: `sim` (observations, Command, Context, Forecast, geometry), `scenario`, `errors`,
`registry`. Never `predictors` (a policy reads the Forecast, not the predictor), `study`,
`render`, `envs` or `cli`.
"""
from ..registry import POLICIES
from ..sim.types import ACTIONS, SLOW, SPEED_UP, TURN, Command, Context
from .base import Options, Policy, PolicyWrapper

__all__ = ["ACTIONS", "POLICIES", "SLOW", "SPEED_UP", "TURN", "Command", "Context", "Options", "Policy",
           "PolicyWrapper"]
