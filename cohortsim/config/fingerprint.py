"""What a run reads, and a hash of it: the key under which a stored result is reused, and the
fingerprint a QoS baseline, a policy and a dataset record of the scenario they were made on."""

from __future__ import annotations

import hashlib
import json
from typing import Any

from cohortsim.config.loading import resolve_profiles
from cohortsim.config.scenario import Scenario, TraceMobility


def resolved_inputs(scenario: Scenario) -> dict[str, Any]:
    """Everything a run of ``scenario`` reads: the scenario, and what it names by reference, the
    device profiles' contents (a profile file can change under the same name) and the samples
    of every trace it follows."""
    profiles = resolve_profiles(scenario, scenario.base_dir)
    return {"scenario": scenario.model_dump(mode="json"),
            "profiles": {k: v.model_dump(mode="json") for k, v in profiles.items()},
            "traces": {m.id: m.mobility._samples for m in scenario.fleet if isinstance(m.mobility, TraceMobility)}}


def fingerprint(scenario: Scenario) -> str:
    """A hash of the scenario as run, with what it names by reference (the device profiles'
    contents and the traces' samples: a profile file can change under the same name), the seed
    excluded (the gate and the trainer set seeds themselves)."""
    data = resolved_inputs(scenario)
    data["scenario"].pop("seed", None)
    blob = json.dumps(data, sort_keys=True, default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:16]
