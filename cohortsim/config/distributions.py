"""Service-time distributions as a tagged union (``kind`` selects the family)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from cohortsim.config.base import Strict


class LogNormal(Strict):
    """Log-normal with a given mean and coefficient of variation (the default for DNN stages)."""

    kind: Literal["lognormal"] = Field(description="Distribution family.")
    mean_s: float = Field(gt=0, description="Mean service time in seconds.")
    cv: float = Field(ge=0, le=10, description="Coefficient of variation (std / mean); 0 is deterministic; at most 10.")


class Exponential(Strict):
    """Exponential service (memoryless; used for M/M/1 validation)."""

    kind: Literal["exponential"] = Field(description="Distribution family.")
    mean_s: float = Field(gt=0, description="Mean service time in seconds.")


class Deterministic(Strict):
    """A constant service time (M/D/1 validation)."""

    kind: Literal["deterministic"] = Field(description="Distribution family.")
    value_s: float = Field(gt=0, description="The service time in seconds.")


class Empirical(Strict):
    """Resample uniformly from measured service times."""

    kind: Literal["empirical"] = Field(description="Distribution family.")
    samples_s: list[Annotated[float, Field(gt=0)]] = Field(
        min_length=1, description="Measured service times in seconds."
    )


Distribution = Annotated[
    LogNormal | Exponential | Deterministic | Empirical, Field(discriminator="kind")
]


def mean_of(dist: LogNormal | Exponential | Deterministic | Empirical) -> float:
    """Mean of a distribution, in seconds (used by bidders for expected service time)."""
    if isinstance(dist, Deterministic):
        return dist.value_s
    if isinstance(dist, Empirical):
        return sum(dist.samples_s) / len(dist.samples_s)
    return dist.mean_s
