"""Every bad-input class: exit status 2, one message with file, field path and expectation."""
from __future__ import annotations

import subprocess
import sys

import pytest
import yaml

from conftest import BASE, scenario_dict, write_yaml


def robot(**kw):
    r = {"id": "a", "position": [0, 0], "heading": 0, "speed": 1.0, "radius": 0.2}
    r.update(kw)
    return r


def with_robot(**kw):
    return scenario_dict(robots=[robot(**kw)])


def without(path):
    doc = scenario_dict()
    *head, last = path
    node = doc
    for p in head:
        node = node[p]
    del node[last]
    return doc


CASES = [
    # (name, document or raw text, expected substrings in the message)
    ("empty", "", ["empty"]),
    ("not a mapping", "- 1\n- 2\n", ["mapping", "list"]),
    ("malformed", "name: x\nworld: {bounds: [0, 0\n", ["s.yaml:3", "malformed YAML"]),
    ("unknown key", with_robot(radus=0.3), ["robots[0].radus", "did you mean 'radius'"]),
    ("unknown top key", scenario_dict(wrld=1), ["wrld", "did you mean 'world'"]),
    ("missing name", without(["name"]), ["name", "required"]),
    ("missing dt", without(["world", "dt"]), ["world.dt", "required"]),
    ("missing radius", {**scenario_dict(), "robots": [{k: v for k, v in robot().items() if k != "radius"}]},
     ["robots[0].radius", "required"]),
    ("three-number position", with_robot(position=[0, 0, 1]), ["robots[0].position", "expected 2 items"]),
    ("robots as mapping", scenario_dict(robots={"a": robot()}), ["robots", "expected a list"]),
    ("string heading", with_robot(heading="north"), ["robots[0].heading", "number"]),
    ("bool speed", with_robot(speed=True), ["robots[0].speed"]),
    ("nan radius", "name: x\nworld: {bounds: [-5,-5,5,5], dt: 0.1, duration: 2}\nrobots:\n"
                   "  - {id: a, position: [0, 0], heading: 0, speed: 1, radius: .nan}\n",
     ["s.yaml:4", "robots[0].radius", "finite"]),
    ("inf position", with_robot(position=[float("inf"), 0]), ["robots[0].position[0]", "finite"]),
    ("zero radius", with_robot(radius=0), ["robots[0].radius", "greater than 0"]),
    ("negative dt", scenario_dict(world={**BASE["world"], "dt": -0.1}), ["world.dt", "greater than 0"]),
    ("zero duration", scenario_dict(world={**BASE["world"], "duration": 0}), ["world.duration", "greater than 0"]),
    ("zero horizon", scenario_dict(predictor={"kind": "cpa", "horizon": 0}), ["predictor.horizon", "greater than 0"]),
    ("inverted bounds", scenario_dict(world={**BASE["world"], "bounds": [5, 5, -5, -5]}),
     ["world.bounds", "xmin < xmax"]),
    ("duplicate ids", scenario_dict(robots=[robot(), robot(position=[3, 3])]), ["robots[1].id", "duplicate"]),
    ("overlap at start", scenario_dict(robots=[robot(), robot(id="b", position=[0.3, 0])]),
     ["robots[1].position", "overlaps"]),
    ("outside bounds", with_robot(position=[9.95, 0]), ["robots[0].position", "not inside"]),
    ("goal outside", with_robot(goal=[50, 0]), ["robots[0].goal", "outside"]),
    ("unknown predictor", scenario_dict(predictor={"kind": "lso"}), ["predictor.kind", "did you mean 'los'"]),
    ("unknown policy", scenario_dict(avoidance={"kind": "priorty"}), ["avoidance.kind", "did you mean 'priority'"]),
    ("unknown plug-in option", scenario_dict(avoidance={"kind": "priority", "factr": 0.5}),
     ["avoidance.factr", "did you mean 'factor'"]),
    ("bad plug-in option", scenario_dict(avoidance={"kind": "priority", "factor": 2}), ["avoidance.factor", "less than 1"]),
    ("reserved id", with_robot(id="wall"), ["robots[0].id", "reserved"]),
    ("python tag", "name: !!python/object/apply:os.system ['echo PWNED']\n", ["tag not allowed"]),
]


@pytest.mark.parametrize("name,doc,expected", CASES, ids=[c[0] for c in CASES])
def test_bad_input_exits_2_with_field_path(tmp_path, cli, name, doc, expected):
    path = write_yaml(tmp_path, doc)
    for command in ("validate", "run"):
        args = [command, path] + (["--out", tmp_path / "out"] if command == "run" else [])
        code, out, err = cli(*args)
        assert code == 2, err
        assert str(path) in err
        for text in expected:
            assert text in err, (text, err)
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out" / "events.jsonl").exists()


def test_directory_and_missing_file_are_refused(tmp_path, cli):
    code, _, err = cli("validate", tmp_path)
    assert code == 2 and "directory" in err
    code, _, err = cli("validate", tmp_path / "nope.yaml")
    assert code == 2 and "cannot read" in err


def test_tag_is_never_executed(tmp_path):
    marker = tmp_path / "pwned"
    path = write_yaml(tmp_path, f"name: !!python/object/apply:os.system ['touch {marker}']\n")
    proc = subprocess.run([sys.executable, "-m", "collision_course.cli.main", "validate", str(path)],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert not marker.exists()


def test_valid_scenario_validates(tmp_path, cli):
    code, out, err = cli("validate", write_yaml(tmp_path, scenario_dict()))
    assert code == 0 and "ok" in out


def test_message_lines_point_into_the_file(tmp_path, cli):
    text = yaml.safe_dump(with_robot(radius=-1), sort_keys=False)
    path = write_yaml(tmp_path, text)
    code, _, err = cli("validate", path)
    line = next(k for k, l in enumerate(text.splitlines(), 1) if "radius: -1" in l)
    assert f"s.yaml:{line}:" in err
