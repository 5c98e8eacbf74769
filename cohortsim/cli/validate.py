"""``cohortsim validate``, ``cohortsim schema`` and ``cohortsim metrics``."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from cohortsim.cli import app
from cohortsim.config.device import DeviceProfile
from cohortsim.config.loading import (
    load_scenario,
    read_yaml,
    resolve_scenario_path,
    validate_device,
)
from cohortsim.config.scenario import Scenario
from cohortsim.experiments.gate import QosBaseline
from cohortsim.experiments.sweep.rows import SweepRow
from cohortsim.experiments.sweep.runner import plan
from cohortsim.experiments.sweep.spec import load_sweep
from cohortsim.metrics.catalogue import CATALOGUE
from cohortsim.metrics.summary import SummaryDocument
from cohortsim.rl.dataset import DatasetHeader

_DEVICE_KEYS = {"compute", "stages", "power", "thermal", "radio"}
"""Top-level keys that only a device profile has."""
_SCENARIO_KEYS = {"fleet", "area", "duration_s", "network", "faults"}
"""Top-level keys that only a scenario has."""
_SWEEP_KEYS = {"base", "parameters"}
"""Top-level keys that only a sweep file has."""


@app.command()
def validate(
    file: Annotated[str, typer.Argument(help="Scenario YAML (or bundled name), a device profile or a sweep file.")],
) -> None:
    """Check a scenario, device profile or sweep file; print each problem with its YAML path (exit 2)."""
    path = resolve_scenario_path(file)
    data = read_yaml(path)
    if isinstance(data, dict) and _SWEEP_KEYS <= data.keys() and "fleet" not in data:
        spec, base, resolved = load_sweep(path, plugins="form")  # validate never imports a plugin
        typer.echo(f"ok: sweep {spec.name!r} on {base.name!r}: {len(resolved)} points x "
                   f"{len(spec.schedulers)} schedulers x {len(spec.seed_list())} seeds = "
                   f"{len(plan(spec, resolved))} runs ({path})")
        plugins = [s for s in spec.schedulers if ":" in s]
        if plugins:
            typer.echo(f"note: {', '.join(plugins)} not imported (validate never runs plugin code; "
                       "`cohortsim sweep --allow-plugins` imports them)")
        return
    if isinstance(data, dict) and _DEVICE_KEYS & data.keys() and not _SCENARIO_KEYS & data.keys():
        profile = validate_device(data, source=str(path))
        typer.echo(f"ok: device profile {profile.name!r} ({path})")
        return
    sc = load_scenario(path)
    hosts = sum(1 for m in sc.fleet if m.role == "host")
    typer.echo(f"ok: scenario {sc.name!r}: {len(sc.fleet)} devices ({hosts} hosts), "
               f"{sc.duration_s:g} s ({path})")


def _schemas() -> dict[str, type]:
    """Every file cohortsim reads or writes, by the name ``cohortsim schema`` takes."""
    from cohortsim.rl.checkpoint import PolicyCard  # torch: only to check a policy card

    return {"scenario": Scenario, "device": DeviceProfile, "summary": SummaryDocument,
            "baseline": QosBaseline, "card": PolicyCard, "dataset": DatasetHeader,
            "sweep-row": SweepRow}


SCHEMA_KINDS = ("scenario", "device", "summary", "baseline", "card", "dataset", "sweep-row")


@app.command()
def schema(
    kind: Annotated[str, typer.Argument(help=f"One of: {', '.join(SCHEMA_KINDS)}.")] = "scenario",
) -> None:
    """Print the JSON Schema of a file cohortsim reads or writes.

    Kinds: scenario and device YAML (for editor completion), summary.json, the QoS baseline, a policy card, a dataset header, a sweep row."""
    if kind not in SCHEMA_KINDS:
        raise typer.BadParameter(f"KIND must be one of {', '.join(SCHEMA_KINDS)} (got {kind!r})")
    typer.echo(json.dumps(_schemas()[kind].model_json_schema(), indent=2))


@app.command()
def metrics(
    as_json: Annotated[bool, typer.Option("--json", help="Print the catalogue as JSON.")] = False,
) -> None:
    """List every metric a run summary reports: level, unit, which direction is better."""

    if as_json:
        typer.echo(json.dumps([{"level": m.level, "name": m.name, "unit": m.unit,
                                "higher_is_better": m.higher_is_better,
                                "description": m.description} for m in CATALOGUE], indent=2))
        return
    better = {True: "higher", False: "lower", None: "-"}
    for m in CATALOGUE:
        typer.echo(f"{m.level:9s} {m.name:18s} {m.unit:9s} {better[m.higher_is_better]:7s} {m.description}")
