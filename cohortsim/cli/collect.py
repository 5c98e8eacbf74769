"""``cohortsim collect``: log every stage decision of a bid-based scheduler for offline RL."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cohortsim.cli import SET_HELP, app, apply_sets, check_duration
from cohortsim.cli.compare import parse_seeds
from cohortsim.cli.run import parse_options
from cohortsim.config.loading import load_scenario, with_changes
from cohortsim.core import atomic
from cohortsim.protocol.contract import Scheduler
from cohortsim.protocol.registry import make_scheduler
from cohortsim.rl.dataset import collect_run, save


@app.command()
def collect(
    scenario: Annotated[str | None, typer.Argument(help="Scenario YAML or bundled name (default: paper-3robots).")] = None,
    scheduler: Annotated[str, typer.Option(help="A bid-based scheduler whose bids are logged as actions.")] = "auction",
    option: Annotated[list[str] | None, typer.Option("--option", "-o", help="Scheduler option KEY=VALUE (repeatable), e.g. -o offload_penalty_s=0.05.")] = None,
    seeds: Annotated[str, typer.Option(help="N (seeds 0..N-1) or a comma list.")] = "1",
    duration: Annotated[float | None, typer.Option(help="Simulated seconds (default: the scenario's).")] = None,
    out: Annotated[Path, typer.Option(help="Dataset file (.npz) to write.")] = Path("dataset.npz"),
    set_: Annotated[list[str] | None, typer.Option("--set", help=SET_HELP)] = None,
    force: Annotated[bool, typer.Option("--force", help="Replace --out even if it is not a dataset cohortsim wrote.")] = False,
) -> None:
    """Run the scheduler and write D = {(o, a, m, robot_id, c, winner, reward terms, done)}."""

    check_duration(duration)
    if out.suffix != ".npz":
        raise typer.BadParameter(f"--out must end in .npz (got {out.name!r})")
    atomic.check_file_target(out, force, _is_dataset, "collect")
    sc = apply_sets(load_scenario(scenario), set_)
    if duration is not None:
        sc = with_changes(sc, {"duration_s": duration})
    options = parse_options(option or [])
    inner = make_scheduler(scheduler, **options)
    if type(inner).bids is Scheduler.bids:
        raise typer.BadParameter(f"--scheduler {scheduler!r} does not bid; collect needs a bid-based scheduler")
    parts = []
    for seed in parse_seeds(seeds):
        parts.append(collect_run(sc, scheduler, seed, options))
    head = save(out, parts)
    rows = sum(len(a["winner"]) for _, a in parts)
    typer.echo(f"wrote {out}: {rows} decisions from seeds {head['seeds']} of {sc.name} ({scheduler})")


def _is_dataset(path: Path) -> bool:
    """Whether ``path`` is an .npz that `cohortsim collect` wrote (it holds a JSON header)."""
    import zipfile

    with zipfile.ZipFile(path) as z:
        return "header.npy" in z.namelist()
