"""The CI QoS gate: record a baseline, rerun with the same seeds, flag regressions.

Common random numbers make the comparison paired and tight: with the same seeds, arrivals,
service quantiles, failures and shadowing are identical, so a scheduler that did not change
reproduces its baseline exactly and any difference is the change's own effect.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal
from xml.etree import ElementTree as ET

from cohortsim.compare import compare
from cohortsim.config.documents import Document, read_document
from cohortsim.config.errors import ConfigError
from cohortsim.config.scenario import Scenario
from cohortsim.metrics.catalogue import Metric, metric

Progress = Callable[[int, int], None] | None
"""Called with (runs finished, runs in all) as the runs finish."""

BASELINE_KIND = "cohortsim-qos-baseline"
SCHEMA_VERSION = 1
GATED: dict[str, Metric] = {
    "success_rate": metric("host", "success_rate"),
    "latency_p95_s": metric("pipeline", "latency_p95_s"),  # the host's worst pipeline
    "energy_wh": metric("device", "energy_wh"),
    "soc_drop_pct": metric("device", "soc_drop_pct"),
}
"""The per-robot metrics the gate compares, with their catalogue entries (units, direction)."""
METRICS = tuple(GATED)
DEFAULT_TOLERANCE = {"success_rate": 0.02, "latency_p95_s": 0.10, "energy_wh": 0.05, "soc_drop_pct": 1.0}
"""success_rate: absolute drop (fraction); latency_p95_s and energy_wh: relative increase;
soc_drop_pct: absolute increase in percentage points."""
RELATIVE = {"latency_p95_s", "energy_wh"}


def fingerprint(scenario: Scenario) -> str:
    """A hash of the scenario as run (the seed excluded: the gate sets seeds itself)."""
    data = scenario.model_dump(mode="json")
    data.pop("seed", None)
    blob = json.dumps(data, sort_keys=True).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def robot_metrics(summary: dict[str, Any]) -> dict[str, dict[str, float]]:
    """Per host: success rate, worst pipeline p95 latency, compute energy, SoC drop."""
    out = {}
    for host, h in summary["hosts"].items():
        dev = summary["devices"][host]
        out[host] = {"success_rate": h["success_rate"],
                     "latency_p95_s": max(p["latency_p95_s"] for p in h["pipelines"].values()),
                     "energy_wh": dev["energy_wh"], "soc_drop_pct": dev["soc_drop_pct"]}
    return out


def _stats(values: list[float]) -> dict[str, Any]:
    n = len(values)
    mean = sum(values) / n
    std = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else 0.0
    return {"values": values, "mean": mean, "std": std}


def _collect(scenario: Scenario, schedulers: dict[str, str], seeds: list[int],
             jobs: int | None, progress: Progress = None) -> dict[str, dict[str, dict[str, list[float]]]]:
    """label -> robot -> metric -> per-seed values."""
    impls = list(dict.fromkeys(schedulers.values()))
    result = compare(scenario, impls, seeds, jobs=jobs, progress=progress).results
    out: dict[str, dict[str, dict[str, list[float]]]] = {}
    for label, impl in schedulers.items():
        per_seed = [robot_metrics(s) for s in result[impl]]
        out[label] = {robot: {m: [ps[robot][m] for ps in per_seed] for m in METRICS}
                      for robot in per_seed[0]}
    return out


def make_baseline(scenario: Scenario, schedulers: dict[str, str], seeds: list[int],
                  jobs: int | None = None, progress: Progress = None) -> dict[str, Any]:
    from cohortsim import __version__

    values = _collect(scenario, schedulers, seeds, jobs, progress)
    return {
        "kind": BASELINE_KIND, "schema_version": SCHEMA_VERSION, "cohortsim_version": __version__,
        "scenario": scenario.name, "scenario_fingerprint": fingerprint(scenario),
        "duration_s": scenario.duration_s, "seeds": seeds,
        "schedulers": {label: {"scheduler": schedulers[label],
                               "robots": {r: {m: _stats(v) for m, v in ms.items()} for r, ms in robots.items()}}
                       for label, robots in values.items()},
    }


class MetricStats(Document):
    """One metric of one robot over the baseline's seeds."""

    values: list[float]
    mean: float
    std: float


class BaselineEntry(Document):
    scheduler: str
    robots: dict[str, dict[Literal["success_rate", "latency_p95_s", "energy_wh", "soc_drop_pct"], MetricStats]]


