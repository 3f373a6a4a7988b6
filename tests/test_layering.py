"""The package's layering, checked from the import graph of src/ (docs/architecture.md).

Imports point downward only:

    cli -> envs -> render -> study -> predictors, policies -> sim -> scenario -> registry -> errors

A module may import its own package, any lower layer, never a higher one, and predictors and
policies never each other (a policy reads the Forecast, not the predictor). Every import
counts, also those inside functions and under `if TYPE_CHECKING:`: a function-local import
that goes upward is a cycle hidden, not one removed. The package's `__init__` is the public
facade for users: it may import anything, and only `cli` and `__main__` may import it.
Plug-ins reach the engine only through the registries'
entry points, which are no import edge.
"""
from __future__ import annotations

import ast
import shutil
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parent.parent / "src" / "collision_course"
PACKAGE = "collision_course"

# Rank of each top-level part; a module may import parts of lower rank (and its own part).
# The facade (collision_course/__init__.py, rank FACADE) re-exports from study, sim, scenario and
# envs for users; only cli and `python -m collision_course` (__main__) sit above it.
FACADE = 7.5
RANKS = {"errors": 0, "registry": 1, "scenario": 2, "sim": 3, "predictors": 4, "policies": 4,
         "study": 5, "render": 6, "envs": 7, "cli": 8, "__main__": 9}   # `python -m`: runs the cli


def module_name(path: Path, root: Path) -> tuple[str, bool]:
    """Dotted name of a module file and whether it is a package `__init__`."""
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    is_package = parts[-1] == "__init__"
    if is_package:
        parts = parts[:-1]
    return ".".join(parts), is_package


def imports_of(path: Path, root: Path) -> list[tuple[str, int]]:
    """(imported module, line) for every import in the file, wherever it is."""
    name, is_package = module_name(path, root)
    package = name if is_package else name.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            out += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            # `from . import x` imports the submodule x if there is one (judge it as x), else
            # the name x of the package itself
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                out.append((sub if is_module(sub, root) else target, node.lineno))
    return [(t, line) for t, line in out if t == PACKAGE or t.startswith(PACKAGE + ".")]


def is_module(dotted: str, root: Path) -> bool:
    path = root.parent.joinpath(*dotted.split("."))
    return path.with_suffix(".py").exists() or (path / "__init__.py").exists()


def part_of(module: str) -> str | None:
    """The top-level part (sim, study, errors, ...) of a dotted module; None for the facade."""
    pieces = module.split(".")
    return pieces[1] if len(pieces) > 1 else None


def upward_imports(root: Path = SRC) -> list[str]:
    """Every import edge that breaks the layering, as 'file:line: a -> b (why)'."""
    problems = []
    for path in sorted(root.rglob("*.py")):
        name, _ = module_name(path, root)
        src = part_of(name)
        if src is None:                 # collision_course/__init__.py: the public facade
            continue
        if src not in RANKS:
            problems.append(f"{path.relative_to(root.parent)}: {name} is in no layer (add it to RANKS)")
            continue
        for target, line in imports_of(path, root):
            dst = part_of(target)
            where = f"{path.relative_to(root.parent)}:{line}: {name} -> {target}"
            if dst is None:
                if RANKS[src] < FACADE:
                    problems.append(f"{where} (the facade is for users, not for the package)")
            elif dst == src:
                continue
            elif dst not in RANKS:
                problems.append(f"{where} ({dst} is in no layer)")
            elif RANKS[dst] >= RANKS[src]:
                problems.append(f"{where} ({src} may not import {dst})")
    return problems


def test_imports_only_point_downward():
    assert upward_imports() == []


def _names_own_module(arg: ast.expr) -> bool:
    """Whether a module-name argument is one of this package's: a literal starting with the
    package or a dot, or a string built from __name__ / __package__."""
    if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
        return arg.value.startswith((PACKAGE, "."))
    return any(isinstance(n, ast.Name) and n.id in ("__name__", "__package__") for n in ast.walk(arg))


def string_imports(root: Path = SRC) -> list[str]:
    """importlib.import_module / __import__ of the package's own modules: imports no static
    reader (this test, mypy, an IDE) can see, so the layering could be broken behind them.
    A user's plug-in module named by a variable (a sweep spec's `plugins:`) is not one."""
    problems = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if not isinstance(node, ast.Call):
                continue
            f = node.func
            called = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
            if called in ("import_module", "__import__") and any(_names_own_module(a) for a in node.args):
                problems.append(f"{path.relative_to(root.parent)}:{node.lineno}: {called}() of the package's own module")
    return problems


