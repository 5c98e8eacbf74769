"""Frames and their journey through a pipeline: the per-stage hot path.

Per stage: call for bids (unless the scheduler is local), the scheduler picks a winner, the
stage input moves over the shared channel if it is elsewhere, the stage queues on the winner's
GPU or CPU, runs, and is recorded. After the last stage the result returns to the host.

Failures reach a frame as ``simpy.Interrupt``: from its executor (the work is lost; the host
notices after the heartbeat timeout and re-auctions the stage) or from its own host (the frame
fails). No frame vanishes: every one ends completed, dropped or failed, or is still in flight.
"""

from __future__ import annotations

import operator
from collections.abc import Generator
from typing import TYPE_CHECKING

import simpy

from cohortsim.protocol.request import StageRequest

if TYPE_CHECKING:
    from cohortsim.kernel.world import World
    from cohortsim.metrics.collector import PipelineStats
    from cohortsim.models.device import Device

HOST_DOWN = "host-down"
LINK_LOST = "link-lost"


class Frame:
    """One camera frame of one pipeline."""

    __slots__ = ("id", "source", "t_arrive", "deadline_s", "z", "proc", "pending")

    def __init__(self, fid: int, source: FrameSource, t: float, z: tuple[float, ...]) -> None:
        self.id = fid
        self.source = source
        self.t_arrive = t
        self.deadline_s = t + source.budget_s
        self.z = z  # one standard-normal draw per stage: the service-time quantile (CRN)
        self.proc: simpy.Process | None = None
        self.pending = False  # an interrupt is on its way

    def interrupt(self, cause: object) -> None:
        """Deliver a failure to the frame's process (at most one outstanding)."""
        proc = self.proc
        if proc is not None and proc.is_alive and not self.pending:
            self.pending = True
            proc.interrupt(cause)


class FrameSource:
    """One (host, pipeline): emits frames and holds their static stage data."""

    def __init__(self, world: World, host: Device, pipeline: str, stages: tuple[str, ...],
                 fps: float, arrival: str, budget_s: float, max_in_flight: int,
                 input_bytes: tuple[int, ...], sources: tuple[bool, ...], output_bytes: int,
                 stats: PipelineStats) -> None:
        self.world, self.host, self.pipeline = world, host, pipeline
        self.stages, self.fps, self.arrival = stages, fps, arrival
        self.budget_s, self.max_in_flight = budget_s, max_in_flight
        self.input_bytes = input_bytes
        self.from_host = sources  # True where the stage's input is on the host
        self.output_bytes = output_bytes
        self.stats = stats
        self.in_flight = 0

    def run(self) -> Generator[simpy.Event, object, None]:
        """The arrival process. Arrival draws happen even while the host is down, so the
        sequence of arrival times is the same under every scheduler."""
        world, host, stats = self.world, self.host, self.stats
        env = world.env
        arrivals = world.streams.py("arrivals", host.id, self.pipeline)
        quantiles = world.streams.py("service", host.id, self.pipeline)
        n = len(self.stages)
        periodic = self.arrival == "periodic"
        period = 1.0 / self.fps
        # a random phase keeps hosts' cameras from ticking in lockstep
        yield env.timeout(arrivals.uniform(0.0, period))
        while True:
            z = tuple([quantiles.gauss(0.0, 1.0) for _ in range(n)])
            if world.arrival_hook is not None:
                world.arrival_hook(host.id, self.pipeline, env.now)
            if host.present and host.alive and host.accepting:
                stats.generated += 1
                if self.in_flight >= self.max_in_flight:
                    stats.dropped += 1
                    world.frame_done(self, None, "dropped")
                else:
                    frame = Frame(world.next_frame_id(), self, env.now, z)
                    self.in_flight += 1
                    host.hosted.add(frame)
                    frame.proc = env.process(run_frame(world, frame))
            yield env.timeout(period if periodic else arrivals.expovariate(self.fps))


