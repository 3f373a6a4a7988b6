"""The example scenarios shipped inside the package, found by name.

The examples are the repository's scenarios/ folder (src/collision_course/scenarios is a
symlink to it, and the wheel carries the files as package data). A bare name that is not a
file resolves here wherever a scenario is taken: `run`, `view`, `validate`, `measure`,
`compare` and a sweep spec's `scenarios:`, so `collision-course run head_on --out out/h` works
from anywhere, and a near miss (`headon`) is answered with the nearest name.
"""
from __future__ import annotations

from importlib import resources
from pathlib import Path

from ..errors import ScenarioError
from ..registry import did_you_mean


def examples_dir() -> Path:
    """Where the installed examples are (inside the package, wheel or editable install)."""
    return Path(str(resources.files("collision_course") / "scenarios"))


def examples() -> dict[str, Path]:
    folder = examples_dir()
    if not folder.is_dir():
        return {}
    return {p.stem: p for p in sorted(folder.glob("*.yaml"))}


def example_key(name: str) -> str:
    """`head_on` and `head_on.yaml` both name the example head_on."""
    return name[: -len(Path(name).suffix)] if Path(name).suffix in (".yaml", ".yml") else name


def find_example(name: str) -> Path | None:
    """A bare name (no folder in it) -> the shipped file, or None."""
    if Path(name).name != name:
        return None
    return examples().get(example_key(name))


def resolve_scenario(arg: str) -> str:
    """A path that exists is used as given; otherwise a shipped example of that name. A bare
    name that is neither is one line with the nearest example's name; a path with a folder in
    it is returned unchanged, for the loader to report the missing file in its usual words."""
    if Path(arg).exists():
        return arg
    found = find_example(arg)
    if found is not None:
        return str(found)
    if Path(arg).name == arg and arg:
        raise ScenarioError(arg, "", f"cannot read: no such file, nor a shipped example of that name"
                                     f"{did_you_mean(example_key(arg), examples())}; "
                                     f"`collision-course scenarios` lists the examples")
    return arg