def test_no_import_of_the_package_by_string():
    assert string_imports() == []


def test_the_checker_catches_an_import_by_string(tmp_package):
    (tmp_package / "cli" / "bad.py").write_text(
        "import importlib\nfor n in ['run']:\n    importlib.import_module(f'{__package__}.{n}')\n"
        "importlib.import_module('collision_course.sim.world')\n"
        "importlib.import_module(user_plugin)\n")
    assert sorted(p.rsplit(":", 2)[1] for p in string_imports(tmp_package)) == ["3", "4"]


PLUGIN_PARTS = ("predictors", "policies")


def plugin_module_imports(root: Path = SRC) -> list[str]:
    """Imports of one plug-in's own module from outside the plug-in packages: the rest of the
    package reaches plug-ins through the registries and their packages' interface (base
    classes, Forecast, flags), so no plot or window depends on one predictor's internals."""
    problems = []
    for path in sorted(root.rglob("*.py")):
        name, _ = module_name(path, root)
        if part_of(name) in PLUGIN_PARTS:
            continue
        for target, line in imports_of(path, root):
            pieces = target.split(".")
            if len(pieces) > 2 and pieces[1] in PLUGIN_PARTS:
                problems.append(f"{path.relative_to(root.parent)}:{line}: {name} -> {target}")
    return problems


def test_no_part_imports_a_plugins_own_module():
    assert plugin_module_imports() == []


def test_the_checker_catches_a_plugin_module_import(tmp_package):
    (tmp_package / "render" / "bad.py").write_text("from ..predictors.los_thesis import MATLAB_R\n")
    (problem,) = plugin_module_imports(tmp_package)
    assert problem.endswith(f"{PACKAGE}.render.bad -> {PACKAGE}.predictors.los_thesis")


def test_every_part_of_the_package_has_a_layer():
    parts = {p.stem if p.is_file() else p.name for p in SRC.iterdir()
             if (p.is_dir() and (p / "__init__.py").exists()) or (p.suffix == ".py" and p.stem != "__init__")}
    assert parts == set(RANKS)


@pytest.fixture
def tmp_package(tmp_path):
    """A copy of the package to break on purpose."""
    root = tmp_path / PACKAGE
    shutil.copytree(SRC, root, ignore=shutil.ignore_patterns("__pycache__"))
    return root


def test_the_checker_catches_an_upward_import(tmp_package):
    (tmp_package / "sim" / "bad.py").write_text("from ..study.runner import run_to_folder\n")
    assert upward_imports(tmp_package) == [
        f"{PACKAGE}/sim/bad.py:1: {PACKAGE}.sim.bad -> {PACKAGE}.study.runner (sim may not import study)"]


def test_the_checker_catches_one_hidden_in_a_function(tmp_package):
    (tmp_package / "scenario" / "bad.py").write_text(
        "def plugins():\n    from ..predictors import PREDICTORS\n    return PREDICTORS\n")
    (problem,) = upward_imports(tmp_package)
    assert problem.endswith(f"{PACKAGE}.scenario.bad -> {PACKAGE}.predictors (scenario may not import predictors)")


def test_the_checker_catches_siblings_and_absolute_imports(tmp_package):
    (tmp_package / "policies" / "bad.py").write_text("import collision_course.predictors.cpa\n")
    (tmp_package / "study" / "bad.py").write_text("from collision_course import Simulation\n")
    problems = upward_imports(tmp_package)
    assert len(problems) == 2
    assert "policies may not import predictors" in problems[0]
    assert "the facade is for users" in problems[1]


def test_the_checker_resolves_relative_imports_of_submodules(tmp_package):
    (tmp_package / "sim" / "bad.py").write_text("from .. import study\nfrom . import world\n")
    (problem,) = upward_imports(tmp_package)
    assert f"{PACKAGE}.sim.bad -> {PACKAGE}.study (sim may not import study)" in problem


def test_the_checker_tells_a_name_of_the_package_from_a_submodule(tmp_package):
    (tmp_package / "sim" / "bad.py").write_text("from .. import __version__\n")
    (tmp_package / "cli" / "ok.py").write_text("from .. import __version__\n")
    (problem,) = upward_imports(tmp_package)
    assert f"{PACKAGE}.sim.bad -> {PACKAGE} (the facade is for users" in problem
