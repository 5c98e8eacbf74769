"""Frames and their journey through a pipeline: the per-stage hot path (docs/architecture.md).

A frame's process runs these steps for each stage of its pipeline (paper section IV-A):

1. **locate the input**: the camera frame on the host, or the previous stage's output on the
   device that produced it. If that device has crashed or left since, the previous stage runs
   again (``locate_input``);
2. **call for bids** and wait out the bid window (``call_for_bids``); the local Baseline skips
   the call and keeps every stage on the host (``local_award``);
3. **award** the stage to the bidder the scheduler picks;
4. **move the input** to the winner over the shared channel, if it is elsewhere;
5. **serve** the stage on the winner's GPU or CPU, FIFO behind its line (``serve``);

then it **returns the result** to the host (``return_result``) and the frame is booked.

Failures reach a frame as ``simpy.Interrupt``: from a device that held its work (the work is
lost; the host notices after the heartbeat timeout and re-auctions the stage) or from its own
host (the frame fails). :class:`~cohortsim.kernel.holdings.Holdings` is the one record of which
devices hold a frame's work. No frame vanishes: every one ends completed, dropped or failed, or
is still in flight.
"""

from __future__ import annotations

import math
import operator
import random
from collections.abc import Callable, Generator
from enum import Enum, StrEnum
from typing import TYPE_CHECKING, Any

import simpy

from cohortsim.protocol.contract import Scheduler
from cohortsim.protocol.registry import SchedulerError, failure
from cohortsim.protocol.request import StageRequest

if TYPE_CHECKING:
    from cohortsim.kernel.bid_window import BidWindow
    from cohortsim.kernel.counters import Collector, PipelineStats
    from cohortsim.kernel.holdings import Holdings
    from cohortsim.kernel.network import Network
    from cohortsim.models.compute import Placement
    from cohortsim.models.device import Device
    from cohortsim.models.sharing import Job, SharedProcessor
    from cohortsim.protocol.contract import Scheduler

class Outcome(StrEnum):
    """How a frame ended. A ``str``, so hooks, plugins and JSON read the plain names."""

    COMPLETED = "completed"
    """Its result reached the host (on time or late)."""
    FAILED = "failed"
    """Its host went down, or no device could run one of its stages."""
    DROPPED = "dropped"
    """It arrived while its pipeline had its limit of frames in flight."""


class Cause(StrEnum):
    """Why a frame's process was interrupted, when no device is to blame (a device that
    crashed with the frame's work is itself the cause)."""

    HOST_DOWN = "host-down"
    """The frame's own host went down (the frame fails)."""
    LINK_LOST = "link-lost"
    """The route vanished between the award and the transfer."""


class NoAward(Enum):
    """Why ``call_for_bids`` awarded the stage to nobody."""

    NOBODY = "nobody"
    """No device can run the stage (the frame fails)."""
    INPUT_LOST = "input-lost"
    """The input's holder crashed during the bid window."""
    UNREACHABLE = "unreachable"
    """Nobody the input's holder can reach can run the stage."""




class Frame:
    """One camera frame of one pipeline."""

    __slots__ = ("id", "source", "host", "t_arrive", "deadline_t", "z", "proc", "pending", "on", "outputs",
                 "backoff_s", "marks")

    def __init__(self, fid: int, source: FrameSource, t: float, z: tuple[float, ...]) -> None:
        self.id = fid
        self.source = source
        self.host = source.host
        self.t_arrive = t
        self.deadline_t = t + source.budget_s  # a clock time, not a duration
        self.z = z  # one standard-normal draw per stage: the service-time quantile (CRN)
        self.proc: simpy.Process | None = None
        self.pending = False  # an interrupt is on its way
        self.on: tuple[Device, ...] = ()  # where its work sits now (Holdings keeps this)
        # per stage: (who holds its output, that device's failure count when it produced it)
        self.outputs: list[tuple[Device, int] | None] = [None] * len(z)
        self.backoff_s = 0.0  # wait before the next step (the heartbeat timeout after a loss)
        self.marks = (0.0, 0.0)  # the last callback's kernels: (start, end) times (the trace's phases)

    def interrupt(self, cause: object) -> None:
        """Deliver a failure to the frame's process (at most one outstanding)."""
        proc = self.proc
        if proc is not None and proc.is_alive and not self.pending:
            self.pending = True
            proc.interrupt(cause)

    def keep(self, i: int, dev: Device) -> None:
        """Stage i's output now sits on ``dev``."""
        self.outputs[i] = (dev, dev.failures)

    def lose(self, i: int) -> None:
        """Stage i's output is of no use (unreachable): the stage runs again."""
        self.outputs[i] = None


