"""The World: owns the simpy.Environment, the random streams, devices, network and sources.

``World(scenario, scheduler, seed)`` builds everything from validated config once (pydantic
objects are not touched on the hot path); ``world.run()`` advances time; ``summarize(world)``
turns the counters into a :class:`~cohortsim.metrics.summary.Summary`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import simpy

from cohortsim.config.device import DeviceProfile
from cohortsim.config.loading import resolve_profiles
from cohortsim.config.scenario import Scenario
from cohortsim.config.workload import STAGES
from cohortsim.core.collector import relaxed_collector
from cohortsim.core.rng import Streams
from cohortsim.kernel import faults
from cohortsim.kernel.bid_window import BidWindow
from cohortsim.kernel.counters import Collector
from cohortsim.kernel.frames import FrameSource, StagePath
from cohortsim.kernel.holdings import Holdings
from cohortsim.kernel.network import Network
from cohortsim.kernel.telemetry import sampler, timeline_sampler
from cohortsim.models.device import Device
from cohortsim.models.mobility import build_mobility
from cohortsim.protocol.contract import (
    FleetEntry,
    PipelineFacts,
    Scheduler,
    SchedulerContext,
    StageFacts,
)
from cohortsim.protocol.registry import failure, make_scheduler


class ConservationError(RuntimeError):
    """generated != completed + dropped + failed + in flight: a frame was lost by the kernel."""


class World:
    """A runnable simulation of one scenario under one scheduler and seed."""

    def __init__(self, scenario: Scenario, scheduler: str | Scheduler = "auction",
                 seed: int | None = None, *, trace: Callable[[tuple], None] | None = None,
                 telemetry: Callable[[tuple], None] | None = None,
                 profiles: dict[str, DeviceProfile] | None = None,
                 base_dir: Path | None = None) -> None:
        self.scenario = scenario
        self.seed = scenario.seed if seed is None else int(seed)
        self.env = simpy.Environment(0.0)  # a float clock from the start: 0.0, not 0, in every output
        self.streams = Streams(self.seed)
        self.collector = Collector()
        self.events: list[tuple[float, str, str]] = []
        self.device_timeline: dict[str, dict[str, list[float]]] = {}
        self.channel_timeline: dict[str, list[float]] = {}  # cumulative, at bin edges
        if profiles is None:
            profiles = resolve_profiles(scenario, base_dir if base_dir is not None else scenario.base_dir)
        area = scenario.area
        self.devices: list[Device] = []
        for i, m in enumerate(scenario.fleet):
            mob = build_mobility(m.mobility, (m.position_m[0], m.position_m[1]), area.width_m,
                                 area.height_m, self.streams.py("mobility", m.id))
            self.devices.append(Device(self.env, i, m, profiles[m.id], mob))
        self.by_id = {d.id: d for d in self.devices}
        self.network = Network(self.env, scenario.network, self.streams, self.collector)
        self.bid_window = BidWindow(self.network, self.devices, scenario.network.bid_window_s,
                                    scenario.network.max_bidders, scenario.protocol.offer)
        self.scheduler = make_scheduler(scheduler)
        self.holdings = Holdings(len(self.devices))
        self.stage_path = StagePath(self.env, self.network, self.bid_window, self.scheduler,
                                self.collector, self.holdings,
                                scenario.network.failure_detect_timeout_s)
        self.stage_path.trace = trace
        self.sources: list[FrameSource] = []
        for m in scenario.fleet:
            for p in m.pipelines:
                self.sources.append(self._source(self.by_id[m.id], p))
        self._start_processes(telemetry)

    # ------------------------------------------------------------------ building
    def _source(self, host: Device, p) -> FrameSource:  # noqa: ANN001 - config.scenario.Pipeline
        specs = [STAGES[s] for s in p.stages]
        in_bytes = tuple(p.input_bytes.get(s.name, s.input_bytes) for s in specs)
        # the first stage always reads the camera frame on the host
        from_host = tuple(i == 0 or s.input_source == "host" for i, s in enumerate(specs))
        out_bytes = p.output_bytes if p.output_bytes is not None else specs[-1].output_bytes
        goal = p.fps_goal if p.fps_goal is not None else p.fps
        stats = self.collector.add_pipeline(host.id, p.name, goal, p.fps_window_s,
                                            self.scenario.timeline_bin_s)
        return FrameSource(self.stage_path, host, p.name, tuple(p.stages), p.fps, p.arrival,
                           p.latency_budget_s, p.max_in_flight, in_bytes, from_host, out_bytes, stats)

    def _start_processes(self, telemetry: Callable[[tuple], None] | None) -> None:
        env, sc = self.env, self.scenario
        self.scheduler_ctx = SchedulerContext(
            rng=self.streams.py("scheduler", self.scheduler.name), fleet=self._fleet_facts(),
            now=lambda: env.now, every=self._every,
            np_rng=self.streams.numpy("scheduler", self.scheduler.name),
            network=sc.network, offer=sc.protocol.offer, event=env.event, pipelines=tuple(
                PipelineFacts(s.host.id, s.pipeline, s.stages, s.fps, s.budget_s, s.input_bytes,
                              s.from_host, s.output_bytes) for s in self.sources))
        # devices whose first scheduled event is a join start outside the fleet
        first: dict[str, str] = {}
        for f in sorted(sc.faults.scheduled, key=lambda f: f.at_s):
            first.setdefault(f.device, f.kind)
        for dev_id, kind in first.items():
            if kind == "join":
                self.by_id[dev_id].set_state(0.0, present=False)
        for f in sc.faults.scheduled:
            env.process(faults.scheduled(self, f.at_s, f.kind, self.by_id[f.device]))
        for i, rf in enumerate(sc.faults.random):
            targets = self.devices if rf.device == "*" else [self.by_id[rf.device]]
            for dev in targets:
                env.process(faults.random_failures(self, dev, rf.mtbf_s, rf.mttr_s, i))
        for dev in self.devices:
            if not dev.battery.mains:
                env.process(faults.battery_watchdog(self, dev))
        # telemetry first: processes started at one instant run in creation order, so a planner
        # scheduled at t = 0 already sees the first broadcast
        env.process(sampler(self, sc.telemetry_interval_s, telemetry))
        env.process(timeline_sampler(self, sc.timeline_bin_s))
        try:
            self.scheduler.start(self.scheduler_ctx)
        except Exception as exc:
            raise failure(self.scheduler, "start", exc) from None
        for s in self.sources:
            key = (s.host.id, s.pipeline)
            env.process(s.run(self.streams.py("arrivals", *key), self.streams.py("service", *key)))

    def _fleet_facts(self) -> tuple[FleetEntry, ...]:
        out = []
        for d in self.devices:
            facts = {stage: StageFacts(place.processor, place.mean_s, place.slots,
                                       place.dyn_power_w)
                     for stage, place in d.placement.items() if place is not None}
            out.append(FleetEntry(d.id, d.index, d.role, d.profile.name, facts, d.eirp_dbm,
                                  d.rx_gain_dbi))
        return tuple(out)

    def _every(self, interval_s: float, fn: Callable[[], None]) -> None:
        """Call fn at t = 0 and every interval_s after (for planning schedulers)."""
        if not interval_s > 0:
            raise ValueError("interval_s must be > 0")

        def loop():
            while True:
                fn()
                yield self.env.timeout(interval_s)

        self.env.process(loop())

    # ------------------------------------------------------------------ observers
    # set before the run (tests, RL): the stage path calls them
    @property
    def trace(self) -> Callable[[tuple], None] | None:
        """Per-stage record sink (``cohortsim.kernel.trace.TRACE_COLUMNS``)."""
        return self.stage_path.trace

    @trace.setter
    def trace(self, fn: Callable[[tuple], None] | None) -> None:
        self.stage_path.trace = fn

    @property
    def stage_hook(self) -> Callable[..., None] | None:
        """Called as ``(frame, stage_index, executor, t_request, t_end)`` after each stage."""
        return self.stage_path.stage_hook

    @stage_hook.setter
    def stage_hook(self, fn: Callable[..., None] | None) -> None:
        self.stage_path.stage_hook = fn

    @property
    def frame_hook(self) -> Callable[..., None] | None:
        """Called as ``(source, frame, outcome, latency_s, success)`` when a frame ends."""
        return self.stage_path.frame_hook

    @frame_hook.setter
    def frame_hook(self, fn: Callable[..., None] | None) -> None:
        self.stage_path.frame_hook = fn

    @property
    def arrival_hook(self) -> Callable[[str, str, float], None] | None:
        """Called as ``(host, pipeline, t)`` at every camera frame, admitted or not."""
        return self.stage_path.arrival_hook

    @arrival_hook.setter
    def arrival_hook(self, fn: Callable[[str, str, float], None] | None) -> None:
        self.stage_path.arrival_hook = fn

    # ------------------------------------------------------------------ used by the kernel
    def log_membership(self, dev: Device, kind: str) -> None:
        """Record a membership event now: fail, repair, join, leave, out of range and back."""
        self.events.append((self.env.now, dev.id, kind))

    def nearest_peer(self, dev: Device, now: float) -> Device | None:
        """The peer a device's telemetry n vector refers to in ad-hoc mode: the closest other
        present device (in a call for bids, n is the link to the calling host instead)."""
        if self.network.ap:
            return None
        x, y = dev.position(now)
        best, best_d = None, math.inf
        for h in self.devices:
            if h is dev or not h.present:
                continue
            hx, hy = h.position(now)
            d = (hx - x) ** 2 + (hy - y) ** 2
            if d < best_d:
                best, best_d = h, d
        return best

    # ------------------------------------------------------------------ running
    def run(self, until: float | None = None,
            progress: Callable[[float], None] | None = None, chunks: int = 100) -> None:
        """Advance to ``until`` (default: the scenario's duration), then settle the integrals."""
        end = self.scenario.duration_s if until is None else until
        with relaxed_collector():  # short-lived objects by the million: see core/collector.py
            if progress is None:
                self.env.run(until=end)
            else:
                step = end / chunks
                for k in range(1, chunks + 1):
                    self.env.run(until=min(end, k * step))
                    progress(self.env.now)
        for dev in self.devices:
            dev.advance(self.env.now)
        self.check_conservation()

    def check_conservation(self) -> None:
        """generated = completed + dropped + failed + in flight, for every pipeline."""
        for src in self.sources:
            s = src.stats
            if s.generated != s.completed + s.dropped + s.failed + src.in_flight:
                raise ConservationError(
                    f"{s.host}/{s.name}: generated {s.generated} != completed {s.completed} + "
                    f"dropped {s.dropped} + failed {s.failed} + in flight {src.in_flight}")
