"""The metric catalogue: every number a run summary reports, with its unit, its direction and
what it means. The sweep rows, the QoS gate and the figures read names, units and directions
from here; ``cohortsim metrics`` prints it, and docs/outputs.md lists the same names
(a test keeps them in step).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

Level = Literal["host", "pipeline", "device", "network"]


@dataclass(frozen=True)
class Metric:
    """One reported number."""

    name: str
    level: Level
    unit: str
    higher_is_better: bool | None
    """True or False when one direction is better (the gate and the plots use it); None when
    the number only describes the run (a count of frames generated, say)."""
    description: str

    @property
    def axis_label(self) -> str:
        """The label a figure puts on an axis of this metric."""
        return f"{self.name} ({self.unit})" if self.unit else self.name


_M = Metric
CATALOGUE: tuple[Metric, ...] = (
    _M("success_rate", "host", "fraction", True,
       "Successful frames over resolved frames (completed + dropped + failed), over all the host's pipelines."),
    _M("generated", "pipeline", "frames", None, "Camera frames admitted while the host was up."),
    _M("completed", "pipeline", "frames", True, "Frames whose result reached the host."),
    _M("dropped", "pipeline", "frames", False,
       "Frames refused because max_in_flight frames were already in flight."),
    _M("failed", "pipeline", "frames", False,
       "Frames lost with their host, or with no device able to run a stage."),
    _M("in_flight", "pipeline", "frames", None, "Frames still in flight when the run ended."),
    _M("deadline_misses", "pipeline", "frames", False, "Completed frames later than the latency budget."),
    _M("successes", "pipeline", "frames", True,
       "Frames completed within the budget while the trailing FPS met the goal."),
    _M("success_rate", "pipeline", "fraction", True,
       "Successes over resolved frames (completed + dropped + failed)."),
    _M("fps", "pipeline", "FPS", True, "Completed frames per simulated second."),
    _M("fps_goal", "pipeline", "FPS", None, "The pipeline's frame-rate goal."),
    _M("latency_budget_s", "pipeline", "s", None, "The pipeline's end-to-end latency budget (its deadline after arrival)."),
    _M("latency_p50_s", "pipeline", "s", False, "Median end-to-end latency of completed frames (1 % sketch)."),
    _M("latency_p95_s", "pipeline", "s", False, "95th percentile end-to-end latency (1 % sketch)."),
    _M("latency_p99_s", "pipeline", "s", False, "99th percentile end-to-end latency (1 % sketch)."),
    _M("latency_mean_s", "pipeline", "s", False, "Mean end-to-end latency of completed frames."),
    _M("offload_share", "pipeline", "fraction", None, "Share of the pipeline's stages run on another device."),
    _M("queue_wait_mean_s", "pipeline", "s", False, "Mean wait of a stage in its processor's line."),
    _M("service_mean_s", "pipeline", "s", False, "Mean service time of a stage, throttling included."),
    _M("transfer_mean_s", "pipeline", "s", False,
       "Mean time from the award to the stage joining its line: the input's transfer, channel queue included."),
    _M("reauctions", "pipeline", "stages", False, "Stages auctioned again after their work was lost."),
    _M("cpu_util", "device", "fraction", None, "Time-mean CPU utilisation."),
    _M("gpu_util", "device", "fraction", None, "Time-mean GPU utilisation."),
    _M("offload_share", "device", "fraction", None,
       "Share of the stages of the device's own pipelines run elsewhere."),
    _M("stages_run", "device", "stages", None, "Stages the device executed, for any host."),
    _M("energy_wh", "device", "Wh", False, "Compute energy: CPU, GPU and payload (the paper's Energy)."),
    _M("total_energy_wh", "device", "Wh", False, "All energy drawn: compute, radio, platform and motion."),
    _M("soc_drop_pct", "device", "%", False, "State of charge lost over the run, percentage points (0 on mains)."),
    _M("final_soc", "device", "fraction", True, "State of charge at the end."),
    _M("mean_power_w", "device", "W", False, "Total energy over the run's duration."),
    _M("failed", "device", "bool", False, "Whether the device failed at least once."),
    _M("failures", "device", "count", False, "How many times it failed (crash, random, battery)."),
    _M("bytes_moved", "network", "bytes", None, "Bytes carried over the shared channel."),
    _M("control_messages", "network", "messages", None, "Calls, bids and awards exchanged."),
    _M("auctions", "network", "calls", None, "Calls for bids."),
)
"""Every metric of the summary, by level (a name may appear at two levels)."""

BY_KEY: dict[tuple[Level, str], Metric] = {(m.level, m.name): m for m in CATALOGUE}


def metric(level: Level, name: str) -> Metric:
    """The catalogue entry for a name at a level (KeyError names both when unknown)."""
    try:
        return BY_KEY[(level, name)]
    except KeyError:
        raise KeyError(f"no {level} metric {name!r} in the catalogue") from None


SWEEP_COLUMNS: dict[Level, tuple[str, ...]] = {
    "host": ("success_rate",),
    "pipeline": ("success_rate", "fps", "latency_p50_s", "latency_p95_s", "dropped", "failed"),
    "device": ("energy_wh", "soc_drop_pct", "offload_share", "cpu_util", "gpu_util", "failed"),
    "network": ("bytes_moved", "control_messages", "auctions"),
}
"""What a sweep row carries per host, pipeline, device and for the network, in column order."""


def sweep_metrics(level: Level) -> tuple[str, ...]:
    """The names a sweep row carries at a level, in column order."""
    return SWEEP_COLUMNS[level]


def for_column(column: str) -> Metric | None:
    """The metric behind a sweep column (``host.metric``, ``host.pipeline.metric``,
    ``device.metric``, ``network.metric``), or None for a column outside the catalogue."""
    parts = column.split(".")
    if parts[0] == "network" and len(parts) == 2:
        return BY_KEY.get(("network", parts[1]))
    if len(parts) == 3:
        return BY_KEY.get(("pipeline", parts[2]))
    if len(parts) == 2:
        return BY_KEY.get(("host", parts[1])) or BY_KEY.get(("device", parts[1]))
    return None


for _level, _names in SWEEP_COLUMNS.items():  # the sweep columns are catalogue metrics
    for _name in _names:
        metric(_level, _name)
