"""Sweep specs: scenario files x seeds x a grid of dotted-path overrides, checked up front.

Every combination is one run. All of them are validated before the first one starts (each
scenario file, each dotted path, each value, against the full scenario schema and the
plug-ins' options), so a typo costs seconds instead of a failed overnight sweep. Errors are
the usual `ScenarioError`: the spec file, its line, the field (`grid.predictor.horizon`).
"""
from __future__ import annotations

import copy
import hashlib
import importlib
import itertools
import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Union

from pydantic import Field

from ..errors import ScenarioError
from ..registry import did_you_mean
from ..scenario.loader import line_of, load_scenario, read_yaml, scenario_from_data, validate_model
from ..scenario.schema import Strict
from ..scenario.shipped import resolve_scenario

Seed = Annotated[int, Field(strict=True, ge=0, le=2**63 - 1)]


class SweepSpec(Strict):
    scenarios: list[Annotated[str, Field(min_length=1)]] = Field(min_length=1)
    seeds: Union[Annotated[int, Field(strict=True, ge=1, le=1_000_000)], list[Seed], None] = None
    grid: dict[str, list[Any]] = {}
    plugins: list[str] = []      # modules to import first (custom predictors or policies)


@dataclass(frozen=True)
class Run:
    """One run: a validated scenario document and the parameters that made it."""

    index: int
    run_id: str
    scenario: str               # the path as the spec gives it
    seed: int
    params: dict[str, Any]      # dotted path -> value
    data: dict                  # the complete scenario document, ready for scenario_from_data


_STEP = re.compile(r"([^.\[\]]+)|\[(\d+|\*)\]")


def split_path(dotted: str) -> list[str | int]:
    """'robots[0].speed' -> ['robots', 0, 'speed']; '[*]' stays '*' (every element)."""
    parts: list[str | int] = []
    for name, index in _STEP.findall(dotted):
        parts.append(name if name else (index if index == "*" else int(index)))
    return parts


def set_path(doc: Any, parts: list, value: Any) -> list[str]:
    """Set `value` at `parts` in `doc` (in place); returns a problem description or []."""
    head, rest = parts[0], parts[1:]
    if head == "*":
        if not isinstance(doc, list):
            return ["'[*]' needs a list"]
        targets: list[int | str] = list(range(len(doc)))
    elif isinstance(head, int):
        if not isinstance(doc, list) or head >= len(doc):
            return [f"no element [{head}]" + (f" (there are {len(doc)})" if isinstance(doc, list) else "")]
        targets = [head]
    else:
        if not isinstance(doc, dict):
            return [f"{head!r}: the field above it is not a mapping"]
        if rest and head not in doc:
            return [f"unknown key {head!r}{did_you_mean(head, doc)}; expected one of: {', '.join(sorted(doc))}"]
        targets = [head]
    for key in targets:
        if rest:
            problem = set_path(doc[key], rest, value)
            if problem:
                return problem
        else:
            doc[key] = copy.deepcopy(value)
    return []


def _document(path: Path) -> dict:
    """The scenario as a complete plain document (defaults filled in), for overriding."""
    sc = load_scenario(path)
    return sc.model_dump(mode="python", exclude_none=True)


def _resolve(name: str, base: Path) -> Path:
    """Scenario paths are relative to the spec file's folder, else to the current folder;
    a bare name that is neither is a shipped example (as `run head_on` is)."""
    p = Path(name)
    if p.is_absolute():
        return p
    beside = base / p
    return beside if beside.exists() else Path(resolve_scenario(name))


def run_id(scenario: str, seed: int, params: dict) -> str:
    """A stable name for a run, so --resume recognises it whatever the order or worker count."""
    key = json.dumps([scenario, seed, params], sort_keys=True, default=str)
    return hashlib.sha1(key.encode()).hexdigest()[:12]


