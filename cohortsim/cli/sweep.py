"""``cohortsim sweep`` and ``cohortsim plot-sweep``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cohortsim.cli import app


@app.command()
def sweep(
    sweep_file: Annotated[Path, typer.Argument(help="Sweep YAML (base scenario, parameters, schedulers, seeds).")],
    jobs: Annotated[int | None, typer.Option(help="Worker processes (default: the core count).", min=1)] = None,
    backend: Annotated[str, typer.Option(help="local (process pool) or ray.")] = "local",
    ray_address: Annotated[str | None, typer.Option(help="Address of an existing Ray cluster (default: start a local one).")] = None,
    out: Annotated[Path | None, typer.Option(help="Rows file (CSV); default results/<sweep name>.csv. Rerunning resumes it.")] = None,
) -> None:
    """Run every point x scheduler x seed; append one row per run as it finishes."""
    import sys

    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    from cohortsim.sweep.runner import run_sweep
    from cohortsim.sweep.spec import load_sweep

    if backend not in ("local", "ray"):
        raise typer.BadParameter(f"--backend must be local or ray (got {backend!r})")
    if backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise typer.BadParameter("--backend ray needs the ray extra: pip install 'cohortsim[ray]'") from None
    spec, base, resolved = load_sweep(sweep_file)
    rows_path = out or Path("results") / f"{spec.name}.csv"
    with Progress(TextColumn(f"[bold]{spec.name}"), BarColumn(), MofNCompleteColumn(),
                  TimeRemainingColumn(), disable=not sys.stderr.isatty()) as bar:
        task = bar.add_task("runs", total=None)
        ran, skipped = run_sweep(spec, base, resolved, rows_path, jobs=jobs, backend=backend,
                                 ray_address=ray_address,
                                 progress=lambda k, n: bar.update(task, completed=k, total=n))
    typer.echo(f"{spec.name}: {ran} runs done, {skipped} already in {rows_path}")


@app.command("plot-sweep")
def plot_sweep(
    rows_file: Annotated[Path, typer.Argument(help="Rows CSV written by `cohortsim sweep`.")],
    metric: Annotated[str, typer.Option(help="Metric column, e.g. jackal.success_rate.")],
    param: Annotated[str, typer.Option(help="Parameter column (a swept dotted path).")],
    out: Annotated[Path | None, typer.Option(help="Figure path without extension (PNG and SVG are written).")] = None,
) -> None:
    """Draw a metric against a parameter per scheduler, with 95 % CI bands over seeds."""
    from cohortsim.plots import _save
    from cohortsim.plots.sweep import sweep_figure
    from cohortsim.sweep.rows import read_rows

    if not rows_file.is_file():
        raise typer.BadParameter(f"{rows_file} not found")
    rows = read_rows(rows_file)
    if not rows:
        raise typer.BadParameter(f"{rows_file} has no rows yet")
    for name, col in (("--metric", metric), ("--param", param)):
        if col not in rows[0]:
            raise typer.BadParameter(f"{name} {col!r} is not a column of {rows_file}")
    stem = out or rows_file.with_suffix("")
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = _save(sweep_figure(rows, metric, param), stem.parent, stem.name)
    typer.echo("wrote " + ", ".join(str(p) for p in paths))
