"""Reading YAML into validated models; bundled data lookup; dotted-path edits.

Every failure here becomes a :class:`ConfigError` whose lines name the YAML path, so the CLI
can print them and exit 2 without a traceback.
"""

from __future__ import annotations

import functools
import math
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from cohortsim.config import bounded
from cohortsim.config.device import DeviceProfile
from cohortsim.config.scenario import FleetMember, Scenario, TraceMobility, WaypointMobility
from cohortsim.config.trace import read_trace, trace_problems
from cohortsim.config.workload import STAGES
from cohortsim.core.errors import (
    ConfigError,
    did_you_mean,
    format_validation_error,
    join_key,
    member,
    one_line,
)

DEFAULT_SCENARIO = "paper-3robots"


def data_dir(kind: str) -> Path:
    """Folder of bundled ``devices``, ``scenarios`` or ``policies``.

    An installed wheel carries them under ``cohortsim/_data``; a source checkout has them at
    the repository root.
    """
    packaged = Path(str(resources.files("cohortsim"))) / "_data" / kind
    if packaged.is_dir():
        return packaged
    return Path(__file__).resolve().parents[2] / kind


def bundled_scenarios() -> dict[str, Path]:
    """Bundled scenario names (file stem) mapped to their files."""
    root = data_dir("scenarios")
    # by folder, then name: a variant (paper-3robots-stage) after the scenario it varies
    return {p.stem: p for p in sorted(root.rglob("*.yaml"), key=lambda p: (p.parent, p.stem))}


@functools.cache
def bundled_devices() -> dict[str, Path]:
    """Bundled device profile names mapped to their files (the package's own, fixed). A profile
    in a subfolder is named by its path without the suffix: ``stage/husky`` is the stage model's
    Husky (``devices/stage/husky.yaml``)."""
    root = data_dir("devices")
    return {p.relative_to(root).with_suffix("").as_posix(): p for p in sorted(root.rglob("*.yaml"))}


def read_yaml(path: Path) -> Any:
    """Parse a YAML file, turning I/O and syntax errors into a one-line ConfigError. Only a
    regular file of at most 8 MiB is read; duplicate keys and alias bombs are refused
    (``config.bounded``)."""
    text = bounded.read_text(path)
    try:
        return bounded.load_yaml(text)
    except yaml.YAMLError as exc:
        raise ConfigError([_yaml_problem(exc)], source=str(path)) from None
    except RecursionError:
        raise ConfigError(["(top level): malformed YAML (nested too deeply)"], source=str(path)) from None


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """``line L, column C: malformed YAML (problem; context at line ...)``."""
    mark = getattr(exc, "problem_mark", None)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else "(top level): "
    problem = getattr(exc, "problem", None) or str(exc).strip() or "unreadable"
    context = getattr(exc, "context", None)
    cmark = getattr(exc, "context_mark", None)
    if context and cmark is not None and (mark is None or (cmark.line, cmark.column) != (mark.line, mark.column)):
        problem += f"; {context} at line {cmark.line + 1}, column {cmark.column + 1}"
    return f"{where}malformed YAML ({problem})"


def resolve_scenario_path(name_or_path: str | Path | None) -> Path:
    """A path as given, or a bundled scenario by name (default: the paper's 3-robot scenario)."""
    if name_or_path is None:
        name_or_path = DEFAULT_SCENARIO
    candidate = Path(name_or_path)
    try:
        exists = candidate.exists()
    except (OSError, ValueError):  # a NUL byte or an over-long name
        exists = False
    if candidate.suffix in (".yaml", ".yml") or exists:
        if not exists:
            raise ConfigError([f"file not found: {candidate}"])
        return candidate
    bundled = bundled_scenarios()
    if str(name_or_path) in bundled:
        return bundled[str(name_or_path)]
    name = str(name_or_path)
    if name.lower() in ("true", "false", "yes", "no", "on", "off"):
        raise ConfigError([f"unknown scenario {name!r}: flags such as --json take no value "
                           f"(write --json, not --json {name})"])
    raise ConfigError([f"unknown scenario {name!r}: not a file and not bundled "
                       f"(bundled: {', '.join(bundled)}){did_you_mean(name, bundled)}"])


