"""The CI QoS gate: record a baseline, rerun with the same seeds, flag regressions.

Common random numbers make the comparison paired and tight: with the same seeds, arrivals,
service quantiles, failures and shadowing are identical, so a scheduler that did not change
reproduces its baseline exactly and any difference is the change's own effect.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Annotated, Any, Literal
from xml.etree import ElementTree as ET

from pydantic import Field

from cohortsim.config.documents import Document, read_document
from cohortsim.config.fingerprint import fingerprint
from cohortsim.config.scenario import Scenario
from cohortsim.core.errors import ConfigError
from cohortsim.core.version import __version__
from cohortsim.experiments.compare import compare
from cohortsim.metrics.catalogue import Metric, metric
from cohortsim.protocol.registry import SchedulerError, check_named_in_file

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
             jobs: int | None, progress: Progress = None, backend: str = "local",
             ray_address: str | None = None) -> dict[str, dict[str, dict[str, list[float]]]]:
    """label -> robot -> metric -> per-seed values."""
    impls = list(dict.fromkeys(schedulers.values()))
    result = compare(scenario, impls, seeds, jobs=jobs, progress=progress, backend=backend,
                     ray_address=ray_address)
    out: dict[str, dict[str, dict[str, list[float]]]] = {}
    for label, impl in schedulers.items():
        per_seed = [robot_metrics(s) for s in result.results[result.names[impl]]]
        out[label] = {robot: {m: [ps[robot][m] for ps in per_seed] for m in METRICS}
                      for robot in per_seed[0]}
    return out


def make_baseline(scenario: Scenario, schedulers: dict[str, str], seeds: list[int],
                  jobs: int | None = None, progress: Progress = None, backend: str = "local",
                  ray_address: str | None = None) -> dict[str, Any]:
    """A QoS baseline: each scheduler (by label) run on each seed, its gated metrics per robot
    and seed, and the fingerprint of the scenario they were recorded on. ``backend="ray"``
    runs them as Ray tasks; the baseline is the same."""
    values = _collect(scenario, schedulers, seeds, jobs, progress, backend, ray_address)
    return {
        "kind": BASELINE_KIND, "schema_version": SCHEMA_VERSION, "cohortsim_version": __version__,
        "scenario": scenario.name, "scenario_fingerprint": fingerprint(scenario),
        "duration_s": scenario.duration_s, "seeds": seeds,
        "schedulers": {label: {"scheduler": schedulers[label],
                               "robots": {r: {m: _stats(v) for m, v in ms.items()} for r, ms in robots.items()}}
                       for label, robots in values.items()},
    }


Finite = Annotated[float, Field(strict=True, allow_inf_nan=False)]
"""A JSON number that is a real value (NaN and infinities would compare as no change)."""


class MetricStats(Document):
    """One metric of one robot over the baseline's seeds."""

    values: list[Finite] = Field(min_length=1)
    mean: Finite
    std: Annotated[float, Field(strict=True, ge=0, allow_inf_nan=False)]


class BaselineEntry(Document):
    scheduler: str = Field(min_length=1)
    robots: dict[str, dict[Literal["success_rate", "latency_p95_s", "energy_wh", "soc_drop_pct"], MetricStats]] = (
        Field(min_length=1))


class QosBaseline(Document):
    """``qos.json``: what ``cohortsim baseline`` records and ``cohortsim check`` compares against."""

    kind: Literal["cohortsim-qos-baseline"]
    schema_version: Literal[1]
    cohortsim_version: str
    scenario: str
    scenario_fingerprint: str
    duration_s: Annotated[float, Field(strict=True, gt=0, allow_inf_nan=False)]
    seeds: list[Annotated[int, Field(strict=True, ge=0)]] = Field(min_length=1)
    schedulers: dict[str, BaselineEntry] = Field(min_length=1)


