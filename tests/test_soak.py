"""A short soak: the simulation with its file writers does not grow in memory."""
from __future__ import annotations

import subprocess
import sys

from conftest import ROOT


def test_short_soak_is_flat():
    res = subprocess.run([sys.executable, str(ROOT / "tools" / "soak.py"), "--robots", "100",
                          "--steps", "3000", "--no-extensions", "--tolerance-mb", "3"],
                         capture_output=True, text=True, timeout=240)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "growth" in res.stdout and "contacts" in res.stdout
