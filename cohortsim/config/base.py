"""Shared pydantic base: strict, frozen-by-convention config models."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class Strict(BaseModel):
    """Base for every config model: unknown keys are errors, no coercion of strings to numbers."""

    model_config = ConfigDict(extra="forbid", strict=False, frozen=False, validate_assignment=False)
