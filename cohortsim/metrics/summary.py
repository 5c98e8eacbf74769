"""The run summary (docs/outputs.md): a pure function of the world's counters."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

from cohortsim.config.documents import Document, read_document
from cohortsim.kernel.counters import EMPTY_BIN
from cohortsim.protocol.registry import failure

if TYPE_CHECKING:
    from cohortsim.kernel.world import World
    from cohortsim.protocol.contract import Scheduler

SCHEMA_VERSION = 2


class PipelineResult(Document):
    """One (host, pipeline) of a run (every field is in ``cohortsim metrics``)."""

    generated: int
    completed: int
    dropped: int
    failed: int
    in_flight: int
    deadline_misses: int
    successes: int
    success_rate: float
    fps: float
    fps_goal: float
    latency_budget_s: float
    latency_p50_s: float
    latency_p95_s: float
    latency_p99_s: float
    latency_mean_s: float
    offload_share: float
    queue_wait_mean_s: float
    service_mean_s: float
    transfer_mean_s: float
    reauctions: int


class HostResult(Document):
    success_rate: float
    pipelines: dict[str, PipelineResult]


class DeviceResult(Document):
    profile: str
    role: Literal["host", "executor"]
    cpu_util: float
    gpu_util: float
    offload_share: float
    stages_run: int
    energy_wh: float
    total_energy_wh: float
    soc_drop_pct: float
    final_soc: float
    mean_power_w: float
    failed: bool
    failures: int
    placement: dict[str, Literal["gpu", "cpu", "infeasible"]]
    policy_profile: str | None = None
    """rl only: the profile whose policy this device bids with (one it was not trained on)."""


class NetworkResult(Document):
    bytes_moved: int
    control_messages: int
    auctions: int


class SummaryDocument(Document):
    """``summary.json`` (docs/outputs.md)."""

    schema_version: Literal[2]
    scenario: str
    scheduler: str
    seed: int
    sim_time_s: float
    wall_time_s: float
    stages_executed: int
    hosts: dict[str, HostResult]
    devices: dict[str, DeviceResult]
    network: NetworkResult
    events: list[tuple[float, str, str]]
    timeline: dict[str, Any]
    """Binned series: per pipeline FPS / success / latency, per device SoC / energy / position,
    and the shared channel's utilisation and queued airtime."""


def read_summary(data: Any, source: str) -> SummaryDocument:
    """A summary read back from JSON; ConfigError (one line) when it does not fit."""
    return read_document(SummaryDocument, data, source, what="run summary",
                         version_field="schema_version", version=SCHEMA_VERSION)


def _ratio(num: float, den: float) -> float:
    return num / den if den > 0 else 0.0


@dataclass
class Summary:
    """Everything a run reports; ``to_dict()`` is the stable JSON document."""

    scenario: str
    scheduler: str
    seed: int
    sim_time_s: float
    wall_time_s: float
    stages_executed: int
    hosts: dict[str, dict[str, Any]]
    devices: dict[str, dict[str, Any]]
    network: dict[str, Any]
    events: list[list[Any]] = field(default_factory=list)
    timeline: dict[str, Any] = field(default_factory=dict)
    """Binned series: per pipeline FPS / latency / success, per device SoC / energy / position."""
    trace: list[dict[str, Any]] | None = None
    """Per-stage records when the run was asked to keep them (not part of the JSON)."""

    def to_dict(self) -> dict[str, Any]:
        return {
            "schema_version": SCHEMA_VERSION,
            "scenario": self.scenario,
            "scheduler": self.scheduler,
            "seed": self.seed,
            "sim_time_s": self.sim_time_s,
            "wall_time_s": self.wall_time_s,
            "stages_executed": self.stages_executed,
            "hosts": self.hosts,
            "devices": self.devices,
            "network": self.network,
            "events": self.events,
            "timeline": self.timeline,
        }

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent)  # keys in the order of to_dict

    def success(self, host: str) -> float:
        """A host's success rate (fraction)."""
        return self.hosts[host]["success_rate"]


def channel_series(world: World, t: float) -> dict[str, Any]:
    """Per timeline bin up to t: the share of channel time on air (``utilisation``), and the
    mean and the peak airtime queued or on air (``queued_airtime_mean_s`` / ``_peak_s``: what a
    new transfer would wait, the load bidders sense). Per channel, averaged over channels."""
    c = world.channel_timeline
    times, air, queued, peak = (list(c[k]) for k in ("t", "air_s", "queued_s2", "peak_s"))
    if times and times[-1] < t:  # close the last bin at the summary's time
        times.append(t)
        for series, value in zip((air, queued, peak), world.network.channel_totals(t), strict=True):
            series.append(value)
    n = len(world.network.channels)
    out: dict[str, Any] = {"channels": n, "utilisation": [], "queued_airtime_mean_s": [],
                           "queued_airtime_peak_s": []}
    for k in range(len(times) - 1):
        width = n * (times[k + 1] - times[k])
        out["utilisation"].append((air[k + 1] - air[k]) / width)
        out["queued_airtime_mean_s"].append((queued[k + 1] - queued[k]) / width)
        out["queued_airtime_peak_s"].append(peak[k + 1] / n)
    return out


