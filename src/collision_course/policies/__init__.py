"""Avoidance policies, one module each, found by name in POLICIES."""
from ..sim.types import ACTIONS, SLOW, SPEED_UP, TURN, Command, Context
from .base import POLICIES, Options, Policy
from . import none, orca, priority, priority_orca  # noqa: F401  (registration)

__all__ = ["ACTIONS", "POLICIES", "SLOW", "SPEED_UP", "TURN", "Command", "Context", "Options", "Policy"]
