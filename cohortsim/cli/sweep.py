"""``cohortsim sweep`` and ``cohortsim plot-sweep``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cohortsim.cli import (
    BackendOption,
    RayAddressOption,
    app,
    check_backend_flag,
    check_duration,
    reports_interrupts,
)
from cohortsim.cli.progress import RunProgress
from cohortsim.config.loading import validate_scenario
from cohortsim.core import atomic
from cohortsim.experiments.fleetgen import generate_fleet
from cohortsim.experiments.sweep.rows import parameter_columns, read_rows
from cohortsim.experiments.sweep.runner import run_sweep
from cohortsim.experiments.sweep.spec import load_sweep


@app.command()
@reports_interrupts
def sweep(
    sweep_file: Annotated[Path, typer.Argument(help="Sweep YAML (base scenario, parameters, schedulers, seeds).")],
    jobs: Annotated[int | None, typer.Option(help="Worker processes (default: the core count).", min=1)] = None,
    backend: BackendOption = "local",
    ray_address: RayAddressOption = None,
    out: Annotated[Path | None, typer.Option(help="Rows file (CSV); default results/<sweep name>.csv. Rerunning resumes it.")] = None,
    dry_run: Annotated[bool, typer.Option("--dry-run", help="List the points and the runs, and run nothing.")] = False,
    allow_plugins: Annotated[bool, typer.Option("--allow-plugins", help="Import the module:Class schedulers the sweep file names (this runs their code).")] = False,
) -> None:
    """Run every point x scheduler x seed; append one row per run as it finishes."""

    check_backend_flag(backend)
    spec, base, resolved = load_sweep(sweep_file, plugins="import" if allow_plugins else "refuse")
    rows_path = out or Path("results") / f"{spec.name}.csv"
    if dry_run:
        for i, (params, _) in enumerate(resolved):
            typer.echo(f"point {i}: " + ", ".join(f"{k}={v!r}" for k, v in params.items()))
        seeds = spec.seed_list()
        typer.echo(f"{spec.name}: {len(resolved)} points x {len(spec.schedulers)} schedulers "
                   f"({', '.join(spec.schedulers)}) x {len(seeds)} seeds {seeds} = "
                   f"{len(resolved) * len(spec.schedulers) * len(seeds)} runs of {base.duration_s:g} s, "
                   f"rows to {rows_path}")
        return
    with RunProgress(spec.name, 0) as bar:
        def report(done: int, total: int) -> None:
            bar.total = total
            bar.update(done)

        ran, skipped = run_sweep(
            spec, base, resolved, rows_path, jobs=jobs, backend=backend, ray_address=ray_address,
            progress=report, stale=lambda n: typer.echo(
                f"{spec.name}: {n} rows in {rows_path} were computed from other inputs (the sweep, "
                "its base scenario or a profile changed); dropped, and run again", err=True))
    typer.echo(f"{spec.name}: {ran} runs done, {skipped} already in {rows_path}")


@app.command("plot-sweep")
def plot_sweep(
    rows_file: Annotated[Path, typer.Argument(help="Rows CSV written by `cohortsim sweep`.")],
    metric: Annotated[str, typer.Option(help="Metric column, e.g. jackal.success_rate; a comma list gives a panel each.")],
    param: Annotated[str, typer.Option(help="Parameter column (a swept dotted path).")],
    out: Annotated[Path | None, typer.Option(help="Figure path without extension (PNG and SVG are written).")] = None,
    force: Annotated[bool, typer.Option("--force", help="Replace the figure files if they exist.")] = False,
) -> None:
    """Draw metrics against a swept parameter, one line per scheduler, with 95 % CIs.

    The intervals are over seeds; a categorical parameter gets bars instead of lines. Existing
    figure files are replaced only with --force (nothing tells a figure of yours from ours)."""
    from cohortsim.plots import _save  # matplotlib: only when figures are drawn
    from cohortsim.plots.sweep import sweep_figure  # matplotlib: only when figures are drawn

    if not rows_file.is_file():
        raise typer.BadParameter(f"{rows_file} not found")
    rows = read_rows(rows_file)
    if not rows:
        raise typer.BadParameter(f"{rows_file} has no rows yet")
    metrics = [m.strip() for m in metric.split(",") if m.strip()]
    for name, col in [("--metric", m) for m in metrics] + [("--param", param)]:
        if col not in rows[0]:
            raise typer.BadParameter(f"{name} {col!r} is not a column of {rows_file}")
    stem = out or rows_file.with_suffix("")
    taken = [str(f) for ext in ("png", "svg") if (f := stem.with_name(f"{stem.name}.{ext}")).exists()]
    if taken and not force:
        raise typer.BadParameter(f"{' and '.join(taken)} exist; choose another --out or pass --force to replace them")
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = _save(sweep_figure(rows, metrics, param, parameter_columns(list(rows[0]))), stem.parent, stem.name)
    typer.echo("wrote " + ", ".join(str(p) for p in paths))


FLEET_HEADER = "# Written by `cohortsim fleet`"


@app.command()
def fleet(
    robots: Annotated[int, typer.Option(help="Robots (hosts), cycling husky, jackal, spot.", min=1)],
    out: Annotated[Path, typer.Option(help="Scenario YAML to write.")],
    executors: Annotated[int | None, typer.Option(help="Executor-only laptops (default robots // 10).", min=0)] = None,
    area: Annotated[str | None, typer.Option(help="WIDTHxHEIGHT in metres (default: ~25 m spacing).")] = None,
    seed: Annotated[int, typer.Option(help="Seed of placement and of the scenario.", min=0)] = 0,
    duration: Annotated[float, typer.Option(help="Simulated seconds.")] = 1800.0,
    max_bidders: Annotated[int, typer.Option(help="Radio neighbours called per auction.", min=1)] = 6,
    force: Annotated[bool, typer.Option("--force", help="Replace --out even if `cohortsim fleet` did not write it.")] = False,
) -> None:
    """Write a synthetic fleet scenario (random-waypoint robots, neighbour-limited auctions)."""
    import yaml

    atomic.check_file_target(out, force, atomic.starts_with(FLEET_HEADER), "fleet")

    size = None
    if area is not None:
        try:
            w, h = (float(v) for v in area.lower().split("x"))
            size = (w, h)
        except ValueError:
            raise typer.BadParameter(f"--area must be WIDTHxHEIGHT in metres, e.g. 200x150 (got {area!r})") from None
        if not (w > 0 and h > 0):
            raise typer.BadParameter("--area sides must be > 0")
    check_duration(duration)
    data = generate_fleet(robots, executors=executors, area=size, seed=seed, duration_s=duration,
                          max_bidders=max_bidders)
    validate_scenario(data)
    atomic.write_text(out, FLEET_HEADER + f" --robots {robots} --seed {seed}\n"
                      + yaml.safe_dump(data, sort_keys=False))
    typer.echo(f"wrote {out}: {robots} robots + {len(data['fleet']) - robots} executors in "
               f"{data['area']['width_m']:g} x {data['area']['height_m']:g} m")