_PROFILES: dict[tuple[str, int, int], DeviceProfile] = {}
"""Validated profiles by (file, mtime, size): sweeps, fleets of one model and env resets read
each file once. An edited file has a new mtime or size and is read again."""


def load_device(name_or_path: str, base_dir: Path | None = None) -> DeviceProfile:
    """A device profile by bundled name or by path (relative paths resolve against base_dir).

    Profiles are shared, read-only objects: derive a changed one with ``model_copy``."""
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        devices = bundled_devices()
        if name_or_path not in devices:
            raise ConfigError([f"unknown device profile {name_or_path!r} (bundled: {', '.join(devices)})"])
        path = devices[name_or_path]
    elif base_dir is not None and not path.is_absolute():
        path = base_dir / path
    try:
        st = path.stat()
        key = (str(path.resolve()), st.st_mtime_ns, st.st_size)
    except (OSError, ValueError):
        key = None  # read_yaml reports the problem
    if key is not None and key in _PROFILES:
        return _PROFILES[key]
    profile = validate_device(read_yaml(path), source=str(path))
    if key is not None:
        _PROFILES[key] = profile
    return profile


def validate_device(data: Any, source: str | None = None) -> DeviceProfile:
    """Validate a device profile mapping; unknown stage names are errors."""
    if not isinstance(data, dict):
        raise ConfigError(["(top level): expected a mapping of device fields"], source=source)
    try:
        profile = DeviceProfile.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, data, DeviceProfile), source=source) from None
    bad = [f"{join_key('stages', s)}: unknown stage (known: {', '.join(STAGES)})" for s in profile.stages if s not in STAGES]
    if bad:
        raise ConfigError(bad, source=source)
    return profile


def load_scenario(name_or_path: str | Path | None = None) -> Scenario:
    """Load and fully validate a scenario (schema, cross-references, device profiles)."""
    path = resolve_scenario_path(name_or_path)
    data = read_yaml(path)
    return validate_scenario(data, source=str(path))


def validate_scenario(data: Any, source: str | None = None, base_dir: Path | None = None) -> Scenario:
    """Validate a scenario mapping: schema first, then the checks that span fields."""
    if not isinstance(data, dict):
        raise ConfigError(["(top level): expected a mapping of scenario fields"], source=source)
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, data, Scenario), source=source) from None
    if base_dir is None and source is not None:
        base_dir = Path(source).parent
    problems = cross_check(scenario, base_dir)
    if problems:
        raise ConfigError(problems, source=source)
    scenario._base_dir = base_dir
    return scenario


def portable_dump(scenario: Scenario) -> dict[str, Any]:
    """The scenario as plain data that reads the same from any folder: profile files and trace
    files named relative to the scenario's folder are made absolute (a run folder's copy of the
    scenario does not sit beside them)."""
    data = scenario.model_dump(mode="json")
    base = scenario.base_dir
    if base is None:
        return data
    for entry in data["fleet"]:
        prof = Path(entry["profile"])
        if prof.suffix in (".yaml", ".yml") and not prof.is_absolute():
            entry["profile"] = str((base / prof).resolve())
        mob = entry.get("mobility") or {}
        if mob.get("kind") == "trace" and not Path(mob["file"]).is_absolute():
            mob["file"] = str((base / mob["file"]).resolve())
    return data


def resolve_profiles(scenario: Scenario, base_dir: Path | None = None) -> dict[str, DeviceProfile]:
    """Device id -> profile, with the member's battery overrides applied."""
    out: dict[str, DeviceProfile] = {}
    for m in scenario.fleet:
        profile = load_device(m.profile, base_dir)
        if m.battery is not None:
            changes = {k: v for k, v in m.battery.model_dump().items() if v is not None}
            profile = profile.model_copy(update={"battery": profile.battery.model_copy(update=changes)})
        out[m.id] = profile
    return out


