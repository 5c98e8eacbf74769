"""``cohortsim baseline`` and ``cohortsim check``: the CI QoS regression gate."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from cohortsim.cli import (
    SET_HELP,
    BackendOption,
    RayAddressOption,
    app,
    apply_sets,
    check_backend_flag,
    check_duration,
    reports_interrupts,
)
from cohortsim.cli.compare import parse_seeds
from cohortsim.cli.progress import RunProgress
from cohortsim.config import bounded
from cohortsim.config.loading import load_scenario, with_changes
from cohortsim.core import atomic
from cohortsim.core.errors import ConfigError
from cohortsim.experiments.gate import (
    BASELINE_KIND,
    DEFAULT_TOLERANCE,
    METRICS,
    check,
    junit_xml,
    make_baseline,
    read_baseline,
    validate_baseline,
)
from cohortsim.protocol.registry import resolve_scheduler


def _labels(text: str) -> dict[str, str]:
    """``auction,local`` or ``auction=mypkg.mod:Better`` -> {label: scheduler}."""
    out = {}
    for item in [s.strip() for s in text.split(",") if s.strip()]:
        label, _, impl = item.partition("=")
        out[label] = impl or label
        resolve_scheduler(out[label])
    if not out:
        raise typer.BadParameter("--schedulers is empty")
    return out


def _tolerance(text: str | None) -> dict[str, float]:
    tol = dict(DEFAULT_TOLERANCE)
    for item in [s.strip() for s in (text or "").split(",") if s.strip()]:
        key, sep, val = item.partition("=")
        if not sep or key not in METRICS:
            raise typer.BadParameter(f"--tolerance items are METRIC=VALUE with METRIC in {', '.join(METRICS)} (got {item!r})")
        try:
            tol[key] = float(val)
        except ValueError:
            raise typer.BadParameter(f"--tolerance {key}: {val!r} is not a number") from None
        if not tol[key] >= 0:
            raise typer.BadParameter(f"--tolerance {key}: must be >= 0")
    return tol


def _scenario(scenario: str | None, duration: float | None, sets: list[str] | None = None):
    check_duration(duration)
    sc = apply_sets(load_scenario(scenario), sets)
    return with_changes(sc, {"duration_s": duration}) if duration is not None else sc


@app.command()
@reports_interrupts
def baseline(
    scenario: Annotated[str | None, typer.Argument(help="Scenario YAML or bundled name (default: paper-3robots).")] = None,
    schedulers: Annotated[str, typer.Option(help="Comma list of schedulers (label=scheduler to rename).")] = "auction",
    seeds: Annotated[str, typer.Option(help="N (seeds 0..N-1) or a comma list.")] = "3",
    duration: Annotated[float | None, typer.Option(help="Simulated seconds (default: the scenario's).")] = None,
    jobs: Annotated[int | None, typer.Option(help="Worker processes.", min=1)] = None,
    backend: BackendOption = "local",
    ray_address: RayAddressOption = None,
    out: Annotated[Path, typer.Option(help="Baseline file to write.")] = Path("qos.json"),
    set_: Annotated[list[str] | None, typer.Option("--set", help=SET_HELP)] = None,
    force: Annotated[bool, typer.Option("--force", help="Replace --out even if it is not a baseline cohortsim wrote.")] = False,
) -> None:
    """Record per-robot success, p95 latency, energy and SoC drop (with their spread)."""
    check_backend_flag(backend)
    atomic.check_file_target(out, force, atomic.starts_with('{\n  "kind": "' + BASELINE_KIND + '"'), "baseline")
    sc = _scenario(scenario, duration, set_)
    labels, seed_list = _labels(schedulers), parse_seeds(seeds)
    with RunProgress("baseline", len(set(labels.values())) * len(seed_list)) as bar:
        data = make_baseline(sc, labels, seed_list, jobs=jobs or os.cpu_count(),
                             progress=lambda k, n: bar.update(k), backend=backend, ray_address=ray_address)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic.write_text(out, json.dumps(data, indent=2) + "\n")
    typer.echo(f"wrote {out}: {', '.join(data['schedulers'])} on {sc.name}, seeds {data['seeds']}")


@app.command("check")
@reports_interrupts
def check_cmd(
    scenario: Annotated[str | None, typer.Argument(help="Scenario YAML or bundled name (default: paper-3robots).")] = None,
    baseline_file: Annotated[Path, typer.Option("--baseline", help="A file written by `cohortsim baseline`.")] = Path("qos.json"),
    tolerance: Annotated[str | None, typer.Option(help="METRIC=VALUE,...: success_rate (abs), latency_p95_s and energy_wh (relative), soc_drop_pct (points).")] = None,
    schedulers: Annotated[str | None, typer.Option(help="Replace a baseline entry: label=scheduler,... (default: as recorded).")] = None,
    duration: Annotated[float | None, typer.Option(help="Must match the baseline's duration.")] = None,
    jobs: Annotated[int | None, typer.Option(help="Worker processes.", min=1)] = None,
    backend: BackendOption = "local",
    ray_address: RayAddressOption = None,
    junit: Annotated[Path | None, typer.Option(help="Also write JUnit XML here.")] = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help=SET_HELP)] = None,
    allow_plugins: Annotated[bool, typer.Option("--allow-plugins", help="Import the module:Class schedulers the baseline names (this runs their code).")] = False,
) -> None:
    """Rerun with the baseline's seeds; exit 0 (pass), 1 (regression), 2 (bad input)."""
    tol = _tolerance(tolerance)
    check_backend_flag(backend)
    if not baseline_file.exists():
        raise ConfigError([f"baseline not found: {baseline_file}"])
    text = bounded.read_text(baseline_file)
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise ConfigError([f"{baseline_file}: not JSON ({exc.__class__.__name__})"]) from None
    except RecursionError:
        raise ConfigError([f"{baseline_file}: not JSON (nested too deeply)"]) from None
    doc = read_baseline(data, str(baseline_file))  # the whole file is checked before anything runs
    sc = _scenario(scenario, duration if duration is not None else doc.duration_s, set_)
    replaced = _labels(schedulers) if schedulers else None
    validate_baseline(data, sc, str(baseline_file), allow_plugins, set(replaced or {}))
    impls = {**{k: v["scheduler"] for k, v in data["schedulers"].items()}, **(replaced or {})}
    with RunProgress("check", len(set(impls.values())) * len(data["seeds"])) as bar:
        findings = check(data, sc, tol, replaced, jobs=jobs or os.cpu_count(),
                         progress=lambda k, n: bar.update(k), backend=backend, ray_address=ray_address)
    table = Table(title=f"QoS check: {sc.name} against {baseline_file} (seeds {data['seeds']})")
    for col in ("scheduler", "robot", "metric", "baseline", "now", "paired change", "spread", "limit", "verdict"):
        table.add_column(col, justify="left" if col in ("scheduler", "robot", "metric", "verdict") else "right")
    for f in findings:
        table.add_row(f.scheduler, f.robot, f.metric, f"{f.base:.4g}", f"{f.new:.4g}", f"{f.delta:+.4g}",
                      f"{f.spread:.3g}", f"{f.limit:.3g}", "[red]REGRESSION" if f.regressed else "[green]ok")
    Console(width=None if sys.stdout.isatty() else 160).print(table)
    if junit is not None:
        junit.parent.mkdir(parents=True, exist_ok=True)
        junit.write_text(junit_xml(findings), encoding="utf-8")
    bad = [f for f in findings if f.regressed]
    for f in bad:
        print(f"regression: {f.describe()}", file=sys.stderr)
    if bad:
        raise SystemExit(1)
    typer.echo(f"pass: {len(findings)} checks within tolerance")