class StagePath:
    """The collaborators of the per-stage path: what the frame processes use, not the World.

    The observer hooks (``trace``, ``stage_hook``, ``frame_hook``, ``arrival_hook``) may be set
    after construction, before the run; ``cohortsim.World`` forwards its own to these.
    """

    def __init__(self, env: simpy.Environment, network: Network, bid_window: BidWindow,
                 scheduler: Scheduler, collector: Collector, holdings: Holdings,
                 detect_timeout_s: float) -> None:
        self.env, self.network, self.bid_window = env, network, bid_window
        self.scheduler, self.collector, self.holdings = scheduler, collector, holdings
        self.detect_timeout_s = detect_timeout_s
        self.trace: Callable[[tuple], None] | None = None
        self.stage_hook: Callable[..., None] | None = None
        self.frame_hook: Callable[..., None] | None = None
        self.arrival_hook: Callable[[str, str, float], None] | None = None
        # feedback costs a call per stage: only schedulers that override it get it
        kind = type(scheduler)
        self.stage_feedback = kind.on_stage_done is not Scheduler.on_stage_done
        self.frame_feedback = kind.on_frame_done is not Scheduler.on_frame_done
        self._frame_ids = 0

    def new_frame(self, source: FrameSource, z: tuple[float, ...]) -> Frame:
        """Admit a frame: it is hosted, in flight, and its process starts now."""
        self._frame_ids += 1
        frame = Frame(self._frame_ids, source, self.env.now, z)
        source.in_flight += 1
        self.holdings.host(frame)
        frame.proc = self.env.process(run_frame(self, frame))
        return frame

    def frame_done(self, src: FrameSource, frame: Frame | None, outcome: Outcome) -> None:
        """Book a frame's end: completed (with latency and success), failed or dropped."""
        stats = src.stats
        now = self.env.now
        success = False
        latency = math.nan
        if frame is not None:
            self.holdings.unhost(frame)
            src.in_flight -= 1
        if outcome is Outcome.COMPLETED:
            assert frame is not None  # only a frame that was never emitted has none
            latency = now - frame.t_arrive
            success = stats.complete(now, latency, src.budget_s)
        elif outcome is Outcome.FAILED:
            stats.failed += 1
        if self.frame_hook is not None:
            self.frame_hook(src, frame, outcome, latency, success)
        if self.frame_feedback:
            try:
                self.scheduler.on_frame_done({
                    "frame_id": frame.id if frame is not None else None, "host": src.host.id,
                    "pipeline": src.pipeline, "outcome": outcome, "latency_s": latency,
                    "success": success, "t": now})
            except Exception as exc:
                raise failure(self.scheduler, "on_frame_done", exc) from None

    def stage_done(self, frame: Frame, i: int, winner: Device, place: Placement, t_req: float,
                   t_x: float, t_q: float, t_s: float, t_e: float) -> None:
        """Book an executed stage: counters, the trace, hooks and scheduler feedback."""
        processor = place.processor
        src = frame.source
        stats = src.stats
        winner.stages_run += 1
        self.collector.stages_executed += 1
        stats.stages_total += 1
        if winner is not src.host:
            stats.stages_offloaded += 1
        stats.queue_wait_s += t_s - t_q
        stats.service_s += t_e - t_s
        stats.transfer_s += t_q - t_x
        if self.trace is not None:
            self.trace((frame.id, src.host.id, src.pipeline, src.stages[i], winner.id, t_req, t_s,
                        t_e, t_s - t_q, t_e - t_s, t_q - t_x, t_e <= frame.deadline_t, "done",
                        processor, *_phases(frame, winner, place, t_s, t_e)))
        if self.stage_hook is not None:
            self.stage_hook(frame, i, winner, t_req, t_e)
        if self.stage_feedback:
            try:
                self.scheduler.on_stage_done({
                    "frame_id": frame.id, "host": src.host.id, "pipeline": src.pipeline,
                    "stage": src.stages[i], "stage_index": i, "executor": winner.id,
                    "processor": processor,
                    "t_request": t_req, "t_start": t_s, "t_end": t_e, "queue_wait_s": t_s - t_q,
                    "service_s": t_e - t_s, "transfer_s": t_q - t_x,
                    "deadline_met": t_e <= frame.deadline_t})
            except Exception as exc:
                raise failure(self.scheduler, "on_stage_done", exc) from None

    def stage_lost(self, frame: Frame, i: int, winner: Device | None) -> None:
        """Book work lost to a failure: a re-auction after the heartbeat timeout."""
        src = frame.source
        src.stats.reauctions += 1
        if self.trace is not None and i < len(src.stages):
            now = self.env.now
            self.trace((frame.id, src.host.id, src.pipeline, src.stages[i],
                        winner.id if winner is not None else "", now, now, now, 0.0, 0.0, 0.0,
                        False, "lost", "", 0.0, 0.0, 0.0, 0.0, 0.0))
        frame.backoff_s = self.detect_timeout_s