def run_frame(world: World, frame: Frame) -> Generator[simpy.Event, object, None]:
    """Carry one frame through its chain (the per-stage hot path)."""
    env = world.env
    src = frame.source
    host = src.host
    stages = src.stages
    n = len(stages)
    net = world.network
    scheduler = world.scheduler
    auction = scheduler.uses_auction
    detect_s = world.detect_timeout_s
    stats = src.stats
    trace = world.trace
    collector = world.collector
    on_stage = world.stage_hook
    holders: list[Device | None] = [None] * n  # who holds each stage's output
    epochs = [0] * n  # the holder's failure count when it produced it (a crash loses it)
    i = 0
    backoff = 0.0
    outcome = "completed"
    sender: Device | None = None  # the holder of the input while it is being sent
    feedback = world.stage_feedback
    while True:
        winner: Device | None = None
        try:
            if backoff:
                yield env.timeout(backoff)
                backoff = 0.0
            if i == n:  # return the result to the host
                last = holders[n - 1]
                if last is not host:
                    if not (last.alive and last.present and last.failures == epochs[n - 1]):
                        i -= 1  # the result died with its executor: run the last stage again
                        continue
                    if not net.path(last, host, env.now).up:
                        # the executor is out of range: give up on this copy and run it again
                        i -= 1
                        stats.reauctions += 1
                        backoff = detect_s
                        continue
                    winner = last
                    last.users.add(frame)
                    if not (yield from net.transfer(last, host, src.output_bytes)):
                        raise simpy.Interrupt(LINK_LOST)
                break
            stage = stages[i]
            if src.from_host[i]:
                source = host
            else:
                source = holders[i - 1]
                if source.failures != epochs[i - 1]:
                    source = None
            if source is None or not (source.alive and source.present):
                i -= 1  # the input was lost with the device that produced it
                continue
            t_req = env.now
            if auction:
                req = StageRequest(frame.id, host, src.pipeline, stage, i, n, src.input_bytes[i],
                                   src.output_bytes, source, frame.deadline_s, t_req)
                views, wait, messages = world.bid_window.call(req)
                collector.control_messages += messages
                collector.auctions += 1
                if not views:
                    if source is not host:
                        # the input sits on a device nobody can reach: produce it again
                        i -= 1
                        backoff = detect_s
                        continue
                    outcome = "failed"  # nobody can run this stage
                    break
                pick = scheduler.choose(req, views)
                if isinstance(pick, simpy.Event):  # a deferred decision (an external agent decides)
                    pick = yield pick
                pick = operator.index(pick)
                if not 0 <= pick < len(views):
                    raise IndexError(f"scheduler {scheduler.name!r} chose bidder {pick} of {len(views)}")
                chosen = views[pick]
                winner, place = chosen.device, chosen.placement
                if wait > 0.0:
                    yield env.timeout(wait)
                    if not (winner.alive and winner.present):
                        raise simpy.Interrupt(winner)
                if source is not host and source.failures != epochs[i - 1]:
                    i -= 1  # the input died with its holder during the bid window
                    continue
            else:
                if host.placement[stage] is None:
                    outcome = "failed"  # infeasible on the host and nobody else may run it
                    break
                winner, place = host, host.placement[stage]
            winner.users.add(frame)
            t_x = env.now
            if source is not winner:
                if source is not host:
                    sender = source  # a crash of the holder mid-transfer loses the input too
                    source.users.add(frame)
                if not (yield from net.transfer(source, winner, src.input_bytes[i])):
                    raise simpy.Interrupt(LINK_LOST)
                if sender is not None:
                    sender.users.discard(frame)
                    sender = None
            proc_name = place.processor
            t_q = env.now
            winner.queued += 1
            winner.backlog_s[proc_name] += place.sampler.mean_s
            started = False
            try:
                with winner.resource(proc_name).request() as slot:
                    yield slot
                    t_s = env.now
                    winner.advance(t_s)  # the temperature now, not at the last event
                    service = place.sampler(frame.z[i]) * winner.thermal.slowdown()
                    winner.busy(t_s, proc_name, 1, place.ram_mb)
                    started = True
                    yield env.timeout(service)
            finally:
                winner.queued -= 1
                winner.backlog_s[proc_name] -= place.sampler.mean_s
                if started:
                    winner.busy(env.now, proc_name, -1, place.ram_mb)
            t_e = env.now
            winner.users.discard(frame)
            winner.stages_run += 1
            collector.stages_executed += 1
            stats.stages_total += 1
            if winner is not host:
                stats.stages_offloaded += 1
            stats.queue_wait_s += t_s - t_q
            stats.service_s += t_e - t_s
            stats.transfer_s += t_q - t_x
            holders[i] = winner
            epochs[i] = winner.failures
            if trace is not None:
                trace((frame.id, host.id, src.pipeline, stage, winner.id, t_req, t_s, t_e,
                       t_s - t_q, t_e - t_s, t_q - t_x, t_e <= frame.deadline_s, "done"))
            if on_stage is not None:
                on_stage(frame, i, winner, t_req, t_e)
            if feedback:
                scheduler.on_stage_done({
                    "frame_id": frame.id, "host": host.id, "pipeline": src.pipeline, "stage": stage,
                    "stage_index": i, "executor": winner.id, "t_request": t_req, "t_start": t_s,
                    "t_end": t_e, "queue_wait_s": t_s - t_q, "service_s": t_e - t_s,
                    "transfer_s": t_q - t_x, "deadline_met": t_e <= frame.deadline_s})
            i += 1
        except simpy.Interrupt as intr:
            frame.pending = False
            if winner is not None:
                winner.users.discard(frame)
            if sender is not None:
                sender.users.discard(frame)
                sender = None
            cause = intr.cause
            if cause == HOST_DOWN:
                outcome = "failed"
                break
            stats.reauctions += 1
            if trace is not None and i < n:
                trace((frame.id, host.id, src.pipeline, stages[i],
                       winner.id if winner is not None else "", env.now, env.now, env.now,
                       0.0, 0.0, 0.0, False, "lost"))
            backoff = detect_s  # the host notices by heartbeat timeout, then re-auctions
        finally:
            if winner is not None and i == n:
                winner.users.discard(frame)
    host.hosted.discard(frame)
    src.in_flight -= 1
    world.frame_done(src, frame, outcome)
