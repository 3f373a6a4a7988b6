"""Read a scenario file into a validated `Scenario`, or fail with one precise message.

Every failure becomes a `ScenarioError` naming the file, the line where we can find it, the
field path (`robots[2].radius`) and what was expected. YAML is read with the safe loader only,
so a tag that would construct a Python object is an error and is never executed.
"""
from __future__ import annotations

import gc
import math
import re
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from ..errors import ScenarioError
from ..registry import POLICIES, PREDICTORS, UnknownName, did_you_mean
from .pairs import problem as pair_problem
from .schema import FieldProblem, PluginSpec, Scenario

MAX_BYTES = 50 * 1024 * 1024


_FLOAT_E = re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$")


class PySafeLoader(yaml.SafeLoader):
    """PyYAML's safe loader, also reading `1e9` and `2E-3` as numbers (YAML 1.1 wants a dot,
    which surprises everyone who writes scientific notation)."""


PySafeLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_E, list("-+0123456789"))

if getattr(yaml, "__with_libyaml__", False):
    class CSafeLoader(yaml.CSafeLoader):
        """The same safe loader on libyaml's parser and composer (C, so a file of thousands of
        robots loads at once); implicit tags still resolve in Python, so the float rule above
        applies."""

    CSafeLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_E, list("-+0123456789"))
    SafeLoader: type = CSafeLoader
else:                         # pyyaml built without libyaml: same results, pure Python
    SafeLoader = PySafeLoader


def format_path(loc: tuple) -> str:
    """('robots', 2, 'radius') -> robots[2].radius; odd keys are quoted so a message stays one line."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif isinstance(part, str) and part.isidentifier():
            out += ("." if out else "") + part
        else:
            out += f"[{str(part)!r}]"
    return out


def read_yaml(path: str | Path) -> tuple[Any, yaml.Node | None, str]:
    """Parse a YAML file safely; returns the data, its node tree (for line numbers) and the name."""
    src = str(path)
    p = Path(path)
    if p.is_dir():
        raise ScenarioError(src, "", "is a directory, expected a YAML file")
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise ScenarioError(src, "", f"cannot read: {exc.strerror or exc}") from None
    if len(raw) > MAX_BYTES:
        raise ScenarioError(src, "", f"file is {len(raw)} bytes, more than the {MAX_BYTES} allowed")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(src, "", f"not UTF-8 text (byte {exc.start}), expected a YAML file") from None
    return parse_yaml_text(text, src)


@contextmanager
def gc_paused():
    """No cyclic garbage collection while a document's hundreds of thousands of acyclic
    nodes and values are allocated: the collector would rescan them again and again, most
    of a large file's parsing time."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def parse_yaml_text(text: str, src: str) -> tuple[Any, yaml.Node | None, str]:
    try:
        with gc_paused():
            loader = SafeLoader(text)
            try:                      # compose once, construct the data from that node tree
                node = loader.get_single_node()
                data = construct(loader, node) if node is not None else None
            finally:
                loader.dispose()
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark else None
        what = " ".join(str(exc.problem or exc.context or "malformed YAML").split())
        if "could not determine a constructor" in str(exc):
            what = f"tag not allowed (safe loading only): {what}"
        raise ScenarioError(src, "", f"malformed YAML: {what}", line) from None
    except yaml.YAMLError as exc:
        problem = getattr(exc, "reason", None) or " ".join(str(exc).split())
        raise ScenarioError(src, "", f"not valid YAML text: {problem}") from None
    except RecursionError:
        raise ScenarioError(src, "", "YAML nested too deeply") from None
    return data, node, src


_STR, _INT, _FLOAT = "tag:yaml.org,2002:str", "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"
_BOOL, _NULL = "tag:yaml.org,2002:bool", "tag:yaml.org,2002:null"
_MAP, _SEQ = "tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"
_DECIMAL = re.compile(r"[-+]?(?:0|[1-9][0-9]*)\Z")


class _Unusual(Exception):
    """A node the fast path leaves to PyYAML's own constructor (aliases, merge keys, tags)."""


