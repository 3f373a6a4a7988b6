"""The lock (tools/lock/pythonX.Y.txt) pins every dependency pyproject.toml names, inside its range."""
from __future__ import annotations

import sys

import pytest
from packaging.requirements import Requirement

from conftest import ROOT

sys.path.insert(0, str(ROOT / "tools"))
import lock  # noqa: E402

LOCK = lock.lock_path()
pytestmark = pytest.mark.skipif(not LOCK.exists(), reason=f"no lock for Python {sys.version_info[0]}.{sys.version_info[1]}")


def test_every_dependency_is_pinned():
    assert lock.missing(LOCK) == [], "run python3 tools/lock.py"


def test_every_pin_is_inside_pyproject_range():
    pins = lock.pinned(LOCK)
    outside = [f"{name}=={pins[name]} against {req}" for name, req in lock.declared().items()
               if pins.get(name) and not Requirement(req.split("#")[0]).specifier.contains(pins[name], prereleases=True)]
    assert outside == []


def test_a_missing_pin_is_named(tmp_path):
    lines = [line for line in LOCK.read_text().splitlines() if not line.lower().startswith("numpy==")]
    partial = tmp_path / "lock.txt"
    partial.write_text("\n".join(lines))
    assert lock.missing(partial) == ["numpy"]
    assert lock.requirement_name("dask[distributed]>=2024.1") == "dask"
    assert lock.requirement_name("PyYAML >= 6") == "pyyaml"
