"""The base of every core config model: unknown keys are errors, values are frozen."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class Strict(BaseModel):
    """``extra="forbid"`` so a misspelt key is an error, ``frozen`` so a running
    pipeline cannot change its own config."""

    model_config = ConfigDict(extra="forbid", frozen=True)