def _device_notes(scheduler: Scheduler) -> dict[str, dict[str, str]]:
    """What the scheduler adds per device (rl: policy masking); a note that is not a field of
    the device entry is the scheduler's error, named as such."""
    try:
        notes = scheduler.device_notes()
        for note in notes.values():
            for key in note:
                if key not in DeviceResult.model_fields:
                    raise ValueError(f"{key!r} is not a field of a summary's device entry")
    except Exception as exc:
        raise failure(scheduler, "device_notes", exc) from None
    return notes


def _pipeline_result(src: Any, t: float) -> PipelineResult:
    """One (host, pipeline)'s counters over a run of ``t`` seconds."""
    s = src.stats
    resolved = s.completed + s.dropped + s.failed
    return PipelineResult(
        generated=s.generated, completed=s.completed, dropped=s.dropped, failed=s.failed,
        in_flight=src.in_flight, deadline_misses=s.deadline_misses, successes=s.successes,
        success_rate=_ratio(s.successes, resolved), fps=_ratio(s.completed, t),
        fps_goal=s.fps_goal, latency_budget_s=src.budget_s,
        latency_p50_s=s.latency.quantile(0.50), latency_p95_s=s.latency.quantile(0.95),
        latency_p99_s=s.latency.quantile(0.99), latency_mean_s=s.latency.mean,
        offload_share=_ratio(s.stages_offloaded, s.stages_total),
        queue_wait_mean_s=_ratio(s.queue_wait_s, s.stages_total),
        service_mean_s=_ratio(s.service_s, s.stages_total),
        transfer_mean_s=_ratio(s.transfer_s, s.stages_total), reauctions=s.reauctions)


def _hosts(world: World, t: float) -> dict[str, dict[str, Any]]:
    """Per host: its pipelines, and its success over all of them (the paper's per-robot number)."""
    tally: dict[str, list[int]] = {}  # host -> [successes, frames resolved], over its pipelines
    pipelines: dict[str, dict[str, PipelineResult]] = {}
    for src in world.sources:
        s = src.stats
        counts = tally.setdefault(s.host, [0, 0])
        counts[0] += s.successes
        counts[1] += s.completed + s.dropped + s.failed
        pipelines.setdefault(s.host, {})[s.name] = _pipeline_result(src, t)
    return {h: HostResult(success_rate=_ratio(*tally[h]), pipelines=p).model_dump(exclude_none=True)
            for h, p in pipelines.items()}


def _devices(world: World, t: float) -> dict[str, dict[str, Any]]:
    """Per device: utilisation, energy, battery, failures, where each used stage runs, and what
    the scheduler notes of it."""
    used = sorted({st for src in world.sources for st in src.stages})
    notes = _device_notes(world.scheduler)
    devices: dict[str, dict[str, Any]] = {}
    for d in world.devices:
        own = [src.stats for src in world.sources if src.host is d]
        total = sum(s.stages_total for s in own)
        devices[d.id] = DeviceResult(
            profile=d.profile.name, role=d.role, cpu_util=_ratio(d.cpu_util_s, t),
            gpu_util=_ratio(d.gpu_busy_s, t),
            offload_share=_ratio(sum(s.stages_offloaded for s in own), total),
            stages_run=d.stages_run, energy_wh=d.compute_j / 3600.0,
            total_energy_wh=d.total_j / 3600.0,
            soc_drop_pct=100.0 * (d.battery.initial_soc - d.battery.soc),  # 0 on mains: it never drains
            final_soc=d.battery.soc, mean_power_w=_ratio(d.total_j, t), failed=d.failures > 0,
            failures=d.failures,
            placement={st: (d.placement[st].processor if d.placement[st] else "infeasible") for st in used},
            **notes.get(d.id, {})).model_dump(exclude_none=True)
    return devices


def _timeline(world: World, t: float) -> dict[str, Any]:
    """The binned series: per pipeline, per device and the shared channel."""
    net = world.scenario.network
    timeline: dict[str, Any] = {
        "bin_s": world.scenario.timeline_bin_s, "pipelines": {}, "devices": world.device_timeline,
        "area_m": [world.scenario.area.width_m, world.scenario.area.height_m],
        "access_point_m": net.access_point_position_m if net.topology == "access_point" else None,
        "channel": channel_series(world, t)}
    nbins = int(t / world.scenario.timeline_bin_s + 1e-9)
    for src in world.sources:
        s = src.stats
        rows = s.bins + [EMPTY_BIN] * (nbins - len(s.bins))  # bins after the last completion
        timeline["pipelines"].setdefault(s.host, {})[s.name] = {
            "fps": [r[0] / s.bin_s for r in rows],
            "success": [_ratio(r[1], r[0]) for r in rows],
            "latency_mean_s": [_ratio(r[2], r[0]) for r in rows],
            "latency_max_s": [r[3] for r in rows],
        }
    return timeline


def summarize(world: World, wall_time_s: float = 0.0) -> Summary:
    """Collect per-host, per-pipeline and per-device metrics from a finished world."""
    t = world.env.now
    c = world.collector
    network = NetworkResult(bytes_moved=c.bytes_moved, control_messages=c.control_messages,
                            auctions=c.auctions).model_dump()
    return Summary(
        scenario=world.scenario.name, scheduler=world.scheduler.name, seed=world.seed,
        sim_time_s=t, wall_time_s=wall_time_s, stages_executed=c.stages_executed,
        hosts=_hosts(world, t), devices=_devices(world, t), network=network,
        events=[[round(ev[0], 6), ev[1], ev[2]] for ev in world.events],
        timeline=_timeline(world, t),
    )
