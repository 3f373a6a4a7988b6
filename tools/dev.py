#!/usr/bin/env python3
"""Set up `.venv/` from nothing and run the demo or the tests.

Needs only python3: it creates (or reuses) `.venv/` at the repository root, installs the
project with its test extras when pyproject.toml changed since the last install, then runs
the requested job. Both README commands go through here so that CI and a new user take the
same path.

    python3 tools/dev.py demo   # thesis scenario headless -> out/demo (GIF, metrics, plots)
    python3 tools/dev.py test   # ruff, mypy, then the whole test suite (stops at the first failure)
"""
from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / ".venv"
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")
STAMP = VENV / ".collision-course-stamp"

DEMO = ["run", "scenarios/thesis_two_robots.yaml", "--out", "out/demo", "--force",
        "--gif", "out/demo/run.gif", "--plots"]


def _wanted_stamp() -> str:
    return hashlib.sha256((ROOT / "pyproject.toml").read_bytes()).hexdigest()


def ensure_venv() -> None:
    """Install only when needed, so the second command of a session starts at once."""
    if not (BIN / "python").exists():
        print("dev: creating .venv/", flush=True)
        venv.EnvBuilder(with_pip=True).create(VENV)
    if STAMP.exists() and STAMP.read_text() == _wanted_stamp() and (BIN / "collision-course").exists():
        return
    print("dev: installing collision-course and its test tools into .venv/", flush=True)
    pip = [str(BIN / "python"), "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run(pip + ["install", "--upgrade", "pip"], check=True)
    subprocess.run(pip + ["install", "-e", f"{ROOT}[test]"], check=True)
    STAMP.write_text(_wanted_stamp())


def main(argv: list[str]) -> int:
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 epilog="\n\n".join(__doc__.split("\n\n")[1:]),
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("job", choices=["setup", "demo", "test"],
                    help="setup: only the venv; demo: the thesis run; test: the suite")
    ap.add_argument("rest", nargs=argparse.REMAINDER,
                    help="passed on to `collision-course run` (demo) or pytest (test)")
    args = ap.parse_args(argv)
    job, argv = args.job, [args.job, *args.rest]
    ensure_venv()
    env = dict(os.environ, SDL_VIDEODRIVER="dummy", PYGAME_HIDE_SUPPORT_PROMPT="1", MPLBACKEND="Agg")
    if job == "setup":
        return 0
    if job == "demo":
        return subprocess.run([str(BIN / "collision-course"), *DEMO, *argv[1:]], cwd=ROOT, env=env).returncode
    return run_checks(env, argv[1:])


# The test job, fastest first: each stops the job on failure, so a lint slip is reported in
# seconds instead of after the whole suite.
CHECKS = [
    ("ruff", ["-m", "ruff", "check", "src", "tests", "tools"]),
    ("mypy", ["-m", "mypy"]),                        # files and options: pyproject.toml [tool.mypy]
]


def run_checks(env: dict, pytest_args: list[str]) -> int:
    for name, args in CHECKS:
        print(f"dev: {name}", flush=True)
        code = subprocess.run([str(BIN / "python"), *args], cwd=ROOT, env=env).returncode
        if code:
            print(f"dev: {name} failed (exit {code}); fix the lines above, then run the tests again",
                  flush=True)
            return code
    print("dev: pytest", flush=True)
    return subprocess.run([str(BIN / "python"), "-m", "pytest", "-n", "2", *pytest_args], cwd=ROOT, env=env).returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
