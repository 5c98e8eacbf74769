"""The Python API for scripting what-ifs: load, change, run, compare.

>>> import cohortsim as cs
>>> sc = cs.load_scenario("paper-3robots")
>>> half = cs.with_changes(sc, {"fleet.jackal.battery.capacity_wh": 135.0})
>>> cs.run(half, "auction", seed=1, duration_s=60).success("jackal")  # doctest: +SKIP
"""

from __future__ import annotations

import csv
import json
import shutil
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import yaml

from cohortsim.config.loading import load_scenario, portable_dump, with_changes
from cohortsim.config.scenario import Scenario
from cohortsim.core import atomic
from cohortsim.kernel.telemetry import TELEMETRY_COLUMNS
from cohortsim.kernel.trace import TRACE_COLUMNS, CsvSink, ListSink
from cohortsim.kernel.world import World
from cohortsim.metrics.summary import Summary, summarize
from cohortsim.protocol.contract import Scheduler
from cohortsim.report_page import write_report


def _scenario(scenario: str | Path | Scenario | None) -> Scenario:
    if isinstance(scenario, Scenario):
        return scenario
    return load_scenario(scenario)


def run(scenario: str | Path | Scenario | None = None, scheduler: str | Scheduler = "auction",
        seed: int | None = None, *, duration_s: float | None = None, out_dir: str | Path | None = None,
        trace: bool = False, progress: Callable[[float], None] | None = None, figures: bool = True,
        report: bool = False, force: bool = False) -> Summary:
    """Run one scenario under one scheduler and seed and return its :class:`Summary`.

    ``scenario`` is a bundled name, a YAML path or a :class:`Scenario`. ``duration_s`` shortens
    or lengthens the run. ``trace=True`` keeps the per-stage records in ``summary.trace``.

    ``out_dir`` is the run folder, the same one ``cohortsim run --out`` writes: summary.json,
    trace.csv, telemetry.csv, the resolved scenario.yaml and command.txt, then the figures
    (unless ``figures=False``) and, with ``report=True``, report.html. The data files appear
    only when the run succeeds (written to a temporary folder first). A folder that holds files
    cohortsim did not write as a run folder is refused (ConfigError) unless ``force``.
    """
    sc = _scenario(scenario)
    if duration_s is not None:
        if not duration_s > 0:
            raise ValueError("duration_s must be > 0")
        sc = with_changes(sc, {"duration_s": float(duration_s)})
    if out_dir is None:
        return _run(sc, scheduler, seed, None, trace, progress)
    out = Path(out_dir)
    atomic.claim(out, "run", force)
    with atomic.locked(out):
        summary = _run(sc, scheduler, seed, out, trace, progress)
        atomic.record_command(out)
        if figures:
            write_run_figures(out)
        if report:
            write_report(out)
    return summary


def write_run_figures(folder: Path) -> list[Path]:
    """The figures of a run folder (PNG and SVG), drawn from its summary.json and trace.csv."""
    from cohortsim.plots import write_run_figures as draw  # matplotlib: only when figures are drawn

    summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    with (folder / "trace.csv").open(newline="", encoding="utf-8") as fh:
        return draw(summary, csv.DictReader(fh), folder)


def _run(sc: Scenario, scheduler: str | Scheduler, seed: int | None, out_dir: Path | None,
         trace: bool, progress: Callable[[float], None] | None) -> Summary:
    """The run itself; with ``out_dir``, its data files, moved in only when it succeeds."""
    tmp: Path | None = None
    trace_sink: CsvSink | ListSink | None = None
    tele_sink: CsvSink | None = None
    if out_dir is not None:
        out = Path(out_dir)
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".cohortsim-", dir=out.parent))
        trace_sink = CsvSink(tmp / "trace.csv", TRACE_COLUMNS)
        tele_sink = CsvSink(tmp / "telemetry.csv", TELEMETRY_COLUMNS)
    elif trace:
        trace_sink = ListSink(TRACE_COLUMNS)
    try:
        t0 = time.perf_counter()
        world = World(sc, scheduler, seed, trace=trace_sink, telemetry=tele_sink,
                      base_dir=sc.base_dir)
        world.run(progress=progress)
        summary = summarize(world, time.perf_counter() - t0)
        if isinstance(trace_sink, ListSink):
            summary.trace = trace_sink.records()
        if tmp is not None:
            trace_sink.close()
            tele_sink.close()
            (tmp / "summary.json").write_text(summary.to_json() + "\n", encoding="utf-8")
            resolved = portable_dump(sc)
            resolved["seed"] = world.seed
            (tmp / "scenario.yaml").write_text(yaml.safe_dump(resolved, sort_keys=False), encoding="utf-8")
            atomic.move_files_into(tmp, Path(out_dir))
            tmp = None
        return summary
    finally:
        if tmp is not None:
            for sink in (trace_sink, tele_sink):
                if sink is not None:
                    sink.close()
            shutil.rmtree(tmp, ignore_errors=True)



