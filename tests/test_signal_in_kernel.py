"""A SIGTERM that lands while a compiled kernel runs is an interrupt, not a plug-in failure.

When the handler's exception is raised inside the kernel's call, CPython reports it as a
SystemError ("returned a result with an exception set") caused by it. Found by
test_sigterm_leaves_valid_partial_outputs on a fresh clone: "plug-in 'cpa' failed at step 100
... CPUDispatcher(<function cpa_within ...>) returned a result with an exception set", exit 1
instead of 143. The errors are built here as CPython builds them.
"""
from __future__ import annotations

import signal

import pytest

from collision_course.cli.common import Interrupted, guarded
from collision_course.errors import PluginError, raised_by_signal
from collision_course.sim.simulation import Simulation


def _kernel_interrupted_by(interrupt: BaseException):
    def call(*_):
        raise SystemError("CPUDispatcher(<function k>) returned a result with an exception set") from interrupt
    return call


def test_guarded_reports_it_as_the_interrupt(capsys):
    code = guarded(_kernel_interrupted_by(Interrupted(signal.SIGTERM)), None)
    assert code == 143
    err = capsys.readouterr().err
    assert "interrupted by" in err and "partial outputs kept" in err


def test_a_system_error_of_its_own_is_not_mistaken_for_one():
    with pytest.raises(SystemError):
        guarded(_kernel_interrupted_by(ValueError("a real bug")), None)
    assert raised_by_signal(SystemError("no cause")) is None
    assert raised_by_signal(ValueError()) is None


def test_a_plugin_guard_lets_the_interrupt_through():
    with pytest.raises(KeyboardInterrupt):
        Simulation._call(None, "cpa", 3, 0.1, _kernel_interrupted_by(KeyboardInterrupt()))  # type: ignore[arg-type]
    with pytest.raises(PluginError):
        Simulation._call(None, "cpa", 3, 0.1, lambda: 1 / 0)  # type: ignore[arg-type]


def test_an_interrupt_further_down_the_chain_is_found():
    """While numba compiles a kernel (a cold cache), the interrupt may be the context of the
    error that the SystemError was raised from, not its direct cause."""
    inner = KeyboardInterrupt()
    middle = RuntimeError("compiling")
    middle.__context__ = inner
    outer = SystemError("returned a result with an exception set")
    outer.__cause__ = middle
    assert raised_by_signal(outer) is inner


def test_measures_watchers_let_the_interrupt_through():
    """`measure` runs each predictor as a watcher of one passive run; a signal landing in a
    watcher's kernel is the user stopping the run (exit 130 / 143), not that watcher failing
    (seen under load: SIGTERM during measure reported as "plug-in 'cpa (horizon 1 s)' failed",
    exit 1)."""
    from types import SimpleNamespace

    from collision_course.study.measure import FanOut
    watcher = SimpleNamespace(sensing=None, entry=SimpleNamespace(label="cpa"), horizon=1.0,
                              watch=_kernel_interrupted_by(KeyboardInterrupt()))
    obs = SimpleNamespace(visible=None, step=3, t=0.3)
    with pytest.raises(KeyboardInterrupt):
        FanOut([watcher]).predict(obs)  # type: ignore[list-item]
    watcher.watch = lambda _: 1 / 0
    with pytest.raises(PluginError, match="cpa"):
        FanOut([watcher]).predict(obs)  # type: ignore[list-item]


# A handler's exception lost on its way up. Found by test_ctrl_c_during_start_up_is_one_line
# failing once on a fresh clone (exit 0: the run went on to the end), then located by sending
# SIGINT at every 4 ms of a run's first 1.6 s: llvmlite's object-cache callback (ctypes prints
# "Exception ignored" and goes on) and pydantic-core building a validator (SchemaError).
# Each check runs in a process of its own, as the console script does.
_SWALLOWED_BY_A_C_CALLBACK = """
import ctypes, os, signal, sys
from collision_course.cli import common

def busy():
    os.kill(os.getpid(), signal.SIGINT)
    sum(range(10**6))                   # the handler raises in here, inside the callback

def work(args):
    with common.interruptible():
        ctypes.CFUNCTYPE(None)(busy)()
        {after}
        print("ran on")
    return 0

common.start_command(own_process=True)
sys.exit(common.guarded(work, None))
"""


@pytest.mark.parametrize("after", ["common.SignalCheck().on_step(None, None)", "pass"],
                         ids=["the step's check", "the command's end"])
def test_an_interrupt_a_c_callback_swallowed_still_stops_the_command(after):
    import subprocess
    import sys

    from conftest import ENV
    done = subprocess.run([sys.executable, "-c", _SWALLOWED_BY_A_C_CALLBACK.format(after=after)],
                          capture_output=True, text=True, env=ENV, timeout=60)
    assert done.returncode == 130, (done.returncode, done.stderr)
    assert done.stderr.strip() == "collision-course: interrupted by SIGINT; partial outputs kept"
    assert ("ran on" in done.stdout) == (after == "pass")


_WRAPPED_AT_START_UP = """
import os, signal, sys
from collision_course.cli import main as cli

def start_up(argv):                     # as pydantic-core does while it builds a validator
    try:
        os.kill(os.getpid(), signal.SIGINT)
        sum(range(10**6))
    except BaseException as exc:
        raise RuntimeError(f"Error building validator: {{type(exc).__name__}}") from None
    return 0

cli._main = start_up
sys.exit(cli.main({argv}))
"""


def test_an_interrupt_a_library_wrapped_during_start_up_is_one_line():
    import subprocess
    import sys

    from conftest import ENV
    done = subprocess.run([sys.executable, "-c", _WRAPPED_AT_START_UP.format(argv=None)],
                          capture_output=True, text=True, env=ENV, timeout=60)
    assert done.returncode == 130, (done.returncode, done.stderr)
    assert done.stderr.strip() == "collision-course: interrupted"
    # called from Python (a list of arguments), the process and its Ctrl-C are the caller's:
    # no handler of ours, nothing recorded, the library's error is the caller's to see
    done = subprocess.run([sys.executable, "-c", _WRAPPED_AT_START_UP.format(argv=["validate"])],
                          capture_output=True, text=True, env=ENV, timeout=60)
    assert done.returncode == 1 and "RuntimeError: Error building validator" in done.stderr


def test_a_signal_taken_in_one_command_does_not_touch_the_next(capsys):
    from collision_course.cli import common
    with pytest.raises(ValueError):     # a real error is not mistaken for an interrupt
        guarded(lambda _: (common._seen.append(signal.SIGINT), common._seen.clear(), int("x")), None)
    common._seen.append(signal.SIGTERM)
    assert guarded(lambda _: 0, None) == 143        # taken, its exception lost: the end says so
    assert guarded(lambda _: 0, None) == 0          # and the next command starts clean