def cross_check(scenario: Scenario, base_dir: Path | None) -> list[str]:
    """Checks that pydantic cannot express field by field; one message per problem, the fleet's
    members first (in fleet order), then the network, then what names a device or pipeline."""
    problems: list[str] = []
    seen: set[str] = set()
    for i, m in enumerate(scenario.fleet):
        where = "fleet" + member(scenario.fleet, i)
        if m.id in seen:
            problems.append(f"{where}.id: duplicate device id {m.id!r}")
        seen.add(m.id)
        problems += _member_problems(scenario, m, where, base_dir)
        problems += _pipeline_problems(m, where)
    problems += _network_problems(scenario)
    problems += _reference_problems(scenario, seen)
    return problems


def _inside(scenario: Scenario, p: list[float]) -> bool:
    w, h = scenario.area.width_m, scenario.area.height_m
    return all(math.isfinite(v) for v in p) and 0 <= p[0] <= w and 0 <= p[1] <= h


def _member_problems(scenario: Scenario, m: FleetMember, where: str, base_dir: Path | None) -> list[str]:
    """One member's profile, position, path and speed, and whether its role fits its pipelines."""
    problems: list[str] = []
    w, h = scenario.area.width_m, scenario.area.height_m
    try:
        profile = load_device(m.profile, base_dir)
    except ConfigError as exc:
        inner = f"{exc.source}: " if exc.source else ""
        problems.extend(f"{where}.profile: {inner}{p}" for p in exc.problems)
        profile = None
    if not _inside(scenario, m.position_m):
        problems.append(f"{where}.position_m: {m.position_m} is outside the area {w} x {h} m")
    if isinstance(m.mobility, WaypointMobility):
        for j, p in enumerate(m.mobility.points_m):
            if not _inside(scenario, p):
                problems.append(f"{where}.mobility.points_m[{j}]: waypoint {p} is outside the area {w} x {h} m")
    if isinstance(m.mobility, TraceMobility):
        problems.extend(_check_trace(m, where, base_dir, w, h, profile))
    speed = getattr(m.mobility, "speed_mps", None) or getattr(m.mobility, "speed_max_mps", None)
    if profile is not None and speed is not None and speed > profile.mobility.max_speed_mps + 1e-9:
        problems.append(f"{where}.mobility: speed {speed} m/s exceeds the profile's max_speed_mps "
                        f"{profile.mobility.max_speed_mps}")
    if m.role == "executor" and m.pipelines:
        problems.append(f"{where}.pipelines: an executor-only device runs no pipelines")
    if m.role == "host" and not m.pipelines:
        problems.append(f"{where}.pipelines: a host needs at least one pipeline")
    return problems


def _pipeline_problems(m: FleetMember, where: str) -> list[str]:
    """A member's pipelines: unique names, known stages, sizes only for their own stages."""
    problems: list[str] = []
    names: set[str] = set()
    for j, p in enumerate(m.pipelines):
        at = f"{where}.pipelines{member(m.pipelines, j)}"
        if p.name in names:
            problems.append(f"{at}.name: duplicate pipeline {p.name!r}")
        names.add(p.name)
        for k, s in enumerate(p.stages):
            if s not in STAGES:
                problems.append(f"{at}.stages[{k}]: unknown stage {s!r} (known: {', '.join(STAGES)})")
        for s in p.input_bytes:
            if s not in p.stages:
                problems.append(f"{join_key(f'{at}.input_bytes', s)}: not a stage of this pipeline")
    return problems


def _network_problems(scenario: Scenario) -> list[str]:
    net = scenario.network
    if net.topology != "access_point":
        return []
    if net.access_point_position_m is None:
        return ["network.access_point_position_m: required when topology is access_point"]
    if not _inside(scenario, net.access_point_position_m):
        return [f"network.access_point_position_m: {net.access_point_position_m} is outside the area"]
    return []