class QosBaseline(Document):
    """``qos.json``: what ``cohortsim baseline`` records and ``cohortsim check`` compares against."""

    kind: Literal["cohortsim-qos-baseline"]
    schema_version: Literal[1]
    cohortsim_version: str
    scenario: str
    scenario_fingerprint: str
    duration_s: float
    seeds: list[int]
    schedulers: dict[str, BaselineEntry]


def validate_baseline(data: Any, scenario: Scenario, source: str) -> None:
    """Refuse (ConfigError, exit 2) a file that is not a baseline of this scenario."""
    if not isinstance(data, dict) or data.get("kind") != BASELINE_KIND:
        raise ConfigError([f"{source}: not a cohortsim QoS baseline (kind != {BASELINE_KIND!r})"])
    read_document(QosBaseline, data, source, what="QoS baseline", version_field="schema_version",
                  version=SCHEMA_VERSION)
    if data["duration_s"] != scenario.duration_s:
        raise ConfigError([f"{source}: baseline was recorded over {data['duration_s']:g} s and this "
                           f"check would run {scenario.duration_s:g} s; drop --duration (the check "
                           "uses the baseline's) or record a baseline of that duration"])
    fp = fingerprint(scenario)
    if data.get("scenario_fingerprint") != fp:
        raise ConfigError([f"{source}: baseline was recorded for scenario {data.get('scenario')!r} "
                           f"(fingerprint {data.get('scenario_fingerprint')}), not for "
                           f"{scenario.name!r} as configured here (fingerprint {fp})"])


@dataclass
class Finding:
    """One (scheduler, robot, metric) comparison."""

    scheduler: str
    robot: str
    metric: str
    base: float
    new: float
    delta: float  # mean paired difference, new - base
    spread: float  # std of the paired differences
    limit: float
    regressed: bool

    def describe(self) -> str:
        return (f"{self.scheduler}/{self.robot} {self.metric}: {self.base:.4g} -> {self.new:.4g} "
                f"(paired mean change {self.delta:+.4g}, tolerance {self.limit:.4g})")


def check(baseline: dict[str, Any], scenario: Scenario, tolerance: dict[str, float],
          schedulers: dict[str, str] | None = None, jobs: int | None = None,
          progress: Progress = None) -> list[Finding]:
    """Rerun the baseline's schedulers (or replacements, by label) on its seeds and compare."""
    labels = {label: entry["scheduler"] for label, entry in baseline["schedulers"].items()}
    if schedulers:
        unknown = set(schedulers) - set(labels)
        if unknown:
            raise ConfigError([f"--schedulers: {', '.join(sorted(unknown))} not in the baseline "
                               f"(it has {', '.join(labels)})"])
        labels.update(schedulers)
    values = _collect(scenario, labels, list(baseline["seeds"]), jobs, progress)
    findings = []
    for label, entry in baseline["schedulers"].items():
        for robot, metrics in entry["robots"].items():
            for m in METRICS:
                base = metrics[m]["values"]
                new = values[label][robot][m]
                diffs = [b - a for a, b in zip(base, new, strict=True)]
                delta = sum(diffs) / len(diffs)
                spread = _stats(diffs)["std"]
                b_mean, n_mean = sum(base) / len(base), sum(new) / len(new)
                tol = tolerance[m]
                limit = tol * abs(b_mean) if m in RELATIVE else tol
                # a regression is a change in the direction the catalogue calls worse
                bad = delta < -limit if GATED[m].higher_is_better else delta > limit
                findings.append(Finding(label, robot, m, b_mean, n_mean, delta, spread, limit, bad))
    return findings


def junit_xml(findings: list[Finding], suite: str = "cohortsim-qos") -> str:
    """JUnit XML: one test case per (scheduler, robot, metric), failed when it regressed."""
    root = ET.Element("testsuite", name=suite, tests=str(len(findings)),
                      failures=str(sum(f.regressed for f in findings)), errors="0")
    for f in findings:
        case = ET.SubElement(root, "testcase", classname=f"{suite}.{f.scheduler}.{f.robot}", name=f.metric)
        if f.regressed:
            ET.SubElement(case, "failure", message=f.describe(), type="QoSRegression").text = f.describe()
    return ET.tostring(root, encoding="unicode", xml_declaration=True)
