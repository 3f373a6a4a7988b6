"""What every subcommand shares: user errors to exit 2, signals to a clean partial stop."""
from __future__ import annotations

import signal
import sys
from contextlib import contextmanager

from ..errors import PluginError, UserError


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


@contextmanager
def interruptible():
    """Turn SIGINT/SIGTERM into an `Interrupted` exception raised in the main loop."""
    def handler(signum, frame):
        raise Interrupted(signum)

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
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
        return int(fn(args) or 0)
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
