"""Command-line interface: one module per subcommand, listed in `main.COMMANDS`.

Owns argument parsing, one-line errors with exit status 2 (`common`), interrupt handling and
process-wide choices a library must not make (the gc freeze during runs). A new subcommand is
one module here with `add_parser(sub)` and `run(args)`, and one line in `main.COMMANDS`.

May import every other part of the package: it is the top layer. Heavy modules (render,
matplotlib, dask) are imported inside the subcommand that needs them, so `validate` starts fast.
"""
import sys


def _is_the_command() -> bool:
    """Whether this process is `collision-course` (the console script or `python -m`), as
    opposed to a program or test that imports the CLI: only then may it set process-wide hooks."""
    path = (sys.argv or [""])[0].replace("\\", "/")
    name = path.rsplit("/", 1)[-1]
    return name in ("collision-course", "collision-course.exe") or path.endswith("collision_course/__main__.py")


def _interrupted(exc_type, exc, tb, _previous=sys.excepthook) -> None:
    """Ctrl-C before `main()` runs (while this package's own modules load) is one line too."""
    if issubclass(exc_type, KeyboardInterrupt):
        sys.stderr.write("collision-course: interrupted\n")
        return
    _previous(exc_type, exc, tb)


if _is_the_command() and sys.excepthook is sys.__excepthook__:
    sys.excepthook = _interrupted
