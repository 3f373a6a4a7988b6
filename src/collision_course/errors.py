"""Errors a user can act on: they carry where (file, field path) and what was expected.

The CLI turns a `UserError` into one line on stderr and exit status 2, never a traceback.
"""
from __future__ import annotations

from typing import NoReturn


class UserError(Exception):
    """Bad input from the user: exit status 2, message only."""

    exit_code = 2


def one_line(text: str) -> str:
    """`text` with every unprintable character (line breaks, tabs, controls) as its escape."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class ScenarioError(UserError):
    """A scenario or spec file that cannot be used, with the field that is wrong."""

    def __init__(self, source: str, path: str, message: str, line: int | None = None,
                 problems: list[ScenarioError] | None = None):
        # a key or value from the file may hold a line break or a control character; written
        # out it would split the one-line message, so such characters are shown escaped
        source, path, message = one_line(source), one_line(path), one_line(message)
        self.source, self.path, self.message, self.line = source, path, message, line
        # every problem found in the same pass (`validate` prints them all), this one first
        self.problems: list[ScenarioError] = problems or [self]
        where = source if line is None else f"{source}:{line}"
        super().__init__(f"{where}: {path}: {message}" if path else f"{where}: {message}")

    def __reduce__(self):
        """Picklable, so a worker process can hand it back (a process pool that gets an
        error it cannot rebuild breaks the whole pool); the other problems stay behind."""
        return type(self), (self.source, self.path, self.message, self.line)


class PluginError(Exception):
    """A predictor or policy raised mid-run: exit status 1, naming the plug-in and the step."""

    exit_code = 1

    def __init__(self, plugin: str, step: int, t: float, cause: BaseException):
        self.plugin, self.step, self.t, self.cause = plugin, step, t, cause
        super().__init__(f"plug-in {plugin!r} failed at step {step} (t={t:g} s): "
                         f"{type(cause).__name__}: {cause}")


def raised_by_signal(exc: BaseException) -> BaseException | None:
    """The interrupt hidden in `exc`, if a signal handler raised one while compiled code ran.

    A handler that raises (KeyboardInterrupt, the CLI's Interrupted: BaseExceptions, never
    Exceptions) runs when control comes back from a numba kernel, and CPython then reports
    "returned a result with an exception set" as a SystemError caused by the interrupt. That
    is the user stopping the run, not a failing plug-in or a crash."""
    if not isinstance(exc, SystemError):
        return None
    # the interrupt is the SystemError's cause, or, when it landed while numba was compiling
    # the kernel (a cold cache: a fresh clone's first run), further down the chain
    seen: set[int] = set()
    link: BaseException | None = exc
    while link is not None and id(link) not in seen:
        seen.add(id(link))
        if not isinstance(link, Exception):
            return link
        link = link.__cause__ or link.__context__
    return None


def raise_plugin_failure(plugin: str, step: int, t: float, exc: Exception) -> NoReturn:
    """Raise what a plug-in's exception means: the interrupt hidden in it (raised_by_signal),
    or a PluginError naming the plug-in and the step. Every place that runs plug-ins calls
    this, so a signal that lands inside any of them stops the run as the user asked (seen:
    SIGTERM during `measure` landing in a watcher's compiled kernel was reported as that
    watcher failing, exit 1 instead of 143)."""
    interrupt = raised_by_signal(exc)
    if interrupt is not None:
        raise interrupt from None
    raise PluginError(plugin, step, t, exc) from exc

