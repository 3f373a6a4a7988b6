#!/usr/bin/env python3
"""Set up `.venv/` from nothing and run the demo or the tests.

Needs only python3: it creates (or reuses) `.venv/` at the repository root, installs the
project when pyproject.toml or the lock changed since the last install (the demo needs only
the project; the test job adds its test extras, about half of the install's time), then runs
the requested job. Versions come from the lock of the running Python (tools/lock/, refreshed
by tools/lock.py), so every clone tests the same ones. Both README commands go through here so
that CI and a new user take the same path.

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
sys.path.insert(0, str(ROOT / "tools"))
from lock import lock_path  # noqa: E402

VENV = ROOT / ".venv"
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")
STAMP = VENV / ".collision-course-stamp"

DEMO = ["run", "scenarios/thesis_two_robots.yaml", "--out", "out/demo", "--force",
        "--gif", "out/demo/run.gif", "--plots"]


def _wanted_stamp(extras: frozenset[str]) -> str:
    """What an install covers: this pyproject.toml and lock, and which extras it installed."""
    lock = lock_path()
    digest = hashlib.sha256((ROOT / "pyproject.toml").read_bytes()
                            + (lock.read_bytes() if lock.exists() else b"")).hexdigest()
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
    lock = lock_path()
    if lock.exists():
        pinned = ["-c", str(lock)]
    else:
        pinned = []
        print(f"dev: no lock for this Python ({lock.relative_to(ROOT)}): installing from pyproject.toml's "
              "ranges, so versions may differ from CI's", flush=True)
    subprocess.run(pip + ["install", "--upgrade", "pip"], check=True)
    subprocess.run(pip + ["install", *pinned, "-e", f"{ROOT}{what}"], check=True)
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
    ("ruff", ["-m", "ruff", "check", "src", "tests", "tools", "examples"]),
    ("mypy", ["-m", "mypy"]),                        # files and options: pyproject.toml [tool.mypy]
    ("lock", ["tools/lock.py", "--check"]),          # every dependency pinned
]
# The numerics-sensitive tests again with every SIMD target numpy dispatches to switched off
# (NPY_DISABLE_CPU_FEATURES), as on a CPU without AVX2 or AVX-512: the golden records must
# hold there too, byte hashes skipped.
BASELINE_CPU_TESTS = ["tests/test_golden.py", "tests/test_neighbour_kernel.py", "tests/test_cpa_kernel.py"]


def dispatched_simd() -> str:
    """The SIMD targets above numpy's baseline that this numpy dispatches to, space-separated."""
    code = ("try:\n from numpy._core._multiarray_umath import __cpu_dispatch__ as d\n"
            "except ImportError:\n from numpy.core._multiarray_umath import __cpu_dispatch__ as d\n"
            "print(' '.join(d))")
    return subprocess.run([str(BIN / "python"), "-c", code], capture_output=True, text=True,
                          check=True).stdout.strip()


def run_checks(env: dict, pytest_args: list[str]) -> int:
    for name, args in CHECKS:
        print(f"dev: {name}", flush=True)
        code = subprocess.run([str(BIN / "python"), *args], cwd=ROOT, env=env).returncode
        if code:
            print(f"dev: {name} failed (exit {code}); fix the lines above, then run the tests again",
                  flush=True)
            return code
    print("dev: pytest", flush=True)
    code = subprocess.run([str(BIN / "python"), "-m", "pytest", "-n", "2", *pytest_args], cwd=ROOT, env=env).returncode
    if code or pytest_args:           # a chosen subset is the developer's: no second pass
        return code
    features = dispatched_simd()
    print(f"dev: pytest at numpy's baseline CPU (NPY_DISABLE_CPU_FEATURES={features!r})", flush=True)
    return subprocess.run([str(BIN / "python"), "-m", "pytest", "-n", "2", *BASELINE_CPU_TESTS], cwd=ROOT,
                          env=dict(env, NPY_DISABLE_CPU_FEATURES=features)).returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
