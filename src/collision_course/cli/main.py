"""Entry point: `collision-course SUBCOMMAND ...`."""
from __future__ import annotations

import argparse
import importlib
import os
import sys

from .common import guarded

# One module per subcommand, each with add_parser(subparsers).
COMMANDS = ["run", "validate", "view", "plot", "measure", "compare", "sweep"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="collision-course",
                                     description="Multi-robot collision prediction and avoidance, "
                                                 "judged by pymunk's real contacts.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f"{__package__}.{name}").add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    args = build_parser().parse_args(argv)
    return guarded(args.func, args)


if __name__ == "__main__":
    sys.exit(main())
