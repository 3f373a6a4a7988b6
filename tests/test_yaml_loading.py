"""Fast YAML loading (libyaml composer, direct construction) gives PyYAML's data and errors."""
from __future__ import annotations

import math

import pytest
import yaml

from collision_course.errors import ScenarioError
from collision_course.scenario import loader
from conftest import SCENARIOS

TRICKY = [
    "a: 1\nb: [1, 2.5, -3, +4, 1e9, 2E-3, 1_000, 010, 0x1F, 0o17, 1:30, .inf, -.Inf, .nan]\n",
    "base: &b {x: 1, y: [1, 2]}\nother: *b\nmerged: {<<: *b, z: 3}\n",
    "t: 2001-12-14\nyes_: yes\nno_: Off\nnull_: ~\nempty:\nq: '1.5'\ns: \"x\\ty\"\n",
    "s: !!set {a, b}\no: !!omap [{a: 1}, {b: 2}]\nf: !!float 3\ni: !!str 3\n",
    "dup: 1\ndup: 2\n",
    "- 1\n- [2, [3, {4: 5}]]\n- {true: false, 1.5: x}\n",
    "",
    "just a string\n",
    "x: 1__0\ny: 190:20:30.15\nz: -0\nw: 00\n",
]


def _same(a, b):
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    if isinstance(a, dict):
        return type(b) is dict and list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return type(b) is list and len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return type(a) is type(b) and a == b


@pytest.mark.parametrize("text", TRICKY)
def test_fast_construction_is_pyyamls(text):
    want = yaml.load(text, Loader=loader.PySafeLoader)
    got, _, _ = loader.parse_yaml_text(text, "t.yaml")
    assert _same(want, got), (want, got)


def test_shipped_scenarios_read_the_same_with_and_without_libyaml(monkeypatch):
    files = sorted(SCENARIOS.glob("*.yaml"))
    fast = [loader.read_yaml(f)[0] for f in files]
    monkeypatch.setattr(loader, "SafeLoader", loader.PySafeLoader)
    slow = [loader.read_yaml(f)[0] for f in files]
    assert len(files) > 5 and all(_same(a, b) for a, b in zip(slow, fast))


BAD = [
    ("a: 1\nb: [1, 2\nc: 3\n", None),
    ("a: 1\n  b: 2\n", None),
    ("robots:\n  - id: a\n    x: !!python/object:os.system ls\n", "tag not allowed"),
    ("a: *nothing\n", None),
    ("a: 'open\n", None),
    ("a: 1\n---\nb: 2\n", None),
    ("a: 0\n? [1, 2]\n: complex\n", "unhashable"),
]


@pytest.mark.parametrize("text, phrase", BAD)
def test_malformed_yaml_is_reported_on_the_same_line_without_libyaml(monkeypatch, text, phrase):
    with pytest.raises(ScenarioError) as fast:
        loader.parse_yaml_text(text, "t.yaml")
    monkeypatch.setattr(loader, "SafeLoader", loader.PySafeLoader)
    with pytest.raises(ScenarioError) as slow:
        loader.parse_yaml_text(text, "t.yaml")
    assert fast.value.line == slow.value.line and fast.value.line is not None
    assert str(fast.value).startswith("t.yaml:")
    if phrase:
        assert phrase in str(fast.value) and phrase in str(slow.value)


def test_parsing_leaves_the_garbage_collector_as_it_was():
    import gc
    assert gc.isenabled()
    loader.parse_yaml_text("a: [1, 2]\n", "t.yaml")
    assert gc.isenabled()
    gc.disable()
    try:
        loader.parse_yaml_text("a: [1, 2]\n", "t.yaml")
        assert not gc.isenabled()
    finally:
        gc.enable()
