"""Run a sweep: every point x scheduler x seed, on a local process pool or on Ray.

Rows are appended as runs finish, so a kill loses at most the runs in flight; a rerun skips
finished rows whose inputs are unchanged (the row's ``run_key``, as ``compare`` keys its runs)
and runs again, after dropping them, the rows whose inputs changed. A run is a pure function of (scenario, scheduler, seed), so the rows are the
same whichever backend or number of jobs produced them (only their order differs).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from cohortsim.api import run
from cohortsim.config.scenario import Scenario
from cohortsim.core import atomic
from cohortsim.core.version import __version__
from cohortsim.core.workers import Interrupted, check_backend, run_all
from cohortsim.experiments.compare import run_key
from cohortsim.experiments.sweep.rows import KEY_COLUMNS, RowFile, SweepRow, flatten, metric_columns
from cohortsim.experiments.sweep.spec import SweepSpec

Task = tuple[int, dict[str, Any], Scenario, str, int, str]
"""(point, parameters, scenario, scheduler, seed, run_key)."""


def _execute(task: Task) -> dict[str, Any]:

    point, params, scenario, scheduler, seed, key = task
    summary = run(scenario, scheduler, seed).to_dict()
    row: dict[str, Any] = {"point": point, "scheduler": scheduler, "seed": seed, "run_key": key,
                           "cohortsim_version": __version__}
    row.update(params)
    row.update(flatten(summary))
    SweepRow.model_validate(row)  # the row's schema (cohortsim schema sweep-row)
    return row


def columns_for(spec: SweepSpec, base: Scenario) -> list[str]:
    return [*KEY_COLUMNS, "run_key", "cohortsim_version", *[p.path for p in spec.parameters],
            *metric_columns(base)]


def plan(spec: SweepSpec, resolved: list[tuple[dict[str, Any], Scenario]]) -> list[Task]:
    return [(i, params, sc, sched, seed, run_key(sc, sched, seed)) for i, (params, sc) in enumerate(resolved)
            for sched in spec.schedulers for seed in spec.seed_list()]


def run_sweep(spec: SweepSpec, base: Scenario, resolved: list[tuple[dict[str, Any], Scenario]],
              out: Path, *, jobs: int | None = None, backend: str = "local",
              ray_address: str | None = None,
              progress: Callable[[int, int], None] | None = None,
              stale: Callable[[int], None] | None = None) -> tuple[int, int]:
    """Run what is not yet in ``out``; returns (runs done now, runs skipped as finished). Rows
    whose inputs changed since they were written (another run_key, or no longer in the plan)
    are dropped first and ``stale(count)`` says how many."""
    with atomic.locked_file(out):  # a second sweep on one rows file is refused, not interleaved
        return _run_sweep(spec, base, resolved, out, jobs, backend, ray_address, progress, stale)


def _run_sweep(spec: SweepSpec, base: Scenario, resolved: list[tuple[dict[str, Any], Scenario]],  # noqa: PLR0913
               out: Path, jobs: int | None, backend: str, ray_address: str | None,
               progress: Callable[[int, int], None] | None,
               stale: Callable[[int], None] | None) -> tuple[int, int]:
    check_backend(backend)
    rows = RowFile(out, columns_for(spec, base)).open()
    tasks = plan(spec, resolved)
    wanted = {(t[0], t[3], t[4]): t[5] for t in tasks}
    old = {k for k, key in rows.done.items() if wanted.get(k) != key}
    if old:
        rows.drop(old)
        if stale:
            stale(len(old))
    todo = [t for t in tasks if (t[0], t[3], t[4]) not in rows.done]
    skipped = len(tasks) - len(todo)
    total = len(tasks)
    if progress:
        progress(skipped, total)
    if not todo:
        return 0, skipped
    _run(todo, rows, jobs, backend, ray_address, progress, skipped, total)
    return len(todo), skipped


def _run(todo: list[Task], rows: RowFile, jobs: int | None, backend: str, ray_address: str | None,  # noqa: PLR0913
         progress, done0: int, total: int) -> None:  # noqa: ANN001
    done = done0

    def finished(_: int, row: dict[str, Any]) -> None:
        nonlocal done
        rows.append(row)
        done += 1
        if progress:
            progress(done, total)

    try:
        run_all(_execute, todo, jobs=jobs, on_result=finished, backend=backend, ray_address=ray_address)
    except Interrupted:
        raise Interrupted(done, total, f"{done} rows kept in {rows.path}; run the same command "
                                       "again to resume") from None
