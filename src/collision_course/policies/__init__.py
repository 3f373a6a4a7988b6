"""Avoidance policies, one module each, found by name in POLICIES."""
from .base import ACTIONS, POLICIES, SLOW, SPEED_UP, TURN, Command, Context, Options, Policy
from . import none, orca, priority, priority_orca  # noqa: F401  (registration)

__all__ = ["ACTIONS", "POLICIES", "SLOW", "SPEED_UP", "TURN", "Command", "Context", "Options", "Policy"]