def construct(loader, node: yaml.Node) -> Any:
    """The document's data, as loader.construct_document(node) would build it.

    Why not just that: PyYAML's constructor is generic (a generator per container, a
    dispatch per node), the bulk of loading a large file (docs/performance.md). Scenario files are
    plain maps, lists, strings and numbers, built here directly; anything else (an alias,
    a merge key, another tag, an int that is not plain decimal) falls back to PyYAML so the
    result, and every error, is exactly PyYAML's.
    """
    seen: set[int] = set()

    def build(n):
        if id(n) in seen:                      # an alias: shared or recursive objects
            raise _Unusual
        seen.add(id(n))
        tag = n.tag
        if isinstance(n, yaml.ScalarNode):
            v = n.value
            if tag == _STR:
                return v
            if tag == _FLOAT:
                try:
                    return float(v)            # '.inf', '1:30' and the like fall back
                except ValueError:
                    return loader.construct_yaml_float(n)
            if tag == _INT:
                return int(v) if _DECIMAL.match(v) else loader.construct_yaml_int(n)
            if tag == _BOOL:
                return loader.construct_yaml_bool(n)
            if tag == _NULL:
                return None
            raise _Unusual
        if isinstance(n, yaml.SequenceNode) and tag == _SEQ:
            return [build(c) for c in n.value]
        if isinstance(n, yaml.MappingNode) and tag == _MAP:
            out = {}
            for k, v in n.value:
                if not isinstance(k, yaml.ScalarNode) or k.tag not in (_STR, _INT, _FLOAT, _BOOL, _NULL):
                    raise _Unusual                 # merge keys '<<', '=' keys, complex keys
                out[build(k)] = build(v)
            return out
        raise _Unusual

    try:
        return build(node)
    except _Unusual:
        return loader.construct_document(node)


def line_of(node: yaml.Node | None, loc: tuple) -> int | None:
    """Best-effort line of the element at `loc`, for messages a user can jump to."""
    best = node.start_mark.line + 1 if node is not None else None
    for part in loc:
        if isinstance(node, yaml.MappingNode):
            node = next((v for k, v in node.value if getattr(k, "value", None) == part), None)
        elif isinstance(node, yaml.SequenceNode) and isinstance(part, int) and part < len(node.value):
            node = node.value[part]
        else:
            node = None
        if node is None:
            break
        best = node.start_mark.line + 1
    return best


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _describe(err: dict, model: type[BaseModel] | None, data: Any) -> str:
    kind, loc = err["type"], err["loc"]
    if kind == "missing":
        return "required field is missing"
    if kind == "extra_forbidden":
        allowed = _allowed_keys(model, loc[:-1], data)
        hint = did_you_mean(loc[-1], allowed)
        if not allowed:
            return f"unknown key {loc[-1]!r}: this block takes no options"
        return f"unknown key {loc[-1]!r}{hint}; expected one of: {', '.join(sorted(allowed))}"
    msg = err["msg"].removeprefix("Value error, ")
    value = err.get("input")
    if isinstance(value, float) and not math.isfinite(value):
        return f"expected a finite number, got {value}"
    if kind in ("model_type", "dict_type"):
        return f"expected a mapping, got {type(value).__name__} {_short(value)}"
    if kind == "list_type":
        return f"expected a list, got {type(value).__name__} {_short(value)}"
    if kind in ("too_long", "too_short", "tuple_type"):
        return _shape_message(err, value)
    if kind in ("bounds", "wall"):          # our own messages already say what came
        return msg
    return f"{msg[0].lower()}{msg[1:]}, got {_short(value)}"


def _shape_message(err: dict, value: Any) -> str:
    ctx = err.get("ctx") or {}
    lo, hi = ctx.get("min_length"), ctx.get("max_length")
    want = _items(hi) if lo == hi or lo is None and err["type"] == "too_long" else None
    if want is None:
        want = f"at least {_items(lo)}" if err["type"] == "too_short" else f"at most {_items(hi)}"
    if err["type"] == "tuple_type":
        want = "a list of numbers"
    if isinstance(value, (list, tuple)):
        got = "an empty list" if not value else f"{_items(len(value))} {_short(value)}"
    else:
        got = _short(value)
    return f"expected {want}, got {got}"


