"""Where a frame's time goes: per host and pipeline, the mean time per frame in each part of
the per-stage path, from the run's trace.

Each executed stage is a trace row. Its time from the host's call for bids to its end splits
into the bid window (the call, the wait for bids and the award: ``t_start - t_request`` minus
the two parts below), the transfer of its input to the executor (``transfer_s``), the wait in
the executor's line (``queue_wait_s``: under the callback model, the wait for the module's ROS 2
executor) and the service itself, split into its phases: deserialize the input, pre-process,
the kernels, post-process, serialize the output (``TRACE_COLUMNS``; the stage model has the
kernels only). A trace written before the phases were recorded shows the service whole. Summed
over a pipeline's stages and averaged over its frames, the parts make the bar; the diamond is the
mean end-to-end latency from the summary (it adds the result's return to the host and any
re-auction after a failure), and the dashed line the pipeline's latency budget.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
from matplotlib.figure import Figure

PHASES = ("deserialize_s", "pre_s", "kernel_s", "post_s", "serialize_s")
PARTS = (("bid_window_s", "bid window (call, bids, award)", "#bdbdbd"),
         ("transfer_s", "input transfer", "#e6550d"),
         ("queue_wait_s", "executor wait", "#3182bd"),
         ("deserialize_s", "deserialize", "#c7e9c0"),
         ("pre_s", "pre-process", "#74c476"),
         ("kernel_s", "kernels (GPU or CPU)", "#006d2c"),
         ("post_s", "post-process", "#fdae6b"),
         ("serialize_s", "serialize", "#fdd0a2"))


class FrameTimes(list):
    """One trace's frames, each as (host, pipeline, t, parts): t is the frame's first call for
    bids and parts its seconds in each of ``PARTS``, summed over its executed stages. Read once
    from the trace, so a figure of the mean and one over time share one pass over the rows."""

    @classmethod
    def from_trace(cls, rows: Iterable[Mapping[str, Any]]) -> FrameTimes:
        """``rows`` are trace records (the CSV's strings or a ``ListSink``'s values)."""
        frames: dict[tuple[str, str, str], list[Any]] = {}
        for r in rows:
            if r["outcome"] != "done":
                continue
            key = (r["host"], r["pipeline"], str(r["frame_id"]))
            t_request = float(r["t_request"])
            f = frames.get(key)
            if f is None:
                f = frames[key] = [t_request, dict.fromkeys((p[0] for p in PARTS), 0.0)]
            f[0] = min(f[0], t_request)
            _add_stage(f[1], r)
        return cls((host, pipeline, t, parts) for (host, pipeline, _), (t, parts) in frames.items())

    def mean(self) -> dict[tuple[str, str], dict[str, float]]:
        """(host, pipeline) -> mean seconds per frame in each part."""
        grouped: dict[tuple[str, str], list[dict[str, float]]] = defaultdict(list)
        for host, pipeline, _, parts in self:
            grouped[(host, pipeline)].append(parts)
        return {key: _mean(frames) for key, frames in grouped.items()}

    def over_time(self, bin_s: float) -> dict[tuple[str, str], tuple[np.ndarray, dict[str, np.ndarray]]]:
        """(host, pipeline) -> (bin starts, part -> mean seconds per frame of the frames that
        started in each bin; nan in a bin where none did)."""
        if not bin_s > 0:
            raise ValueError(f"bin_s must be > 0, got {bin_s}")
        grouped: dict[tuple[str, str], dict[int, list[dict[str, float]]]] = defaultdict(lambda: defaultdict(list))
        for host, pipeline, t, parts in self:
            grouped[(host, pipeline)][int(t // bin_s)].append(parts)
        n = 1 + max((k for bins in grouped.values() for k in bins), default=-1)
        out = {}
        for key, bins in grouped.items():
            series = {p: np.full(n, np.nan) for p, _, _ in PARTS}
            for k, frames in bins.items():
                for p, v in _mean(frames).items():
                    series[p][k] = v
            out[key] = (np.arange(n) * bin_s, series)
        return out


def _add_stage(parts: dict[str, float], r: Mapping[str, Any]) -> None:
    """Add one executed stage's parts to its frame's."""
    wait, service, transfer = float(r["queue_wait_s"]), float(r["service_s"]), float(r["transfer_s"])
    window = float(r["t_start"]) - float(r["t_request"]) - wait - transfer
    parts["bid_window_s"] += max(window, 0.0)
    parts["transfer_s"] += transfer
    parts["queue_wait_s"] += wait
    if "kernel_s" in r:
        for p in PHASES:
            parts[p] += float(r[p])
    else:  # an older trace: the service whole
        parts["kernel_s"] += service


def _mean(frames: list[dict[str, float]]) -> dict[str, float]:
    return {p: float(np.mean([f[p] for f in frames])) for p, _, _ in PARTS}


def breakdown(rows: Iterable[Mapping[str, Any]]) -> dict[tuple[str, str], dict[str, float]]:
    """(host, pipeline) -> mean seconds per frame in each part, over its executed stages.

    Per frame, each part is summed over the frame's stages; frames are then averaged. ``rows``
    are trace records (the CSV's strings or a ``ListSink``'s values)."""
    return FrameTimes.from_trace(rows).mean()


def breakdown_figure(summary: Mapping[str, Any], rows: Iterable[Mapping[str, Any]] | FrameTimes) -> Figure:
    """Stacked horizontal bars, one per (host, pipeline), in the summary's order. ``rows``: the
    trace's records, or its ``FrameTimes`` already read."""
    parts = (rows if isinstance(rows, FrameTimes) else FrameTimes.from_trace(rows)).mean()
    keys = [(h, p) for h, e in summary["hosts"].items() for p in e["pipelines"] if (h, p) in parts]
    fig = Figure(figsize=(9, 0.55 * len(keys) + 1.8), layout="constrained")
    ax = fig.subplots()
    y = np.arange(len(keys))[::-1]
    left = np.zeros(len(keys))
    for name, text, colour in PARTS:
        widths = np.array([parts[k][name] for k in keys])
        if name in PHASES and name != "kernel_s" and not widths.any():
            continue  # the stage model has no CPU phases: no empty legend entries
        ax.barh(y, widths, left=left, color=colour, label=text, height=0.6)
        left += widths
    for yi, (h, p) in zip(y, keys, strict=True):
        entry = summary["hosts"][h]["pipelines"][p]
        if entry["completed"]:
            ax.scatter(entry["latency_mean_s"], yi, marker="D", color="black", zorder=3,
                       label="mean end-to-end latency" if yi == y[0] else None)
        budget = entry.get("latency_budget_s")
        if budget:
            ax.plot([budget, budget], [yi - 0.4, yi + 0.4], color="black", ls=(0, (3, 2)), lw=1,
                    label="latency budget" if yi == y[0] else None)
    ax.set_yticks(y, [f"{h} / {p}" for h, p in keys])
    ax.set_xlabel("mean time per frame (s)")
    ax.grid(axis="x", alpha=0.3)
    fig.legend(loc="outside lower center", ncol=3, fontsize=8)
    ax.set_title(f"{summary['scenario']} / {summary['scheduler']} (seed {summary['seed']}): where a "
                 "frame's time goes, summed over its stages", fontsize=10)
    return fig
