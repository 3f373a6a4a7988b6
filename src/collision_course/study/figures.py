"""Laying out and writing matplotlib figures without warnings a user cannot act on.

Labels carry user-given names (scenario names, robot ids), which may hold characters the
bundled DejaVu font lacks: matplotlib then warns once per missing glyph, from inside its
layout and rendering, and draws a box. That is noise on a terminal (and an error under the
suite's warnings filter), so layout and saving run with that one warning off; every other
warning still shows.
"""
from __future__ import annotations

import warnings
from collections.abc import Iterator
from contextlib import contextmanager

MISSING_GLYPH = r"Glyph \d+ .*missing from font"


@contextmanager
def rendering() -> Iterator[None]:
    """Around fig.tight_layout() and fig.savefig(): missing glyphs drawn as boxes, silently."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=MISSING_GLYPH, category=UserWarning)
        yield
