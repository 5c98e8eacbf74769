"""Where a frame's time goes, over time: per host and pipeline, the mean seconds per frame in
each part of the per-stage path (the latency breakdown's parts: bid window, input transfer,
executor wait, then the callback's phases), stacked, in bins of the frames' start times.

A queue that builds (a line past saturation, a robot driving out of range) shows as a band
that grows; the breakdown's bar is this figure's average. Bins where no frame of a pipeline
started are left empty, not drawn as zero."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from cohortsim.plots.breakdown import PARTS, PHASES, FrameTimes
from cohortsim.plots.events import mark_times, run_duration_s, time_axis

BIN_CHOICES_S = (1.0, 2.0, 5.0, 10.0, 15.0, 30.0, 60.0, 120.0, 300.0)
MAX_BINS = 80


def bin_for(duration_s: float) -> float:
    """The smallest round bin that keeps a run of ``duration_s`` within ``MAX_BINS`` bins."""
    return next((b for b in BIN_CHOICES_S if duration_s / b <= MAX_BINS), BIN_CHOICES_S[-1])


def phase_timeline_figure(summary: Mapping[str, Any], frames: FrameTimes) -> Figure:
    """One panel per (pipeline, host): the parts stacked over time, the budget dashed."""
    hosts = list(summary["hosts"])
    pipelines = list(dict.fromkeys(p for h in hosts for p in summary["hosts"][h]["pipelines"]))
    duration_s = run_duration_s(dict(summary))
    scale_s, unit = time_axis(duration_s)
    bin_s = bin_for(duration_s)
    series = frames.over_time(bin_s)
    fig = Figure(figsize=(4.2 * len(hosts) + 1.0, 2.6 * len(pipelines) + 1.4), layout="constrained")
    axes = fig.subplots(len(pipelines), len(hosts), squeeze=False, sharex=True, sharey="row")
    shown = _parts_shown(series)
    events = [tuple(e) for e in summary.get("events", [])]
    for row, pipeline in enumerate(pipelines):
        for col, host in enumerate(hosts):
            ax = axes[row][col]
            _panel(ax, series.get((host, pipeline)), shown, scale_s, bin_s)
            entry = summary["hosts"][host]["pipelines"].get(pipeline, {})
            if entry.get("latency_budget_s"):
                ax.axhline(entry["latency_budget_s"], color="black", ls=(0, (3, 2)), lw=1,
                           label="latency budget")
            mark_times(ax, events, scale_s)
            ax.set_title(f"{host} / {pipeline}", fontsize=9)
            ax.grid(alpha=0.3)
            if col == 0:
                ax.set_ylabel("s per frame")
            if row == len(pipelines) - 1:
                ax.set_xlabel(unit)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=5, fontsize=8)
    fig.suptitle(f"{summary['scenario']} / {summary['scheduler']} (seed {summary['seed']}): where a "
                 f"frame's time goes over time (frames by start, {bin_s:g} s bins)", fontsize=10)
    return fig


def _parts_shown(series: Mapping[tuple[str, str], tuple[np.ndarray, dict[str, np.ndarray]]]) -> list[tuple[str, str, str]]:
    """The parts to draw: the stage model's trace has no CPU phases, so those are left out."""
    def used(name: str) -> bool:
        return any(np.nansum(s[name]) > 0 for _, s in series.values())
    return [p for p in PARTS if p[0] not in PHASES or p[0] == "kernel_s" or used(p[0])]


def _panel(ax: Any, data: tuple[np.ndarray, dict[str, np.ndarray]] | None,  # noqa: ANN401
           shown: list[tuple[str, str, str]], scale_s: float, bin_s: float) -> None:
    """Stack the parts of one (host, pipeline) as bands; nothing where no frame started."""
    if data is None:
        ax.text(0.5, 0.5, "no frame completed", transform=ax.transAxes, ha="center", fontsize=8)
        return
    starts, parts = data
    x = (starts + bin_s / 2) / scale_s
    present = ~np.isnan(parts["queue_wait_s"])
    bottom = np.zeros(len(x))
    for name, text, colour in shown:
        top = bottom + np.nan_to_num(parts[name])
        ax.fill_between(x, bottom, top, where=present, color=colour, label=text, lw=0, step="mid")
        bottom = top
