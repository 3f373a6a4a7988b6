#!/usr/bin/env python3
"""Refresh the lock: the exact versions the test job and CI install (tools/lock/pythonX.Y.txt).

    python3 tools/lock.py            # resolve pyproject.toml's ranges afresh, write the lock
    python3 tools/lock.py --check    # only say whether every dependency is pinned

pyproject.toml keeps ranges, for users who install the package into their own environment;
the lock is a pip constraints file (`pip install -c LOCK -e .[test]`), the `pip freeze` of a
fresh install of every extra, so a clone tested today and one tested next year get the same
numpy, numba and pymunk (and so the same last bits: tests/test_golden.py). `tools/dev.py` uses
the lock of the running Python's minor version when there is one, and the ranges otherwise.
After refreshing, run `python3 tools/dev.py test`: the suite must pass on the new versions
before the lock is committed (and `tools/golden.py --write` if their bytes moved).
"""
from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LOCKS = ROOT / "tools" / "lock"
PROJECT = "collision-course"


def lock_path(version: tuple[int, int] | None = None) -> Path:
    major, minor = version or sys.version_info[:2]
    return LOCKS / f"python{major}.{minor}.txt"


def canonical(name: str) -> str:
    """PEP 503 name: lower case, runs of -_. as one dash."""
    return re.sub(r"[-_.]+", "-", name).lower()


def requirement_name(requirement: str) -> str:
    return canonical(re.split(r"[\s\[<>=!~;(]", requirement.strip(), maxsplit=1)[0])


def declared() -> dict[str, str]:
    """Every dependency pyproject.toml names (core and every extra), name -> requirement."""
    import tomllib  # Python 3.11+: refreshing and checking the lock need it, dev.py does not

    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = list(meta["dependencies"])
    for extra in meta.get("optional-dependencies", {}).values():
        reqs += extra
    return {requirement_name(r): r for r in reqs if requirement_name(r) != PROJECT}


def pinned(path: Path) -> dict[str, str]:
    """name -> version of a lock file's `name==version` lines."""
    pins = {}
    for line in path.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if "==" in line:
            name, version = line.split("==", 1)
            pins[canonical(name)] = version.strip()
    return pins


def extras() -> list[str]:
    import tomllib

    return sorted(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"].get("optional-dependencies", {}))


def refresh(path: Path) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        env = Path(tmp) / "venv"
        venv.EnvBuilder(with_pip=True).create(env)
        py = str(env / "bin" / "python")
        pip = [py, "-m", "pip", "--disable-pip-version-check", "-q"]
        subprocess.run(pip + ["install", "--upgrade", "pip"], check=True)
        subprocess.run(pip + ["install", f"{ROOT}[{','.join(extras())}]"], check=True)
        frozen = subprocess.run([py, "-m", "pip", "freeze", "--all"], check=True, capture_output=True,
                                text=True).stdout.splitlines()
    lines = sorted((line for line in frozen if "==" in line and requirement_name(line) not in (PROJECT, "pip")),
                   key=str.lower)
    major, minor = sys.version_info[:2]
    header = [f"# The versions `python3 tools/dev.py` installs on CPython {major}.{minor} (a pip constraints file).",
              f"# pip freeze of a fresh install of {PROJECT}[{','.join(extras())}]; refresh: python3 tools/lock.py",
              "# Linux x86-64 and arm64: every pin has wheels for both but pyrvo, which on arm64 builds",
              "# from its sdist (needs a C++ compiler)."]
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp_path = path.with_suffix(".tmp")
    tmp_path.write_text("\n".join(header + lines) + "\n")
    tmp_path.replace(path)
    print(f"wrote {path.relative_to(ROOT)}: {len(lines)} packages")


def missing(path: Path) -> list[str]:
    pins = pinned(path)
    return sorted(name for name in declared() if name not in pins)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     epilog="\n".join(__doc__.splitlines()[2:5]),
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--check", action="store_true", help="only check that every dependency is pinned")
    args = parser.parse_args(argv)
    path = lock_path()
    if not args.check:
        refresh(path)
    if not path.exists():
        print(f"lock: no {path.relative_to(ROOT)} (run python3 tools/lock.py)")
        return 1
    gaps = missing(path)
    if gaps:
        print(f"lock: {path.relative_to(ROOT)} pins none of: {', '.join(gaps)} (run python3 tools/lock.py)")
        return 1
    print(f"lock: every dependency of pyproject.toml is pinned in {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
