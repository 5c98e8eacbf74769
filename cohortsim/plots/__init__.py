"""Figures: functions that take comparison data and return matplotlib Figures (never show).

``write_all(data, out_dir)`` renders every figure of a ``compare`` result as PNG and SVG, and
``write_run_figures(summary, trace_rows, out_dir)`` those of one ``run --out``.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # headless: figures are files

from matplotlib.figure import Figure  # noqa: E402

from cohortsim.plots.bars import energy_figure, offload_figure, success_figure  # noqa: E402
from cohortsim.plots.breakdown import FrameTimes, breakdown_figure  # noqa: E402
from cohortsim.plots.channel import channel_figure, has_channel  # noqa: E402
from cohortsim.plots.fleet_map import fleet_map_figure  # noqa: E402
from cohortsim.plots.phase_timeline import phase_timeline_figure  # noqa: E402
from cohortsim.plots.timeline import timeline_figure  # noqa: E402
from cohortsim.protocol.registry import file_label  # noqa: E402

__all__ = ["breakdown_figure", "channel_figure", "energy_figure", "fleet_map_figure", "offload_figure",
           "phase_timeline_figure", "success_figure", "timeline_figure", "write_all", "write_run_figures"]


def _save(fig: Figure, out: Path, stem: str) -> list[Path]:
    paths = []
    for ext in ("png", "svg"):
        p = out / f"{stem}.{ext}"
        fig.savefig(p, dpi=120, bbox_inches="tight")
        paths.append(p)
    return paths


def write_all(data: dict[str, Any], out_dir: Path) -> list[Path]:
    """Every figure of a comparison (``Comparison.to_dict()``), as PNG and SVG files."""
    out_dir.mkdir(parents=True, exist_ok=True)
    results = data["results"]
    paths: list[Path] = []
    paths += _save(success_figure(data), out_dir, "success")
    paths += _save(offload_figure(data), out_dir, "offload")
    paths += _save(energy_figure(data), out_dir, "energy")
    others = [s for s in results if s != "local"]
    base = "local" if "local" in results else None
    for other in others or list(results)[:1]:
        paths += _save(timeline_figure(data, base, other), out_dir, f"timeline-{file_label(other)}")
    for stem, summary, title in fleet_maps(results):
        paths += _save(fleet_map_figure(summary, title), out_dir, stem)
    if any(has_channel(r[0]) for r in results.values()):
        paths += _save(channel_figure(data), out_dir, "channel")
    return paths


def fleet_maps(results: dict[str, list[dict[str, Any]]]) -> list[tuple[str, dict[str, Any], str | None]]:
    """A comparison's fleet maps: (file stem, the run drawn, its title's scheduler part).

    Movement does not depend on the scheduler, but events can (a battery dies sooner under
    one): one map when every scheduler's first run has the same events, else one each."""
    firsts = [runs[0] for runs in results.values()]
    if len(firsts) > 1 and all(f.get("events") == firsts[0].get("events") for f in firsts):
        return [("fleet-map", firsts[0], "every scheduler (same movement and events)")]
    return [(f"fleet-map-{file_label(s)}", runs[0], None) for s, runs in results.items()]


def run_data(summary: dict[str, Any]) -> dict[str, Any]:
    """One run's summary in the shape of a comparison, for the figures drawn from both."""
    return {"scenario": summary["scenario"], "seeds": [summary["seed"]],
            "results": {summary["scheduler"]: [summary]}}


def write_run_figures(summary: dict[str, Any], trace_rows: Iterable[dict[str, Any]], out_dir: Path) -> list[Path]:
    """The figures of one run (``run --out``): its timeline, fleet map, latency breakdown (the
    mean and over time) and channel."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    paths += _save(timeline_figure(run_data(summary), None, summary["scheduler"]), out_dir, "timeline")
    paths += _save(fleet_map_figure(summary), out_dir, "fleet-map")
    frames = FrameTimes.from_trace(trace_rows)  # one pass over the trace for both figures
    paths += _save(breakdown_figure(summary, frames), out_dir, "latency-breakdown")
    paths += _save(phase_timeline_figure(summary, frames), out_dir, "latency-over-time")
    if has_channel(summary):
        paths += _save(channel_figure(run_data(summary)), out_dir, "channel")
    return paths
