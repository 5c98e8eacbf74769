"""Sweep files: a base scenario, parameters at dotted paths, schedulers and seeds.

```yaml
name: jackal-battery
base: paper-3robots              # bundled name, or a path relative to this file
duration_s: 600                  # optional: override the base scenario's duration
schedulers: [local, auction]
seeds: 3                         # seeds 0..2, or a list [5, 6, 7]
parameters:
  - path: fleet.jackal.battery.capacity_wh
    values: [67.5, 135.0, 270.0]           # a grid axis
  - path: network.path_loss.exponent
    random: {low: 2.5, high: 3.5, count: 3} # seeded uniform draws (sweep.seed)
seed: 0                          # seed of the random parameter draws
```

Points are the Cartesian product of every parameter's values. Every point is applied to the
base scenario and validated before anything runs, so a bad path or value is reported up front,
naming the path.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, ValidationError, model_validator

from cohortsim.config.base import Strict
from cohortsim.config.loading import load_scenario, read_yaml, with_changes
from cohortsim.config.scenario import Scenario
from cohortsim.core.errors import ConfigError, format_validation_error
from cohortsim.protocol.registry import SchedulerError, check_named_in_file


class RandomValues(Strict):
    """Seeded uniform draws in [low, high] (rounded to ``decimals``)."""

    low: float = Field(description="Lower bound.")
    high: float = Field(description="Upper bound.")
    count: int = Field(ge=1, description="How many values to draw.")
    integer: bool = Field(False, description="Draw integers in [low, high] instead of floats.")
    decimals: int = Field(6, ge=0, description="Round float draws to this many decimals.")

    @model_validator(mode="after")
    def _ordered(self) -> RandomValues:
        if self.high < self.low:
            raise ValueError("high must be >= low")
        return self


class Parameter(Strict):
    """One swept field of the scenario."""

    path: str = Field(min_length=1, description="Dotted path into the scenario, list elements by id or name (fleet.jackal.battery.capacity_wh).")
    values: list[Any] | None = Field(None, min_length=1, description="Grid values.")
    random: RandomValues | None = Field(None, description="Seeded random values instead of a grid.")

    @model_validator(mode="after")
    def _one_source(self) -> Parameter:
        if (self.values is None) == (self.random is None):
            raise ValueError("give exactly one of values or random")
        return self


class SweepSpec(Strict):
    """A sweep: base scenario, parameters, schedulers, seeds."""

    # the name becomes the default rows file, results/<name>.csv: no folder part, no way out
    name: str = Field(min_length=1, max_length=100, pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*$",
                      description="Sweep name: letters, digits, '.', '_' and '-' (it names results/<name>.csv).")
    base: str = Field(description="Base scenario: bundled name or a path relative to the sweep file.")
    duration_s: float | None = Field(None, gt=0, allow_inf_nan=False, description="Override of the base scenario's duration, s.")
    schedulers: list[str] = Field(min_length=1, description="Schedulers to run at every point.")
    seeds: int | list[int] = Field(description="A count N (seeds 0..N-1) or a list of seeds.")
    parameters: list[Parameter] = Field(min_length=1, description="Swept fields.")
    seed: int = Field(0, ge=0, description="Seed of the random parameter draws.")

    def seed_list(self) -> list[int]:
        return list(range(self.seeds)) if isinstance(self.seeds, int) else list(self.seeds)

    @model_validator(mode="after")
    def _seeds_ok(self) -> SweepSpec:
        seeds = self.seed_list()
        if not seeds or any(s < 0 for s in seeds) or len(set(seeds)) != len(seeds):
            raise ValueError("seeds must be a count >= 1 or a list of distinct seeds >= 0")
        return self


def parameter_values(spec: SweepSpec) -> list[list[Any]]:
    """Each parameter's values, random ones drawn from the sweep's seed (one stream per path)."""
    out = []
    for i, p in enumerate(spec.parameters):
        if p.values is not None:
            out.append(list(p.values))
            continue
        r = p.random
        rng = np.random.default_rng([spec.seed, i])
        if r.integer:
            vals = [int(v) for v in rng.integers(int(r.low), int(r.high) + 1, size=r.count)]
        else:
            vals = [round(float(v), r.decimals) for v in rng.uniform(r.low, r.high, size=r.count)]
        out.append(vals)
    return out


def points(spec: SweepSpec) -> list[dict[str, Any]]:
    """Every parameter combination, as {path: value}, in a stable order."""
    paths = [p.path for p in spec.parameters]
    return [dict(zip(paths, combo, strict=True)) for combo in itertools.product(*parameter_values(spec))]


def load_sweep(path: str | Path, plugins: Literal["refuse", "form", "import"] = "refuse",
               ) -> tuple[SweepSpec, Scenario, list[tuple[dict[str, Any], Scenario]]]:
    """Parse and fully validate a sweep file: the spec, its base, and every point's scenario.

    A ``module:Class`` scheduler in the file is imported, which runs its code, only with
    ``plugins="import"`` (``sweep --allow-plugins``); ``"form"`` checks its form only (what
    ``validate`` does) and ``"refuse"`` makes it an error."""
    path = Path(path)
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(["(top level): expected a mapping of sweep fields"], source=str(path))
    try:
        spec = SweepSpec.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, data, SweepSpec), source=str(path)) from None
    base_ref = spec.base
    candidate = path.parent / base_ref
    base = load_scenario(candidate if candidate.suffix in (".yaml", ".yml") else base_ref)
    if spec.duration_s is not None:
        base = with_changes(base, {"duration_s": spec.duration_s})

    problems = []
    for j, name in enumerate(spec.schedulers):
        try:
            check_named_in_file(name, plugins)
        except SchedulerError as exc:
            problems.append(f"schedulers[{j}]: {exc}")
    resolved = []
    for pt in points(spec):
        try:
            resolved.append((pt, with_changes(base, pt)))
        except ConfigError as exc:
            shown = ", ".join(f"{k}={v!r}" for k, v in pt.items())
            problems.extend(f"parameters ({shown}): {line}" for line in exc.problems)
            break  # one failing point is enough to name the bad path or value
    if problems:
        raise ConfigError(problems, source=str(path))
    return spec, base, resolved
