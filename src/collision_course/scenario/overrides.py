"""Replacing a plug-in block's kind: one rule for `run --avoidance`, `--predictor` and a sweep
grid's `avoidance.kind` / `predictor.kind`.

A new kind drops the old kind's options (they belong to the old plug-in: ORCA's time_horizon
means nothing to `none`), except the predictor's `horizon`, which every predictor takes and
which is a property of the study rather than of one predictor.
"""
from __future__ import annotations

from typing import Any

KEPT = {"predictor": ("horizon",), "avoidance": ()}
PLUGIN_BLOCKS = tuple(KEPT)


def replace_kind(data: dict, block: str, kind: Any) -> dict:
    """A copy of the document with `block` set to `{kind: kind}` plus the options that survive."""
    found = data.get(block)
    old: dict = found if isinstance(found, dict) else {}
    kept = {k: old[k] for k in KEPT.get(block, ()) if k in old}
    return {**data, block: {"kind": kind, **kept}}
