#!/usr/bin/env python3
"""Set up `.venv/` from nothing and run the demo or the tests.

Needs only python3: it creates (or reuses) `.venv/` at the repository root, installs the
project when pyproject.toml changed since the last install (the demo needs only the project;
the test job adds its test extras, about half of the install's time), then runs the
requested job. Both README commands go through here so that CI and a new user take the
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


def _wanted_stamp(extras: frozenset[str]) -> str:
    """What an install covers: this pyproject.toml, and which extras it installed."""
    digest = hashlib.sha256((ROOT / "pyproject.toml").read_bytes()).hexdigest()
    return " ".join([digest, *sorted(extras)])


def _installed() -> tuple[str, frozenset[str]]:
    if not STAMP.exists() or not (BIN / "collision-course").exists():
        return "", frozenset()
    digest, *extras = STAMP.read_text().split() or [""]
    return digest, frozenset(extras)


def ensure_venv(extras: frozenset[str] = frozenset()) -> None:
    """Install only when needed, so the second command of a session starts at once. Extras
    once installed are kept (a demo after the tests does not uninstall them)."""
    if not (BIN / "python").exists():
        print("dev: creating .venv/", flush=True)
        venv.EnvBuilder(with_pip=True).create(VENV)
    digest, have = _installed()
    current = _wanted_stamp(frozenset()).split()[0]
    if digest == current and extras <= have:
        return
    extras = extras | (have if digest == current else frozenset())
    what = f"[{','.join(sorted(extras))}]" if extras else ""
    print("dev: installing collision-course" + (" and its test tools" if "test" in extras else "")
          + " into .venv/", flush=True)
    pip = [str(BIN / "python"), "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run(pip + ["install", "--upgrade", "pip"], check=True)
    subprocess.run(pip + ["install", "-e", f"{ROOT}{what}"], check=True)
    STAMP.write_text(_wanted_stamp(extras))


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
    # setup prepares for both jobs, as CI and a developer expect of it
    ensure_venv(frozenset() if job == "demo" else frozenset({"test"}))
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
