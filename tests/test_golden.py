"""Every shipped scenario gives the stored events and trajectory, byte for byte.

A refactor must not move these; a fix that does updates tests/data/golden.json with
`python tools/golden.py --write` in the commit that names it.
"""
from __future__ import annotations

import json
import sys

import pytest

from conftest import ROOT, SCENARIOS

sys.path.insert(0, str(ROOT / "tools"))
import golden  # noqa: E402

STORED = json.loads(golden.STORE.read_text())


@pytest.mark.parametrize("name", sorted(p.stem for p in SCENARIOS.glob("*.yaml")))
def test_shipped_scenario_is_byte_identical(tmp_path, name):
    assert name in STORED, f"{name} has no stored fingerprint: run tools/golden.py --write"
    assert golden.fingerprint(SCENARIOS / f"{name}.yaml", tmp_path / name) == STORED[name]
