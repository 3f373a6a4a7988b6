"""Entry point: `collision-course SUBCOMMAND ...` (also `python -m collision_course`)."""
from __future__ import annotations

import argparse
import importlib
import os
import sys

from .common import closed_stdout, guarded, with_examples

# One module per subcommand, each with add_parser(subparsers).
COMMANDS = ["run", "validate", "view", "plot", "measure", "compare", "sweep", "scenarios", "schema"]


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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="collision-course",
                                     description="Multi-robot collision prediction and avoidance, "
                                                 "judged by pymunk's real contacts.",
                                     epilog="`collision-course COMMAND --help` shows each command's "
                                            "options and examples.")
    parser.add_argument("--version", action="version", version=f"collision-course {version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f"{__package__}.{name}").add_parser(sub)
        if not sub.choices[name].epilog and name in EXAMPLES:
            with_examples(sub.choices[name], *EXAMPLES[name])
    return parser


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        try:
            args = build_parser().parse_args(argv)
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
