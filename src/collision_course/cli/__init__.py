"""Command-line interface: one module per subcommand, listed in `main.COMMANDS`.

Owns argument parsing, one-line errors with exit status 2 (`common`), interrupt handling and
process-wide choices a library must not make (the gc freeze during runs). A new subcommand is
one module here with `add_parser(sub)` and `run(args)`, and one line in `main.COMMANDS`.

May import every other part of the package: it is the top layer. Heavy modules (render,
matplotlib, dask) are imported inside the subcommand that needs them, so `validate` starts fast.
"""
