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
from importlib import metadata
from typing import Any, ClassVar, Generic, Iterable, Iterator, TypeVar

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
    """The plug-ins of one family, keyed by name; entry points of `group` loaded on first use."""

    def __init__(self, kind: str, group: str):
        self.kind = kind
        self.group = group
        self._items: dict[str, T] = {}
        self._loaded = False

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
        self._load()
        try:
            return self._items[name]
        except KeyError:
            raise UnknownName(self.kind, name, self._items) from None

    def names(self) -> list[str]:
        self._load()
        return sorted(self._items)

    def __contains__(self, name: object) -> bool:
        self._load()
        return name in self._items

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def _load(self) -> None:
        """Import every entry point of the group once; each names its class `module:Class`."""
        if self._loaded:
            return
        self._loaded = True          # before loading: a plug-in module may look names up
        points = list(metadata.entry_points(group=self.group))
        if not points:
            raise UserError(f"no {self.kind} plug-ins found in the entry-point group {self.group!r}: "
                            f"collision-course's installed metadata is missing or stale; reinstall it "
                            f"(python3 tools/dev.py setup, or pip install -e .)")
        for point in points:
            if point.name in self._items and _where(self._items[point.name]) == point.value:
                continue
            try:
                obj = point.load()
            except Exception as exc:  # a broken third-party package: name it, do not crash
                self._loaded = False
                raise UserError(f"{self.kind} plug-in {point.name!r} (entry point {point.value!r} in "
                                f"{self.group}) failed to load: {type(exc).__name__}: {exc}") from None
            declared = getattr(obj, "name", None)
            if declared != point.name:
                self._loaded = False
                raise UserError(f"{self.kind} plug-in entry point {point.name!r} = {point.value!r} "
                                f"names a class whose name is {declared!r}; declare it in the class "
                                f"statement, e.g. class X(Predictor, name={point.name!r})")
            self.add(point.name, obj)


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
