"""Run several schedulers over several seeds on one scenario, in parallel, and tabulate.

Each (scheduler, seed) run is independent and deterministic, and results are collected in
(scheduler, seed) order, so the outcome is identical for any number of worker processes.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from cohortsim.api import run
from cohortsim.config.fingerprint import resolved_inputs
from cohortsim.config.loading import portable_dump, with_changes
from cohortsim.config.scenario import Scenario
from cohortsim.core import atomic
from cohortsim.core.errors import ConfigError
from cohortsim.core.stats import mean_ci95
from cohortsim.core.version import __version__
from cohortsim.core.workers import Interrupted, check_backend, run_all
from cohortsim.metrics.summary import read_summary
from cohortsim.protocol.registry import (
    SchedulerError,
    file_label,
    make_scheduler,
    resolve_scheduler,
)
from cohortsim.report_page import write_report


def _one(args: tuple[Scenario, str, int, dict[str, Any]]) -> dict[str, Any]:
    scenario, scheduler, seed, options = args
    return run(scenario, make_scheduler(scheduler, **options), seed).to_dict()


@dataclass
class Comparison:
    """Summaries per scheduler (one per seed, in seed order) and the table built from them."""

    scenario: str
    seeds: list[int]
    results: dict[str, list[dict[str, Any]]]
    sets: list[str] | None = None
    """The ``--set`` changes the scenario was run with, for the record (``"set"`` in the JSON)."""
    resolved: Scenario | None = field(default=None, repr=False, compare=False)
    """The scenario as run (its duration included): the folder's scenario.yaml."""
    names: dict[str, str] = field(default_factory=dict, repr=False, compare=False)
    """Each compared scheduler as it was given (``module:Class``) -> its name, the key of
    ``results``."""

    def write(self, out: Path, report: bool = False, figures: bool = True) -> list[Path]:
        """The comparison folder's own files, each atomically: results.json, the resolved
        scenario.yaml, command.txt and, unless ``figures`` is False, every figure (PNG and SVG),
        then with ``report`` the report page. The runs in ``out/runs`` are written as they
        finish, by ``compare``."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        atomic.write_text(out / "results.json", json.dumps(self.to_dict()))
        if self.resolved is not None:
            atomic.write_text(out / "scenario.yaml",
                              yaml.safe_dump(portable_dump(self.resolved), sort_keys=False))
        atomic.record_command(out)
        written: list[Path] = []
        if figures:
            from cohortsim.plots import write_all  # matplotlib: only when figures are drawn

            written = write_all(self.to_dict(), out)
            _drop_stale_figures(out, written)
        if report:
            written.append(write_report(out))
        return written

    def table(self) -> list[dict[str, Any]]:
        """One row per (host, scheduler): the paper's per-robot columns, averaged over seeds."""
        rows = []
        first = next(iter(self.results.values()))[0]
        for host in first["hosts"]:
            for sched, runs in self.results.items():
                succ, ci = mean_ci95([100 * r["hosts"][host]["success_rate"] for r in runs])
                pipes = {}
                for name in first["hosts"][host]["pipelines"]:
                    per = [r["hosts"][host]["pipelines"][name] for r in runs]
                    pipes[name] = {k: sum(p[k] for p in per) / len(per)
                                   for k in ("fps", "latency_p50_s", "latency_p95_s", "success_rate")}
                    # the goals are the scenario's, the same in every run: what the figures are read against
                    pipes[name] |= {k: per[0][k] for k in ("fps_goal", "latency_budget_s")}
                dev = [r["devices"][host] for r in runs]

                def avg(key: str, scale: float = 1.0, dev: list = dev) -> float:
                    return scale * sum(d[key] for d in dev) / len(dev)

                rows.append({
                    "host": host, "scheduler": sched, "success_pct": succ, "success_ci95_pct": ci,
                    "pipelines": pipes, "offload_pct": avg("offload_share", 100),
                    "cpu_pct": avg("cpu_util", 100), "gpu_pct": avg("gpu_util", 100),
                    "energy_wh": avg("energy_wh"), "soc_drop_pct": avg("soc_drop_pct"),
                })
        return rows

    def to_dict(self) -> dict[str, Any]:
        data = {"scenario": self.scenario, "seeds": self.seeds, "results": self.results,
                "table": self.table()}
        if self.sets:
            data["set"] = list(self.sets)
        return data


def run_file_name(scheduler: str, seed: int) -> str:
    """``auction-seed0.json``; a plugin's ``module:Class`` becomes ``module_Class``, a name
    every file system accepts."""
    return f"{file_label(scheduler)}-seed{seed}.json"


