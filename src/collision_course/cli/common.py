"""What every subcommand shares: user errors to exit 2, signals to a clean partial stop,
a closed stdout handled quietly, warnings, progress bars and the examples under --help."""
from __future__ import annotations

import argparse
import os
import signal
import sys
from contextlib import contextmanager
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rich.progress import TaskID

    from ..scenario.schema import Scenario

from ..errors import PluginError, UserError, raised_by_signal


class Interrupted(BaseException):
    """SIGINT or SIGTERM arrived; outputs so far are closed cleanly, then exit 128 + signal.

    A BaseException, like KeyboardInterrupt, so that no `except Exception` on the way (a plug-in
    guard, say) mistakes it for an error of its own.
    """

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(signal.Signals(signum).name)

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


# The signals our handlers have seen in this command, oldest first. A handler's exception can
# be lost on its way up: raised inside a C callback (llvmlite's object-cache hook while numba
# compiles: ctypes prints it and goes on), or wrapped by the library it landed in (pydantic-core
# builds a model's validator: SchemaError). The record is what no library can swallow.
_seen: list[int] = []


def signal_seen() -> int | None:
    """The first SIGINT/SIGTERM our handlers took during this command, if any."""
    return _seen[0] if _seen else None


def start_command(own_process: bool) -> None:
    """A command begins: forget earlier commands' signals (main() called again in one
    process), and, for a process of our own, keep what Python would lose.

    - Ctrl-C during start-up (the subcommand's imports, before `interruptible`) is recorded
      as well as raised, so that one swallowed on the way still stops the command.
    - An interrupt a C callback swallowed is already recorded; Python's "Exception ignored"
      report of it is left out (the command says "interrupted" in one line when it stops).
    """
    _seen.clear()
    if not own_process:
        return
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:   # not ignored (nohup)
        def early(signum, frame):
            _seen.append(signum)
            raise KeyboardInterrupt
        signal.signal(signal.SIGINT, early)
    python_hook = sys.unraisablehook

    def unraisable(info) -> None:
        if not (_seen and isinstance(info.exc_value, (KeyboardInterrupt, Interrupted))):
            python_hook(info)
    sys.unraisablehook = unraisable


def _interrupt_taken() -> Interrupted | None:
    """The interrupt to raise for a signal our handlers took, or None."""
    signum = signal_seen()
    return None if signum is None else Interrupted(signum)


@contextmanager
def interruptible():
    """Turn SIGINT/SIGTERM into an `Interrupted` exception raised in the main loop.

    A signal that came during start-up and was lost on its way stops the command here, before
    any work."""
    def handler(signum, frame):
        _seen.append(signum)
        raise Interrupted(signum)

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        early = signal_seen()
        if early is not None:
            raise Interrupted(early)
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def fail(message: str, code: int) -> int:
    print(f"collision-course: error: {message}", file=sys.stderr)
    return code


def guarded(fn, args) -> int:
    """Run a subcommand; known failures become one line on stderr and an exit status."""
    try:
        try:
            code = int(fn(args) or 0)
        except Exception as exc:        # an interrupt hidden in compiled code or a library's error
            interrupt = raised_by_signal(exc) or _interrupt_taken()
            if interrupt is None:
                raise
            raise interrupt from None
        interrupt = _interrupt_taken()  # swallowed after the last place that looks
        if interrupt is not None:
            raise interrupt
        return code
    except UserError as exc:
        return fail(str(exc), exc.exit_code)
    except PluginError as exc:
        return fail(str(exc), exc.exit_code)
    except Interrupted as exc:
        print(f"collision-course: interrupted by {exc}; partial outputs kept", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("collision-course: interrupted; partial outputs kept", file=sys.stderr)
        return 130
    except BrokenPipeError:
        raise                           # main() handles a closed stdout for every command
    except (FileExistsError, NotADirectoryError, IsADirectoryError, PermissionError) as exc:
        # a path the user gave that cannot be written; the commands check their flags up
        # front, this is the net under those checks (never a traceback for a bad path)
        if exc.filename is None:
            raise
        return fail(f"{exc.filename}: {exc.strerror or exc}", 2)
    finally:
        _seen.clear()                   # this command's: a test's next in-process call starts clean


SIGPIPE_STATUS = 128 + 13


def closed_stdout() -> int:
    """The reader of our stdout went away (`| head`): stop quietly, as Unix tools do.

    Python's own advice: point stdout at /dev/null so the final flush at exit cannot raise
    again, then exit with the status a process killed by SIGPIPE would have.
    """
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):       # stdout without a descriptor (embedded, tests)
        pass
    return SIGPIPE_STATUS


