"""The drawing interface `draw_frame` talks to, in pixel coordinates (y down, like screens).

Modelled on pymunk's SpaceDebugDrawOptions: the drawing code knows nothing of its backend,
so the same frame can land on a pygame Surface (files, the viewer) or on a `RecordingCanvas`
that tests can inspect shape by shape.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

Color = tuple[int, int, int]


def rgb(color: Sequence[float]) -> Color:
    """Any (r, g, b) sequence (a list from YAML, numpy ints) as the Color tuple every canvas takes."""
    return (int(color[0]), int(color[1]), int(color[2]))
Point = tuple[float, float]


class Canvas(Protocol):
    """What a backend must offer; widths are pixels, 0 means filled."""

    @property
    def size(self) -> tuple[int, int]: ...

    def fill(self, color: Color) -> None: ...

    def circle(self, center: Point, radius: float, color: Color, width: int = 0) -> None: ...

    def line(self, a: Point, b: Point, color: Color, width: int = 1) -> None: ...

    def polyline(self, points: Sequence[Point], color: Color, width: int = 1) -> None: ...

    def polygon(self, points: Sequence[Point], color: Color, width: int = 0) -> None: ...

    def text(self, pos: Point, text: str, color: Color, size: int, anchor: str = "topleft") -> None: ...

    def text_size(self, text: str, size: int) -> tuple[int, int]: ...


@dataclass
class Shape:
    """One recorded drawing call: its kind, colour, and the geometry it was given."""

    kind: str
    color: Color
    points: tuple[Point, ...] = ()
    radius: float = 0.0
    width: int = 0
    text: str = ""
    size: int = 0
    anchor: str = ""


@dataclass
class RecordingCanvas:
    """A canvas that draws nothing and remembers every call, for tests of `draw_frame`."""

    width: int = 640
    height: int = 640
    shapes: list[Shape] = field(default_factory=list)

    @property
    def size(self) -> tuple[int, int]:
        return (self.width, self.height)

    def fill(self, color: Color) -> None:
        self.shapes.append(Shape("fill", rgb(color)))

    def circle(self, center: Point, radius: float, color: Color, width: int = 0) -> None:
        self.shapes.append(Shape("circle", rgb(color), (_pt(center),), float(radius), width))

    def line(self, a: Point, b: Point, color: Color, width: int = 1) -> None:
        self.shapes.append(Shape("line", rgb(color), (_pt(a), _pt(b)), width=width))

    def polyline(self, points: Sequence[Point], color: Color, width: int = 1) -> None:
        self.shapes.append(Shape("polyline", rgb(color), tuple(map(_pt, points)), width=width))

    def polygon(self, points: Sequence[Point], color: Color, width: int = 0) -> None:
        self.shapes.append(Shape("polygon", rgb(color), tuple(map(_pt, points)), width=width))

    def text(self, pos: Point, text: str, color: Color, size: int, anchor: str = "topleft") -> None:
        self.shapes.append(Shape("text", rgb(color), (_pt(pos),), text=text, size=size, anchor=anchor))

    def text_size(self, text: str, size: int) -> tuple[int, int]:
        """A stand-in for font metrics: about the advance of a sans-serif face."""
        return (int(0.55 * size * len(text)) + 1, size)

    def of_kind(self, kind: str, color: Color | None = None) -> list[Shape]:
        return [s for s in self.shapes if s.kind == kind and (color is None or s.color == tuple(color))]

    def texts(self) -> list[str]:
        return [s.text for s in self.shapes if s.kind == "text"]


def _pt(p) -> Point:
    return (float(p[0]), float(p[1]))


def anchored(pos: Point, w: int, h: int, anchor: str) -> Point:
    """Top-left corner of a w x h box whose `anchor` point ("topleft", "center", "midright"...) is pos."""
    x, y = pos
    if "right" in anchor:
        x -= w
    elif anchor in ("center", "midtop", "midbottom"):
        x -= w / 2
    if anchor.startswith("bottom") or anchor == "midbottom":
        y -= h
    elif anchor in ("center", "midleft", "midright"):
        y -= h / 2
    return (x, y)
