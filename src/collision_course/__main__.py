"""`python -m collision_course ...` is the `collision-course` command (useful where the
console script is not on PATH, e.g. a venv that was not activated)."""
import sys

from .cli.main import main

sys.exit(main())
