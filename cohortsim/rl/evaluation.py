"""Held-out evaluation of a policy (or of the auction): the full mission on each evaluation
seed with deterministic bids, each seed an independent run on the process pool or on Ray.

A task carries the policy as its NumPy forward pass (:class:`~cohortsim.rl.networks.NumpyActor`),
so a worker needs no torch and a run's result does not depend on where it ran.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from cohortsim.config.scenario import Scenario
from cohortsim.core.workers import run_all
from cohortsim.kernel.world import World
from cohortsim.metrics.summary import summarize
from cohortsim.protocol.registry import make_scheduler
from cohortsim.rl.networks import NumpyActor
from cohortsim.rl.scheduler import RLScheduler


@dataclass(frozen=True)
class EvalTask:
    """One held-out run: the scenario (already at its evaluation length), the seed, and the
    policy's forward pass with its card's profiles (``actor=None``: the auction)."""

    scenario: Scenario
    seed: int
    actor: NumpyActor | None
    profiles: tuple[str, ...]
    clock_period_s: float | None = None
    """The policy's clock period (a policy that sees the clock), or None."""


def run_one(task: EvalTask) -> dict[str, Any]:
    """Per host the success rate (%), per pipeline its (successes, frames resolved), per
    device its mean compute power (W)."""
    sched = (make_scheduler("auction") if task.actor is None
             else RLScheduler.from_numpy(task.actor, {"profiles": list(task.profiles),
                                                      "clock_period_s": task.clock_period_s}))
    sc = task.scenario
    world = World(sc, sched, task.seed, base_dir=sc.base_dir)
    world.run()
    success: dict[str, float] = {}
    counts: dict[str, list[int]] = {}
    for host, h in summarize(world).hosts.items():
        success[host] = 100.0 * h["success_rate"]
        for name, p in h["pipelines"].items():
            c = counts.setdefault(name, [0, 0])
            c[0] += p["successes"]
            c[1] += p["completed"] + p["dropped"] + p["failed"]
    return {"success": success, "counts": counts,
            "compute_w": {d.id: d.compute_j / sc.duration_s for d in world.devices}}


def held_out(tasks: Sequence[EvalTask], *, jobs: int | None = 1, backend: str = "local",
             ray_address: str | None = None) -> dict[str, dict[str, float]]:
    """The means over the tasks' seeds: ``success`` per host (%), ``pipeline_success`` per
    pipeline over every host's frames (%), ``compute_w`` per device (W). The runs are spread
    over ``jobs`` processes (or Ray); the result is the same however they are spread."""
    runs: list[dict[str, Any] | None] = [None] * len(tasks)

    def store(i: int, result: dict[str, Any]) -> None:
        runs[i] = result

    run_all(run_one, list(tasks), jobs=jobs, on_result=store, backend=backend, ray_address=ray_address)
    done = [r for r in runs if r is not None]
    return {"success": _mean_of(r["success"] for r in done),
            "pipeline_success": _mean_of({k: 100.0 * ok / max(n, 1) for k, (ok, n) in r["counts"].items()}
                                         for r in done),
            "compute_w": _mean_of(r["compute_w"] for r in done)}


def _mean_of(rows: Any) -> dict[str, float]:  # noqa: ANN401 - an iterable of dicts
    """Key -> the mean of its values over the rows (in the first row's key order)."""
    acc: dict[str, list[float]] = {}
    for row in rows:
        for k, v in row.items():
            acc.setdefault(k, []).append(v)
    return {k: float(np.mean(v)) for k, v in acc.items()}