def read_baseline(data: Any, source: str) -> QosBaseline:
    """The baseline's own checks, before anything runs (ConfigError, exit 2): its form and
    types, finite values, distinct seeds and one value per seed for every robot and metric."""
    if not isinstance(data, dict) or data.get("kind") != BASELINE_KIND:
        raise ConfigError([f"{source}: not a cohortsim QoS baseline (kind != {BASELINE_KIND!r})"])
    doc = read_document(QosBaseline, data, source, what="QoS baseline", version_field="schema_version",
                        version=SCHEMA_VERSION)
    problems = []
    if len(set(doc.seeds)) != len(doc.seeds):
        problems.append(f"seeds: {doc.seeds} repeats a seed (each seed is one paired run)")
    for label, entry in doc.schedulers.items():
        for robot, metrics in entry.robots.items():
            where = f"schedulers.{label}.robots.{robot}"
            missing = [m for m in METRICS if m not in metrics]
            if missing:
                problems.append(f"{where}: {', '.join(missing)} missing (a baseline gates {', '.join(METRICS)})")
            for m, stats in metrics.items():
                if len(stats.values) != len(doc.seeds):
                    problems.append(f"{where}.{m}.values: {len(stats.values)} values for "
                                    f"{len(doc.seeds)} seeds (one per seed)")
    if problems:
        raise ConfigError(problems, source=source)
    return doc


def validate_baseline(data: Any, scenario: Scenario, source: str, allow_plugins: bool = False,
                      replaced: set[str] = frozenset()) -> None:  # type: ignore[assignment]
    """Refuse (ConfigError, exit 2) a file that is not a baseline of this scenario: besides
    ``read_baseline``'s checks, every robot of the scenario must be in it (and no other), and a
    ``module:Class`` scheduler it names is imported only with ``allow_plugins`` (or when the
    command line replaces it, a label in ``replaced``)."""
    doc = read_baseline(data, source)
    if doc.duration_s != scenario.duration_s:
        raise ConfigError([f"{source}: baseline was recorded over {doc.duration_s:g} s and this "
                           f"check would run {scenario.duration_s:g} s; drop --duration (the check "
                           "uses the baseline's) or record a baseline of that duration"])
    fp = fingerprint(scenario)
    if doc.scenario_fingerprint != fp:
        raise ConfigError([f"{source}: baseline was recorded for scenario {doc.scenario!r} "
                           f"(fingerprint {doc.scenario_fingerprint}), not for "
                           f"{scenario.name!r} as configured here (fingerprint {fp})"])
    hosts = [m.id for m in scenario.fleet if m.role == "host"]
    problems = []
    for label, entry in doc.schedulers.items():
        where = f"schedulers.{label}.robots"
        gone = [h for h in hosts if h not in entry.robots]
        extra = [r for r in entry.robots if r not in hosts]
        if gone:
            problems.append(f"{where}: {', '.join(gone)} missing (every robot of {scenario.name!r} is gated: "
                            f"{', '.join(hosts)})")
        if extra:
            problems.append(f"{where}: {', '.join(extra)} is not a robot of {scenario.name!r} "
                            f"(its robots: {', '.join(hosts)})")
        if label not in replaced:
            try:
                check_named_in_file(entry.scheduler, "import" if allow_plugins else "refuse")
            except SchedulerError as exc:
                problems.append(f"schedulers.{label}.scheduler: {exc}")
    if problems:
        raise ConfigError(problems, source=source)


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
          progress: Progress = None, backend: str = "local", ray_address: str | None = None) -> list[Finding]:
    """Rerun the baseline's schedulers (or replacements, by label) on its seeds and compare."""
    labels = {label: entry["scheduler"] for label, entry in baseline["schedulers"].items()}
    if schedulers:
        unknown = set(schedulers) - set(labels)
        if unknown:
            raise ConfigError([f"--schedulers: {', '.join(sorted(unknown))} not in the baseline "
                               f"(it has {', '.join(labels)})"])
        labels.update(schedulers)
    values = _collect(scenario, labels, list(baseline["seeds"]), jobs, progress, backend, ray_address)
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