class FrameSource:
    """One (host, pipeline): emits frames and holds their static stage data."""

    def __init__(self, stage_path: StagePath, host: Device, pipeline: str, stages: tuple[str, ...],
                 fps: float, arrival: str, budget_s: float, max_in_flight: int,
                 input_bytes: tuple[int, ...], sources: tuple[bool, ...], output_bytes: int,
                 stats: PipelineStats) -> None:
        self.stage_path, self.host, self.pipeline = stage_path, host, pipeline
        self.stages, self.fps, self.arrival = stages, fps, arrival
        self.budget_s, self.max_in_flight = budget_s, max_in_flight
        self.input_bytes = input_bytes
        self.from_host = sources  # True where the stage's input is on the host
        self.output_bytes = output_bytes
        self.stats = stats
        self.in_flight = 0

    def run(self, arrivals: random.Random,
            quantiles: random.Random) -> Generator[simpy.Event, Any, None]:
        """The arrival process. Arrival draws happen even while the host is down, so the
        sequence of arrival times is the same under every scheduler."""
        k, host, stats = self.stage_path, self.host, self.stats
        env = k.env
        n = len(self.stages)
        periodic = self.arrival == "periodic"
        period = 1.0 / self.fps
        # a random phase keeps hosts' cameras from ticking in lockstep
        yield env.timeout(arrivals.uniform(0.0, period))
        while True:
            z = tuple([quantiles.gauss(0.0, 1.0) for _ in range(n)])
            if k.arrival_hook is not None:
                k.arrival_hook(host.id, self.pipeline, env.now)
            if host.present and host.alive and host.accepting:
                stats.generated += 1
                if self.in_flight >= self.max_in_flight:
                    stats.dropped += 1
                    k.frame_done(self, None, Outcome.DROPPED)
                else:
                    k.new_frame(self, z)
            yield env.timeout(period if periodic else arrivals.expovariate(self.fps))


def _phases(frame: Frame, dev: Device, place: Placement, t_s: float,
            t_e: float) -> tuple[float, float, float, float, float]:
    """A served stage's (deserialize, pre, kernel, post, serialize) seconds (``TRACE_COLUMNS``)."""
    if not dev.callbacks:
        return 0.0, 0.0, t_e - t_s, 0.0, 0.0
    k0, k1 = frame.marks
    cpu_in, cpu_out = k0 - t_s, t_e - k1
    deser = cpu_in * place.deserialize_s / place.cpu_in_s if place.cpu_in_s > 0.0 else 0.0
    ser = cpu_out * place.serialize_s / place.cpu_out_s if place.cpu_out_s > 0.0 else 0.0
    return deser, max(0.0, cpu_in - deser), k1 - k0, max(0.0, cpu_out - ser), ser  # max: rounding


