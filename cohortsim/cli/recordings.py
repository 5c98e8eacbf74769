"""``cohortsim export`` and ``cohortsim calibrate``: runs out as recordings, recordings in as
profiles (docs/recordings.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cohortsim.calibration import report
from cohortsim.calibration.fit_profile import PARTS
from cohortsim.calibration.fit_profile import calibrate as fit
from cohortsim.cli import app
from cohortsim.config.loading import load_device, load_scenario
from cohortsim.config.scenario import Network
from cohortsim.core import atomic
from cohortsim.core.errors import ConfigError
from cohortsim.formats.read import read_recording
from cohortsim.recordings import export as ex


@app.command()
def export(
    folder: Annotated[Path, typer.Argument(help="A folder written by `cohortsim run --out`.")],
    mcap: Annotated[Path | None, typer.Option("--mcap", help="Write a plain MCAP file (ros2msg schemas, CDR), as Foxglove reads it.")] = None,
    bag: Annotated[Path | None, typer.Option("--bag", help="Write a rosbag2 folder, as `ros2 bag` reads it.")] = None,
    storage: Annotated[str, typer.Option(help="Storage of --bag: mcap or sqlite3.")] = "mcap",
    csv: Annotated[Path | None, typer.Option("--csv", help="Write the CSV layout (one file per table) into this folder.")] = None,
    force: Annotated[bool, typer.Option("--force", help="Replace an existing --mcap file that is not an MCAP recording.")] = False,
) -> None:
    """Write a simulated run as a ROS 2 recording: odometry, battery, diagnostics, links, stage events."""

    if storage not in ("mcap", "sqlite3"):
        raise typer.BadParameter(f"--storage must be mcap or sqlite3 (got {storage!r})")
    targets = [t for t in (mcap, bag, csv) if t is not None]
    if not targets:
        raise typer.BadParameter("give at least one of --mcap FILE, --bag DIR, --csv DIR")
    for t in (bag, csv):
        if t is not None and t.exists() and (not t.is_dir() or any(t.iterdir())):
            raise typer.BadParameter(f"{t} exists and is not an empty folder (choose a new one)")
    if mcap is not None:  # an MCAP recording may be replaced (re-exported); anything else is yours
        atomic.check_file_target(mcap, force, atomic.starts_with(b"\x89MCAP0\r\n"), "export", "--mcap")
    tables = ex.tables_from_run(folder)
    if mcap is not None:
        n = ex.write_mcap(tables, mcap)
        typer.echo(f"wrote {mcap} ({n} messages)")
    if bag is not None:
        n = ex.write_bag(tables, bag, storage)
        typer.echo(f"wrote {bag} (rosbag2, {storage} storage, {n} messages)")
    if csv is not None:
        n = ex.write_csv(tables, csv)
        typer.echo(f"wrote {csv} (CSV layout, {n} rows)")


@app.command()
def calibrate(
    recordings: Annotated[list[Path], typer.Argument(help="Recordings: rosbag2 folders, .mcap files or CSV / Parquet folders.")],
    profile: Annotated[str, typer.Option("--profile", help="Base profile (bundled name or YAML path): what the recordings do not inform stays as it is.")],
    out: Annotated[Path, typer.Option("--out", help="Profile YAML to write (its report goes to OUT-stem.calibration/).")],
    device: Annotated[str | None, typer.Option(help="The device to fit (default: the only one recorded).")] = None,
    scenario: Annotated[str | None, typer.Option(help="Scenario whose network settings (access point power, reference distance) the radio fits start from (default: the defaults).")] = None,
    empirical: Annotated[bool, typer.Option("--empirical", help="Service times as the measured samples (empirical), not log-normal fits.")] = False,
    keep: Annotated[list[str] | None, typer.Option("--keep", help="Leave a part as in the base profile: service, power, platform, battery or radio (repeatable).")] = None,
    report_dir: Annotated[Path | None, typer.Option("--report-dir", help="Folder for the report and figures (default: OUT-stem.calibration/).")] = None,
    name: Annotated[str | None, typer.Option(help="Name of the fitted profile (default: OUT's stem).")] = None,
    force: Annotated[bool, typer.Option("--force", help="Replace --out and --report-dir even if calibrate did not write them.")] = False,
) -> None:
    """Fit a device profile (and the radio's parameters) to recordings of a robot."""

    keep_t = tuple(keep or [])
    bad = [k for k in keep_t if k not in PARTS]
    if bad:
        raise typer.BadParameter(f"--keep {bad[0]!r}: must be one of {', '.join(PARTS)}")
    if out.suffix not in (".yaml", ".yml"):
        raise typer.BadParameter(f"--out must end in .yaml (got {out})")
    report.check_targets(out, report_dir, force)  # before the fits: refuse at once, not after them
    base = load_device(profile)
    network = load_scenario(scenario).network if scenario is not None else Network()
    tables = [read_recording(p) for p in recordings]
    devices = sorted({d for t in tables for d in t.devices()})
    if device is None:
        if len(devices) != 1:
            raise ConfigError([f"--device: the recordings hold {', '.join(devices) or 'no device'}; say which to fit"])
        device = devices[0]
    cal = fit(tables, device, base, network, name=name or out.stem, empirical=empirical, keep=keep_t)
    base_tree = {**base.model_dump(mode="json"), "network": network.model_dump(mode="json")}
    written, folder = report.write(cal, out, report_dir, [str(p) for p in recordings], base_tree, profile, force)
    for w in cal.warnings:
        typer.echo(f"warning: {w}", err=True)
    typer.echo(f"fitted {len(cal.fits)} models to {device}: wrote {written} and {folder}/ "
               "(report.md, calibration.json, network.yaml, figures)")
