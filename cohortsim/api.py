"""The Python API for scripting what-ifs: load, change, run, compare.

>>> import cohortsim as cs
>>> sc = cs.load_scenario("paper-3robots")
>>> half = cs.with_changes(sc, {"fleet.jackal.battery.capacity_wh": 135.0})
>>> cs.run(half, "auction", seed=1, duration_s=60).success("jackal")  # doctest: +SKIP
"""

from __future__ import annotations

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


def _scenario(scenario: str | Path | Scenario | None) -> Scenario:
    if isinstance(scenario, Scenario):
        return scenario
    return load_scenario(scenario)


def run(scenario: str | Path | Scenario | None = None, scheduler: str | Scheduler = "auction",
        seed: int | None = None, *, duration_s: float | None = None, out_dir: str | Path | None = None,
        trace: bool = False, progress: Callable[[float], None] | None = None) -> Summary:
    """Run one scenario under one scheduler and seed and return its :class:`Summary`.

    ``scenario`` is a bundled name, a YAML path or a :class:`Scenario`. ``duration_s`` shortens
    or lengthens the run. ``out_dir`` receives summary.json, trace.csv, telemetry.csv and the
    resolved scenario.yaml; files appear only when the run succeeds (written to a temporary
    folder first). ``trace=True`` keeps the per-stage records in ``summary.trace``.
    """
    sc = _scenario(scenario)
    if duration_s is not None:
        if not duration_s > 0:
            raise ValueError("duration_s must be > 0")
        sc = with_changes(sc, {"duration_s": float(duration_s)})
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



