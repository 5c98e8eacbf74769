"""Shared pydantic base: strict, frozen-by-convention config models."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class Strict(BaseModel):
    """Base for every config model: unknown keys are errors, no coercion of strings to numbers
    (or of numbers to booleans), and no infinite or NaN floats."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=False,
                              validate_assignment=False)