class Expander:
    """Turns a spec into its runs, validating every scenario x grid point once."""

    def __init__(self, spec: SweepSpec, src: str, node, base: Path):
        self.spec, self.src, self.node, self.base = spec, src, node, base

    def runs(self) -> list[Run]:
        names = list(self.spec.grid)
        combos = [dict(zip(names, values)) for values in itertools.product(*self.spec.grid.values())]
        out: list[Run] = []
        for k, name in enumerate(self.spec.scenarios):
            doc = self._load(k, name)
            for params in combos:
                data = self._apply(doc, name, params)
                for seed in self._seeds(data["seed"]):
                    one = dict(data, seed=seed)
                    out.append(Run(len(out), run_id(name, seed, params), name, seed, params, one))
        return out

    def _seeds(self, own: int) -> list[int]:
        s = self.spec.seeds
        if s is None:
            return [own]
        return list(range(s)) if isinstance(s, int) else list(s)

    def _load(self, k: int, name: str) -> dict:
        try:
            return _document(_resolve(name, self.base))
        except ScenarioError as exc:
            # the scenario's own message names its file (and line) already
            raise ScenarioError(self.src, f"scenarios[{k}]", str(exc),
                                line_of(self.node, ("scenarios", k))) from None

    def _apply(self, doc: dict, name: str, params: dict) -> dict:
        """The document with this grid point's values set. A plug-in's `kind` goes first and
        replaces its block as `run --avoidance` does (the old kind's options belong to the old
        plug-in); options set in the same grid point then go into the new block, and the two
        are validated together below."""
        from ..scenario.overrides import PLUGIN_BLOCKS, replace_kind

        data = copy.deepcopy(doc)
        kinds = {d: v for d, v in params.items()
                 if split_path(d)[1:] == ["kind"] and split_path(d)[0] in PLUGIN_BLOCKS}
        for dotted, value in kinds.items():
            data = replace_kind(data, str(split_path(dotted)[0]), value)
        for dotted, value in params.items():
            if dotted in kinds:
                continue
            where = ("grid", dotted)
            parts = split_path(dotted)
            problem = ["not a dotted path"] if not parts else set_path(data, parts, value)
            if problem:
                raise ScenarioError(self.src, f"grid.{dotted}", f"{problem[0]} (in {name})",
                                    line_of(self.node, where))
        if params:
            try:
                scenario_from_data(data, f"{name} with {params}")
            except ScenarioError as exc:
                bad = ", ".join(f"{k}={v!r}" for k, v in params.items())
                raise ScenarioError(self.src, f"grid ({bad})", f"{name}: {exc.path}: {exc.message}",
                                    line_of(self.node, ("grid",))) from None
        return data


def import_plugins(modules: list[str], src: str = "<spec>", node=None) -> None:
    """Import the spec's plug-in modules (here and in every worker) so their names resolve."""
    for k, name in enumerate(modules):
        try:
            importlib.import_module(name)
        except Exception as exc:  # any import failure is the user's to fix
            raise ScenarioError(src, f"plugins[{k}]", f"cannot import {name!r}: {exc}",
                                line_of(node, ("plugins", k))) from None


MAX_RUNS = 1_000_000       # a spec that expands beyond this is a typo, not a study


def _numbers_as_floats(v):
    if isinstance(v, bool):
        return v
    if isinstance(v, int):
        return float(v)
    if isinstance(v, list):
        return [_numbers_as_floats(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _numbers_as_floats(x) for k, x in v.items()}
    return v


def _duplicate(values: list) -> int | None:
    """Index of the first value equal to an earlier one (1 and 1.0 are equal; True and 1 not)."""
    seen = set()
    for k, v in enumerate(values):
        key = json.dumps(_numbers_as_floats(v), sort_keys=True, default=str)
        if key in seen:
            return k
        seen.add(key)
    return None


def _check_counts(spec: SweepSpec, src: str, node) -> None:
    """Duplicates would give two runs one run_id (and a table counting a run twice)."""
    for name, values in (("scenarios", spec.scenarios),
                         ("seeds", spec.seeds if isinstance(spec.seeds, list) else [])):
        k = _duplicate(values)
        if k is not None:
            raise ScenarioError(src, f"{name}[{k}]", f"{values[k]!r} is listed twice",
                                line_of(node, (name, k)))
    total = len(spec.scenarios) * (spec.seeds if isinstance(spec.seeds, int) else len(spec.seeds or [1]))
    for dotted, values in spec.grid.items():
        if not values:
            raise ScenarioError(src, f"grid.{dotted}", "expected a non-empty list of values",
                                line_of(node, ("grid", dotted)))
        k = _duplicate(values)
        if k is not None:
            raise ScenarioError(src, f"grid.{dotted}[{k}]", f"{values[k]!r} is listed twice",
                                line_of(node, ("grid", dotted, k)))
        total *= len(values)
    if total > MAX_RUNS:
        raise ScenarioError(src, "grid" if spec.grid else "seeds",
                            f"the spec expands to {total:,} runs, more than the {MAX_RUNS:,} allowed",
                            line_of(node, ("grid",) if spec.grid else ("seeds",)))


def load_spec(path: str | Path) -> tuple[SweepSpec, list[Run]]:
    """Read and validate a sweep spec and every run it implies; nothing runs yet."""
    data, node, src = read_yaml(path)
    if data is None or not isinstance(data, dict):
        raise ScenarioError(src, "", "expected a mapping with scenarios, seeds and grid")
    if "scenarios" not in data and {"world", "robots", "generate"} & set(data):
        raise ScenarioError(src, "", "this is a scenario file, not a sweep spec; run it with `collision-course "
                                     "run`, or list it under `scenarios:` in a spec (docs/sweeps.md)", line_of(node, ()))
    spec = validate_model(SweepSpec, data, src, node, lister=None)
    import_plugins(spec.plugins, src, node)
    _check_counts(spec, src, node)
    runs = Expander(spec, src, node, Path(path).resolve().parent).runs()
    return spec, runs