def run_key(scenario: Scenario, scheduler: str, seed: int, options: dict[str, Any] | None = None) -> str:
    """What a stored run was computed from: the whole resolved scenario, the scheduler and its
    options, the seed and the release. A stored run with another key is computed again."""

    text = json.dumps([resolved_inputs(scenario), scheduler, options or {}, seed, __version__],
                      sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


@dataclass(frozen=True)
class Workers:
    """Where a comparison's runs go: ``jobs`` processes here, or Ray tasks (``backend``)."""

    jobs: int | None = None
    backend: str = "local"
    ray_address: str | None = None


FIGURE_PATTERNS = ("timeline-*", "fleet-map", "fleet-map-*", "channel")
"""The comparison figures whose set depends on the results (the schedulers compared, whether
their events agree, whether the runs have a channel series)."""


def _drop_stale_figures(out: Path, written: Sequence[Path]) -> None:
    """Remove the figures an earlier comparison drew into ``out`` that this one did not (a
    scheduler no longer compared, per-scheduler fleet maps now drawn as one), so the folder and
    its report page show these results only."""
    keep = {p.name for p in written}
    for pattern in FIGURE_PATTERNS:
        for ext in ("png", "svg"):
            for path in out.glob(f"{pattern}.{ext}"):
                if path.name not in keep:
                    path.unlink()


def runnable_schedulers(schedulers: Sequence[str], options: dict[str, dict[str, Any]] | None = None,
                        notice: Callable[[str], None] | None = None) -> list[str]:
    """The schedulers a comparison can run, in the order given: each name is checked here,
    before anything runs (an unknown one is a SchedulerError). ``rl`` with no options of its own
    is left out, and ``notice`` told why, when its default policy cannot be loaded (none there,
    or unreadable); given options (``-o rl.policy=PATH``), it is the user's choice, and an
    error in it is raised like any other. Every chosen scheduler is then made with its options,
    so a bad option fails here too, naming its scheduler."""
    options = options or {}
    chosen = []
    for name in schedulers:
        resolve_scheduler(name)
        if name == "rl" and not options.get("rl"):
            try:
                make_scheduler("rl")
            except SchedulerError as exc:
                if notice:
                    notice(f"rl skipped: {exc}")
                continue
        chosen.append(name)
    _labels(chosen, {k: v for k, v in _checked_options(schedulers, options).items() if k in chosen})
    return chosen


def compare(scenario: Scenario, schedulers: Sequence[str], seeds: Sequence[int], *,
            jobs: int | None = None, duration_s: float | None = None,
            progress: Callable[[int, int], None] | None = None,
            runs_dir: Path | None = None,
            options: dict[str, dict[str, Any]] | None = None,
            notice: Callable[[str], None] | None = None,
            out_dir: Path | None = None, force: bool = False, report: bool = False, figures: bool = True,
            sets: Sequence[str] | None = None, backend: str = "local",
            ray_address: str | None = None) -> Comparison:
    """Run every scheduler x seed; ``jobs`` worker processes (default: the core count), or Ray
    tasks with ``backend="ray"`` (on the cluster at ``ray_address``, or a Ray started here):
    the results are the same wherever the runs go.
    ``options`` gives a scheduler its options by name (``{"ga": {"population": 64}}``);
    ``sets`` records the ``--set`` changes the scenario carries.

    ``out_dir`` is the comparison folder, the same one ``cohortsim compare --out`` writes: each
    run in ``out_dir/runs`` as it finishes (so an interrupted comparison resumes), then
    ``Comparison.write``'s files. A folder that holds files cohortsim did not write as a
    comparison folder is refused (ConfigError) unless ``force``; two writers of one folder are
    refused at once.

    With ``runs_dir`` each finished run is stored there at once (one JSON file per run), and
    runs already stored for the same scenario, scheduler, seed and release are read back instead
    of computed: an interrupted comparison resumes where it stopped. A stored run that is not
    reused (other inputs, or a summary that does not fit its schema) is computed again, and
    ``notice`` is told why. Ctrl-C raises :class:`cohortsim.core.workers.Interrupted` after the
    pending runs are cancelled.
    """
    if duration_s is not None:
        scenario = with_changes(scenario, {"duration_s": float(duration_s)})
    _labels(schedulers, _checked_options(schedulers, options or {}))  # bad names and options: before any folder
    check_backend(backend)
    where = Workers(jobs, backend, ray_address)
    if out_dir is None:
        return _compare(scenario, schedulers, seeds, where, progress, runs_dir, options, notice, sets)
    out_dir = Path(out_dir)
    atomic.claim(out_dir, "comparison", force)
    with atomic.locked(out_dir):
        result = _compare(scenario, schedulers, seeds, where, progress, out_dir / "runs", options, notice, sets)
        total = len(schedulers) * len(seeds)
        try:
            result.write(out_dir, report=report, figures=figures)
        except KeyboardInterrupt:
            raise Interrupted(total, total, f"all {total} kept in {out_dir / 'runs'}; run the same command "
                                            "again to write results.json and the figures") from None
    return result


def _compare(scenario: Scenario, schedulers: Sequence[str], seeds: Sequence[int], where: Workers,  # noqa: PLR0913
             progress: Callable[[int, int], None] | None, runs_dir: Path | None,
             options: dict[str, dict[str, Any]] | None, notice: Callable[[str], None] | None,
             sets: Sequence[str] | None) -> Comparison:
    """The runs of a comparison, stored in and resumed from ``runs_dir`` when given."""
    options = _checked_options(schedulers, options or {})
    labels = _labels(schedulers, options)
    tasks = [(scenario, s, seed, options.get(s, {})) for s in schedulers for seed in seeds]
    out: list[dict[str, Any] | None] = [None] * len(tasks)
    keys = [run_key(*t) for t in tasks] if runs_dir is not None else []
    if runs_dir is not None:
        runs_dir.mkdir(parents=True, exist_ok=True)
        for i, (_, sched, seed, _) in enumerate(tasks):
            path = runs_dir / run_file_name(labels[sched], seed)
            stored, why = _read_run(path, keys[i])
            if stored is not None:
                out[i] = stored
            elif why and notice:
                notice(f"{path}: {why}; computed again")
    todo = [i for i, r in enumerate(out) if r is None]
    resumed = len(tasks) - len(todo)
    if progress:
        progress(resumed, len(tasks))

    def finished(j: int, summary: dict[str, Any]) -> None:
        i = todo[j]
        out[i] = summary
        if runs_dir is not None:
            _, sched, seed, _ = tasks[i]
            atomic.write_text(runs_dir / run_file_name(labels[sched], seed),
                              json.dumps({"key": keys[i], "summary": summary}))
        if progress:
            progress(sum(r is not None for r in out), len(tasks))

    try:
        run_all(_one, [tasks[i] for i in todo], jobs=where.jobs, on_result=finished, backend=where.backend,
                ray_address=where.ray_address)
    except Interrupted as stop:
        done = resumed + stop.done
        kept = (f"{done} kept in {runs_dir}; run the same command again to resume"
                if runs_dir is not None else "nothing kept (give --out to keep finished runs and resume)")
        raise Interrupted(done, len(tasks), kept) from None
    results: dict[str, list[dict[str, Any]]] = {labels[s]: [] for s in schedulers}
    for (_, sched, _, _), res in zip(tasks, out, strict=True):
        results[labels[sched]].append(res)
    return Comparison(scenario.name, list(seeds), results, list(sets) if sets else None, scenario, labels)


def _checked_options(schedulers: Sequence[str], options: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    unknown = sorted(set(options) - set(schedulers))
    if unknown:
        raise ValueError(f"options for {', '.join(unknown)}, which is not compared")
    return options


def _labels(schedulers: Sequence[str], options: dict[str, dict[str, Any]]) -> dict[str, str]:
    """Each compared scheduler's ``name`` (a plugin's ``module:Class`` is shown by the name it
    gives itself), made once here so that bad options fail before anything runs. Two
    schedulers of one name could not be told apart in the table, the figures or the files."""
    labels = {s: make_scheduler(s, **options.get(s, {})).name for s in schedulers}
    names = list(labels.values())
    for label in names:
        if names.count(label) > 1:
            both = [s for s, n in labels.items() if n == label]
            raise SchedulerError(f"schedulers {', '.join(both)} are all named {label!r}; give a plugin its "
                             "own `name` to compare them")
    return labels


def _read_run(path: Path, key: str) -> tuple[dict[str, Any] | None, str | None]:
    """A stored run's summary if it was computed from ``key`` and fits the summary schema, and
    otherwise why not (None when there is simply no file: writes are atomic, so a run killed
    while writing leaves none)."""

    if not path.exists():
        return None, None
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return None, "unreadable"
    if not isinstance(doc, dict) or not isinstance(doc.get("summary"), dict):
        return None, "not a stored run"
    if doc.get("key") != key:
        return None, "computed from other inputs (the scenario, a profile, the options or the release changed)"
    try:
        read_summary(doc["summary"], str(path))
    except ConfigError as exc:
        return None, f"its summary does not fit ({exc.problems[0]})"
    return doc["summary"], None