def run_frame(k: StagePath, frame: Frame) -> Generator[simpy.Event, Any, None]:
    """Carry one frame through its chain, stage by stage, then return the result."""
    src = frame.source
    host = src.host
    n = len(src.stages)
    holdings = k.holdings
    i = 0  # the stage to run next; n: the result is ready to go home
    outcome = Outcome.COMPLETED
    while True:
        winner: Device | None = None
        try:
            if frame.backoff_s:
                yield k.env.timeout(frame.backoff_s)
                frame.backoff_s = 0.0
            i, source = locate_input(frame, i)
            if source is None:
                outcome = Outcome.FAILED  # the host itself is gone
                break
            if i == n:
                if source is host:
                    break
                if (yield from return_result(k, frame, source)):
                    break
                continue
            t_req = k.env.now
            if k.scheduler.uses_auction:
                award = yield from call_for_bids(k, frame, i, source)
            else:
                award = local_award(frame, i)
            if isinstance(award, NoAward):
                if _no_award(k, frame, i, award):
                    outcome = Outcome.FAILED
                    break
                continue
            winner, place = award
            # move the input to the winner: both ends hold the frame's work while it is sent
            # (the host needs no entry: a host crash fails its frames anyway)
            t_x = k.env.now
            if source is not winner:
                if source is host:
                    holdings.occupy(frame, winner)
                else:
                    holdings.occupy(frame, winner, source)
                if not (yield from k.network.transfer(source, winner, src.input_bytes[i])):
                    # the handler reads only Cause.HOST_DOWN from a cause once the winner is known
                    raise simpy.Interrupt(Cause.LINK_LOST)
            holdings.occupy(frame, winner)
            t_q, t_s, t_e = yield from (serve_callback if winner.callbacks else serve)(k, frame, i, winner, place)
            holdings.occupy(frame)
            frame.keep(i, winner)
            k.stage_done(frame, i, winner, place, t_req, t_x, t_q, t_s, t_e)
            i += 1
        except simpy.Interrupt as intr:
            frame.pending = False
            if _interrupted(k, frame, i, winner, intr.cause):
                outcome = Outcome.FAILED
                break
    k.frame_done(src, frame, outcome)


def _no_award(k: StagePath, frame: Frame, i: int, award: NoAward) -> bool:
    """Settle a stage awarded to nobody: True when the frame fails, else the loop goes on."""
    if award is NoAward.NOBODY:
        return True
    if award is NoAward.UNREACHABLE:
        frame.lose(i - 1)  # produce the input again somewhere reachable
        frame.backoff_s = k.detect_timeout_s
    return False  # INPUT_LOST: locate_input finds the stage to run again


def _interrupted(k: StagePath, frame: Frame, i: int, winner: Device | None, cause: Any) -> bool:  # noqa: ANN401 - simpy's cause
    """Settle an interrupt: True when the host is down (the frame fails), else the work is lost."""
    k.holdings.occupy(frame)
    if cause is Cause.HOST_DOWN:
        return True
    # before the award the only device interrupt is the winner vanishing in the window
    k.stage_lost(frame, i, winner if winner is not None or isinstance(cause, str) else cause)
    return False


def locate_input(frame: Frame, i: int) -> tuple[int, Device | None]:
    """The stage to run and the device that holds its input.

    Stage i's input is the camera frame on the host, or stage i - 1's output. When that output
    is gone (its holder crashed or left since, or it was given up as unreachable) stage i - 1
    runs again, so the search walks back. ``i == n`` asks for the final result. The device is
    None only when the host itself is down."""
    src = frame.source
    host = src.host
    outputs = frame.outputs
    while True:
        if i < len(src.stages) and src.from_host[i]:
            return i, (host if host.alive and host.present else None)
        kept = outputs[i - 1]
        if kept is not None:
            dev, epoch = kept
            if dev.failures == epoch and dev.alive and dev.present:
                return i, dev
        i -= 1