def _items(n) -> str:
    return f"{n} item" if n == 1 else f"{n} items"


def _allowed_keys(model: type[BaseModel] | None, loc: tuple, data: Any) -> list[str]:
    """The field names of the sub-model at `loc`, for 'did you mean'."""
    sub = model
    for part in loc:
        if sub is None or isinstance(part, int):
            continue
        field = sub.model_fields.get(part)
        sub = _model_in(field.annotation) if field else None
    return sorted(sub.model_fields) if sub else []


def _model_in(annotation) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in getattr(annotation, "__args__", ()) or ():
        found = _model_in(arg)
        if found:
            return found
    return None


def validate_model(model: type[BaseModel], data: Any, src: str, node=None, prefix: tuple = (),
                   lister: str | None = "`collision-course validate` lists them") -> Any:
    """Validate `data` against `model`; the first problem becomes a ScenarioError whose
    `problems` lists every one (what `validate` prints). `lister` is the command that shows
    them all, named in the message (None where no command does: a sweep spec)."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        errs = _merged([dict(e) for e in exc.errors(include_url=False)], data)
        errs.sort(key=lambda e: e["type"] != "extra_forbidden")    # typos of keys first
        problems = [ScenarioError(src, format_path(prefix + e["loc"]), _describe(e, model, data),
                                  line_of(node, prefix + e["loc"])) for e in errs]
        raise combined(src, problems, lister) from None
    except FieldProblem as exc:
        loc = prefix + exc.loc
        raise ScenarioError(src, format_path(loc), exc.message, line_of(node, loc)) from None


def combined(src: str, problems: list[ScenarioError],
             lister: str | None = "`collision-course validate` lists them") -> ScenarioError:
    """One error for several problems: the first one's words, a count of the others (and
    the command that lists them), and all of them in `problems`."""
    first = problems[0]
    more = (f" (and {len(problems) - 1} more problem{'s' if len(problems) > 2 else ''}"
            f"{f'; {lister}' if lister else ''})" if len(problems) > 1 else "")
    return ScenarioError(src, first.path, first.message + more, first.line, problems)


_TYPE_MISMATCH = ("_type", "_parsing")


def _merged(errs: list[dict], data: Any) -> list[dict]:
    """Pydantic's errors with union members' tags taken out of their paths, one per field.

    `seeds: -1` fails as an int (too small) and as a list (not a list); pydantic reports both,
    under `seeds['constrained-int']` and `seeds['list[constrained-int]']`. The user wrote one
    value at one field: keep the alternative the value was meant for (the one that failed on
    its constraint, not on its type).
    """
    out: dict[tuple, dict] = {}
    for e in errs:
        loc = _field_loc(e["loc"], data)
        e = dict(e, loc=loc)
        if loc in out:
            if out[loc]["type"].endswith(_TYPE_MISMATCH) and not e["type"].endswith(_TYPE_MISMATCH):
                out[loc] = e
            continue
        out[loc] = e
    return list(out.values())


def _field_loc(loc: tuple, data: Any) -> tuple:
    """`loc` without pydantic's union-member tags ('constrained-int', 'list[...]'), which are
    neither keys of the document nor field names."""
    out: list = []
    here = data
    for part in loc:
        if isinstance(here, dict) and part not in here and here.get("model") == part:
            continue                  # a drive's model: the tag of a discriminated union
        if isinstance(part, str) and not (isinstance(here, dict) and part in here) \
                and ("[" in part or "-" in part or not isinstance(here, dict)) \
                and _looks_like_tag(part):
            continue
        out.append(part)
        if isinstance(here, dict):
            here = here.get(part)
        elif isinstance(here, list) and isinstance(part, int) and part < len(here):
            here = here[part]
        else:
            here = None
    return tuple(out)


_TAG = re.compile(r"^[a-z][a-z0-9_-]*(\[.*\])?$")
_PLAIN_TYPES = {"int", "float", "str", "bool", "list", "dict", "tuple", "none", "set"}


def _looks_like_tag(part: str) -> bool:
    return bool(_TAG.match(part)) and ("-" in part or "[" in part or part in _PLAIN_TYPES)


def check_plugin(spec, registry, field: str, src: str, node=None, scenario=None) -> BaseModel:
    """Check a `{kind: ..., options}` block against the plug-in it names.

    A plug-in may also judge the scenario as a whole with a `check_scenario(options, scenario)`
    class method returning None or (option, message), so `validate` catches what a run would.
    """
    try:
        cls = registry.get(spec.kind)
    except UnknownName as exc:
        raise ScenarioError(src, f"{field}.kind", str(exc), line_of(node, (field, "kind"))) from None
    options = validate_model(cls.Options, spec.options, src, node, (field,))
    check = getattr(cls, "check_scenario", None)
    problem = check(options, scenario) if check and scenario is not None else None
    if problem:
        option, message = problem
        raise ScenarioError(src, f"{field}.{option}", message, line_of(node, (field, option)))
    return options


ExpandHook = Callable[[dict, str, Any], dict]
_expanders: list[ExpandHook] = []


def add_expander(hook: ExpandHook) -> None:
    """Let another module rewrite the raw document before validation (e.g. generators)."""
    _expanders.append(hook)


def scenario_from_data(data: Any, src: str = "<scenario>", node=None) -> Scenario:
    if data is None:
        raise ScenarioError(src, "", "the file is empty, expected a scenario mapping")
    if not isinstance(data, dict):
        raise ScenarioError(src, "", f"expected a mapping at the top level, got {type(data).__name__}",
                            line_of(node, ()))
    if "scenarios" in data and not {"world", "robots", "generate"} & set(data):
        raise ScenarioError(src, "", "this is a sweep spec (it lists `scenarios:`), not a scenario file; "
                                     "run it with `collision-course sweep SPEC.yaml --out DIR`", line_of(node, ()))
    for hook in _expanders:
        data = hook(data, src, node)
    # every kind of problem in one pass (docs/scenarios.md: `validate` lists every problem of
    # each file): the plug-in blocks are checked even when the rest of the file fails, so an
    # overlap, an option typo and an unknown policy are three lines at once, not three rounds
    problems: list[ScenarioError] = []
    scenario: Scenario | None = None
    try:
        scenario = validate_model(Scenario, data, src, node)
    except ScenarioError as exc:
        problems += exc.problems
    for field, registry in (("predictor", PREDICTORS), ("avoidance", POLICIES)):
        if scenario is not None:
            spec = getattr(scenario, field)
        else:
            try:
                spec = PluginSpec.model_validate(data[field]) if field in data \
                    else Scenario.model_fields[field].default
            except ValidationError:
                continue                # the block's own shape is among the problems above
        try:
            options = check_plugin(spec, registry, field, src, node, scenario)
            if field == "predictor" and scenario is not None:
                _check_pairs(options, scenario, src, node)
        except ScenarioError as exc:
            problems += exc.problems
    if problems:
        raise combined(src, problems)
    assert scenario is not None
    return scenario


def _check_pairs(options: Any, scenario: Scenario, src: str, node) -> None:
    """A bad `predictor.pairs` entry is reported at its own file:line."""
    found = pair_problem(getattr(options, "pairs", None), [b.id for b in scenario.bodies()],
                         len(scenario.robots))
    if found is None:
        return
    where, message = found
    loc = ("predictor", "pairs", *where)
    raise ScenarioError(src, format_path(loc), message, line_of(node, loc))


def load_scenario(path: str | Path) -> Scenario:
    """Load and fully validate a scenario file (schema, cross-field rules and plug-in options)."""
    data, node, src = read_yaml(path)
    return scenario_from_data(data, src, node)
