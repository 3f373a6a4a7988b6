"""The avoidance-policy interface: preferred commands in, adjusted commands and flags out."""
from __future__ import annotations

import warnings
from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict

from ..registry import POLICIES, Plugin
from ..scenario.schema import Scenario
from ..sim.state import BodyTable, Observation
from ..sim.types import BuildContext, Command, Context, Forecast


class Options(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Policy(Plugin, registry=POLICIES):
    """Base of every avoidance policy: `class Mine(Policy, name="mine")` registers it as `mine`.

    The simulation makes one with `build(options, ctx)`, by default `cls(options, ctx.table,
    ctx.scenario)`; override `build` to take something else from the context.
    """

    Options: ClassVar[type[BaseModel]] = Options
    options: Any
    # Whether this policy goes on commanding robots that have arrived (so one can step aside for
    # a robot that needs its cell, and come back). False, the default: the simulation brakes an
    # arrived robot to zero whatever the policy commands (kinematics.py). Set once, when built.
    commands_parked: bool = False

    def __init__(self, options: Any, table: BodyTable, scenario: Scenario) -> None:
        self.options = options

    @classmethod
    def build(cls, options: Any, ctx: BuildContext) -> Policy:
        return cls(options, ctx.table, ctx.scenario)

    def adjust(self, obs: Observation, preferred: Command, forecast: Forecast,
               ctx: Context) -> tuple[Command, np.ndarray]:
        """Return the commands to steer by and the maneuver flags (n_robots,) of this step."""
        raise NotImplementedError


class PolicyWrapper(Policy):
    """A policy that changes what another one decides, as Gymnasium's `Wrapper` changes an env.

    It owns the wrapped policy (`self.policy`) and by default passes every call through;
    a subclass overrides `adjust` (the Gym env's ego override replaces one robot's command).
    Built around an existing policy, so it is never registered by name.
    """

    def __init__(self, policy: Policy) -> None:
        self.policy = policy
        self.options = policy.options
        self.name = policy.name    # type: ignore[misc]  # events and metrics name the wrapped policy

    @property
    def commands_parked(self) -> bool:  # type: ignore[override]
        return self.policy.commands_parked

    @property
    def unwrapped(self) -> Policy:
        inner = self.policy
        return inner.unwrapped if isinstance(inner, PolicyWrapper) else inner

    def adjust(self, obs: Observation, preferred: Command, forecast: Forecast,
               ctx: Context) -> tuple[Command, np.ndarray]:
        return self.policy.adjust(obs, preferred, forecast, ctx)


class DriveWarning(UserWarning):
    """A policy that plans holonomic commands was given robots with a drive."""


def warn_if_driven(policy: str, scenario: Scenario) -> None:
    """Say once, when built, that this policy plans as if every robot were omni: the drives
    (sim/kinematics.py) clip its commands to what they can do, so its own guarantees (ORCA's
    half-planes, the rules' clearances) are about commands the robots may not fly."""
    from ..scenario.schema import robot_drive
    models = sorted({robot_drive(r, scenario.world).model for r in scenario.robots} - {"omni"})
    if models:
        warnings.warn(f"avoidance {policy}: plans as if robots were omni; their drives ({', '.join(models)}) "
                      f"clip its commands, so it may plan what they cannot fly (priority_orca plans "
                      f"within the drives; docs/kinematics.md)", DriveWarning, stacklevel=3)