def _reference_problems(scenario: Scenario, devices: set[str]) -> list[str]:
    """Faults and constraints that name a device, a host or a pipeline the fleet lacks."""
    problems: list[str] = []
    for i, f in enumerate(scenario.faults.scheduled):
        if f.device not in devices:
            problems.append(f"faults.scheduled[{i}].device: unknown device {f.device!r}")
    for i, f in enumerate(scenario.faults.random):
        if f.device != "*" and f.device not in devices:
            problems.append(f"faults.random[{i}].device: unknown device {f.device!r}")
    for dev in scenario.constraints.energy_w:
        if dev not in devices:
            problems.append(f"constraints.energy_w.{dev}: unknown device {dev!r}")
    pipes = {p.name for m in scenario.fleet for p in m.pipelines}
    for name in scenario.constraints.pipeline_miss_rate:
        if name not in pipes:
            problems.append(f"constraints.pipeline_miss_rate.{name}: no pipeline named {name!r} "
                            f"(the scenario's: {', '.join(sorted(pipes)) or 'none'})")
    hosts = [m.id for m in scenario.fleet if m.role == "host"]
    for dev in scenario.constraints.host_miss_rate:
        if dev not in hosts:
            problems.append(f"constraints.host_miss_rate.{dev}: not a host of the fleet "
                            f"(its hosts: {', '.join(hosts) or 'none'})")
    if not hosts:
        problems.append("fleet: needs at least one host")
    return problems


def _check_trace(m: FleetMember, where: str, base_dir: Path | None, w: float, h: float,
                 profile: DeviceProfile | None) -> list[str]:
    """Read a ``trace`` mobility's samples and check them; on success they are kept on the
    config (from t = 0) and ``file`` becomes the absolute path, so a resolved scenario written
    elsewhere still finds it."""

    cfg = m.mobility
    path = Path(cfg.file).expanduser()
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    if not path.exists():
        return [f"{where}.mobility.file: {path} not found"]
    try:
        samples = read_trace(path, cfg.device or m.id)
    except ConfigError as exc:
        return [f"{where}.mobility.file: {one_line(p)}" for p in exc.problems]
    max_speed = profile.mobility.max_speed_mps if profile is not None else None
    problems = trace_problems(samples, f"{where}.mobility.file", m.position_m, w, h, max_speed)
    if not problems:
        t0 = samples[0][0]
        cfg._samples = [(t - t0, x, y) for t, x, y in samples]
        cfg.file = str(path.resolve())
    return problems


def _step(node: Any, key: str, path: str) -> tuple[Any, Any]:
    """One dotted-path step: a mapping key, a list index, or a list element's id/name.

    A key that is not there is refused as validation refuses it (``unknown key``, with the
    closest field); an unknown id or name lists the elements' ids (or names)."""
    if isinstance(node, dict):
        if key not in node:
            raise ConfigError([f"{path}: unknown key{did_you_mean(key, [str(k) for k in node])}"])
        return node, key
    if isinstance(node, list):
        if key.lstrip("-").isdigit():
            idx = int(key)
            if not -len(node) <= idx < len(node):
                raise ConfigError([f"{path}: index out of range"])
            return node, idx
        for idx, item in enumerate(node):
            if isinstance(item, dict) and key in (item.get("id"), item.get("name")):
                return node, idx
        labels = [str(item.get("id") or item.get("name")) for item in node
                  if isinstance(item, dict) and (item.get("id") or item.get("name"))]
        known = f" (known: {', '.join(labels)})" if labels else ""
        raise ConfigError([f"{path}: no element with id or name {key!r}{known}{did_you_mean(key, labels)}"])
    raise ConfigError([f"{path}: cannot descend into a {type(node).__name__}"])


def with_changes(scenario: Scenario, changes: dict[str, Any], base_dir: Path | None = None) -> Scenario:
    """A validated copy of ``scenario`` with dotted-path fields replaced.

    Paths address list elements by id or name, e.g. ``fleet.jackal.battery.capacity_wh`` or
    ``fleet.spot.pipelines.clip.fps``. A missing optional sub-mapping (``battery``) is created.
    """
    data = scenario.model_dump()  # a fresh tree of plain values: editing it leaves the scenario alone
    for dotted, value in changes.items():
        parts = dotted.split(".")
        node: Any = data
        for depth, part in enumerate(parts[:-1]):
            here = ".".join(parts[: depth + 1])
            container, key = _step(node, part, here)
            if container[key] is None:
                container[key] = {}
            node = container[key]
        last = parts[-1]
        if isinstance(node, dict):
            node[last] = value  # new keys are caught as "unknown key" by validation below
        else:
            container, key = _step(node, last, dotted)
            container[key] = value
    return validate_scenario(data, base_dir=base_dir or scenario.base_dir)
