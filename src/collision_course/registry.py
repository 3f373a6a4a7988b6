"""Name -> plug-in registries, filled from entry points, refusing duplicates, suggesting near misses.

Three families of plug-ins are found by name: predictors, avoidance policies and scenario
generators. Each registry reads its entry-point group (`collision_course.predictors`,
`collision_course.policies`, `collision_course.generators`) on the first lookup, so the
built-ins (declared in this project's pyproject.toml) and a third-party package's plug-ins are
found the same way, as navground does, and nothing is imported before a name is asked for.

A plug-in declares its name in its class statement: `class Cpa(Predictor, name="cpa")`.
`Plugin.__init_subclass__` sets the typed class attribute `name` and adds the class to its
family's registry, so importing a module (a sweep spec's `plugins:` list, a test's helper
module) registers what it defines without an entry point. The suggestions follow Gymnasium's
registration ("Did you mean ...?").

The registries live here, at the bottom of the package, so the engine (`sim`) and the loader
(`scenario`) can look plug-ins up without importing the plug-in packages that sit above them.
"""
from __future__ import annotations

import difflib
from collections.abc import Iterable, Iterator
from importlib import metadata
from typing import Any, ClassVar, Generic, TypeVar

from .errors import UserError

T = TypeVar("T")


def did_you_mean(name: str, choices: Iterable[Any]) -> str:
    """The ' (did you mean 'x'?)' suffix for a misspelt name, or ''."""
    close = difflib.get_close_matches(str(name), [str(c) for c in choices], n=1, cutoff=0.5)
    return f" (did you mean {close[0]!r}?)" if close else ""


class UnknownName(KeyError):
    def __init__(self, kind: str, name: str, choices: Iterable[str]):
        self.kind, self.name, self.choices = kind, name, sorted(choices)
        super().__init__(name)

    def __str__(self) -> str:
        return (f"unknown {self.kind} {self.name!r}{did_you_mean(self.name, self.choices)}; "
                f"expected one of: {', '.join(self.choices)}")


class Registry(Generic[T]):
    """The plug-ins of one family, keyed by name.

    The entry points of `group` are listed on first use (metadata only, nothing imported);
    each is imported when its name is first asked for, so a broken third-party package fails
    only the runs that name its plug-in, with one line saying which package and why.
    """

    def __init__(self, kind: str, group: str):
        self.kind = kind
        self.group = group
        self._items: dict[str, T] = {}
        self._points: dict[str, list[metadata.EntryPoint]] | None = None

    def add(self, name: str, obj: T) -> None:
        """Register `obj` under `name` (adding the same object twice is a no-op)."""
        have = self._items.get(name)
        if have is obj:
            return
        if have is not None:
            raise ValueError(f"{self.kind} {name!r} is registered twice "
                             f"({_where(have)} and {_where(obj)})")
        self._items[name] = obj

    def get(self, name: str) -> T:
        if name not in self._items and name in self._entry_points():
            self._load(name)
        try:
            return self._items[name]
        except KeyError:
            raise UnknownName(self.kind, name, self.names()) from None

    def names(self) -> list[str]:
        return sorted(set(self._items) | set(self._entry_points()))

    def __contains__(self, name: object) -> bool:
        return name in self._items or name in self._entry_points()

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def _entry_points(self) -> dict[str, list[metadata.EntryPoint]]:
        if self._points is None:
            points: dict[str, list[metadata.EntryPoint]] = {}
            for point in metadata.entry_points(group=self.group):
                same = points.setdefault(point.name, [])
                if all(p.value != point.value for p in same):   # a package seen twice on the path
                    same.append(point)
            if not points:
                raise UserError(f"no {self.kind} plug-ins found in the entry-point group {self.group!r}: "
                                f"collision-course's installed metadata is missing or stale; reinstall it "
                                f"(python3 tools/dev.py setup, or pip install -e .)")
            self._points = points
        return self._points

    def _load(self, name: str) -> None:
        """Import the entry point `name` (`module:Class`); its class statement registers it."""
        points = self._entry_points()[name]
        if len(points) > 1:
            raise UserError(f"{self.kind} {name!r} is declared by several packages' entry points: "
                            f"{', '.join(p.value for p in points)}; uninstall all but one")
        (point,) = points
        try:
            obj = point.load()
        except Exception as exc:  # a broken third-party package: name it, no traceback
            raise UserError(f"{self.kind} plug-in {name!r} (entry point {point.value!r} in "
                            f"{self.group}) failed to load: {type(exc).__name__}: {exc}") from None
        declared = getattr(obj, "name", None)
        if declared != name:
            raise UserError(f"{self.kind} plug-in entry point {name!r} = {point.value!r} names a class "
                            f"whose name is {declared!r}; declare it in the class statement, e.g. "
                            f"class X(Predictor, name={name!r})")
        self.add(name, obj)


def _where(obj: object) -> str:
    return f"{getattr(obj, '__module__', '?')}:{getattr(obj, '__qualname__', repr(obj))}"


class Plugin:
    """Base of every plug-in family: a subclass statement with `name=` registers the class.

    A family base passes its registry (`class Predictor(Plugin, registry=PREDICTORS)`); its
    concrete subclasses pass their name (`class Cpa(Predictor, name="cpa")`). Intermediate
    bases (no name) register nothing.
    """

    name: ClassVar[str]
    registry: ClassVar[Registry[Any]]

    def __init_subclass__(cls, *, name: str | None = None, registry: Registry[Any] | None = None,
                          **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if registry is not None:
            cls.registry = registry
        if name is not None:
            if not hasattr(cls, "registry"):
                raise TypeError(f"{cls.__qualname__}: a named plug-in must derive from a plug-in family "
                                f"(Predictor, Policy or Generator)")
            cls.name = name
            cls.registry.add(name, cls)


PREDICTORS: Registry[Any] = Registry("predictor", "collision_course.predictors")
POLICIES: Registry[Any] = Registry("avoidance policy", "collision_course.policies")
GENERATORS: Registry[Any] = Registry("scenario generator", "collision_course.generators")
