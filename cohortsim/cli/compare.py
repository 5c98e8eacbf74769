"""``cohortsim compare`` and ``cohortsim plot``."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from cohortsim.api import write_run_figures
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
from cohortsim.cli.progress import RunProgress
from cohortsim.cli.run import parse_options
from cohortsim.config.loading import load_scenario
from cohortsim.core import atomic
from cohortsim.experiments.compare import compare as run_compare
from cohortsim.experiments.compare import runnable_schedulers
from cohortsim.metrics.report import COMPARISON_COLUMNS, comparison_key, comparison_rows
from cohortsim.metrics.summary import read_summary
from cohortsim.report_page import write_report


def parse_seeds(text: str) -> list[int]:
    """``N`` means seeds 0..N-1; a comma list names them."""
    try:
        if "," in text:
            seeds = [int(s) for s in text.split(",") if s.strip()]
        else:
            n = int(text)
            if n < 1:
                raise ValueError
            seeds = list(range(n))
    except ValueError:
        raise typer.BadParameter(f"--seeds must be a count >= 1 or a comma list of seeds (got {text!r})") from None
    if not seeds or any(s < 0 for s in seeds) or len(set(seeds)) != len(seeds):
        raise typer.BadParameter(f"--seeds must name distinct seeds >= 0 (got {text!r})")
    return seeds


def scheduler_options(items: list[str], schedulers: list[str]) -> dict[str, dict[str, object]]:
    """``ga.population=64`` -> {"ga": {"population": 64}}; the scheduler is the longest compared
    name before the dot (plugin names hold dots of their own), and each is checked at once."""

    out: dict[str, dict[str, object]] = {}
    for item in items:
        owner = max((s for s in schedulers if item.startswith(s + ".")), key=len, default=None)
        if owner is None:
            raise typer.BadParameter(f"--option must be SCHEDULER.KEY=VALUE with SCHEDULER one of "
                                     f"{', '.join(schedulers)} (got {item!r})")
        out.setdefault(owner, {}).update(parse_options([item[len(owner) + 1:]]))
    return out  # the library makes each scheduler with its options before anything runs


def table_of(data: dict) -> Table:
    t = Table(title=f"{data['scenario']}: {len(data['seeds'])} seed(s) {data['seeds']}")
    for col in COMPARISON_COLUMNS:
        t.add_column(col, justify="left" if col in ("robot", "scheduler") else "right")
    for row in comparison_rows(data["table"]):
        t.add_row(*row)
    return t


def figures_line(out: Path) -> str:
    """The last line: the figures written (each as PNG and SVG), and where to read them."""
    names = ", ".join(sorted(p.stem for p in out.glob("*.png")))
    return (f"wrote {out}/results.json and the figures {names} (PNG + SVG); "
            f"`cohortsim report {out}` puts them on one page, and docs/tutorials/01-first-run.md "
            "reads each one")


@app.command()
@reports_interrupts
def compare(
    scenario: Annotated[str | None, typer.Argument(help="Scenario YAML or bundled name (default: paper-3robots).")] = None,
    schedulers: Annotated[str, typer.Option(help="Comma list of schedulers.")] = "local,auction,ga,rl",
    seeds: Annotated[str, typer.Option(help="N (seeds 0..N-1) or a comma list, e.g. 5,6,7.")] = "3",
    jobs: Annotated[int | None, typer.Option(help="Worker processes (default: the core count).", min=1)] = None,
    duration: Annotated[float | None, typer.Option(help="Simulated seconds (default: the scenario's).")] = None,
    out: Annotated[Path | None, typer.Option(help="Folder for results.json, the figures (PNG + SVG) and each finished run (runs/); rerunning resumes.")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the comparison JSON and nothing else.")] = False,
    set_: Annotated[list[str] | None, typer.Option("--set", help=SET_HELP)] = None,
    option: Annotated[list[str] | None, typer.Option("--option", "-o", help="A scheduler's option SCHEDULER.KEY=VALUE (repeatable), e.g. -o ga.population=64.")] = None,
    report: Annotated[bool, typer.Option("--report", help="Also write --out/report.html, one self-contained page.")] = False,
    force: Annotated[bool, typer.Option("--force", help="Write into --out even if it holds files cohortsim compare did not write.")] = False,
    figures: Annotated[bool, typer.Option("--figures/--no-figures", help="Draw the figures into --out (PNG + SVG; `cohortsim plot` draws them later).")] = True,
    backend: BackendOption = "local",
    ray_address: RayAddressOption = None,
) -> None:
    """Run every scheduler x seed in parallel and print the paper-shaped table."""
    check_duration(duration)
    check_backend_flag(backend)
    seed_list = parse_seeds(seeds)
    names = [s.strip() for s in schedulers.split(",") if s.strip()]
    if not names:
        raise typer.BadParameter("--schedulers is empty")
    per_scheduler = scheduler_options(option or [], names)
    chosen = runnable_schedulers(names, per_scheduler, notice=lambda text: print(f"notice: {text}", file=sys.stderr))
    if not chosen:
        raise typer.BadParameter("no scheduler left to run")
    if report and out is None:
        raise typer.BadParameter("--report needs --out (the page is written into that folder)")
    sc = apply_sets(load_scenario(scenario), set_)
    with RunProgress("compare", len(chosen) * len(seed_list), enabled=not json_out) as bar:
        result = run_compare(sc, chosen, seed_list, jobs=jobs or os.cpu_count(), duration_s=duration,
                             progress=lambda k, n: bar.update(k), options=per_scheduler,
                             notice=lambda text: bar.note(text), out_dir=out, force=force,
                             report=report, sets=set_, figures=figures, backend=backend,
                             ray_address=ray_address)
    data = result.to_dict()
    if json_out:
        sys.stdout.write(json.dumps(data) + "\n")
        return
    console = Console(width=None if sys.stdout.isatty() else 180)
    console.print(table_of(data))
    console.print(comparison_key(data["table"]), style="dim", highlight=False, markup=False)
    if out is not None:
        typer.echo((figures_line(out) if figures else f"wrote {out}/results.json (no figures: "
                    f"`cohortsim plot {out}` draws them)") + (f"; {out / 'report.html'}" if report else ""))


@app.command()
def plot(
    results_dir: Annotated[Path, typer.Argument(help="A folder written by `cohortsim compare --out` or `cohortsim run --out`.")],
) -> None:
    """Redraw every figure of a compare folder or of a run folder."""
    from cohortsim.plots import write_all  # matplotlib: only when figures are drawn

    path = results_dir / "results.json"
    run_summary = results_dir / "summary.json"
    if not path.is_file() and run_summary.is_file():
        if not (results_dir / "trace.csv").is_file():
            raise typer.BadParameter(f"{results_dir}/trace.csv not found (a `run --out` folder has one)")
        try:
            read_summary(json.loads(run_summary.read_text(encoding="utf-8")), str(run_summary))
        except json.JSONDecodeError as exc:
            raise typer.BadParameter(f"{run_summary} is not JSON ({exc})") from None
        files = write_run_figures(results_dir)
        typer.echo(f"wrote {len(files)} files to {results_dir}")
        return
    if not path.is_file():
        raise typer.BadParameter(f"{path} not found: give a folder written by `cohortsim compare --out` "
                                 "or `cohortsim run --out`")

    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        for sched, runs in data["results"].items():  # each run summary, typed and versioned
            for i, summary in enumerate(runs):
                read_summary(summary, f"{path}: results.{sched}[{i}]")
        files = write_all(data, results_dir)
    except (json.JSONDecodeError, KeyError, TypeError, IndexError) as exc:
        raise typer.BadParameter(f"{path} is not a compare results file ({exc.__class__.__name__}: {exc})") from None
    typer.echo(f"wrote {len(files)} files to {results_dir}")


@app.command("report")
def report_cmd(
    folder: Annotated[Path, typer.Argument(help="A folder written by `cohortsim run --out` or `cohortsim compare --out`.")],
    out: Annotated[Path | None, typer.Option(help="Page to write (default: FOLDER/report.html).")] = None,
    force: Annotated[bool, typer.Option("--force", help="Replace --out even if it is a file of yours.")] = False,
) -> None:
    """Write one self-contained HTML page of a run or compare folder.

    The page holds the tables, figures, events, the resolved scenario and the command. It opens offline, with no server."""

    if not folder.is_dir():
        raise typer.BadParameter(f"{folder} is not a folder")
    atomic.check_file_target(out or folder / "report.html", force, atomic.in_marked_folder, "report")
    typer.echo(f"wrote {write_report(folder, out)}")