def call_for_bids(k: StagePath, frame: Frame, i: int,
                  source: Device) -> Generator[simpy.Event, Any, tuple[Device, Placement] | NoAward]:
    """Ask the fleet for bids on stage i, let the scheduler pick, and wait out the window.

    Returns the winner and the processor it offered, or why there is none (a ``NoAward``):
    ``NOBODY`` can run the stage, the input is ``UNREACHABLE`` from every bidder, or the
    ``INPUT_LOST`` with its holder during the window."""
    src = frame.source
    host = src.host
    req = StageRequest(frame.id, host, src.pipeline, src.stages[i], i, len(src.stages),
                       src.input_bytes[i], src.output_bytes, source, frame.deadline_t, k.env.now)
    offers, wait, messages = k.bid_window.call(req)
    collector = k.collector
    collector.control_messages += messages
    collector.auctions += 1
    if not offers.entries:
        return NoAward.UNREACHABLE if source is not host else NoAward.NOBODY
    scheduler = k.scheduler
    try:
        pick = scheduler.decide(req, offers)
    except Exception as exc:  # a plugin's bug: one line naming its code, not a SimPy traceback
        raise failure(scheduler, "decide", exc) from None
    if isinstance(pick, simpy.Event):  # a deferred decision (an outside agent decides)
        pick = yield pick
    try:
        pick = operator.index(pick)
    except TypeError:
        raise SchedulerError(f"scheduler {scheduler.name!r} chose {pick!r}, not a bidder index") from None
    if not 0 <= pick < len(offers.entries):
        raise SchedulerError(f"scheduler {scheduler.name!r} chose bidder {pick} of {len(offers)}")
    winner, place, _, _ = offers.entries[pick]
    if wait > 0.0:
        yield k.env.timeout(wait)
        if not (winner.alive and winner.present):
            raise simpy.Interrupt(winner)
    if source is not host and source.failures != frame.outputs[i - 1][1]:  # type: ignore[index]  # stage i-1 ran
        return NoAward.INPUT_LOST
    return winner, place


def local_award(frame: Frame, i: int) -> tuple[Device, Placement] | NoAward:
    """The local Baseline: the host runs the stage on its default processor, or nobody can."""
    host = frame.source.host
    place = host.placement[frame.source.stages[i]]
    return NoAward.NOBODY if place is None else (host, place)


def serve(k: StagePath, frame: Frame, i: int, dev: Device,
          place: Placement) -> Generator[simpy.Event, Any, tuple[float, float, float]]:
    """Queue stage i on the device's processor line, run it, and return (queued, started,
    ended) times. The service time is the frame's quantile of the processor's distribution,
    stretched by thermal throttling at the start."""
    env = k.env
    proc = place.processor
    mean = place.sampler.mean_s
    line = dev.lines[proc]
    t_q = env.now
    dev.enqueue(proc, mean)
    started = False
    turn = line.acquire()
    try:
        if turn is not None:
            yield turn
        t_s = env.now
        dev.advance(t_s)  # the temperature now, not at the last event
        service = place.sampler(frame.z[i]) * dev.thermal.slowdown()
        dev.busy(t_s, proc, 1, place.ram_mb)
        started = True
        yield env.timeout(service)
    finally:
        if started or turn is None:
            line.release()
        else:
            line.cancel(turn)
        dev.dequeue(proc, mean)
        if started:
            dev.busy(env.now, proc, -1, place.ram_mb)
    return t_q, t_s, env.now


