"""The `variant: thesis` option that `los` and `priority` share.

Both plug-ins can run the appendix MATLAB as printed (bugs included) beside the fixed method,
and both take `fix:` to repair the printed bugs one at a time. The rule that `fix` needs the
thesis variant is one meaning, so it is written here once; each plug-in declares its own
`fix: list[Fix]` with the bugs it knows.
"""
from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field, model_validator


class ThesisVariant(BaseModel):
    """Options mixin: `variant` (fixed | thesis) and the check that `fix` needs `thesis`."""

    variant: Literal["fixed", "thesis"] = Field("fixed", description="thesis: the appendix MATLAB "
                                                "as printed, bugs included (docs/thesis.md)")

    @model_validator(mode="after")
    def _fix_needs_thesis(self):
        if getattr(self, "fix", None) and self.variant != "thesis":
            raise ValueError("`fix` applies to variant: thesis only")
        return self
