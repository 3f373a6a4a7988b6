"""Entry point: `collision-course SUBCOMMAND ...` (also `python -m collision_course`)."""
from __future__ import annotations

import argparse
import difflib
import os
import re
import signal
import sys
import warnings

from .common import closed_stdout, guarded, signal_seen, start_command, with_examples

# One module per subcommand, each with add_parser(subparsers), in the order of --help.
COMMANDS = ["run", "validate", "view", "plot", "measure", "compare", "sweep", "scenarios", "schema"]


def subcommands() -> list:
    """The subcommand modules, imported here rather than at the top: they pull in numpy, numba
    and scipy, which main() must already be guarding against Ctrl-C (explicit imports, so
    every static reader sees them)."""
    from . import compare, measure, plot, run, scenarios, schema, sweep, validate, view
    return [run, validate, view, plot, measure, compare, sweep, scenarios, schema]


def version() -> str:
    """The installed distribution's version, what pip shows (the CLI does not import the
    package's facade, which sits above every layer)."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as dist_version
    try:
        return dist_version("collision-course")
    except PackageNotFoundError:        # a source tree on PYTHONPATH, never installed
        return "unknown (not installed)"


# for subcommands whose module does not end its own --help with examples
EXAMPLES = {"view": ("collision-course view head_on", "collision-course view intersection "
                     "--avoidance orca --paused")}


_NUMBER = re.compile(r"^-\d|^-\.\d")


class Parser(argparse.ArgumentParser):
    """argparse with "did you mean" for a mistyped flag, said with the usage of the
    subcommand it was meant for (argparse alone reports `--otu` as a missing `--out`, or
    `--avoidence` with the top-level usage)."""

    deepest: Parser | None = None       # the last (sub)parser that parsed: the command typed

    def parse_known_args(self, args=None, namespace=None):
        self._argv = list(sys.argv[1:] if args is None else args)
        Parser.deepest = self
        return super().parse_known_args(args, namespace)

    def unknown_flags(self, argv: list[str]) -> list[str]:
        """The words of `argv` that look like flags and are none of this parser's."""
        out = []
        for word in argv:
            if word == "--":
                break
            flag = word.split("=", 1)[0]
            if word.startswith("-") and len(word) > 1 and not _NUMBER.match(word) \
                    and flag not in self._option_string_actions \
                    and not any(o.startswith(flag) for o in self._option_string_actions if o.startswith("--")):
                out.append(flag)        # a prefix of one flag is argparse's abbreviation
        return out

    def error(self, message: str):
        unknown = self.unknown_flags(getattr(self, "_argv", []))
        if unknown and (message.startswith(("unrecognized arguments", "the following arguments are required"))):
            names = [o[2:] for o in self._option_string_actions if o.startswith("--")]
            hints = []
            for flag in unknown:        # compared without the dashes every flag shares
                near = difflib.get_close_matches(flag.lstrip("-"), names, n=1, cutoff=0.6)
                hints.append(f"{flag} (did you mean --{near[0]}?)" if near else flag)
            message = f"unknown option{'s' if len(hints) > 1 else ''} {', '.join(hints)}"
        super().error(message)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="collision-course",
                    description="Multi-robot collision prediction and avoidance, judged by pymunk's "
                                "real contacts.",
                    epilog="`collision-course COMMAND --help` shows each command's options and examples.")
    parser.add_argument("--version", action="version", version=f"collision-course {version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, module in zip(COMMANDS, subcommands()):
        module.add_parser(sub)
        if not sub.choices[name].epilog and name in EXAMPLES:
            with_examples(sub.choices[name], *EXAMPLES[name])
    return parser


def main(argv: list[str] | None = None) -> int:
    """The command; `argv` None means the process is ours (the console script, `python -m`).

    Ctrl-C is one line and exit 130 at every moment: during the imports of the subcommand
    (numba, scipy: a second or more before the subcommand's own handling is in place), and,
    for a process of our own, after the work is done while the interpreter shuts down (joining
    worker pools, flushing), where Python would print a traceback of its internals.
    """
    start_command(own_process=argv is None)
    try:
        try:
            code = _main(argv)
        except Exception:               # the start-up's imports: pydantic-core wraps an interrupt
            if signal_seen() is None:   # that lands while it builds a validator in SchemaError
                raise
            raise KeyboardInterrupt from None
    except KeyboardInterrupt:
        print("collision-course: interrupted", file=sys.stderr, flush=True)
        code = 130
    if argv is None:
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, _interrupted_at_exit)
    return code


def _interrupted_at_exit(signum, frame) -> None:
    """Every output is written and closed by now: say so and leave at once."""
    os.write(2, f"collision-course: interrupted by {signal.Signals(signum).name}\n".encode())
    os._exit(128 + signum)


def _one_line(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning the package raises for the user (a policy that cannot honour a drive, say) as
    the CLI's own one-line warning; anything else as Python shows it."""
    from .common import warn
    if issubclass(category, UserWarning) and str(filename).startswith(_PACKAGE_DIR):
        warn(str(message))
    else:
        _python_showwarning(message, category, filename, lineno, file, line)


_PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_python_showwarning = warnings.showwarning


def _main(argv: list[str] | None) -> int:
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    with warnings.catch_warnings():     # restored when the command returns (main() in a test)
        warnings.showwarning = _one_line
        return _command(argv)


def _command(argv: list[str] | None) -> int:
    try:
        try:
            parser = build_parser()
            args, extra = parser.parse_known_args(argv)
            if extra:                   # said by the subcommand, with its usage
                (Parser.deepest or parser).error(f"unrecognized arguments: {' '.join(extra)}")
        except SystemExit:
            sys.stdout.flush()          # `--help | head`: the pipe may be closed already
            raise
        code = guarded(args.func, args)
        sys.stdout.flush()              # a closed pipe is found here, not at interpreter exit
        return code
    except BrokenPipeError:
        return closed_stdout()


if __name__ == "__main__":
    sys.exit(main())
