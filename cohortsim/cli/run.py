"""``cohortsim run``: one scenario, one scheduler, one seed."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from cohortsim.api import run as run_api
from cohortsim.cli import SET_HELP, app, apply_sets, check_duration
from cohortsim.config.loading import load_scenario, with_changes
from cohortsim.core import atomic
from cohortsim.metrics.report import print_summary
from cohortsim.metrics.summary import read_summary
from cohortsim.protocol.registry import make_scheduler


def parse_options(pairs: list[str]) -> dict[str, object]:
    """KEY=VALUE strings to scheduler options (true/false, numbers, else text)."""
    out: dict[str, object] = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep or not key:
            raise typer.BadParameter(f"--option must be KEY=VALUE (got {pair!r})")
        low = text.lower()
        if low in ("true", "false"):
            out[key] = low == "true"
            continue
        try:
            out[key] = int(text)
        except ValueError:
            try:
                out[key] = float(text)
            except ValueError:
                out[key] = text
    return out


@app.command()
def run(
    scenario: Annotated[str | None, typer.Argument(help="Scenario YAML or bundled name (default: paper-3robots).")] = None,
    scheduler: Annotated[str, typer.Option("--scheduler", "-s", help="Scheduler name, plugin, or module:Class.")] = "auction",
    seed: Annotated[int | None, typer.Option(help="Root seed (default: the scenario's).", min=0)] = None,
    duration: Annotated[float | None, typer.Option(help="Simulated seconds (default: the scenario's).")] = None,
    out: Annotated[Path | None, typer.Option(help="The run folder: summary.json, trace.csv, telemetry.csv, scenario.yaml, command.txt and the figures.")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the summary JSON to stdout and nothing else.")] = False,
    option: Annotated[list[str] | None, typer.Option("--option", "-o", help="Scheduler option KEY=VALUE (repeatable), e.g. -o offload_penalty_s=0.05.")] = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help=SET_HELP)] = None,
    report: Annotated[bool, typer.Option("--report", help="Also write --out/report.html, one self-contained page.")] = False,
    force: Annotated[bool, typer.Option("--force", help="Write into --out even if it holds files cohortsim run did not write.")] = False,
    figures: Annotated[bool, typer.Option("--figures/--no-figures", help="Draw the figures into --out (PNG + SVG; `cohortsim plot` draws them later).")] = True,
) -> None:
    """Run a scenario and print its summary."""
    check_duration(duration)
    if report and out is None:
        raise typer.BadParameter("--report needs --out (the page is written into that folder)")
    sc = apply_sets(load_scenario(scenario), set_)
    if duration is not None:
        sc = with_changes(sc, {"duration_s": duration})
    sched = make_scheduler(scheduler, **parse_options(option or []))
    written = {"out_dir": out, "report": report, "force": force, "figures": figures}
    try:
        if json_out or not sys.stderr.isatty():
            summary = run_api(sc, sched, seed, **written)
        else:
            from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

            with Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                          TextColumn("{task.completed:.0f}/{task.total:.0f} s"), TimeRemainingColumn(),
                          transient=True) as bar:
                task = bar.add_task(f"{sc.name} / {sched.name}", total=sc.duration_s)
                summary = run_api(sc, sched, seed, progress=lambda t: bar.update(task, completed=t),
                                  **written)
    except OSError as exc:
        if out is None:
            raise
        raise typer.BadParameter(f"--out {out}: cannot write there ({exc.strerror or exc})") from None
    if json_out:
        sys.stdout.write(summary.to_json() + "\n")
        return
    print_summary(summary)
    for dev, entry in summary.devices.items():
        if "policy_profile" in entry:
            typer.echo(f"policy masking: {dev} ({entry['profile']}) bids with the {entry['policy_profile']} policy")
    if out is not None:
        drawn = ", ".join(sorted(p.stem for p in out.glob("*.png")))
        what = (f"and the figures {drawn} (PNG + SVG)" if figures
                else f"(no figures: `cohortsim plot {out}` draws them)")
        typer.echo(f"wrote {out}/summary.json, trace.csv, telemetry.csv, scenario.yaml, command.txt "
                   f"{what}" + (f"; {out / 'report.html'}" if report else ""))


@app.command()
def replay(
    folder: Annotated[Path, typer.Argument(help="A folder written by `cohortsim run --out`.")],
    out: Annotated[Path | None, typer.Option(help="GIF to write (default: FOLDER/replay.gif).")] = None,
    fps: Annotated[int, typer.Option(help="Frames per second of the GIF.", min=1, max=30)] = 4,
    max_frames: Annotated[int, typer.Option(help="At most this many frames (every k-th timeline bin).", min=2)] = 150,
    force: Annotated[bool, typer.Option("--force", help="Replace --out even if it is a file of yours.")] = False,
) -> None:
    """An animated replay of a run: positions, the work moving between devices, and events."""
    import csv
    import json

    from cohortsim.plots.replay import write_replay  # matplotlib: only when figures are drawn

    summary_path, trace_path = folder / "summary.json", folder / "trace.csv"
    for p in (summary_path, trace_path):
        if not p.is_file():
            raise typer.BadParameter(f"{p} not found (a `cohortsim run --out` folder has it)")
    try:
        summary = json.loads(summary_path.read_text(encoding="utf-8"))
    except ValueError:
        raise typer.BadParameter(f"{summary_path} is not JSON") from None
    read_summary(summary, str(summary_path))
    target = out or folder / "replay.gif"
    atomic.check_file_target(target, force, atomic.in_marked_folder, "replay")
    with trace_path.open(newline="", encoding="utf-8") as fh:
        n = write_replay(summary, csv.DictReader(fh), target, fps=fps, max_frames=max_frames)
    typer.echo(f"wrote {target} ({n} frames)")
