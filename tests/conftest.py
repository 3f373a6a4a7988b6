"""Shared test helpers: scenario dicts built in code, and the CLI run in-process."""
from __future__ import annotations

import copy
import os
from pathlib import Path

import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"

BASE = {
    "name": "test",
    "seed": 0,
    "world": {"bounds": [-10, -10, 10, 10], "dt": 0.1, "duration": 5.0},
    "robots": [
        {"id": "a", "position": [-3.0, 0.0], "heading": 0, "speed": 1.0, "radius": 0.2},
        {"id": "b", "position": [3.0, 0.0], "heading": 180, "speed": 1.0, "radius": 0.2},
    ],
    "predictor": {"kind": "cpa", "horizon": 3.0},
    "avoidance": {"kind": "none"},
}


def scenario_dict(**changes) -> dict:
    """A valid two-robot head-on scenario, with top-level keys replaced by `changes`."""
    doc = copy.deepcopy(BASE)
    doc.update(copy.deepcopy(changes))
    return doc


def make(doc: dict):
    from collision_course.scenario import scenario_from_data
    return scenario_from_data(doc, "<test>")


@pytest.fixture
def cli(capsys):
    """Run the CLI in-process; returns (exit code, stdout, stderr)."""
    from collision_course.cli.main import main

    def run(*argv):
        code = main([str(a) for a in argv])
        out = capsys.readouterr()
        return code, out.out, out.err
    return run


def finite(obj) -> bool:
    """No NaN or inf anywhere in a JSON-like value."""
    import math
    if isinstance(obj, float):
        return math.isfinite(obj)
    if isinstance(obj, dict):
        return all(finite(v) for v in obj.values())
    if isinstance(obj, list):
        return all(finite(v) for v in obj)
    return True


# a subprocess of the CLI as CI runs it: no display, no pygame banner, no matplotlib window
ENV = dict(os.environ, SDL_VIDEODRIVER="dummy", PYGAME_HIDE_SUPPORT_PROMPT="1", MPLBACKEND="Agg")


def one_error_line(err: str) -> str:
    """A user error as the CLI must say it: one line, prefixed, no traceback."""
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert lines[0].startswith("collision-course: error: ")
    return lines[0]


def write_yaml(tmp_path: Path, doc, name: str = "s.yaml") -> Path:
    import yaml
    path = tmp_path / name
    path.write_text(doc if isinstance(doc, str) else yaml.safe_dump(doc, sort_keys=False))
    return path
