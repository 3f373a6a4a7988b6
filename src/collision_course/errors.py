"""Errors a user can act on: they carry where (file, field path) and what was expected.

The CLI turns a `UserError` into one line on stderr and exit status 2, never a traceback.
"""
from __future__ import annotations


class UserError(Exception):
    """Bad input from the user: exit status 2, message only."""

    exit_code = 2


class ScenarioError(UserError):
    """A scenario or spec file that cannot be used, with the field that is wrong."""

    def __init__(self, source: str, path: str, message: str, line: int | None = None,
                 problems: list[ScenarioError] | None = None):
        self.source, self.path, self.message, self.line = source, path, message, line
        # every problem found in the same pass (`validate` prints them all), this one first
        self.problems: list[ScenarioError] = problems or [self]
        where = source if line is None else f"{source}:{line}"
        super().__init__(f"{where}: {path}: {message}" if path else f"{where}: {message}")


class PluginError(Exception):
    """A predictor or policy raised mid-run: exit status 1, naming the plug-in and the step."""

    exit_code = 1

    def __init__(self, plugin: str, step: int, t: float, cause: BaseException):
        self.plugin, self.step, self.t, self.cause = plugin, step, t, cause
        super().__init__(f"plug-in {plugin!r} failed at step {step} (t={t:g} s): "
                         f"{type(cause).__name__}: {cause}")