def warn(message: str) -> None:
    """A warning a user can act on: one line on stderr, the run goes on."""
    print(f"collision-course: warning: {message}", file=sys.stderr, flush=True)


def plural(n: int, noun: str) -> str:
    return f"{n:,} {noun}" if n == 1 else f"{n:,} {noun}s"


def with_examples(p: argparse.ArgumentParser, *examples: str) -> argparse.ArgumentParser:
    """End a subcommand's --help with a few command lines to copy (as git and pip do)."""
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = "examples:\n" + "\n".join(f"  {e}" for e in examples)
    return p


def progress_wanted() -> bool:
    """Bars only for a person watching: stdout and stderr both terminals (a pipe or a log
    file gets the plain summary lines and nothing else)."""
    try:
        return sys.stdout.isatty() and sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


class Bar:
    """A rich progress bar with ETA on stderr, shown only when `progress_wanted()`."""

    def __init__(self, label: str, unit: str = "", enabled: bool | None = None):
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            ProgressColumn,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )
        self.enabled = progress_wanted() if enabled is None else enabled
        self.console = Console(stderr=True)
        columns: list[ProgressColumn] = [TextColumn(label), BarColumn(), MofNCompleteColumn()]
        if unit:
            columns.append(TextColumn(unit))
        columns += [TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn()]
        self.label = label
        self.progress = Progress(*columns, console=self.console, disable=not self.enabled,
                                 transient=False)
        self.task: TaskID | None = None

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        if self.task is None:
            self.progress.start()
            self.task = self.progress.add_task(self.label, total=total, completed=done)
        self.progress.update(self.task, completed=done, total=total)

    def stop(self) -> None:
        if self.task is not None:
            self.progress.stop()


class SignalCheck:
    """A simulation listener that stops the run at the end of the step in which a signal was
    taken but its exception lost (swallowed by a C callback, see `_seen`)."""

    def on_step(self, sim, record) -> None:
        interrupt = _interrupt_taken()
        if interrupt is not None:
            raise interrupt

    def on_finish(self, sim, complete: bool) -> None:
        pass