def serve_callback(k: StagePath, frame: Frame, i: int, dev: Device,
                   place: Placement) -> Generator[simpy.Event, Any, tuple[float, float, float]]:
    """Run stage i as a ROS 2 callback of its module's node on ``dev`` (the callback model).

    The callback waits in the module's executor line (FIFO, ``executor_threads`` at once; the
    host's own frames and offloaded ones alike), then runs its phases: deserialize the input and
    pre-process on the cores, the kernels on the GPU (time-sliced with the other nodes' kernels,
    or one at a time under ``gpu_sharing: fifo``) or on the cores for a CPU placement, then
    post-process and serialize the output on the cores. The cores and a time-sliced GPU are
    shared by every runnable job (``models.sharing``). Returns (queued, started, ended) times:
    started is when the executor took the callback."""
    env = k.env
    proc = place.processor
    mean = place.callback_s
    stage = place.stage
    t_q = env.now
    dev.enqueue(proc, place.mean_s, stage, mean)
    cpu = dev.cpu_shared
    assert cpu is not None  # the callback model always has its shared cores
    kernels = cpu if proc == "cpu" else dev.gpu_shared if dev.time_sliced else None
    line = dev.executors.get(stage)
    turn = line.acquire() if line is not None else None
    taken = line is not None and turn is None  # the executor's thread is ours
    held_ram = False
    # a phase on a shared processor, withdrawn if we are interrupted
    job: Job | None = None
    on: SharedProcessor | None = None
    try:
        if turn is not None:
            yield turn
            taken = True
        t_s = env.now
        dev.ram_busy_mb += place.ram_mb
        held_ram = True
        z = frame.z[i]
        jitter = place.phase(z)  # the CPU phases' factor: the same quantile as the kernels'
        if place.cpu_in_s > 0.0:
            job, on = cpu.start(place.cpu_in_s * jitter), cpu
            yield job.done
        k0 = env.now
        dev.advance(k0)  # the temperature now, not at the last event
        work = place.sampler(z) * dev.thermal.slowdown()
        if kernels is not None:
            job, on = kernels.start(work), kernels
            yield job.done
        else:  # one kernel at a time: the what-if of a GPU that is not time-sliced
            yield from _fifo_kernel(env, dev, work)
        frame.marks = (k0, env.now)
        if place.cpu_out_s > 0.0:
            job, on = cpu.start(place.cpu_out_s * jitter), cpu
            yield job.done
    finally:
        if on is not None and job is not None and job.active:
            on.cancel(job)  # a finished job is left alone
        if held_ram:
            dev.ram_busy_mb -= place.ram_mb
        if line is not None:
            if taken:
                line.release()
            elif turn is not None:
                line.cancel(turn)
        dev.dequeue(proc, place.mean_s, stage, mean)
    return t_q, t_s, env.now


def _fifo_kernel(env: simpy.Environment, dev: Device, work: float) -> Generator[simpy.Event, Any, None]:
    """The kernels of one callback on a GPU that runs one at a time, first come first served
    (``gpu_sharing: fifo``): wait for the GPU, hold it for ``work`` seconds. Interrupted, it
    gives up its place in the line, or the GPU it held."""
    line = dev.lines["gpu"]
    turn = line.acquire()
    running = False
    try:
        if turn is not None:
            yield turn
        running = True
        dev.busy(env.now, "gpu", 1, 0.0)
        yield env.timeout(work)
    finally:
        if running:
            dev.busy(env.now, "gpu", -1, 0.0)
            line.release()
        elif turn is not None:
            line.cancel(turn)


def return_result(k: StagePath, frame: Frame, last: Device) -> Generator[simpy.Event, Any, bool]:
    """Send the final output home from the device that produced it. False when that device is
    out of range: the copy is given up and the last stage runs again after the timeout."""
    src = frame.source
    host = src.host
    if not k.network.route(last, host, k.env.now).up:
        frame.lose(len(src.stages) - 1)
        src.stats.reauctions += 1
        frame.backoff_s = k.detect_timeout_s
        return False
    k.holdings.occupy(frame, last)
    if not (yield from k.network.transfer(last, host, src.output_bytes)):
        raise simpy.Interrupt(Cause.LINK_LOST)
    k.holdings.occupy(frame)
    return True