class StepBar:
    """A simulation listener feeding a `Bar`: one update every ~1% of the steps, so the bar
    costs nothing next to a control step."""

    def __init__(self, bar: Bar, total: int):
        self.bar, self.total = bar, total
        self.stride = max(1, total // 100)

    def on_step(self, sim, record) -> None:
        if (record.step + 1) % self.stride == 0:
            self.bar(record.step + 1, self.total)

    def on_finish(self, sim, complete: bool) -> None:
        if complete:
            self.bar(self.total, self.total)
        self.bar.stop()


# Throughput measured on the development machine (docs/scenarios.md, "Long runs"): about
# 3,000 control steps/s of fixed cost for a small scene, and about 40,000 body-substeps/s of
# physics and per-body work on top. Used only to warn, so a rough figure is enough.
STEPS_PER_S = 3_000.0
BODY_SUBSTEPS_PER_S = 40_000.0
LONG_RUN_S = 3600.0
BIG_OUTPUT_BYTES = 100_000_000   # the example: 20,000 robots write 100 MB of trajectory in 20 s
TRAJECTORY_ROW_BYTES = {"csv": 48,      # "t,id,x,y,heading,speed" at 6 decimals, measured on shipped runs
                        "parquet": 12}  # float32 and zstd (docs/performance.md: 11 bytes a row measured)


def run_cost(sc) -> tuple[int, int, float]:
    """(control steps, substeps per step, estimated seconds) for one run of `sc`."""
    from ..sim.simulation import n_steps
    from ..sim.world import substeps_for

    steps = n_steps(sc.world.duration, sc.world.dt)
    sub = substeps_for(sc)
    bodies = len(sc.robots) + len(sc.obstacles)
    return steps, sub, steps / STEPS_PER_S + steps * sub * bodies / BODY_SUBSTEPS_PER_S


def long_run_note(sc) -> str | None:
    """A warning (not a refusal) when a scenario will take hours: a tiny dt validates fine
    and then runs overnight without a word."""
    steps, sub, seconds = run_cost(sc)
    if seconds < LONG_RUN_S:
        return None
    return (f"{sc.name!r} is {plural(steps, 'control step')} x {plural(sub, 'substep')}, about "
            f"{seconds / 3600:.1f} hours at {STEPS_PER_S:,.0f} steps/s; raise world.dt or shorten "
            f"world.duration if that is not what you meant")


def long_job_note(command: str, jobs: list[tuple[Scenario, int]], workers: int = 1) -> str | None:
    """The same warning for a command that runs many scenarios: `jobs` are (scenario, runs of
    it). One run may be short while a hundred seeds of four policies take the night, so the
    estimate is the sum over runs, spread over `workers` processes."""
    if not jobs:
        return None
    seconds = sum(run_cost(sc)[2] * runs for sc, runs in jobs) / max(1, workers)
    if seconds < LONG_RUN_S:
        return None
    runs = sum(runs for _, runs in jobs)
    slowest = max(jobs, key=lambda job: run_cost(job[0])[2])[0]
    return (f"{command} is {plural(runs, 'run')}, about {seconds / 3600:.1f} hours in all"
            f"{f' on {workers} workers' if workers > 1 else ''} (the longest is {slowest.name!r}, "
            f"about {run_cost(slowest)[2] / 60:,.1f} min a run); fewer seeds, a larger world.dt or a "
            f"shorter world.duration cut it, if that is not what you meant")


def big_step_note(sc) -> str | None:
    """A warning when a robot covers more than its diameter in one control step: predictors
    and policies see the robots only at the control steps, so a contact that begins and ends
    between two of them is never foreseen (the physics substeps still find it). One line for
    the robot that moves farthest relative to its size."""
    dt = sc.world.dt
    moving = [r for r in sc.robots if r.speed > 0]
    if not moving:
        return None
    worst = max(moving, key=lambda r: r.speed * dt / (2 * r.radius))
    if worst.speed * dt <= 2 * worst.radius:
        return None
    safe = min(2 * r.radius / r.speed for r in moving)
    return (f"world.dt {dt:g} s: robot {worst.id!r} moves {worst.speed * dt:.3g} m per control step at "
            f"{worst.speed:g} m/s, more than its diameter ({2 * worst.radius:g} m); prediction sees only "
            f"those samples and can miss a contact between them (world.dt <= {safe:.3g} s keeps every "
            f"robot within its diameter)")


def warn_big_step(sc, where: str = "") -> None:
    note = big_step_note(sc)
    if note:
        warn(f"{where}{note}")


def warn_long_run(sc) -> None:
    note = long_run_note(sc)
    if note:
        warn(note)


def warn_long_job(command: str, jobs: list[tuple[Scenario, int]], workers: int = 1) -> None:
    note = long_job_note(command, jobs, workers)
    if note:
        warn(note)


def warn_big_outputs(sc, trajectory_every: int, trajectory_format: str = "csv") -> None:
    """Once per run: a trajectory past 100 MB, with the flags that thin it."""
    from ..sim.simulation import n_steps

    steps = n_steps(sc.world.duration, sc.world.dt)
    rows = (steps // trajectory_every + 2) * (len(sc.robots) + len(sc.obstacles))
    size = rows * TRAJECTORY_ROW_BYTES[trajectory_format]
    if size >= BIG_OUTPUT_BYTES:
        k = max(2, trajectory_every * 10)
        columnar = ("" if trajectory_format == "parquet" else
                    f"; --trajectory-format parquet makes it about "
                    f"{_megabytes(rows * TRAJECTORY_ROW_BYTES['parquet'])}")
        warn(f"trajectory.{trajectory_format} will be about {_megabytes(size)} ({rows:,} rows); --trajectory-every K "
             f"writes every K-th step (K={k} makes it about {_megabytes(size * trajectory_every / k)}){columnar}")


def _megabytes(size: float) -> str:
    return f"{size / 1e9:.1f} GB" if size >= 1e9 else f"{size / 1e6:.0f} MB"
